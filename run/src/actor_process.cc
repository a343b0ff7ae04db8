#include "cemrrl/run/actor_process.h"

#include <unistd.h>

#include <spdlog/spdlog.h>

#include <chrono>
#include <optional>
#include <string>
#include <thread>

#include "actor_transport.h"
#include "cemrrl/idl/bridge.h"

namespace cemrrl::run {

using actor::EpisodeStats;
using actor::RolloutActor;
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// Longest wait at the in-flight gate with fresh learner status before starting anyway.
constexpr double kInflightGiveUpS = 3.0;
// Longest wait at the first gate for a first learner status.
constexpr double kFirstStatusWaitS = 2.0;
// Longest stay at exit once stopped (below the launcher's 30 s SIGTERM grace for actors),
// and in all: a loaded learner may need many seconds for the queue it still holds, and
// whatever is unacknowledged when we exit is lost.
constexpr double kLingerS = 25.0;
constexpr double kLingerMaxS = 40.0;
// Without any learner status (~1 Hz), how long to wait for one at exit.
constexpr double kLingerUnknownS = 2.5;
constexpr double kLearnerSilentS = 5.0;

double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

idl::Outcome ToIdl(sim::Outcome o) {
  switch (o) {
    case sim::Outcome::kRunning: return idl::Outcome::kRunning;
    case sim::Outcome::kSuccess: return idl::Outcome::kSuccess;
    case sim::Outcome::kCollision: return idl::Outcome::kCollision;
    case sim::Outcome::kTimeout: return idl::Outcome::kTimeout;
  }
  return idl::Outcome::kRunning;
}

idl::EpisodeSummary Summarise(const EpisodeStats& s) {
  idl::EpisodeSummary e;
  e.actor = static_cast<uint32_t>(s.actor);
  e.env = static_cast<uint32_t>(s.env);
  e.episode = s.episode;
  e.outcome = ToIdl(s.metrics.outcome);
  e.steps = static_cast<uint32_t>(s.metrics.steps);
  e.nav_time = s.metrics.nav_time;
  e.afe = s.metrics.afe;
  for (int r = 0; r < nn::kRobots; ++r) e.ext_return[r] = s.metrics.ext_return[r];
  e.policy_version = static_cast<uint64_t>(s.policy_version);
  return e;
}

}  // namespace

int64_t LockstepVersion(int64_t episodes, int64_t warmup, int updates_per_episode) {
  return std::max<int64_t>(0, episodes - warmup) * updates_per_episode;
}

struct ActorProcess::Impl {
  Impl(ActorProcessOptions o, RolloutActor a, ActorTransport t)
      : options(std::move(o)), actor(std::move(a)), tx(std::move(t)) {}
  ActorProcessOptions options;
  RolloutActor actor;
  ActorTransport tx;
  ActorProcessCounters counters;
  std::vector<bool> at_start;  // env k's next StepEnv begins an episode
  int64_t started = 0;         // episodes begun (the budget counts these)
  nn::Step step;
  nn::StepInfo info;
  EpisodeStats ended;
  idl::TransitionMsg msg;
  nn::PolicyWeights incoming;
  Clock::time_point t0 = Clock::now(), last_status = t0, last_log = t0;
  int64_t steps_at_log = 0;
  bool waited_first_status = false;  // Gate's one wait for a first learner status
  double gate_s = 0, write_s = 0;    // seconds in Gate (lag + in flight) / transition writes

  Status TakeWeights(milliseconds timeout);
  Status WaitFor(const std::atomic<bool>& stop, int64_t version, const char* why);
  Status Gate(const std::atomic<bool>& stop);
  Status WaitForWindow(int env, const std::atomic<bool>& stop);
  void WaitForMonitor(const std::atomic<bool>& stop);
  Status StepOnce(int env, const std::atomic<bool>& stop);
  void Linger(const std::atomic<bool>& stop);
  void WarnUnacknowledged(const std::string& why) const;
  void Periodic(bool force);
  void WriteStatus();
};

Status ActorProcess::Impl::TakeWeights(milliseconds timeout) {
  CEMRRL_ASSIGN_OR_RETURN(bool got, tx.PollWeights(timeout, actor.staged_version(), &incoming));
  if (!got) return OkStatus();
  // Lower than ours only from a new learner instance (PollWeights): take them anyway.
  CEMRRL_RETURN_IF_ERROR(actor.SetWeights(incoming, incoming.version < actor.staged_version()));
  ++counters.weight_updates;
  // Say at once which version we act with: the monitor and `bench distributed --what push`
  // see a push arrive without waiting for the 1 Hz tick (a small sample per new version).
  WriteStatus();
  return OkStatus();
}

