#include "io/npz.h"

#include <gtest/gtest.h>
#include <omp.h>
#include <zip.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "common/test_data.h"
#include "core/error.h"

namespace semfuse::io {
namespace {

namespace fs = std::filesystem;

/// The raw bytes of every entry of a zip archive, read with libzip directly (not readNpz).
std::map<std::string, std::string> zipEntries(const std::string& path) {
  std::map<std::string, std::string> out;
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_RDONLY, &err);
  EXPECT_NE(z, nullptr) << path;
  if (!z) return out;
  for (zip_int64_t i = 0; i < zip_get_num_entries(z, 0); ++i) {
    zip_stat_t st;
    zip_stat_index(z, zip_uint64_t(i), 0, &st);
    EXPECT_EQ(st.comp_method, ZIP_CM_DEFLATE) << st.name;
    std::string content(size_t(st.size), '\0');
    zip_file_t* f = zip_fopen_index(z, zip_uint64_t(i), 0);
    EXPECT_EQ(zip_fread(f, content.data(), st.size), zip_int64_t(st.size));
    zip_fclose(f);
    out[st.name] = content;
  }
  zip_discard(z);
  return out;
}

/// Writes a zip with the given raw entries (stored, uncompressed) — for crafting bad files.
void writeZip(const std::string& path, const std::map<std::string, std::string>& entries) {
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  ASSERT_NE(z, nullptr);
  for (const auto& [name, content] : entries) {
    zip_source_t* s = zip_source_buffer(z, content.data(), content.size(), 0);
    const zip_int64_t idx = zip_file_add(z, name.c_str(), s, ZIP_FL_OVERWRITE);
    ASSERT_GE(idx, 0);
    zip_set_file_compression(z, zip_uint64_t(idx), ZIP_CM_STORE, 0);
  }
  ASSERT_EQ(zip_close(z), 0);
}

/// A .npy file written by hand, following numpy/lib/format.py, with `header` as the dict text.
std::string npy(const std::string& header, const std::string& data, int major = 1) {
  std::string h = header;
  const size_t preamble = major == 1 ? 10 : 12;
  h.append((64 - (preamble + h.size() + 1) % 64) % 64, ' ');
  h += '\n';
  std::string out("\x93NUMPY", 6);
  out += char(major);
  out += '\0';
  const uint32_t len = uint32_t(h.size());
  for (size_t b = 0; b < preamble - 8; ++b) out += char((len >> (8 * b)) & 0xFF);
  return out + h + data;
}

template <typename T>
std::string rawBytes(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Expects readNpz(path) to throw core::IoError naming `path` with `fragment` in its reason.
void expectRejected(const std::string& path, const std::string& fragment) {
  try {
    readNpz(path);
    ADD_FAILURE() << "expected IoError for " << path;
  } catch (const core::IoError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(e.reason().find(fragment), std::string::npos) << e.reason();
  }
}

TEST(Npz, RoundTripsEveryDtypeAndShape) {
  test::TempDir tmp;
  const std::string path = (tmp / "all.npz").string();
  NpzWriter w;
  std::vector<float> f(24);
  for (size_t i = 0; i < f.size(); ++i) f[i] = 0.5f * float(i) - 3.f;
  f[5] = std::numeric_limits<float>::infinity();
  f[6] = -0.f;
  w.add("f4", {2, 3, 4}, f);
  w.add("f8", {3}, std::vector<double>{1e-300, -2.5, 1e300});
  w.add("u1", {2, 2}, std::vector<uint8_t>{0, 1, 254, 255});
  w.add("u2", {1, 3}, std::vector<uint16_t>{0, 65535, 1234});
  w.add("u4", {2}, std::vector<uint32_t>{4294967295u, 7});
  w.add("i4", {2, 1, 1, 2}, std::vector<int32_t>{-2147483647 - 1, 2147483647, -1, 0});
  w.add("one", {1}, std::vector<float>{42.f});
  w.add("scalar", {}, std::vector<double>{3.25});
  w.add("empty", {0, 3}, std::vector<int32_t>{});
  w.write(path);

  const auto arrays = readNpz(path);
  ASSERT_EQ(arrays.size(), 9u);
  EXPECT_EQ(arrays.at("f4").dtype, "<f4");
  EXPECT_EQ(arrays.at("f4").shape, (std::vector<int64_t>{2, 3, 4}));
  EXPECT_EQ(arrays.at("f4").numElements(), 24);
  const std::vector<float> f_back = arrays.at("f4").as<float>();
  EXPECT_EQ(std::memcmp(f_back.data(), f.data(), f.size() * sizeof(float)), 0);
  EXPECT_EQ(arrays.at("f8").as<double>(), (std::vector<double>{1e-300, -2.5, 1e300}));
  EXPECT_EQ(arrays.at("u1").dtype, "<u1");
  EXPECT_EQ(arrays.at("u1").as<uint8_t>(), (std::vector<uint8_t>{0, 1, 254, 255}));
  EXPECT_EQ(arrays.at("u2").as<uint16_t>(), (std::vector<uint16_t>{0, 65535, 1234}));
  EXPECT_EQ(arrays.at("u4").as<uint32_t>(), (std::vector<uint32_t>{4294967295u, 7}));
  EXPECT_EQ(arrays.at("i4").shape, (std::vector<int64_t>{2, 1, 1, 2}));
  EXPECT_EQ(arrays.at("i4").as<int32_t>(),
            (std::vector<int32_t>{-2147483647 - 1, 2147483647, -1, 0}));
  EXPECT_EQ(arrays.at("one").shape, (std::vector<int64_t>{1}));
  EXPECT_EQ(arrays.at("one").as<float>(), (std::vector<float>{42.f}));
  EXPECT_TRUE(arrays.at("scalar").shape.empty());
  EXPECT_EQ(arrays.at("scalar").numElements(), 1);
  EXPECT_EQ(arrays.at("scalar").as<double>(), (std::vector<double>{3.25}));
  EXPECT_EQ(arrays.at("empty").numElements(), 0);
  EXPECT_TRUE(arrays.at("empty").as<int32_t>().empty());
  EXPECT_THROW(arrays.at("f4").as<double>(), std::invalid_argument);
}

TEST(Npz, EveryLengthAroundAPiecesZlibHeadRoundTrips) {
  // A piece's first 64 bytes are zlib's and the rest ISA-L's: lengths on both sides of that
  // head, alone and as the last piece of a 4 MiB entry, read back through libzip (which checks
  // the CRCs) and readNpz.
  test::TempDir tmp;
  const std::string path = (tmp / "lengths.npz").string();
  std::mt19937 rng(3);
  std::map<std::string, std::vector<uint8_t>> arrays;
  for (size_t n = 0; n <= 160; ++n) {
    std::vector<uint8_t> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = uint8_t(i % 7 == 0 ? rng() % 5 : v[i / 2]);
    arrays["n" + std::to_string(n)] = v;
  }
  for (size_t tail : {0, 1, 63, 64, 65, 200}) {
    std::vector<uint8_t> v((size_t(4) << 20) + tail);
    for (size_t i = 0; i < v.size(); ++i) v[i] = uint8_t((i / 300) % 9 == 0 ? rng() % 3 : 0);
    arrays["big" + std::to_string(tail)] = v;
  }
  NpzWriter w;
  for (const auto& [name, v] : arrays) w.add(name, {int64_t(v.size())}, v);
  w.write(path);
  EXPECT_EQ(zipEntries(path).size(), arrays.size());
  const auto back = readNpz(path);
  ASSERT_EQ(back.size(), arrays.size());
  for (const auto& [name, v] : arrays) EXPECT_EQ(back.at(name).as<uint8_t>(), v) << name;
}

TEST(Npz, EntriesAreDeflatedNpyFilesWithNumpysHeader) {
  test::TempDir tmp;
  const std::string path = (tmp / "h.npz").string();
  NpzWriter w;
  w.add("one", {1}, std::vector<float>{1.f});
  w.add("vol", {4, 5, 6}, std::vector<uint8_t>(120, 3));
  w.add("big", {70000}, std::vector<uint16_t>(70000, 9));
  w.write(path);
  const auto entries = zipEntries(path);
  ASSERT_EQ(entries.size(), 3u);
  const std::map<std::string, std::string> dicts = {
      {"one.npy", "{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }"},
      {"vol.npy", "{'descr': '|u1', 'fortran_order': False, 'shape': (4, 5, 6), }"},
      {"big.npy", "{'descr': '<u2', 'fortran_order': False, 'shape': (70000,), }"}};
  for (const auto& [name, dict] : dicts) {
    ASSERT_TRUE(entries.count(name)) << name;
    const std::string& e = entries.at(name);
    ASSERT_GT(e.size(), 10u);
    EXPECT_EQ(e.substr(0, 6), std::string("\x93NUMPY", 6));
    EXPECT_EQ(e[6], '\x01');  // version 1.0
    EXPECT_EQ(e[7], '\x00');
    const size_t header_len = uint8_t(e[8]) | size_t(uint8_t(e[9])) << 8;
    EXPECT_EQ((10 + header_len) % 64, 0u) << name;
    const std::string header = e.substr(10, header_len);
    EXPECT_EQ(header.back(), '\n');
    EXPECT_EQ(header.substr(0, dict.size()), dict);
    EXPECT_EQ(header.find_first_not_of(' ', dict.size()), header_len - 1) << "space padding";
    EXPECT_EQ(header_len, 64 * ((10 + dict.size() + 1 + 63) / 64) - 10);
  }
  EXPECT_EQ(entries.at("vol.npy").size(), 128u + 120u);
}

// Entries larger than one deflate piece (4 MiB) are compressed in pieces on several threads and
// stored as one deflate stream: zip's own CRC check passes, the bytes do not depend on the thread
// count, and the data round-trips.
TEST(Npz, LargeEntriesDeflatedInParallelPiecesAreOneValidStream) {
  test::TempDir tmp;
  std::vector<float> big(5'500'000);  // 22 MB: six pieces
  for (size_t i = 0; i < big.size(); ++i) big[i] = (i / 1000) % 7 == 0 ? 0.f : std::sin(0.001f * float(i));
  std::vector<uint8_t> labels(9'000'000);  // 9 MB of runs, three pieces
  for (size_t i = 0; i < labels.size(); ++i) labels[i] = uint8_t((i / 4097) % 11);
  // 5 MB of random bytes, two pieces: incompressible, they are stored, within the piece's bound.
  std::vector<uint8_t> noise(5'000'000);
  std::mt19937 rng(7);
  for (uint8_t& v : noise) v = uint8_t(rng() >> 24);
  NpzWriter w;
  w.add("big", {int64_t(big.size())}, big);
  w.add("labels", {300, 300, 100}, labels);
  w.add("noise", {int64_t(noise.size())}, noise);
  w.add("small", {2}, std::vector<float>{1.5f, -2.f});
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  w.write((tmp / "one.npz").string());
  omp_set_num_threads(std::max(2, threads));
  w.write((tmp / "many.npz").string());
  omp_set_num_threads(threads);
  EXPECT_EQ(slurp((tmp / "one.npz").string()), slurp((tmp / "many.npz").string()));

  // Read every entry to its end: libzip verifies the CRC when it reaches it.
  int err = 0;
  zip_t* z = zip_open((tmp / "many.npz").string().c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &err);
  ASSERT_NE(z, nullptr);
  for (zip_int64_t i = 0; i < zip_get_num_entries(z, 0); ++i) {
    zip_stat_t st;
    ASSERT_EQ(zip_stat_index(z, zip_uint64_t(i), 0, &st), 0);
    EXPECT_EQ(st.comp_method, ZIP_CM_DEFLATE) << st.name;
    zip_file_t* f = zip_fopen_index(z, zip_uint64_t(i), 0);
    ASSERT_NE(f, nullptr);
    std::vector<char> buf(1 << 20);
    uint64_t total = 0;
    zip_int64_t got;
    while ((got = zip_fread(f, buf.data(), buf.size())) > 0) total += uint64_t(got);
    EXPECT_EQ(got, 0) << st.name << ": " << zip_file_strerror(f);
    EXPECT_EQ(total, st.size) << st.name;
    zip_fclose(f);
    if (std::string(st.name) == "labels.npy") EXPECT_LT(st.comp_size, st.size / 20) << "runs compress";
    if (std::string(st.name) == "noise.npy") EXPECT_LT(st.comp_size, st.size + st.size / 100) << "noise is stored";
  }
  zip_discard(z);

  const auto arrays = readNpz((tmp / "many.npz").string());
  const std::vector<float> back = arrays.at("big").as<float>();
  EXPECT_EQ(back, big);
  EXPECT_EQ(arrays.at("labels").as<uint8_t>(), labels);
  EXPECT_EQ(arrays.at("noise").as<uint8_t>(), noise);
  EXPECT_EQ(arrays.at("small").as<float>(), (std::vector<float>{1.5f, -2.f}));
}

TEST(Npz, EntriesViewingTheSameBytesEachReadBackWithTheirOwnHeaderAndCrc) {
  // The writer deflates bytes shared by several entries once (same data, size and header).
  // zipEntries reads every entry to its end, where libzip checks its CRC.
  test::TempDir tmp;
  std::vector<float> shared(3'000'000);  // 12 MB: three pieces
  for (size_t i = 0; i < shared.size(); ++i) shared[i] = (i / 777) % 5 == 0 ? 0.f : std::cos(0.002f * float(i));
  std::vector<float> copy = shared;
  NpzWriter w;
  w.addView("a", {int64_t(shared.size())}, shared);
  w.addView("b", {int64_t(shared.size())}, shared);
  w.addView("c", {1000, 3000}, shared);  // same bytes, another shape: its own entry
  w.addView("d", {int64_t(copy.size())}, copy);  // equal values elsewhere in memory
  w.write((tmp / "views.npz").string());
  const auto raw = zipEntries((tmp / "views.npz").string());
  ASSERT_EQ(raw.size(), 4u);
  EXPECT_EQ(raw.at("a.npy"), raw.at("b.npy"));
  EXPECT_EQ(raw.at("a.npy"), raw.at("d.npy"));
  const auto arrays = readNpz((tmp / "views.npz").string());
  EXPECT_EQ(arrays.at("a").as<float>(), shared);
  EXPECT_EQ(arrays.at("b").as<float>(), shared);
  EXPECT_EQ(arrays.at("c").as<float>(), shared);
  EXPECT_EQ(arrays.at("c").shape, (std::vector<int64_t>{1000, 3000}));
  EXPECT_EQ(arrays.at("d").as<float>(), shared);
}

TEST(Npz, GeneratedEntriesAreTheArraysTheirSlicesMake) {
  // An array produced slice by slice while the archive is written: several pieces of whole
  // slices, generated on several threads; entries sharing a generator run it once per slice.
  test::TempDir tmp;
  const int64_t nz = 9, ny = 300, nx = 1000;  // 1.2 MB slices, pieces of three
  const auto value = [](int64_t z, int64_t y, int64_t x) { return float(z * 1000 + y) + 0.001f * float(x % 997); };
  std::vector<float> expected(size_t(nz * ny * nx));
  for (int64_t z = 0; z < nz; ++z)
    for (int64_t y = 0; y < ny; ++y)
      for (int64_t x = 0; x < nx; ++x) expected[size_t((z * ny + y) * nx + x)] = value(z, y, x);
  std::atomic<int64_t> slices_made{0};
  const auto fill = std::make_shared<const NpzWriter::SliceFill<float>>([&](int64_t first, int64_t count, float* out) {
    slices_made += count;
    for (int64_t z = first; z < first + count; ++z)
      for (int64_t y = 0; y < ny; ++y)
        for (int64_t x = 0; x < nx; ++x) *out++ = value(z, y, x);
  });
  NpzWriter w;
  w.addGenerated("a", {nz, ny, nx}, fill);
  w.addGenerated("b", {nz, ny, nx}, fill);
  w.addView("c", {nz, ny, nx}, expected);
  w.addGenerated<uint8_t>("small", {3, 2}, std::make_shared<const NpzWriter::SliceFill<uint8_t>>(
                                               [](int64_t first, int64_t count, uint8_t* out) {
                                                 for (int64_t i = 0; i < 2 * count; ++i) out[i] = uint8_t(2 * first + i);
                                               }));
  const std::string path = (tmp / "generated.npz").string();
  w.write(path);
  EXPECT_EQ(slices_made.load(), nz);
  const auto raw = zipEntries(path);  // reads every entry to its end: the CRCs are checked
  EXPECT_EQ(raw.at("a.npy"), raw.at("c.npy"));
  EXPECT_EQ(raw.at("b.npy"), raw.at("c.npy"));
  const auto arrays = readNpz(path);
  EXPECT_EQ(arrays.at("a").as<float>(), expected);
  EXPECT_EQ(arrays.at("a").shape, (std::vector<int64_t>{nz, ny, nx}));
  EXPECT_EQ(arrays.at("small").as<uint8_t>(), (std::vector<uint8_t>{0, 1, 2, 3, 4, 5}));
}

TEST(Npz, AGeneratorThatFailsNamesTheArrayAndLeavesNoFile) {
  test::TempDir tmp;
  const std::string path = (tmp / "x.npz").string();
  NpzWriter w;
  w.add("fine", {1}, std::vector<float>{1});
  w.addGenerated<float>("broken", {4, 2}, std::make_shared<const NpzWriter::SliceFill<float>>(
                                              [](int64_t, int64_t, float*) { throw std::runtime_error("no blocks"); }));
  try {
    w.write(path);
    FAIL() << "expected IoError";
  } catch (const core::IoError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_NE(std::string(e.what()).find("broken.npy"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no blocks"), std::string::npos) << e.what();
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()), 0);
  EXPECT_THROW(w.addGenerated<float>("empty", {}, std::make_shared<const NpzWriter::SliceFill<float>>()),
               std::invalid_argument);
}

TEST(Npz, OutputIsReproducible) {
  test::TempDir tmp;
  NpzWriter w;
  w.add("a", {3}, std::vector<float>{1, 2, 3});
  w.write((tmp / "a.npz").string());
  w.write((tmp / "b.npz").string());
  EXPECT_EQ(slurp((tmp / "a.npz").string()), slurp((tmp / "b.npz").string()));
}

TEST(Npz, SmallArraysAreTheSameBytesInEveryProcess) {
  // ISA-L 2.30's level 1, starting without history, hashes from the address of its stream
  // (different in every process) where it should hash input bytes: a three-double origin came
  // out as other bytes in about one process in 30. Each piece's first bytes now go to zlib and
  // become ISA-L's history. The probe writes 48 small arrays and a larger one; with ISA-L
  // starting every piece without history, the processes disagreed within the first 25 in each
  // of 9 tries.
  test::TempDir tmp;
  std::string first;
  for (int run = 0; run < 40; ++run) {
    const fs::path out = tmp / ("run" + std::to_string(run) + ".npz");
    const std::string cmd = std::string("'") + SEMFUSE_NPZ_PROBE_PATH + "' '" + out.string() + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const std::string bytes = slurp(out.string());
    if (run == 0) {
      first = bytes;
      ASSERT_EQ(readNpz(out.string()).size(), 49u);
    } else {
      ASSERT_EQ(bytes, first) << "process " << run << " wrote other bytes";
    }
  }
}

TEST(Npz, EmptyArchiveRoundTrips) {
  test::TempDir tmp;
  const std::string path = (tmp / "empty.npz").string();
  NpzWriter().write(path);
  EXPECT_TRUE(readNpz(path).empty());
}

TEST(Npz, ShapeMustMatchData) {
  NpzWriter w;
  EXPECT_THROW(w.add("a", {2, 3}, std::vector<float>(5)), std::invalid_argument);
  EXPECT_THROW(w.add("a", {-1}, std::vector<float>{}), std::invalid_argument);
  EXPECT_THROW(w.add("", {1}, std::vector<float>(1)), std::invalid_argument);
}

TEST(Npz, WriteFailureNamesThePathAndLeavesNothing) {
  test::TempDir tmp;
  const std::string path = (tmp / "missing-dir" / "x.npz").string();
  NpzWriter w;
  w.add("a", {1}, std::vector<float>{1});
  try {
    w.write(path);
    FAIL() << "expected IoError";
  } catch (const core::IoError& e) {
    EXPECT_EQ(e.path(), path);
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()), 0);
}

TEST(Npz, ReadsHeadersWrittenByOtherTools) {
  // Key order, quoting, spacing, a missing trailing comma, Python 2 longs and version 2.0 all
  // occur in files written by other numpy versions.
  test::TempDir tmp;
  const std::string path = (tmp / "other.npz").string();
  writeZip(path, {{"a.npy", npy("{'shape': (2,3), 'fortran_order': False, 'descr': '<i4'}",
                                rawBytes(std::vector<int32_t>{1, 2, 3, 4, 5, 6}))},
                  {"b.npy", npy("{\"descr\": \"|u1\", \"fortran_order\": False, \"shape\": (3L,)}",
                                rawBytes(std::vector<uint8_t>{7, 8, 9}))},
                  {"c.npy", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (), }",
                                rawBytes(std::vector<double>{2.5}), /*major=*/2)}});
  const auto arrays = readNpz(path);
  EXPECT_EQ(arrays.at("a").shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(arrays.at("a").as<int32_t>(), (std::vector<int32_t>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(arrays.at("b").dtype, "<u1");
  EXPECT_EQ(arrays.at("b").as<uint8_t>(), (std::vector<uint8_t>{7, 8, 9}));
  EXPECT_EQ(arrays.at("c").as<double>(), (std::vector<double>{2.5}));
}

TEST(Npz, RejectsMissingAndNonZipFiles) {
  test::TempDir tmp;
  expectRejected((tmp / "nope.npz").string(), "no such file");
  const std::string text = (tmp / "text.npz").string();
  std::ofstream(text) << "this is not a zip archive, just some text that is long enough";
  expectRejected(text, "not a zip");
  const std::string empty = (tmp / "empty.npz").string();
  std::ofstream{empty};
  expectRejected(empty, "");
}

TEST(Npz, RejectsTruncatedAndCorruptedArchives) {
  test::TempDir tmp;
  const std::string good = (tmp / "good.npz").string();
  NpzWriter w;
  std::vector<float> data(5000);
  for (size_t i = 0; i < data.size(); ++i) data[i] = std::sin(float(i));
  w.add("data", {50, 100}, data);
  w.write(good);
  const std::string bytes = slurp(good);

  const std::string truncated = (tmp / "truncated.npz").string();
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  expectRejected(truncated, "");

  // Flip bytes inside the compressed data: inflate or the CRC check must fail.
  std::string corrupt = bytes;
  for (size_t i = 200; i < 260; ++i) corrupt[i] = char(corrupt[i] ^ 0x5A);
  const std::string corrupted = (tmp / "corrupt.npz").string();
  std::ofstream(corrupted, std::ios::binary) << corrupt;
  expectRejected(corrupted, "");
}

TEST(Npz, RejectsArraysItCannotReadFaithfully) {
  test::TempDir tmp;
  const std::string f4 = rawBytes(std::vector<float>{1, 2, 3, 4});
  const struct {
    std::string name, entry, content, fragment;
  } cases[] = {
      {"fortran", "a.npy", npy("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 2), }", f4),
       "Fortran"},
      {"bigendian", "a.npy", npy("{'descr': '>f4', 'fortran_order': False, 'shape': (4,), }", f4),
       "big-endian"},
      {"complex", "a.npy", npy("{'descr': '<c8', 'fortran_order': False, 'shape': (2,), }", f4),
       "unsupported dtype"},
      {"object", "a.npy", npy("{'descr': '|O', 'fortran_order': False, 'shape': (4,), }", f4),
       "unsupported dtype"},
      {"short", "a.npy", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (5,), }", f4),
       "truncated"},
      {"long", "a.npy", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }", f4),
       "data bytes"},
      {"badmagic", "a.npy", "\x93NUMPX" + npy("{}", "").substr(6), "magic"},
      {"version", "a.npy", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (4,), }", f4, 9),
       "version"},
      {"garbled", "a.npy", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (4,, }", f4),
       "malformed"},
      {"nokey", "a.npy", npy("{'descr': '<f4', 'shape': (4,), }", f4), "missing"},
      {"extrakey", "a.npy",
       npy("{'descr': '<f4', 'fortran_order': False, 'shape': (4,), 'x': 1}", f4), "key"},
      {"tiny", "a.npy", "\x93NUM", "magic"},
      {"headerlen", "a.npy", std::string("\x93NUMPY\x01\x00\xff\x7f{", 11), "truncated"},
      {"notnpy", "readme.txt", "hello", "not a .npy"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = (tmp / (c.name + ".npz")).string();
    writeZip(path, {{c.entry, c.content}});
    expectRejected(path, c.fragment);
  }
}

}  // namespace
}  // namespace semfuse::io
