// Harness of the distributed integration tests (tests/deploy/distributed_*_test.cc): real
// `cemrrl` processes with RAII cleanup (a test that fails still kills what it started), the
// launcher's output files as maps, and a pair of network namespaces joined by a veth pair
// (removed on destruction and, by name, before creation: leftovers of a crashed run).
#pragma once

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace cemrrl::testing {

namespace fs = std::filesystem;

inline std::string SourcePath(const std::string& rel) { return std::string(CEMRRL_SOURCE_DIR) + "/" + rel; }

// A DDS domain id for this test process: tests run in parallel under ctest, each with its
// own domain (and run ids) so they cannot disturb each other.
inline int TestDomain(int salt) { return 100 + static_cast<int>((::getpid() * 7 + salt) % 120); }

inline std::string UniqueRunId(const std::string& name) {
  return "test-" + name + "-" + std::to_string(::getpid());
}

inline fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("cemrrl_dist_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// One child process (its own process group). The destructor SIGKILLs the group and reaps.
class TestProcess {
 public:
  TestProcess(const std::vector<std::string>& argv, const fs::path& log,
              const std::vector<std::string>& env = {}) {
    std::vector<std::string> args = argv;
    std::vector<char*> cargv;
    for (std::string& a : args) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    std::vector<std::string> envs = env;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      for (std::string& kv : envs) ::putenv(kv.data());
      std::FILE* f = std::fopen(log.c_str(), "w");
      if (f) {
        ::dup2(fileno(f), STDOUT_FILENO);
        ::dup2(fileno(f), STDERR_FILENO);
      }
      ::execv(cargv[0], cargv.data());
      ::_exit(127);
    }
    if (pid_ > 0) ::setpgid(pid_, pid_);
  }
  TestProcess(const TestProcess&) = delete;
  TestProcess& operator=(const TestProcess&) = delete;
  ~TestProcess() {
    if (pid_ > 0 && exit_code_ == kRunning) {
      ::kill(-pid_, SIGKILL);
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
  }

  pid_t pid() const { return pid_; }
  void Signal(int sig) const { ::kill(pid_, sig); }
  // Exit code (128 + signal if killed), or kRunning if still running after `timeout`.
  int Wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (exit_code_ == kRunning) {
      int st = 0;
      const pid_t r = ::waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        exit_code_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      } else if (std::chrono::steady_clock::now() > deadline) {
        break;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    return exit_code_;
  }
  static constexpr int kRunning = -1000;

 private:
  pid_t pid_ = -1;
  int exit_code_ = kRunning;
};

inline std::string ReadText(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// For a failing run's message: the launcher's output, then the run folder's summary and
// the last lines of every process log, so that a rare CI failure says where it lost what.
inline std::string RunReport(const fs::path& launcher_log, const fs::path& run_dir,
                             size_t tail_lines = 12) {
  std::string out = ReadText(launcher_log) + "\n--- " + (run_dir / "summary.txt").string() +
                    "\n" + ReadText(run_dir / "summary.txt");
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(run_dir / "logs", ec)) {
    std::vector<std::string> lines;
    std::istringstream in(ReadText(entry.path()));
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    out += "--- " + entry.path().filename().string() + " (last lines)\n";
    for (size_t i = lines.size() > tail_lines ? lines.size() - tail_lines : 0; i < lines.size(); ++i) {
      out += lines[i] + "\n";
    }
  }
  return out;
}

// "key=value" lines (summary.txt).
inline std::map<std::string, std::string> ReadKeyValues(const fs::path& p) {
  std::map<std::string, std::string> kv;
  std::istringstream in(ReadText(p));
  for (std::string line; std::getline(in, line);) {
    const size_t eq = line.find('=');
    if (eq != std::string::npos) kv[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return kv;
}

inline long long Int(const std::map<std::string, std::string>& kv, const std::string& key) {
  const auto it = kv.find(key);
  return it == kv.end() ? -1 : std::atoll(it->second.c_str());
}

// Sum of `field` over every "status.<process_id>.<pid>.<field>" entry whose process_id is `who`.
inline long long SumStatus(const std::map<std::string, std::string>& kv, const std::string& who,
                           const std::string& field) {
  long long sum = 0;
  const std::string prefix = "status." + who + ".";
  for (const auto& [k, v] : kv) {
    if (k.rfind(prefix, 0) != 0) continue;
    const std::string rest = k.substr(prefix.size());
    const size_t dot = rest.find('.');
    if (dot != std::string::npos && rest.substr(dot + 1) == field) sum += std::atoll(v.c_str());
  }
  return sum;
}

// A CSV file as rows of column -> value.
inline std::vector<std::map<std::string, std::string>> ReadCsv(const fs::path& p) {
  std::vector<std::map<std::string, std::string>> rows;
  std::istringstream in(ReadText(p));
  auto split = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
    return out;
  };
  std::string line;
  if (!std::getline(in, line)) return rows;
  const std::vector<std::string> header = split(line);
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line);
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(std::move(row));
  }
  return rows;
}

// Polls `pred` every 50 ms until it holds or `timeout` passes.
template <typename Pred>
bool WaitUntil(Pred pred, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return pred();
}

inline int Shell(const std::string& cmd) {
  const int st = std::system(("{ " + cmd + "; } >/dev/null 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// A namespace name of this test process alone (`name`-<pid>): namespaces are host-wide, so
// two test runs on one host must not share one.
inline std::string UniqueNetns(const std::string& name) {
  return name + "-" + std::to_string(::getpid());
}

// Two namespaces `a` and `b` (made unique with UniqueNetns) joined by a veth pair with 10.231.<subnet>.1/30 in a and .2/30
// in b (created directly inside the namespaces: nothing is added to the host's stack), lo up
// in both. Every process in them is killed and both are deleted on destruction.
class NetnsPair {
 public:
  NetnsPair(const std::string& a, const std::string& b, int subnet)
      : a_(UniqueNetns(a)), b_(UniqueNetns(b)) {
    Remove();  // leftovers of an earlier crashed run with the same names
    const std::string net = "10.231." + std::to_string(subnet) + ".";
    addr_a_ = net + "1";
    addr_b_ = net + "2";
    const std::string va = "cv" + std::to_string(subnet) + "a", vb = "cv" + std::to_string(subnet) + "b";
    ok_ = Shell("ip netns add " + a_) == 0 && Shell("ip netns add " + b_) == 0 &&
          Shell("ip link add " + va + " netns " + a_ + " type veth peer name " + vb + " netns " +
                b_) == 0 &&
          In(a_, "ip addr add " + addr_a_ + "/30 dev " + va) == 0 &&
          In(b_, "ip addr add " + addr_b_ + "/30 dev " + vb) == 0 &&
          In(a_, "ip link set " + va + " up") == 0 && In(b_, "ip link set " + vb + " up") == 0 &&
          In(a_, "ip link set lo up") == 0 && In(b_, "ip link set lo up") == 0;
  }
  NetnsPair(const NetnsPair&) = delete;
  NetnsPair& operator=(const NetnsPair&) = delete;
  ~NetnsPair() { Remove(); }

  bool ok() const { return ok_; }
  const std::string& a() const { return a_; }
  const std::string& b() const { return b_; }
  const std::string& addr_a() const { return addr_a_; }
  const std::string& addr_b() const { return addr_b_; }
  static int In(const std::string& ns, const std::string& cmd) {
    return Shell("ip netns exec " + ns + " " + cmd);
  }
  bool Exists(const std::string& ns) const { return Shell("ip netns pids " + ns) == 0; }

 private:
  void Remove() {
    for (const std::string& ns : {a_, b_}) {
      Shell("ip netns pids " + ns + " | xargs -r kill -9");
      Shell("ip netns del " + ns);
    }
  }
  std::string a_, b_, addr_a_, addr_b_;
  bool ok_ = false;
};

// Hosts on one switch (namespace names made unique with UniqueNetns): namespace `switch_ns`
// holds a bridge, and each host namespace joins it
// with a veth pair, address 10.231.<subnet>.<k + 1>/24 for host k (created inside the
// namespaces: nothing is added to the host's stack), lo up. Every process in them is killed
// and all are deleted on destruction.
class NetnsLan {
 public:
  NetnsLan(const std::string& switch_ns, const std::vector<std::string>& hosts, int subnet)
      : switch_(UniqueNetns(switch_ns)) {
    for (const std::string& h : hosts) hosts_.push_back(UniqueNetns(h));
    Remove();
    ok_ = Shell("ip netns add " + switch_) == 0 &&
          NetnsPair::In(switch_, "ip link add br0 type bridge") == 0 &&
          NetnsPair::In(switch_, "ip link set br0 up") == 0;
    for (size_t k = 0; k < hosts_.size() && ok_; ++k) {
      const std::string h = hosts_[k];
      const std::string addr = "10.231." + std::to_string(subnet) + "." + std::to_string(k + 1);
      const std::string vh = "cl" + std::to_string(subnet) + "h" + std::to_string(k);
      const std::string vs = "cl" + std::to_string(subnet) + "s" + std::to_string(k);
      ok_ = Shell("ip netns add " + h) == 0 &&
            Shell("ip link add " + vh + " netns " + h + " type veth peer name " + vs + " netns " +
                  switch_) == 0 &&
            NetnsPair::In(switch_, "ip link set " + vs + " master br0") == 0 &&
            NetnsPair::In(switch_, "ip link set " + vs + " up") == 0 &&
            NetnsPair::In(h, "ip addr add " + addr + "/24 dev " + vh) == 0 &&
            NetnsPair::In(h, "ip link set " + vh + " up") == 0 &&
            NetnsPair::In(h, "ip link set lo up") == 0;
      addrs_.push_back(addr);
    }
  }
  NetnsLan(const NetnsLan&) = delete;
  NetnsLan& operator=(const NetnsLan&) = delete;
  ~NetnsLan() { Remove(); }

  bool ok() const { return ok_; }
  const std::string& host(size_t k) const { return hosts_.at(k); }
  const std::string& addr(size_t k) const { return addrs_.at(k); }

 private:
  void Remove() {
    std::vector<std::string> all = hosts_;
    all.push_back(switch_);
    for (const std::string& ns : all) {
      Shell("ip netns pids " + ns + " | xargs -r kill -9");
      Shell("ip netns del " + ns);
    }
  }
  std::string switch_;
  std::vector<std::string> hosts_, addrs_;
  bool ok_ = false;
};

}  // namespace cemrrl::testing