// Blocks (flushed, polling weights) until the staged version reaches `version` or stop.
Status ActorProcess::Impl::WaitFor(const std::atomic<bool>& stop, int64_t version,
                                   const char* why) {
  tx.transitions.Flush();
  Clock::time_point since = Clock::now();
  while (actor.staged_version() < version && !stop.load()) {
    CEMRRL_RETURN_IF_ERROR(TakeWeights(milliseconds(50)));
    if (Since(since) > options.log_period_s) {
      spdlog::info("waiting for policy version {} ({}), have {}", version, why,
                   actor.staged_version());
      since = Clock::now();
    }
    Periodic(false);
  }
  return OkStatus();
}

// Episodes the actor-critic learner has ingested, from the freshest signal: its status
// (~1 Hz) or, past warm-up, the weights version (version = (ingested - warmup) * U).
int64_t LearnerIngested(const ActorTransport& tx, const ActorProcessOptions& o) {
  int64_t ingested = tx.learner_episodes;
  if (tx.learner_version > 0 && o.ac_updates_per_episode > 0) {
    // Versions of a resumed learner start at its restored count (its warm-up long done);
    // what it ingested since is what it reports on status. An under-estimate only waits.
    const int64_t base = std::max<int64_t>(0, tx.version_base);
    const int64_t warmup = base == 0 ? o.warmup_episodes : 0;
    ingested = std::max(ingested, (tx.learner_version - base) / o.ac_updates_per_episode + warmup);
  }
  return ingested;
}

// Before an episode starts: lock-step order, then the staleness bound (docs/architecture.md §5):
// wait while our weights are more than max_policy_lag versions behind the learner's, and
// while the episodes not yet learned from (queued anywhere) would be learned from that late.
Status ActorProcess::Impl::Gate(const std::atomic<bool>& stop) {
  if (options.lockstep) {
    const int64_t want = LockstepVersion(counters.episodes, options.warmup_episodes,
                                         options.ac_updates_per_episode);
    return WaitFor(stop, want, "lock-step");
  }
  tx.PollStatus();
  const int64_t newest = tx.learner_version;
  const int64_t lag = newest - actor.staged_version();
  counters.max_lag_seen = std::max(counters.max_lag_seen, lag);
  if (lag > options.max_policy_lag) {
    CEMRRL_RETURN_IF_ERROR(WaitFor(stop, newest - options.max_policy_lag, "max_policy_lag"));
  }
  if (options.throughput) return OkStatus();
  const int64_t allowed =
      std::max<int64_t>(1, options.max_policy_lag / std::max(1, options.ac_updates_per_episode));
  const std::string id = "actor-" + std::to_string(options.actor.actor_id);
  // The learner's ingested count comes from its ~1 Hz status: one older than
  // ~1.5 periods is unknown, and an unknown count never blocks (it only bounds the lag).
  const double fresh_s = std::max(1.5, 1.5 * options.status_period_s);
  const Clock::time_point since = Clock::now();
  tx.transitions.Flush();
  while (!stop.load()) {
    const int64_t ingested = LearnerIngested(tx, options);
    // Before the first learner status (the launcher starts learners first, so one is
    // due within ~1 s) count conservatively: the learner ingested at least 0 (or what its
    // weights version says), so start at once while that bound allows it; beyond it wait,
    // once and briefly: a fast actor must not play its whole budget with version 0.
    // Later, a stale status never blocks.
    const bool first = tx.learner_pid == 0 && !waited_first_status;
    if (first && Since(since) < kFirstStatusWaitS) {
      if (tx.EpisodesInFlight(id, counters.episodes, std::max<int64_t>(0, ingested)) <= allowed) {
        break;
      }
      ++counters.inflight_waits;
      CEMRRL_RETURN_IF_ERROR(TakeWeights(milliseconds(10)));
      tx.PollStatus();
      continue;
    }
    waited_first_status = true;
    if (ingested < 0 || tx.LearnerStatusAge() > fresh_s) break;
    if (tx.EpisodesInFlight(id, counters.episodes, ingested) <= allowed) break;
    if (Since(since) > kInflightGiveUpS) {  // a miscount must not stall the run
      spdlog::warn("episodes in flight above {} for {} s; starting anyway", allowed,
                   kInflightGiveUpS);
      break;
    }
    ++counters.inflight_waits;
    // Woken by new weights at once; a status (warm-up: the only news) within ~10 ms.
    CEMRRL_RETURN_IF_ERROR(TakeWeights(milliseconds(10)));
    tx.PollStatus();
    Periodic(false);
  }
  return OkStatus();
}

