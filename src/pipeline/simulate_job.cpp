#include "pipeline/simulate_job.h"

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/palette.h"
#include "core/semantic_volume.h"
#include "core/timer.h"
#include "fusion/semantic_tsdf_integrator.h"
#include "io/image_io.h"
#include "io/native_dataset.h"
#include "io/ply.h"
#include "io/splits.h"
#include "io/user_scene.h"
#include "sim/mesh_scene.h"
#include "sim/renderer.h"
#include "viz/image_views.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

namespace semfuse::pipeline {

namespace {

core::ColorImage topDown(const sim::Scene& scene, const std::vector<core::RigidTransform>& path) {
  const Eigen::Vector3f lo = scene.boundsMin(), hi = scene.boundsMax();
  viz::TopDownCanvas canvas(lo.head<2>().cast<double>(), hi.head<2>().cast<double>(), 100);
  const int free_label = static_cast<int>(scene.classes.size());
  for (const auto& r : scene.footprint)
    canvas.fillRect({0.5 * (r[0] + r[2]), 0.5 * (r[1] + r[3])}, {0.5 * (r[2] - r[0]), 0.5 * (r[3] - r[1])}, 0,
                    {245, 245, 235});
  // Walls first, then furniture from low to high so that objects on tables stay visible.
  std::vector<const sim::Solid*> solids;
  for (const auto& s : scene.solids)
    if (s.label != 0 && s.label != 1) solids.push_back(&s);  // ceiling and floor would cover all
  std::stable_sort(solids.begin(), solids.end(), [](const sim::Solid* a, const sim::Solid* b) {
    return a->centre.z() + a->half_extent.z() < b->centre.z() + b->half_extent.z();
  });
  for (const sim::Solid* s : solids) {
    const auto c = core::labelColor(s->label, free_label);
    if (s->shape == sim::Solid::Shape::kCylinder)
      canvas.fillCircle(s->centre.head<2>().cast<double>(), s->half_extent.x(), c);
    else
      canvas.fillRect(s->centre.head<2>().cast<double>(), s->half_extent.head<2>().cast<double>(), s->yaw_rad, c);
  }
  // A user's mesh: the outlines of its furniture's triangles (walls and floors would cover all).
  if (scene.mesh.triangles.size() <= 200000) {
    for (size_t t = 0; t < scene.triangle_object.size(); ++t) {
      const sim::MeshObject& o = scene.objects[scene.triangle_object[t]];
      if (o.structure) continue;
      const Eigen::Vector3i& tri = scene.mesh.triangles[t];
      for (int e = 0; e < 3; ++e)
        canvas.line(scene.mesh.vertices[size_t(tri[e])].head<2>().cast<double>(),
                    scene.mesh.vertices[size_t(tri[(e + 1) % 3])].head<2>().cast<double>(),
                    core::labelColor(o.label, free_label), 1);
    }
  }
  for (size_t i = 0; i + 1 < path.size(); ++i)
    canvas.line(path[i].translation().head<2>(), path[i + 1].translation().head<2>(), {20, 20, 20}, 2);
  if (!path.empty()) {
    const Eigen::Vector3d p = path[0].translation(), f = path[0].rotation().col(2);
    canvas.line(p.head<2>(), p.head<2>() + 0.4 * f.head<2>(), {200, 0, 0}, 3);  // first view direction
  }
  return canvas.image();
}

/// Contact sheet of one sensor: for a few frames, depth (colour-mapped), labels, intensity.
void writePreview(const core::SensorStream& s, int free_label, const std::string& path) {
  std::vector<core::ColorImage> tiles;
  const size_t n = s.size();
  const size_t shown = std::min<size_t>(4, n);
  for (size_t k = 0; k < shown; ++k) {
    const core::Frame f = s.load(k * n / shown);
    tiles.push_back(viz::colorizeDepth(f.depth_m, 0.3f, 6.0f));
    tiles.push_back(f.labels.empty() ? core::ColorImage(f.depth_m.width(), f.depth_m.height(), 3, 0)
                                     : viz::colorizeLabels(f.labels, free_label));
    tiles.push_back(f.intensity.empty() ? core::ColorImage(f.depth_m.width(), f.depth_m.height(), 3, 0)
                                        : viz::grayToColor(f.intensity));
  }
  io::writePng(path, viz::tile(tiles, 3));
}

}  // namespace

std::vector<uint8_t> visibleVoxels(const sim::SimulatedScene& s, int width, int height) {
  const core::Grid& grid = s.dataset.ground_truth.value().grid;
  const sim::Renderer renderer(*s.scene);
  const sim::SensorSpec perfect = sim::defaultSensorSpec("perfect", width, height);
  const fusion::SemanticTsdfIntegrator integrator;
  core::SemanticVolume seen(grid, s.dataset.labels.numLabels());
  std::mt19937_64 rng(0);  // the perfect model draws nothing
  for (const core::RigidTransform& pose : s.trajectory)
    integrator.integrate(sim::simulateFrame(perfect, renderer, pose, rng, nullptr, s.scene.get()),
                         perfect.intrinsics, &seen, nullptr);
  std::vector<uint8_t> visible(seen.count.size());
  for (size_t v = 0; v < visible.size(); ++v) visible[v] = seen.count[v] > 0;
  return visible;
}

namespace {

/// Writes one simulated scene to dir/NAME; returns the seconds spent.
double writeScene(sim::SimulatedScene& sim_scene, const sim::SimulationOptions& options, const std::string& out,
                  bool preview, const JobProgress& progress) {
  sim_scene.dataset.ground_truth_visible = visibleVoxels(sim_scene, options.width, options.height);
  const core::Dataset& ds = sim_scene.dataset;
  size_t frames = 0;
  for (const auto& s : ds.sensors) frames += s.size();
  const std::string dir = out + "/" + ds.name;
  const core::Stopwatch writing;
  io::writeNativeDataset(ds, dir, 5000, [&](size_t done, size_t) {
    if (progress.stage) progress.stage(ds.name, done, frames);
  });
  const double seconds = writing.seconds();
  io::writePly(dir + "/scene.ply", sim::classColouredMesh(*sim_scene.scene));
  if (preview) {
    std::filesystem::create_directories(dir + "/preview");
    io::writePng(dir + "/preview/layout.png", topDown(*sim_scene.scene, sim_scene.trajectory));
    for (const auto& s : ds.sensors)
      writePreview(s, ds.labels.freeLabel(), dir + "/preview/" + s.info().name + ".png");
  }
  return seconds;
}

/// simulation.json: everything but timings, so that equal seeds give equal files.
void writeSummary(const sim::SimulationOptions& options, const std::vector<sim::SensorSpec>& specs,
                  nlohmann::json summary, const std::string& out) {
  nlohmann::json sensors = nlohmann::json::array();
  for (const auto& s : specs)
    sensors.push_back({{"name", s.name}, {"model", s.model}, {"width", s.intrinsics.width},
                       {"height", s.intrinsics.height}, {"fx", s.intrinsics.fx},
                       {"frame_rate_hz", s.frame_rate_hz}, {"frame_step", s.frame_step},
                       {"stereo_baseline_m", s.stereo_baseline_m}});
  summary["seed"] = options.seed;
  summary["sensors"] = sensors;
  summary["frames"] = options.frames;
  summary["voxel_size_m"] = options.voxel_size_m;
  summary["pitch_deg"] = {options.min_pitch_deg, options.max_pitch_deg};
  summary["visible_ground_truth"] = {{"sensor", "perfect"}, {"width", options.width},
                                     {"height", options.height}, {"poses", "every pose"}};
  core::writeTextFile(out + "/simulation.json", summary.dump(2) + "\n");
}

/// A dataset name from a file name: letters, digits, '-', '_' and '.' kept, others '_'.
std::string sceneNameOf(const std::string& path) {
  std::string name = std::filesystem::path(path).stem().string();
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  return name.empty() || name[0] == '.' ? "scene" + name : name;
}

}  // namespace

SimulateReport simulateToDirectory(const sim::SimulationOptions& options, const std::string& out,
                                   bool preview, const JobProgress& progress) {
  const core::Stopwatch total;
  options.validate();
  const std::vector<sim::SensorSpec> specs = sim::sensorSpecs(options);
  nlohmann::json summary;
  summary["scenes"] = nlohmann::json::array();
  double render_s = 0;
  for (int si = 0; si < options.scenes; ++si) {
    sim::SimulatedScene sim_scene = sim::simulateScene(options, specs, si);
    render_s += writeScene(sim_scene, options, out, preview, progress);
    summary["scenes"].push_back({{"name", sim_scene.name},
                                 {"seed", sim_scene.seed},
                                 {"triangles", sim_scene.scene->mesh.triangles.size()},
                                 {"solids", sim_scene.scene->solids.size()}});
  }
  io::writeSplits(out, sim::splitScenes(options));
  writeSummary(options, specs, summary, out);
  return {options.scenes, render_s, total.seconds()};
}

SimulateReport simulateUserSceneToDirectory(const sim::SimulationOptions& options, const UserScene& user,
                                            const std::string& out, bool preview, const JobProgress& progress) {
  const core::Stopwatch total;
  options.validate();
  if (options.scenes != 1) throw std::invalid_argument("--mesh simulates one scene: drop --scenes");
  const std::vector<sim::SensorSpec> specs = sim::sensorSpecs(options);
  core::LabelledMesh mesh = io::readLabelledMesh(user.mesh_path);
  const core::ClassMap map = io::readClassMap(user.labels_path);
  std::vector<core::RigidTransform> poses;
  if (!user.poses_path.empty()) poses = io::readPoseList(user.poses_path);
  if (user.y_up) {
    // (x, y, z) with y up becomes (x, −z, y) with z up; poses map into the same world.
    Eigen::Matrix3d R;
    R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
    for (Eigen::Vector3f& v : mesh.mesh.vertices) v = R.cast<float>() * v;
    for (core::RigidTransform& T : poses) T = core::RigidTransform(R * T.rotation(), R * T.translation());
  }
  std::shared_ptr<const sim::Scene> scene;
  try {
    scene = std::make_shared<const sim::Scene>(sim::sceneFromMesh(mesh, map, options.seed));
  } catch (const std::invalid_argument& e) {
    throw core::IoError(user.mesh_path, std::string(e.what()) + " (classes from " + user.labels_path + ")");
  }
  const Eigen::Vector3f extent = scene->boundsMax() - scene->boundsMin();
  const double voxels = double(extent.x()) * extent.y() * extent.z() / std::pow(options.voxel_size_m, 3);
  if (voxels > 2e9)
    throw core::IoError(user.mesh_path, "the mesh spans " + std::to_string(extent.x()) + " x " + std::to_string(extent.y()) +
                                            " x " + std::to_string(extent.z()) + " (units are metres): " +
                                            "too large for a ground truth at --voxel-size " +
                                            std::to_string(options.voxel_size_m));
  sim::SimulatedScene sim_scene =
      sim::simulateUserScene(options, specs, scene, sceneNameOf(user.mesh_path), std::move(poses));
  const double render_s = writeScene(sim_scene, options, out, preview, progress);

  nlohmann::json objects = nlohmann::json::array();
  for (const sim::MeshObject& o : scene->objects)
    objects.push_back({{"name", o.name}, {"class", scene->classes[size_t(o.label)]}, {"closed", o.closed},
                       {"triangles", o.triangles}});
  nlohmann::json summary;
  summary["scenes"] = {{{"name", sim_scene.name},
                        {"seed", sim_scene.seed},
                        {"triangles", scene->mesh.triangles.size()},
                        {"mesh", std::filesystem::absolute(user.mesh_path).string()},
                        {"labels", std::filesystem::absolute(user.labels_path).string()},
                        {"poses", user.poses_path.empty() ? nlohmann::json("generated")
                                                          : nlohmann::json(std::filesystem::absolute(user.poses_path).string())},
                        {"up", user.y_up ? "y" : "z"},
                        {"objects", objects}}};
  core::SceneSplits splits;  // a user's scene is for evaluation
  splits.seed = options.seed;
  splits.test = {sim_scene.name};
  io::writeSplits(out, splits);
  sim::SimulationOptions recorded = options;
  recorded.frames = int(sim_scene.trajectory.size());
  writeSummary(recorded, specs, summary, out);
  return {1, render_s, total.seconds()};
}

}  // namespace semfuse::pipeline
