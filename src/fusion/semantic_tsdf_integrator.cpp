#include "fusion/semantic_tsdf_integrator.h"

#include "core/label_ceiling.h"
#include "core/memory.h"
#include "fusion/internal/block_culling.h"
#include "fusion/internal/tile_projection.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace semfuse::fusion {

namespace {


/// How a frame supplies the per-pixel label distribution p_l (docs/method.md §3).
enum class LabelSource { kUniform, kOneHot, kProbabilities };

struct FrameView {
  internal::ProjectionFrame camera;
  const uint16_t* labels;  // kOneHot
  const float* probs;      // kProbabilities, K−1 channels
};

/// Where a dense grid keeps a voxel's values: index i + nx·(j + ny·k), all K channels stored.
struct DenseLayout {
  static constexpr bool kStoresFree = true;
  static constexpr bool kAttachesSurface = false;
  /// A box's last tile in x may end inside a storage row (grid sizes that are not multiples of 4).
  static constexpr bool kCutRows = true;
  /// A tile's voxels lie in rows of four, `TileIndex::row` apart.
  static constexpr bool kContiguousTiles = false;
  const core::Grid* grid;
  float* data_term;  // null for plain TSDF
  uint32_t* count;
  float* tsdf;  // null without TSDF output
  float* weight;
  float* band = nullptr;  // not kept: the free channel is stored
  int stride;  // K

  Eigen::Vector3d center(int i, int j, int k) const { return grid->voxelCenter(i, j, k); }
  int64_t rowStart(int i, int j, int k) const { return grid->index(i, j, k); }
  /// Where channel c of voxel idx is in data_term: the K channels of a voxel side by side.
  int64_t channel(int64_t idx, int c) const { return idx * stride + c; }
};

/// A block being integrated, for attaching its surface tier when the frame's first band voxel
/// lands in it (most blocks the culling lets through near a surface get none: allocating the
/// tier up front for them cost more than the integration). The free-space lanes seen before
/// that are kept, so that carving them once the tier exists gives the same result as a tier
/// present from the start. A block is at most 8 tiles of 4³.
struct SurfaceTarget {
  core::BlockVolume* volume;
  int32_t slot;
  int pending = 0;
  internal::TileIndex at[8] = {};
  uint64_t free[8] = {};
};

/// Where a voxel block keeps them (core::VoxelBlock): block-local index, the free channel
/// derived from count and weight rather than stored.
struct BlockLayout {
  static constexpr bool kStoresFree = false;
  static constexpr bool kAttachesSurface = true;
  /// A block's rows are whole tiles, all of them this thread's (a crop only leaves lanes out).
  static constexpr bool kCutRows = false;
  /// A tile's 64 voxels are contiguous, lane l at TileIndex::first + l (core::blockVoxelIndex).
  static constexpr bool kContiguousTiles = true;
  const core::VoxelLattice* lattice;
  Eigen::Vector3i first;  // lattice voxel of the block's local (0, 0, 0)
  // The surface tier: null until the block has one.
  float* data_term;  // the K − 1 class sums
  uint32_t* count;
  float* tsdf;
  float* weight;
  float* band;  // band observations, from which the free channel is derived
  SurfaceTarget* target;

