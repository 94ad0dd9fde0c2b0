#include "sim/box_scene.h"

#include "core/palette.h"

#include <cmath>
#include <limits>

namespace semfuse::sim {

namespace {
enum Sscnet { kCeiling, kFloor, kWall, kWindow, kChair, kBed, kSofa, kTable, kTvs, kFurniture, kObjects };

bool inside(const LabelledBox& b, const Eigen::Vector3d& p) {
  return (p.array() >= b.lo.array()).all() && (p.array() <= b.hi.array()).all();
}
}  // namespace

BoxScene demoRoom() {
  BoxScene s;
  s.classes = core::sscnetClasses();
  const double X = 4.0, Y = 3.5, H = 2.6, t = 0.1;
  s.room_lo = {0, 0, 0};
  s.room_hi = {X, Y, H};
  auto add = [&](Eigen::Vector3d lo, Eigen::Vector3d hi, int label) { s.boxes.push_back({lo, hi, label}); };
  // Furniture first: it wins over the structure where they touch.
  add({0.1, 0.2, 0.0}, {2.1, 1.6, 0.5}, kBed);
  add({0.0, 0.2, 0.0}, {0.1, 1.6, 1.0}, kBed);  // headboard
  add({2.6, 2.0, 0.70}, {3.6, 2.8, 0.75}, kTable);
  for (double lx : {2.62, 3.53})
    for (double ly : {2.02, 2.73}) add({lx, ly, 0.0}, {lx + 0.05, ly + 0.05, 0.70}, kTable);
  add({3.0, 2.3, 0.75}, {3.2, 2.45, 0.93}, kObjects);
  add({2.85, 1.45, 0.0}, {3.3, 1.9, 0.45}, kChair);    // seat block
  add({2.85, 1.40, 0.45}, {3.3, 1.45, 0.95}, kChair);  // back
  add({3.45, 0.1, 0.0}, {3.95, 0.8, 0.8}, kFurniture);
  add({3.6, 0.25, 0.8}, {3.7, 0.65, 1.2}, kTvs);
  add({1.0, 3.48, 1.0}, {2.4, 3.5, 2.0}, kWindow);
  add({0.6, 2.3, 0.0}, {1.9, 3.1, 0.45}, kSofa);
  // Structure.
  add({-t, -t, -t}, {X + t, Y + t, 0.0}, kFloor);
  add({-t, -t, H}, {X + t, Y + t, H + t}, kCeiling);
  add({-t, -t, 0.0}, {0.0, Y + t, H}, kWall);
  add({X, -t, 0.0}, {X + t, Y + t, H}, kWall);
  add({0.0, -t, 0.0}, {X, 0.0, H}, kWall);
  add({0.0, Y, 0.0}, {X, Y + t, H}, kWall);
  return s;
}

bool castRay(const BoxScene& scene, const Eigen::Vector3d& o, const Eigen::Vector3d& dir,
             double* t_hit, int* box_index) {
  double best = std::numeric_limits<double>::infinity();
  int best_box = -1;
  for (size_t b = 0; b < scene.boxes.size(); ++b) {
    const LabelledBox& box = scene.boxes[b];
    double t0 = 0, t1 = best;
    bool hit = true;
    for (int a = 0; a < 3 && hit; ++a) {  // slab test
      if (std::abs(dir[a]) < 1e-15) {
        hit = o[a] >= box.lo[a] && o[a] <= box.hi[a];
        continue;
      }
      double ta = (box.lo[a] - o[a]) / dir[a], tb = (box.hi[a] - o[a]) / dir[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      hit = t0 <= t1;
    }
    // Strictly nearer only, so that at a shared face the earlier box (furniture) wins.
    if (hit && t0 > 0 && t0 < best) {
      best = t0;
      best_box = static_cast<int>(b);
    }
  }
  if (best_box < 0) return false;
  *t_hit = best;
  *box_index = best_box;
  return true;
}

void render(const BoxScene& scene, const core::PinholeIntrinsics& K,
            const core::RigidTransform& T_world_camera, core::DepthImage* depth,
            core::LabelImage* labels) {
  *depth = core::DepthImage(K.width, K.height, 1, 0.f);
  if (labels) *labels = core::LabelImage(K.width, K.height, 1, core::kNoLabel);
  const Eigen::Matrix3d R = T_world_camera.rotation();
  const Eigen::Vector3d o = T_world_camera.translation();
#pragma omp parallel for schedule(static)
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      // Direction with unit camera-z component: the hit distance is the depth itself.
      const Eigen::Vector3d dir = R * K.unproject(u, v, 1.0);
      double t;
      int b;
      if (!castRay(scene, o, dir, &t, &b)) continue;
      (*depth)(u, v) = static_cast<float>(t);
      if (labels) (*labels)(u, v) = static_cast<uint16_t>(scene.boxes[b].label);
    }
}

core::LabelVolume groundTruth(const BoxScene& scene, const core::Grid& grid) {
  core::LabelVolume gt(grid, core::kUnknownLabel);
  const uint8_t free_label = static_cast<uint8_t>(scene.classes.size());
#pragma omp parallel for schedule(static)
  for (int k = 0; k < grid.dims.z(); ++k)
    for (int j = 0; j < grid.dims.y(); ++j)
      for (int i = 0; i < grid.dims.x(); ++i) {
        const Eigen::Vector3d p = grid.voxelCenter(i, j, k);
        uint8_t label = core::kUnknownLabel;
        for (const LabelledBox& b : scene.boxes)
          if (inside(b, p)) {
            label = static_cast<uint8_t>(b.label);
            break;
          }
        if (label == core::kUnknownLabel && (p.array() > scene.room_lo.array()).all() &&
            (p.array() < scene.room_hi.array()).all())
          label = free_label;
        gt.labels[grid.index(i, j, k)] = label;
      }
  return gt;
}

core::Dataset demoDataset(int num_frames, int width, int height, double gt_voxel_size_m) {
  const BoxScene scene = demoRoom();
  core::Dataset ds;
  ds.name = "builtin-room";
  ds.root = "builtin:room";
  ds.labels.classes = scene.classes;

  core::SensorInfo info;
  info.name = "perfect";
  info.model = "perfect";
  info.intrinsics.width = width;
  info.intrinsics.height = height;
  info.intrinsics.fx = info.intrinsics.fy = 525.0 * width / 640.0;
  info.intrinsics.cx = (width - 1) / 2.0;
  info.intrinsics.cy = (height - 1) / 2.0;
  info.frame_rate_hz = 30;

  std::vector<double> timestamps;
  std::vector<core::RigidTransform> poses;
  const Eigen::Vector3d centre = 0.5 * (scene.room_lo + scene.room_hi);
  for (int i = 0; i < num_frames; ++i) {
    // Walk a circle of radius 0.6 m at 1.5 m, looking outwards and slightly down.
    const double a = 2 * M_PI * i / num_frames;
    const Eigen::Vector3d eye(centre.x() + 0.6 * std::cos(a), centre.y() + 0.6 * std::sin(a), 1.5);
    // Pitch swings between looking down at the floor and up at the ceiling.
    const double pitch = -0.45 + 0.4 * std::sin(3 * a);
    const Eigen::Vector3d fwd = Eigen::Vector3d(std::cos(a + 0.4), std::sin(a + 0.4), pitch).normalized();
    const Eigen::Vector3d right = fwd.cross(Eigen::Vector3d::UnitZ()).normalized();
    Eigen::Matrix3d R;
    R.col(0) = right;
    R.col(1) = fwd.cross(right);  // camera y points down
    R.col(2) = fwd;
    poses.emplace_back(R, eye);
    timestamps.push_back(i / info.frame_rate_hz);
  }
  const core::PinholeIntrinsics K = info.intrinsics;
  auto loader = [scene, K, poses](size_t i) {
    core::Frame f;
    render(scene, K, poses[i], &f.depth_m, &f.labels);
    return f;
  };
  ds.sensors.emplace_back(info, timestamps, poses, loader);
  const double m = 0.2;
  ds.bounds_m = std::make_pair(Eigen::Vector3d(scene.room_lo.array() - m),
                               Eigen::Vector3d(scene.room_hi.array() + m));
  ds.ground_truth = groundTruth(scene, core::Grid::fromBounds(ds.bounds_m->first, ds.bounds_m->second,
                                                              gt_voxel_size_m));
  return ds;
}

}  // namespace semfuse::sim
