#include "sim/simulated_dataset.h"

#include "core/palette.h"
#include "core/random.h"
#include "sim/ground_truth.h"
#include "sim/renderer.h"
#include "sim/trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <stdexcept>

namespace semfuse::sim {

using core::mixSeed;

void SimulationOptions::validate() const {
  if (scenes < 1) throw std::invalid_argument("--scenes must be at least 1");
  if (frames < 1) throw std::invalid_argument("--frames must be at least 1");
  if (split.size() != 3 || split[0] < 0 || split[1] < 0 || split[2] < 0 ||
      std::abs(split[0] + split[1] + split[2] - 1) > 1e-6)
    throw std::invalid_argument("--split takes three non-negative fractions summing to 1");
  if (sensors.empty()) throw std::invalid_argument("--sensors: no sensor given");
  if (!(min_pitch_deg >= -80 && min_pitch_deg <= max_pitch_deg && max_pitch_deg <= 80))
    throw std::invalid_argument("--pitch: need -80 <= MIN <= MAX <= 80 degrees");
  if (floor_rows < 1 || floor_cols < 1 || floor_rows * floor_cols > 400)
    throw std::invalid_argument("--floor: need 1 to 400 rooms (ROWSxCOLS)");
}

SensorSpec parseSensorSpec(const std::string& text, int width, int height) {
  std::string s = text;
  double rate = 0;
  if (const size_t at = s.find('@'); at != std::string::npos) {
    try {
      rate = std::stod(s.substr(at + 1));
    } catch (const std::exception&) {
      rate = -1;
    }
    if (!(rate > 0) || rate > 1000)
      throw std::invalid_argument("--sensors: bad frame rate in '" + text + "' (expected MODEL@HZ)");
    s = s.substr(0, at);
  }
  if (const size_t colon = s.find(':'); colon != std::string::npos) {
    const std::string res = s.substr(colon + 1);
    const size_t x = res.find('x');
    try {
      if (x == std::string::npos) throw std::invalid_argument("no x");
      width = std::stoi(res.substr(0, x));
      height = std::stoi(res.substr(x + 1));
    } catch (const std::exception&) {
      width = 0;
    }
    if (width < 16 || height < 16 || width > 4096 || height > 4096)
      throw std::invalid_argument("--sensors: bad resolution in '" + text + "' (expected MODEL:WxH)");
    s = s.substr(0, colon);
  }
  SensorSpec spec = defaultSensorSpec(s, width, height);
  if (rate > 0) spec.frame_rate_hz = rate;
  return spec;
}

std::vector<SensorSpec> sensorSpecs(const SimulationOptions& options) {
  std::vector<SensorSpec> specs;
  std::set<std::string> names;
  for (const auto& text : options.sensors) {
    SensorSpec spec = parseSensorSpec(text, options.width, options.height);
    std::string name = spec.name;
    for (int k = 2; names.count(name); ++k) name = spec.name + "-" + std::to_string(k);
    spec.name = name;
    names.insert(name);
    specs.push_back(spec);
  }
  if (specs.empty()) throw std::invalid_argument("--sensors: no sensor given");
  double max_rate = 0;
  for (const auto& s : specs) max_rate = std::max(max_rate, s.frame_rate_hz);
  for (auto& s : specs) s.frame_step = std::max(1, static_cast<int>(std::lround(max_rate / s.frame_rate_hz)));
  return specs;
}

std::string sceneName(int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "scene_%04d", index);
  return buf;
}

namespace {

double fastestRate(const std::vector<SensorSpec>& specs) {
  double max_rate = 0;
  for (const auto& s : specs) max_rate = std::max(max_rate, s.frame_rate_hz);
  return max_rate;
}

/// The dataset of out.scene seen along out.trajectory by `specs`, with ground truth.
void assembleDataset(const SimulationOptions& options, const std::vector<SensorSpec>& specs,
                     std::shared_ptr<const Renderer> renderer, SimulatedScene& out) {
  const double max_rate = fastestRate(specs);
  const std::shared_ptr<const Scene> scene = out.scene;
  core::Dataset& ds = out.dataset;
  ds.name = out.name;
  ds.root = "generated:" + ds.name;
  ds.labels.classes = scene->classes;
  // A user's mesh gets a voxel of margin: the voxels behind its outermost surfaces (walls,
  // floor and ceiling on the bounding box), which hold them in fusion's convention.
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(scene->objects.empty() ? 0.0 : options.voxel_size_m);
  const Eigen::Vector3d lo = scene->boundsMin().cast<double>() - margin;
  const Eigen::Vector3d hi = scene->boundsMax().cast<double>() + margin;
  ds.bounds_m = std::make_pair(lo, hi);
  for (size_t k = 0; k < specs.size(); ++k) {
    const SensorSpec spec = specs[k];
    core::SensorInfo info;
    info.name = spec.name;
    info.model = spec.model;
    info.intrinsics = spec.intrinsics;
    info.frame_rate_hz = spec.frame_rate_hz;
    info.stereo_baseline_m = spec.stereo_baseline_m;
    std::vector<double> stamps;
    std::vector<core::RigidTransform> poses;
    for (size_t i = 0; i < out.trajectory.size(); i += spec.frame_step) {
      stamps.push_back(static_cast<double>(i) / max_rate);
      poses.push_back(out.trajectory[i]);
    }
    const uint64_t sensor_seed = mixSeed(out.seed + 0x1000 * (k + 1));
    // Each frame draws from its own engine, so frames are reproducible in any order.
    auto loader = [spec, scene, renderer, poses, sensor_seed](size_t i) {
      std::mt19937_64 rng(mixSeed(sensor_seed + i));
      // Models that inject outliers record where (the ground truth of learned confidences).
      const bool outliers = spec.model == "noisy-kinect";
      core::Image<uint8_t> mask;
      core::Frame f = simulateFrame(spec, *renderer, poses[i], rng, outliers ? &mask : nullptr, scene.get());
      if (outliers) f.outlier_mask = std::move(mask);
      return f;
    };
    ds.sensors.emplace_back(info, stamps, poses, loader);
  }
  ds.ground_truth = sceneGroundTruth(*scene, core::Grid::fromBounds(lo, hi, options.voxel_size_m));
}

TrajectoryOptions trajectoryOptions(const SimulationOptions& options, const std::vector<SensorSpec>& specs) {
  TrajectoryOptions topt;
  topt.num_poses = options.frames;
  topt.duration_s = options.frames / fastestRate(specs);
  topt.min_pitch_deg = options.min_pitch_deg;
  topt.max_pitch_deg = options.max_pitch_deg;
  return topt;
}

}  // namespace