// Before env `env` starts an episode: while its resend window is full of episodes the
// learner has not acknowledged, wait (however long: a stalled learner holds the actors),
// resending at once when a learner comes back.
Status ActorProcess::Impl::WaitForWindow(int env, const std::atomic<bool>& stop) {
  const size_t window = static_cast<size_t>(tx.resend_window_episodes);
  if (window == 0 || tx.Unacknowledged(env) < window) return OkStatus();
  tx.transitions.Flush();
  const Clock::time_point t0 = Clock::now();
  Clock::time_point since = t0;
  while (!stop.load() && tx.Unacknowledged(env) >= window) {
    CEMRRL_RETURN_IF_ERROR(tx.ResendIfDue(stop, &counters.backpressure_stalls));
    CEMRRL_RETURN_IF_ERROR(TakeWeights(milliseconds(10)));
    tx.PollStatus();
    if (Since(since) > options.log_period_s) {
      spdlog::info("env {}: {} episodes the learner has not acknowledged fill the resend "
                   "window (distributed.resend_window_episodes = {}); waiting",
                   env, tx.Unacknowledged(env), window);
      since = Clock::now();
    }
    Periodic(false);
  }
  counters.window_wait_s += Since(t0);
  return OkStatus();
}

Status ActorProcess::Impl::StepOnce(int env, const std::atomic<bool>& stop) {
  const bool ended_now = actor.StepEnv(env, &step, &info, &ended);
  const idl::Outcome outcome = ended_now ? ToIdl(ended.metrics.outcome) : idl::Outcome::kRunning;
  idl::ToTransitionMsg(options.run_id, info, step, outcome, &msg);
  msg.actor_instance = tx.actor_instance;
  const Clock::time_point w0 = Clock::now();
  CEMRRL_RETURN_IF_ERROR(tx.WriteTransition(msg, stop, &counters.backpressure_stalls,
                                            /*faithful=*/!options.throughput));
  write_s += Since(w0);
  ++counters.steps;
  if (!ended_now) return OkStatus();
  // The episode's last transition leaves before its EpisodeStats: with batched writes an
  // actor killed in between would leave an episode the launcher counts but no learner has.
  tx.transitions.Flush();
  at_start[env] = true;
  ++counters.episodes;
  const idl::EpisodeStatsMsg stats = idl::ToEpisodeStatsMsg(options.run_id, Summarise(ended));
  Status st = tx.stats.Write(stats);
  while (st.code() == ErrorCode::kUnavailable && !st.ok() && !stop.load()) st = tx.stats.Write(stats);
  return st;
}

