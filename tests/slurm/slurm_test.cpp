// `aquatof sweep --backend slurm` against a real single-node Slurm cluster that
// tests/slurm/start_cluster.sh starts from Debian's slurm-wlm and munge (configuration, keys,
// state and logs under the build directory, this host only) and stop_cluster.sh stops again.
// Oracles: the local backend's bytes (summary.csv of experiments/smoke.yaml from
// `--backend local`, byte for byte: same cells, same seeds, so the same numbers), the backend's
// own record of what it submitted (RESULTS/slurm/jobs.json: job id, cells, attempt) and the
// contracts of experiments/README.md (a failing cell is retried `retries` times, then reported
// with the last line of its log; a re-submission runs only missing or failed cells; no sbatch on
// PATH is bad input: exit 2, one line, nothing written).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/test_util.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::Lines;
using testing::ReadText;
using testing::WriteText;
constexpr auto Quote = testing::ShellQuote;

const fs::path kSmoke = fs::path(AQUATOF_SOURCE_DIR) / "experiments" / "smoke.yaml";

// `aquatof sweep`; through Slurm it asks squeue every 0.25 s instead of the default 2 s (the
// tests wait for the cluster, not for the interval).
CommandResult Sweep(const fs::path& experiment, const std::string& args, const fs::path& logs) {
  const bool slurm = args.find("--backend slurm") != std::string::npos;
  return testing::RunCommand(std::string("'") + AQUATOF_BINARY + "' sweep " + Quote(experiment) +
                                 " " + args + (slurm ? " --poll-seconds 0.25" : ""),
                             logs);
}

nlohmann::json Jobs(const fs::path& results) {
  return nlohmann::json::parse(ReadText(results / "slurm" / "jobs.json"));
}

