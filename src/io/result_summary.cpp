#include "io/result_summary.h"

#include "core/atomic_file.h"
#include "core/error.h"

#include <fstream>

namespace semfuse::io {

nlohmann::json gridJson(const core::Grid& grid) {
  return {{"origin_m", {grid.origin_m.x(), grid.origin_m.y(), grid.origin_m.z()}},
          {"voxel_size_m", grid.voxel_size_m},
          {"dims", {grid.dims.x(), grid.dims.y(), grid.dims.z()}},
          {"index_order", "npz arrays are [z, y, x(, label)]; voxel (i,j,k) centre = origin + "
                          "voxel_size * (i,j,k)"}};
}

nlohmann::json summaryHeader(const std::string& version, const std::string& command_line,
                             const nlohmann::json& dataset, const core::LabelSet& labels,
                             const core::Grid& grid) {
  nlohmann::json s;
  s["semfuse_version"] = version;
  s["command"] = command_line;
  s["dataset"] = dataset;
  s["classes"] = labels.classes;
  s["num_labels"] = labels.numLabels();
  s["free_label"] = labels.freeLabel();
  s["grid"] = gridJson(grid);
  return s;
}

nlohmann::json labelCountsJson(const std::vector<uint8_t>& labels, const core::LabelSet& label_set) {
  const int K = label_set.numLabels();
  std::vector<int64_t> counts(static_cast<size_t>(K), 0);
  for (uint8_t l : labels)
    if (l < K) ++counts[l];
  nlohmann::json j;
  for (int l = 0; l < K; ++l) j[label_set.name(l)] = counts[static_cast<size_t>(l)];
  return j;
}

void writeSummary(const std::string& dir, const nlohmann::json& summary) {
  core::writeTextFile(dir + "/summary.json", summary.dump(2) + "\n");
}

nlohmann::json readSummary(const std::string& dir) {
  const std::string path = dir + "/summary.json";
  std::ifstream in(path);
  if (!in) throw core::IoError(path, "cannot open (not a semfuse result directory?)");
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw core::IoError(path, std::string("invalid JSON: ") + e.what());
  }
}

core::LabelSet summaryLabels(const nlohmann::json& summary, const std::string& dir) {
  try {
    return core::LabelSet{summary.at("classes").get<std::vector<std::string>>()};
  } catch (const nlohmann::json::exception& e) {
    throw core::IoError(dir + "/summary.json", std::string("no class list: ") + e.what());
  }
}

}  // namespace semfuse::io