  Eigen::Vector3d center(int i, int j, int k) const { return lattice->voxelCenter({i, j, k}); }
  int64_t rowStart(int i, int j, int k) const {
    return core::blockVoxelIndex(i - first.x(), j - first.y(), k - first.z());
  }
  /// Where class sum c of voxel idx is: class-major (core::VoxelBlock), so that the band voxels
  /// of a row that share a label update one cache line.
  int64_t channel(int64_t idx, int c) const { return int64_t(c) * core::kBlockVoxels + idx; }
};

BlockLayout blockLayout(const core::VoxelLattice& lattice, const Eigen::Vector3i& first, const core::VoxelBlock& b,
                        int K, SurfaceTarget* target) {
  float* surface = b.surface.get();
  return {&lattice,
          first,
          surface ? surface + core::VoxelBlock::kClasses : nullptr,
          b.count.get(),
          surface ? surface + core::VoxelBlock::kTsdf : nullptr,
          surface ? surface + core::VoxelBlock::kWeight : nullptr,
          surface ? surface + core::VoxelBlock::kBand : nullptr,
          target};
}

struct BandOptions {
  int K;
  float band;
  float inv_band;
  float free_cost;
  bool carve;
};

/// A whole row of four lanes, as forEachRow passes its width: a compile-time 4.
using WholeRow = std::integral_constant<int, 4>;
template <typename Width>
inline constexpr bool kWholeRow = std::is_same_v<Width, WholeRow>;

template <typename Width, typename Row>
inline void forEachRowOfWidth(const internal::TileIndex& at, uint64_t lanes, Width width, Row& row) {
  for (int r = 0; r < 16; ++r) {
    const uint32_t bits = static_cast<uint32_t>(lanes >> (4 * r)) & 0xFu;
    if (bits) row(bits, at.first + (r & 3) * at.row + (r >> 2) * at.slice, r, width);
  }
}

/// Calls row(bits, first, r, width) for each row r of the tile's 16 rows of four lanes (lanes
/// 4r … 4r + 3, contiguous in every layout) that holds a lane of `lanes`: bit i of `bits` is the
/// row's lane i, `first` the storage index of its first lane, `width` the lanes it may touch:
/// WholeRow, or TileIndex::width where the layout's storage rows can be cut by a box's edge
/// (Layout::kCutRows: the slots after it are other voxels', perhaps another thread's). Most
/// free-space tiles have nearly every lane set, and the per-lane loops spent their time on the
/// bit scans and the index arithmetic, not the updates.
template <typename Layout, typename Row>
inline void forEachRow(const internal::TileIndex& at, uint64_t lanes, Row&& row) {
  if (!Layout::kCutRows || at.width == 4) forEachRowOfWidth(at, lanes, WholeRow{}, row);
  else forEachRowOfWidth(at, lanes, at.width, row);
}

/// Bit i of the row's four bits, as a 0/1 integer and float each: the row-wise updates add
/// them (all four lanes in one vector operation) instead of branching per lane.
struct RowBits {
  uint32_t on[16][4];
  float weight[16][4];
  constexpr RowBits() : on(), weight() {
    for (int b = 0; b < 16; ++b)
      for (int i = 0; i < 4; ++i) {
        on[b][i] = (b >> i) & 1;
        weight[b][i] = static_cast<float>((b >> i) & 1);
      }
  }
};
inline constexpr RowBits kRowBits;

/// IntegratorOptions::carve_free_space: each voxel of `lanes` (a surface block's voxels seen in
/// front of the band) takes the truncated +δ into its TSDF average, four lanes of a row at once.
template <typename Layout>
inline void carveLanes(const Layout& vol, const BandOptions& o, const internal::TileIndex& at, uint64_t lanes) {
  forEachRow<Layout>(at, lanes, [&](uint32_t bits, int64_t first, int, auto width) {
    float* tsdf = vol.tsdf + first;
    float* weight = vol.weight + first;
    const uint32_t* on = kRowBits.on[bits];
    const float* add = kRowBits.weight[bits];
    for (int i = 0; i < width; ++i) {
      const float w = weight[i];
      const float carved = std::fma(tsdf[i], w, o.band) / (w + 1.f);
      tsdf[i] = on[i] ? carved : tsdf[i];
      weight[i] = w + add[i];
    }
  });
}

/// Free-space lanes `free` of the tile at `at`: carved where the block has a surface tier,
/// else remembered until it gets one (SurfaceTarget).
template <typename Layout>
inline void carveFree(const Layout& vol, const BandOptions& o, const internal::TileIndex& at, uint64_t free) {
  if (!o.carve) return;
  if constexpr (Layout::kAttachesSurface) {
    if (!vol.tsdf) {
      SurfaceTarget& t = *vol.target;
      t.at[t.pending] = at;
      t.free[t.pending++] = free;
      return;
    }
  }
  if (!vol.tsdf) return;  // plain semantic fusion: no TSDF to carve
  carveLanes(vol, o, at, free);
}

/// Counts one observation for each lane in `lanes`.
template <typename Layout>
inline void countLanes(const Layout& vol, const internal::TileIndex& at, uint64_t lanes) {
  forEachRow<Layout>(at, lanes, [&](uint32_t bits, int64_t first, int, auto width) {
    if constexpr (kWholeRow<decltype(width)>) {
      // As one four-lane vector (GCC does not vectorise the four-lane loop itself).
      typedef uint32_t Lanes4 __attribute__((vector_size(16)));
      Lanes4 c, on;
      std::memcpy(&c, vol.count + first, sizeof c);
      std::memcpy(&on, kRowBits.on[bits], sizeof on);
      c += on;
      std::memcpy(vol.count + first, &c, sizeof c);
    } else {
      for (int i = 0; i < width; ++i) vol.count[first + i] += kRowBits.on[bits][i];
    }
  });
}

/// Gives the block of `vol` its surface tier and carves the free-space lanes seen before.
inline void attachSurface(BlockLayout* vol, const BandOptions& o) {
  SurfaceTarget& t = *vol->target;
  t.volume->allocateSurface(t.slot);
  *vol = blockLayout(*vol->lattice, vol->first, t.volume->block(t.slot), o.K, &t);
  for (int p = 0; p < t.pending; ++p) carveLanes(*vol, o, t.at[p], t.free[p]);
  t.pending = 0;
}

/// The update of a block's tile (Layout::kContiguousTiles) as whole vectors over its 64
/// contiguous voxels: each voxel with an observation counted (kSemantic); in the band, the TSDF
/// takes its signed distance into its average and the band observation is counted; free space
/// is carved (the truncated +δ, with kSemantic and kTsdf: plain TSDF fusion records none), or
/// remembered while the block has no surface tier (SurfaceTarget). The same arithmetic as the
/// per-lane and per-row updates (DenseLayout) — only all lanes at once, the unobserved ones
/// left as they were: the lane loops spent their time on bit scans, index arithmetic and one
/// division per band voxel. `Tile` is TileSamples or FreeTile (no band lanes, no depth).
template <bool kSemantic, bool kTsdf, typename Tile>
inline void updateBlockTile(const BlockLayout& vol, const BandOptions& o, const internal::TileIndex& at, const Tile& t) {
  constexpr int kLanes = internal::TileSamples::kLanes;
  constexpr bool kHasBand = std::is_same_v<Tile, internal::TileSamples>;
  if constexpr (kSemantic) {
    uint32_t* count = vol.count + at.first;
#pragma omp simd
    for (int l = 0; l < kLanes; ++l) count[l] += t.kind[l] != 0;
  }
  if (!vol.tsdf) {  // no surface tier: no band lane (it would have been attached)
    if constexpr (kSemantic && kTsdf) if (o.carve && t.free) carveFree(vol, o, at, t.free);
    return;
  }
  // Bit 0 of a lane's kind: band; bit 1: free, carved when carving.
  const uint8_t averaged_kinds = kSemantic && kTsdf && o.carve ? 3 : 1;
  if (!kHasBand && averaged_kinds == 1) return;
  float* tsdf = vol.tsdf + at.first;
  float* weight = vol.weight + at.first;
  float* band = vol.band + at.first;
  const float truncated = o.band;
#pragma omp simd
  for (int l = 0; l < kLanes; ++l) {
    const uint8_t kind = t.kind[l];
    const bool in_band = kind & 1;
    if constexpr (kTsdf) {
      const bool averaged = (kind & averaged_kinds) != 0;
      const float w = weight[l];
      float observed = truncated;
      if constexpr (kHasBand) observed = in_band ? t.sd[l] : truncated;
      const float mean = std::fma(tsdf[l], w, observed) / (w + 1.f);
      tsdf[l] = averaged ? mean : tsdf[l];
      weight[l] = averaged ? w + 1.f : w;
    }
    if constexpr (kHasBand) band[l] += in_band ? 1.f : 0.f;
  }
}

/// The free-space observation for the lanes `free` of the tile at `at` (carved into the TSDF
/// where there is one); returns their number. The lanes `band` (updated by the caller) are
/// counted in the same pass.
template <bool kTsdf, typename Layout>
inline int64_t integrateFreeLanes(const Layout& vol, const BandOptions& o, const internal::TileIndex& at,
                                  uint64_t free, uint64_t band = 0) {
  if constexpr (Layout::kStoresFree)
    for (uint64_t m = free; m; m &= m - 1) vol.data_term[vol.channel(at(__builtin_ctzll(m)), o.K - 1)] -= o.free_cost;
  countLanes(vol, at, free | band);
  if constexpr (kTsdf) carveFree(vol, o, at, free);
  return __builtin_popcountll(free);
}

/// Updates the voxels [lo, hi) (in the layout's voxel coordinates) for one frame. Templated on
/// the label source, on which outputs are present and on the storage so that the per-voxel
/// branches disappear from the inner loop.
template <LabelSource kSource, bool kSemantic, bool kTsdf, typename Layout>
int64_t integrateBox(const Layout& layout, const FrameView& f, const BandOptions& o,
                     const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) {
  const int K = o.K;
  const int free_label = K - 1;
  const float uniform_p = K > 1 ? 1.f / static_cast<float>(K - 1) : 0.f;
  int64_t updated = 0;
  Layout vol = layout;  // a block's pointers change when its surface tier is attached
  internal::forEachTile(vol, f.camera, lo, hi, [&](const internal::TileIndex& at, const internal::TileSamples& t) {
    if constexpr (Layout::kAttachesSurface)
      if (t.band && !vol.tsdf) attachSurface(&vol, o);
    if constexpr (Layout::kContiguousTiles) {
      updateBlockTile<kSemantic, kTsdf>(vol, o, at, t);  // all but the class sums
    } else {
      for (uint64_t m = t.band; m; m &= m - 1) {
        const int lane = __builtin_ctzll(m);
        const int64_t idx = at(lane);
        if constexpr (kTsdf) {
          const float w = vol.weight[idx];
          vol.tsdf[idx] = std::fma(vol.tsdf[idx], w, t.sd[lane]) / (w + 1.f);
          vol.weight[idx] = w + 1.f;
        }
        if constexpr (!Layout::kStoresFree) vol.band[idx] += 1.f;
      }
    }
    if constexpr (kSemantic) {  // the class sums, band voxel by band voxel
      for (uint64_t m = t.band; m; m &= m - 1) {
        const int lane = __builtin_ctzll(m);
        const int64_t idx = at(lane);
        float* fv = vol.data_term;
        const float s = t.sd[lane] * o.inv_band;
        const int pix = t.pix[lane];
        if constexpr (kSource == LabelSource::kOneHot) {
          const uint16_t l = f.labels[pix];
          if (l < free_label) {
            fv[vol.channel(idx, l)] += s;
          } else {  // pixel without a label: no class preference
            for (int c = 0; c < free_label; ++c) fv[vol.channel(idx, c)] += s * uniform_p;
          }
        } else if constexpr (kSource == LabelSource::kProbabilities) {
          const float* pp = f.probs + static_cast<int64_t>(pix) * (K - 1);
          for (int c = 0; c < free_label; ++c) fv[vol.channel(idx, c)] += s * pp[c];
        } else {
          for (int c = 0; c < free_label; ++c) fv[vol.channel(idx, c)] += s * uniform_p;
        }
      }
    }
    updated += __builtin_popcountll(t.band);
    if constexpr (kSemantic) {  // plain TSDF: free space is not recorded
      if constexpr (Layout::kContiguousTiles) updated += __builtin_popcountll(t.free);  // counted, carved above
      else updated += integrateFreeLanes<kTsdf>(vol, o, at, t.free, t.band);
    }
  });
  return updated;
}

/// The update of a box in front of the band (BlockCuller::Update::kFrontOfBand): the free-space
/// observation for each voxel whose pixel holds valid depth, which is what integrateBox gives it
/// (none can reach the band), found without reading the depth.
template <typename Layout>
int64_t integrateFrontBox(const Layout& vol, const FrameView& f, const BandOptions& o, const Eigen::Vector3i& lo,
                          const Eigen::Vector3i& hi) {
  int64_t updated = 0;
  internal::forEachTile<internal::FreeTile>(vol, f.camera, lo, hi,
                                            [&](const internal::TileIndex& at, const internal::FreeTile& t) {
                                              if constexpr (Layout::kContiguousTiles) {
                                                updateBlockTile<true, true>(vol, o, at, t);
                                                updated += __builtin_popcountll(t.free);
                                              } else {
                                                updated += integrateFreeLanes<true>(vol, o, at, t.free);
                                              }
                                            });
  return updated;
}

template <typename Layout>
using BoxFn = int64_t (*)(const Layout&, const FrameView&, const BandOptions&, const Eigen::Vector3i&,
                          const Eigen::Vector3i&);

template <typename Layout, LabelSource kSource>
BoxFn<Layout> selectForSource(bool semantic, bool tsdf) {
  if (semantic && tsdf) return integrateBox<kSource, true, true, Layout>;
  if (semantic) return integrateBox<kSource, true, false, Layout>;
  return integrateBox<kSource, false, true, Layout>;
}

template <typename Layout>
BoxFn<Layout> selectBoxFn(LabelSource source, bool semantic, bool tsdf) {
  switch (source) {
    case LabelSource::kOneHot: return selectForSource<Layout, LabelSource::kOneHot>(semantic, tsdf);
    case LabelSource::kProbabilities: return selectForSource<Layout, LabelSource::kProbabilities>(semantic, tsdf);
    case LabelSource::kUniform: break;
  }
  return selectForSource<Layout, LabelSource::kUniform>(semantic, tsdf);
}

using Update = internal::BlockCuller::Update;

/// The update of a box the culler let through, by what it found (BlockCuller::Update).
template <typename Layout>
int64_t integrateSubBox(Update update, BoxFn<Layout> box_fn, const Layout& vol, const FrameView& f,
                        const BandOptions& o, const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) {
  switch (update) {
    case Update::kFrontOfBand: return integrateFrontBox(vol, f, o, lo, hi);
    case Update::kProject: break;
  }
  return box_fn(vol, f, o, lo, hi);
}

}  // namespace

