// The real NYU Depth V2 frame with SSCNet's ground truth (../shared/data/nyu-0001): every number
// checked here is one its README states.
#include "io/nyu_sscnet.h"

#include "common/test_data.h"
#include "core/palette.h"
#include "io/dataset_reader.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

namespace semfuse::io {
namespace {

TEST(NyuSscnetRealData, ReadsTheFrameTheLabelsAndTheGroundTruthVolume) {
  SEMFUSE_REQUIRE_DATA("nyu-0001");
  const std::string dir = test::sharedData("nyu-0001").string();
  EXPECT_EQ(detectDatasetFormat(dir), DatasetFormat::kNyuSscnet);
  const core::Dataset d = openDataset(dir);
  EXPECT_EQ(d.labels.classes, core::sscnetClasses());
  ASSERT_EQ(d.sensors.size(), 1u);
  const core::SensorStream& s = d.sensors[0];
  ASSERT_EQ(s.size(), 1u);
  const core::PinholeIntrinsics& k = s.info().intrinsics;
  EXPECT_NEAR(k.fx, 518.8579, 1e-3);
  EXPECT_NEAR(k.fy, 519.4696, 1e-3);
  EXPECT_NEAR(k.cx, 325.5824, 1e-3);
  EXPECT_NEAR(k.cy, 253.7362, 1e-3);
  EXPECT_NEAR(s.pose(0).translation().z(), 1.179, 1e-3);  // the camera centre is 1.18 m above the floor

  const core::Frame f = s.load(0);
  int valid = 0;
  float lo = 1e9f, hi = 0.f;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u)
      if (const float z = f.depth_m(u, v); z > 0) ++valid, lo = std::min(lo, z), hi = std::max(hi, z);
  EXPECT_EQ(valid, 265189);
  EXPECT_NEAR(lo, 1.215, 1e-3);
  EXPECT_NEAR(hi, 3.703, 1e-3);
  // The frame holds the 13-class ids 0, 3, 4, 5, 6, 7, 10, 12: void, ceiling, chair, floor,
  // furniture, objects, table, wall — mapped to the SSCNet-11 indices (id − 1).
  std::set<uint16_t> present;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) present.insert(f.labels(u, v));
  EXPECT_EQ(present, (std::set<uint16_t>{0, 1, 2, 4, 7, 9, 10, core::kNoLabel}));

  ASSERT_TRUE(d.ground_truth.has_value());
  const core::LabelVolume& gt = *d.ground_truth;
  EXPECT_EQ(gt.grid.dims, Eigen::Vector3i(240, 240, 144));
  EXPECT_DOUBLE_EQ(gt.grid.voxel_size_m, 0.02);
  EXPECT_NEAR(gt.grid.origin_m.x(), -1.545918, 1e-6);
  std::map<int, int64_t> counts;
  for (uint8_t l : gt.labels) ++counts[l];
  EXPECT_EQ(counts[d.labels.freeLabel()], 1558348);  // SSCNet's 0 (empty)
  EXPECT_EQ(counts[core::kUnknownLabel], 6470381);  // 255: outside the room
  EXPECT_EQ(counts[0], 10791);                      // ceiling
  EXPECT_EQ(counts[1], 8803);                       // floor
  EXPECT_EQ(counts[2], 35784);                      // wall
  EXPECT_EQ(counts[9], 130787);                     // furniture
  EXPECT_EQ(counts[10], 54803);                     // objects
}

TEST(NyuSscnet, TheClassMapIsTheOnePublished) {
  // 13-class ids → SSCNet-11 ids, e.g. books and picture → objects, tv → tvs, void → ignore.
  EXPECT_EQ(kNyu13ToSscnet11[0], 255);
  EXPECT_EQ(kNyu13ToSscnet11[2], 11);
  EXPECT_EQ(kNyu13ToSscnet11[8], 11);
  EXPECT_EQ(kNyu13ToSscnet11[11], 9);
  EXPECT_EQ(kNyu13ToSscnet11[12], 3);
  for (size_t i = 1; i < kNyu13ToSscnet11.size(); ++i) EXPECT_LE(kNyu13ToSscnet11[i], 11) << i;
}

}  // namespace
}  // namespace semfuse::io
