#include "pipeline/fuse_job.h"

#include "core/memory.h"
#include "core/timer.h"
#include "io/result_summary.h"
#include "io/result_volumes.h"
#include "mesh/class_surfaces.h"
#include "pipeline/fused_surface.h"
#include "pipeline/report.h"
#include "pipeline/result_files.h"

#include <omp.h>

#include <cstdlib>
#include <future>

namespace semfuse::pipeline {

namespace {

void writeVolumes(const std::string& path, const fusion::MultiSensorFuser& fuser, const core::LabelVolume& labels) {
  // The labels are alive until the write, so the writer refers to them; every other volume is
  // cut from the blocks a few slices at a time while the archive is written, and never held
  // whole (for a room, hundreds of MB of fresh pages otherwise).
  using Fill = io::NpzWriter::SliceFill<float>;
  using Array = fusion::MultiSensorFuser::TsdfArray;
  io::ResultVolumesWriter w(fuser.grid());
  const int K = fuser.numLabels();
  const auto tsdf_of = [&fuser](size_t s, Array array) {
    return std::make_shared<const Fill>(
        [&fuser, s, array](int64_t z0, int64_t nz, float* out) { fuser.tsdfSlices(s, array, int(z0), int(nz), out); });
  };
  // With one sensor the fused TSDF is that sensor's, bit for bit (the weighted mean of one
  // volume, t·w / w, is exact in double): the same generators, which the writer runs and
  // deflates once.
  const bool one = fuser.numSensors() == 1;
  const auto fused_of = [&](Array array) {
    return one ? tsdf_of(0, array) : std::make_shared<const Fill>([&fuser, array](int64_t z0, int64_t nz, float* out) {
      fuser.fusedTsdfSlices(array, int(z0), int(nz), out);
    });
  };
  const auto fused_tsdf = fused_of(Array::kDistance), fused_weight = fused_of(Array::kWeight);
  w.addGenerated("tsdf", fused_tsdf);
  w.addGenerated("weight", fused_weight);
  w.addView("labels", labels.labels);
  const auto standard = std::make_shared<const Fill>(
      [&fuser](int64_t z0, int64_t nz, float* out) { fuser.standardDataTermSlices(int(z0), int(nz), out); });
  w.addGenerated("data_term", standard, K);
  for (size_t s = 0; s < fuser.numSensors(); ++s) {
    const std::string prefix = "sensor_" + fuser.sensorName(s) + "_";
    // With one sensor the standard data term is that sensor's normalised one, bit for bit
    // (fusion::uniformDataTerm): the same generator, which the writer runs and deflates once.
    if (fuser.numSensors() == 1)
      w.addGenerated(prefix + "data_term", standard, K);
    else
      w.addGenerated(prefix + "data_term", std::make_shared<const Fill>([&fuser, s](int64_t z0, int64_t nz, float* out) {
                       fuser.sensorDataTermSlices(s, int(z0), int(nz), out);
                     }), K);
    w.addGenerated(prefix + "count", std::make_shared<const io::NpzWriter::SliceFill<uint32_t>>(
                                         [&fuser, s](int64_t z0, int64_t nz, uint32_t* out) {
                                           fuser.countSlices(s, int(z0), int(nz), out);
                                         }));
    w.addGenerated(prefix + "tsdf", one ? fused_tsdf : tsdf_of(s, Array::kDistance));
    w.addGenerated(prefix + "weight", one ? fused_weight : tsdf_of(s, Array::kWeight));
    if (fuser.featuresEnabled()) w.add(prefix + "features", fuser.features(s).features(), core::kNumFeatures);
  }
  w.write(path);
}

nlohmann::json sensorsJson(const core::Dataset& dataset, const fusion::DatasetFusion& run) {
  const fusion::MultiSensorFuser& fuser = *run.fuser;
  nlohmann::json sensors = nlohmann::json::array();
  for (size_t s = 0; s < fuser.numSensors(); ++s) {
    const core::SensorInfo& info = dataset.sensor(fuser.sensorName(s)).info();
    const int64_t seen = fuser.blocks(s).observedVoxels();
    sensors.push_back({{"name", info.name},
                       {"model", info.model},
                       {"frames", fuser.framesIntegrated(s)},
                       {"width", info.intrinsics.width},
                       {"height", info.intrinsics.height},
                       {"intrinsics", {info.intrinsics.fx, info.intrinsics.fy, info.intrinsics.cx, info.intrinsics.cy}},
                       {"frame_rate_hz", info.frame_rate_hz},
                       {"observed_voxels", seen},
                       {"blocks", fuser.blocks(s).numBlocks()},
                       {"surface_blocks", fuser.blocks(s).numSurfaceBlocks()},
                       {"integrate_seconds", run.integrate_seconds[s]}});
  }
  return sensors;
}

}  // namespace

FuseReport fuseToDirectory(const core::Dataset& dataset, const fusion::DatasetFusionOptions& options,
                           const JobInfo& info, const std::string& dir, const JobProgress& progress) {
  const core::Stopwatch total;
  const fusion::DatasetFusion run = fusion::fuseDataset(dataset, options, progress.stage);
  const fusion::MultiSensorFuser& fuser = *run.fuser;
  progress.report("grid: " + fuser.grid().describe() + ", " + std::to_string(fuser.blocks(0).numBlocks()) +
                  " blocks of sensor '" + fuser.sensorName(0) + "', " + core::formatBytes(fuser.blockBytes()) + " in blocks");

  // The TSDF mesh comes from the blocks and works at any scale; the dense outputs (volumes.npz,
  // the argmin labels and their class meshes) only where the scene's dense grid fits in memory.
  const uint64_t dense_bytes = fuser.denseBytes();
  const uint64_t available = core::availableMemoryBytes();
  const bool dense = available == 0 || dense_bytes <= available / 2;
  const core::Stopwatch meshing;
  nlohmann::json meshes = nlohmann::json::array();
  // The TSDF mesh is written (PLY encoding, the topology check: one core's work) beside the
  // class meshes, which keep both cores busy.
  const core::TriangleMesh tsdf_surface = fusedTsdfSurface(fuser, dataset.labels);
  std::future<nlohmann::json> tsdf_record =
      std::async(std::launch::async, [&] { return writeMeshFile(dir, "mesh_tsdf.ply", "tsdf", tsdf_surface); });
  double mesh_s = meshing.seconds(), combine_s = 0, write_s = 0;
  nlohmann::json label_counts;
  if (dense) {
    const core::Stopwatch combine;
    const core::LabelVolume labels = fuser.inputLabels();
    combine_s = combine.seconds();
    const core::Stopwatch class_meshing;
    const nlohmann::json class_records =
        writeClassMeshes(dir, mesh::labelClassSurfaces(labels, dataset.labels), dataset.labels);
    meshes.push_back(tsdf_record.get());
    for (const auto& m : class_records) meshes.push_back(m);
    mesh_s += class_meshing.seconds();
    const core::Stopwatch writing;
    writeVolumes(dir + "/volumes.npz", fuser, labels);
    write_s = writing.seconds();
    label_counts = io::labelCountsJson(labels.labels, dataset.labels);
  } else {
    meshes.push_back(tsdf_record.get());
    mesh_s = meshing.seconds();
    progress.report("the dense grid " + fuser.grid().describe() + " would need " + core::formatBytes(dense_bytes) +
                    " of " + core::formatBytes(available) +
                    " available: wrote the TSDF mesh from the blocks, no volumes.npz or class meshes "
                    "(crop with --bounds for those)");
  }

  nlohmann::json summary = io::summaryHeader(
      SEMFUSE_VERSION, info.command_line,
      {{"path", dataset.root}, {"name", dataset.name}, {"format", info.dataset_format}}, dataset.labels,
      fuser.grid());
  summary["bounds_source"] = run.bounds_source;
  summary["band_m"] = fuser.integrator().bandMetres(fuser.grid().voxel_size_m);
  summary["max_depth_m"] = options.integrator.max_depth_m;
  summary["frame_step"] = options.frame_step;
  summary["split_views"] = options.split_views;
  summary["features"] = options.features;
  summary["fusion"] = "uniform mean of the per-sensor normalised data terms; labels = argmin";
  // `fuse` makes no random choice; the field is kept so that every output records its seed.
  summary["seed"] = nullptr;
  summary["sensors"] = sensorsJson(dataset, run);
  summary["observed_voxels"] = fuser.observedVoxels();
  summary["dense_outputs"] = dense;
  if (dense) summary["label_counts"] = label_counts;
  summary["meshes"] = meshes;
  summary["threads"] = omp_get_max_threads();
  // How idle OpenMP workers wait (the CLI makes `fuse` PASSIVE unless the user chose): it moves
  // the timings below by ~15 %.
  const char* wait_policy = std::getenv("OMP_WAIT_POLICY");
  summary["openmp_wait_policy"] = wait_policy ? wait_policy : "default";
  double integrate_s = 0;
  for (double x : run.integrate_seconds) integrate_s += x;
  summary["block_bytes"] = fuser.blockBytes();
  summary["timings_s"] = {{"integrate", integrate_s}, {"combine", combine_s}, {"mesh", mesh_s},
                          {"write_volumes", write_s}, {"total", total.seconds()}};
  io::writeSummary(dir, summary);
  writeReport(dir);
  return {fuser.grid(), meshes.size(), dense};
}

}  // namespace semfuse::pipeline