// At exit. Unacknowledged reliable transitions die with the writer (Cyclone lingers ~1 s),
// and a faithful learner's full queue can hold them back longer under load: the finished
// episodes would be counted by the launcher (EpisodeStats) but never reach the learner,
// and the other actors' in-flight gates would wait on them. So stay up until the learner
// acknowledged all we wrote (a sample in its reader's queue outlives us; the learner's
// in-flight count does not do: it is built from other actors' ~1 Hz, possibly stale,
// counts), or the learner is gone: at most kLingerS once stopped (the launcher SIGKILLs
// after 30 s), kLingerMaxS in all.
void ActorProcess::Impl::Linger(const std::atomic<bool>& stop) {
  tx.transitions.Flush();
  const Clock::time_point since = Clock::now();
  std::optional<Clock::time_point> stopped;
  while (Since(since) < kLingerMaxS && !(stopped && Since(*stopped) >= kLingerS)) {
    if (!stopped && stop.load()) stopped = Clock::now();
    // Delivered: every matched reader holds every transition we wrote, and (resends on)
    // the actor-critic learner acknowledged every finished episode: a learner with a
    // backlog (after a stall) still holds some in its queue, which its stop would lose.
    if (tx.transitions.WaitForAcks(milliseconds(20)).ok() && tx.UnacknowledgedTotal() == 0) return;
    tx.PollStatus();
    // A learner that came back while we were stopping (a restart whose dead predecessor's
    // reader outlived it until its lease ran out) still gets what we hold. `stop` is set by
    // now, so the resend is bounded by the linger's own deadline instead.
    static const std::atomic<bool> kNotStopped{false};
    const Clock::time_point deadline =
        stopped ? *stopped + Seconds(kLingerS) : since + Seconds(kLingerMaxS);
    if (!tx.ResendIfDue(kNotStopped, &counters.backpressure_stalls, deadline).ok()) {
      spdlog::warn("resend at exit gave up: the learner did not take it within the linger time");
    }
    const int64_t ingested = LearnerIngested(tx, options);
    Result<int> readers = tx.transitions.MatchedReaders();
    const bool no_reader = readers.ok() && *readers == 0;
    const char* why = nullptr;
    if (ingested < 0 && no_reader && Since(since) > kLingerUnknownS) why = "no learner";
    // The learner is gone or silent (a live one reports ~1 Hz, even when loaded): waiting
    // longer delivers nothing.
    if (stopped && no_reader) why = "no transition reader";
    if (stopped && tx.LearnerStatusAge() > kLearnerSilentS) why = "the learner is silent";
    if (why != nullptr) return WarnUnacknowledged(why);
    Periodic(false);
  }
  WarnUnacknowledged(fmt::format("waited {:.0f} s", Since(since)));
}

void ActorProcess::Impl::WarnUnacknowledged(const std::string& why) const {
  const size_t open = tx.UnacknowledgedTotal();
  if (open > 0) {
    spdlog::warn("leaving with {} finished episode(s) the learner has not acknowledged: {}",
                 open, why);
  } else if (!tx.transitions.WaitForAcks(milliseconds(0)).ok()) {
    // No resend copies (resend_window_episodes = 0): what the learner's reader has not
    // taken yet goes with our writer.
    spdlog::warn("leaving with transitions the learner's reader has not acknowledged (they "
                 "are lost with us): {}", why);
  }
}

void ActorProcess::Impl::WriteStatus() {
  last_status = Clock::now();
  idl::StatusMsg s;
  s.run_id = options.run_id;
  s.process_id = "actor-" + std::to_string(options.actor.actor_id);
  s.role = "actor";
  s.pid = static_cast<uint32_t>(getpid());
  s.steps = static_cast<uint64_t>(counters.steps);
  s.updates = static_cast<uint64_t>(counters.weight_updates);
  s.policy_version = static_cast<uint64_t>(std::max<int64_t>(0, actor.staged_version()));
  s.rejects = tx.validator.counters();
  s.steps_per_s = static_cast<float>(counters.steps / std::max(1e-9, Since(t0)));
  s.wait_s = static_cast<float>(gate_s + counters.window_wait_s);
  s.blocked_s = static_cast<float>(write_s);
  s.episodes = static_cast<uint64_t>(counters.episodes);
  (void)tx.status.Write(s);  // keep-last 1: never blocks
}

void ActorProcess::Impl::Periodic(bool force) {
  const Clock::time_point now = Clock::now();
  const double elapsed = std::max(1e-9, Since(t0));
  if (force || Since(last_status) >= options.status_period_s) WriteStatus();
  if (force || Since(last_log) >= options.log_period_s) {
    const double dt = std::max(1e-9, Since(last_log));
    spdlog::info("{} steps ({:.0f}/s now, {:.0f}/s avg), {} episodes, policy v{} (max lag {}), "
                 "{} back-pressure stalls, {} in-flight waits, {} weights rejected, {:.2f}s at "
                 "the gate, {:.2f}s writing transitions, {} episodes resent, {:.2f}s held by "
                 "the resend window",
                 counters.steps, (counters.steps - steps_at_log) / dt, counters.steps / elapsed,
                 counters.episodes, actor.staged_version(), counters.max_lag_seen,
                 counters.backpressure_stalls, counters.inflight_waits, tx.validator.counters().total(),
                 gate_s, write_s, tx.resent_episodes, counters.window_wait_s);
    last_log = now;
    steps_at_log = counters.steps;
  }
}