// A single-node cluster for the lifetime of the object, under the build directory (one per test
// process). Its daemons listen on fixed ports: ctest runs these tests one at a time (their
// RESOURCE_LOCK, tests/CMakeLists.txt), and for runs outside ctest each cluster also holds an
// exclusive lock on slurm_test/cluster.lock while it exists.
class Cluster {
 public:
  Cluster()
      : dir_(fs::path(AQUATOF_BINARY).parent_path() / "slurm_test" /
             ("cluster_" + std::to_string(getpid()))),
        logs_(dir_.string() + "_logs") {
    fs::create_directories(dir_.parent_path());
    lock_ =
        ::open((dir_.parent_path() / "cluster.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (lock_ >= 0) {
      while (::flock(lock_, LOCK_EX) != 0 && errno == EINTR) {
      }
    }
    const CommandResult r = testing::RunCommand(
        Quote(fs::path(AQUATOF_SOURCE_DIR) / "tests" / "slurm" / "start_cluster.sh") + " " +
            Quote(dir_),
        logs_);
    started_ = r.exit_code == 0;
    if (!started_) {
      reason_ = r.exit_code == 77 ? "Slurm is not installed (make deps installs slurm-wlm, munge): "
                                  : "the single-node Slurm cluster did not start: ";
      reason_ += r.err;
      return;
    }
    conf_ = dir_ / "slurm.conf";
    setenv("SLURM_CONF", conf_.c_str(), 1);
  }
  ~Cluster() {
    testing::RunCommand(
        Quote(fs::path(AQUATOF_SOURCE_DIR) / "tests" / "slurm" / "stop_cluster.sh") + " " +
            Quote(dir_) + " --remove",
        logs_);
    std::error_code ignored;
    fs::remove_all(logs_, ignored);
    unsetenv("SLURM_CONF");
    if (lock_ >= 0) ::close(lock_);  // releases the lock
  }
  Cluster(const Cluster&) = delete;
  Cluster& operator=(const Cluster&) = delete;

  bool started() const { return started_; }
  const std::string& reason() const { return reason_; }

 private:
  fs::path dir_, logs_, conf_;
  int lock_ = -1;
  bool started_ = false;
  std::string reason_;
};

// testing::kWallScene with one ideal frame per cell: cells that take a fraction of a second, for
// the failure and re-submission paths.
constexpr const char* kTinyScene = testing::kWallScene;

std::string TinyExperiment(const std::string& assets, int retries) {
  std::string text = "format: aquatof-experiment/1\nname: tiny\nscene: scene.yaml\nseed: 5\n";
  // Appended rather than "literal" + std::string: GCC 12's -Warray-bounds false positive there.
  text += "retries: " + std::to_string(retries);
  return text +
         "\nrender: {frames: 1, ideal: true}\n"
         "grid:\n  - key: objects.0.asset\n    name: object\n    values: " +
         assets +
         "\n"
         "measure: {patch_px: 11}\n"
         "slurm: {time: \"00:02:00\", cpus_per_task: 1, mem: \"500M\"}\n";
}

TEST(SlurmBackend, NoSbatchOnPathIsBadInput) {
  testing::TempDir temp;
  const fs::path results = temp.path() / "results";
  // PATH without any Slurm command (an empty directory): the binary itself is named absolutely.
  fs::create_directories(temp.path() / "empty_bin");
  const CommandResult r = testing::RunCommand("PATH=" + Quote(temp.path() / "empty_bin") + " '" +
                                                  AQUATOF_BINARY + "' sweep " + Quote(kSmoke) +
                                                  " --backend slurm --out " + Quote(results),
                                              temp.path() / "logs");
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("sbatch not found on PATH"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(results)) << "nothing is written on bad input";
}

TEST(SlurmBackend, SmokeSweepMatchesLocalRetriesAndResubmitsOnlyMissingCells) {
  Cluster cluster;
  if (!cluster.started()) GTEST_SKIP() << cluster.reason();
  testing::TempDir temp;
  const fs::path logs = temp.path() / "logs";

  // The smoke sweep on this machine and through Slurm: the same bytes.
  const fs::path local = temp.path() / "local", slurm = temp.path() / "slurm";
  CommandResult r = Sweep(kSmoke, "--jobs 2 --out " + Quote(local), logs);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  r = Sweep(kSmoke, "--backend slurm --out " + Quote(slurm), logs);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("8 run, 0 finished before, 0 failed"), std::string::npos) << r.out;
  const std::string summary = ReadText(local / "summary.csv");
  ASSERT_EQ(Lines(summary).size(), 9u) << summary;  // header + 8 cells x 1 pipeline
  EXPECT_EQ(ReadText(slurm / "summary.csv"), summary);
  nlohmann::json jobs = Jobs(slurm);
  ASSERT_EQ(jobs.size(), 1u) << jobs.dump();
  EXPECT_EQ(jobs[0].at("cells"), nlohmann::json({0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_NE(ReadText(slurm / jobs[0].at("script").get<std::string>()).find("'--array=0-7'"),
            std::string::npos);
  for (int c = 0; c < 8; ++c)
    EXPECT_TRUE(fs::exists(slurm / "cells" / ("cell_000" + std::to_string(c)) / "log.txt")) << c;

  // A re-submission runs only the missing cells (one array over those two), same bytes again.
  for (const char* cell : {"cell_0002", "cell_0005"})
    fs::remove(slurm / "cells" / cell / "cell.json");
  r = Sweep(kSmoke, "--backend slurm --out " + Quote(slurm), logs);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("2 run, 6 finished before, 0 failed"), std::string::npos) << r.out;
  jobs = Jobs(slurm);
  ASSERT_EQ(jobs.size(), 2u) << jobs.dump();
  EXPECT_EQ(jobs[1].at("cells"), nlohmann::json({2, 5}));
  EXPECT_EQ(ReadText(slurm / "summary.csv"), summary);

  // A failing cell (an asset that does not exist: the cell command exits 2) is submitted again
  // `retries` times, alone, then reported with its log's last line; the other cell is collected.
  WriteText(temp.path() / "scene.yaml", kTinyScene);
  const fs::path failing = temp.path() / "failing.yaml", failed = temp.path() / "failed";
  WriteText(failing, TinyExperiment("[builtin:pool_wall, builtin:no_such_asset]", 1));
  r = Sweep(failing, "--backend slurm --out " + Quote(failed), logs);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("1 run, 0 finished before, 1 failed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("failed: cell_0001: exit 2 after 2 attempt(s)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no_such_asset"), std::string::npos) << "the log's last line: " << r.out;
  jobs = Jobs(failed);
  ASSERT_EQ(jobs.size(), 2u) << jobs.dump();
  EXPECT_EQ(jobs[0].at("cells"), nlohmann::json({0, 1}));
  EXPECT_EQ(jobs[1].at("cells"), nlohmann::json({1}));
  EXPECT_EQ(jobs[1].at("attempt"), 2);
  EXPECT_EQ(nlohmann::json::parse(ReadText(failed / "failures.json")).size(), 1u);
  EXPECT_EQ(Lines(ReadText(failed / "summary.csv")).size(), 2u);  // header, cell 0

  // --no-wait submits and returns; a second submission while those cells are still queued (held
  // here, so they certainly are) submits nothing new and waits for them; --collect merges.
  const fs::path tiny = temp.path() / "tiny.yaml", queued = temp.path() / "queued";
  WriteText(tiny, TinyExperiment("[builtin:pool_wall, builtin:pool_wall]", 0));
  r = Sweep(tiny, "--backend slurm --no-wait --sbatch-arg=--hold --out " + Quote(queued), logs);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("submitted to Slurm"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(queued / "summary.csv"));
  r = Sweep(tiny, "--backend slurm --no-wait --out " + Quote(queued), logs);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("still queued or running in an earlier submission"), std::string::npos)
      << r.err;
  ASSERT_EQ(Jobs(queued).size(), 1u) << "nothing submitted twice";
  const std::string job = Jobs(queued)[0].at("job_id").get<std::string>();
  ASSERT_EQ(testing::RunCommand("scontrol release " + job, logs).exit_code, 0);
  r = Sweep(tiny, "--backend slurm --out " + Quote(queued), logs);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("2 run, 0 finished before, 0 failed"), std::string::npos) << r.out;
  EXPECT_EQ(Jobs(queued).size(), 1u);
  r = Sweep(tiny, "--collect --out " + Quote(queued), logs);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(Lines(ReadText(queued / "summary.csv")).size(), 3u);
}

TEST(SlurmBackend, ATaskKilledMidCellIsSubmittedAgainAloneAndTheSummaryIsTheLocalOne) {
  // A node failing under a cell, as SIGKILL to its task (scancel -s KILL) while it writes its
  // dataset. Oracles: the local backend's summary.csv, jobs.json (what was submitted), and fs.h's
  // rule for the killed task's staging directory (its owner provably gone: removed by the run
  // that re-does the cell).
  Cluster cluster;
  if (!cluster.started()) GTEST_SKIP() << cluster.reason();
  testing::TempDir temp;
  const fs::path logs = temp.path() / "logs", tiny = temp.path() / "tiny.yaml";
  WriteText(temp.path() / "scene.yaml", kTinyScene);
  WriteText(tiny, TinyExperiment("[builtin:pool_wall, builtin:pool_wall]", 0));
  const fs::path local = temp.path() / "local", slurm = temp.path() / "slurm";
  CommandResult r = Sweep(tiny, "--out " + Quote(local), logs);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  r = Sweep(tiny, "--backend slurm --no-wait --out " + Quote(slurm), logs);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::string job = Jobs(slurm)[0].at("job_id").get<std::string>();

  // Killed once cell 1 has a staging directory with its owner record (the deadline only guards
  // against a hang).
  const fs::path cell = slurm / "cells" / "cell_0001";
  const auto writing = [&] {
    if (!fs::exists(cell)) return false;
    for (const auto& entry : fs::directory_iterator(cell))
      if (entry.path().filename().string().find(".staging-") != std::string::npos &&
          fs::exists(entry.path() / ".aquatof-staging-owner"))
        return true;
    return false;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(2);
  while (!writing() && !fs::exists(cell / "cell.json") &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_TRUE(writing()) << "cell 1 finished (or never started) before the kill";
  ASSERT_EQ(testing::RunCommand("scancel -s KILL " + job + "_1", logs).exit_code, 0);
  // The rest of the job ends (cell 0), then the sweep is run again.
  while (testing::RunCommand("squeue -h -j " + job, logs).out.find(job) != std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(fs::exists(cell / "cell.json")) << "the killed cell finished";

  r = Sweep(tiny, "--backend slurm --out " + Quote(slurm), logs);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("1 run, 1 finished before, 0 failed"), std::string::npos) << r.out;
  const nlohmann::json jobs = Jobs(slurm);
  ASSERT_EQ(jobs.size(), 2u) << jobs.dump();
  EXPECT_EQ(jobs[1].at("cells"), nlohmann::json({1}));
  EXPECT_EQ(ReadText(slurm / "summary.csv"), ReadText(local / "summary.csv"));
  EXPECT_FALSE(writing()) << "the killed task's staging directory is still there";
}

}  // namespace
}  // namespace aquatof
