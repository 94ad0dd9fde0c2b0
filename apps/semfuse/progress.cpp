#include "progress.h"

#include <cstdio>
#include <unistd.h>

namespace semfuse::cli {

ProgressBar::ProgressBar(std::string label, size_t total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled), tty_(isatty(fileno(stderr))),
      clock_() {}

ProgressBar::~ProgressBar() {
  if (enabled_ && tty_ && !finished_) std::fputc('\n', stderr);
}

void ProgressBar::update(size_t done, const std::string& suffix) {
  if (!enabled_ || total_ == 0) return;
  const double frac = static_cast<double>(done) / static_cast<double>(total_);
  const double elapsed = clock_.seconds();
  const double eta = done > 0 ? elapsed * (1 - frac) / frac : 0;
  if (tty_) {
    const int width = 30;
    const int filled = static_cast<int>(frac * width);
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r%-14s [%s] %zu/%zu  %.1fs, ETA %.1fs %s\033[K", label_.c_str(),
                 bar.c_str(), done, total_, elapsed, eta, suffix.c_str());
  } else {
    const int decile = static_cast<int>(frac * 10);
    if (decile == last_decile_) return;
    last_decile_ = decile;
    std::fprintf(stderr, "%s: %zu/%zu (%d%%) %.1fs, ETA %.1fs %s\n", label_.c_str(), done,
                 total_, decile * 10, elapsed, eta, suffix.c_str());
  }
  std::fflush(stderr);
}

void ProgressBar::finish(const std::string& suffix) {
  if (!enabled_ || finished_) return;
  update(total_, suffix);
  if (tty_) std::fputc('\n', stderr);
  finished_ = true;
}

pipeline::JobProgress TerminalProgress::callbacks() {
  pipeline::JobProgress p;
  p.stage = [this](const std::string& stage, size_t done, size_t total) {
    auto& bar = bars_[stage];
    if (!bar) bar = std::make_unique<ProgressBar>(stage, total, enabled_);
    if (done == total) bar->finish(); else bar->update(done);
  };
  p.note = [this](const std::string& line) {
    if (enabled_) std::fprintf(stderr, "%s\n", line.c_str());
  };
  return p;
}

}  // namespace semfuse::cli
