#include "fusion/dataset_fusion.h"

#include "fusion/scene_bounds.h"

#include <chrono>
#include <stdexcept>

namespace semfuse::fusion {

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

DatasetFusion fuseDataset(const core::Dataset& dataset, const DatasetFusionOptions& options,
                          const ProgressFn& progress) {
  DatasetFusion out;
  std::vector<const core::SensorStream*> streams;
  if (options.sensors.empty()) {
    for (const auto& s : dataset.sensors) streams.push_back(&s);
  } else {
    for (const auto& name : options.sensors) streams.push_back(&dataset.sensor(name));
  }
  if (streams.empty()) throw std::invalid_argument("dataset '" + dataset.root + "' has no sensors");
  for (const auto* s : streams) {
    if (s->size() == 0)
      throw std::invalid_argument("sensor '" + s->info().name + "' of dataset '" + dataset.root +
                                  "' has no frames");
    out.sensor_names.push_back(s->info().name);
  }

  const auto t0 = std::chrono::steady_clock::now();
  std::pair<Eigen::Vector3d, Eigen::Vector3d> bounds;
  if (options.grid) {
    out.bounds_source = "grid";
  } else if (options.bounds_m) {
    bounds = *options.bounds_m;
    out.bounds_source = "given";
  } else if (dataset.bounds_m) {
    bounds = *dataset.bounds_m;
    out.bounds_source = "dataset";
  } else {
    if (progress) progress("bounds", 0, 1);
    BoundsOptions bo;
    bo.min_depth_m = options.integrator.min_depth_m;
    bo.max_depth_m = options.integrator.max_depth_m;
    bo.margin_m = 2 * options.integrator.band_voxels * options.voxel_size_m;
    bounds = estimateSceneBounds(streams, bo);
    out.bounds_source = "estimated";
    if (progress) progress("bounds", 1, 1);
  }
  out.bounds_seconds = since(t0);

  const core::Grid grid =
      options.grid ? *options.grid
                   : core::Grid::fromBounds(bounds.first, bounds.second, options.voxel_size_m);
  out.fuser = std::make_unique<MultiSensorFuser>(grid, dataset.numLabels(), out.sensor_names,
                                                 options.integrator);
  if (options.features) out.fuser->enableFeatures();
  for (size_t s = 0; s < streams.size(); ++s) {
    const auto t1 = std::chrono::steady_clock::now();
    const std::string& name = out.sensor_names[s];
    out.fuser->integrateStream(s, *streams[s], [&](size_t done, size_t total) {
      if (progress) progress(name, done, total);
    });
    out.integrate_seconds.push_back(since(t1));
  }
  return out;
}

}  // namespace semfuse::fusion
