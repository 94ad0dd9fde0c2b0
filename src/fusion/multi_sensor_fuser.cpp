#include "fusion/multi_sensor_fuser.h"

#include "core/memory.h"
#include "core/worker_pool.h"
#include "fusion/labelling.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <exception>
#include <future>
#include <limits>
#include <stdexcept>
#include <tuple>
#include <unordered_set>

namespace semfuse::fusion {

namespace {

void checkNames(int num_labels, const std::vector<std::string>& names) {
  if (num_labels < 2 || num_labels > 255)
    throw std::invalid_argument("MultiSensorFuser: label count must be in [2, 255], got " + std::to_string(num_labels));
  if (names.empty()) throw std::invalid_argument("MultiSensorFuser: no sensors");
}

}  // namespace

MultiSensorFuser::MultiSensorFuser(const core::VoxelLattice& lattice, int num_labels,
                                   std::vector<std::string> sensor_names, const IntegratorOptions& options)
    : lattice_(lattice), num_labels_(num_labels), names_(std::move(sensor_names)), integrator_(options),
      extractor_(options) {
  if (!(lattice_.voxel_size_m > 0) || !std::isfinite(lattice_.voxel_size_m))
    throw std::invalid_argument("MultiSensorFuser: the voxel size must be positive");
  checkNames(num_labels_, names_);
  const float band = static_cast<float>(integrator_.bandMetres(lattice_.voxel_size_m));
  for (size_t s = 0; s < names_.size(); ++s)
    blocks_.emplace_back(lattice_, num_labels_, band, integrator_.options().free_space_cost);
  frames_.assign(names_.size(), 0);
  invalidateDense();
}

MultiSensorFuser::MultiSensorFuser(const core::Grid& grid, int num_labels, std::vector<std::string> sensor_names,
                                   const IntegratorOptions& options)
    : MultiSensorFuser(core::VoxelLattice{grid.origin_m, grid.voxel_size_m}, num_labels, std::move(sensor_names),
                       options) {
  grid.validate("fusion grid");
  crop_grid_ = grid;
  crop_ = VoxelBox{Eigen::Vector3i::Zero(), grid.dims};
}

void MultiSensorFuser::enableFeatures() {
  if (features_) return;
  features_ = true;
  for (auto& b : blocks_) b.enableFeatures();
  invalidateDense();
}

IntegrationStats MultiSensorFuser::integrate(size_t sensor_index, const core::Frame& frame,
                                             const core::PinholeIntrinsics& intrinsics,
                                             double stereo_baseline_m) {
  return integrate(sensor_index, std::vector<const core::Frame*>{&frame}, intrinsics, stereo_baseline_m);
}

IntegrationStats MultiSensorFuser::integrate(size_t sensor_index, const std::vector<const core::Frame*>& frames,
                                             const core::PinholeIntrinsics& intrinsics,
                                             double stereo_baseline_m) {
  return integrateFrames(sensor_index, frames, intrinsics, stereo_baseline_m, {});
}

IntegrationStats MultiSensorFuser::integrateFrames(size_t sensor_index, const std::vector<const core::Frame*>& frames,
                                                   const core::PinholeIntrinsics& intrinsics, double stereo_baseline_m,
                                                   const std::vector<const FrameCulling*>& culled) {
  if (sensor_index >= names_.size())
    throw std::out_of_range("MultiSensorFuser::integrate: no sensor " + std::to_string(sensor_index));
  if (frames.empty()) return {};
  if (frames.size() > SemanticTsdfIntegrator::kMaxFrameBatch)
    throw std::invalid_argument("MultiSensorFuser::integrate: at most " +
                                std::to_string(SemanticTsdfIntegrator::kMaxFrameBatch) + " frames at once, got " +
                                std::to_string(frames.size()));
  core::BlockVolume& volume = blocks_[sensor_index];
  const VoxelBox* crop = crop_ ? &*crop_ : nullptr;
  // Frames not culled yet are culled here: one frame per thread when there are several (a
  // parallel region per frame spent its time starting and joining), each frame's error kept
  // for its turn, so that a batch fails as frame-by-frame allocation would. None left (the
  // stream culls beside decoding): no parallel region at all, since even an empty one waits for
  // the sleeping workers to be scheduled, on cores the decoding threads hold (1000 frames:
  // 0.6 s of the integration's 2.9 s).
  std::vector<FrameCulling> own(frames.size() - std::min(frames.size(), culled.size()));
  std::vector<std::exception_ptr> failed(own.size());
  const auto cullOwn = [&](size_t i, bool parallel) {
    try {
      own[i] = integrator_.cull(*frames[culled.size() + i], intrinsics, lattice_, num_labels_, crop, parallel);
    } catch (...) {
      failed[i] = std::current_exception();
    }
  };
  if (own.size() == 1) {
    cullOwn(0, /*parallel=*/true);
  } else if (!own.empty()) {
#pragma omp parallel for schedule(dynamic, 1)
    for (int64_t i = 0; i < static_cast<int64_t>(own.size()); ++i) cullOwn(size_t(i), /*parallel=*/false);
  }
  std::vector<FrameBlocks> blocks;
  const size_t first_new = volume.numBlocks();
  try {
    for (size_t f = 0; f < frames.size(); ++f) {
      if (f < culled.size()) {
        blocks.push_back(integrator_.allocate(*culled[f], &volume));
      } else {
        if (failed[f - culled.size()]) std::rethrow_exception(failed[f - culled.size()]);
        blocks.push_back(integrator_.allocate(own[f - culled.size()], &volume));
      }
    }
  } catch (...) {
    volume.releaseUnused(first_new);  // a later frame of the batch failed: no empty blocks left behind
    throw;
  }
  invalidateDense();
  std::vector<const FrameBlocks*> block_lists;
  for (const FrameBlocks& b : blocks) block_lists.push_back(&b);
  const IntegrationStats stats = integrator_.integrate(frames, intrinsics, &volume, block_lists, crop);
  if (features_)
    for (size_t f = 0; f < frames.size(); ++f)
      extractor_.extract(*frames[f], intrinsics, stereo_baseline_m, &volume, blocks[f], crop);
  volume.releaseUnused(blocks.front().first_new);
  frames_[sensor_index] += frames.size();
  return stats;
}

void MultiSensorFuser::integrateStream(size_t sensor_index, const core::SensorStream& stream,
                                       const std::function<void(size_t, size_t)>& progress,
                                       size_t frame_step, size_t first, size_t end) {
  if (frame_step < 1) throw std::invalid_argument("integrateStream: the frame step must be at least 1");
  end = std::min(end, stream.size());
  const size_t used = first < end ? (end - first + frame_step - 1) / frame_step : 0;
  // Frames are integrated kFrameBatch at a time (block by block, SemanticTsdfIntegrator) while
  // the frames after them are decoded, and only what fusion reads, by a decoder per two cores
  // (kFramesAhead queued): at most that many frames are held, so memory stays bounded for any
  // sequence length. On two cores one decoder with a deep queue kept both cores busier than a
  // thread per frame with kFrameBatch + 1 ahead: it fills the integration's gaps (its serial
  // steps, its threads' waits) without taking both cores from it, and no thread is started per
  // frame (1000 frames: 3.26 → 3.10–3.13 s; docs/benchmarks.md).
  const int decoders = std::max(1, omp_get_max_threads() / 2);
  // Each frame is culled beside its decoding too (it depends on the frame and the lattice
  // alone): on the integration's serial path, with a parallel region per frame, the culling
  // was a third of the integration's wall time and left cores idle.
  const core::FrameParts parts = core::FrameParts::forFusion(features_);
  struct Loaded {
    core::Frame frame;
    FrameCulling culling;
  };
  const core::PinholeIntrinsics& intrinsics = stream.info().intrinsics;
  const VoxelBox* crop = crop_ ? &*crop_ : nullptr;
  core::WorkerPool pool(decoders);
  // Declared after the pool, so destroyed before it (these futures do not wait): when a frame
  // fails, the pool then drops the frames not started and waits only for the one decoding.
  std::deque<std::future<Loaded>> next;
  size_t launched = 0;
  const auto launch = [&] {
    while (launched < used && next.size() < kFramesAhead) {
      next.push_back(pool.submit([this, &stream, &intrinsics, crop, parts, i = first + launched * frame_step] {
        Loaded l{stream.load(i, parts), {}};
        l.culling = integrator_.cull(l.frame, intrinsics, lattice_, num_labels_, crop, /*parallel=*/false);
        return l;
      }));
      ++launched;
    }
  };
  launch();
  for (size_t n = 0; n < used;) {
    std::vector<Loaded> batch;
    while (batch.size() < kFrameBatch && n + batch.size() < used) {
      // Rather than wait for the decoder (the integration's threads are idle until this frame
      // is there), decode the frames queued behind it: one decoder ran behind the integration
      // at times and left a core idle (1000 frames: 2.99 → 2.88 s).
      while (next.front().wait_for(std::chrono::seconds(0)) != std::future_status::ready && pool.runQueuedJob()) {
      }
      batch.push_back(next.front().get());
      next.pop_front();
      launch();
    }
    std::vector<const core::Frame*> frames;
    std::vector<const FrameCulling*> culled;
    for (const Loaded& l : batch) {
      frames.push_back(&l.frame);
      culled.push_back(&l.culling);
    }
    integrateFrames(sensor_index, frames, intrinsics, stream.info().stereo_baseline_m, culled);
    for (size_t f = 0; f < batch.size(); ++f) {
      ++n;
      if (progress) progress(n, used);
    }
  }
}

bool MultiSensorFuser::observedAnything() const {
  return std::any_of(blocks_.begin(), blocks_.end(), [](const core::BlockVolume& b) { return b.numBlocks() > 0; });
}

void MultiSensorFuser::invalidateDense() {
  std::lock_guard<std::mutex> lock(dense_mutex_);
  grid_.reset();
  semantic_.assign(names_.size(), std::nullopt);
  tsdf_.assign(names_.size(), std::nullopt);
  feature_volumes_.assign(names_.size(), std::nullopt);
}

const core::Grid& MultiSensorFuser::gridLocked() const {
  if (grid_) return *grid_;
  if (crop_grid_) return *(grid_ = *crop_grid_);
  Eigen::Vector3i lo = Eigen::Vector3i::Constant(std::numeric_limits<int>::max());
  Eigen::Vector3i hi = Eigen::Vector3i::Constant(std::numeric_limits<int>::min());
  bool any = false;
  for (const auto& b : blocks_) {
    Eigen::Vector3i blo, bhi;
    if (!b.bounds(&blo, &bhi)) continue;
    lo = lo.cwiseMin(blo);
    hi = hi.cwiseMax(bhi);
    any = true;
  }
  if (!any)
    throw std::invalid_argument("the frames observed nothing (no valid depth in range), so the scene has no extent");
  return *(grid_ = lattice_.box(lo, hi));
}

const core::Grid& MultiSensorFuser::grid() const {
  std::lock_guard<std::mutex> lock(dense_mutex_);
  return gridLocked();
}

uint64_t MultiSensorFuser::blockBytes() const {
  uint64_t bytes = 0;
  for (const auto& b : blocks_) bytes += b.bytes();
  return bytes;
}

int64_t MultiSensorFuser::observedVoxels() const {
  if (blocks_.size() == 1) return blocks_[0].observedVoxels();
  // The union over sensors, block by block of the first sensor holding each block.
  int64_t n = 0;
  for (size_t s = 0; s < blocks_.size(); ++s) {
    const core::BlockVolume& b = blocks_[s];
#pragma omp parallel for reduction(+ : n) schedule(static)
    for (int64_t slot = 0; slot < static_cast<int64_t>(b.numBlocks()); ++slot) {
      const Eigen::Vector3i& bc = b.index().coords(static_cast<int32_t>(slot));
      std::vector<const uint32_t*> others;
      bool counted_before = false;
      for (size_t o = 0; o < blocks_.size(); ++o) {
        if (o == s) continue;
        const int32_t other = blocks_[o].index().find(bc);
        if (other == core::BlockIndex::kAbsent) continue;
        if (o < s) counted_before = true;
        others.push_back(blocks_[o].block(other).count.get());
      }
      if (counted_before) continue;
      const uint32_t* c = b.block(static_cast<int32_t>(slot)).count.get();
      for (int v = 0; v < core::kBlockVoxels; ++v) {
        bool seen = c[v] > 0;
        for (const uint32_t* oc : others) seen = seen || oc[v] > 0;
        n += seen;
      }
    }
  }
  return n;
}

uint64_t MultiSensorFuser::denseBytes() const {
  const uint64_t K = static_cast<uint64_t>(num_labels_);
  const uint64_t per_sensor = 4 * (K + 1) + 8 + (features_ ? 4 * (core::kNumFeatures + 2) : 0);
  return static_cast<uint64_t>(grid().numVoxels()) * (4 * K + 1 + 8 + names_.size() * per_sensor);
}

void MultiSensorFuser::checkDense(const core::Grid& g, uint64_t bytes_per_voxel, const std::string& what) const {
  core::checkAllocation(static_cast<uint64_t>(g.numVoxels()) * bytes_per_voxel,
                        "the dense " + what + " of " + g.describe() +
                            " (the fused blocks hold " + core::formatBytes(blockBytes()) +
                            "; crop with --bounds or use larger voxels)");
}

const core::SemanticVolume& MultiSensorFuser::semantic(size_t s) const {
  std::lock_guard<std::mutex> lock(dense_mutex_);
  auto& v = semantic_.at(s);
  if (!v) {
    checkDense(gridLocked(), uint64_t(num_labels_ + 1) * 4, "semantic volume of sensor '" + names_[s] + "'");
    v = blocks_[s].semantic(gridLocked());
  }
  return *v;
}

const core::TsdfVolume& MultiSensorFuser::tsdf(size_t s) const {
  std::lock_guard<std::mutex> lock(dense_mutex_);
  auto& v = tsdf_.at(s);
  if (!v) {
    checkDense(gridLocked(), 8, "TSDF of sensor '" + names_[s] + "'");
    v = blocks_[s].tsdf(gridLocked());
  }
  return *v;
}

const core::FeatureVolume& MultiSensorFuser::features(size_t s) const {
  std::lock_guard<std::mutex> lock(dense_mutex_);
  auto& v = feature_volumes_.at(s);
  if (!v) {
    checkDense(gridLocked(), uint64_t(core::kNumFeatures + 2) * 4, "features of sensor '" + names_.at(s) + "'");
    v = blocks_[s].features(gridLocked());
  }
  return *v;
}

std::vector<const core::BlockVolume*> MultiSensorFuser::blockPtrs() const {
  std::vector<const core::BlockVolume*> ptrs;
  for (const auto& b : blocks_) ptrs.push_back(&b);
  return ptrs;
}

std::vector<float> MultiSensorFuser::standardDataTerm() const {
  const core::Grid& g = grid();
  checkDense(g, uint64_t(num_labels_) * 4 + 1, "standard data term");
  return uniformDataTerm(blockPtrs(), g);
}

void MultiSensorFuser::standardDataTermSlices(int z0, int nz, float* out) const {
  uniformDataTermSlices(blockPtrs(), grid(), z0, nz, out);
}

void MultiSensorFuser::sensorDataTermSlices(size_t s, int z0, int nz, float* out) const {
  uniformDataTermSlices({&blocks_.at(s)}, grid(), z0, nz, out);
}

void MultiSensorFuser::tsdfSlices(size_t s, TsdfArray array, int z0, int nz, float* out) const {
  blocks_.at(s).tsdfArray(grid().zSlab(z0, nz), array == TsdfArray::kWeight, out);
}

void MultiSensorFuser::fusedTsdfSlices(TsdfArray array, int z0, int nz, float* out) const {
  const core::Grid box = grid().zSlab(z0, nz);
  if (array == TsdfArray::kDistance) {  // the weighted mean needs both arrays of every sensor
    const core::TsdfVolume fused = fusedTsdf(box);
    std::copy(fused.tsdf.begin(), fused.tsdf.end(), out);
    return;
  }
  // The weights alone: their sum, in double and in sensor order as weightedTsdf adds them (0
  // where no sensor observed, as there).
  const size_t n = static_cast<size_t>(box.numVoxels());
  std::vector<double> sum(n, 0.0);
  std::vector<float> weight(n);
  for (const auto& b : blocks_) {
    b.tsdfArray(box, /*weight=*/true, weight.data());
    for (size_t v = 0; v < n; ++v) sum[v] += weight[v];
  }
  for (size_t v = 0; v < n; ++v) out[v] = static_cast<float>(sum[v]);
}

void MultiSensorFuser::countSlices(size_t s, int z0, int nz, uint32_t* out) const {
  blocks_.at(s).count(grid().zSlab(z0, nz), out);
}

std::vector<uint8_t> MultiSensorFuser::observed() const {
  const core::Grid& g = grid();
  std::vector<uint8_t> mask(static_cast<size_t>(g.numVoxels()), 0);
  for (const auto& b : blocks_) b.markObserved(g, mask.data());
  return mask;
}

core::TsdfVolume MultiSensorFuser::fusedTsdf() const {
  std::vector<const core::TsdfVolume*> volumes;
  for (size_t s = 0; s < names_.size(); ++s) volumes.push_back(&tsdf(s));
  return weightedTsdf(volumes);
}

core::TsdfVolume MultiSensorFuser::fusedTsdf(const core::Grid& box) const {
  std::vector<core::TsdfVolume> tsdfs;
  for (const auto& b : blocks_) tsdfs.push_back(b.tsdf(box));
  std::vector<const core::TsdfVolume*> t;
  for (const auto& v : tsdfs) t.push_back(&v);
  return weightedTsdf(t);
}

std::vector<Eigen::Vector3i> MultiSensorFuser::surfaceChunks(int chunk_blocks) const {
  std::vector<Eigen::Vector3i> chunks;
  std::unordered_set<uint64_t> seen;
  const auto div = [chunk_blocks](int a) { return a >= 0 ? a / chunk_blocks : -((-a + chunk_blocks - 1) / chunk_blocks); };
  for (const auto& b : blocks_)
    for (size_t slot = 0; slot < b.numBlocks(); ++slot) {
      if (!b.block(static_cast<int32_t>(slot)).surface) continue;
      const Eigen::Vector3i bc = b.index().coords(static_cast<int32_t>(slot));
      const Eigen::Vector3i cc(div(bc.x()), div(bc.y()), div(bc.z()));
      const auto bits = [](int a) { return uint64_t(uint32_t(a)) & 0x1fffff; };
      if (seen.insert(bits(cc.x()) | (bits(cc.y()) << 21) | (bits(cc.z()) << 42)).second)
        chunks.push_back(cc * chunk_blocks * core::kBlockSide);
    }
  std::sort(chunks.begin(), chunks.end(), [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
    return std::make_tuple(a.z(), a.y(), a.x()) < std::make_tuple(b.z(), b.y(), b.x());
  });
  return chunks;
}

core::LabelVolume MultiSensorFuser::inputLabels(const std::vector<float>& standard_data_term) const {
  return argminLabels(standard_data_term, num_labels_, grid(), observed());
}

core::LabelVolume MultiSensorFuser::inputLabels() const { return uniformArgminLabels(blockPtrs(), grid()); }

}  // namespace semfuse::fusion
