#include "fusion/semantic_tsdf_integrator.h"

#include "common/synthetic.h"
#include "core/grid.h"

#include <gtest/gtest.h>
#include <omp.h>

namespace semfuse::fusion {
namespace {

using test::tinyCamera;

/// Dense volumes cannot carve free space into the TSDF (that needs voxel blocks).
IntegratorOptions denseOptions() {
  IntegratorOptions o;
  o.carve_free_space = false;
  return o;
}

// Camera at the origin looking along +z (camera frame = world frame); the plane z = 1 m gives
// a constant depth image of exactly 1 m.
struct PlaneSetup {
  core::PinholeIntrinsics K = tinyCamera();
  core::Grid grid = core::Grid::fromBounds({-0.3, -0.2, 0.6}, {0.3, 0.2, 1.4}, 0.02);
  core::Frame frame;
  PlaneSetup() { frame.depth_m = core::DepthImage(K.width, K.height, 1, 1.0f); }
  bool projects(const Eigen::Vector3d& p) const {
    const Eigen::Vector2d uv = K.project(p);
    return uv.x() + 0.5 >= 0 && uv.x() + 0.5 < K.width && uv.y() + 0.5 >= 0 &&
           uv.y() + 0.5 < K.height;
  }
};

TEST(SemanticTsdfIntegrator, TsdfOfFrontoParallelPlaneIsAnalyticSignedDistance) {
  PlaneSetup s;
  core::TsdfVolume tsdf(s.grid, 0.04f);
  SemanticTsdfIntegrator integrator;  // band 2 voxels = 0.04 m
  integrator.integrate(s.frame, s.K, nullptr, &tsdf);
  int in_band = 0;
  for (int k = 0; k < s.grid.dims.z(); ++k)
    for (int j = 0; j < s.grid.dims.y(); ++j)
      for (int i = 0; i < s.grid.dims.x(); ++i) {
        const Eigen::Vector3d p = s.grid.voxelCenter(i, j, k);
        const int64_t idx = s.grid.index(i, j, k);
        const double sd = 1.0 - p.z();
        if (s.projects(p) && std::abs(sd) <= 0.04 - 1e-6) {
          ++in_band;
          ASSERT_EQ(tsdf.weight[idx], 1.f) << "voxel " << i << "," << j << "," << k;
          EXPECT_NEAR(tsdf.tsdf[idx], sd, 1e-6);
        } else if (std::abs(sd) > 0.04 + 1e-6) {
          EXPECT_EQ(tsdf.weight[idx], 0.f);
        }
      }
  // Voxel centres at z = 0.61 … 1.39 step 0.02: |1 − z| < 0.04 for z = 0.97, 0.99, 1.01, 1.03.
  EXPECT_GT(in_band, 4 * 100);
}

TEST(SemanticTsdfIntegrator, DataTermSignsInFrontBehindAndFarInFront) {
  PlaneSetup s;
  const int K = 4;  // three classes + free
  s.frame.labels = core::LabelImage(s.K.width, s.K.height, 1, 2);
  core::SemanticVolume sem(s.grid, K);
  SemanticTsdfIntegrator integrator;
  integrator.integrate(s.frame, s.K, &sem, nullptr);
  const int ci = s.grid.dims.x() / 2, cj = s.grid.dims.y() / 2;
  auto at = [&](double z) {
    const int k = static_cast<int>(std::lround(s.grid.worldToVoxel({0, 0, z}).z()));
    return s.grid.index(ci, cj, k);
  };
  const double delta = 0.04;
  // Just in front of the surface (sd = +0.03 m): cost sd/δ > 0 for the observed class only.
  int64_t v = at(0.97);
  const double sd_front = 1.0 - s.grid.voxelCenter(ci, cj, s.grid.coords(v).z()).z();
  EXPECT_NEAR(sem.data_term[v * K + 2], sd_front / delta, 1e-5);
  EXPECT_GT(sem.data_term[v * K + 2], 0);
  EXPECT_EQ(sem.data_term[v * K + 0], 0);
  EXPECT_EQ(sem.data_term[v * K + 3], 0);
  EXPECT_EQ(sem.count[v], 1u);
  // Just behind (sd = −0.03 m): negative cost = evidence for the class.
  v = at(1.03);
  EXPECT_LT(sem.data_term[v * K + 2], 0);
  EXPECT_NEAR(sem.data_term[v * K + 2], -0.75, 1e-5);
  // Far in front: free space gets −0.5, classes nothing.
  v = at(0.7);
  EXPECT_FLOAT_EQ(sem.data_term[v * K + 3], -0.5f);
  EXPECT_EQ(sem.data_term[v * K + 2], 0);
  EXPECT_EQ(sem.count[v], 1u);
  // Far behind: unobserved.
  v = at(1.3);
  for (int l = 0; l < K; ++l) EXPECT_EQ(sem.data_term[v * K + l], 0);
  EXPECT_EQ(sem.count[v], 0u);
}

TEST(SemanticTsdfIntegrator, FrameWithoutLabelsSpreadsEvidenceUniformly) {
  PlaneSetup s;
  const int K = 3;
  core::SemanticVolume sem(s.grid, K);
  SemanticTsdfIntegrator().integrate(s.frame, s.K, &sem, nullptr);
  const int64_t v = s.grid.index(s.grid.dims.x() / 2, s.grid.dims.y() / 2,
                                 static_cast<int>(std::lround(s.grid.worldToVoxel({0, 0, 1.01}).z())));
  // Voxel centre z = 1.01: sd/δ = −0.01/0.04 = −0.25, split evenly over the 2 classes.
  EXPECT_NEAR(sem.data_term[v * K + 0], -0.125, 1e-5);
  EXPECT_NEAR(sem.data_term[v * K + 1], -0.125, 1e-5);
}

TEST(SemanticTsdfIntegrator, ProbabilityMapWeightsTheBandUpdate) {
  PlaneSetup s;
  const int K = 3;
  s.frame.label_probs = core::Image<float>(s.K.width, s.K.height, 2, 0.f);
  for (int v = 0; v < s.K.height; ++v)
    for (int u = 0; u < s.K.width; ++u) {
      s.frame.label_probs(u, v, 0) = 0.8f;
      s.frame.label_probs(u, v, 1) = 0.2f;
    }
  core::SemanticVolume sem(s.grid, K);
  SemanticTsdfIntegrator().integrate(s.frame, s.K, &sem, nullptr);
  const int64_t v = s.grid.index(s.grid.dims.x() / 2, s.grid.dims.y() / 2,
                                 static_cast<int>(std::lround(s.grid.worldToVoxel({0, 0, 1.01}).z())));
  EXPECT_NEAR(sem.data_term[v * K + 0], 0.8 * -0.25, 1e-5);  // sd/δ = −0.25 at z = 1.01
  EXPECT_NEAR(sem.data_term[v * K + 1], 0.2 * -0.25, 1e-5);
}

TEST(SemanticTsdfIntegrator, InvalidDepthPixelsLeaveVoxelsUnobserved) {
  PlaneSetup s;
  s.frame.depth_m = core::DepthImage(s.K.width, s.K.height, 1, 0.f);
  core::SemanticVolume sem(s.grid, 2);
  core::TsdfVolume tsdf(s.grid, 0.04f);
  const IntegrationStats stats = SemanticTsdfIntegrator(denseOptions()).integrate(s.frame, s.K, &sem, &tsdf);
  EXPECT_EQ(stats.voxels_updated, 0);
  EXPECT_EQ(stats.blocks_processed, 0);
  for (uint32_t c : sem.count) ASSERT_EQ(c, 0u);
}

TEST(SemanticTsdfIntegrator, RejectsMismatchedDepthSizeAndLabels) {
  PlaneSetup s;
  core::SemanticVolume sem(s.grid, 3);
  core::PinholeIntrinsics wrong = s.K;
  wrong.width = 64;
  EXPECT_THROW(SemanticTsdfIntegrator().integrate(s.frame, wrong, &sem, nullptr),
               std::invalid_argument);
  s.frame.labels = core::LabelImage(s.K.width, s.K.height, 1, 5);  // class 5 ≥ K − 1
  EXPECT_THROW(SemanticTsdfIntegrator().integrate(s.frame, s.K, &sem, nullptr),
               std::invalid_argument);
}

using test::boxViews;

TEST(SemanticTsdfIntegrator, RepeatingEveryFrameLeavesNormalisedDataTermUnchanged) {
  const core::PinholeIntrinsics K = tinyCamera();
  const core::Grid grid = core::Grid::fromBounds({-0.5, -0.5, -0.1}, {0.5, 0.5, 0.6}, 0.025);
  const auto frames = boxViews(K, 6);
  SemanticTsdfIntegrator integrator;
  core::SemanticVolume once(grid, 3), twice(grid, 3);
  for (const auto& f : frames) integrator.integrate(f, K, &once, nullptr);
  for (const auto& f : frames) {
    integrator.integrate(f, K, &twice, nullptr);
    integrator.integrate(f, K, &twice, nullptr);
  }
  const auto a = once.normalisedDataTerm(), b = twice.normalisedDataTerm();
  int64_t observed = 0;
  for (size_t v = 0; v < once.count.size(); ++v) {
    ASSERT_EQ(twice.count[v], 2 * once.count[v]);
    observed += once.count[v] > 0;
  }
  EXPECT_GT(observed, 1000);
  for (size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], 1e-6) << "entry " << i;
}

// Straightforward reference: every voxel, no culling, double precision.
void referenceIntegrate(const core::Frame& f, const core::PinholeIntrinsics& K, double band,
                        core::SemanticVolume* sem) {
  const core::RigidTransform T = f.T_world_camera.inverse();
  const int Kl = sem->num_labels;
  for (int64_t idx = 0; idx < sem->grid.numVoxels(); ++idx) {
    const Eigen::Vector3i c = sem->grid.coords(idx);
    const Eigen::Vector3d p = T * sem->grid.voxelCenter(c.x(), c.y(), c.z());
    if (p.z() < 0.05) continue;
    const int u = static_cast<int>(std::floor(K.fx * p.x() / p.z() + K.cx + 0.5));
    const int v = static_cast<int>(std::floor(K.fy * p.y() / p.z() + K.cy + 0.5));
    if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
    const double D = f.depth_m(u, v);
    if (D < 0.05) continue;
    const double sd = D - p.z();
    if (sd < -band) continue;
    if (sd <= band) {
      sem->data_term[idx * Kl + f.labels(u, v)] += static_cast<float>(sd / band);
    } else {
      sem->data_term[idx * Kl + Kl - 1] -= 0.5f;
    }
    ++sem->count[idx];
  }
}

TEST(SemanticTsdfIntegrator, BlockCullingMatchesBruteForceReference) {
  const core::PinholeIntrinsics K = tinyCamera();
  const core::Grid grid = core::Grid::fromBounds({-0.7, -0.7, -0.1}, {0.7, 0.7, 0.7}, 0.02);
  const auto frames = boxViews(K, 5);
  core::SemanticVolume fast(grid, 3), ref(grid, 3);
  SemanticTsdfIntegrator integrator;
  for (const auto& f : frames) {
    const IntegrationStats stats = integrator.integrate(f, K, &fast, nullptr);
    EXPECT_LT(stats.blocks_processed, stats.blocks_total);  // culling does cull
    referenceIntegrate(f, K, 0.04, &ref);
  }
  // Single vs double precision may round a voxel onto a neighbouring pixel at pixel borders;
  // anything beyond that (a culled block) would differ in many voxels.
  int64_t differ = 0, observed = 0;
  for (size_t v = 0; v < ref.count.size(); ++v) {
    observed += ref.count[v] > 0;
    differ += fast.count[v] != ref.count[v];
  }
  EXPECT_GT(observed, 20000);
  EXPECT_LT(differ, observed / 2000 + 5) << differ << " of " << observed << " voxels differ";
}

TEST(SemanticTsdfIntegrator, ResultIsIndependentOfThreadCount) {
  const core::PinholeIntrinsics K = tinyCamera();
  const core::Grid grid = core::Grid::fromBounds({-0.5, -0.5, -0.1}, {0.5, 0.5, 0.6}, 0.02);
  const auto frames = boxViews(K, 4);
  core::SemanticVolume a(grid, 3), b(grid, 3);
  core::TsdfVolume ta(grid, 0.04f), tb(grid, 0.04f);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  for (const auto& f : frames) SemanticTsdfIntegrator(denseOptions()).integrate(f, K, &a, &ta);
  omp_set_num_threads(std::max(2, threads));
  for (const auto& f : frames) SemanticTsdfIntegrator(denseOptions()).integrate(f, K, &b, &tb);
  omp_set_num_threads(threads);
  EXPECT_EQ(a.data_term, b.data_term);
  EXPECT_EQ(a.count, b.count);
  EXPECT_EQ(ta.tsdf, tb.tsdf);
}

}  // namespace
}  // namespace semfuse::fusion
