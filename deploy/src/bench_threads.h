// Per-thread CPU accounting of this process and its children for `cemrrl bench distributed`:
// a background thread samples /proc/<pid>/task/<tid>/stat (utime + stime) every ~500 ms,
// so threads of children that have exited keep their last reading.
#pragma once

#include <atomic>
#include <map>
#include <string>
#include <thread>
#include <utility>

namespace cemrrl::deploy {

class ThreadCpuSampler {
 public:
  ThreadCpuSampler();   // starts sampling
  ~ThreadCpuSampler();  // Stop()
  void Stop();
  struct Usage {
    double cpu_s = 0;   // utime + stime
    double wait_s = 0;  // runnable but waiting for a CPU (schedstat run-queue time)
  };
  // Usage by (process label, thread name): label "launcher" for this process,
  // "learner", "actor-<id>", "inproc" or the child's argv[1] otherwise. After Stop().
  std::map<std::pair<std::string, std::string>, Usage> Totals() const;
  // A Markdown table of Totals() with the share of `wall_s`, largest first, and the
  // machine's busy CPU seconds over the same time (all processes, /proc/stat).
  std::string Table(double wall_s) const;

 private:
  void Loop();
  void SampleOnce();
  struct Reading {
    std::string label, thread;
    long ticks = 0;
    double wait_s = 0;
  };
  long machine_busy_start_ = 0, machine_busy_end_ = 0;  // /proc/stat ticks
  std::map<std::pair<int, int>, Reading> readings_;  // (pid, tid) -> last reading
  std::map<int, std::string> labels_;                 // pid -> label
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace cemrrl::deploy
