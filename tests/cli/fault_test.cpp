// Faults in the middle of a run (README "Reliability", the fault matrix): a process killed with
// SIGKILL at several points of render, reconstruct, calibrate and sweep; a full disk (a small
// tmpfs) and a read-only output folder. Oracles: design.md's output contract (a result appears
// complete under its final name or not at all; a re-run completes; nothing is overwritten) and
// the error contract (a system failure is exit 1 with one line naming the file and the system's
// reason, and leaves nothing behind). The bytes of an uninterrupted run are the oracle of a
// resumed sweep.
//
// The disk faults need a private mount namespace (util-linux `unshare -m`, as root, or `unshare
// -rm` where user namespaces are allowed); where neither works the tests say so and skip.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "aquatof/core/fs.h"
#include "common/test_util.h"

extern char** environ;

namespace aquatof {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::Lines;
using testing::ReadText;
using testing::WriteText;

constexpr auto Quote = testing::ShellQuote;

// The CPU time (user + system, clock ticks) a live process has used; -1 once it is gone.
long long CpuTicks(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  if (!std::getline(in, stat)) return -1;
  // Fields after the command name (which may hold spaces) start after the last ')'.
  std::istringstream rest(stat.substr(stat.rfind(')') + 2));
  std::string field;
  long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stoll(field);
    if (i == 15) stime = std::stoll(field);
  }
  return utime + stime;
}

// The aquatof binary with `args`, started in its own process group (so that a kill can reach the
// children a sweep starts), output discarded.
pid_t SpawnAquatof(const std::vector<std::string>& args) {
  std::vector<std::string> all = {AQUATOF_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t quiet;
  posix_spawn_file_actions_init(&quiet);
  posix_spawn_file_actions_addopen(&quiet, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&quiet, 2, "/dev/null", O_WRONLY, 0);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attributes, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &quiet, &attributes, argv.data(), environ);
  posix_spawn_file_actions_destroy(&quiet);
  posix_spawnattr_destroy(&attributes);
  return rc == 0 ? pid : -1;
}

// Kills `pid` (its whole process group if `group`) with SIGKILL as soon as `ready(pid)` holds,
// and reaps it. True if it was killed; false if it exited first (the kill point was never
// reached). The deadline guards against a hang only; what is asserted never depends on timing.
bool KillWhen(pid_t pid, const std::function<bool(pid_t)>& ready, bool group = true) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    if (ready(pid)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  kill(group ? -pid : pid, SIGKILL);
  waitpid(pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

// True while process `pid` runs (a zombie, dead but not yet reaped by its new parent, is not).
bool Alive(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  if (!std::getline(in, stat)) return false;
  const std::size_t state = stat.rfind(')') + 2;
  return state < stat.size() && stat[state] != 'Z' && stat[state] != 'X';
}

// Kill points: after the process has used `ticks` of CPU time (a point in its work, whatever
// the machine's load), or once `path` exists.
std::function<bool(pid_t)> AfterCpu(long long ticks) {
  return [ticks](pid_t pid) { return CpuTicks(pid) >= ticks; };
}
std::function<bool(pid_t)> Once(std::function<bool()> condition) {
  return [condition = std::move(condition)](pid_t) { return condition(); };
}

// Hidden siblings our writers leave while they work: staging directories and temporary files.
std::vector<std::string> WorkInProgress(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.find(".staging-") != std::string::npos || name.find(".tmp-") != std::string::npos)
      out.push_back(name);
  }
  return out;
}

// True once `dir` holds a staging directory with its owner record: the writer is at work. (In
// the instant between creating the directory and renaming its record in, a kill leaves an empty
// directory that no run can prove abandoned: fs.h.)
bool Writing(const fs::path& dir) {
  if (!fs::exists(dir)) return false;
  for (const std::string& name : WorkInProgress(dir))
    if (name.find(".staging-") != std::string::npos && fs::exists(dir / name / kStagingOwnerFile))
      return true;
  return false;
}

// A command run with `mount_dir` replaced by a fresh tmpfs (`options`, e.g. "size=64k" or
// "ro") in a private mount namespace; after it, `listing` holds what is left in the tmpfs.
struct ConfinedRun {
  CommandResult result;
  std::set<std::string> listing;
};

// Why confined runs cannot work here ("" if they can): tried once per process.
const std::string& WhyNoMountNamespace() {
  static const std::string reason = [] {
    for (const char* unshare : {"unshare -m --propagation private", "unshare -rm"}) {
      const std::string probe =
          std::string(unshare) + " sh -c 'mount -t tmpfs -o size=16k tmpfs /mnt' >/dev/null 2>&1";
      if (std::system(probe.c_str()) == 0) return std::string();
    }
    return std::string(
        "no private mount namespace here (unshare -m needs root or user namespaces): the disk "
        "faults are not tested on this machine");
  }();
  return reason;
}

