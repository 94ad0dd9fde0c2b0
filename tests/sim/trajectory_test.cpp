#include "sim/trajectory.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/synthetic.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace semfuse::sim {
namespace {

// An axis-aligned box solid and its 12 triangles, built here so that the hand-made room does
// not depend on the scene generator's mesh code.
void addBoxSolid(Scene& s, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, int label,
                 bool structure) {
  Solid solid;
  solid.centre = (lo + hi) / 2;
  solid.half_extent = (hi - lo) / 2;
  solid.label = label;
  solid.structure = structure;
  s.solids.push_back(solid);
  auto p = [&](int i) {
    return Eigen::Vector3f(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(),
                           i & 4 ? hi.z() : lo.z());
  };
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    for (const auto& tri : {std::array<int, 3>{f[0], f[1], f[2]}, {f[0], f[2], f[3]}}) {
      const int i = static_cast<int>(s.mesh.vertices.size());
      for (int k : tri) s.mesh.vertices.push_back(p(k));
      s.mesh.triangles.emplace_back(i, i + 1, i + 2);
      s.triangle_label.push_back(static_cast<uint8_t>(label));
      s.triangle_material.push_back(0);
    }
  }
}

/// A 5 × 4 × 2.6 m room with a bed, a table, a tall cabinet against a wall and a shelf column
/// standing in the middle of the room.
Scene handBuiltRoom() {
  Scene s;
  s.classes = {"ceiling", "floor", "wall", "window",    "chair",  "bed",
               "sofa",    "table", "tvs",  "furniture", "objects"};
  s.materials = {Material{}};
  s.height_m = 2.6f;
  s.footprint = {Eigen::Vector4f(0, 0, 5, 4)};
  addBoxSolid(s, {-0.1f, -0.1f, -0.1f}, {5.1f, 4.1f, 0}, 1, true);
  addBoxSolid(s, {-0.1f, -0.1f, 2.6f}, {5.1f, 4.1f, 2.7f}, 0, true);
  addBoxSolid(s, {-0.1f, -0.1f, 0}, {0, 4.1f, 2.6f}, 2, true);
  addBoxSolid(s, {5, -0.1f, 0}, {5.1f, 4.1f, 2.6f}, 2, true);
  addBoxSolid(s, {0, -0.1f, 0}, {5, 0, 2.6f}, 2, true);
  addBoxSolid(s, {0, 4, 0}, {5, 4.1f, 2.6f}, 2, true);
  addBoxSolid(s, {0.2f, 0.2f, 0}, {2.2f, 1.8f, 0.55f}, 5, false);  // bed
  addBoxSolid(s, {3.3f, 2.6f, 0}, {4.5f, 3.4f, 0.75f}, 7, false);  // table
  addBoxSolid(s, {4.4f, 0.2f, 0}, {4.95f, 1.4f, 2.1f}, 9, false);  // tall cabinet
  addBoxSolid(s, {2.4f, 1.9f, 0}, {2.7f, 2.2f, 2.0f}, 9, false);   // column in the middle
  return s;
}

struct Checks {
  double max_step_m = 0.12;
  double max_turn_rad = 0.36;
};

void expectValidTrajectory(const Scene& scene, const Renderer& renderer,
                           const std::vector<core::RigidTransform>& poses,
                           const TrajectoryOptions& options, const Checks& checks = {}) {
  ASSERT_EQ(static_cast<int>(poses.size()), options.num_poses);
  const core::PinholeIntrinsics K = test::tinyCamera();
  int seeing = 0;
  double mean_coverage = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    SCOPED_TRACE("pose " + std::to_string(i));
    const Eigen::Vector3d t = poses[i].translation();
    const Eigen::Matrix3d& R = poses[i].rotation();
    EXPECT_GE(t.z(), options.min_height_m);
    EXPECT_LE(t.z(), options.max_height_m);
    const Eigen::Vector3f p = t.cast<float>();
    EXPECT_TRUE(scene.inAir(p));
    for (const Solid& s : scene.solids) EXPECT_FALSE(s.contains(p));
    // Clearance, checked independently of the generator's probe set: 200 directions.
    for (int k = 0; k < 200; ++k) {
      const double z = 1 - 2 * (k + 0.5) / 200, r = std::sqrt(1 - z * z), phi = k * 2.39996;
      const Eigen::Vector3f d(r * std::cos(phi), r * std::sin(phi), z);
      EXPECT_FALSE(renderer.castRay(p, d, 0.98f * options.min_clearance_m, nullptr)) << k;
    }
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-9);
    EXPECT_NEAR(R.determinant(), 1, 1e-9);
    EXPECT_LT(R.col(1).z(), 0) << "camera y must point roughly down";
    EXPECT_NEAR(R.col(0).z(), 0, 1e-9) << "no roll: camera x stays horizontal";
    const auto& next = poses[(i + 1) % poses.size()];  // the loop is closed
    EXPECT_LT((next.translation() - t).norm(), checks.max_step_m);
    const double turn =
        std::acos(std::clamp(((R.transpose() * next.rotation()).trace() - 1) / 2, -1.0, 1.0));
    EXPECT_LT(turn, checks.max_turn_rad);
    // The camera sees geometry: most pixels have depth.
    const RenderedView view =
        renderer.render(K, poses[i], RenderRequest{false, false, false, false, false});
    int valid = 0;
    for (float d : view.depth_m.storage()) valid += d > 0;
    const double coverage = static_cast<double>(valid) / view.depth_m.size();
    mean_coverage += coverage / poses.size();
    seeing += coverage > 0.5;
  }
  EXPECT_GE(seeing, 0.9 * poses.size());
  EXPECT_GT(mean_coverage, 0.8);
}