SemanticTsdfIntegrator::SemanticTsdfIntegrator(const IntegratorOptions& options)
    : options_(options) {
  if (!(options_.band_voxels > 0))
    throw std::invalid_argument("IntegratorOptions: band must be positive");
  if (options_.max_depth_m < 0 || options_.min_depth_m < 0)
    throw std::invalid_argument("IntegratorOptions: depth limits must be non-negative");
}

namespace {

/// The frame as the kernels read it, after the checks every path shares; `K` = 0 for plain TSDF.
struct PreparedFrame {
  FrameView view;
  LabelSource source = LabelSource::kUniform;
  core::RigidTransform T_camera_world;
};

PreparedFrame prepareFrame(const char* fn, const core::Frame& frame, const core::PinholeIntrinsics& intrinsics,
                           int K, double voxel_size_m, const IntegratorOptions& options) {
  if (frame.depth_m.width() != intrinsics.width || frame.depth_m.height() != intrinsics.height)
    throw std::invalid_argument(std::string(fn) + ": depth image is " +
                                std::to_string(frame.depth_m.width()) + "x" +
                                std::to_string(frame.depth_m.height()) + " but the intrinsics are " +
                                std::to_string(intrinsics.width) + "x" +
                                std::to_string(intrinsics.height));
  PreparedFrame out;
  if (K > 0 && !frame.label_probs.empty()) {
    if (frame.label_probs.channels() != K - 1)
      throw std::invalid_argument(std::string(fn) + ": label probabilities have " +
                                  std::to_string(frame.label_probs.channels()) +
                                  " channels, expected K-1 = " + std::to_string(K - 1));
    out.source = LabelSource::kProbabilities;
  } else if (K > 0 && !frame.labels.empty()) {
    // On the integration's serial path, twice per frame.
    const uint16_t top = core::labelCeiling(frame.labels);
    const int largest = top == 0 ? 0 : top - 1;
    if (largest >= K - 1)
      throw std::invalid_argument(std::string(fn) + ": label image holds class " + std::to_string(largest) +
                                  " but the dataset has only " + std::to_string(K - 1) + " classes");
    out.source = LabelSource::kOneHot;
  }
  out.T_camera_world = frame.T_world_camera.inverse();
  out.view.camera = internal::projectionFrame(frame, intrinsics, out.T_camera_world, voxel_size_m, options);
  out.view.labels = frame.labels.empty() ? nullptr : frame.labels.data();
  out.view.probs = frame.label_probs.empty() ? nullptr : frame.label_probs.data();
  return out;
}

/// Sorts a batch's visits (slot · 2⁶ + frame · 2 + in_front, pushed frame by frame) by slot,
/// each slot's frames staying in order — the order of sorting the whole keys — by a stable
/// radix sort on the slot's 11-bit digits: a comparison sort of the batch's thousands of visits,
/// on the integration's serial path, was 1 % of `fuse`'s time.
void sortVisitsBySlot(std::vector<uint64_t>* visits) {
  constexpr int kDigit = 11;
  constexpr uint64_t kMask = (uint64_t(1) << kDigit) - 1;
  uint64_t max_slot = 0;
  for (const uint64_t v : *visits) max_slot = std::max(max_slot, v >> 6);
  std::vector<uint64_t> sorted(visits->size());
  for (int digit = 0; (max_slot >> digit) != 0; digit += kDigit) {
    const int shift = 6 + digit;
    size_t start[(1 << kDigit) + 1] = {};
    for (const uint64_t v : *visits) ++start[((v >> shift) & kMask) + 1];
    for (size_t d = 1; d <= kMask + 1; ++d) start[d] += start[d - 1];
    for (const uint64_t v : *visits) sorted[start[(v >> shift) & kMask]++] = v;
    visits->swap(sorted);
  }
}

}  // namespace

