#include "fusion/semantic_tsdf_integrator.h"

#include "fusion/internal/block_culling.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace semfuse::fusion {

namespace {


/// How a frame supplies the per-pixel label distribution p_l (docs/method.md §3).
enum class LabelSource { kUniform, kOneHot, kProbabilities };

struct FrameView {
  const float* depth;
  int width, height;
  float fx, fy, cx, cy;
  float min_depth, max_depth;
  Eigen::Matrix3f R;  // world → camera
  Eigen::Vector3f t;
  const uint16_t* labels;  // kOneHot
  const float* probs;      // kProbabilities, K−1 channels
};

struct VolumeView {
  float* data_term;  // null for plain TSDF
  uint32_t* count;
  float* tsdf;  // null without TSDF output
  float* weight;
  int K;
  float band;
  float inv_band;
  float free_cost;
};

/// Updates the voxels of one block. Templated on the label source and on whether a semantic
/// volume is present so that the per-voxel branch disappears from the inner loop.
template <LabelSource kSource, bool kSemantic, bool kTsdf>
int64_t integrateBlock(const core::Grid& grid, const FrameView& f, const VolumeView& vol,
                       const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) {
  const float vs = static_cast<float>(grid.voxel_size_m);
  const Eigen::Vector3f step_x = f.R.col(0) * vs;
  const Eigen::Vector3f step_y = f.R.col(1) * vs;
  const Eigen::Vector3f step_z = f.R.col(2) * vs;
  // Camera-frame position of the block's first voxel; rows step from it (no per-row transform).
  const Eigen::Vector3f p_base = f.R * grid.voxelCenter(lo.x(), lo.y(), lo.z()).cast<float>() + f.t;
  const int K = vol.K;
  const int free_label = K - 1;
  const float uniform_p = K > 1 ? 1.f / static_cast<float>(K - 1) : 0.f;
  int64_t updated = 0;
  for (int k = lo.z(); k < hi.z(); ++k) {
    for (int j = lo.y(); j < hi.y(); ++j) {
      Eigen::Vector3f p = p_base + static_cast<float>(j - lo.y()) * step_y +
                          static_cast<float>(k - lo.z()) * step_z;
      int64_t idx = grid.index(lo.x(), j, k);
      for (int i = lo.x(); i < hi.x(); ++i, ++idx, p += step_x) {
        const float z = p.z();
        if (z < f.min_depth) continue;
        const float inv_z = 1.f / z;
        const float uf = f.fx * p.x() * inv_z + f.cx + 0.5f;
        const float vf = f.fy * p.y() * inv_z + f.cy + 0.5f;
        if (!(uf >= 0.f && vf >= 0.f && uf < f.width && vf < f.height)) continue;
        const int pix = static_cast<int>(vf) * f.width + static_cast<int>(uf);
        const float D = f.depth[pix];
        if (!(D >= f.min_depth && D <= f.max_depth)) continue;
        const float sd = D - z;
        if (sd < -vol.band) continue;
        if (sd <= vol.band) {
          if constexpr (kTsdf) {
            const float w = vol.weight[idx];
            vol.tsdf[idx] = (vol.tsdf[idx] * w + sd) / (w + 1.f);
            vol.weight[idx] = w + 1.f;
          }
          if constexpr (kSemantic) {
            float* fv = vol.data_term + idx * K;
            const float s = sd * vol.inv_band;
            if constexpr (kSource == LabelSource::kOneHot) {
              const uint16_t l = f.labels[pix];
              if (l < free_label) {
                fv[l] += s;
              } else {  // pixel without a label: no class preference
                for (int c = 0; c < free_label; ++c) fv[c] += s * uniform_p;
              }
            } else if constexpr (kSource == LabelSource::kProbabilities) {
              const float* pp = f.probs + static_cast<int64_t>(pix) * (K - 1);
              for (int c = 0; c < free_label; ++c) fv[c] += s * pp[c];
            } else {
              for (int c = 0; c < free_label; ++c) fv[c] += s * uniform_p;
            }
          }
        } else if constexpr (kSemantic) {
          vol.data_term[idx * K + free_label] -= vol.free_cost;
        } else {
          continue;  // plain TSDF: free space is not recorded
        }
        if constexpr (kSemantic) ++vol.count[idx];
        ++updated;
      }
    }
  }
  return updated;
}

using BlockFn = int64_t (*)(const core::Grid&, const FrameView&, const VolumeView&,
                            const Eigen::Vector3i&, const Eigen::Vector3i&);

template <LabelSource kSource>
BlockFn selectBlockFn(bool semantic, bool tsdf) {
  if (semantic && tsdf) return integrateBlock<kSource, true, true>;
  if (semantic) return integrateBlock<kSource, true, false>;
  return integrateBlock<kSource, false, true>;
}

}  // namespace