std::string UnshareCommand() {
  return std::system("unshare -m --propagation private true >/dev/null 2>&1") == 0
             ? "unshare -m --propagation private"
             : "unshare -rm";
}

// Runs `command` (one shell command; its exit code and output are the result's) with
// `mount_dir` a fresh tmpfs mounted with `options` (filled up first if `full`); `then` runs
// after the listing is taken, in the same namespace (e.g. a remount and a re-run; it reports
// through files of its own).
ConfinedRun RunConfined(const fs::path& work, const fs::path& mount_dir, const std::string& options,
                        const std::string& command, const std::string& then = "",
                        bool full = false) {
  fs::create_directories(mount_dir);
  const fs::path script = work / "confined.sh", listing = work / "left.txt";
  const fs::path out = work / "confined.out", err = work / "confined.err";
  // `full`: the tmpfs filled up before the command (a hidden file, removed after it).
  const fs::path fill = mount_dir / ".fill";
  const std::string fill_it =
      full ? "dd if=/dev/zero of=" + Quote(fill) + " bs=4k 2>/dev/null\n" : "";
  const std::string unfill = full ? "rm -f " + Quote(fill) + "\n" : "";
  WriteText(script, "mount -t tmpfs -o " + options + " tmpfs " + Quote(mount_dir) +
                        " || exit 97\n" + fill_it + command + " >" + Quote(out) + " 2>" +
                        Quote(err) + "\nrc=$?\n" + unfill + "(cd " + Quote(mount_dir) +
                        " && find . -mindepth 1) >" + Quote(listing) + "\n" + then +
                        "\nexit $rc\n");
  ConfinedRun run;
  const int status = std::system((UnshareCommand() + " sh " + Quote(script)).c_str());
  run.result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.result.out = ReadText(out);
  run.result.err = ReadText(err);
  for (const std::string& line : Lines(ReadText(listing))) run.listing.insert(line);
  return run;
}

std::string Aquatof(const std::string& args) {
  return Quote(AQUATOF_BINARY) + " " + args;
}

// A failed write: exit 1, one error line (after any progress lines) with the system's reason,
// nothing left in the folder.
void ExpectCleanFailure(const ConfinedRun& run, const std::string& reason) {
  EXPECT_EQ(run.result.exit_code, 1) << run.result.err;
  const std::vector<std::string> lines = Lines(run.result.err);
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines.back().rfind("aquatof: failure: ", 0), 0u) << run.result.err;
  EXPECT_NE(lines.back().find(reason), std::string::npos) << run.result.err;
  EXPECT_EQ(run.result.err.find("aquatof: "), run.result.err.rfind("aquatof: ")) << run.result.err;
  EXPECT_TRUE(run.listing.empty()) << "left behind: " << *run.listing.begin();
}

// The pool wall 0.5 m away under water (the default housing), one noise-free sample per pixel:
// 3 frames are about 12 MB with their EXR channels.
class Faults : public ::testing::Test {
 protected:
  void SetUp() override { WriteText(dir() / "scene.yaml", testing::kWallScene); }
  const fs::path& dir() const { return temp_.path(); }
  fs::path Scene() const { return dir() / "scene.yaml"; }
  static std::string Frames(int n) {
    return "--frames " + std::to_string(n) + " --set render.samples_per_pixel=1";
  }
  CommandResult Run(const std::string& args) { return testing::RunAquatof(args, dir() / "logs"); }
  // A dataset of three frames, rendered once per test that needs one.
  fs::path Dataset() {
    const fs::path data = dir() / "data";
    if (!fs::exists(data)) {
      const CommandResult r = Run("render " + Quote(Scene()) + " --out " + Quote(data) + " " +
                                  Frames(3) + " --threads 2");
      EXPECT_EQ(r.exit_code, 0) << r.err;
    }
    return data;
  }

 private:
  testing::TempDir temp_;
};

