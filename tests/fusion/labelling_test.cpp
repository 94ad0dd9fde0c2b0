#include "fusion/labelling.h"

#include <gtest/gtest.h>

#include <cstring>

namespace semfuse::fusion {
namespace {

core::Grid lineGrid(int n) {
  core::Grid g;
  g.dims = {n, 1, 1};
  g.voxel_size_m = 0.1;
  return g;
}

TEST(Labelling, UniformDataTermAveragesObservingSensorsOnly) {
  const core::Grid g = lineGrid(3);
  core::SemanticVolume a(g, 2), b(g, 2);
  // Voxel 0: a saw it twice (sum −1, −0.4 → mean −0.5, −0.2); b never.
  a.data_term[0] = -1.0f; a.data_term[1] = -0.4f; a.count[0] = 2;
  // Voxel 1: both saw it once.
  a.data_term[2] = 0.2f; a.count[1] = 1;
  b.data_term[2] = -0.6f; b.data_term[3] = -0.5f; b.count[1] = 1;
  const auto f = uniformDataTerm({&a, &b});
  EXPECT_FLOAT_EQ(f[0], -0.5f);
  EXPECT_FLOAT_EQ(f[1], -0.2f);
  EXPECT_FLOAT_EQ(f[2], -0.2f);   // (0.2 − 0.6) / 2
  EXPECT_FLOAT_EQ(f[3], -0.25f);  // (0 − 0.5) / 2
  EXPECT_FLOAT_EQ(f[4], 0.f);     // voxel 2 unobserved
  EXPECT_EQ(observedMask({&a, &b}), (std::vector<uint8_t>{1, 1, 0}));
}

TEST(Labelling, OneSensorsUniformDataTermIsItsNormalisedDataTermBitForBit) {
  // `fuse` writes one array for both when there is one sensor, so they must agree exactly.
  const core::Grid g = lineGrid(5);
  core::SemanticVolume a(g, 3);
  const uint32_t counts[] = {0, 1, 3, 7, 1000};
  for (int v = 0; v < 5; ++v) {
    a.count[v] = counts[v];
    for (int l = 0; l < 3; ++l) a.data_term[v * 3 + l] = v == 0 ? 0.f : 0.1f * float(l + 1) - 0.37f * float(v) + 1e-3f;
  }
  const std::vector<float> fused = uniformDataTerm({&a});
  const std::vector<float> own = a.normalisedDataTerm();
  ASSERT_EQ(fused.size(), own.size());
  EXPECT_EQ(0, std::memcmp(fused.data(), own.data(), own.size() * sizeof(float)));
}

TEST(Labelling, ArgminPicksEvidenceAndFreeWithoutIt) {
  const core::Grid g = lineGrid(4);
  const int K = 3;  // two classes + free
  const std::vector<float> f = {-0.3f, -0.6f, 0.f,   // class 1
                                0.4f, 0.f, 0.f,      // only a positive cost: free
                                0.f, 0.f, -0.5f,     // free evidence
                                0.f, 0.f, 0.f};      // unobserved
  const core::LabelVolume l = argminLabels(f, K, g, {1, 1, 1, 0});
  EXPECT_EQ(l.labels, (std::vector<uint8_t>{1, 2, 2, core::kUnknownLabel}));
}

}  // namespace
}  // namespace semfuse::fusion
