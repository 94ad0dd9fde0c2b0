// Writes one archive of small arrays to the path it is given: tests/io/npz_test.cpp runs it in
// many processes and compares the bytes, since a deflater that reads something other than its
// input may differ only from one process to another.
#include <cstdio>
#include <exception>
#include <random>
#include <vector>

#include "io/npz.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: npz_probe OUT.npz\n");
    return 2;
  }
  try {
    semfuse::io::NpzWriter w;
    std::mt19937 rng(17);
    // Arrays like a volume's origin and voxel size, labels of a few slices, and one larger.
    for (int i = 0; i < 48; ++i) {
      std::vector<double> v(size_t(1 + i % 40));
      for (double& x : v) x = 0.05 * (int(rng() % 200) - 100);
      w.add("small_" + std::to_string(i), {int64_t(v.size())}, v);
    }
    std::vector<uint8_t> labels(300'000);
    for (size_t i = 0; i < labels.size(); ++i) labels[i] = uint8_t(rng() % 3 == 0 ? rng() % 12 : 0);
    w.add("labels", {int64_t(labels.size())}, labels);
    w.write(argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "npz_probe: %s\n", e.what());
    return 1;
  }
  return 0;
}
