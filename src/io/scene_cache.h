#pragma once
/// @file The on-disk cache of fused scenes: one sensor's volumes (core::SensorVolumes) per
/// .npz file, so that training fuses each scene once.

#include "core/grid.h"
#include "core/scene_volumes.h"
#include "io/npz.h"

#include <memory>
#include <optional>
#include <string>

namespace semfuse::io {

/// What a cached file must have been made with to be reused.
struct SceneCacheKey {
  double voxel_size_m = 0.05;
  double band_voxels = 2.0;
  bool features = false;
  int frame_step = 1;
  /// The part of the trajectory the sensor fuses when sensors split it (view_part of view_parts).
  int view_part = 0, view_parts = 1;
  bool geometry_only = false;  ///< the scene's classes merged into "occupied" (core::geometryOnly)
  /// Part of every file name: "v1-vs0.05-b2-f" ("-k10" appended for a frame step of 10, "-p1of2"
  /// for the second of two view parts, "-geo" for geometry only). Bumped (kSceneCacheVersion) when the fusion or
  /// feature definitions change, so that stale caches are recomputed rather than reused.
  std::string fileSuffix() const;
};

/// cache_dir/<sensor>-<key suffix>.npz
std::string sceneCachePath(const std::string& cache_dir, const std::string& sensor,
                           const SceneCacheKey& key);

/// The cached volumes of sensor `name` in `path` if the file exists, was made on `grid` and
/// holds arrays of the right sizes (with features when `key.features`); std::nullopt otherwise.
/// An unreadable file is reported on stderr and treated as absent (it is then rewritten).
std::optional<core::SensorVolumes> readSensorCache(const std::string& path, const core::Grid& grid,
                                                   const std::string& name, int num_labels,
                                                   bool features);

/// Writes one sensor's volumes atomically (creating the directory). Throws core::IoError.
void writeSensorCache(const std::string& path, const core::Grid& grid,
                      const core::SensorVolumes& volumes, int num_labels);

/// cache_dir/<sensor>-<key suffix>.crops.npy: the same volumes uncompressed and interleaved per
/// voxel, float32 [nz, ny, nx, K + 1 (+ kNumFeatures)] = data term, count (, features), so that
/// training reads crops through a memory map instead of holding every scene.
std::string sceneCropsPath(const std::string& cache_dir, const std::string& sensor,
                           const SceneCacheKey& key);

/// Writes one sensor's volumes as a crops file (atomically). Throws core::IoError.
void writeSensorCrops(const std::string& path, const core::Grid& grid,
                      const core::SensorVolumes& volumes, int num_labels);

/// Reads boxes of a crops file through a memory map, mapped for each read only, so that what a
/// read touched leaves the process with it (it stays in the page cache while memory allows).
class SensorCropReader {
 public:
  /// Throws core::IoError naming the file when it is missing, unreadable or not of `grid` with
  /// num_labels (+ features) channels.
  SensorCropReader(const std::string& path, const core::Grid& grid, int num_labels, bool features);
  /// Whether `path` is a crops file of this shape (false when missing or different).
  static bool matches(const std::string& path, const core::Grid& grid, int num_labels, bool features);
  /// The volumes of the voxel box [begin, end) (x, y, z) inside the grid, named `name`.
  core::SensorVolumes read(const std::string& name, const Eigen::Vector3i& begin,
                           const Eigen::Vector3i& end) const;

 private:
  std::string path_;
  core::Grid grid_;
  int num_labels_;
  bool features_;
};

}  // namespace semfuse::io
