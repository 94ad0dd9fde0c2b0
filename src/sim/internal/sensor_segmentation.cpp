// Realistic 2D segmentation errors (docs/method.md §8): what a semantic segmentation network gets
// wrong is mostly where classes meet (boundaries a few pixels off, uncertain pixels) and,
// occasionally, whole parts of an object given a wrong class.

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/frame.h"
#include "sim/internal/sensor_noise.h"

#include "core/random.h"

namespace semfuse::sim::internal {

core::LabelImage corruptSegmentation(const core::LabelImage& truth, int num_classes,
                                     std::mt19937_64& rng, const SegmentationNoise& noise) {
  const int w = truth.width(), h = truth.height();
  core::LabelImage out = truth;
  if (truth.empty()) return out;
  Random random(rng);

  // Boundary shift. Per cell: how far (1..max px) and whether boundary pixels go unlabelled;
  // per cell and class pair: which class wins (grows into the other). The winner being a
  // property of the pair, not of the pixel, makes it a shift (one side dilates, the other
  // erodes), not a swap.
  const int cell = std::max(1, noise.cell_px);
  const int ncu = (w + cell - 1) / cell, ncv = (h + cell - 1) / cell;
  std::vector<int> shift(static_cast<size_t>(ncu) * ncv);
  std::vector<uint8_t> unlabelled(shift.size());
  for (size_t c = 0; c < shift.size(); ++c) {
    shift[c] = random.uniformInt(1, std::max(1, noise.max_boundary_shift_px));
    unlabelled[c] = random.bernoulli(noise.unlabelled_band_p);
  }
  const uint64_t salt = rng();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const uint16_t a = truth(u, v);
      if (a == core::kNoLabel) continue;
      const size_t c = static_cast<size_t>(v / cell) * ncu + u / cell;
      const int r = shift[c];
      int best_d2 = r * r + 1;
      uint16_t best = a;
      for (int dv = -r; dv <= r; ++dv) {
        const int vv = v + dv;
        if (vv < 0 || vv >= h) continue;
        for (int du = -r; du <= r; ++du) {
          const int uu = u + du;
          const int d2 = du * du + dv * dv;
          if (uu < 0 || uu >= w || d2 >= best_d2) continue;
          const uint16_t b = truth(uu, vv);
          if (b == a || b == core::kNoLabel) continue;
          const uint16_t lo = std::min(a, b), hi = std::max(a, b);
          const uint64_t key =
              core::mixSeed(salt ^ (c * 0x100000001B3ull) ^ (static_cast<uint64_t>(lo) << 16) ^ hi);
          if (((key & 1) ? lo : hi) != b) continue;  // a wins this pair here: a stays
          best_d2 = d2;
          best = b;
        }
      }
      if (best != a) out(u, v) = unlabelled[c] ? core::kNoLabel : best;
    }
  }

  // Confusion blobs: an elliptic part of one object labelled as another class.
  if (random.bernoulli(noise.blob_probability)) {
    const int blobs = random.uniformInt(1, std::max(1, noise.max_blobs));
    for (int b = 0; b < blobs; ++b) {
      const int cu = random.uniformInt(0, w - 1), cv = random.uniformInt(0, h - 1);
      const double area = (0.25 + 0.75 * random.uniform()) * noise.max_blob_fraction * w * h;
      const double aspect = std::exp(std::log(2.0) * (2 * random.uniform() - 1));  // 0.5..2
      const double angle = M_PI * random.uniform();
      const int pick = random.uniformInt(0, std::max(0, num_classes - 2));
      const uint16_t source = truth(cu, cv);
      if (source == core::kNoLabel || num_classes < 2) continue;
      const uint16_t target = static_cast<uint16_t>(pick >= source ? pick + 1 : pick);
      if (target >= num_classes) continue;
      const double a = std::sqrt(area / M_PI * aspect), bb = area / (M_PI * a);
      const double ca = std::cos(angle), sa = std::sin(angle);
      const int extent = static_cast<int>(std::ceil(std::max(a, bb)));
      for (int v = std::max(0, cv - extent); v <= std::min(h - 1, cv + extent); ++v) {
        for (int u = std::max(0, cu - extent); u <= std::min(w - 1, cu + extent); ++u) {
          const double x = (u - cu) * ca + (v - cv) * sa, y = -(u - cu) * sa + (v - cv) * ca;
          if ((x * x) / (a * a) + (y * y) / (bb * bb) > 1) continue;
          if (truth(u, v) == source) out(u, v) = target;
        }
      }
    }
  }
  return out;
}

}  // namespace semfuse::sim::internal
