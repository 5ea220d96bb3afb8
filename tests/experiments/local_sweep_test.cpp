// The local sweep backend's process handling (experiments/src/backend.cpp, process.cpp) with
// stand-in cells: a shell script in the place of the aquatof binary that sleeps, then writes the
// cell's cell.json. Oracles: the contract of sweep.h (every cell runs to its end and is counted
// once, whatever else happens to the process) and POSIX process semantics (a child is reaped
// once, by whoever waits for it; a handler installed without SA_RESTART makes blocking calls
// fail with EINTR).
#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "aquatof/experiments/sweep.h"
#include "common/test_util.h"

extern char** environ;

namespace aquatof {
namespace {

namespace fs = std::filesystem;
using testing::ReadText;
using testing::WriteText;

// Called as `CELL sweep FILE --cell N --out RESULTS --threads T`: sleeps, then finishes cell N.
constexpr const char* kFakeCell =
    "#!/bin/sh\n"
    "sleep 0.3\n"
    "dir=$(printf '%s/cells/cell_%04d' \"$6\" \"$4\")\n"
    "echo '{}' > \"$dir/cell.json\"\n";

class LocalSweepTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // A valid scene: the experiment's grid is checked against it when it loads.
    WriteText(dir() / "scene.yaml",
              "format: aquatof-scene/1\nobjects:\n  - asset: builtin:pool_wall\n");
    WriteText(dir() / "e.yaml",
              "format: aquatof-experiment/1\nname: fake\nscene: scene.yaml\nretries: 0\n"
              "grid:\n  - {key: medium.scattering_per_m, values: [0, 1, 2, 3]}\n");
    WriteText(dir() / "cell.sh", kFakeCell);
    fs::permissions(dir() / "cell.sh", fs::perms::owner_exec, fs::perm_options::add);
  }
  SweepReport Sweep() {
    const Experiment e = LoadExperiment(dir() / "e.yaml", {});
    SweepOptions o;
    o.results_dir = dir() / "results";
    o.jobs = 2;
    o.threads_per_cell = 1;
    o.executable = dir() / "cell.sh";
    return RunLocalSweep(e, o, nullptr);
  }
  const fs::path& dir() const { return temp_.path(); }

 private:
  testing::TempDir temp_;
};

// True if the calling process has no child left (none running, none unreaped).
bool NoChildLeft() {
  int status = 0;
  return waitpid(-1, &status, WNOHANG) < 0 && errno == ECHILD;
}

TEST_F(LocalSweepTest, LeavesAChildItDidNotStartToItsOwner) {
  // An unrelated child of the same process has exited and waits to be reaped by its owner.
  const char* argv[] = {"/bin/true", nullptr};
  pid_t other = 0;
  ASSERT_EQ(posix_spawn(&other, argv[0], nullptr, nullptr, const_cast<char**>(argv), environ), 0);
  siginfo_t info{};
  ASSERT_EQ(waitid(P_PID, static_cast<id_t>(other), &info, WEXITED | WNOWAIT), 0);  // not reaped

  const SweepReport r = Sweep();
  EXPECT_EQ(r.done, 4u);
  EXPECT_EQ(r.failed, 0u);
  int status = 0;
  EXPECT_EQ(waitpid(other, &status, 0), other) << "the sweep reaped a child it did not start";
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_TRUE(NoChildLeft());
}

std::atomic<int> g_signals{0};
void CountSignal(int) {
  g_signals.fetch_add(1);
}

TEST_F(LocalSweepTest, SignalsWhileCellsRunLoseNoCell) {
  // A handler without SA_RESTART: a blocking wait interrupted by the signal fails with EINTR.
  struct sigaction action {
  }, previous{};
  action.sa_handler = CountSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  ASSERT_EQ(sigaction(SIGUSR1, &action, &previous), 0);
  // Signals at the sweep's thread, every 10 ms while it runs (its cells take >= 0.6 s).
  const pthread_t sweeper = pthread_self();
  std::atomic<bool> stop{false};
  std::thread sender([&] {
    while (!stop.load()) {
      pthread_kill(sweeper, SIGUSR1);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  const SweepReport r = Sweep();
  const bool children_left = !NoChildLeft();
  stop = true;
  sender.join();
  sigaction(SIGUSR1, &previous, nullptr);

  EXPECT_GT(g_signals.load(), 10);
  EXPECT_EQ(r.done, 4u);
  EXPECT_EQ(r.failed, 0u);
  EXPECT_FALSE(children_left) << "the sweep returned while cells still ran";
  for (std::size_t i = 0; i < 4; ++i) EXPECT_TRUE(CellDone(dir() / "results", i)) << i;
  while (!NoChildLeft()) waitpid(-1, nullptr, 0);  // leave no zombie to the next test
}

TEST_F(LocalSweepTest, PlotScriptsGetTheResultsPathAsItIsWithoutAShell) {
  // A results directory whose name holds a quote, spaces and a `$`: the plot script must receive
  // it byte for byte as its argument, and its log must land in figures/SCRIPT.log there.
  const fs::path source = dir() / "source";
  WriteText(source / "plots" / "probe.py",
            "import os, sys\n"
            "print('probe ran')\n"
            "open(os.path.join(sys.argv[1], 'figures', 'probe.txt'), 'w').write(sys.argv[1])\n");
  const fs::path results = dir() / "it's a $HOME results";
  WriteText(dir() / "e.yaml",
            "format: aquatof-experiment/1\nname: fake\nscene: scene.yaml\n"
            "grid:\n  - {key: medium.scattering_per_m, values: [0]}\nplots: [probe.py]\n");
  const Experiment e = LoadExperiment(dir() / "e.yaml", {});
  fs::create_directories(results);
  Collect(e, results, source);
  EXPECT_EQ(ReadText(results / "figures" / "probe.txt"), results.string());
  EXPECT_EQ(ReadText(results / "figures" / "probe.py.log"), "probe ran\n");
  const std::string readme = ReadText(results / "README.md");
  EXPECT_NE(readme.find("- probe.py\n"), std::string::npos) << readme;
  EXPECT_EQ(readme.find("probe.py (failed"), std::string::npos) << readme;
}

}  // namespace
}  // namespace aquatof
