#include "process.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "aquatof/core/error.h"

extern char** environ;

namespace aquatof::runner {
namespace {

// argv for posix_spawnp: pointers into `args`, which must outlive the call.
std::vector<char*> Argv(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  return argv;
}

ExitStatus FromWaitStatus(int status) {
  ExitStatus s;
  s.exited = WIFEXITED(status);
  s.code = s.exited ? WEXITSTATUS(status) : -1;
  return s;
}

// Blocks until child `pid` ends (retrying when a signal interrupts the wait).
ExitStatus WaitForChild(pid_t pid) {
  int status = 0;
  for (;;) {
    if (waitpid(pid, &status, 0) == pid) return FromWaitStatus(status);
    if (errno != EINTR) return ExitStatus{false, false, -1};
  }
}

}  // namespace

namespace {

pid_t Spawn(const std::vector<std::string>& args, const std::filesystem::path& log,
            char* const* environment) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<char*> argv = Argv(args);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0].c_str(), &fa, nullptr, argv.data(), environment);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw RuntimeError("cannot start " + args[0] + ": " + std::strerror(rc));
  return pid;
}

}  // namespace

pid_t SpawnLogged(const std::vector<std::string>& args, const std::filesystem::path& log) {
  return Spawn(args, log, environ);
}

pid_t SpawnCell(const std::vector<std::string>& args, const std::filesystem::path& log) {
  const std::string prefix = std::string(kRunnerPidVariable) + "=";
  std::vector<std::string> variables = {prefix + std::to_string(::getpid())};
  for (char** v = environ; *v; ++v)
    if (std::strncmp(*v, prefix.c_str(), prefix.size()) != 0) variables.emplace_back(*v);
  std::vector<char*> environment = Argv(variables);
  return Spawn(args, log, environment.data());
}

void FollowTheRunner() {
  const char* runner = std::getenv(kRunnerPidVariable);
  if (!runner) return;
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  // The runner may have died before the request was made: then our parent is someone else.
  if (std::to_string(::getppid()) != runner) std::_Exit(1);
}

std::optional<ExitStatus> PollChild(pid_t pid) {
  int status = 0;
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return FromWaitStatus(status);
    if (r == 0) return std::nullopt;
    if (errno == EINTR) continue;
    // ECHILD: not (or no longer) our child to wait for: it has ended, its status went elsewhere.
    return ExitStatus{false, false, -1};
  }
}

std::pair<std::size_t, ExitStatus> WaitForAnyChild(const std::vector<pid_t>& children) {
  for (;;) {
    for (std::size_t i = 0; i < children.size(); ++i)
      if (const std::optional<ExitStatus> s = PollChild(children[i])) return {i, *s};
    // A cell runs for seconds to minutes: 5 ms between checks costs nothing measurable.
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

ExitStatus RunLogged(const std::vector<std::string>& args, const std::filesystem::path& log) {
  pid_t pid = 0;
  try {
    pid = SpawnLogged(args, log);
  } catch (const RuntimeError&) {
    return ExitStatus{true, false, -1};
  }
  return WaitForChild(pid);
}

Output Capture(const std::vector<std::string>& args) {
  std::array<int, 2> pipe_fds{};
  if (pipe(pipe_fds.data()) != 0)
    throw RuntimeError(std::string("cannot create a pipe: ") + std::strerror(errno));
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addclose(&fa, pipe_fds[0]);
  posix_spawn_file_actions_adddup2(&fa, pipe_fds[1], 1);
  posix_spawn_file_actions_adddup2(&fa, pipe_fds[1], 2);
  posix_spawn_file_actions_addclose(&fa, pipe_fds[1]);
  std::vector<char*> argv = Argv(args);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0].c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(pipe_fds[1]);
  Output out;
  if (rc != 0) {
    close(pipe_fds[0]);
    out.text = "cannot start " + args[0] + ": " + std::strerror(rc);
    return out;
  }
  std::array<char, 4096> buf{};
  for (;;) {
    const ssize_t n = read(pipe_fds[0], buf.data(), buf.size());
    if (n > 0) {
      out.text.append(buf.data(), static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  close(pipe_fds[0]);
  const ExitStatus s = WaitForChild(pid);
  out.exit_code = s.exited ? s.code : -1;
  return out;
}

}  // namespace aquatof::runner
