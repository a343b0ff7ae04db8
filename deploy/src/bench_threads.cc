#include "bench_threads.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>
#include <vector>

namespace cemrrl::deploy {
namespace {

namespace fs = std::filesystem;

// Fields of a /proc stat line after the "(comm)": state is field 3, ppid 4, utime 14,
// stime 15 (proc(5)). comm may contain spaces, hence the last ')'.
bool ParseStat(const std::string& text, std::string* comm, int* ppid, long* ticks) {
  const size_t open = text.find('('), close = text.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open) return false;
  *comm = text.substr(open + 1, close - open - 1);
  std::istringstream rest(text.substr(close + 2));
  std::vector<std::string> f;
  for (std::string w; rest >> w && f.size() < 13;) f.push_back(w);
  if (f.size() < 13) return false;
  *ppid = std::stoi(f[1]);             // field 4
  *ticks = std::stol(f[11]) + std::stol(f[12]);  // fields 14 and 15
  return true;
}

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// "learner", "actor-<id>", "inproc" or argv[1] of a child's command line.
std::string LabelOf(int pid) {
  const std::string cmd = ReadAll("/proc/" + std::to_string(pid) + "/cmdline");
  std::vector<std::string> argv;
  for (size_t i = 0; i < cmd.size();) {
    const size_t end = cmd.find('\0', i);
    argv.push_back(cmd.substr(i, end == std::string::npos ? std::string::npos : end - i));
    if (end == std::string::npos) break;
    i = end + 1;
  }
  if (argv.size() < 2) return "child";
  if (argv[1] == "actor") {
    for (size_t i = 2; i + 1 < argv.size(); ++i) {
      if (argv[i] == "--actor-id") return "actor-" + argv[i + 1];
    }
  }
  if (argv[1] == "train") return "inproc";
  return argv[1];
}

// Busy ticks of all CPUs (user + nice + system + irq + softirq + steal), /proc/stat.
long MachineBusyTicks() {
  std::ifstream in("/proc/stat");
  std::string cpu;
  long user = 0, nice = 0, sys = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
  in >> cpu >> user >> nice >> sys >> idle >> iowait >> irq >> softirq >> steal;
  return user + nice + sys + irq + softirq + steal;
}

// Seconds a thread waited on a run queue (second field of schedstat, ns).
double RunQueueWaitSeconds(const fs::path& task) {
  std::ifstream in(task / "schedstat");
  double run_ns = 0, wait_ns = 0;
  in >> run_ns >> wait_ns;
  return wait_ns * 1e-9;
}

}  // namespace

ThreadCpuSampler::ThreadCpuSampler()
    : machine_busy_start_(MachineBusyTicks()), thread_([this] { Loop(); }) {}

ThreadCpuSampler::~ThreadCpuSampler() { Stop(); }

void ThreadCpuSampler::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void ThreadCpuSampler::Loop() {
  while (!stop_.load()) {
    SampleOnce();
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  SampleOnce();
  machine_busy_end_ = MachineBusyTicks();
}

void ThreadCpuSampler::SampleOnce() {
  const int self = static_cast<int>(::getpid());
  std::vector<int> pids = {self};
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator("/proc", ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
    std::string comm;
    int ppid = 0;
    long ticks = 0;
    if (ParseStat(ReadAll(e.path() / "stat"), &comm, &ppid, &ticks) && ppid == self) {
      pids.push_back(std::stoi(name));
    }
  }
  for (int pid : pids) {
    std::string& label = labels_[pid];
    if (label.empty()) label = pid == self ? "launcher" : LabelOf(pid);
    const fs::path tasks = "/proc/" + std::to_string(pid) + "/task";
    for (const fs::directory_entry& t : fs::directory_iterator(tasks, ec)) {
      std::string comm;
      int ppid = 0;
      long ticks = 0;
      if (!ParseStat(ReadAll(t.path() / "stat"), &comm, &ppid, &ticks)) continue;
      Reading& r = readings_[{pid, std::stoi(t.path().filename().string())}];
      r.label = label;
      r.thread = comm;
      r.ticks = std::max(r.ticks, ticks);
      r.wait_s = std::max(r.wait_s, RunQueueWaitSeconds(t.path()));
    }
  }
}

std::map<std::pair<std::string, std::string>, ThreadCpuSampler::Usage> ThreadCpuSampler::Totals()
    const {
  const double hz = static_cast<double>(::sysconf(_SC_CLK_TCK));
  std::map<std::pair<std::string, std::string>, Usage> out;
  for (const auto& [key, r] : readings_) {
    Usage& u = out[{r.label, r.thread}];
    u.cpu_s += r.ticks / hz;
    u.wait_s += r.wait_s;
  }
  return out;
}

std::string ThreadCpuSampler::Table(double wall_s) const {
  std::vector<std::tuple<double, double, std::pair<std::string, std::string>>> rows;
  double total = 0;
  for (const auto& [key, u] : Totals()) {
    rows.emplace_back(u.cpu_s, u.wait_s, key);
    total += u.cpu_s;
  }
  std::sort(rows.rbegin(), rows.rend());
  std::string t =
      "| process | thread | CPU s | % of wall | run-queue wait s |\n|---|---|---|---|---|\n";
  char buf[240];
  const double wall = std::max(wall_s, 1e-9);
  for (const auto& [cpu, wait, key] : rows) {
    if (cpu < 0.05) continue;
    std::snprintf(buf, sizeof(buf), "| %s | %s | %.2f | %.0f%% | %.2f |\n", key.first.c_str(),
                  key.second.c_str(), cpu, 100.0 * cpu / wall, wait);
    t += buf;
  }
  const double busy = (machine_busy_end_ - machine_busy_start_) /
                      static_cast<double>(::sysconf(_SC_CLK_TCK));
  std::snprintf(buf, sizeof(buf), "| all of ours | | %.2f | %.0f%% | |\n| whole machine | | %.2f | %.0f%% | |\n",
                total, 100.0 * total / wall, busy, 100.0 * busy / wall);
  return t + buf;
}

}  // namespace cemrrl::deploy
