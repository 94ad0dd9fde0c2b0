#pragma once
/// @file summary.json of a result directory (docs/outputs.md): what was run on what, the label
/// set, the grid, the meshes and the timings.

#include "core/grid.h"
#include "core/label_set.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace semfuse::io {

/// {"origin_m", "voxel_size_m", "dims", "index_order"} of a grid.
nlohmann::json gridJson(const core::Grid& grid);

/// The fields every result starts with: version, command line, dataset, label set, grid.
nlohmann::json summaryHeader(const std::string& version, const std::string& command_line,
                             const nlohmann::json& dataset, const core::LabelSet& labels,
                             const core::Grid& grid);

/// {"<class>": count, ..., "free": count} of a label volume's values (others ignored).
nlohmann::json labelCountsJson(const std::vector<uint8_t>& labels, const core::LabelSet& label_set);

/// Writes `summary` (pretty-printed) atomically to dir/summary.json.
void writeSummary(const std::string& dir, const nlohmann::json& summary);

/// Reads dir/summary.json; throws core::IoError naming the file when it is missing ("not a
/// semfuse result directory?") or not JSON.
nlohmann::json readSummary(const std::string& dir);

/// The label set a summary records ("classes"); throws core::IoError naming `dir`.
core::LabelSet summaryLabels(const nlohmann::json& summary, const std::string& dir);

}  // namespace semfuse::io
