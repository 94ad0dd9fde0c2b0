#pragma once
/// @file The per-sensor semantic data term f_s and observation count n_s (docs/method.md §3).

#include "core/grid.h"

#include <cstdint>
#include <vector>

namespace semfuse::core {

/// K costs per voxel (interleaved, label fastest); free space is the last channel. Negative
/// cost is evidence for a label. `data_term` holds the sum over frames; the sensor's data term
/// proper is the mean, `data_term / max(count, 1)` (normalisedDataTerm), which removes the bias
/// towards sensors with a higher frame rate.
struct SemanticVolume {
  Grid grid;
  int num_labels = 0;
  std::vector<float> data_term;  ///< numVoxels × num_labels, summed over frames
  std::vector<uint32_t> count;   ///< frames that updated the voxel (band or free space)

  SemanticVolume() = default;
  SemanticVolume(const Grid& g, int K)
      : grid(g), num_labels(K), data_term(static_cast<size_t>(g.numVoxels()) * K, 0.f),
        count(static_cast<size_t>(g.numVoxels()), 0u) {}

  /// The mean data term f_s / max(n_s, 1), numVoxels × num_labels.
  std::vector<float> normalisedDataTerm() const;
};

}  // namespace semfuse::core
