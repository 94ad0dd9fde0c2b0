#include "fusion_outputs.h"

#include "core/palette.h"
#include "io/npz.h"
#include "io/ply.h"
#include "mesh/marching_cubes.h"
#include "mesh/topology.h"

#include <cctype>

namespace semfuse::cli {

std::vector<int64_t> volumeShape(const core::Grid& g, int channels) {
  std::vector<int64_t> shape = {g.dims.z(), g.dims.y(), g.dims.x()};  // NumPy [z, y, x]
  if (channels > 1) shape.push_back(channels);
  return shape;
}

namespace {

/// The most likely non-free class of a voxel (lowest data-term cost among classes).
int bestClass(const std::vector<float>& data_term, int64_t voxel, int K) {
  const float* f = &data_term[voxel * K];
  int best = 0;
  for (int l = 1; l < K - 1; ++l)
    if (f[l] < f[best]) best = l;
  return best;
}

}  // namespace

std::string fileSafe(const std::string& name) {
  std::string out;
  for (char c : name) out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' ? c : '_';
  return out.empty() ? "class" : out;
}

nlohmann::json gridJson(const core::Grid& grid) {
  return {{"origin_m", {grid.origin_m.x(), grid.origin_m.y(), grid.origin_m.z()}},
          {"voxel_size_m", grid.voxel_size_m},
          {"dims", {grid.dims.x(), grid.dims.y(), grid.dims.z()}},
          {"index_order", "npz arrays are [z, y, x(, label)]; voxel (i,j,k) centre = origin + "
                          "voxel_size * (i,j,k)"}};
}

void writeFusionVolumes(const std::string& dir, const fusion::MultiSensorFuser& fuser,
                        const core::TsdfVolume& fused_tsdf, const std::vector<float>& data_term,
                        const core::LabelVolume& labels) {
  const core::Grid& g = fuser.grid();
  const int K = fuser.numLabels();
  io::NpzWriter npz;
  npz.add("origin", {3}, std::vector<double>{g.origin_m.x(), g.origin_m.y(), g.origin_m.z()});
  npz.add("voxel_size", {1}, std::vector<double>{g.voxel_size_m});
  npz.add("dims", {3}, std::vector<int32_t>{g.dims.x(), g.dims.y(), g.dims.z()});
  npz.add("tsdf", volumeShape(g), fused_tsdf.tsdf);
  npz.add("weight", volumeShape(g), fused_tsdf.weight);
  npz.add("labels", volumeShape(g), labels.labels);
  npz.add("data_term", volumeShape(g, K), data_term);
  for (size_t s = 0; s < fuser.numSensors(); ++s) {
    const std::string prefix = "sensor_" + fuser.sensorName(s) + "_";
    npz.add(prefix + "data_term", volumeShape(g, K), fuser.semantic(s).normalisedDataTerm());
    npz.add(prefix + "count", volumeShape(g), fuser.semantic(s).count);
    npz.add(prefix + "tsdf", volumeShape(g), fuser.tsdf(s).tsdf);
    npz.add(prefix + "weight", volumeShape(g), fuser.tsdf(s).weight);
    if (fuser.featuresEnabled())
      npz.add(prefix + "features", volumeShape(g, core::kNumFeatures), fuser.features(s).features());
  }
  npz.write(dir + "/volumes.npz");
}

std::vector<MeshStats> writeFusionMeshes(const std::string& dir, const core::Dataset& dataset,
                                         const core::TsdfVolume& fused_tsdf,
                                         const std::vector<float>& data_term,
                                         const core::LabelVolume& labels) {
  const core::Grid& g = fused_tsdf.grid;
  const int K = dataset.numLabels();
  std::vector<MeshStats> stats;
  auto record = [&](const std::string& file, const std::string& label, const core::TriangleMesh& m) {
    io::writePly(dir + "/" + file, m);
    stats.push_back({file, label, m.vertices.size(), m.triangles.size(), mesh::isWatertight(m)});
  };

  std::vector<uint8_t> valid(fused_tsdf.weight.size());
  for (size_t v = 0; v < valid.size(); ++v) valid[v] = fused_tsdf.weight[v] > 0;
  core::TriangleMesh surface = mesh::marchingCubes(fused_tsdf.tsdf, g, 0.f, &valid);
  surface.vertex_colors.resize(surface.vertices.size());
  for (size_t i = 0; i < surface.vertices.size(); ++i) {
    const Eigen::Vector3d c = g.worldToVoxel(surface.vertices[i].cast<double>());
    const Eigen::Vector3i n = c.array().round().cast<int>().max(0).min(g.dims.array() - 1);
    surface.vertex_colors[i] =
        core::labelColor(bestClass(data_term, g.index(n.x(), n.y(), n.z()), K), K - 1);
  }
  record("mesh_tsdf.ply", "tsdf", surface);

  std::vector<int64_t> counts(K, 0);
  for (uint8_t l : labels.labels)
    if (l < K) ++counts[l];
  for (int l = 0; l < K - 1; ++l) {
    if (counts[l] == 0) continue;
    core::TriangleMesh m = mesh::labelSurface(labels, l);
    mesh::paint(m, core::labelColor(l, K - 1));
    record("mesh_" + fileSafe(dataset.classes[l]) + ".ply", dataset.classes[l], m);
  }
  return stats;
}

}  // namespace semfuse::cli
