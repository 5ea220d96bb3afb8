#pragma once
// Child processes of the sweep backends (backend.cpp: cells and plot scripts; slurm.cpp: sbatch,
// squeue, sacct). They are started without a shell (posix_spawnp: every argument reaches the
// child as it is, whatever quotes, spaces or `$` it holds) and waited for one by one (a backend
// never reaps a child it did not start, and a signal delivered while it waits loses nothing).
#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace aquatof::runner {

// How a child ended.
struct ExitStatus {
  bool known = true;    // false: someone else reaped it, its status is lost
  bool exited = false;  // it exited (else a signal ended it)
  int code = -1;        // its exit code when it exited
  bool Success() const { return known && exited && code == 0; }
};

// Starts `args` (args[0] looked up on PATH unless it holds a '/') with stdout and stderr in `log`
// (created or truncated). Throws RuntimeError if it cannot be started.
pid_t SpawnLogged(const std::vector<std::string>& args, const std::filesystem::path& log);

// The local runner's cells: started as SpawnLogged does, each told the runner's pid (in the
// environment variable kRunnerPidVariable) so that FollowTheRunner can tie it to the runner.
inline constexpr const char* kRunnerPidVariable = "AQUATOF_SWEEP_RUNNER_PID";
pid_t SpawnCell(const std::vector<std::string>& args, const std::filesystem::path& log);

// In a cell that SpawnCell started: the kernel kills it (SIGKILL) when the runner dies, and it
// exits now (code 1) if the runner is already gone. A runner killed without its process group
// then leaves no cell writing behind it, racing the re-run's cell for the same directory (the
// killed cell's staging directories, their owner gone, are removed by the next run). Elsewhere
// (a Slurm task, a user's `sweep --cell`) it does nothing.
void FollowTheRunner();

// The status of child `pid` if it has ended (reaping it), nothing while it runs.
std::optional<ExitStatus> PollChild(pid_t pid);

// Waits until one of `children` ends and reaps it: its index in `children` and its status.
// Checks every child a few hundred times a second instead of blocking in waitpid(-1), which
// would reap children that are not ours; `children` must not be empty.
std::pair<std::size_t, ExitStatus> WaitForAnyChild(const std::vector<pid_t>& children);

// Runs `args` to its end with its output in `log`; its status (exited = false, code -1 when it
// could not be started).
ExitStatus RunLogged(const std::vector<std::string>& args, const std::filesystem::path& log);

struct Output {
  int exit_code = -1;  // -1: did not exit normally (or could not be started)
  std::string text;    // stdout and stderr
};

// Runs `args` to its end and returns its exit code and output.
Output Capture(const std::vector<std::string>& args);

}  // namespace aquatof::runner
