#pragma once
/// @file Which scenes of a generated dataset train, validate and test.

#include <cstdint>
#include <string>
#include <vector>

namespace semfuse::core {

struct SceneSplits {
  std::vector<std::string> train, val, test;  ///< scene directory names, sorted
  uint64_t seed = 0;                          ///< the seed the split was drawn with
};

}  // namespace semfuse::core
