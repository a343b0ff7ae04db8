#include "launcher_monitor.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>

#include "cemrrl/idl/endpoints.h"
#include "cemrrl/idl/participant.h"
#include "cemrrl/idl/run_guard.h"
#include "cemrrl/idl/topic.h"

namespace cemrrl::deploy {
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

Result<File> OpenCsv(const std::string& path, const char* header) {
  File f(std::fopen(path.c_str(), "w"));
  if (!f) return Internal("cannot write '" + path + "'");
  std::fputs(header, f.get());
  std::fflush(f.get());
  return f;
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
  File metrics_csv, status_csv;
  Clock::time_point start = Clock::now();
  // (time, episodes, env steps) samples for the rolling rates.
  std::deque<std::tuple<Clock::time_point, int64_t, int64_t>> rate_window;
  std::vector<idl::EpisodeStatsMsg> stats_buf;
  std::vector<idl::StatusMsg> status_buf;
  std::vector<idl::PolicyWeightsMsg> weights_buf;
};

RunMonitor::RunMonitor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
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
  CEMRRL_ASSIGN_OR_RETURN(File metrics, OpenCsv(o.run_dir + "/metrics.csv",
      "wall_s,episode,actor,env,actor_episode,outcome,steps,nav_time,afe,return_ext,"
      "return_int,policy_version,version_lag\n"));
  CEMRRL_ASSIGN_OR_RETURN(File status, OpenCsv(o.run_dir + "/status.csv",
      "wall_s,process_id,role,pid,steps,updates,policy_version,episodes,dropped_episodes,"
      "rejects_total,rejects_run_id,"
      "rejects_dims,rejects_non_finite,rejects_fingerprint,rejects_checksum,rejects_other,"
      "steps_per_s,updates_per_s\n"));
  auto impl = std::unique_ptr<Impl>(new Impl{std::move(p), std::move(st), std::move(stt),
                                             std::move(wt), std::move(sr), std::move(str),
                                             std::move(wr), idl::Validator(o.layout),
                                             std::move(metrics), std::move(status), Clock::now(),
                                             {}, {}, {}, {}});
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
  totals_.own_rejects = m.validator.counters();
  if (!m.stats_buf.empty()) std::fflush(m.metrics_csv.get());
  if (!m.status_buf.empty()) std::fflush(m.status_csv.get());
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
  std::fprintf(impl_->metrics_csv.get(), "%.3f,%lld,%u,%u,%llu,%s,%u,%.4f,%.5f,%.5f,%.5f,%llu,%llu\n",
               elapsed_seconds(), static_cast<long long>(t.episodes - 1), e.actor_id, e.env_id,
               static_cast<unsigned long long>(e.episode_id), OutcomeName(e.outcome), e.steps,
               e.nav_time, e.afe, e.return_ext, e.return_int,
               static_cast<unsigned long long>(e.policy_version),
               static_cast<unsigned long long>(lag));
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
               "%.3f,%s,%s,%u,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%.2f,%.2f\n",
               elapsed_seconds(), s.process_id.c_str(), s.role.c_str(), s.pid,
               static_cast<unsigned long long>(s.steps), static_cast<unsigned long long>(s.updates),
               static_cast<unsigned long long>(s.policy_version),
               static_cast<unsigned long long>(s.episodes),
               static_cast<unsigned long long>(s.dropped_episodes),
               static_cast<unsigned long long>(s.rejects.total()),
               static_cast<unsigned long long>(c[0]), static_cast<unsigned long long>(c[1]),
               static_cast<unsigned long long>(c[2]), static_cast<unsigned long long>(c[3]),
               static_cast<unsigned long long>(c[4]), static_cast<unsigned long long>(c[5]),
               s.steps_per_s, s.updates_per_s);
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

}  // namespace cemrrl::deploy
