// Tests for core/fs.h: staged directories and atomic file writes. The oracle throughout is the
// contract in fs.h and design.md ("never half-written, never silently overwritten"), observed
// through the file system: which entries exist, and what they contain, at each step.
#include "aquatof/core/fs.h"

#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "aquatof/core/error.h"
#include "common/test_util.h"

extern char** environ;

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
class AbandonedStagingTest : public FsTestBase {};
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

// A process id that no process has any more: a child that has exited and been reaped. (If the
// kernel hands the pid out again before the test checks it, the new process's start time
// differs from the recorded one, and the owner is still provably gone.)
long long PidOfAFinishedChild() {
  const char* argv[] = {"/bin/true", nullptr};
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, argv[0], nullptr, nullptr, const_cast<char**>(argv), environ), 0);
  int status = 0;
  EXPECT_EQ(waitpid(pid, &status, 0), pid);
  return static_cast<long long>(pid);
}

// A staging directory as a run with `owner` would have left it, with some content.
fs::path MakeStaging(const fs::path& parent, const std::string& name, const StagingOwner& owner) {
  const fs::path dir = parent / name;
  fs::create_directories(dir / "depth");
  WriteText(dir / "depth" / "000000.png", "partial");
  WriteText(dir / kStagingOwnerFile, owner.ToText());
  return dir;
}

TEST_F(StagedDirectoryTest, StagingHoldsAnOwnerRecordOfThisProcessUntilCommit) {
  StagedDirectory staged(root_ / "out", /*force=*/false);
  StagingOwner owner;
  ASSERT_TRUE(StagingOwner::FromText(ReadFile(staged.staging() / kStagingOwnerFile), &owner));
  const StagingOwner self = StagingOwner::OfThisProcess();
  EXPECT_EQ(owner.pid, static_cast<long long>(::getpid()));
  EXPECT_EQ(owner.host, self.host);
  EXPECT_EQ(owner.boot_id, self.boot_id);
  EXPECT_EQ(owner.pid_namespace, self.pid_namespace);
  EXPECT_EQ(owner.start_ticks, self.start_ticks);
  EXPECT_FALSE(owner.host.empty() || owner.boot_id.empty() || owner.pid_namespace.empty());
  EXPECT_GT(owner.start_ticks, 0u);
  EXPECT_FALSE(owner.ProvablyGone());  // this process runs
  WriteText(staged.staging() / "data.txt", "new");
  staged.Commit();
  EXPECT_EQ(ListEntries(root_ / "out"), std::vector<std::string>{"data.txt"});
}

TEST_F(AbandonedStagingTest, ADeadOwnerOnThisHostIsRemovedByTheNextRun) {
  // Oracle: fs.h's rule. A dead pid on this host, and this process's own pid with another start
  // time (the pid of a dead owner reused by a process that started later), are both gone.
  StagingOwner dead = StagingOwner::OfThisProcess();
  dead.pid = PidOfAFinishedChild();
  StagingOwner reused = StagingOwner::OfThisProcess();
  reused.start_ticks += 1;
  MakeStaging(root_, ".out.staging-" + std::to_string(dead.pid) + "-0", dead);
  MakeStaging(root_, ".other.staging-1-3", reused);
  WriteText(root_ / "kept.txt", "unrelated");
  {
    StagedDirectory staged(root_ / "out", /*force=*/false);
    // Only the new staging directory and the unrelated file remain.
    const std::vector<std::string> names = ListEntries(root_);
    ASSERT_EQ(names.size(), 2u);
    EXPECT_EQ(names[0], staged.staging().filename().string());
    EXPECT_EQ(names[1], "kept.txt");
    staged.Commit();
  }
  EXPECT_EQ(ListEntries(root_), (std::vector<std::string>{"kept.txt", "out"}));
}

TEST_F(AbandonedStagingTest, AZombieOwnerIsGone) {
  // Oracle: fs.h's rule. A process that has exited but is not yet reaped (its parent killed
  // with it, init not having got to it) keeps its pid and start time in /proc, state 'Z'; it
  // writes nothing any more.
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string text = StagingOwner::OfThisProcess().ToText();
    const ssize_t written = ::write(fds[1], text.data(), text.size());
    ::_exit(written == static_cast<ssize_t>(text.size()) ? 0 : 1);
  }
  ::close(fds[1]);
  std::string text;
  char buffer[256];
  for (ssize_t n; (n = ::read(fds[0], buffer, sizeof buffer)) > 0;)
    text.append(buffer, static_cast<std::size_t>(n));
  ::close(fds[0]);
  siginfo_t info{};
  // Waits for the exit but leaves the child a zombie (WNOWAIT).
  ASSERT_EQ(::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOWAIT), 0);
  StagingOwner owner;
  ASSERT_TRUE(StagingOwner::FromText(text, &owner)) << text;
  ASSERT_TRUE(fs::exists("/proc/" + std::to_string(pid))) << "a zombie keeps its /proc entry";
  EXPECT_TRUE(owner.ProvablyGone());
  int status = 0;
  EXPECT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(owner.ProvablyGone());
}