Result<std::unique_ptr<ActorProcess>> ActorProcess::Create(const ActorProcessOptions& o) {
  if (o.lockstep && o.actor.num_envs != 1) {
    return InvalidArgument("lockstep needs distributed.envs_per_actor = 1, got " +
                           std::to_string(o.actor.num_envs));
  }
  if (o.run_id.empty()) return InvalidArgument("actor: empty run id");
  RolloutActor actor(o.actor);
  const nn::Policy probe(o.actor.policy, 0);  // layout only: fingerprint and size
  CEMRRL_ASSIGN_OR_RETURN(ActorTransport tx,
                          ActorTransport::Create(o, actor.obs_dim(), actor.joint_dim(),
                                                 probe.fingerprint(), probe.values().size()));
  tx.actor_id = static_cast<uint32_t>(o.actor.actor_id);
  tx.SetResendWindow(o.throughput ? 0 : o.resend_window, o.actor.num_envs);
  auto impl = std::make_unique<Impl>(o, std::move(actor), std::move(tx));
  impl->at_start.assign(static_cast<size_t>(o.actor.num_envs), true);
  return std::unique_ptr<ActorProcess>(new ActorProcess(std::move(impl)));
}

ActorProcess::ActorProcess(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ActorProcess::~ActorProcess() = default;
const ActorProcessCounters& ActorProcess::counters() const { return impl_->counters; }

// The monitor, if any, should get every EpisodeStats: volatile samples written before its
// reader matched are lost to it. A launcher names its own monitor; with security, discovery
// across hosts takes seconds and another host's monitor may match long before ours.
void ActorProcess::Impl::WaitForMonitor(const std::atomic<bool>& stop) {
  if (options.monitor_participant.empty()) {
    (void)tx.stats.WaitForReaders(1, milliseconds(2000));
    return;
  }
  constexpr std::chrono::seconds kMonitorWait{20};
  const Clock::time_point deadline = Clock::now() + kMonitorWait;
  while (!stop.load() && Clock::now() < deadline) {
    const Result<bool> matched = tx.stats.MatchedReaderOf(options.monitor_participant);
    if (matched.ok() && *matched) return;
    std::this_thread::sleep_for(milliseconds(5));
  }
  if (!stop.load()) {
    spdlog::warn("actor {}: the launcher's monitor has not matched our episode stats after {} "
                 "s; its metrics.csv will miss the episodes played before it does",
                 options.actor.actor_id, kMonitorWait.count());
  }
}

Status ActorProcess::Run(const std::atomic<bool>& stop) {
  Impl& m = *impl_;
  // A learner is up once its weights (transient-local: the newest at once) and its
  // transition reader are here; volatile transitions written earlier would be lost.
  spdlog::info("actor {}: {} envs, waiting for policy weights and a transition reader",
               m.options.actor.actor_id, m.actor.num_envs());
  CEMRRL_RETURN_IF_ERROR(m.WaitFor(stop, 0, "first weights"));
  while (!stop.load() && !m.tx.transitions.WaitForReaders(1, milliseconds(100)).ok()) {
  }
  m.WaitForMonitor(stop);
  m.t0 = m.last_log = m.last_status = Clock::now();
  const int64_t budget = m.options.episodes;
  while (!stop.load()) {
    CEMRRL_RETURN_IF_ERROR(m.TakeWeights(milliseconds(0)));
    bool any = false;
    for (int k = 0; k < m.actor.num_envs() && !stop.load(); ++k) {
      if (m.at_start[k]) {
        if (budget > 0 && m.started >= budget) continue;
        const Clock::time_point g0 = Clock::now();
        CEMRRL_RETURN_IF_ERROR(m.WaitForWindow(k, stop));
        CEMRRL_RETURN_IF_ERROR(m.Gate(stop));
        m.gate_s += Since(g0);
        if (stop.load()) break;
        m.at_start[k] = false;
        ++m.started;
      }
      any = true;
      CEMRRL_RETURN_IF_ERROR(m.StepOnce(k, stop));
    }
    m.tx.transitions.Flush();
    m.Periodic(false);
    if (!any) break;  // budget spent and every env at an episode boundary
  }
  m.Periodic(true);  // the other actors' gates count our episodes from this
  m.Linger(stop);
  m.Periodic(true);
  spdlog::info("actor {}: stopped after {} episodes", m.options.actor.actor_id,
               m.counters.episodes);
  return OkStatus();
}

}  // namespace cemrrl::run
