#include "core/atomic_file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/test_data.h"
#include "core/error.h"

namespace semfuse::core {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Names of the entries of `dir`, sorted.
std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(WriteAtomically, WritesAndReplacesLeavingNoTemporary) {
  test::TempDir tmp;
  const std::string path = (tmp / "a.txt").string();
  writeTextFile(path, "first");
  EXPECT_EQ(slurp(path), "first");
  writeTextFile(path, "second, longer");
  EXPECT_EQ(slurp(path), "second, longer");
  EXPECT_EQ(listing(tmp.path()), std::vector<std::string>{"a.txt"});
}

TEST(WriteAtomically, TemporaryIsBesideTheTarget) {
  test::TempDir tmp;
  const std::string path = (tmp / "out.bin").string();
  std::string seen;
  writeAtomically(path, [&](const std::string& t) {
    seen = t;
    std::ofstream(t) << "x";
  });
  EXPECT_EQ(fs::path(seen).parent_path(), tmp.path());
  EXPECT_EQ(fs::path(seen).filename().string().rfind("out.bin.tmp-", 0), 0u) << seen;
  EXPECT_FALSE(fs::exists(seen));
}

TEST(WriteAtomically, ThrowingWriterLeavesNoFileAndNoTemporary) {
  test::TempDir tmp;
  const std::string path = (tmp / "result.npz").string();
  EXPECT_THROW(writeAtomically(path,
                               [](const std::string& t) {
                                 std::ofstream(t) << "half of the data";
                                 throw std::runtime_error("disk on fire");
                               }),
               std::runtime_error);
  EXPECT_TRUE(listing(tmp.path()).empty());

  // An existing file keeps its old content.
  writeTextFile(path, "old");
  EXPECT_THROW(writeAtomically(path,
                               [](const std::string& t) {
                                 std::ofstream(t) << "new";
                                 throw core::IoError(t, "failed");
                               }),
               core::IoError);
  EXPECT_EQ(slurp(path), "old");
  EXPECT_EQ(listing(tmp.path()), std::vector<std::string>{"result.npz"});
}

TEST(WriteAtomically, WriterThatWritesNothingIsAnError) {
  test::TempDir tmp;
  const std::string path = (tmp / "x").string();
  try {
    writeAtomically(path, [](const std::string&) {});
    FAIL() << "expected IoError";
  } catch (const core::IoError& e) {
    EXPECT_EQ(e.path(), path);
  }
  EXPECT_TRUE(listing(tmp.path()).empty());
}

TEST(WriteTextFile, MissingDirectoryThrowsNamingThePath) {
  test::TempDir tmp;
  const std::string path = (tmp / "no" / "such" / "dir.txt").string();
  try {
    writeTextFile(path, "x");
    FAIL() << "expected IoError";
  } catch (const core::IoError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
}

TEST(StagingDirectory, WithoutCommitLeavesNothing) {
  test::TempDir tmp;
  const fs::path final_dir = tmp / "run";
  {
    StagingDirectory staging(final_dir.string(), false);
    EXPECT_TRUE(fs::is_directory(staging.path()));
    EXPECT_EQ(staging.path().parent_path(), tmp.path());
    EXPECT_EQ(staging.path().filename().string().rfind(".run.partial-", 0), 0u);
    writeTextFile(staging.file("a.txt"), "a");
    fs::create_directory(staging.path() / "sub");
    writeTextFile(staging.file("sub/b.txt"), "b");
    EXPECT_FALSE(fs::exists(final_dir));
  }
  EXPECT_TRUE(listing(tmp.path()).empty());
}

TEST(StagingDirectory, CommitMovesTheDirectoryIntoPlace) {
  test::TempDir tmp;
  const fs::path final_dir = tmp / "results" / "run1";  // parent created on demand
  {
    StagingDirectory staging(final_dir.string(), false);
    writeTextFile(staging.file("summary.json"), "{}\n");
    staging.commit();
    EXPECT_TRUE(fs::is_directory(final_dir));
  }
  EXPECT_EQ(slurp(final_dir / "summary.json"), "{}\n");
  EXPECT_EQ(listing(tmp / "results"), std::vector<std::string>{"run1"});
}

TEST(StagingDirectory, ExistingOutputWithoutReplaceThrows) {
  test::TempDir tmp;
  const fs::path final_dir = tmp / "out";
  fs::create_directory(final_dir);
  writeTextFile((final_dir / "keep.txt").string(), "precious");
  try {
    StagingDirectory staging(final_dir.string(), false);
    FAIL() << "expected IoError";
  } catch (const core::IoError& e) {
    EXPECT_EQ(e.path(), final_dir.string());
    EXPECT_EQ(e.reason(), "already exists (pass --force to replace it)");
  }
  EXPECT_EQ(slurp(final_dir / "keep.txt"), "precious");
  EXPECT_EQ(listing(tmp.path()), std::vector<std::string>{"out"});
}

TEST(StagingDirectory, ReplaceKeepsTheOldOutputUntilCommit) {
  test::TempDir tmp;
  const fs::path final_dir = tmp / "out";
  fs::create_directory(final_dir);
  writeTextFile((final_dir / "old.txt").string(), "old");
  {
    StagingDirectory staging((final_dir.string() + "/"), true);  // trailing slash is fine
    writeTextFile(staging.file("new.txt"), "new");
    EXPECT_TRUE(fs::exists(final_dir / "old.txt"));  // a failed run would keep it
    staging.commit();
  }
  EXPECT_EQ(listing(final_dir), std::vector<std::string>{"new.txt"});
  EXPECT_EQ(listing(tmp.path()), std::vector<std::string>{"out"});  // no .old-* left

  // Not committing with replace leaves the existing output as it was.
  { StagingDirectory staging(final_dir.string(), true); }
  EXPECT_EQ(listing(final_dir), std::vector<std::string>{"new.txt"});
  EXPECT_EQ(listing(tmp.path()), std::vector<std::string>{"out"});
}

TEST(StagingDirectory, OutputAppearingDuringTheRunIsNotOverwritten) {
  test::TempDir tmp;
  const fs::path final_dir = tmp / "out";
  {
    StagingDirectory staging(final_dir.string(), false);
    fs::create_directory(final_dir);  // another process got there first
    EXPECT_THROW(staging.commit(), core::IoError);
  }
  EXPECT_EQ(listing(tmp.path()), std::vector<std::string>{"out"});
  EXPECT_TRUE(fs::is_empty(final_dir));
}

}  // namespace
}  // namespace semfuse::core
