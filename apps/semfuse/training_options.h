#pragma once
/// @file The options of `semfuse train` that fill nn::TrainingOptions.

#include "nn/trainer.h"

#include <string>

namespace CLI {
class App;
}

namespace semfuse::cli {

/// Options given as words, turned into TrainingOptions after parsing.
struct TrainingChoices {
  std::string features;  ///< d,g,n[,count]; empty: standard fusion unless --fusion learned
  std::string fusion = "auto";
  std::string target = "full";
  std::string crop_sampling = "surface";
  std::string class_weighting = "none";
  std::string schedule = "step";
  std::string confidence_prior = "none";

  /// Throws std::invalid_argument naming a bad value.
  void applyTo(nn::TrainingOptions& options) const;
};

/// Registers every option of a new training run on `cmd` (--data, --sensors, --epochs, …).
void addTrainingOptions(CLI::App& cmd, nn::TrainingOptions& options, TrainingChoices& choices);

}  // namespace semfuse::cli