IntegrationStats SemanticTsdfIntegrator::integrate(const core::Frame& frame,
                                                   const core::PinholeIntrinsics& intrinsics,
                                                   core::SemanticVolume* semantic,
                                                   core::TsdfVolume* tsdf) const {
  const char* fn = "SemanticTsdfIntegrator::integrate";
  if (!semantic && !tsdf) throw std::invalid_argument(std::string(fn) + ": no output volume");
  if (semantic && tsdf && !(semantic->grid == tsdf->grid))
    throw std::invalid_argument(std::string(fn) + ": semantic and TSDF volumes differ in grid");
  const core::Grid& grid = semantic ? semantic->grid : tsdf->grid;
  const int K = semantic ? semantic->num_labels : 0;
  if (semantic && K < 2) throw std::invalid_argument(std::string(fn) + ": need K >= 2 labels");
  if (options_.carve_free_space && semantic && tsdf)
    throw std::invalid_argument(std::string(fn) + ": carving free space into the TSDF needs voxel blocks "
                                "(MultiSensorFuser); set IntegratorOptions::carve_free_space = false for dense volumes");
  const float band = static_cast<float>(bandMetres(grid.voxel_size_m));
  PreparedFrame p = prepareFrame(fn, frame, intrinsics, K, grid.voxel_size_m, options_);
  const BandOptions o{K, band, 1.f / band, options_.free_space_cost, options_.carve_free_space};
  const DenseLayout vol{&grid,
                        semantic ? semantic->data_term.data() : nullptr,
                        semantic ? semantic->count.data() : nullptr,
                        tsdf ? tsdf->tsdf.data() : nullptr,
                        tsdf ? tsdf->weight.data() : nullptr,
                        nullptr,
                        K};
  const BoxFn<DenseLayout> box_fn = selectBoxFn<DenseLayout>(p.source, semantic != nullptr, tsdf != nullptr);

  const internal::BlockCuller culler(grid, frame.depth_m, intrinsics, p.T_camera_world, band,
                                     p.view.camera.min_depth, p.view.camera.max_depth, /*need_free=*/semantic != nullptr);
  p.view.camera.valid_bits = culler.tiles().validBits();
  const int64_t num_blocks = culler.numBlocks();
  int64_t processed = 0, visited = 0, updated = 0;
#pragma omp parallel for schedule(dynamic, 8) reduction(+ : processed, visited, updated)
  for (int64_t b = 0; b < num_blocks; ++b) {
    processed += culler.visitBlock(b, [&](const Eigen::Vector3i& lo, const Eigen::Vector3i& hi, Update update) {
      visited += int64_t(hi.x() - lo.x()) * (hi.y() - lo.y()) * (hi.z() - lo.z());
      updated += integrateSubBox(update, box_fn, vol, p.view, o, lo, hi);
    });
  }
  return {num_blocks, processed, visited, updated};
}

