// Sparse fusion into voxel blocks against the dense integrator: the same numbers, on any box.
#include "fusion/feature_extractor.h"
#include "fusion/labelling.h"
#include "fusion/multi_sensor_fuser.h"
#include "fusion/semantic_tsdf_integrator.h"

#include "common/synthetic.h"
#include "core/block_volume.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>

namespace semfuse::fusion {
namespace {

using test::tinyCamera;

constexpr int kLabels = 3;

// Views of a box from cameras around it, with one-hot labels and a few isolated outliers.
std::vector<core::Frame> boxViews(const core::PinholeIntrinsics& K, int n) {
  std::vector<core::Frame> frames = test::boxViews(K, n);
  std::mt19937 rng(7);
  for (core::Frame& f : frames)
    for (int k = 0; k < 20; ++k) {
      const int u = std::uniform_int_distribution<int>(0, K.width - 1)(rng);
      const int v = std::uniform_int_distribution<int>(0, K.height - 1)(rng);
      if (f.depth_m(u, v) > 0) f.depth_m(u, v) *= 0.7f;
    }
  return frames;
}

core::VoxelLattice latticeOf(const core::Grid& grid) { return {grid.origin_m, grid.voxel_size_m}; }

// Dense volumes cannot carve free space into the TSDF, so the comparisons run without.
IntegratorOptions withoutCarving() {
  IntegratorOptions o;
  o.carve_free_space = false;
  return o;
}

struct Dense {
  core::SemanticVolume semantic;
  core::TsdfVolume tsdf;
  core::FeatureVolume features;
};

Dense fuseDense(const std::vector<core::Frame>& frames, const core::PinholeIntrinsics& K, const core::Grid& grid) {
  Dense d{core::SemanticVolume(grid, kLabels), core::TsdfVolume(grid, 0.04f), core::FeatureVolume(grid)};
  for (const auto& f : frames) {
    SemanticTsdfIntegrator(withoutCarving()).integrate(f, K, &d.semantic, &d.tsdf);
    FeatureExtractor().extract(f, K, 0, &d.features);
  }
  return d;
}

void fuseBlocks(const std::vector<core::Frame>& frames, const core::PinholeIntrinsics& K, core::BlockVolume* volume,
                const VoxelBox* crop = nullptr, const IntegratorOptions& options = withoutCarving()) {
  const SemanticTsdfIntegrator integrator(options);
  const FeatureExtractor extractor;
  for (const auto& f : frames) {
    const FrameBlocks blocks = integrator.allocate(f, K, volume, crop);
    integrator.integrate(f, K, volume, blocks, crop);
    if (volume->hasFeatures()) extractor.extract(f, K, 0, volume, blocks, crop);
    volume->releaseUnused(blocks.first_new);
  }
}

void expectEqualToDense(const core::BlockVolume& blocks, const Dense& dense) {
  const core::Grid& grid = dense.semantic.grid;
  const core::SemanticVolume s = blocks.semantic(grid);
  const core::TsdfVolume t = blocks.tsdf(grid);
  EXPECT_EQ(s.count, dense.semantic.count);
  EXPECT_EQ(s.data_term, dense.semantic.data_term);
  EXPECT_EQ(t.tsdf, dense.tsdf.tsdf);
  EXPECT_EQ(t.weight, dense.tsdf.weight);
  if (blocks.hasFeatures()) {
    const core::FeatureVolume f = blocks.features(grid);
    EXPECT_EQ(f.sum, dense.features.sum);
    EXPECT_EQ(f.count, dense.features.count);
    EXPECT_EQ(f.ncc_count, dense.features.ncc_count);
  }
}

// The two volumes hold as many blocks and, on the box of the first's, the same values.
void expectSameBlocks(const core::BlockVolume& a, const core::BlockVolume& b, const core::VoxelLattice& lattice) {
  ASSERT_EQ(a.numBlocks(), b.numBlocks());
  Eigen::Vector3i lo, hi;
  ASSERT_TRUE(a.bounds(&lo, &hi));
  const core::Grid box = lattice.box(lo, hi);
  EXPECT_EQ(a.count(box), b.count(box));
  EXPECT_EQ(a.semantic(box).data_term, b.semantic(box).data_term);
  EXPECT_EQ(a.tsdf(box).tsdf, b.tsdf(box).tsdf);
  EXPECT_EQ(a.tsdf(box).weight, b.tsdf(box).weight);
  if (a.hasFeatures()) {
    EXPECT_EQ(a.features(box).sum, b.features(box).sum);
  }
}

TEST(BlockFusion, CroppedToAGridEqualsDenseFusionOnIt) {
  const core::PinholeIntrinsics K = tinyCamera();
  const core::Grid grid = core::Grid::fromBounds({-0.5, -0.5, -0.1}, {0.5, 0.5, 0.6}, 0.02);
  const auto frames = boxViews(K, 6);
  const Dense dense = fuseDense(frames, K, grid);
  core::BlockVolume blocks(latticeOf(grid), kLabels, 0.04f, 0.5f);
  blocks.enableFeatures();
  const VoxelBox crop{Eigen::Vector3i::Zero(), grid.dims};
  fuseBlocks(frames, K, &blocks, &crop);
  expectEqualToDense(blocks, dense);
  int64_t observed = 0;
  for (uint32_t c : dense.semantic.count) observed += c > 0;
  EXPECT_GT(observed, 20000);
  Eigen::Vector3i lo, hi;
  ASSERT_TRUE(blocks.bounds(&lo, &hi));
  EXPECT_TRUE((lo.array() >= 0).all() && (hi.array() <= ((grid.dims.array() + 7) / 8) * 8).all());
}

TEST(BlockFusion, UnboundedFusionHoldsEverythingADenseGridAroundTheScenesSees) {
  const core::PinholeIntrinsics K = tinyCamera();
  // Large enough for every camera and everything behind the box's far side within the band.
  const core::Grid grid = core::Grid::fromBounds({-1.4, -1.4, -0.2}, {1.4, 1.4, 0.9}, 0.02);
  const auto frames = boxViews(K, 5);
  const Dense dense = fuseDense(frames, K, grid);
  core::BlockVolume blocks(latticeOf(grid), kLabels, 0.04f, 0.5f);
  fuseBlocks(frames, K, &blocks);
  expectEqualToDense(blocks, dense);
  // Nothing beyond the dense grid (which the dense result shows to hold every update) and no
  // block without an observed voxel; surface tiers only where the band was.
  Eigen::Vector3i lo, hi;
  ASSERT_TRUE(blocks.bounds(&lo, &hi));
  EXPECT_TRUE((lo.array() >= 0).all() && (hi.array() <= ((grid.dims.array() + 7) / 8) * 8).all());
  size_t surfaces = 0;
  for (size_t s = 0; s < blocks.numBlocks(); ++s) {
    const core::VoxelBlock& b = blocks.block(static_cast<int32_t>(s));
    ASSERT_TRUE(std::any_of(b.count.get(), b.count.get() + core::kBlockVoxels, [](uint32_t c) { return c > 0; }));
    if (!b.surface) continue;
    ++surfaces;
    const float* w = b.surface.get() + core::kBlockVoxels;
    ASSERT_TRUE(std::any_of(w, w + core::kBlockVoxels, [](float x) { return x > 0; }));
  }
  EXPECT_EQ(surfaces, blocks.numSurfaceBlocks());
  // The free space between the cameras and the box needs counts only: most blocks have no surface.
  EXPECT_LT(2 * surfaces, blocks.numBlocks());
  EXPECT_EQ(blocks.bytes(), blocks.numBlocks() * core::BlockVolume::countBytes() + surfaces * blocks.surfaceBytes());
  // And far fewer voxels than the bounding grid's.
  EXPECT_LT(blocks.numBlocks() * core::kBlockVoxels, static_cast<size_t>(grid.numVoxels()) / 2);
}

TEST(BlockFusion, ResultIsIndependentOfThreadCount) {
  const core::PinholeIntrinsics K = tinyCamera();
  const core::VoxelLattice lattice{{0.013, -0.007, 0.002}, 0.02};
  const auto frames = boxViews(K, 4);
  core::BlockVolume a(lattice, kLabels, 0.04f, 0.5f), b(lattice, kLabels, 0.04f, 0.5f);
  a.enableFeatures();
  b.enableFeatures();
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  fuseBlocks(frames, K, &a);
  omp_set_num_threads(std::max(2, threads));
  fuseBlocks(frames, K, &b);
  omp_set_num_threads(threads);
  expectSameBlocks(a, b, lattice);
}

// Frames integrated a few at a time, block by block, give what they give one by one: the
// counts, data term, TSDF (with carving, whose surface tiers are attached mid-frame) and
// features, the same blocks, for either thread count.
TEST(BlockFusion, FramesIntegratedTogetherEqualFramesOneByOne) {
  const core::PinholeIntrinsics K = tinyCamera();
  const core::VoxelLattice lattice{{0.013, -0.007, 0.002}, 0.02};
  const auto frames = boxViews(K, 7);
  MultiSensorFuser one(lattice, kLabels, {"cam"});
  one.enableFeatures();
  for (const core::Frame& f : frames) one.integrate(0, f, K);
  const core::BlockVolume& a = one.blocks(0);
  Eigen::Vector3i lo, hi;
  ASSERT_TRUE(a.bounds(&lo, &hi));
  const core::Grid box = lattice.box(lo, hi);
  const int threads = omp_get_max_threads();
  for (const int t : {1, std::max(2, threads)}) {
    omp_set_num_threads(t);
    MultiSensorFuser together(lattice, kLabels, {"cam"});
    together.enableFeatures();
    for (size_t first = 0; first < frames.size(); first += 3) {
      std::vector<const core::Frame*> batch;
      for (size_t f = first; f < std::min(frames.size(), first + 3); ++f) batch.push_back(&frames[f]);
      together.integrate(0, batch, K);
    }
    const core::BlockVolume& b = together.blocks(0);
    ASSERT_EQ(a.numBlocks(), b.numBlocks()) << t << " threads";
    EXPECT_EQ(a.numSurfaceBlocks(), b.numSurfaceBlocks());
    for (size_t s = 0; s < a.numBlocks(); ++s)
      ASSERT_NE(b.index().find(a.index().coords(static_cast<int32_t>(s))), core::BlockIndex::kAbsent);
    EXPECT_EQ(a.count(box), b.count(box));
    EXPECT_EQ(a.semantic(box).data_term, b.semantic(box).data_term);
    EXPECT_EQ(a.tsdf(box).tsdf, b.tsdf(box).tsdf);
    EXPECT_EQ(a.tsdf(box).weight, b.tsdf(box).weight);
    EXPECT_EQ(a.features(box).sum, b.features(box).sum);
  }
  omp_set_num_threads(threads);
  // Carving reached the surface blocks: the batches were tested on the tricky path.
  const core::TsdfVolume tsdf = a.tsdf(box);
  EXPECT_GT(std::count_if(tsdf.tsdf.begin(), tsdf.tsdf.end(), [](float d) { return d > 0.039f; }), 1000);
}

// The same with thousands of blocks in a batch, more than one 11-bit digit of slots (the
// batch's visits are grouped by slot by a radix sort, digit by digit).
TEST(BlockFusion, BatchesOfThousandsOfBlocksEqualFramesOneByOne) {
  const core::PinholeIntrinsics K = tinyCamera();
  const core::VoxelLattice lattice{{0.013, -0.007, 0.002}, 0.005};
  const auto frames = boxViews(K, 3);
  MultiSensorFuser one(lattice, kLabels, {"cam"}), together(lattice, kLabels, {"cam"});
  for (const core::Frame& f : frames) one.integrate(0, f, K);
  together.integrate(0, {&frames[0], &frames[1], &frames[2]}, K);
  ASSERT_GT(one.blocks(0).numBlocks(), 1u << 11);
  expectSameBlocks(one.blocks(0), together.blocks(0), lattice);
}

// The culling a decoding thread runs alone (no OpenMP team of its own) finds the blocks the
// integration's parallel culling finds, in the same order, and allocating them gives the same
// slots; a culling made for another lattice or label count is refused.
TEST(BlockFusion, CullingInAThreadOfItsOwnFindsTheSameBlocksInTheSameOrder) {
  const core::PinholeIntrinsics K = tinyCamera();
  const core::VoxelLattice lattice{{0.013, -0.007, 0.002}, 0.02};
  const auto frames = boxViews(K, 4);
  const SemanticTsdfIntegrator integrator;
  const int threads = omp_get_max_threads();
  omp_set_num_threads(std::max(2, threads));
  core::BlockVolume parallel(lattice, kLabels, 0.04f, 0.5f), alone(lattice, kLabels, 0.04f, 0.5f);
  size_t blocks = 0, band = 0, in_front = 0;
  for (const core::Frame& f : frames) {
    const FrameCulling a = integrator.cull(f, K, lattice, kLabels, nullptr, /*parallel=*/true);
    const FrameCulling b = integrator.cull(f, K, lattice, kLabels, nullptr, /*parallel=*/false);
    ASSERT_EQ(a.blocks.size(), b.blocks.size());
    for (size_t i = 0; i < a.blocks.size(); ++i) {
      ASSERT_EQ(a.blocks[i].coords, b.blocks[i].coords) << i;
      ASSERT_EQ(a.blocks[i].band, b.blocks[i].band) << i;
      ASSERT_EQ(a.blocks[i].in_front, b.blocks[i].in_front) << i;
      band += a.blocks[i].band;
      in_front += a.blocks[i].in_front;
    }
    blocks += a.blocks.size();
    const FrameBlocks from_frame = integrator.allocate(f, K, &parallel);
    const FrameBlocks from_culling = integrator.allocate(b, &alone);
    EXPECT_EQ(from_frame.slots, from_culling.slots);
    EXPECT_EQ(from_frame.in_front, from_culling.in_front);
    EXPECT_EQ(from_frame.first_new, from_culling.first_new);
  }
  omp_set_num_threads(threads);
  // Both kinds of block occur: those the band may reach, projected voxel by voxel, and those
  // it cannot, in front of it — the image's edge cutting them or not.
  EXPECT_GT(band, 150u);
  EXPECT_GT(in_front, 40u);
  EXPECT_EQ(blocks, band + in_front);
  const FrameCulling c = integrator.cull(frames[0], K, lattice, kLabels);
  core::BlockVolume other_labels(lattice, kLabels + 1, 0.04f, 0.5f);
  EXPECT_THROW(integrator.allocate(c, &other_labels), std::invalid_argument);
  core::BlockVolume other_lattice({{0.0, -0.007, 0.002}, 0.02}, kLabels, 0.04f, 0.5f);
  EXPECT_THROW(integrator.allocate(c, &other_lattice), std::invalid_argument);
  EXPECT_EQ(other_labels.numBlocks() + other_lattice.numBlocks(), 0u);
}

// A batch whose later frame is rejected leaves the volume as it was: no empty blocks from the
// frames allocated before it.
TEST(BlockFusion, ABatchWithABadFrameLeavesNoBlocksBehind) {
  const core::PinholeIntrinsics K = tinyCamera();
  const core::VoxelLattice lattice{{0.013, -0.007, 0.002}, 0.02};
  auto frames = boxViews(K, 3);
  MultiSensorFuser fuser(lattice, kLabels, {"cam"});
  fuser.integrate(0, frames[0], K);
  const size_t before = fuser.blocks(0).numBlocks();
  frames[2].labels(3, 4) = kLabels;  // classes are 0 … K − 2
  try {
    fuser.integrate(0, {&frames[1], &frames[2]}, K);
    FAIL() << "a label beyond the classes was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("class " + std::to_string(kLabels)), std::string::npos) << e.what();
  }
  EXPECT_EQ(fuser.blocks(0).numBlocks(), before);
  std::vector<const core::Frame*> too_many(SemanticTsdfIntegrator::kMaxFrameBatch + 1, &frames[0]);
  EXPECT_THROW(fuser.integrate(0, too_many, K), std::invalid_argument);
  EXPECT_EQ(fuser.blocks(0).numBlocks(), before);
}

// `fuse` and `reconstruct` combine the sensors straight from their blocks; the dense copies are
// the reference. Two sensors with different views, so that voxels seen by one, by both and by
// neither occur, on a box reaching beyond every block.
TEST(BlockFusion, StandardDataTermFromBlocksIsTheDenseOneBitForBit) {
  const core::PinholeIntrinsics K = tinyCamera();
  const core::VoxelLattice lattice{{0.013, -0.007, 0.002}, 0.02};
  const auto frames = boxViews(K, 6);
  core::BlockVolume a(lattice, kLabels, 0.04f, 0.5f), b(lattice, kLabels, 0.04f, 0.5f);
  fuseBlocks({frames.begin(), frames.begin() + 4}, K, &a);
  fuseBlocks({frames.begin() + 3, frames.end()}, K, &b);
  Eigen::Vector3i lo, hi;
  ASSERT_TRUE(a.bounds(&lo, &hi));
  const core::Grid box = lattice.box(lo - Eigen::Vector3i::Constant(5), hi + Eigen::Vector3i(3, 9, 1));
  const core::SemanticVolume sa = a.semantic(box), sb = b.semantic(box);
  std::vector<uint8_t> observed;
  const std::vector<float> fused = uniformDataTerm({&a, &b}, box, &observed);
  const std::vector<float> dense = uniformDataTerm({&sa, &sb});
  ASSERT_EQ(fused.size(), dense.size());
  EXPECT_EQ(0, std::memcmp(fused.data(), dense.data(), dense.size() * sizeof(float)));
  EXPECT_EQ(observed, observedMask({&sa, &sb}));
  const std::vector<float> own = uniformDataTerm({&b}, box), own_dense = uniformDataTerm({&sb});
  EXPECT_EQ(0, std::memcmp(own.data(), own_dense.data(), own.size() * sizeof(float)));
  EXPECT_EQ(a.count(box), sa.count);
  std::vector<uint8_t> marked(static_cast<size_t>(box.numVoxels()), 0);
  a.markObserved(box, marked.data());
  b.markObserved(box, marked.data());
  EXPECT_EQ(marked, observed);
  // All three kinds of voxel are there.
  int64_t by_one = 0, by_both = 0, by_none = 0;
  for (int64_t v = 0; v < box.numVoxels(); ++v) {
    const int n = (sa.count[v] > 0) + (sb.count[v] > 0);
    by_one += n == 1;
    by_both += n == 2;
    by_none += n == 0;
  }
  EXPECT_GT(by_one, 1000);
  EXPECT_GT(by_both, 1000);
  EXPECT_GT(by_none, 1000);
}

// The volume `cut(z0, nz, out)` writes slab by slab, for slabs of 1, 2, 3, … slices: every z0
// and thickness the archive writer's pieces can ask for.
template <typename T, typename Cut>
std::vector<T> bySlabs(const core::Grid& grid, int channels, Cut&& cut) {
  const int64_t slice = int64_t(grid.dims.x()) * grid.dims.y() * channels;
  std::vector<T> out(static_cast<size_t>(grid.numVoxels() * channels), T(77));
  for (int z0 = 0, nz = 1; z0 < grid.dims.z(); z0 += nz, ++nz) {
    nz = std::min(nz, grid.dims.z() - z0);
    cut(z0, nz, out.data() + z0 * slice);
  }
  return out;
}

// What `fuse` writes slab by slab (volumes.npz) is the dense volumes' bytes: each sensor's TSDF,
// weight and counts, the fused TSDF and the standard data term.
TEST(BlockFusion, SlicesCutFromTheBlocksAreTheDenseVolumes) {
  const core::PinholeIntrinsics K = tinyCamera();
  const core::VoxelLattice lattice{{0.013, -0.007, 0.002}, 0.02};
  const auto frames = boxViews(K, 6);
  MultiSensorFuser fuser(lattice, kLabels, {"a", "b"});
  for (size_t f = 0; f < frames.size(); ++f) fuser.integrate(f < 4 ? 0 : 1, frames[f], K);
  const core::Grid& grid = fuser.grid();
  using Array = MultiSensorFuser::TsdfArray;
  const core::TsdfVolume fused = fuser.fusedTsdf();
  for (const Array array : {Array::kDistance, Array::kWeight}) {
    const auto pick = [array](const core::TsdfVolume& v) { return array == Array::kDistance ? v.tsdf : v.weight; };
    for (size_t s = 0; s < 2; ++s)
      EXPECT_EQ(bySlabs<float>(grid, 1, [&](int z0, int nz, float* out) { fuser.tsdfSlices(s, array, z0, nz, out); }),
                pick(fuser.tsdf(s)))
          << "sensor " << s;
    EXPECT_EQ(bySlabs<float>(grid, 1, [&](int z0, int nz, float* out) { fuser.fusedTsdfSlices(array, z0, nz, out); }),
              pick(fused));
  }
  for (size_t s = 0; s < 2; ++s)
    EXPECT_EQ(bySlabs<uint32_t>(grid, 1, [&](int z0, int nz, uint32_t* out) { fuser.countSlices(s, z0, nz, out); }),
              fuser.blocks(s).count(grid))
        << "sensor " << s;
  EXPECT_EQ(bySlabs<float>(grid, kLabels, [&](int z0, int nz, float* out) { fuser.standardDataTermSlices(z0, nz, out); }),
            fuser.standardDataTerm());
  // Both sensors saw much of the box, so the fused TSDF is a mean there, not a copy.
  int64_t both = 0;
  for (int64_t v = 0; v < grid.numVoxels(); ++v) both += fuser.tsdf(0).weight[v] > 0 && fuser.tsdf(1).weight[v] > 0;
  EXPECT_GT(both, 100);
}

// A wall seen at 1 m, then twice at 1.3 m (moved, or a misaligned earlier view): carving free
// space removes the stale surface from the TSDF; the semantic data term does not change.
TEST(BlockFusion, CarvingFreeSpaceRemovesAStaleSurfaceFromTheTsdfOnly) {
  const core::PinholeIntrinsics K = tinyCamera();
  const core::Grid grid = core::Grid::fromBounds({-0.3, -0.2, 0.6}, {0.3, 0.2, 1.4}, 0.02);
  std::vector<core::Frame> frames(3);
  for (size_t i = 0; i < frames.size(); ++i) {
    frames[i].depth_m = core::DepthImage(K.width, K.height, 1, i == 0 ? 1.0f : 1.3f);
    frames[i].labels = core::LabelImage(K.width, K.height, 1, 0);
  }
  IntegratorOptions carving;
  carving.carve_free_space = true;
  core::BlockVolume plain(latticeOf(grid), kLabels, 0.04f, 0.5f), carved(latticeOf(grid), kLabels, 0.04f, 0.5f);
  fuseBlocks(frames, K, &plain);
  fuseBlocks(frames, K, &carved, nullptr, carving);
  const core::TsdfVolume tp = plain.tsdf(grid), tc = carved.tsdf(grid);
  const int i = grid.dims.x() / 2, j = grid.dims.y() / 2;
  const int k_old = static_cast<int>(std::lround((1.01 - grid.origin_m.z()) / 0.02));  // just behind the old wall
  const int64_t v = grid.index(i, j, k_old);
  ASSERT_NEAR(grid.voxelCenter(i, j, k_old).z(), 1.01, 1e-9);
  EXPECT_EQ(tp.weight[v], 1.f);  // without: only the first view's −1 cm there
  EXPECT_NEAR(tp.tsdf[v], -0.01f, 1e-6);
  EXPECT_EQ(tc.weight[v], 3.f);  // with: the later views' +δ averaged in
  EXPECT_NEAR(tc.tsdf[v], (-0.01f + 2 * 0.04f) / 3, 1e-6);
  // No zero crossing left near 1 m along the centre ray; the new one at 1.3 m in both.
  int crossings_plain = 0, crossings_carved = 0;
  for (int k = 0; k + 1 < grid.dims.z(); ++k) {
    const int64_t a = grid.index(i, j, k), b = grid.index(i, j, k + 1);
    if (tp.weight[a] > 0 && tp.weight[b] > 0 && (tp.tsdf[a] > 0) != (tp.tsdf[b] > 0)) ++crossings_plain;
    if (tc.weight[a] > 0 && tc.weight[b] > 0 && (tc.tsdf[a] > 0) != (tc.tsdf[b] > 0)) ++crossings_carved;
  }
  EXPECT_EQ(crossings_plain, 2);
  EXPECT_EQ(crossings_carved, 1);
  EXPECT_EQ(plain.semantic(grid).data_term, carved.semantic(grid).data_term);
  EXPECT_EQ(plain.semantic(grid).count, carved.semantic(grid).count);
  // Dense volumes cannot carve.
  core::SemanticVolume sem(grid, kLabels);
  core::TsdfVolume tsdf(grid, 0.04f);
  EXPECT_THROW(SemanticTsdfIntegrator(carving).integrate(frames[0], K, &sem, &tsdf), std::invalid_argument);
}

TEST(BlockFusion, DenseBoxesMustLieOnTheLattice) {
  const core::BlockVolume blocks({{0, 0, 0}, 0.05}, kLabels, 0.1f, 0.5f);
  core::Grid g = core::Grid::fromBounds({0, 0, 0}, {1, 1, 1}, 0.05);
  g.origin_m = {0.1, -0.25, 2.0};  // whole voxels away: fine, and unobserved
  const core::SemanticVolume s = blocks.semantic(g);
  EXPECT_TRUE(std::all_of(s.count.begin(), s.count.end(), [](uint32_t c) { return c == 0; }));
  EXPECT_EQ(blocks.tsdf(g).tsdf[0], 0.1f);
  g.origin_m.x() += 0.01;  // a fifth of a voxel off
  EXPECT_THROW(blocks.semantic(g), std::invalid_argument);
  g.origin_m.x() -= 0.01;
  g.voxel_size_m = 0.04;
  EXPECT_THROW(blocks.tsdf(g), std::invalid_argument);
  EXPECT_THROW(blocks.features(core::Grid::fromBounds({0, 0, 0}, {1, 1, 1}, 0.05)), std::invalid_argument);
}

TEST(BlockIndex, CompactingTheTailKeepsOrderAndLookups) {
  core::BlockIndex index;
  for (int i = 0; i < 6; ++i) EXPECT_EQ(index.insert({i, -i, 2 * i}), i);
  EXPECT_EQ(index.insert({3, -3, 6}), 3);  // present: same slot
  EXPECT_EQ(index.compactTail(2, {3, 5}), 4u);
  EXPECT_EQ(index.find({0, 0, 0}), 0);
  EXPECT_EQ(index.find({1, -1, 2}), 1);
  EXPECT_EQ(index.find({3, -3, 6}), 2);
  EXPECT_EQ(index.find({5, -5, 10}), 3);
  EXPECT_EQ(index.find({2, -2, 4}), core::BlockIndex::kAbsent);
  EXPECT_EQ(index.find({4, -4, 8}), core::BlockIndex::kAbsent);
  EXPECT_EQ(index.coords(3), Eigen::Vector3i(5, -5, 10));
  EXPECT_THROW(index.insert({core::BlockIndex::kCoordLimit, 0, 0}), std::out_of_range);
  EXPECT_EQ(core::blockOf({-1, -8, -9}), Eigen::Vector3i(-1, -1, -2));
  EXPECT_EQ(core::blockOf({0, 7, 8}), Eigen::Vector3i(0, 0, 1));
}

}  // namespace
}  // namespace semfuse::fusion
