#pragma once
/// @file splits.json of a generated dataset: which scenes train, validate and test.

#include "core/scene_splits.h"

#include <string>

namespace semfuse::io {

/// Reads data_dir/splits.json; throws core::IoError naming it when missing ("is it a `semfuse
/// simulate` output?") or malformed.
core::SceneSplits readSplits(const std::string& data_dir);
/// Writes data_dir/splits.json atomically.
void writeSplits(const std::string& data_dir, const core::SceneSplits& splits);

}  // namespace semfuse::io