TEST_F(Faults, AReconstructionKilledAtAnyPointShowsNothingAndTheNextRunCompletes) {
  const fs::path data = Dataset(), out = dir() / "rec";
  // Kill points: as soon as its staging directory is there (frames being read), and later, in
  // the fusion, after a third of a second of CPU time.
  const std::vector<std::function<bool(pid_t)>> points = {Once([&] { return Writing(dir()); }),
                                                          AfterCpu(sysconf(_SC_CLK_TCK) / 3)};
  for (std::size_t i = 0; i < points.size(); ++i) {
    const pid_t pid = SpawnAquatof({"reconstruct", data.string(), "--pipeline", "exact", "--out",
                                    out.string(), "--threads", "1"});
    ASSERT_GT(pid, 0);
    ASSERT_TRUE(KillWhen(pid, points[i])) << "kill point " << i << ": it finished first";
    EXPECT_FALSE(fs::exists(out)) << "kill point " << i << ": a partial result, final name";
  }
  const CommandResult r =
      Run("reconstruct " + Quote(data) + " --pipeline exact --out " + Quote(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_regular_file(out / "mesh.ply"));
  EXPECT_TRUE(WorkInProgress(dir()).empty())
      << "the killed runs' staging directories are still there: " << WorkInProgress(dir())[0];
}

TEST_F(Faults, ASweepKilledMidCellLosesOnlyItsRunningCellsAndResumesToTheSameSummary) {
  // Three one-frame ideal cells. The uninterrupted run's summary is the oracle.
  WriteText(dir() / "exp.yaml",
            "format: aquatof-experiment/1\nname: faults\nscene: scene.yaml\nseed: 7\n"
            "render: {frames: 1, ideal: true}\n"
            "grid:\n  - key: objects.0.pose.translation_m\n    name: distance_m\n"
            "    values: [[0, 0, 0.45], [0, 0, 0.5], [0, 0, 0.55]]\n"
            "measure: {patch_px: 11}\n");
  const fs::path whole = dir() / "whole";
  CommandResult r = Run("sweep " + Quote(dir() / "exp.yaml") + " --jobs 1 --out " + Quote(whole));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  // Killed once the first cell is finished and the second one is writing its dataset: the
  // whole process group (the sweep and its running cell, as Ctrl-C or a scheduler kill), or the
  // runner alone (the OOM killer, `kill -9 PID`), whose cell must then die with it rather than
  // finish unseen, racing the re-run's cell for its directory.
  for (const bool group : {true, false}) {
    SCOPED_TRACE(group ? "process group killed" : "runner alone killed");
    const fs::path killed = dir() / (group ? "killed_group" : "killed_runner");
    const fs::path cells = killed / "cells";
    const pid_t pid = SpawnAquatof(
        {"sweep", (dir() / "exp.yaml").string(), "--jobs", "1", "--out", killed.string()});
    ASSERT_GT(pid, 0);
    const auto writing = [&] {
      return fs::exists(cells / "cell_0000" / "cell.json") && Writing(cells / "cell_0001");
    };
    ASSERT_TRUE(KillWhen(pid, Once(writing), group)) << "the sweep finished first";
    // The running cell's pid, from its staging directory's name (.dataset.staging-PID-N).
    const std::string staging = WorkInProgress(cells / "cell_0001").at(0);
    const pid_t cell = static_cast<pid_t>(std::stol(staging.substr(staging.find("-") + 1)));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(2);
    while (Alive(cell) && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    EXPECT_FALSE(Alive(cell)) << "the cell outlived its runner";
    EXPECT_FALSE(fs::exists(killed / "summary.csv")) << "the summary of a sweep that did not end";
    EXPECT_FALSE(fs::exists(cells / "cell_0001" / "cell.json")) << "the killed cell finished";

    r = Run("sweep " + Quote(dir() / "exp.yaml") + " --jobs 1 --out " + Quote(killed));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("2 run, 1 finished before, 0 failed"), std::string::npos) << r.out;
    EXPECT_EQ(ReadText(killed / "summary.csv"), ReadText(whole / "summary.csv"));
    EXPECT_TRUE(WorkInProgress(cells / "cell_0001").empty())
        << "the killed cell's work in progress is still there: "
        << WorkInProgress(cells / "cell_0001")[0];
  }
}

TEST_F(Faults, AFullDiskOrAReadOnlyFolderFailsRenderReconstructAndScoreCleanly) {
  if (!WhyNoMountNamespace().empty()) GTEST_SKIP() << WhyNoMountNamespace();
  const fs::path data = Dataset(), disk = dir() / "disk";
  CommandResult r =
      Run("reconstruct " + Quote(data) + " --pipeline exact --out " + Quote(dir() / "rec"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string render =
      Aquatof("render " + Quote(Scene()) + " --out " + Quote(disk / "out") + " " + Frames(2));
  const std::string reconstruct =
      Aquatof("reconstruct " + Quote(data) + " --pipeline exact --out " + Quote(disk / "out"));
  const std::string score = Aquatof("score " + Quote(dir() / "rec") + " --truth " + Quote(data) +
                                    " --out " + Quote(disk / "out"));
  // 6 MB hold the first frame (4 MB) but not the second; 200 kB not the mesh (2.4 MB) nor the
  // score's heat map. A re-run after the disk is enlarged (a tmpfs remount keeps its content)
  // completes: the failed run left nothing in its way.
  struct Case {
    const char* name;
    std::string command;
    const char* size;
  };
  for (const Case& c : {Case{"render", render, "6m"}, Case{"reconstruct", reconstruct, "200k"},
                        Case{"score", score, "200k"}}) {
    SCOPED_TRACE(c.name);
    ConfinedRun run = RunConfined(
        dir(), disk, std::string("size=") + c.size, c.command,
        "mount -o remount,size=64m " + Quote(disk) + "\n" + c.command + " >/dev/null " +
            "2>&1 && test -f " + Quote(disk / "out" / "config.json") + " -o -f " +
            Quote(disk / "out" / "score.json") + " -o -f " + Quote(disk / "out" / "dataset.json") +
            " && echo rerun-ok >" + Quote(dir() / "rerun.txt"));
    ExpectCleanFailure(run, "No space left on device");
    EXPECT_EQ(ReadText(dir() / "rerun.txt"), "rerun-ok\n") << "the re-run did not complete";
    fs::remove(dir() / "rerun.txt");

    run = RunConfined(dir(), disk, "ro", c.command);
    ExpectCleanFailure(run, "Read-only file system");
  }
}

TEST_F(Faults, ACalibrationKilledOrOnAFullOrReadOnlyDiskWritesNothing) {
  // The shipped in-air board views, noise-free: a pinhole fit of about 0.4 s of CPU time.
  const fs::path boards = dir() / "boards", calib = dir() / "calib.json";
  CommandResult r =
      Run("render " + Quote(fs::path(AQUATOF_SOURCE_DIR) / "scenes" / "board_air.yaml") +
          " --ideal --threads 2 --out " + Quote(boards));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Killed in the corner detection (a tenth of a second of CPU time).
  const pid_t pid =
      SpawnAquatof({"calibrate", boards.string(), "--model", "pinhole", "--out", calib.string()});
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(KillWhen(pid, AfterCpu(sysconf(_SC_CLK_TCK) / 10))) << "it finished first";
  EXPECT_FALSE(fs::exists(calib));
  EXPECT_TRUE(WorkInProgress(dir()).empty()) << WorkInProgress(dir())[0];
  r = Run("calibrate " + Quote(boards) + " --model pinhole --out " + Quote(calib));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  if (!WhyNoMountNamespace().empty()) GTEST_SKIP() << WhyNoMountNamespace();
  const fs::path disk = dir() / "disk";
  const std::string command = Aquatof("calibrate " + Quote(boards) + " --model pinhole --out " +
                                      Quote(disk / "calib.json"));
  ExpectCleanFailure(RunConfined(dir(), disk, "size=64k", command, "", /*full=*/true),
                     "No space left on device");
  ExpectCleanFailure(RunConfined(dir(), disk, "ro", command), "Read-only file system");
}

TEST_F(Faults, AFullDiskFailsASweepsCellsAndTheRerunOnARoomierDiskCompletes) {
  if (!WhyNoMountNamespace().empty()) GTEST_SKIP() << WhyNoMountNamespace();
  WriteText(dir() / "exp.yaml",
            "format: aquatof-experiment/1\nname: faults\nscene: scene.yaml\nseed: 7\n"
            "render: {frames: 1, ideal: true}\n"
            "grid:\n  - key: objects.0.pose.translation_m\n    name: distance_m\n"
            "    values: [[0, 0, 0.45], [0, 0, 0.5]]\n"
            "measure: {patch_px: 11}\nretries: 0\n");
  const fs::path disk = dir() / "disk";
  const std::string sweep =
      Aquatof("sweep " + Quote(dir() / "exp.yaml") + " --jobs 1 --out " + Quote(disk / "out"));
  // 2 MB: the results folder and its records fit, a cell's dataset (its 4 MB EXR) does not.
  const ConfinedRun run = RunConfined(
      dir(), disk, "size=2m", sweep,
      "mount -o remount,size=128m " + Quote(disk) + "\n" + sweep + " >" +
          Quote(dir() / "rerun.out") + " 2>&1\necho $? >" + Quote(dir() / "rerun.rc") + "\n" +
          "cp " + Quote(disk / "out" / "summary.csv") + " " + Quote(dir() / "rerun.csv"));
  EXPECT_EQ(run.result.exit_code, 1) << run.result.out << run.result.err;
  EXPECT_NE(run.result.out.find("0 run, 0 finished before, 2 failed"), std::string::npos)
      << run.result.out;
  EXPECT_NE(run.result.out.find("No space left on device"), std::string::npos)
      << "the cells' failures name the reason: " << run.result.out;
  EXPECT_EQ(run.listing.count("out/summary.csv"), 0u);
  for (const std::string& entry : run.listing)
    EXPECT_EQ(entry.find(".staging-"), std::string::npos) << "left behind: " << entry;
  EXPECT_EQ(ReadText(dir() / "rerun.rc"), "0\n") << ReadText(dir() / "rerun.out");
  EXPECT_EQ(Lines(ReadText(dir() / "rerun.csv")).size(), 3u) << "header + 2 cells";
}

}  // namespace
}  // namespace aquatof
