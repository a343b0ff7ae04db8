// The one metrics.csv schema of every `cemrrl train` run folder: a row per episode with
// every EpisodeReport field, then where and when it was played. `train --inproc` writes it
// directly; distributed, the actor-critic learner writes its rows to learner_metrics.csv
// and the launcher joins them with the actors' EpisodeStats into metrics.csv.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/learner/episode_report.h"

namespace cemrrl::learner {

// The trailing columns: only a distributed run has several actors, envs and a policy lag
// (in one process: actor 0, env 0, actor_episode = episode, lag 0).
struct EpisodeOrigin {
  double wall_seconds = 0;  // since the process writing the row started
  uint32_t actor = 0, env = 0;
  uint64_t actor_episode = 0;  // the actor's own episode id of the stream
  int64_t version_lag = 0;     // policy versions between playing and learning from it
};

// The header line (with its newline) and its column names.
const std::string& MetricsHeader();
const std::vector<std::string>& MetricsColumns();
// Index of `name` in MetricsColumns(), -1 if none.
int MetricsColumn(const std::string& name);
// One row, with its newline.
std::string MetricsRow(const EpisodeReport& r, const EpisodeOrigin& o);

// Appends rows to `path` (a new or empty file gets the header first; an existing one must
// have this header: a file of another schema is refused, never mixed); flushed every row.
// A failed write (e.g. a full disk) is kept in status(): the caller ends the run with it
// rather than train on while its record is lost.
class MetricsCsv {
 public:
  static Result<std::unique_ptr<MetricsCsv>> Open(const std::string& path);
  MetricsCsv(std::FILE* f, std::string path) : f_(f), path_(std::move(path)) {}  // owns f
  ~MetricsCsv();
  MetricsCsv(const MetricsCsv&) = delete;
  MetricsCsv& operator=(const MetricsCsv&) = delete;
  void Append(const EpisodeReport& r, const EpisodeOrigin& o);
  void AppendLine(const std::string& row);  // an already formatted row (the launcher's join)
  // The first write that failed, naming the file; later rows are not written.
  const Status& status() const { return status_; }

 private:
  std::FILE* f_;
  std::string path_;
  Status status_;
};

// A resumed run restarts from its checkpoint: rows of episodes >= `episode` (played after
// it, then lost) are dropped so the numbering continues without duplicates. A missing file
// is fine.
Status TruncateMetricsFrom(const std::string& path, int64_t episode);

}  // namespace cemrrl::learner
