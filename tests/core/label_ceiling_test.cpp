#include "core/label_ceiling.h"

#include <gtest/gtest.h>

namespace semfuse::core {
namespace {

TEST(LabelCeiling, IsTheLargestLabelPlusOneIgnoringPixelsWithoutALabel) {
  LabelImage labels(37, 5, 1, kNoLabel);  // not a multiple of any vector width
  EXPECT_EQ(labelCeiling(labels), 0);
  labels(3, 1) = 0;
  EXPECT_EQ(labelCeiling(labels), 1);
  labels(36, 4) = 11;
  labels(0, 0) = 7;
  EXPECT_EQ(labelCeiling(labels), 12);
  labels(20, 2) = 65534;  // the largest real label
  EXPECT_EQ(labelCeiling(labels), 65535);
  EXPECT_EQ(labelCeiling(LabelImage()), 0);
}

}  // namespace
}  // namespace semfuse::core