TEST(Trajectory, HandBuiltRoomLoopIsValid) {
  const Scene scene = handBuiltRoom();
  const Renderer renderer(scene);
  const TrajectoryOptions options;
  for (uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    expectValidTrajectory(scene, renderer, generateTrajectory(scene, renderer, seed, options),
                          options);
  }
}

TEST(Trajectory, GeneratedRoomsLoopsAreValid) {
  TrajectoryOptions options;
  for (uint64_t seed : {1, 2, 3, 4, 5, 6}) {
    SCOPED_TRACE("room seed " + std::to_string(seed));
    const Scene scene = generateRoom(seed);
    const Renderer renderer(scene);
    expectValidTrajectory(scene, renderer, generateTrajectory(scene, renderer, seed, options),
                          options);
  }
}

TEST(Trajectory, LookTargetsSweepTheRoom) {
  // Over the loop the viewing direction turns around: headings cover most of the circle.
  const Scene scene = handBuiltRoom();
  const Renderer renderer(scene);
  const auto poses = generateTrajectory(scene, renderer, 7);
  std::vector<bool> sector(8, false);
  for (const auto& T : poses) {
    const Eigen::Vector3d z = T.rotation().col(2);
    const double heading = std::atan2(z.y(), z.x()) + M_PI;
    sector[std::min(7, static_cast<int>(heading / (2 * M_PI) * 8))] = true;
  }
  EXPECT_GE(std::count(sector.begin(), sector.end(), true), 6);
}

TEST(Trajectory, DeterministicForASeed) {
  const Scene scene = handBuiltRoom();
  const Renderer renderer(scene);
  const auto a = generateTrajectory(scene, renderer, 42);
  const auto b = generateTrajectory(scene, renderer, 42);
  const auto c = generateTrajectory(scene, renderer, 43);
  ASSERT_EQ(a.size(), b.size());
  double diff = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].matrix(), b[i].matrix());
    diff += (a[i].translation() - c[i].translation()).norm();
  }
  EXPECT_GT(diff, 1.0);
}

TEST(Trajectory, OptionsAreHonoured) {
  const Scene scene = handBuiltRoom();
  const Renderer renderer(scene);
  TrajectoryOptions options;
  options.num_poses = 300;
  options.min_height_m = 1.4;
  options.max_height_m = 1.5;
  options.min_clearance_m = 0.6;
  options.duration_s = 20;
  expectValidTrajectory(scene, renderer, generateTrajectory(scene, renderer, 5, options), options,
                        {0.06, 0.2});
}

TEST(Trajectory, PitchRangeTiltsTheViewsWithinItsLimits) {
  // Generated rooms: looking up (20…35°) sees the ceiling far more than looking down (−35…−20°).
  auto meanPitch = [](const std::vector<core::RigidTransform>& poses, double* lo, double* hi) {
    double sum = 0;
    *lo = 90, *hi = -90;
    for (const auto& T : poses) {
      const double p = std::asin(std::clamp(T.rotation().col(2).z(), -1.0, 1.0)) * 180 / M_PI;  // forward = z
      sum += p, *lo = std::min(*lo, p), *hi = std::max(*hi, p);
    }
    return sum / poses.size();
  };
  double up_mean = 0, down_mean = 0;
  for (uint64_t seed : {1, 2, 3}) {
    const Scene scene = generateRoom(seed);
    const Renderer renderer(scene);
    TrajectoryOptions up, down;
    up.min_pitch_deg = 20, up.max_pitch_deg = 35;
    down.min_pitch_deg = -35, down.max_pitch_deg = -20;
    double lo = 0, hi = 0;
    up_mean += meanPitch(generateTrajectory(scene, renderer, seed, up), &lo, &hi) / 3;
    EXPECT_LE(hi, 45 + 1e-6);  // max + 10°
    down_mean += meanPitch(generateTrajectory(scene, renderer, seed, down), &lo, &hi) / 3;
    EXPECT_GE(lo, -55 - 1e-6);  // min − 20°
  }
  std::printf("mean pitch: looking up %.1f deg, looking down %.1f deg\n", up_mean, down_mean);
  EXPECT_GT(up_mean, down_mean + 15);
  TrajectoryOptions bad;
  bad.min_pitch_deg = 10, bad.max_pitch_deg = -10;
  const Scene scene = handBuiltRoom();
  EXPECT_THROW(generateTrajectory(scene, Renderer(scene), 1, bad), std::invalid_argument);
}

TEST(Trajectory, ImpossibleRequestsThrow) {
  const Scene scene = handBuiltRoom();
  const Renderer renderer(scene);
  TrajectoryOptions options;
  options.min_clearance_m = 2.5;  // more than half the room's width
  EXPECT_THROW(generateTrajectory(scene, renderer, 1, options), std::runtime_error);
  options = {};
  options.min_height_m = 2.8;  // above the ceiling
  options.max_height_m = 3.0;
  EXPECT_THROW(generateTrajectory(scene, renderer, 1, options), std::runtime_error);
  options = {};
  options.num_poses = 0;
  EXPECT_THROW(generateTrajectory(scene, renderer, 1, options), std::invalid_argument);
  options = {};
  options.min_height_m = 2;
  options.max_height_m = 1;
  EXPECT_THROW(generateTrajectory(scene, renderer, 1, options), std::invalid_argument);
}

}  // namespace
}  // namespace semfuse::sim