SimulatedScene simulateScene(const SimulationOptions& options, const std::vector<SensorSpec>& specs,
                             int index) {
  SimulatedScene out;
  out.name = sceneName(index);
  out.seed = mixSeed(options.seed * 1000003ull + static_cast<uint64_t>(index));
  const TrajectoryOptions topt = trajectoryOptions(options, specs);
  std::shared_ptr<const Scene> scene;
  if (options.floor_rows * options.floor_cols == 1) {
    scene = std::make_shared<const Scene>(generateRoom(out.seed));
    out.trajectory = generateTrajectory(*scene, Renderer(*scene), mixSeed(out.seed ^ 0x7472616A), topt);
  } else {
    // A floor: each room walked on its own (a loop can't pass through walls), one after another.
    std::vector<Scene> rooms;
    scene = std::make_shared<const Scene>(generateFloor(out.seed, options.floor_rows, options.floor_cols, {}, &rooms));
    for (size_t r = 0; r < rooms.size(); ++r) {
      const auto walk = generateTrajectory(rooms[r], Renderer(rooms[r]), mixSeed((out.seed + r) ^ 0x7472616A), topt);
      out.trajectory.insert(out.trajectory.end(), walk.begin(), walk.end());
    }
  }
  auto renderer = std::make_shared<const Renderer>(*scene);
  out.scene = scene;
  assembleDataset(options, specs, renderer, out);
  return out;
}

SimulatedScene simulateUserScene(const SimulationOptions& options, const std::vector<SensorSpec>& specs,
                                 std::shared_ptr<const Scene> scene, const std::string& name,
                                 std::vector<core::RigidTransform> poses) {
  SimulatedScene out;
  out.name = name;
  out.seed = mixSeed(options.seed * 1000003ull);
  auto renderer = std::make_shared<const Renderer>(*scene);
  out.trajectory = poses.empty() ? generateTrajectory(*scene, *renderer, mixSeed(out.seed ^ 0x7472616A),
                                                      trajectoryOptions(options, specs))
                                 : std::move(poses);
  out.scene = std::move(scene);
  assembleDataset(options, specs, renderer, out);
  return out;
}

core::SceneSplits splitScenes(const SimulationOptions& o) {
  std::vector<int> order(static_cast<size_t>(o.scenes));
  for (int i = 0; i < o.scenes; ++i) order[static_cast<size_t>(i)] = i;
  std::mt19937_64 rng(mixSeed(o.seed ^ 0x73706C6974));
  for (int i = o.scenes - 1; i > 0; --i) std::swap(order[i], order[rng() % (i + 1)]);
  int n_test = std::max(o.scenes > 1 ? 1 : 0, static_cast<int>(std::lround(o.split[2] * o.scenes)));
  int n_val = std::max(o.scenes > 2 ? 1 : 0, static_cast<int>(std::lround(o.split[1] * o.scenes)));
  if (o.split[2] == 0) n_test = 0;
  if (o.split[1] == 0) n_val = 0;
  n_val = std::min(n_val, o.scenes - n_test);
  core::SceneSplits splits;
  splits.seed = o.seed;
  for (int r = 0; r < o.scenes; ++r) {
    auto& part = r < n_test ? splits.test : r < n_test + n_val ? splits.val : splits.train;
    part.push_back(sceneName(order[static_cast<size_t>(r)]));
  }
  for (auto* part : {&splits.train, &splits.val, &splits.test}) std::sort(part->begin(), part->end());
  return splits;
}

core::TriangleMesh classColouredMesh(const Scene& scene) {
  core::TriangleMesh m;
  const int free_label = static_cast<int>(scene.classes.size());
  // One vertex triple per triangle so that every triangle carries its own class colour.
  for (size_t t = 0; t < scene.mesh.triangles.size(); ++t) {
    const auto c = core::labelColor(scene.triangle_label[t], free_label);
    const Eigen::Vector3i& tri = scene.mesh.triangles[t];
    const int base = static_cast<int>(m.vertices.size());
    for (int k = 0; k < 3; ++k) {
      m.vertices.push_back(scene.mesh.vertices[tri[k]]);
      m.vertex_colors.push_back(c);
    }
    m.triangles.emplace_back(base, base + 1, base + 2);
  }
  return m;
}

}  // namespace semfuse::sim
