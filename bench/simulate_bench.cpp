// Simulator throughput: one generated room, 3 sensors × 100 frames at 320×240 (perfect, kinect,
// stereo-sgbm), against the floor of plain ray casting of the same views measured in the same
// run. Usage: bench_simulate [--frames 100] [--repeats 3]
#include "core/dataset.h"
#include "core/timer.h"
#include "io/native_dataset.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/sensor_models.h"
#include "sim/trajectory.h"

#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

using namespace semfuse;

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  int frames = 100, repeats = 3;
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames") frames = std::atoi(argv[++i]);
    if (a == "--repeats") repeats = std::atoi(argv[++i]);
  }
  try {
    const std::vector<std::string> models = {"perfect", "kinect", "stereo-sgbm"};
    std::vector<double> gen, render, simulate, write;
    for (int r = 0; r < repeats; ++r) {
      core::Stopwatch t;
      const sim::Scene scene = sim::generateRoom(1234);
      const sim::Renderer renderer(scene);
      sim::TrajectoryOptions topt;
      topt.num_poses = frames;
      const auto path = sim::generateTrajectory(scene, renderer, 99, topt);
      gen.push_back(t.seconds());

      t = core::Stopwatch();
      for (const auto& model : models) {
        const sim::SensorSpec spec = sim::defaultSensorSpec(model, 320, 240);
        for (const auto& pose : path) {
          if (spec.stereo_baseline_m > 0)
            renderer.renderStereo(spec.intrinsics, pose, spec.stereo_baseline_m);
          else
            renderer.render(spec.intrinsics, pose);
        }
      }
      render.push_back(t.seconds());

      t = core::Stopwatch();
      core::Dataset ds;
      ds.name = "bench";
      ds.labels.classes = scene.classes;
      for (const auto& model : models) {
        const sim::SensorSpec spec = sim::defaultSensorSpec(model, 320, 240);
        std::vector<core::Frame> frames_out;
        for (size_t i = 0; i < path.size(); ++i) {
          std::mt19937_64 rng(i);
          frames_out.push_back(sim::simulateFrame(spec, renderer, path[i], rng, nullptr, &scene));
        }
        core::SensorInfo info;
        info.name = spec.name;
        info.model = spec.model;
        info.intrinsics = spec.intrinsics;
        info.stereo_baseline_m = spec.stereo_baseline_m;
        std::vector<double> stamps(path.size());
        for (size_t i = 0; i < stamps.size(); ++i) stamps[i] = i / 30.0;
        auto shared = std::make_shared<std::vector<core::Frame>>(std::move(frames_out));
        ds.sensors.emplace_back(info, stamps, path, [shared](size_t i) { return (*shared)[i]; });
      }
      simulate.push_back(t.seconds());

      const std::string dir = (std::filesystem::temp_directory_path() / ("semfuse-bench-sim-" + std::to_string(r))).string();
      std::filesystem::remove_all(dir);
      t = core::Stopwatch();
      io::writeNativeDataset(ds, dir);
      write.push_back(t.seconds());
      std::filesystem::remove_all(dir);
    }
    const double total = median(gen) + median(simulate) + median(write);
    std::printf("Simulator: 1 room, 3 sensors (perfect, kinect, stereo-sgbm) x %d frames at 320x240, %d threads, median of %d\n",
                frames, omp_get_max_threads(), repeats);
    std::printf("  room + trajectory      %8.3f s\n", median(gen));
    std::printf("  ray casting only       %8.3f s   (floor: the views the sensors need)\n", median(render));
    std::printf("  simulate (sensors)     %8.3f s   %.2fx the ray-casting floor\n", median(simulate), median(simulate) / median(render));
    std::printf("  write native dataset   %8.3f s\n", median(write));
    std::printf("  total                  %8.3f s   (%.1f frames/s)\n", total, 3.0 * frames / total);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_simulate: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