FrameBlocks SemanticTsdfIntegrator::allocate(const core::Frame& frame, const core::PinholeIntrinsics& intrinsics,
                                             core::BlockVolume* volume, const VoxelBox* crop) const {
  if (!volume) throw std::invalid_argument("SemanticTsdfIntegrator::allocate: no output volume");
  return allocate(cull(frame, intrinsics, volume->lattice(), volume->numLabels(), crop), volume);
}

FrameCulling SemanticTsdfIntegrator::cull(const core::Frame& frame, const core::PinholeIntrinsics& intrinsics,
                                          const core::VoxelLattice& lattice, int num_labels, const VoxelBox* crop,
                                          bool parallel) const {
  const char* fn = "SemanticTsdfIntegrator::allocate";
  const float band = static_cast<float>(bandMetres(lattice.voxel_size_m));
  const PreparedFrame p = prepareFrame(fn, frame, intrinsics, num_labels, lattice.voxel_size_m, options_);
  FrameCulling out;
  out.lattice = lattice;
  out.num_labels = num_labels;

  const core::Grid lgrid = internal::latticeGrid(lattice);
  auto tiles = std::make_shared<const internal::DepthTiles>(frame.depth_m, internal::minDepth(options_),
                                                            internal::maxDepth(options_));
  out.culler = std::make_shared<const internal::BlockCuller>(lgrid, std::move(tiles), intrinsics, p.T_camera_world,
                                                             band, p.view.camera.min_depth, /*need_free=*/true);
  const internal::BlockCuller& culler = *out.culler;
  // The frustum up to the farthest valid depth (plus the band), as a box of lattice voxels.
  const float far = culler.farthestDepth();
  if (far == 0) return out;
  const core::RigidTransform& T_wc = frame.T_world_camera;
  Eigen::Vector3d pmin = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), pmax = -pmin;
  for (int c = 0; c < 8; ++c) {
    const double z = (c & 4) ? far + band : p.view.camera.min_depth;
    const double u = (c & 1) ? intrinsics.width : 0, v = (c & 2) ? intrinsics.height : 0;
    const Eigen::Vector3d pc((u - 0.5 - intrinsics.cx) / intrinsics.fx * z, (v - 0.5 - intrinsics.cy) / intrinsics.fy * z, z);
    const Eigen::Vector3d pw = T_wc * pc;
    pmin = pmin.cwiseMin(pw);
    pmax = pmax.cwiseMax(pw);
  }
  const double vs = lattice.voxel_size_m;
  Eigen::Vector3i lo = ((pmin - lattice.origin_m) / vs).array().floor().cast<int>() - 1;
  Eigen::Vector3i hi = ((pmax - lattice.origin_m) / vs).array().ceil().cast<int>() + 2;
  if (crop) {
    lo = lo.cwiseMax(crop->lo);
    hi = hi.cwiseMin(crop->hi);
    if ((lo.array() >= hi.array()).any()) return out;
  }

  // Blocks in that box the frame may update: super-blocks of 4³ blocks first, then blocks, both
  // by the integrator's conservative culling test. Per super-block lists, concatenated in
  // order, keep the allocation order independent of the thread count.
  constexpr int kSuper = 4 * core::kBlockSide;
  const Eigen::Vector3i b0 = core::blockOf(lo), b1 = core::blockOf((hi.array() - 1).matrix());
  const Eigen::Vector3i ns = ((b1 - b0).array() / 4 + 1).matrix();
  const int64_t num_super = int64_t(ns.x()) * ns.y() * ns.z();
  std::vector<std::vector<FrameCulling::Block>> found(static_cast<size_t>(num_super));
  const auto clip = [&](const Eigen::Vector3i& a, const Eigen::Vector3i& b, Eigen::Vector3i* clo, Eigen::Vector3i* chi) {
    *clo = a.cwiseMax(lo);
    *chi = b.cwiseMin(hi);
    return ((*clo).array() < (*chi).array()).all();
  };
