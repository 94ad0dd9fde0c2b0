#include "core/dataset.h"

#include <gtest/gtest.h>

namespace semfuse::core {
namespace {

Dataset labelledDataset() {
  Dataset ds;
  ds.name = "two-classes";
  ds.labels.classes = {"wall", "chair"};  // free = 2
  Grid g;
  g.dims = {2, 2, 1};
  LabelVolume gt(g);
  gt.labels = {0, 1, 2, kUnknownLabel};
  ds.ground_truth = gt;
  ds.ground_truth_visible = {1, 1, 0, 0};
  SensorInfo info;
  info.name = "cam";
  info.intrinsics = {2, 2, 0.5, 0.5, 2, 2};
  const RigidTransform pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 2, 3));
  ds.sensors.emplace_back(info, std::vector<double>{0.5}, std::vector<RigidTransform>{pose}, [pose](size_t) {
    Frame f;
    f.T_world_camera = pose;
    f.depth_m = DepthImage(2, 2, 1, 1.5f);
    f.labels = LabelImage(2, 2, 1, 1);
    f.label_probs = Image<float>(2, 2, 2, 0.5f);
    return f;
  });
  return ds;
}

TEST(DatasetTest, GeometryOnlyMergesTheClassesAndDropsTheFramesLabels) {
  const Dataset ds = geometryOnly(labelledDataset());
  EXPECT_EQ(ds.labels.classes, std::vector<std::string>{"occupied"});
  EXPECT_EQ(ds.ground_truth->labels, (std::vector<uint8_t>{0, 0, 1, kUnknownLabel}));
  EXPECT_EQ(ds.ground_truth_visible, (std::vector<uint8_t>{1, 1, 0, 0}));
  ASSERT_EQ(ds.sensors.size(), 1u);
  const SensorStream& s = ds.sensors[0];
  EXPECT_EQ(s.size(), 1u);
  EXPECT_EQ(s.timestamp(0), 0.5);
  EXPECT_EQ(s.pose(0).translation(), Eigen::Vector3d(1, 2, 3));
  const Frame f = s.load(0);
  EXPECT_TRUE(f.labels.empty());
  EXPECT_TRUE(f.label_probs.empty());
  EXPECT_EQ(f.depth_m(1, 1), 1.5f);
  // The original keeps its labels: the transform copies.
  EXPECT_FALSE(labelledDataset().sensors[0].load(0).labels.empty());
}

}  // namespace
}  // namespace semfuse::core
