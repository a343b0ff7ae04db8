// A real child process for multi-process tests: started with fork/exec, output to a log
// file, and always cleaned up — SIGTERM then SIGKILL in the destructor, and the kernel
// kills it (PR_SET_PDEATHSIG) if the test process itself dies.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace cemrrl::testing {

class ChildProcess {
 public:
  // Starts argv (argv[0] a path) with stdout and stderr appended to log_path.
  ChildProcess(const std::vector<std::string>& argv, const std::string& log_path) {
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
      }
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    if (fd >= 0) ::close(fd);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() { Kill(); }

  pid_t pid() const { return pid_; }

  // The exit code once it exited within `timeout` (128 + signal if killed), else nullopt.
  std::optional<int> Wait(std::chrono::milliseconds timeout) {
    if (exit_code_) return exit_code_;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    do {
      int status = 0;
      if (pid_ > 0 && ::waitpid(pid_, &status, WNOHANG) == pid_) {
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return exit_code_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    } while (std::chrono::steady_clock::now() < deadline);
    return std::nullopt;
  }

  bool running() { return !Wait(std::chrono::milliseconds(0)).has_value(); }
  void Signal(int sig) {
    if (pid_ > 0 && !exit_code_) ::kill(pid_, sig);
  }

  // SIGTERM, up to 3 s to exit cleanly, then SIGKILL; always reaps.
  void Kill() {
    if (pid_ <= 0 || exit_code_) return;
    Signal(SIGTERM);
    if (Wait(std::chrono::milliseconds(3000))) return;
    ::kill(pid_, SIGKILL);
    Wait(std::chrono::milliseconds(3000));
  }

 private:
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
};

}  // namespace cemrrl::testing
