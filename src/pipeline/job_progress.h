#pragma once
/// @file How a long job reports what it is doing: progress per stage and one-line notes.

#include "fusion/dataset_fusion.h"

#include <functional>
#include <string>

namespace semfuse::pipeline {

struct JobProgress {
  /// (stage, done, total) per unit of work; a stage is finished when done == total.
  fusion::ProgressFn stage;
  /// A line worth telling the user ("grid: …", a fallback taken).
  std::function<void(const std::string& line)> note;

  void report(const std::string& line) const {
    if (note) note(line);
  }
};

}  // namespace semfuse::pipeline
