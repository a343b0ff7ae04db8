// RunDistributedTrain: plan → start learners and actors → supervise + monitor → stop in
// order (actors, then learners, which write their final checkpoint) → summary → evaluation.
#include "cemrrl/run/launcher.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <map>
#include <numeric>
#include <set>
#include <thread>

#include "cemrrl/base/logging.h"
#include "cemrrl/idl/checkpoint.h"
#include "cemrrl/learner/checkpointing.h"
#include "cemrrl/learner/learner_checkpoint.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/run/util.h"
#include "cemrrl/run/eval_table.h"
#include "cemrrl/run/launcher_eval.h"
#include "cemrrl/run/launcher_monitor.h"
#include "cemrrl/run/proc_common.h"
#include "cemrrl/run/launcher_plan.h"
#include "cemrrl/run/launcher_process.h"
#include "cemrrl/run/launcher_summary.h"
#include "cemrrl/run/run_folder.h"

namespace cemrrl::run {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

volatile std::sig_atomic_t g_stop_signal = 0;
void OnStopSignal(int sig) { g_stop_signal = sig; }

// Installs SIGINT/SIGTERM handlers for the launcher's lifetime, restores the old ones after.
class StopSignals {
 public:
  StopSignals() {
    g_stop_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = &OnStopSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

// One line above the progress line (which redraws itself after).
void Event(const std::string& text) {
  std::fprintf(stderr, "%s%s\n", ::isatty(STDERR_FILENO) ? "\r\033[K" : "", text.c_str());
  std::fflush(stderr);
}

struct Slot {
  ChildSpec spec;
  ChildProcess proc;
  int restarts = 0;
  bool finished = false;          // exited cleanly on its own
  bool restart_pending = false;
  Clock::time_point restart_at;
  std::vector<pid_t> pids;        // every incarnation
  // Learners: the episodes the live incarnation started from (its --resume checkpoint), and
  // those its predecessors had ingested but no checkpoint kept (lost by their crashes).
  int64_t restored_episodes = 0;
  int64_t rolled_back = 0;
  int64_t rows_at_start = 0;  // the learner metrics rows read when it started
};

struct RunState {
  std::string command;  // launch or train: names us in error lines
  LaunchPlan plan;
  int max_restarts = 5;
  double max_seconds = 0;
  std::vector<Slot> learners, actors;
  std::unique_ptr<RunMonitor> monitor;
  std::string stop_reason;
  int exit_code = 0;
  bool stopping = false;
  int total_restarts = 0;
};

std::string LogPath(const RunState& s, const ChildSpec& c) {
  return s.plan.log_dir + "/" + c.name + ".log";
}

// <run_dir>/processes.txt, "name pid restarts" per line, rewritten at every (re)start so
// operators and tests can find the live children.
Status WriteProcessTable(const RunState& s) {
  std::string text;
  for (const std::vector<Slot>* group : {&s.learners, &s.actors}) {
    for (const Slot& x : *group) {
      if (x.pids.empty()) continue;
      text += x.spec.name + " " + std::to_string(x.pids.back()) + " " +
              std::to_string(x.restarts) + "\n";
    }
  }
  return WriteTextFile(s.plan.run_dir + "/processes.txt", text);
}

Status Start(RunState& s, Slot& slot) {
  if (!slot.spec.actor && s.monitor) slot.rows_at_start = s.monitor->totals().learner_rows;
  CEMRRL_ASSIGN_OR_RETURN(slot.proc, ChildProcess::Spawn(slot.spec.argv, s.plan.child_env,
                                                         LogPath(s, slot.spec)));
  slot.pids.push_back(slot.proc.pid());
  slot.restart_pending = false;
  return WriteProcessTable(s);
}

void StopRun(RunState& s, int code, const std::string& reason) {
  if (s.stopping) return;
  s.stopping = true;
  s.exit_code = code;
  s.stop_reason = reason;
}

std::string Describe(const Slot& slot, const ExitInfo& info) {
  return slot.spec.name + " (pid " + std::to_string(slot.pids.back()) + ") " + info.ToString();
}

// A crashed actor is restarted with the same id after a short back-off (the learner
// discards and counts its partial episode); exit 0 = it finished; exit 2 = bad config.
void OnActorExit(RunState& s, Slot& slot, const ExitInfo& info) {
  if (s.stopping) return;
  if (info.clean()) {
    slot.finished = true;
    return;
  }
  const std::string what = Describe(slot, info);
  if (!info.signaled && info.code == 2) {
    Event(what + ": bad configuration\n" + TailOfFile(LogPath(s, slot.spec), 8));
    return StopRun(s, 2, what);
  }
  if (slot.restarts >= s.max_restarts) {
    Event(what + " after " + std::to_string(slot.restarts) + " restarts: giving up\n" +
          TailOfFile(LogPath(s, slot.spec), 8));
    return StopRun(s, 1, what + ", restart limit reached");
  }
  ++slot.restarts;
  ++s.total_restarts;
  slot.restart_pending = true;
  slot.restart_at = Clock::now() + milliseconds(300);
  Event(what + ": restarting with the same id (restart " + std::to_string(slot.restarts) + "/" +
        std::to_string(s.max_restarts) + ")");
}

// The episodes the dead incarnation of `slot` had ingested: exactly, from the rows it
// appended to the learner metrics (flushed per episode), else from its last Status (~1 Hz,
// so an under-estimate).
int64_t EpisodesAtExit(RunState& s, const Slot& slot) {
  if (slot.spec.name != "learner-intrinsic" && !s.plan.learners.empty()) {
    (void)s.monitor->Poll(milliseconds(0));  // reads the rows it wrote last
    return slot.restored_episodes + s.monitor->totals().learner_rows - slot.rows_at_start;
  }
  const std::string role = "learner-intrinsic";
  for (const auto& [key, st] : s.monitor->statuses()) {
    if (st.role == role && st.pid == static_cast<uint32_t>(slot.pids.back())) {
      return slot.restored_episodes + static_cast<int64_t>(st.episodes);
    }
  }
  return slot.restored_episodes;
}

// The restart resumes from the newest checkpoint of the learner's parts in this run's
// folder (none yet: it starts afresh, and the actors take its version 0 as a new
// instance's). What the dead one ingested after that checkpoint is lost and counted.
void PlanLearnerRestart(RunState& s, Slot& slot) {
  const bool intrinsic = slot.spec.name != "learner-ac";
  const bool actor_critic = slot.spec.name != "learner-intrinsic";
  const int64_t at_exit = EpisodesAtExit(s, slot);
  std::vector<std::string>& argv = slot.spec.argv;
  if (auto it = std::find(argv.begin(), argv.end(), "--resume"); it != argv.end()) {
    argv.erase(it, std::min(it + 2, argv.end()));
  }
  slot.restored_episodes = 0;
  Result<std::string> file =
      learner::FindLearnerCheckpoint(s.plan.checkpoint_dir, intrinsic, actor_critic);
  Result<proto::Checkpoint> ck = file.ok() ? idl::ReadCheckpoint(*file)
                                           : Result<proto::Checkpoint>(file.status());
  if (ck.ok()) {
    argv.insert(argv.end(), {"--resume", *file});
    slot.restored_episodes = std::max<int64_t>(0, learner::CheckpointCounter(*ck, "episodes"));
  } else if (file.ok()) {
    Event(slot.spec.name + ": " + ck.status().message() + "; restarting it afresh");
  }
  const int64_t lost = std::max<int64_t>(0, at_exit - slot.restored_episodes);
  slot.rolled_back += lost;
  // The actors resend what the dead instance had not acknowledged: those rows come again.
  if (actor_critic && s.monitor) s.monitor->MarkRolledBack(slot.restored_episodes);
  Event(slot.spec.name + ": restarting from " +
        (ck.ok() ? *file + " (" + std::to_string(slot.restored_episodes) + " episodes)"
                 : std::string("scratch (no checkpoint yet)")) +
        "; " + std::to_string(lost) + " episode(s) ingested since are rolled back, to be " +
        "resent by the actors that still hold them (restart " +
        std::to_string(slot.restarts) + "/" + std::to_string(s.max_restarts) + ")");
}

// Learners hold the replay and the networks and run until the launcher stops them, so any
// other end (a crash, kill -9, or a SIGTERM from someone else) restarts them from their
// newest checkpoint, within --max-restarts; exit 2 (bad configuration, a diverged update)
// would only repeat and ends the run.
void OnLearnerExit(RunState& s, Slot& slot, const ExitInfo& info) {
  if (s.stopping) return;
  const std::string what = Describe(slot, info) + (info.clean() ? " before the run ended" : "");
  Event(what + "\n" + TailOfFile(LogPath(s, slot.spec), 8));
  if (!info.signaled && info.code == 2) return StopRun(s, 2, what);
  if (slot.restarts >= s.max_restarts) {
    return StopRun(s, 1, what + " after " + std::to_string(slot.restarts) +
                             " restarts: restart limit reached");
  }
  ++slot.restarts;
  ++s.total_restarts;
  PlanLearnerRestart(s, slot);
  slot.restart_pending = true;
  // Its DDS peers notice the dead participant only when its lease ends: wait that out, so
  // the new instance's run-id guard and the actors see one learner at a time.
  slot.restart_at = Clock::now() + milliseconds(500);
}

void Supervise(RunState& s) {
  for (Slot& l : s.learners) {
    if (std::optional<ExitInfo> info = l.proc.Poll()) OnLearnerExit(s, l, *info);
    if (l.restart_pending && !s.stopping && Clock::now() >= l.restart_at) {
      if (Status st = Start(s, l); !st.ok()) StopRun(s, 1, l.spec.name + ": " + st.message());
    }
  }
  bool all_done = !s.actors.empty();
  for (Slot& a : s.actors) {
    if (std::optional<ExitInfo> info = a.proc.Poll()) OnActorExit(s, a, *info);
    if (a.restart_pending && !s.stopping && Clock::now() >= a.restart_at) {
      if (Status st = Start(s, a); !st.ok()) StopRun(s, 1, a.spec.name + ": " + st.message());
    }
    all_done &= a.finished;
  }
  if (all_done) StopRun(s, 0, "every actor finished");
}

std::string ProgressText(const RunState& s) {
  const RunMonitor& m = *s.monitor;
  const MonitorTotals& t = m.totals();
  const double eps = m.episodes_per_s();
  const int64_t left = std::max<int64_t>(0, s.plan.episodes - t.episodes);
  const double success = t.last_success.empty() ? 0.0
      : 100.0 * std::accumulate(t.last_success.begin(), t.last_success.end(), 0) /
            static_cast<double>(t.last_success.size());
  const double lag = t.last_lag.empty() ? 0.0
      : std::accumulate(t.last_lag.begin(), t.last_lag.end(), 0.0) / t.last_lag.size();
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "%s: ep %lld/%lld | %s ep/s | %s steps/s | ETA %s | success(100) %.0f%% | "
                "policy v%llu | lag %.1f | rejects %llu | restarts %d",
                s.plan.run_id.c_str(), static_cast<long long>(t.episodes),
                static_cast<long long>(s.plan.episodes), FormatRate(eps).c_str(),
                FormatRate(m.steps_per_s()).c_str(),
                eps > 0 ? FormatDuration(left / eps).c_str() : "–", success,
                static_cast<unsigned long long>(t.newest_version), lag,
                static_cast<unsigned long long>(m.learner_rejects() + t.own_rejects.total()),
                s.total_restarts);
  return buf;
}

void CheckStopConditions(RunState& s) {
  if (g_stop_signal != 0) {
    StopRun(s, 0, std::string("stopped by ") + (g_stop_signal == SIGINT ? "SIGINT" : "SIGTERM"));
  } else if (s.monitor->totals().episodes >= s.plan.episodes) {
    StopRun(s, 0, "reached " + std::to_string(s.plan.episodes) + " episodes");
  } else if (s.max_seconds > 0 && s.monitor->elapsed_seconds() > s.max_seconds) {
    StopRun(s, 0, "time limit of " + std::to_string(s.max_seconds) + " s reached");
  }
}

// SIGTERM to every process of the group, then wait (SIGKILL after `grace`).
void StopGroup(std::vector<Slot>& group, milliseconds grace) {
  for (Slot& x : group) x.proc.Signal(SIGTERM);
  const Clock::time_point deadline = Clock::now() + grace;
  for (Slot& x : group) {
    if (!x.proc.running()) continue;
    const auto left = std::chrono::duration_cast<milliseconds>(deadline - Clock::now());
    const ExitInfo info = x.proc.StopWithin(std::max(left, milliseconds(0)));
    if (info.signaled && info.signal == SIGKILL) {
      Event(x.spec.name + " did not stop within " + std::to_string(grace.count()) + " ms: killed");
    }
  }
}

// Episodes the learner(s) of `role` ingested and dropped, summed over every incarnation;
// {-1, -1} when no such learner ever reported.
std::pair<int64_t, int64_t> LearnerEpisodes(const RunMonitor& m,
                                            const std::string& role = "learner-intrinsic") {
  int64_t ingested = 0, dropped = 0;
  bool seen = false;
  for (const auto& [key, st] : m.statuses()) {
    if (st.role != role) continue;
    seen = true;
    ingested += static_cast<int64_t>(st.episodes);
    dropped += static_cast<int64_t>(st.dropped_episodes);
  }
  return seen ? std::pair<int64_t, int64_t>{ingested, dropped} : std::pair<int64_t, int64_t>{-1, -1};
}

// Seconds each learner role has spent waiting for input (Status.wait_s), summed over its
// incarnations.
std::map<std::string, double> LearnerWaitSeconds(const RunMonitor& m) {
  std::map<std::string, double> wait;
  for (const auto& [key, st] : m.statuses()) {
    if (st.role == "learner-intrinsic" || st.role == "learner-ac") wait[st.role] += st.wait_s;
  }
  return wait;
}

// Whether every learner role of a live process (`live` pids) that has not yet accounted
// for `produced` episodes spent most of the `still` seconds since `then` waiting for input:
// then what it lacks is not on its way. A role that is scoring, updating or writing a
// checkpoint (seconds on a slow disk, no status meanwhile) is busy, and what it holds still
// comes; a drain that gave up on it lost those episodes (a loaded CI machine).
bool LearnersIdleSince(const RunMonitor& m, const std::map<std::string, double>& then,
                       double still, int64_t produced, const std::set<uint32_t>& live) {
  const std::map<std::string, double> now = LearnerWaitSeconds(m);
  for (const std::string role : {"learner-intrinsic", "learner-ac"}) {
    const std::pair<int64_t, int64_t> done = LearnerEpisodes(m, role);
    if (done.first < 0 || done.first + done.second >= produced) continue;
    bool alive = false;
    for (const auto& [key, st] : m.statuses()) alive |= st.role == role && live.count(st.pid) > 0;
    if (!alive) continue;  // a dead process holds nothing more
    const auto at = now.find(role), before = then.find(role);
    const double waited = (at == now.end() ? 0.0 : at->second) -
                          (before == then.end() ? 0.0 : before->second);
    if (waited < 0.5 * still - 1.0) return false;  // 1 s: a status period of slack
  }
  return true;
}

// After the actors stopped: lets the learners take what is still queued before they are
// told to stop, until every completed episode is ingested by the intrinsic learner and by
// the actor-critic learner behind it, whose trajectory queue can hold dozens of scored
// episodes when its updates are the slow part (or, when some were dropped — e.g. the
// partial episode of a killed actor also counts there — until the counters settle for 2 s).
// It waits up to `limit` while the counts move or a learner role with episodes still to
// come is busy (LearnersIdleSince). Learners on another host (--learners none) are only
// watched for a few seconds, so the summary holds their (~1 Hz) counters of the last
// episodes.
void DrainLearners(RunState& s, milliseconds limit) {
  bool any_running = false;
  for (const Slot& l : s.learners) any_running |= l.proc.running();
  if (!any_running && !s.learners.empty()) return;
  if (s.learners.empty()) limit = std::min(limit, milliseconds(3000));
  const Clock::time_point deadline = Clock::now() + limit;
  // Every actor finished its share without a restart: the launch produced exactly
  // plan.episodes, even while the last EpisodeStats are still on their way to the monitor
  // (without this the drain could end one episode early and the learners be stopped before
  // ingesting it).
  bool all_finished = !s.actors.empty() && s.total_restarts == 0;
  for (const Slot& a : s.actors) all_finished &= a.finished;
  const int64_t finished_share = all_finished ? s.plan.episodes : 0;
  // The slower of the two roles (a role that never reported does not hold anything back).
  const auto counts = [&] {
    std::pair<int64_t, int64_t> in = LearnerEpisodes(*s.monitor);
    const std::pair<int64_t, int64_t> ac = LearnerEpisodes(*s.monitor, "learner-ac");
    if (in.first < 0 || (ac.first >= 0 && ac.first + ac.second < in.first + in.second)) in = ac;
    return std::pair<int64_t, int64_t>{std::max<int64_t>(0, in.first), std::max<int64_t>(0, in.second)};
  };
  std::pair<int64_t, int64_t> last = counts();
  Clock::time_point last_change = Clock::now();
  std::map<std::string, double> wait_at_change = LearnerWaitSeconds(*s.monitor);
  while (Clock::now() < deadline) {
    (void)s.monitor->Poll(milliseconds(100));
    const std::pair<int64_t, int64_t> now = counts();
    const int64_t produced = std::max(s.monitor->totals().episodes, finished_share);
    if (now.first >= produced) break;
    if (now != last) {
      last_change = Clock::now();
      wait_at_change = LearnerWaitSeconds(*s.monitor);
    }
    last = now;
    const double still = std::chrono::duration<double>(Clock::now() - last_change).count();
    if (now.first + now.second >= produced && still > 2.0) break;
    bool running = s.learners.empty();
    std::set<uint32_t> live;
    for (Slot& l : s.learners) {
      const bool up = !l.proc.Poll().has_value() && l.proc.running();
      running |= up;
      if (up && !l.pids.empty()) live.insert(static_cast<uint32_t>(l.pids.back()));
    }
    if (!running) break;
    // Nothing moved for 5 s (statuses are ~1 Hz) and the live learners only waited for
    // input: what is missing is not coming.
    if (still > 5.0 && LearnersIdleSince(*s.monitor, wait_at_change, still, produced, live)) break;
  }
}

// Actors first (no new experience), then the learners (they write their final checkpoint).
// The monitor keeps draining meanwhile so late EpisodeStats / Status still count.
void StopChildren(RunState& s) {
  // Actors linger until the learner acknowledged what they wrote (actor_process.cc), which
  // a loaded learner may take seconds for: a SIGKILL then would lose those episodes.
  StopGroup(s.actors, milliseconds(30000));
  DrainLearners(s, milliseconds(180000));
  StopGroup(s.learners, milliseconds(30000));
  // The learners' last Status (sent as they stop) can arrive late on a loaded machine: keep
  // polling until their counters have been still for 0.5 s (3 s at most), so the summary's
  // accounting holds their final figures rather than the ones of a second before.
  std::pair<int64_t, int64_t> last = LearnerEpisodes(*s.monitor);
  Clock::time_point changed = Clock::now();
  const Clock::time_point until = changed + milliseconds(3000);
  while (Clock::now() < until && Clock::now() - changed < milliseconds(500)) {
    (void)s.monitor->Poll(milliseconds(100));
    const std::pair<int64_t, int64_t> now = LearnerEpisodes(*s.monitor);
    if (now != last) {
      last = now;
      changed = Clock::now();
    }
  }
}

idl::ExpectedLayout MonitorLayout(const LaunchPlan& p) {
  idl::ExpectedLayout layout;
  layout.run_id = p.run_id;
  // Every host's actors publish EpisodeStats on this run id; the per-actor totals are keyed
  // by actor_id, so ids beyond the run's range are refused.
  layout.num_actors = static_cast<uint32_t>(p.cluster_actors);
  layout.envs_per_actor = static_cast<uint32_t>(p.config.distributed().envs_per_actor());
  Result<learner::TrainOptions> train = learner::MakeTrainOptions(p.config);
  if (train.ok()) {
    layout.max_steps = static_cast<uint32_t>(std::max(0, train->world.max_steps));
    const nn::Policy probe(train->actor);
    layout.architectures = {probe.fingerprint()};
    layout.param_counts.assign(nn::kRobots, probe.values().size());
  }
  return layout;
}

// Waits (up to `timeout`, or until the process died) for the first Status of every role in
// `roles` from process `pid`.
void WaitForRoles(RunState& s, Slot& slot, const std::vector<std::string>& roles,
                  milliseconds timeout) {
  const Clock::time_point deadline = Clock::now() + timeout;
  const pid_t pid = slot.pids.back();
  while (Clock::now() < deadline && g_stop_signal == 0) {
    (void)s.monitor->Poll(milliseconds(50));
    size_t seen = 0;
    for (const std::string& r : roles) seen += s.monitor->statuses().count({r, static_cast<uint32_t>(pid)});
    if (seen == roles.size()) return;
    if (std::optional<ExitInfo> info = slot.proc.Poll()) return OnLearnerExit(s, slot, *info);
  }
}

// Staggered start: each learner is up (its Status arrived) before the next process starts,
// downstream first, so no writer publishes before its reader's process exists (a precaution:
// with unicast discovery a late-bound participant may otherwise only be found at Cyclone's
// next periodic SPDP, 30 s by default). Costs ~1 s per learner process.
Status StartAll(RunState& s) {
  for (const ChildSpec& c : s.plan.learners) {
    Slot& l = s.learners.emplace_back();
    l.spec = c;
    l.restored_episodes = s.plan.episodes_restored;
  }
  for (const ChildSpec& c : s.plan.actors) s.actors.emplace_back().spec = c;
  // Downstream first: the actor-critic reader exists before the intrinsic writer.
  std::sort(s.learners.begin(), s.learners.end(), [](const Slot& a, const Slot& b) {
    return (a.spec.name == "learner-ac") > (b.spec.name == "learner-ac");
  });
  for (Slot& l : s.learners) {
    CEMRRL_RETURN_IF_ERROR(Start(s, l));
    const std::vector<std::string> roles =
        l.spec.name == "learner-both" ? std::vector<std::string>{"learner-intrinsic", "learner-ac"}
                                      : std::vector<std::string>{l.spec.name};
    WaitForRoles(s, l, roles, milliseconds(15000));
    if (s.stopping) return OkStatus();
  }
  for (Slot& a : s.actors) CEMRRL_RETURN_IF_ERROR(Start(s, a));
  return OkStatus();
}

void MainLoop(RunState& s) {
  ProgressLine progress;
  while (!s.stopping) {
    if (Status st = s.monitor->Poll(milliseconds(100)); !st.ok()) {
      StopRun(s, 1, "monitor: " + st.message());
      break;
    }
    Supervise(s);
    CheckStopConditions(s);
    progress.Update(ProgressText(s));
  }
  progress.Update(ProgressText(s) + " | stopping: " + s.stop_reason, true);
  StopChildren(s);
  progress.Update(ProgressText(s), true);
  progress.Finish();
}

std::vector<ProcessRecord> Processes(const RunState& s) {
  std::vector<ProcessRecord> processes;
  for (const std::vector<Slot>* group : {&s.learners, &s.actors}) {
    for (const Slot& x : *group) processes.push_back({x.spec.name, x.pids, x.restarts, x.rolled_back});
  }
  return processes;
}

// Faithful mode promises that every finished episode is learned from: a run that lost
// any, even one that reached its budget, ends with exit 3 and says how many and where.
// Throughput mode drops a learner's backlog by design: counted in the summary, no error.
void CheckNothingLost(RunState& s) {
  const std::string loss = DescribeLoss(AccountEpisodes(s.monitor->totals(), Processes(s)));
  if (loss.empty()) return;
  if (s.plan.config.distributed().mode() == proto::DistributedConfig::THROUGHPUT) {
    Event("throughput mode: " + loss);
    return;
  }
  Event("data lost: " + loss + " (summary.txt: stream.*)");
  if (s.exit_code == 0) {
    s.exit_code = 3;
    s.stop_reason += "; data lost";
  }
}

Status Summarize(const RunState& s) {
  return WriteRunSummary(s.plan, *s.monitor, Processes(s), s.stop_reason, s.exit_code);
}

int FinalEvaluation(const RunState& s) {
  return EvaluateIntoRunFolder(s.plan.config, s.plan.checkpoint_dir, s.monitor->latest_weights(),
                               s.plan.eval_episodes, s.plan.run_dir, s.command);
}

}  // namespace

int RunDistributedTrain(const LaunchOptions& options) {
  Result<LaunchPlan> plan = MakeLaunchPlan(options);
  if (!plan.ok()) return ReportError(options.command, plan.status());
  RunState s;
  s.command = options.command;
  s.plan = std::move(*plan);
  s.max_restarts = options.max_restarts;
  s.max_seconds = options.max_seconds;
  if (Status st = PrepareRunDir(s.plan); !st.ok()) return ReportError(s.command, st);
  MonitorOptions mo;
  mo.run_id = s.plan.run_id;
  mo.domain_id = s.plan.domain_id;
  mo.dds_config = s.plan.dds_config;
  mo.run_dir = s.plan.run_dir;
  // The actor-critic learner's rows are joined when it runs here (not --learners none).
  if (!s.plan.learners.empty()) mo.learner_metrics = s.plan.run_dir + "/learner_metrics.csv";
  mo.first_episode = s.plan.episodes_restored;
  mo.layout = MonitorLayout(s.plan);
  mo.security = {s.plan.security_dir, "monitor", s.plan.config.distributed().security().encrypt()};
  mo.conflicts = [&s](const idl::StatusMsg& st) {
    if (!s.plan.learners.empty() && st.role.rfind("learner", 0) == 0) return true;
    for (const ChildSpec& a : s.plan.actors) {
      if (st.role == "actor" && st.process_id == a.name) return true;
    }
    return false;
  };
  // Discovery of a live run: ~0.1 s on loopback, longer behind the security handshake.
  mo.guard_quiet = std::chrono::milliseconds(mo.security.enabled() ? 1500 : 500);
  Result<std::unique_ptr<RunMonitor>> monitor = RunMonitor::Create(mo);
  if (!monitor.ok()) return ReportError(s.command, monitor.status());
  s.monitor = std::move(*monitor);
  s.plan.child_env.push_back(std::string(kMonitorParticipantEnv) + "=" +
                             s.monitor->participant_guid());
  Event("run " + s.plan.run_id + ": " + std::to_string(s.plan.learners.size()) + " learner and " +
        std::to_string(s.plan.actors.size()) + " actor processes, DDS domain " +
        std::to_string(s.plan.domain_id) + " (" + s.plan.dds_config + "), files in " +
        s.plan.run_dir);
  const StopSignals signals;
  if (Status st = StartAll(s); !st.ok()) StopRun(s, 1, "starting processes: " + st.message());
  MainLoop(s);
  Event("run " + s.plan.run_id + " ended: " + s.stop_reason);
  s.monitor->FinishMetrics();
  CheckNothingLost(s);
  if (Status st = Summarize(s); !st.ok()) {
    Event("summary not written: " + st.message());
    if (s.exit_code == 0) s.exit_code = 1;
  }
  const int eval_rc = s.exit_code == 0 ? FinalEvaluation(s) : 0;
  return s.exit_code != 0 ? s.exit_code : eval_rc;
}

}  // namespace cemrrl::run
