#pragma once
/// @file The per-voxel projection every fusion pass shares: which voxels of a box one depth
/// frame updates (within the band, or free space in front of it) and where they project, 4³
/// voxels at a time. The integrator and the feature extractor both step through it, so they
/// see exactly the same voxels.

#include "core/camera.h"
#include "core/frame.h"
#include "core/pose.h"
#include "core/voxel_blocks.h"
#include "fusion/internal/lane_bits.h"
#include "fusion/semantic_tsdf_integrator.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

namespace semfuse::fusion::internal {

/// The camera and depth image as the projection reads them.
struct ProjectionFrame {
  const float* depth = nullptr;
  int width = 0, height = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  float min_depth = 0, max_depth = 0;  ///< valid depth range, metres
  float band = 0;                       ///< δ, metres
  /// Bit p % 32 of word p / 32: pixel p holds valid depth (DepthTiles::validBits); read only
  /// for boxes in front of the band (projectFreeTile).
  const uint32_t* valid_bits = nullptr;
  Eigen::Matrix3f R = Eigen::Matrix3f::Identity();  ///< world → camera
  Eigen::Vector3f t = Eigen::Vector3f::Zero();
};

/// The valid depth range of `options`, in metres, as the voxel loops and the culling read it.
inline float minDepth(const IntegratorOptions& options) { return static_cast<float>(std::max(options.min_depth_m, 1e-6)); }
inline float maxDepth(const IntegratorOptions& options) {
  return options.max_depth_m > 0 ? static_cast<float>(options.max_depth_m) : std::numeric_limits<float>::max();
}

/// The projection of `frame` (its depth image already checked to be K's size) for voxels of
/// `voxel_size_m`, with the depth limits and band of `options`.
inline ProjectionFrame projectionFrame(const core::Frame& frame, const core::PinholeIntrinsics& K,
                                       const core::RigidTransform& T_camera_world, double voxel_size_m,
                                       const IntegratorOptions& options) {
  ProjectionFrame f;
  f.depth = frame.depth_m.data();
  f.width = frame.depth_m.width();
  f.height = frame.depth_m.height();
  f.fx = static_cast<float>(K.fx);
  f.fy = static_cast<float>(K.fy);
  f.cx = static_cast<float>(K.cx);
  f.cy = static_cast<float>(K.cy);
  f.min_depth = minDepth(options);
  f.max_depth = maxDepth(options);
  f.band = static_cast<float>(options.band_voxels * voxel_size_m);
  f.R = T_camera_world.rotation().cast<float>();
  f.t = T_camera_world.translation().cast<float>();
  return f;
}

/// One 4³ tile of a box, projected. Lane v is voxel (v & 3, (v >> 2) & 3, v >> 4) of the tile.
struct TileSamples {
  /// A block tile: the voxels a block stores contiguously (core::blockVoxelIndex), which its
  /// whole-vector updates rely on.
  static constexpr int kSide = core::kBlockTileSide;
  static constexpr int kLanes = kSide * kSide * kSide;
  uint64_t band = 0;  ///< lanes with |D − z| ≤ δ
  uint64_t free = 0;  ///< lanes with D − z > δ: free space in front of the surface
  /// The same per lane, a byte each (bit 0: band, bit 1: free), for whole-vector updates.
  alignas(64) uint8_t kind[kLanes];
  // Valid for the lanes in `band` or `free`:
  alignas(64) float z[kLanes];      ///< the voxel's depth in the camera
  alignas(64) float depth[kLanes];  ///< D, the measured depth at its pixel
  alignas(64) float sd[kLanes];     ///< D − z
  alignas(64) float u[kLanes];      ///< its image position + 0.5 (pixel = floor)
  alignas(64) float v[kLanes];
  alignas(64) int32_t pix[kLanes];  ///< its pixel, row-major
};

/// Steps through the 64 lanes of a tile (n ≤ 4 per axis) whose first voxel is at camera
/// position p0 and calls lane(l, z, u, v, pix, inside): the voxel's depth, its image position
/// + 0.5 (pixel = floor; 0 outside the image), its pixel (row-major; 0 outside) and whether it
/// lies in the box, past the near limit and inside the image. Every projection of a voxel goes
/// through here, so that all of them pick the same pixel.
template <typename Lane>
inline void projectLanes(const ProjectionFrame& f, const Eigen::Vector3f& p0, const Eigen::Vector3f& step_x,
                         const Eigen::Vector3f& step_y, const Eigen::Vector3f& step_z, const Eigen::Vector3i& n,
                         Lane&& lane) {
  // Locals, not f's members: the compiler cannot otherwise prove that the caller's stores
  // leave them unchanged.
  const float fx = f.fx, fy = f.fy, cx = f.cx + 0.5f, cy = f.cy + 0.5f;
  const float width = static_cast<float>(f.width), height = static_cast<float>(f.height);
  const int stride = f.width;
  const float min_depth = f.min_depth;
  const int nx = n.x(), ny = n.y(), nz = n.z();
#pragma omp simd
  for (int l = 0; l < TileSamples::kLanes; ++l) {
    const int i = l & 3, j = (l >> 2) & 3, k = l >> 4;
    const float fi = static_cast<float>(i), fj = static_cast<float>(j), fk = static_cast<float>(k);
    // Fused multiply-adds spelled out: left to the compiler's contraction, the same expression
    // rounds differently in different loops, and a voxel would pick a different pixel in the
    // two projections.
    const float x = std::fma(fk, step_z.x(), std::fma(fj, step_y.x(), std::fma(fi, step_x.x(), p0.x())));
    const float y = std::fma(fk, step_z.y(), std::fma(fj, step_y.y(), std::fma(fi, step_x.y(), p0.y())));
    const float z = std::fma(fk, step_z.z(), std::fma(fj, step_y.z(), std::fma(fi, step_x.z(), p0.z())));
    const float inv_z = 1.f / z;
    const float uf = std::fma(fx * x, inv_z, cx);
    const float vf = std::fma(fy * y, inv_z, cy);
    // `&`, not `&&`: short-circuit evaluation is control flow, which stops the vectoriser.
    const bool inside = (i < nx) & (j < ny) & (k < nz) & (z >= min_depth) & (uf >= 0.f) & (vf >= 0.f) &
                        (uf < width) & (vf < height);
    // Outside the image the lane reads pixel 0 (clamped first: converting an out-of-range float
    // is undefined) and is dropped by the caller.
    const float uc = inside ? uf : 0.f, vc = inside ? vf : 0.f;
    lane(l, z, uc, vc, static_cast<int>(vc) * stride + static_cast<int>(uc), inside);
  }
}

/// Bit `bit` of each of the 64 flag bytes, as a lane mask.
inline uint64_t laneMask(const uint8_t* flags, int bit) {
  uint64_t mask = 0;
  for (int g = 0; g < TileSamples::kLanes / 8; ++g) {
    uint64_t bytes;
    std::memcpy(&bytes, flags + 8 * g, sizeof bytes);
    mask |= uint64_t(packFlags(bytes >> bit)) << (8 * g);
  }
  return mask;
}

/// Projects the voxels of a tile (n ≤ 4 per axis) whose first voxel is at camera position p0.
/// Every lane is computed without branches, so that the loops vectorise and the depth reads of
/// all 64 voxels are in flight at once (a scalar loop stalls on each in turn). Inlined into the
/// tile loop, whose callers read only some of the samples (GCC otherwise calls it).
[[gnu::always_inline]] inline void projectTile(const ProjectionFrame& f, const Eigen::Vector3f& p0, const Eigen::Vector3f& step_x,
                        const Eigen::Vector3f& step_y, const Eigen::Vector3f& step_z, const Eigen::Vector3i& n,
                        TileSamples* t) {
  const float min_depth = f.min_depth, max_depth = f.max_depth, band = f.band;
  const float* depth = f.depth;
  alignas(64) uint8_t in_image[TileSamples::kLanes];
  // Three loops, not one: in one, GCC turns the depth read into a masked gather, which it
  // cannot vectorise.
  projectLanes(f, p0, step_x, step_y, step_z, n, [&](int l, float z, float u, float v, int pix, bool inside) {
    t->z[l] = z;
    t->u[l] = u;
    t->v[l] = v;
    t->pix[l] = pix;
    in_image[l] = inside;
  });
#pragma omp simd
  for (int l = 0; l < TileSamples::kLanes; ++l) t->depth[l] = depth[t->pix[l]];
#pragma omp simd
  for (int l = 0; l < TileSamples::kLanes; ++l) {
    const float D = t->depth[l];
    const float sd = D - t->z[l];
    const bool updated = in_image[l] & (D >= min_depth) & (D <= max_depth) & (sd >= -band);
    t->sd[l] = sd;
    t->kind[l] = static_cast<uint8_t>(updated ? (sd <= band ? 1 : 2) : 0);
  }
  t->band = laneMask(t->kind, 0);
  t->free = laneMask(t->kind, 1);
}

/// A tile of a box in front of the band (BlockCuller::Update::kFrontOfBand): every voxel whose
/// pixel holds valid depth is free space, so only the pixel and its validity bit are read.
struct FreeTile {
  uint64_t band = 0;  ///< always empty
  uint64_t free = 0;  ///< lanes in the image on valid depth
  /// As TileSamples::kind: 2 (free) or 0 per lane.
  alignas(64) uint8_t kind[TileSamples::kLanes];
};

/// The free lanes of such a tile: the same pixels as projectTile, validity from the frame's bit
/// mask (DepthTiles::validBits, a few tens of kB that stay in cache where the depth image does not).
inline void projectFreeTile(const ProjectionFrame& f, const Eigen::Vector3f& p0, const Eigen::Vector3f& step_x,
                            const Eigen::Vector3f& step_y, const Eigen::Vector3f& step_z, const Eigen::Vector3i& n,
                            FreeTile* t) {
  const uint32_t* valid = f.valid_bits;
  alignas(64) int32_t pix[TileSamples::kLanes];
  alignas(64) uint8_t in_image[TileSamples::kLanes];
  projectLanes(f, p0, step_x, step_y, step_z, n, [&](int l, float, float, float, int p, bool inside) {
    pix[l] = p;
    in_image[l] = inside;
  });
#pragma omp simd
  for (int l = 0; l < TileSamples::kLanes; ++l)
    t->kind[l] = static_cast<uint8_t>((in_image[l] & (valid[pix[l] >> 5] >> (pix[l] & 31))) << 1);
  t->free = laneMask(t->kind, 1);
}

/// Where a tile's lanes are stored: the layout's index of lane v.
struct TileIndex {
  int64_t first, row, slice;
  /// Lanes of each row inside the box: 4, except in the last tile of a dense grid whose x size
  /// is not a multiple of 4, where the row's other storage slots are other voxels' (the next
  /// row's, or past the grid's end).
  int width = 4;
  int64_t operator()(int lane) const { return first + (lane & 3) + ((lane >> 2) & 3) * row + (lane >> 4) * slice; }
};

/// Calls visit(index, samples) for each 4³ tile of the box [lo, hi) (the layout's voxel
/// coordinates; `vol` gives voxel centres, center(i, j, k), and storage, rowStart(i, j, k)) that
/// has lanes to update. `Tile` is TileSamples (projectTile) or FreeTile (projectFreeTile).
template <typename Tile = TileSamples, typename Layout, typename Visit>
void forEachTile(const Layout& vol, const ProjectionFrame& f, const Eigen::Vector3i& lo, const Eigen::Vector3i& hi,
                 Visit&& visit) {
  constexpr int kSide = TileSamples::kSide;
  const float vs = static_cast<float>((vol.center(1, 0, 0) - vol.center(0, 0, 0)).x());
  const Eigen::Vector3f step_x = f.R.col(0) * vs;
  const Eigen::Vector3f step_y = f.R.col(1) * vs;
  const Eigen::Vector3f step_z = f.R.col(2) * vs;
  const int64_t origin = vol.rowStart(lo.x(), lo.y(), lo.z());
  const int64_t row = vol.rowStart(lo.x(), lo.y() + 1, lo.z()) - origin;
  const int64_t slice = vol.rowStart(lo.x(), lo.y(), lo.z() + 1) - origin;
  Tile t;
  for (int k = lo.z(); k < hi.z(); k += kSide)
    for (int j = lo.y(); j < hi.y(); j += kSide)
      for (int i = lo.x(); i < hi.x(); i += kSide) {
        const Eigen::Vector3i n(std::min(kSide, hi.x() - i), std::min(kSide, hi.y() - j), std::min(kSide, hi.z() - k));
        // Camera-frame position of the tile's first voxel, its voxels stepped from it (no
        // per-voxel transform). Transformed per tile, not stepped from the box's corner, so that
        // a voxel's single-precision projection does not depend on the box it is visited in.
        const Eigen::Vector3f p0 = f.R * vol.center(i, j, k).template cast<float>() + f.t;
        if constexpr (std::is_same_v<Tile, FreeTile>)
          projectFreeTile(f, p0, step_x, step_y, step_z, n, &t);
        else
          projectTile(f, p0, step_x, step_y, step_z, n, &t);
        if (t.band | t.free) visit(TileIndex{vol.rowStart(i, j, k), row, slice, n.x()}, t);
      }
}

}  // namespace semfuse::fusion::internal
