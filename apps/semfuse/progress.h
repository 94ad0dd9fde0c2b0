#pragma once
/// @file A terminal progress bar with rate and ETA, on stderr. On a terminal it redraws one
/// line; otherwise (logs, CI) it prints a line every 10 %.

#include "core/timer.h"
#include "pipeline/job_progress.h"

#include <map>
#include <memory>
#include <string>

namespace semfuse::cli {

class ProgressBar {
 public:
  ProgressBar(std::string label, size_t total, bool enabled = true);
  ~ProgressBar();
  void update(size_t done, const std::string& suffix = "");
  void finish(const std::string& suffix = "");

 private:
  std::string label_;
  size_t total_;
  bool enabled_;
  bool tty_;
  bool finished_ = false;
  int last_decile_ = -1;
  core::Stopwatch clock_;
};

/// A pipeline::JobProgress on the terminal: one bar per stage, created on the stage's first
/// report and finished when done reaches total; notes as lines on stderr. Silent when disabled.
class TerminalProgress {
 public:
  explicit TerminalProgress(bool enabled) : enabled_(enabled) {}
  pipeline::JobProgress callbacks();

 private:
  bool enabled_;
  std::map<std::string, std::unique_ptr<ProgressBar>> bars_;
};

}  // namespace semfuse::cli