#pragma omp parallel for schedule(dynamic, 4) if (parallel)
  for (int64_t n = 0; n < num_super; ++n) {
    const Eigen::Vector3i sc = b0 + 4 * Eigen::Vector3i(static_cast<int>(n % ns.x()), static_cast<int>((n / ns.x()) % ns.y()),
                                                        static_cast<int>(n / (int64_t(ns.x()) * ns.y())));
    Eigen::Vector3i slo, shi;
    if (!clip(sc * core::kBlockSide, sc * core::kBlockSide + Eigen::Vector3i::Constant(kSuper), &slo, &shi) ||
        !culler.mayUpdate(slo, shi))
      continue;
    for (int c = 0; c < 64; ++c) {
      const Eigen::Vector3i bc = sc + Eigen::Vector3i(c & 3, (c >> 2) & 3, c >> 4);
      Eigen::Vector3i blo, bhi;
      if (!clip(bc * core::kBlockSide, (bc.array() + 1).matrix() * core::kBlockSide, &blo, &bhi)) continue;
      const internal::BlockCuller::Reach r = culler.reach(blo, bhi);
      if (r.band || r.free)
        found[static_cast<size_t>(n)].push_back({bc, r.band, culler.update(r) != Update::kProject});
    }
  }
  size_t total = 0;
  for (const auto& list : found) total += list.size();
  out.blocks.reserve(total);
  for (const auto& list : found) out.blocks.insert(out.blocks.end(), list.begin(), list.end());
  return out;
}

