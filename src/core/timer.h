#pragma once
/// @file Wall-clock time of a stage, for the timings every output records.

#include <chrono>

namespace semfuse::core {

/// Starts at construction; seconds() is the wall time since then (steady clock).
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace semfuse::core
