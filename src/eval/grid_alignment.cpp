#include "eval/grid_alignment.h"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace semfuse::eval {

template <typename T>
std::vector<T> resampleToGrid(const std::vector<T>& src, const core::Grid& from, const core::Grid& to,
                              T fill) {
  if (!(from.voxel_size_m > 0) || !(to.voxel_size_m > 0))
    throw std::invalid_argument("resampleToGrid: voxel sizes must be positive");
  if (src.size() != static_cast<size_t>(from.numVoxels()))
    throw std::invalid_argument("resampleToGrid: " + std::to_string(src.size()) + " values for " +
                                std::to_string(from.numVoxels()) + " voxels");
  // Per axis, the `from` voxel nearest to each `to` voxel's centre (−1: outside). With equal
  // voxel sizes this is one whole-voxel shift of the origin.
  std::array<std::vector<int>, 3> index;
  for (int a = 0; a < 3; ++a) {
    index[a].resize(static_cast<size_t>(to.dims[a]));
    for (int i = 0; i < to.dims[a]; ++i) {
      const double centre = to.origin_m[a] + to.voxel_size_m * i;
      const int j = static_cast<int>(std::lround((centre - from.origin_m[a]) / from.voxel_size_m));
      index[a][static_cast<size_t>(i)] = j >= 0 && j < from.dims[a] ? j : -1;
    }
  }
  std::vector<T> out(static_cast<size_t>(to.numVoxels()), fill);
  for (int k = 0; k < to.dims.z(); ++k) {
    const int c = index[2][static_cast<size_t>(k)];
    if (c < 0) continue;
    for (int j = 0; j < to.dims.y(); ++j) {
      const int b = index[1][static_cast<size_t>(j)];
      if (b < 0) continue;
      for (int i = 0; i < to.dims.x(); ++i) {
        const int a = index[0][static_cast<size_t>(i)];
        if (a >= 0) out[static_cast<size_t>(to.index(i, j, k))] = src[static_cast<size_t>(from.index(a, b, c))];
      }
    }
  }
  return out;
}

template std::vector<uint8_t> resampleToGrid(const std::vector<uint8_t>&, const core::Grid&,
                                             const core::Grid&, uint8_t);

core::LabelVolume occupancy(const core::LabelVolume& v, int free_label) {
  core::LabelVolume occ(v.grid, 1);
  for (size_t i = 0; i < v.labels.size(); ++i) occ.labels[i] = v.labels[i] < free_label ? 0 : 1;
  return occ;
}

}  // namespace semfuse::eval
