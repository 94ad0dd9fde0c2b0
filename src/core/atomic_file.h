#pragma once
/// @file Writing outputs so that a failure never leaves a partial or corrupted file.

#include <filesystem>
#include <functional>
#include <string>

namespace semfuse::core {

/// Calls `write(tmp_path)` with a temporary path beside `path`, then renames it to `path`.
/// If `write` throws, the temporary is removed and the exception propagates.
void writeAtomically(const std::string& path, const std::function<void(const std::string&)>& write);

/// Writes text content atomically; throws IoError naming the path.
void writeTextFile(const std::string& path, const std::string& content);

/// A staging directory for a multi-file output `final_dir`: everything is written inside
/// path(); commit() renames it to `final_dir` (replacing an existing one only when
/// `replace_existing`); if commit() is never called the staging directory is removed.
class StagingDirectory {
 public:
  StagingDirectory(const std::string& final_dir, bool replace_existing);
  ~StagingDirectory();
  StagingDirectory(const StagingDirectory&) = delete;
  StagingDirectory& operator=(const StagingDirectory&) = delete;

  const std::filesystem::path& path() const { return staging_; }
  std::string file(const std::string& name) const { return (staging_ / name).string(); }
  void commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path staging_;
  bool replace_existing_;
  bool committed_ = false;
};

}  // namespace semfuse::core
