#include "core/label_set.h"
#include "core/scene_volumes.h"

#include <gtest/gtest.h>

namespace semfuse::core {
namespace {

TEST(LabelSet, FreeSpaceIsTheLastLabelAndMismatchesAreDescribed) {
  const LabelSet s{{"wall", "chair"}};
  EXPECT_EQ(s.numLabels(), 3);
  EXPECT_EQ(s.freeLabel(), 2);
  EXPECT_EQ(s.name(1), "chair");
  EXPECT_EQ(s.name(2), "free");
  EXPECT_EQ(s.mismatch(s), "");
  EXPECT_EQ(s.mismatch(LabelSet{{"occupied"}}), "K = 3 labels against K = 2");
  EXPECT_EQ(s.mismatch(LabelSet{{"wall", "sofa"}}), "class 1 is 'chair' against 'sofa'");
  EXPECT_NE(s, (LabelSet{{"wall", "sofa"}}));
}

TEST(SceneVolumes, ObservedCountsAndSizeChecks) {
  SceneVolumes s;
  s.grid.dims = {3, 1, 1};
  s.labels.classes = {"wall"};
  s.sensors.push_back(SensorVolumes::unobserved("a", s.grid, 2, false));
  s.sensors.push_back(SensorVolumes::unobserved("b", s.grid, 2, true));
  s.sensors[0].count = {0, 2, 0};
  s.sensors[1].count = {0, 1, 3};
  EXPECT_EQ(s.observed(), (std::vector<uint8_t>{0, 1, 1}));
  EXPECT_EQ(s.totalCount(), (std::vector<float>{0, 3, 3}));
  EXPECT_EQ(s.findSensor("b"), 1);
  EXPECT_EQ(s.findSensor("c"), -1);
  EXPECT_NO_THROW(s.validate());
  s.sensors[1].features.pop_back();
  EXPECT_THROW(s.validate(), std::invalid_argument);
  s.sensors[1].features.clear();  // no features is fine
  s.sensors[0].data_term.resize(4);
  EXPECT_THROW(s.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace semfuse::core
