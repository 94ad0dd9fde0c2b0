#include "io/result_volumes.h"

#include "core/error.h"

namespace semfuse::io {

std::vector<int64_t> volumeShape(const core::Grid& g, int channels) {
  std::vector<int64_t> shape = {g.dims.z(), g.dims.y(), g.dims.x()};  // NumPy [z, y, x]
  if (channels > 1) shape.push_back(channels);
  return shape;
}

ResultVolumesWriter::ResultVolumesWriter(const core::Grid& g) : grid_(g) {
  npz_.add("origin", {3}, std::vector<double>{g.origin_m.x(), g.origin_m.y(), g.origin_m.z()});
  npz_.add("voxel_size", {1}, std::vector<double>{g.voxel_size_m});
  npz_.add("dims", {3}, std::vector<int32_t>{g.dims.x(), g.dims.y(), g.dims.z()});
}

void ResultVolumesWriter::checkSize(const std::string& name, size_t size, int channels) const {
  if (size != static_cast<size_t>(grid_.numVoxels()) * static_cast<size_t>(channels))
    throw std::invalid_argument("result volume '" + name + "' has " + std::to_string(size) +
                                " values, the grid " + grid_.describe() + " needs " +
                                std::to_string(channels) + " per voxel");
}

template <typename T>
void ResultVolumesWriter::add(const std::string& name, std::vector<T> values, int channels) {
  checkSize(name, values.size(), channels);
  npz_.add(name, volumeShape(grid_, channels), std::move(values));
}

template <typename T>
void ResultVolumesWriter::addView(const std::string& name, const std::vector<T>& values, int channels) {
  checkSize(name, values.size(), channels);
  npz_.addView(name, volumeShape(grid_, channels), values);
}

template <typename T>
void ResultVolumesWriter::addGenerated(const std::string& name, std::shared_ptr<const NpzWriter::SliceFill<T>> fill,
                                       int channels) {
  npz_.addGenerated(name, volumeShape(grid_, channels), std::move(fill));
}

template void ResultVolumesWriter::addGenerated(const std::string&, std::shared_ptr<const NpzWriter::SliceFill<uint32_t>>,
                                                int);
template void ResultVolumesWriter::addGenerated(const std::string&, std::shared_ptr<const NpzWriter::SliceFill<float>>,
                                                int);
template void ResultVolumesWriter::add(const std::string&, std::vector<float>, int);
template void ResultVolumesWriter::add(const std::string&, std::vector<uint8_t>, int);
template void ResultVolumesWriter::add(const std::string&, std::vector<uint32_t>, int);
template void ResultVolumesWriter::addView(const std::string&, const std::vector<float>&, int);
template void ResultVolumesWriter::addView(const std::string&, const std::vector<uint8_t>&, int);
template void ResultVolumesWriter::addView(const std::string&, const std::vector<uint32_t>&, int);

void ResultVolumesWriter::write(const std::string& path) const { npz_.write(path); }

template <typename T>
std::vector<T> ResultVolumes::volume(const std::string& name, int channels) const {
  const auto it = arrays.find(name);
  if (it == arrays.end()) throw core::IoError(path, "missing array '" + name + "'");
  std::vector<T> values;
  try {
    values = it->second.as<T>();
  } catch (const std::invalid_argument& e) {
    throw core::IoError(path, "'" + name + "': " + e.what());
  }
  if (values.size() != static_cast<size_t>(grid.numVoxels()) * static_cast<size_t>(channels))
    throw core::IoError(path, "'" + name + "' does not match dims");
  return values;
}

template std::vector<float> ResultVolumes::volume(const std::string&, int) const;
template std::vector<uint8_t> ResultVolumes::volume(const std::string&, int) const;
template std::vector<uint32_t> ResultVolumes::volume(const std::string&, int) const;

core::LabelVolume ResultVolumes::labels() const {
  core::LabelVolume v(grid);
  v.labels = volume<uint8_t>("labels");
  return v;
}

std::vector<uint8_t> ResultVolumes::observed() const {
  std::vector<uint8_t> obs(static_cast<size_t>(grid.numVoxels()), 0);
  // fuse writes the TSDF weight, reconstruct the observation count: either > 0 = observed.
  const char* key = has("weight") ? "weight" : has("count") ? "count" : nullptr;
  if (key) {
    const auto w = volume<float>(key);
    for (size_t v = 0; v < w.size(); ++v) obs[v] = w[v] > 0;
  }
  return obs;
}

ResultVolumes readResultVolumes(const std::string& path) {
  ResultVolumes r;
  r.path = path;
  r.arrays = readNpz(path);
  auto get = [&](const char* name) -> const NpyArray& {
    const auto it = r.arrays.find(name);
    if (it == r.arrays.end()) throw core::IoError(path, std::string("missing array '") + name + "'");
    return it->second;
  };
  const auto origin = get("origin").as<double>();
  const auto dims = get("dims").as<int32_t>();
  const auto vs = get("voxel_size").as<double>();
  if (origin.size() != 3 || dims.size() != 3 || vs.size() != 1)
    throw core::IoError(path, "origin, dims or voxel_size has the wrong size");
  r.grid.origin_m = {origin[0], origin[1], origin[2]};
  r.grid.dims = {dims[0], dims[1], dims[2]};
  r.grid.voxel_size_m = vs[0];
  r.grid.validate(path);
  return r;
}

}  // namespace semfuse::io
