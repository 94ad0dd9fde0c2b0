#include "sim/internal/label_vote.h"

#include "core/label_volume.h"

namespace semfuse::sim::internal {

VoxelVote voteSamples(const std::array<uint16_t, 256>& counts, int samples, uint8_t free_label) {
  VoxelVote vote;
  vote.rescue_class = core::kUnknownLabel;
  int best_score = -1, best_class = -1;
  vote.label = core::kUnknownLabel;
  for (int l = 0; l < int(free_label); ++l) {
    if (counts[l] > best_score) {
      best_score = counts[l];
      best_class = l;
      vote.label = uint8_t(l);
    }
  }
  if (counts[free_label] > best_score) {
    best_score = counts[free_label];
    vote.label = free_label;
  }
  if (counts[core::kUnknownLabel] > best_score) vote.label = core::kUnknownLabel;
  if (vote.label != best_class && best_class >= 0 && 3 * counts[best_class] >= samples) {
    vote.rescue_class = uint8_t(best_class);
    vote.rescue_count = counts[best_class];
  }
  return vote;
}

void rescueThinParts(const core::Grid& grid, const std::vector<uint8_t>& rescue_class,
                     const std::vector<uint16_t>& rescue_count, std::vector<uint8_t>& labels) {
  const std::vector<uint8_t> majority = labels;
  const int offsets[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
#pragma omp parallel for schedule(static)
  for (int64_t v = 0; v < grid.numVoxels(); ++v) {
    const uint8_t cls = rescue_class[size_t(v)];
    if (cls == core::kUnknownLabel) continue;
    const Eigen::Vector3i c = grid.coords(v);
    bool keep = true;
    for (const auto& o : offsets) {
      const int a = c.x() + o[0], b = c.y() + o[1], e = c.z() + o[2];
      if (!grid.contains(a, b, e)) continue;
      const size_t nb = size_t(grid.index(a, b, e));
      if (majority[nb] == cls) keep = false;
      if (rescue_class[nb] == cls && rescue_count[nb] > rescue_count[size_t(v)]) keep = false;
    }
    if (keep) labels[size_t(v)] = cls;
  }
}

}  // namespace semfuse::sim::internal
