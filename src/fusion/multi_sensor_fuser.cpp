#include "fusion/multi_sensor_fuser.h"

#include "core/memory.h"
#include "fusion/labelling.h"

#include <algorithm>
#include <future>
#include <stdexcept>

namespace semfuse::fusion {

uint64_t MultiSensorFuser::requiredBytes(const core::Grid& grid, int num_labels,
                                         size_t num_sensors) {
  // Per sensor: K data-term floats, the count, TSDF and weight.
  return static_cast<uint64_t>(grid.numVoxels()) * num_sensors * (num_labels + 3) * 4;
}

MultiSensorFuser::MultiSensorFuser(const core::Grid& grid, int num_labels,
                                   std::vector<std::string> sensor_names,
                                   const IntegratorOptions& options)
    : grid_(grid), num_labels_(num_labels), names_(std::move(sensor_names)),
      integrator_(options), extractor_(options) {
  grid_.validate("fusion grid");
  if (num_labels_ < 2 || num_labels_ > 255)
    throw std::invalid_argument("MultiSensorFuser: label count must be in [2, 255], got " +
                                std::to_string(num_labels_));
  if (names_.empty()) throw std::invalid_argument("MultiSensorFuser: no sensors");
  core::checkAllocation(requiredBytes(grid_, num_labels_, names_.size()),
                        "the fusion volumes (" + grid_.describe() + ", " +
                            std::to_string(names_.size()) + " sensor(s), K = " +
                            std::to_string(num_labels_) + ")");
  const float band = static_cast<float>(integrator_.bandMetres(grid_.voxel_size_m));
  for (size_t s = 0; s < names_.size(); ++s) {
    semantic_.emplace_back(grid_, num_labels_);
    tsdf_.emplace_back(grid_, band);
  }
  frames_.assign(names_.size(), 0);
}

void MultiSensorFuser::enableFeatures() {
  if (featuresEnabled()) return;
  core::checkAllocation(static_cast<uint64_t>(grid_.numVoxels()) * names_.size() *
                            (core::kNumFeatures + 2) * 4,
                        "the feature volumes (" + grid_.describe() + ")");
  for (size_t s = 0; s < names_.size(); ++s) features_.emplace_back(grid_);
}

IntegrationStats MultiSensorFuser::integrate(size_t sensor_index, const core::Frame& frame,
                                             const core::PinholeIntrinsics& intrinsics,
                                             double stereo_baseline_m) {
  if (sensor_index >= names_.size())
    throw std::out_of_range("MultiSensorFuser::integrate: no sensor " + std::to_string(sensor_index));
  ++frames_[sensor_index];
  if (featuresEnabled())
    extractor_.extract(frame, intrinsics, stereo_baseline_m, &features_[sensor_index]);
  return integrator_.integrate(frame, intrinsics, &semantic_[sensor_index], &tsdf_[sensor_index]);
}

void MultiSensorFuser::integrateStream(size_t sensor_index, const core::SensorStream& stream,
                                       const std::function<void(size_t, size_t)>& progress,
                                       size_t frame_step, size_t first, size_t end) {
  if (frame_step < 1) throw std::invalid_argument("integrateStream: the frame step must be at least 1");
  end = std::min(end, stream.size());
  const size_t used = first < end ? (end - first + frame_step - 1) / frame_step : 0;
  // Decode the next frame while this one is integrated: loading (PNG decoding) costs about as
  // much as integrating.
  std::future<core::Frame> next;
  if (used > 0) next = std::async(std::launch::async, [&stream, first] { return stream.load(first); });
  for (size_t n = 0; n < used; ++n) {
    const core::Frame frame = next.get();
    if (n + 1 < used)
      next = std::async(std::launch::async, [&stream, i = first + (n + 1) * frame_step] { return stream.load(i); });
    integrate(sensor_index, frame, stream.info().intrinsics, stream.info().stereo_baseline_m);
    if (progress) progress(n + 1, used);
  }
}

std::vector<const core::SemanticVolume*> MultiSensorFuser::semanticPtrs() const {
  std::vector<const core::SemanticVolume*> ptrs;
  for (const auto& s : semantic_) ptrs.push_back(&s);
  return ptrs;
}

std::vector<float> MultiSensorFuser::standardDataTerm() const {
  return uniformDataTerm(semanticPtrs());
}

std::vector<uint8_t> MultiSensorFuser::observed() const { return observedMask(semanticPtrs()); }

core::TsdfVolume MultiSensorFuser::fusedTsdf() const {
  core::TsdfVolume out(grid_, tsdf_[0].truncation_m);
  const int64_t n = grid_.numVoxels();
#pragma omp parallel for schedule(static)
  for (int64_t v = 0; v < n; ++v) {
    double sum = 0, wsum = 0;
    for (const auto& t : tsdf_) {
      sum += static_cast<double>(t.tsdf[v]) * t.weight[v];
      wsum += t.weight[v];
    }
    if (wsum > 0) {
      out.tsdf[v] = static_cast<float>(sum / wsum);
      out.weight[v] = static_cast<float>(wsum);
    }
  }
  return out;
}

core::LabelVolume MultiSensorFuser::inputLabels() const {
  return argminLabels(standardDataTerm(), num_labels_, grid_, observed());
}

}  // namespace semfuse::fusion