FrameBlocks SemanticTsdfIntegrator::allocate(const FrameCulling& culling, core::BlockVolume* volume) const {
  const char* fn = "SemanticTsdfIntegrator::allocate";
  if (!volume) throw std::invalid_argument(std::string(fn) + ": no output volume");
  const core::VoxelLattice& lattice = volume->lattice();
  if (culling.num_labels != volume->numLabels() || culling.lattice.voxel_size_m != lattice.voxel_size_m ||
      culling.lattice.origin_m != lattice.origin_m)
    throw std::invalid_argument(std::string(fn) + ": the frame was culled for another lattice or label count");
  FrameBlocks out;
  out.first_new = volume->numBlocks();
  out.culler = culling.culler;
  // Reserve the memory up front, so that a scene too large fails with a clear message.
  uint64_t new_bytes = 0;
  std::vector<int32_t> held;  // each block's slot, or kAbsent: looked up once (the lookups are serial)
  held.reserve(culling.blocks.size());
  for (const FrameCulling::Block& c : culling.blocks) {
    const int32_t slot = volume->index().find(c.coords);
    held.push_back(slot);
    if (slot == core::BlockIndex::kAbsent)
      new_bytes += volume->countBytes() + (volume->hasFeatures() ? volume->featureBytes() : 0) +
                   (c.band ? volume->surfaceBytes() : 0);
    else if (c.band && !volume->block(slot).surface)
      new_bytes += volume->surfaceBytes();
  }
  if (new_bytes > 0)
    core::checkAllocation(new_bytes, "the voxel blocks of the next frame (" + std::to_string(volume->numBlocks()) +
                                         " blocks, " + core::formatBytes(volume->bytes()) + " held)");
  out.slots.reserve(culling.blocks.size());
  out.in_front.reserve(culling.blocks.size());
  for (size_t i = 0; i < culling.blocks.size(); ++i) {
    const FrameCulling::Block& c = culling.blocks[i];
    out.slots.push_back(held[i] != core::BlockIndex::kAbsent ? held[i] : volume->allocate(c.coords));
    out.in_front.push_back(c.in_front);
  }
  return out;
}

IntegrationStats SemanticTsdfIntegrator::integrate(const core::Frame& frame, const core::PinholeIntrinsics& intrinsics,
                                                   core::BlockVolume* volume, const FrameBlocks& blocks,
                                                   const VoxelBox* crop) const {
  return integrate(std::vector<const core::Frame*>{&frame}, intrinsics, volume, std::vector<const FrameBlocks*>{&blocks},
                   crop);
}