SemanticTsdfIntegrator::SemanticTsdfIntegrator(const IntegratorOptions& options)
    : options_(options) {
  if (!(options_.band_voxels > 0))
    throw std::invalid_argument("IntegratorOptions: band must be positive");
  if (options_.max_depth_m < 0 || options_.min_depth_m < 0)
    throw std::invalid_argument("IntegratorOptions: depth limits must be non-negative");
}

IntegrationStats SemanticTsdfIntegrator::integrate(const core::Frame& frame,
                                                   const core::PinholeIntrinsics& intrinsics,
                                                   core::SemanticVolume* semantic,
                                                   core::TsdfVolume* tsdf) const {
  const char* fn = "SemanticTsdfIntegrator::integrate";
  if (!semantic && !tsdf) throw std::invalid_argument(std::string(fn) + ": no output volume");
  if (semantic && tsdf && !(semantic->grid == tsdf->grid))
    throw std::invalid_argument(std::string(fn) + ": semantic and TSDF volumes differ in grid");
  const core::Grid& grid = semantic ? semantic->grid : tsdf->grid;
  if (frame.depth_m.width() != intrinsics.width || frame.depth_m.height() != intrinsics.height)
    throw std::invalid_argument(std::string(fn) + ": depth image is " +
                                std::to_string(frame.depth_m.width()) + "x" +
                                std::to_string(frame.depth_m.height()) + " but the intrinsics are " +
                                std::to_string(intrinsics.width) + "x" +
                                std::to_string(intrinsics.height));
  const int K = semantic ? semantic->num_labels : 0;
  if (semantic && K < 2) throw std::invalid_argument(std::string(fn) + ": need K >= 2 labels");

  LabelSource source = LabelSource::kUniform;
  if (semantic && !frame.label_probs.empty()) {
    if (frame.label_probs.channels() != K - 1)
      throw std::invalid_argument(std::string(fn) + ": label probabilities have " +
                                  std::to_string(frame.label_probs.channels()) +
                                  " channels, expected K-1 = " + std::to_string(K - 1));
    source = LabelSource::kProbabilities;
  } else if (semantic && !frame.labels.empty()) {
    for (uint16_t l : frame.labels.storage())
      if (l != core::kNoLabel && l >= K - 1)
        throw std::invalid_argument(std::string(fn) + ": label image holds class " +
                                    std::to_string(l) + " but the dataset has only " +
                                    std::to_string(K - 1) + " classes");
    source = LabelSource::kOneHot;
  }

  const float band = static_cast<float>(bandMetres(grid.voxel_size_m));
  const float max_depth = options_.max_depth_m > 0 ? static_cast<float>(options_.max_depth_m)
                                                   : std::numeric_limits<float>::max();
  const float min_depth = static_cast<float>(std::max(options_.min_depth_m, 1e-6));

  const core::RigidTransform T_camera_world = frame.T_world_camera.inverse();
  FrameView f{frame.depth_m.data(),
              frame.depth_m.width(),
              frame.depth_m.height(),
              static_cast<float>(intrinsics.fx),
              static_cast<float>(intrinsics.fy),
              static_cast<float>(intrinsics.cx),
              static_cast<float>(intrinsics.cy),
              min_depth,
              max_depth,
              T_camera_world.rotation().cast<float>(),
              T_camera_world.translation().cast<float>(),
              frame.labels.empty() ? nullptr : frame.labels.data(),
              frame.label_probs.empty() ? nullptr : frame.label_probs.data()};
  VolumeView vol{semantic ? semantic->data_term.data() : nullptr,
                 semantic ? semantic->count.data() : nullptr,
                 tsdf ? tsdf->tsdf.data() : nullptr,
                 tsdf ? tsdf->weight.data() : nullptr,
                 K,
                 band,
                 1.f / band,
                 options_.free_space_cost};

  BlockFn block_fn = nullptr;
  switch (source) {
    case LabelSource::kUniform: block_fn = selectBlockFn<LabelSource::kUniform>(semantic, tsdf); break;
    case LabelSource::kOneHot: block_fn = selectBlockFn<LabelSource::kOneHot>(semantic, tsdf); break;
    case LabelSource::kProbabilities:
      block_fn = selectBlockFn<LabelSource::kProbabilities>(semantic, tsdf);
      break;
  }

  const internal::BlockCuller culler(grid, frame.depth_m, intrinsics, T_camera_world, band,
                                     min_depth, max_depth, /*need_free=*/semantic != nullptr);
  const int64_t num_blocks = culler.numBlocks();
  int64_t processed = 0, visited = 0, updated = 0;
#pragma omp parallel for schedule(dynamic, 8) reduction(+ : processed, visited, updated)
  for (int64_t b = 0; b < num_blocks; ++b) {
    processed += culler.visitBlock(b, [&](const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) {
      visited += int64_t(hi.x() - lo.x()) * (hi.y() - lo.y()) * (hi.z() - lo.z());
      updated += block_fn(grid, f, vol, lo, hi);
    });
  }
  return {num_blocks, processed, visited, updated};
}

}  // namespace semfuse::fusion
