#pragma once
/// @file Writing the results of fusion: volumes.npz, meshes (PLY), summary.json.

#include "core/dataset.h"
#include "core/label_volume.h"
#include "fusion/multi_sensor_fuser.h"

#include <nlohmann/json.hpp>
#include <string>

namespace semfuse::cli {

struct MeshStats {
  std::string file;
  std::string label;
  size_t vertices = 0, triangles = 0;
  bool watertight = false;
};

/// volumes.npz (layout in docs/outputs.md) into `dir`.
void writeFusionVolumes(const std::string& dir, const fusion::MultiSensorFuser& fuser,
                        const core::TsdfVolume& fused_tsdf, const std::vector<float>& data_term,
                        const core::LabelVolume& labels);

/// mesh_tsdf.ply (zero level of the fused TSDF, coloured by each vertex's most likely class)
/// and one watertight mesh_<class>.ply per class present in `labels`.
std::vector<MeshStats> writeFusionMeshes(const std::string& dir, const core::Dataset& dataset,
                                         const core::TsdfVolume& fused_tsdf,
                                         const std::vector<float>& data_term,
                                         const core::LabelVolume& labels);

nlohmann::json gridJson(const core::Grid& grid);

/// NumPy shape of a volume: [z, y, x] or [z, y, x, channels] for channels > 1.
std::vector<int64_t> volumeShape(const core::Grid& grid, int channels = 1);

/// Class name made safe for a file name ("tvs", "my_class").
std::string fileSafe(const std::string& name);

}  // namespace semfuse::cli
