#include "core/image.h"

#include <gtest/gtest.h>

#include <cstdint>

namespace semfuse::core {
namespace {

TEST(Image, GeneratedHoldsValueOfEachRowMajorInterleavedIndex) {
  // Element i is value(i): pixel (u, v), channel c at i = (v·width + u)·channels + c.
  const Image<float> im = Image<float>::generated(3, 2, 2, [](size_t i) { return 0.5f * float(i) - 1.f; });
  ASSERT_EQ(im.width(), 3);
  ASSERT_EQ(im.height(), 2);
  ASSERT_EQ(im.channels(), 2);
  ASSERT_EQ(im.size(), 12u);
  for (int v = 0; v < 2; ++v)
    for (int u = 0; u < 3; ++u)
      for (int c = 0; c < 2; ++c) EXPECT_EQ(im(u, v, c), 0.5f * float((v * 3 + u) * 2 + c) - 1.f) << u << v << c;
  EXPECT_EQ(im.row(1)[0], im(0, 1, 0));

  // The same as filling an image of that size element by element; an empty one stays empty.
  Image<uint16_t> filled(640, 480, 1);
  for (size_t i = 0; i < filled.size(); ++i) filled.data()[i] = uint16_t(i * 7919 % 65536);
  const Image<uint16_t> gen = Image<uint16_t>::generated(640, 480, 1, [](size_t i) { return uint16_t(i * 7919 % 65536); });
  EXPECT_EQ(gen.storage(), filled.storage());
  EXPECT_TRUE(Image<float>::generated(0, 5, 1, [](size_t) { return 1.f; }).empty());
}

}  // namespace
}  // namespace semfuse::core
