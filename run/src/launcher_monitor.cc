#include "cemrrl/run/launcher_monitor.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>
#include <tuple>

#include "cemrrl/idl/endpoints.h"
#include "cemrrl/idl/participant.h"
#include "cemrrl/idl/run_guard.h"
#include "cemrrl/idl/topic.h"
#include "cemrrl/learner/metrics_csv.h"

namespace cemrrl::run {
namespace {

using Clock = std::chrono::steady_clock;
constexpr size_t kWindow = 100;  // "success rate last 100"

const char* OutcomeName(idl::Outcome o) {
  switch (o) {
    case idl::Outcome::kSuccess: return "success";
    case idl::Outcome::kCollision: return "collision";
    case idl::Outcome::kTimeout: return "timeout";
    default: return "running";
  }
}

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// Appends (a resumed run continues its files); the header only into a new file.
Result<File> OpenCsv(const std::string& path, const char* header) {
  std::error_code ec;
  const bool fresh = !std::filesystem::exists(path, ec) || std::filesystem::file_size(path, ec) == 0;
  File f(std::fopen(path.c_str(), "a"));
  if (!f) return Internal("cannot write '" + path + "'");
  if (fresh) std::fputs(header, f.get());
  std::fflush(f.get());
  return f;
}

using StreamKey = std::tuple<uint32_t, uint32_t, uint64_t>;  // actor, env, actor's episode id

// An accepted EpisodeStats waiting for the learner's row of the same episode.
struct ActorRow {
  idl::EpisodeStatsMsg stats;
  double wall_s = 0;
  uint64_t lag = 0;
};

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
  return out;
}

std::string Fmt(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

// The learner's row with the actor's side of the episode in: its number in the run, what
// the env measured (nav_time, afe, outcome, steps) and when the launcher saw it.
std::string JoinedRow(const ActorRow& a, std::vector<std::string> f, int64_t episode) {
  static const int kEpisode = learner::MetricsColumn("episode"),
                   kSteps = learner::MetricsColumn("steps"),
                   kOutcome = learner::MetricsColumn("outcome"),
                   kNavTime = learner::MetricsColumn("nav_time"),
                   kAfe = learner::MetricsColumn("afe"),
                   kWall = learner::MetricsColumn("wall_seconds");
  f[kEpisode] = std::to_string(episode);
  f[kSteps] = std::to_string(a.stats.steps);
  f[kOutcome] = OutcomeName(a.stats.outcome);
  f[kNavTime] = Fmt("%.4f", a.stats.nav_time);
  f[kAfe] = Fmt("%.6g", a.stats.afe);
  f[kWall] = Fmt("%.3f", a.wall_s);
  std::string line;
  for (size_t i = 0; i < f.size(); ++i) line += (i ? "," : "") + f[i];
  return line + "\n";
}

// No learner row (a learner on another host, or the episode dropped by it): what the
// actor's EpisodeStats tells, the learner's columns 0.
std::string StatsOnlyRow(const ActorRow& a, int64_t episode) {
  learner::EpisodeReport r;
  r.episode = episode;
  r.steps = static_cast<int>(a.stats.steps);
  switch (a.stats.outcome) {
    case idl::Outcome::kSuccess: r.outcome = sim::Outcome::kSuccess; break;
    case idl::Outcome::kCollision: r.outcome = sim::Outcome::kCollision; break;
    case idl::Outcome::kTimeout: r.outcome = sim::Outcome::kTimeout; break;
    default: r.outcome = sim::Outcome::kRunning; break;
  }
  r.nav_time = a.stats.nav_time;
  r.afe = a.stats.afe;
  // return_ext is the robot mean summed over steps: the sum over robots is kRobots times it.
  r.ext_return_sum = static_cast<double>(a.stats.return_ext) * learner::kRobots;
  r.mean_r_int = a.stats.steps > 0 ? a.stats.return_int / a.stats.steps : 0.0;
  r.policy_version = static_cast<int64_t>(a.stats.policy_version);
  learner::EpisodeOrigin o;
  o.wall_seconds = a.wall_s;
  o.actor = a.stats.actor_id;
  o.env = a.stats.env_id;
  o.actor_episode = a.stats.episode_id;
  o.version_lag = static_cast<int64_t>(a.lag);
  return learner::MetricsRow(r, o);
}

}  // namespace

struct RunMonitor::Impl {
  idl::Participant participant;
  idl::Topic<idl::EpisodeStatsMsg> stats_topic;
  idl::Topic<idl::StatusMsg> status_topic;
  idl::Topic<idl::PolicyWeightsMsg> weights_topic;
  idl::Reader<idl::EpisodeStatsMsg> stats;
  idl::Reader<idl::StatusMsg> status;
  idl::Reader<idl::PolicyWeightsMsg> weights;
  idl::Validator validator;
  std::unique_ptr<learner::MetricsCsv> metrics_csv;
  File status_csv;
  Clock::time_point start = Clock::now();
  // (time, episodes, env steps) samples for the rolling rates.
  std::deque<std::tuple<Clock::time_point, int64_t, int64_t>> rate_window;
  std::vector<idl::EpisodeStatsMsg> stats_buf;
  std::vector<idl::StatusMsg> status_buf;
  std::vector<idl::PolicyWeightsMsg> weights_buf;
  std::string learner_path;  // "" = no join
  uint64_t learner_offset = 0;
  std::string learner_partial;  // a row the learner is still writing
  int64_t next_episode = 0;
  // Both sides of the join, FIFO per stream: a restarted actor numbers its episodes from 0
  // again, and every stream's rows arrive in play order on both sides.
  std::map<StreamKey, std::deque<ActorRow>> actor_rows;
  std::map<StreamKey, std::deque<std::vector<std::string>>> learner_rows;
  // The current learner instance's rows: (its episode column, stream key), and the keys of
  // rows a restart rolled back, awaiting their resent copies.
  std::vector<std::pair<int64_t, StreamKey>> instance_rows;
  std::multiset<StreamKey> rolled_back;
  bool warned_bad_row = false;
  std::string status_path;
};

RunMonitor::RunMonitor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

std::string RunMonitor::participant_guid() const { return impl_->participant.Guid(); }
RunMonitor::~RunMonitor() = default;

Result<std::unique_ptr<RunMonitor>> RunMonitor::Create(const MonitorOptions& o) {
  CEMRRL_ASSIGN_OR_RETURN(idl::Participant p,
                          idl::Participant::Create({o.domain_id, o.dds_config, o.security}));
  if (o.conflicts) {
    CEMRRL_ASSIGN_OR_RETURN(std::optional<idl::StatusMsg> other,
                            idl::FindLiveConflict(p, o.run_id, o.conflicts, o.guard_window,
                                                  o.guard_quiet));
    if (other) {
      return FailedPrecondition("run '" + o.run_id + "' on DDS domain " +
                                std::to_string(o.domain_id) + " already has a live " +
                                other->process_id + " (pid " + std::to_string(other->pid) +
                                "): refusing to start a second launcher with the same run id");
    }
  }
  CEMRRL_ASSIGN_OR_RETURN(auto st, idl::Topic<idl::EpisodeStatsMsg>::Create(p));
  CEMRRL_ASSIGN_OR_RETURN(auto stt, idl::Topic<idl::StatusMsg>::Create(p));
  CEMRRL_ASSIGN_OR_RETURN(auto wt, idl::Topic<idl::PolicyWeightsMsg>::Create(p));
  // Deep stats queue: the monitor must never be the reader that blocks the actors.
  idl::EndpointOptions deep;
  deep.max_samples = 1 << 16;
  CEMRRL_ASSIGN_OR_RETURN(auto sr, idl::Reader<idl::EpisodeStatsMsg>::Create(p, st, o.run_id, deep));
  CEMRRL_ASSIGN_OR_RETURN(auto str, idl::Reader<idl::StatusMsg>::Create(p, stt, o.run_id));
  CEMRRL_ASSIGN_OR_RETURN(auto wr, idl::Reader<idl::PolicyWeightsMsg>::Create(p, wt, o.run_id));
  CEMRRL_ASSIGN_OR_RETURN(std::unique_ptr<learner::MetricsCsv> metrics,
                          learner::MetricsCsv::Open(o.run_dir + "/metrics.csv"));
  CEMRRL_ASSIGN_OR_RETURN(File status, OpenCsv(o.run_dir + "/status.csv",
      "wall_s,process_id,role,pid,steps,updates,policy_version,episodes,dropped_episodes,"
      "rejects_total,rejects_run_id,"
      "rejects_dims,rejects_non_finite,rejects_fingerprint,rejects_checksum,rejects_other,"
      "steps_per_s,updates_per_s,wait_s,blocked_s\n"));
  auto impl = std::unique_ptr<Impl>(new Impl{std::move(p), std::move(st), std::move(stt),
                                             std::move(wt), std::move(sr), std::move(str),
                                             std::move(wr), idl::Validator(o.layout),
                                             std::move(metrics), std::move(status), Clock::now(),
                                             {}, {}, {}, {}, {}, 0, {}, 0, {}, {}, {}, {}, false, {}});
  impl->next_episode = o.first_episode;
  impl->status_path = o.run_dir + "/status.csv";
  impl->learner_path = o.learner_metrics;
  if (!o.learner_metrics.empty()) {
    // Rows already there are an earlier launch's (a resumed run): joined back then.
    std::error_code ec;
    const auto size = std::filesystem::file_size(o.learner_metrics, ec);
    impl->learner_offset = ec ? 0 : static_cast<uint64_t>(size);
  }
  return std::unique_ptr<RunMonitor>(new RunMonitor(std::move(impl)));
}

Status RunMonitor::Poll(std::chrono::milliseconds wait) {
  Impl& m = *impl_;
  CEMRRL_ASSIGN_OR_RETURN(size_t n, m.stats.Take(&m.stats_buf, 1024, wait));
  (void)n;
  CEMRRL_ASSIGN_OR_RETURN(size_t ns, m.status.Take(&m.status_buf, 256, std::chrono::milliseconds(0)));
  (void)ns;
  CEMRRL_ASSIGN_OR_RETURN(size_t nw, m.weights.Take(&m.weights_buf, 1, std::chrono::milliseconds(0)));
  (void)nw;
  m.validator.DropInvalid(&m.stats_buf);
  m.validator.DropInvalid(&m.status_buf);
  m.validator.DropInvalid(&m.weights_buf);
  // Status and weights first: an episode's version lag is measured against the newest news.
  for (const idl::StatusMsg& s : m.status_buf) OnStatus(s);
  for (idl::PolicyWeightsMsg& w : m.weights_buf) OnWeights(std::move(w));
  m.weights_buf.clear();  // moved-from: do not reuse their buffers
  for (const idl::EpisodeStatsMsg& e : m.stats_buf) OnEpisode(e);
  ReadLearnerRows();
  totals_.own_rejects = m.validator.counters();
  if (!m.status_buf.empty() && std::fflush(m.status_csv.get()) != 0) {
    return DataLoss("'" + m.status_path + "': write failed: " + std::strerror(errno));
  }
  CEMRRL_RETURN_IF_ERROR(m.metrics_csv->status());
  const Clock::time_point now = Clock::now();
  m.rate_window.emplace_back(now, totals_.episodes, totals_.env_steps);
  while (m.rate_window.size() > 2 &&
         now - std::get<0>(m.rate_window.front()) > std::chrono::seconds(10)) {
    m.rate_window.pop_front();
  }
  return OkStatus();
}

void RunMonitor::OnEpisode(const idl::EpisodeStatsMsg& e) {
  MonitorTotals& t = totals_;
  const uint64_t lag = t.newest_version > e.policy_version ? t.newest_version - e.policy_version : 0;
  const bool success = e.outcome == idl::Outcome::kSuccess;
  if (t.episodes == 0) t.first_version = e.policy_version;
  ++t.episodes;
  t.env_steps += e.steps;
  t.successes += success;
  ++t.episodes_by_actor[e.actor_id];
  uint64_t& mv = t.max_version_by_actor[e.actor_id];
  mv = std::max(mv, e.policy_version);
  t.max_stats_version = std::max(t.max_stats_version, e.policy_version);
  t.last_success.push_back(success);
  t.last_lag.push_back(lag);
  if (t.last_success.size() > kWindow) t.last_success.pop_front();
  if (t.last_lag.size() > kWindow) t.last_lag.pop_front();
  Impl& m = *impl_;
  ActorRow row{e, elapsed_seconds(), lag};
  if (m.learner_path.empty()) {
    m.metrics_csv->AppendLine(StatsOnlyRow(row, m.next_episode++));
    return;
  }
  const StreamKey key{e.actor_id, e.env_id, e.episode_id};
  auto it = m.learner_rows.find(key);
  if (it == m.learner_rows.end()) {
    m.actor_rows[key].push_back(std::move(row));
    return;
  }
  m.metrics_csv->AppendLine(JoinedRow(row, std::move(it->second.front()), m.next_episode++));
  ++t.ingested_by_actor[e.actor_id];
  it->second.pop_front();
  if (it->second.empty()) m.learner_rows.erase(it);
}

void RunMonitor::ReadLearnerRows() {
  Impl& m = *impl_;
  if (m.learner_path.empty()) return;
  std::error_code ec;
  const auto size = std::filesystem::file_size(m.learner_path, ec);
  if (ec || static_cast<uint64_t>(size) <= m.learner_offset) return;
  File f(std::fopen(m.learner_path.c_str(), "r"));
  if (!f || std::fseek(f.get(), static_cast<long>(m.learner_offset), SEEK_SET) != 0) return;
  std::string chunk(static_cast<size_t>(size - m.learner_offset), '\0');
  chunk.resize(std::fread(chunk.data(), 1, chunk.size(), f.get()));
  m.learner_offset += chunk.size();
  std::string text = std::move(m.learner_partial) + chunk;
  m.learner_partial.clear();
  static const int kActor = learner::MetricsColumn("actor"), kEnv = learner::MetricsColumn("env"),
                   kActorEpisode = learner::MetricsColumn("actor_episode"),
                   kEpisodeColumn = learner::MetricsColumn("episode");
  const size_t columns = learner::MetricsColumns().size();
  size_t at = 0;
  for (size_t nl; (nl = text.find('\n', at)) != std::string::npos; at = nl + 1) {
    const std::string line = text.substr(at, nl - at);
    if (line.rfind("episode,", 0) == 0) continue;  // the header of a new file
    std::vector<std::string> f = SplitCsv(line);
    if (f.size() != columns) {
      if (!m.warned_bad_row) {
        m.warned_bad_row = true;
        spdlog::warn("monitor: {}: a row of {} fields, the header has {} (not joined)",
                     m.learner_path, f.size(), columns);
      }
      continue;
    }
    ++totals_.learner_rows;
    const StreamKey key{static_cast<uint32_t>(std::stoul(f[kActor])),
                        static_cast<uint32_t>(std::stoul(f[kEnv])),
                        static_cast<uint64_t>(std::stoull(f[kActorEpisode]))};
    m.instance_rows.emplace_back(std::atoll(f[kEpisodeColumn].c_str()), key);
    auto it = m.actor_rows.find(key);
    if (const auto again = m.rolled_back.find(key);
        again != m.rolled_back.end() && it == m.actor_rows.end()) {
      m.rolled_back.erase(again);  // joined once already, from the dead instance's row
      ++totals_.reingested;
      continue;
    }
    if (it == m.actor_rows.end()) {
      m.learner_rows[key].push_back(std::move(f));
      continue;
    }
    m.metrics_csv->AppendLine(JoinedRow(it->second.front(), std::move(f), m.next_episode++));
    ++totals_.ingested_by_actor[std::get<0>(key)];
    it->second.pop_front();
    if (it->second.empty()) m.actor_rows.erase(it);
  }
  m.learner_partial = text.substr(at);
}

void RunMonitor::MarkRolledBack(int64_t restored) {
  Impl& m = *impl_;
  ReadLearnerRows();
  for (const auto& [episode, key] : m.instance_rows) {
    if (episode >= restored) m.rolled_back.insert(key);
  }
  m.instance_rows.clear();
}

void RunMonitor::FinishMetrics() {
  Impl& m = *impl_;
  ReadLearnerRows();
  std::vector<ActorRow> left;
  for (auto& [key, rows] : m.actor_rows) {
    for (ActorRow& r : rows) left.push_back(std::move(r));
  }
  m.actor_rows.clear();
  std::sort(left.begin(), left.end(),
            [](const ActorRow& a, const ActorRow& b) { return a.wall_s < b.wall_s; });
  for (const ActorRow& r : left) m.metrics_csv->AppendLine(StatsOnlyRow(r, m.next_episode++));
  size_t unmatched = 0;
  for (const auto& [key, rows] : m.learner_rows) unmatched += rows.size();
  totals_.learner_rows_unmatched = static_cast<int64_t>(unmatched);
  totals_.joined = !m.learner_path.empty();
  if (!left.empty() && !m.learner_path.empty()) {
    spdlog::warn("metrics.csv: {} episode(s) without the learner's row (dropped by it), "
                 "their loss columns are 0", left.size());
  }
  if (unmatched > 0) {
    spdlog::warn("metrics.csv: {} learner row(s) without the actor's EpisodeStats left out",
                 unmatched);
  }
}

void RunMonitor::OnStatus(const idl::StatusMsg& s) {
  const std::pair<std::string, uint32_t> key{s.process_id, s.pid};
  auto it = statuses_.find(key);
  if (it == statuses_.end() && statuses_.size() >= kMaxIncarnations) {
    // A flood of made-up process ids must not grow the launcher without bound; a real run
    // has a few hundred incarnations even with every actor restarted max_restarts times.
    if (!warned_incarnations_) {
      warned_incarnations_ = true;
      spdlog::warn("monitor: status of '{}' (pid {}) not kept: already {} process incarnations "
                   "(further ones are only written to status.csv)",
                   s.process_id, s.pid, kMaxIncarnations);
    }
  } else if (it == statuses_.end()) {
    statuses_.emplace(key, s);
  } else {
    it->second = s;
  }
  if (s.role.rfind("learner", 0) == 0) {
    totals_.newest_version = std::max(totals_.newest_version, s.policy_version);
  }
  const auto& c = s.rejects.by_cause;
  std::fprintf(impl_->status_csv.get(),
               "%.3f,%s,%s,%u,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%.2f,%.2f,%.3f,%.3f\n",
               elapsed_seconds(), s.process_id.c_str(), s.role.c_str(), s.pid,
               static_cast<unsigned long long>(s.steps), static_cast<unsigned long long>(s.updates),
               static_cast<unsigned long long>(s.policy_version),
               static_cast<unsigned long long>(s.episodes),
               static_cast<unsigned long long>(s.dropped_episodes),
               static_cast<unsigned long long>(s.rejects.total()),
               static_cast<unsigned long long>(c[0]), static_cast<unsigned long long>(c[1]),
               static_cast<unsigned long long>(c[2]), static_cast<unsigned long long>(c[3]),
               static_cast<unsigned long long>(c[4]), static_cast<unsigned long long>(c[5]),
               s.steps_per_s, s.updates_per_s, s.wait_s, s.blocked_s);
}

void RunMonitor::OnWeights(idl::PolicyWeightsMsg&& w) {
  ++totals_.weights_received;
  totals_.newest_version = std::max(totals_.newest_version, w.version);
  if (!weights_ || w.version >= weights_->version) weights_ = std::move(w);
}

uint64_t RunMonitor::learner_rejects() const {
  // Latest status per process id (a restarted process restarts its counters: sum them all).
  uint64_t total = 0;
  for (const auto& [key, s] : statuses_) {
    if (s.role.rfind("learner", 0) == 0) total += s.rejects.total();
  }
  return total;
}

double RunMonitor::elapsed_seconds() const {
  return std::chrono::duration<double>(Clock::now() - impl_->start).count();
}

namespace {
// Rate of column `Col` over the rolling window; over the whole run while the window is
// shorter than 2 s (a burst right after start would otherwise read as a huge rate).
template <size_t Col, typename Window>
double WindowRate(const Window& w, double elapsed, int64_t total) {
  if (w.size() < 2) return 0.0;
  const double dt = std::chrono::duration<double>(std::get<0>(w.back()) - std::get<0>(w.front())).count();
  if (dt < 2.0) return elapsed > 0 ? total / elapsed : 0.0;
  return (std::get<Col>(w.back()) - std::get<Col>(w.front())) / dt;
}
}  // namespace

double RunMonitor::episodes_per_s() const {
  return WindowRate<1>(impl_->rate_window, elapsed_seconds(), totals_.episodes);
}

double RunMonitor::steps_per_s() const {
  return WindowRate<2>(impl_->rate_window, elapsed_seconds(), totals_.env_steps);
}

}  // namespace cemrrl::run
