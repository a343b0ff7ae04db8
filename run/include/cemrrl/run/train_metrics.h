// The live progress line of `cemrrl train --inproc` (windowed averages); the metrics CSV
// itself is learner::MetricsCsv (cemrrl/learner/metrics_csv.h), shared with the learners.
#pragma once

#include <deque>
#include <string>

#include "cemrrl/run/inproc.h"

namespace cemrrl::run {

// Success rate, mean returns and r_int over the last `window` episodes.
class TrainWindow {
 public:
  explicit TrainWindow(int window = 100) : window_(window) {}
  void Add(const learner::EpisodeReport& r);
  // "ep 120/4000 | 8.1 ep/s | ETA 7m | success(100) 34% | ext 12.3 | r_int 0.012 | q 0.4 pi -2 ..."
  std::string Line(int64_t total, double episodes_per_s) const;

 private:
  int window_;
  std::deque<learner::EpisodeReport> last_;
};

}  // namespace cemrrl::run
