#pragma once
/// @file The fusion facade: one semantic data term and one TSDF per sensor on a shared grid.

#include "core/feature_volume.h"
#include "core/label_volume.h"
#include "core/semantic_volume.h"
#include "core/sensor.h"
#include "core/tsdf_volume.h"
#include "fusion/feature_extractor.h"
#include "fusion/semantic_tsdf_integrator.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace semfuse::fusion {

/// Owns the per-sensor volumes (docs/method.md §3) and integrates their frames. Sensors are fused
/// separately so that later stages can weigh them (learned confidences) or average them
/// (the "standard" baseline, standardDataTerm()).
class MultiSensorFuser {
 public:
  /// Allocates S × (K + 3) floats per voxel; throws std::invalid_argument (naming the grid and
  /// the memory it needs) when that exceeds the available memory.
  MultiSensorFuser(const core::Grid& grid, int num_labels, std::vector<std::string> sensor_names,
                   const IntegratorOptions& options = {});

  /// Also accumulate the 13 per-voxel sensor features (FeatureExtractor) from now on;
  /// allocates 15 values per voxel and sensor (throws like the constructor when that does not fit).
  void enableFeatures();
  bool featuresEnabled() const { return !features_.empty(); }

  /// Integrates one frame of sensor `sensor_index` (`stereo_baseline_m` > 0 for stereo frames,
  /// used by the NCC features).
  IntegrationStats integrate(size_t sensor_index, const core::Frame& frame,
                             const core::PinholeIntrinsics& intrinsics,
                             double stereo_baseline_m = 0);
  /// Loads and integrates frames first, first + k, first + 2k, … before `end` of `stream`
  /// (k = frame_step ≥ 1; end clamped to the stream's size); `progress(done, total)` after each
  /// frame, total = the frames used.
  void integrateStream(size_t sensor_index, const core::SensorStream& stream,
                       const std::function<void(size_t, size_t)>& progress = {}, size_t frame_step = 1,
                       size_t first = 0, size_t end = SIZE_MAX);

  size_t numSensors() const { return names_.size(); }
  const std::string& sensorName(size_t s) const { return names_.at(s); }
  const core::Grid& grid() const { return grid_; }
  int numLabels() const { return num_labels_; }
  const core::SemanticVolume& semantic(size_t s) const { return semantic_.at(s); }
  const core::TsdfVolume& tsdf(size_t s) const { return tsdf_.at(s); }
  /// Requires featuresEnabled().
  const core::FeatureVolume& features(size_t s) const { return features_.at(s); }
  const SemanticTsdfIntegrator& integrator() const { return integrator_; }
  int64_t framesIntegrated(size_t s) const { return frames_.at(s); }

  /// Uniform mean of the sensors' normalised data terms (see uniformDataTerm).
  std::vector<float> standardDataTerm() const;
  /// Voxels observed by any sensor.
  std::vector<uint8_t> observed() const;
  /// Weight-averaged TSDF over all sensors.
  core::TsdfVolume fusedTsdf() const;
  /// Argmin labelling of standardDataTerm(), kUnknownLabel where unobserved ("input" row).
  core::LabelVolume inputLabels() const;

  /// Bytes the per-sensor volumes of this configuration need.
  static uint64_t requiredBytes(const core::Grid& grid, int num_labels, size_t num_sensors);

 private:
  std::vector<const core::SemanticVolume*> semanticPtrs() const;

  core::Grid grid_;
  int num_labels_;
  std::vector<std::string> names_;
  SemanticTsdfIntegrator integrator_;
  std::vector<core::SemanticVolume> semantic_;
  std::vector<core::TsdfVolume> tsdf_;
  std::vector<core::FeatureVolume> features_;
  FeatureExtractor extractor_;
  std::vector<int64_t> frames_;
};

}  // namespace semfuse::fusion
