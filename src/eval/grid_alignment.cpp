#include "eval/grid_alignment.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace semfuse::eval {

template <typename T>
std::vector<T> resampleToGrid(const std::vector<T>& src, const core::Grid& from, const core::Grid& to,
                              T fill) {
  if (std::abs(from.voxel_size_m - to.voxel_size_m) > 1e-9 * to.voxel_size_m)
    throw std::invalid_argument("prediction voxel size " + std::to_string(from.voxel_size_m) +
                                " m differs from the ground truth's " +
                                std::to_string(to.voxel_size_m) + " m; fuse at the same --voxel-size");
  std::vector<T> out(static_cast<size_t>(to.numVoxels()), fill);
  const Eigen::Vector3d shift = (to.origin_m - from.origin_m) / to.voxel_size_m;
  const Eigen::Vector3i off = shift.array().round().cast<int>();
  for (int k = 0; k < to.dims.z(); ++k)
    for (int j = 0; j < to.dims.y(); ++j)
      for (int i = 0; i < to.dims.x(); ++i) {
        const int a = i + off.x(), b = j + off.y(), c = k + off.z();
        if (from.contains(a, b, c)) out[to.index(i, j, k)] = src[from.index(a, b, c)];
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
