// Child processes of the launcher: fork/exec with the output sent to a log file, in their
// own process group (so Ctrl-C reaches only the launcher, which then stops them in order)
// and with PR_SET_PDEATHSIG so they never outlive a launcher that was killed.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "cemrrl/base/result.h"

namespace cemrrl::run {

// How a child ended: exit code, or the signal that killed it.
struct ExitInfo {
  int code = 0;    // valid when !signaled
  int signal = 0;  // valid when signaled
  bool signaled = false;
  bool clean() const { return !signaled && code == 0; }
  std::string ToString() const;
};

// Move-only handle of one child process. The destructor kills (SIGKILL) and reaps a child
// that is still running, so no process leaks whatever path the launcher takes.
class ChildProcess {
 public:
  ChildProcess() = default;
  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&& other) noexcept;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess();

  // Starts argv[0] (a path) with argv, environment = ours plus `env` ("K=V"), stdout and
  // stderr appended to log_path. kInternal when fork/exec or opening the log fails (an exec
  // failure shows as exit code 127).
  static Result<ChildProcess> Spawn(const std::vector<std::string>& argv,
                                    const std::vector<std::string>& env,
                                    const std::string& log_path);

  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0; }
  // Non-blocking reap: the exit info once the child ended (then running() is false).
  std::optional<ExitInfo> Poll();
  // Sends sig to the child's process group (no-op when it is not running).
  void Signal(int sig) const;
  // Waits up to `timeout` for the child to end; then SIGKILLs and reaps it.
  ExitInfo StopWithin(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
};

// The last `max_lines` lines of a text file ("" if unreadable), for error reports.
std::string TailOfFile(const std::string& path, int max_lines);

}  // namespace cemrrl::run