TEST_F(AbandonedStagingTest, LiveOwnersOtherHostsAndUnprovableOnesAreKept) {
  // Oracle: fs.h's rule: only an owner of this host that provably no longer runs is gone.
  const StagingOwner self = StagingOwner::OfThisProcess();
  const long long dead_pid = PidOfAFinishedChild();
  StagingOwner other_host = self, other_boot = self, other_namespace = self, unknown = self;
  other_host.host += ".elsewhere";
  other_boot.boot_id = "00000000-0000-0000-0000-000000000000";
  other_namespace.pid_namespace = "pid:[1]";
  unknown.start_ticks = 0;
  for (StagingOwner* o : {&other_host, &other_boot, &other_namespace, &unknown}) o->pid = dead_pid;
  std::vector<std::string> kept = {
      MakeStaging(root_, ".out.staging-live-0", self).filename().string(),
      MakeStaging(root_, ".out.staging-host-0", other_host).filename().string(),
      MakeStaging(root_, ".out.staging-boot-0", other_boot).filename().string(),
      MakeStaging(root_, ".out.staging-ns-0", other_namespace).filename().string(),
      MakeStaging(root_, ".out.staging-unknown-0", unknown).filename().string()};
  // Without a record, with a malformed one, and a file (not a directory) of the pattern.
  fs::create_directory(root_ / ".out.staging-norecord-0");
  kept.push_back(".out.staging-norecord-0");
  StagingOwner dead = self;
  dead.pid = dead_pid;
  const fs::path truncated = MakeStaging(root_, ".out.staging-truncated-0", dead);
  std::string text = dead.ToText();
  WriteText(truncated / kStagingOwnerFile, text.substr(0, text.rfind("start_ticks")));
  kept.push_back(truncated.filename().string());
  WriteText(root_ / ".out.staging-file-0", dead.ToText());
  kept.push_back(".out.staging-file-0");
  std::sort(kept.begin(), kept.end());

  EXPECT_TRUE(RemoveAbandonedStagingDirectories(root_).empty());
  EXPECT_EQ(ListEntries(root_), kept);
  { StagedDirectory staged(root_ / "out", /*force=*/false); }  // a run into the same parent
  EXPECT_EQ(ListEntries(root_), kept);
  for (const std::string& name : kept) {
    if (fs::exists(root_ / name / "depth")) {
      EXPECT_EQ(ReadFile(root_ / name / "depth" / "000000.png"), "partial") << name;
    }
  }
}

TEST_F(AbandonedStagingTest, OwnerRecordRoundTripsAndRejectsIncompleteText) {
  StagingOwner o;
  o.host = "node07.cluster";
  o.boot_id = "6c1f0e0a-5d1b-4a55-9d0c-2b8f3e1f6a77";
  o.pid_namespace = "pid:[4026531836]";
  o.pid = 4242;
  o.start_ticks = 123456789;
  StagingOwner back;
  ASSERT_TRUE(StagingOwner::FromText(o.ToText(), &back));
  EXPECT_EQ(back.host, o.host);
  EXPECT_EQ(back.boot_id, o.boot_id);
  EXPECT_EQ(back.pid_namespace, o.pid_namespace);
  EXPECT_EQ(back.pid, o.pid);
  EXPECT_EQ(back.start_ticks, o.start_ticks);
  const std::string text = o.ToText();
  for (const std::string& bad :
       {std::string(), text.substr(text.find('\n') + 1), text.substr(0, text.rfind("start")),
        text + "extra 1\n",
        text.substr(0, text.find("pid 4242")) + "pid 42x" + text.substr(text.find("\nstart"))})
    EXPECT_FALSE(StagingOwner::FromText(bad, &back)) << bad;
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

TEST_F(AtomicFileTest, AWriterInPiecesIsTheConcatenationAndNothingUntilCommit) {
  // Oracle: identity with the concatenated pieces (small ones that are buffered, and one larger
  // than the buffer that goes straight through), and the guarantees of WriteFileAtomic.
  std::string whole;
  const fs::path path = root_ / "mesh.ply";
  {
    AtomicFileWriter writer(path, /*force=*/false);
    for (int piece = 0; piece < 5; ++piece) {
      std::string bytes(piece == 3 ? (3u << 20) + 7 : 1000u + piece,
                        static_cast<char>('a' + piece));
      bytes[0] = '\0';
      writer.Write(bytes);
      whole += bytes;
      EXPECT_FALSE(fs::exists(path)) << "visible before Commit";
    }
    writer.Commit();
  }
  EXPECT_EQ(ReadFile(path), whole);
  EXPECT_THROW(AtomicFileWriter(path, /*force=*/false), InputError);
  {
    AtomicFileWriter abandoned(path, /*force=*/true);
    abandoned.Write(std::string(10, 'x'));
  }  // destroyed without Commit: the old file stays, the temporary goes
  EXPECT_EQ(ReadFile(path), whole);
  EXPECT_EQ(ListEntries(root_), std::vector<std::string>{"mesh.ply"});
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
