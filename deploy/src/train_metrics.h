// Per-episode training output of `cemrrl train`: the metrics CSV (one row per episode with
// every EpisodeReport field) and the text of the live progress line (windowed averages).
#pragma once

#include <cstdio>
#include <deque>
#include <memory>
#include <string>

#include "cemrrl/base/result.h"
#include "cemrrl/learner/inproc.h"

namespace cemrrl::deploy {

// Appends rows to `path` (a new file gets the header first); flushed after every row.
class MetricsCsv {
 public:
  static Result<std::unique_ptr<MetricsCsv>> Open(const std::string& path);
  explicit MetricsCsv(std::FILE* f) : f_(f) {}  // takes ownership
  ~MetricsCsv();
  MetricsCsv(const MetricsCsv&) = delete;
  MetricsCsv& operator=(const MetricsCsv&) = delete;
  void Append(const learner::EpisodeReport& r);

 private:
  std::FILE* f_;
};

// Success rate, mean returns and r_int over the last `window` episodes.
class TrainWindow {
 public:
  explicit TrainWindow(int window = 100) : window_(window) {}
  void Add(const learner::EpisodeReport& r);
  // "ep 120/4000 | 8.1 ep/s | ETA 7m | succ(100) 34% | ext 12.3 | r_int 0.012 | q 0.4 pi -2 ..."
  std::string Line(int64_t total, double episodes_per_s) const;

 private:
  int window_;
  std::deque<learner::EpisodeReport> last_;
};

}  // namespace cemrrl::deploy
