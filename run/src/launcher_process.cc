#include "cemrrl/run/launcher_process.h"

#include "cemrrl/base/check.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <fstream>
#include <thread>

extern char** environ;

namespace cemrrl::run {
namespace {

ExitInfo FromWaitStatus(int status) {
  ExitInfo info;
  if (WIFSIGNALED(status)) {
    info.signaled = true;
    info.signal = WTERMSIG(status);
  } else {
    info.code = WEXITSTATUS(status);
  }
  return info;
}

// Everything the child needs, built before fork: after fork only async-signal-safe calls.
struct ExecImage {
  std::vector<std::string> argv_s, env_s;
  std::vector<char*> argv, env;
};

ExecImage BuildImage(const std::vector<std::string>& argv, const std::vector<std::string>& env) {
  ExecImage img;
  img.argv_s = argv;
  for (char** e = environ; e && *e; ++e) {
    const std::string kv = *e;
    const std::string key = kv.substr(0, kv.find('='));
    bool replaced = false;
    for (const std::string& ours : env) replaced |= ours.substr(0, ours.find('=')) == key;
    if (!replaced) img.env_s.push_back(kv);
  }
  img.env_s.insert(img.env_s.end(), env.begin(), env.end());
  for (std::string& s : img.argv_s) img.argv.push_back(s.data());
  for (std::string& s : img.env_s) img.env.push_back(s.data());
  img.argv.push_back(nullptr);
  img.env.push_back(nullptr);
  return img;
}

}  // namespace

std::string ExitInfo::ToString() const {
  if (signaled) return std::string("killed by signal ") + strsignal(signal);
  return "exit code " + std::to_string(code);
}

ChildProcess::ChildProcess(ChildProcess&& other) noexcept : pid_(other.pid_) { other.pid_ = -1; }

ChildProcess& ChildProcess::operator=(ChildProcess&& other) noexcept {
  if (this != &other) {
    if (running()) StopWithin(std::chrono::milliseconds(0));
    pid_ = other.pid_;
    other.pid_ = -1;
  }
  return *this;
}

ChildProcess::~ChildProcess() {
  if (running()) StopWithin(std::chrono::milliseconds(0));
}

Result<ChildProcess> ChildProcess::Spawn(const std::vector<std::string>& argv,
                                         const std::vector<std::string>& env,
                                         const std::string& log_path) {
  CEMRRL_CHECK(!argv.empty());
  const int log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (log_fd < 0) return Internal("cannot open child log '" + log_path + "': " + strerror(errno));
  ExecImage img = BuildImage(argv, env);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(log_fd);
    return Internal(std::string("fork failed: ") + strerror(errno));
  }
  if (pid == 0) {
    // Child: own process group; die with the launcher; output to the log.
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(126);  // the launcher died before prctl
    ::dup2(log_fd, STDOUT_FILENO);
    ::dup2(log_fd, STDERR_FILENO);
    const int null_fd = ::open("/dev/null", O_RDONLY);
    if (null_fd >= 0) ::dup2(null_fd, STDIN_FILENO);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    ::execve(img.argv[0], img.argv.data(), img.env.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also in the parent: no race with Signal() right after Spawn
  ::close(log_fd);
  ChildProcess child;
  child.pid_ = pid;
  return child;
}

std::optional<ExitInfo> ChildProcess::Poll() {
  if (!running()) return std::nullopt;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, WNOHANG);
  if (r == 0) return std::nullopt;
  pid_ = -1;
  if (r < 0) return ExitInfo{.code = 1};  // already reaped elsewhere: treat as a failure
  return FromWaitStatus(status);
}

void ChildProcess::Signal(int sig) const {
  if (!running()) return;
  if (::kill(-pid_, sig) != 0) ::kill(pid_, sig);
}

ExitInfo ChildProcess::StopWithin(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (running()) {
    if (std::optional<ExitInfo> info = Poll()) return *info;
    if (std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!running()) return ExitInfo{.code = 1};
  Signal(SIGKILL);
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, 0);
  pid_ = -1;
  return r == -1 ? ExitInfo{.code = 1} : FromWaitStatus(status);
}

std::string TailOfFile(const std::string& path, int max_lines) {
  std::ifstream in(path);
  std::deque<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    lines.push_back(line);
    if (static_cast<int>(lines.size()) > max_lines) lines.pop_front();
  }
  std::string out;
  for (const std::string& l : lines) out += "  | " + l + "\n";
  return out;
}

}  // namespace cemrrl::run
