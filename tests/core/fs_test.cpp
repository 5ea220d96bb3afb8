// Tests for core/fs.h: staged directories and atomic file writes. The oracle throughout is the
// contract in fs.h and design.md ("never half-written, never silently overwritten"), observed
// through the file system: which entries exist, and what they contain, at each step.
#include "aquatof/core/fs.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <set>
#include <string>
#include <thread>
#include <vector>

#include "aquatof/core/error.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;
using testing::ListEntries;
using testing::WriteText;

// A fresh directory per test, removed afterwards.
class FsTestBase : public ::testing::Test {
 protected:
  testing::TempDir temp_dir_;
  const fs::path root_ = temp_dir_.path();
};

class StagedDirectoryTest : public FsTestBase {};
class AtomicFileTest : public FsTestBase {};

void ExpectOneLineNaming(const std::exception& e, const fs::path& path) {
  const std::string message = e.what();
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST_F(StagedDirectoryTest, RefusesExistingWithoutForceAndLeavesItUntouched) {
  const fs::path final_dir = root_ / "out";
  fs::create_directory(final_dir);
  WriteText(final_dir / "old.txt", "old");
  try {
    StagedDirectory staged(final_dir, /*force=*/false);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    ExpectOneLineNaming(e, final_dir);
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ListEntries(root_), std::vector<std::string>{"out"});
  EXPECT_EQ(ListEntries(final_dir), std::vector<std::string>{"old.txt"});
  EXPECT_EQ(ReadFile(final_dir / "old.txt"), "old");
}

TEST_F(StagedDirectoryTest, CommitMovesStagingIntoPlaceAndCreatesParents) {
  const fs::path final_dir = root_ / "a" / "b" / "out";
  {
    StagedDirectory staged(final_dir, /*force=*/false);
    EXPECT_EQ(staged.final_path(), final_dir);
    EXPECT_EQ(staged.staging().parent_path(), final_dir.parent_path());
    EXPECT_EQ(staged.staging().filename().string().rfind(".out.staging-", 0), 0u)
        << staged.staging();
    EXPECT_TRUE(fs::is_directory(staged.staging()));
    EXPECT_FALSE(fs::exists(final_dir));
    WriteText(staged.staging() / "data.txt", "new");
    staged.Commit();
  }
  EXPECT_EQ(ListEntries(final_dir.parent_path()), std::vector<std::string>{"out"});
  EXPECT_EQ(ReadFile(final_dir / "data.txt"), "new");
}

TEST_F(StagedDirectoryTest, ForceReplacesTheOldDirectoryOnlyAtCommit) {
  const fs::path final_dir = root_ / "out";
  fs::create_directory(final_dir);
  WriteText(final_dir / "old.txt", "old");
  {
    StagedDirectory staged(final_dir, /*force=*/true);
    WriteText(staged.staging() / "new.txt", "new");
    // Before Commit the old directory is still complete and the new content invisible.
    EXPECT_EQ(ListEntries(final_dir), std::vector<std::string>{"old.txt"});
    staged.Commit();
    EXPECT_EQ(ListEntries(final_dir), std::vector<std::string>{"new.txt"});
  }
  EXPECT_EQ(ReadFile(final_dir / "new.txt"), "new");
  // Neither staging nor trash siblings remain.
  EXPECT_EQ(ListEntries(root_), std::vector<std::string>{"out"});
}

TEST_F(StagedDirectoryTest, DestructorWithoutCommitRemovesStagingAndKeepsOld) {
  const fs::path final_dir = root_ / "out";
  fs::create_directory(final_dir);
  WriteText(final_dir / "old.txt", "old");
  {
    StagedDirectory staged(final_dir, /*force=*/true);
    fs::create_directory(staged.staging() / "depth");
    WriteText(staged.staging() / "depth" / "000000.png", "partial");
    EXPECT_EQ(ListEntries(root_).size(), 2u);  // out and the staging sibling
  }                                            // e.g. a render that threw half-way
  EXPECT_EQ(ListEntries(root_), std::vector<std::string>{"out"});
  EXPECT_EQ(ListEntries(final_dir), std::vector<std::string>{"old.txt"});
  EXPECT_EQ(ReadFile(final_dir / "old.txt"), "old");
}

TEST_F(StagedDirectoryTest, DestructorToleratesAStagingDirectoryRemovedByOthers) {
  {
    StagedDirectory staged(root_ / "out", /*force=*/false);
    fs::remove_all(staged.staging());
  }  // must not throw
  EXPECT_TRUE(ListEntries(root_).empty());
}

TEST_F(StagedDirectoryTest, TwoStagingsOfTheSameTargetDoNotCollide) {
  StagedDirectory first(root_ / "out", /*force=*/true);
  StagedDirectory second(root_ / "out", /*force=*/true);
  EXPECT_NE(first.staging(), second.staging());
}

TEST_F(StagedDirectoryTest, TrailingSeparatorNamesTheSameDirectory) {
  StagedDirectory staged(root_ / "out" / "", /*force=*/false);
  EXPECT_EQ(staged.final_path(), root_ / "out");
  staged.Commit();
  EXPECT_TRUE(fs::is_directory(root_ / "out"));
}

TEST_F(AtomicFileTest, WriteFileAtomicRefusesExistingWithoutForce) {
  const fs::path path = root_ / "score.json";
  WriteFileAtomic(path, "first", /*force=*/false);
  EXPECT_EQ(ReadFile(path), "first");
  try {
    WriteFileAtomic(path, "second", /*force=*/false);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    ExpectOneLineNaming(e, path);
  }
  EXPECT_EQ(ReadFile(path), "first");
  WriteFileAtomic(path, "third", /*force=*/true);
  EXPECT_EQ(ReadFile(path), "third");
  EXPECT_EQ(ListEntries(root_), std::vector<std::string>{"score.json"});  // no temporaries left
}

TEST_F(AtomicFileTest, WriteThenReadIsByteExact) {
  // Oracle: identity, for content with NUL bytes, all 256 byte values and no trailing newline.
  std::string contents;
  for (int i = 0; i < 256; ++i) contents.push_back(static_cast<char>(i));
  contents += std::string(3, '\0');
  const fs::path path = root_ / "new" / "dir" / "blob.bin";
  WriteFileAtomic(path, contents, /*force=*/false);
  EXPECT_EQ(ReadFile(path), contents);
  WriteFileAtomic(path.parent_path() / "empty", "", /*force=*/false);
  EXPECT_EQ(ReadFile(path.parent_path() / "empty"), "");
  EXPECT_EQ(ListEntries(path.parent_path()), (std::vector<std::string>{"blob.bin", "empty"}));
}

TEST_F(AtomicFileTest, TemporarySiblingIsHiddenUniqueAndKeepsTheExtension) {
  const fs::path path = root_ / "depth.png";
  const fs::path a = TemporarySibling(path);
  const fs::path b = TemporarySibling(path);
  EXPECT_NE(a, b);
  EXPECT_EQ(a.parent_path(), root_);
  EXPECT_EQ(a.filename().string().rfind(".depth.tmp-" + std::to_string(::getpid()) + "-", 0), 0u)
      << a;
  EXPECT_EQ(a.extension(), ".png");
  EXPECT_FALSE(fs::exists(a));  // a name only

  // Unique across threads too (the counter is atomic).
  constexpr int kThreads = 4;
  constexpr int kPerThread = 500;
  std::vector<std::vector<fs::path>> names(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i) names[t].push_back(TemporarySibling(path));
    });
  }
  for (std::thread& thread : threads) thread.join();
  std::set<fs::path> unique;
  for (const auto& list : names) unique.insert(list.begin(), list.end());
  EXPECT_EQ(unique.size(), static_cast<std::size_t>(kThreads * kPerThread));
}

TEST_F(AtomicFileTest, ReadFileOfMissingFileOrDirectoryThrowsInputError) {
  const fs::path missing = root_ / "missing.yaml";
  try {
    ReadFile(missing);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    ExpectOneLineNaming(e, missing);
    EXPECT_EQ(e.file(), missing.string());
  }
  EXPECT_THROW(ReadFile(root_), InputError);
}

}  // namespace
}  // namespace aquatof
