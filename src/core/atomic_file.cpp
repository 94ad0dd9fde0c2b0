#include "core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>

#include "core/error.h"

namespace semfuse::core {

namespace fs = std::filesystem;

namespace {

/// 16 random hex digits for temporary names. random_device is seeded per process; the counter
/// keeps names distinct between threads of one process even if it were deterministic.
std::string randomSuffix() {
  static std::atomic<uint64_t> counter{0};
  std::random_device rd;
  const uint64_t value =
      (uint64_t(rd()) << 32 ^ uint64_t(rd())) + counter.fetch_add(1) * 0x9E3779B97F4A7C15ull;
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(value));
  return buf;
}

/// Flushes a written file to disk so that the rename never publishes a file whose data is
/// still only in the page cache (after a crash, rename-then-power-loss can otherwise leave an
/// empty file under the final name on some file systems).
void syncFile(const std::string& tmp, const std::string& path) {
  const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    throw IoError(path,
                        "temporary file was not written: " + std::string(std::strerror(errno)));
  }
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0)
    throw IoError(path, "cannot flush to disk: " + std::string(std::strerror(err)));
}

/// `dir` without a trailing separator ("out/" -> "out"), so that it has a file name.
fs::path withoutTrailingSeparator(const std::string& dir) {
  fs::path p = fs::path(dir).lexically_normal();
  if (!p.has_filename() && p.has_parent_path()) p = p.parent_path();
  return p;
}

fs::path parentOf(const fs::path& p) {
  return p.has_parent_path() ? p.parent_path() : fs::path(".");
}

}  // namespace

void writeAtomically(const std::string& path,
                     const std::function<void(const std::string&)>& write) {
  // Same directory as the target, so that the rename stays on one file system (and is atomic).
  const std::string tmp = path + ".tmp-" + randomSuffix();
  try {
    write(tmp);
    syncFile(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw IoError(path, "cannot move the temporary file into place: " + ec.message());
  }
}

void writeTextFile(const std::string& path, const std::string& content) {
  writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out)
      throw IoError(path, "cannot open for writing: " + std::string(std::strerror(errno)));
    out.write(content.data(), std::streamsize(content.size()));
    out.close();
    if (!out) throw IoError(path, "write failed (disk full?)");
  });
}

StagingDirectory::StagingDirectory(const std::string& final_dir, bool replace_existing)
    : final_(withoutTrailingSeparator(final_dir)), replace_existing_(replace_existing) {
  const std::string name = final_.filename().string();
  if (name.empty() || name == "." || name == "..") {
    throw IoError(final_dir, "is not a directory name that can be written as a whole");
  }
  std::error_code ec;
  if (fs::exists(final_, ec) && !replace_existing_) {
    throw IoError(final_dir, "already exists (pass --force to replace it)");
  }
  const fs::path parent = parentOf(final_);
  fs::create_directories(parent, ec);
  if (ec) {
    throw IoError(final_dir,
                        "cannot create parent directory " + parent.string() + ": " + ec.message());
  }
  // Hidden and beside the target: same file system for the rename, and an interrupted run
  // leaves a dot-file that is recognisably partial rather than a half-written output.
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path candidate = parent / ("." + name + ".partial-" + randomSuffix());
    if (fs::create_directory(candidate, ec)) {
      staging_ = candidate;
      return;
    }
    if (ec) {
      throw IoError(
          final_dir, "cannot create staging directory " + candidate.string() + ": " + ec.message());
    }
  }
  throw IoError(final_dir, "cannot create a unique staging directory");
}

StagingDirectory::~StagingDirectory() {
  if (committed_ || staging_.empty()) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);  // best effort: a destructor must not throw
}

void StagingDirectory::commit() {
  if (committed_) return;
  std::error_code ec;
  if (!fs::exists(final_, ec)) {
    fs::rename(staging_, final_, ec);
    if (ec) throw IoError(final_.string(), "cannot move output into place: " + ec.message());
    committed_ = true;
    return;
  }
  if (!replace_existing_) {  // appeared while we were writing
    throw IoError(final_.string(), "already exists (pass --force to replace it)");
  }
  // Move the old output aside before renaming the new one in, so that a failure in between
  // leaves the old output (restored) rather than none; delete it only afterwards.
  const fs::path old =
      parentOf(final_) / ("." + final_.filename().string() + ".old-" + randomSuffix());
  fs::rename(final_, old, ec);
  if (ec) {
    throw IoError(final_.string(), "cannot move the existing output aside: " + ec.message());
  }
  fs::rename(staging_, final_, ec);
  if (ec) {
    std::error_code ignored;
    fs::rename(old, final_, ignored);
    throw IoError(final_.string(), "cannot move output into place: " + ec.message());
  }
  committed_ = true;
  fs::remove_all(old, ec);  // a leftover .old-* directory is harmless; the output is complete
}

}  // namespace semfuse::core
