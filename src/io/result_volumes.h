#pragma once
/// @file volumes.npz of a result directory (`fuse` and `reconstruct` outputs, docs/outputs.md):
/// the grid (origin, voxel_size, dims) and named volumes in NumPy order [z, y, x(, channel)].

#include "core/grid.h"
#include "core/label_volume.h"
#include "io/npz.h"

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace semfuse::io {

/// NumPy shape of a volume: [z, y, x] or [z, y, x, channels] for channels > 1.
std::vector<int64_t> volumeShape(const core::Grid& grid, int channels = 1);

/// Collects the volumes of one result on one grid, then writes them atomically.
class ResultVolumesWriter {
 public:
  explicit ResultVolumesWriter(const core::Grid& grid);
  /// `values` (float, uint8_t or uint32_t) holds numVoxels × channels values, channel fastest;
  /// throws std::invalid_argument naming the volume when its size does not match. add keeps the
  /// values (pass an rvalue to hand them over); addView only refers to them, and they must stay
  /// alive until write() (NpzWriter::addView).
  template <typename T>
  void add(const std::string& name, std::vector<T> values, int channels = 1);
  template <typename T>
  void addView(const std::string& name, const std::vector<T>& values, int channels = 1);
  /// Adds a volume whose values `fill(first, count, out)` writes while the archive is written,
  /// z-slices [first, first + count) at a time (NpzWriter::addGenerated).
  template <typename T>
  void addGenerated(const std::string& name, std::shared_ptr<const NpzWriter::SliceFill<T>> fill, int channels = 1);
  /// Throws core::IoError naming the path.
  void write(const std::string& path) const;

 private:
  void checkSize(const std::string& name, size_t size, int channels) const;
  core::Grid grid_;
  NpzWriter npz_;
};

/// A result's volumes as read back.
struct ResultVolumes {
  std::string path;
  core::Grid grid;
  std::map<std::string, NpyArray> arrays;

  bool has(const std::string& name) const { return arrays.count(name) > 0; }
  /// The volume `name` as T; throws core::IoError naming the file when it is missing, of
  /// another type, or does not match the grid.
  template <typename T>
  std::vector<T> volume(const std::string& name, int channels = 1) const;
  /// The `labels` volume.
  core::LabelVolume labels() const;
  /// Voxels with an observation: TSDF weight > 0 (`fuse`) or count > 0 (`reconstruct`); all
  /// zero when the result has neither.
  std::vector<uint8_t> observed() const;
};

/// Reads volumes.npz; throws core::IoError naming the file when it is missing or malformed.
ResultVolumes readResultVolumes(const std::string& path);

}  // namespace semfuse::io