IntegrationStats SemanticTsdfIntegrator::integrate(const std::vector<const core::Frame*>& frames,
                                                   const core::PinholeIntrinsics& intrinsics, core::BlockVolume* volume,
                                                   const std::vector<const FrameBlocks*>& blocks,
                                                   const VoxelBox* crop) const {
  const char* fn = "SemanticTsdfIntegrator::integrate";
  if (!volume) throw std::invalid_argument(std::string(fn) + ": no output volume");
  if (frames.size() != blocks.size())
    throw std::invalid_argument(std::string(fn) + ": " + std::to_string(frames.size()) + " frames but " +
                                std::to_string(blocks.size()) + " block lists");
  if (frames.size() > kMaxFrameBatch)
    throw std::invalid_argument(std::string(fn) + ": at most " + std::to_string(kMaxFrameBatch) +
                                " frames at once, got " + std::to_string(frames.size()));
  const int K = volume->numLabels();
  const core::VoxelLattice& lattice = volume->lattice();
  const float band = static_cast<float>(bandMetres(lattice.voxel_size_m));
  const BandOptions o{K, band, 1.f / band, options_.free_space_cost, options_.carve_free_space};
  struct FrameWork {
    PreparedFrame p;
    BoxFn<BlockLayout> box_fn;
    const internal::BlockCuller* culler;
  };
  std::vector<FrameWork> work;
  // Every (block, frame) pair, as slot · 2⁶ + frame · 2 + in_front: sorted, each block's
  // frames are consecutive and in order.
  std::vector<uint64_t> visits;
  for (size_t f = 0; f < frames.size(); ++f) {
    PreparedFrame p = prepareFrame(fn, *frames[f], intrinsics, K, lattice.voxel_size_m, options_);
    const FrameBlocks& fb = *blocks[f];
    if ((!fb.culler && !fb.slots.empty()) || fb.in_front.size() != fb.slots.size())
      throw std::invalid_argument(std::string(fn) + ": the blocks were not allocated for this frame");
    if (fb.culler) p.view.camera.valid_bits = fb.culler->tiles().validBits();
    work.push_back({p, selectBoxFn<BlockLayout>(p.source, true, true), fb.culler.get()});
    for (size_t i = 0; i < fb.slots.size(); ++i) visits.push_back(uint64_t(fb.slots[i]) << 6 | f << 1 | fb.in_front[i]);
  }
  sortVisitsBySlot(&visits);
  std::vector<size_t> first_visit;  // of each block
  for (size_t v = 0; v < visits.size(); ++v)
    if (v == 0 || visits[v] >> 6 != visits[v - 1] >> 6) first_visit.push_back(v);
  first_visit.push_back(visits.size());

  const int64_t num_blocks = static_cast<int64_t>(first_visit.size()) - 1;
  int64_t visited = 0, updated = 0;
#pragma omp parallel for schedule(dynamic, 4) reduction(+ : visited, updated)
  for (int64_t i = 0; i < num_blocks; ++i) {
    const int32_t slot = static_cast<int32_t>(visits[first_visit[static_cast<size_t>(i)]] >> 6);
    const core::VoxelBlock& b = volume->block(slot);
    const Eigen::Vector3i first = volume->index().coords(slot) * core::kBlockSide;
    Eigen::Vector3i lo = first, hi = (first.array() + core::kBlockSide).matrix();
    if (crop) {
      lo = lo.cwiseMax(crop->lo);
      hi = hi.cwiseMin(crop->hi);
    }
    for (size_t v = first_visit[static_cast<size_t>(i)]; v < first_visit[static_cast<size_t>(i) + 1]; ++v) {
      const FrameWork& w = work[(visits[v] >> 1) & 31];
      SurfaceTarget target{volume, slot};
      const auto box = [&](const Eigen::Vector3i& slo, const Eigen::Vector3i& shi, Update update) {
        const BlockLayout vol = blockLayout(lattice, first, b, K, &target);
        visited += int64_t(shi.x() - slo.x()) * (shi.y() - slo.y()) * (shi.z() - slo.z());
        updated += integrateSubBox(update, w.box_fn, vol, w.p.view, o, slo, shi);
      };
      // The block is updated whole, as the allocation's test found it: in front of the band
      // (each voxel free where its pixel holds valid depth) or projected voxel by voxel.
      box(lo, hi, visits[v] & 1 ? Update::kFrontOfBand : Update::kProject);
    }
  }
  const int64_t n = static_cast<int64_t>(visits.size());
  return {n, n, visited, updated};
}

}  // namespace semfuse::fusion
