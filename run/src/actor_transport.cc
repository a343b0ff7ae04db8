#include "actor_transport.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <limits>
#include <random>

#include "cemrrl/idl/bridge.h"

namespace cemrrl::run {

Result<ActorTransport> ActorTransport::Create(const ActorProcessOptions& o, int obs_dim,
                                              int joint_dim, uint64_t fingerprint,
                                              size_t params) {
  idl::ExpectedLayout layout;
  layout.run_id = o.run_id;
  layout.num_robots = nn::kRobots;
  layout.obs_dim = static_cast<uint32_t>(obs_dim);
  layout.joint_obs_dim = static_cast<uint32_t>(joint_dim);
  layout.action_dim = nn::kActionDim;
  layout.architectures = {fingerprint};
  layout.param_counts.assign(nn::kRobots, params);

  CEMRRL_ASSIGN_OR_RETURN(idl::Participant p,
                          idl::Participant::Create({o.domain_id, o.dds_config, o.security}));
  CEMRRL_ASSIGN_OR_RETURN(auto tt, idl::Topic<idl::TransitionMsg>::Create(p));
  CEMRRL_ASSIGN_OR_RETURN(auto wt, idl::Topic<idl::PolicyWeightsMsg>::Create(p));
  CEMRRL_ASSIGN_OR_RETURN(auto st, idl::Topic<idl::EpisodeStatsMsg>::Create(p));
  CEMRRL_ASSIGN_OR_RETURN(auto ut, idl::Topic<idl::StatusMsg>::Create(p));
  idl::EndpointOptions tx;
  // Unacknowledged samples this writer may hold. Small, so the back-pressure window is the
  // learner's reader queue (distributed.transition_queue_depth), not reader + writer.
  tx.max_samples = std::min<int32_t>(o.transition_depth > 0 ? o.transition_depth : 1024, 1024);
  tx.batch_writes = true;  // flushed once per round of env steps and before every wait
  CEMRRL_ASSIGN_OR_RETURN(auto tw, idl::Writer<idl::TransitionMsg>::Create(p, tt, o.run_id, tx));
  CEMRRL_ASSIGN_OR_RETURN(auto sw, idl::Writer<idl::EpisodeStatsMsg>::Create(p, st, o.run_id));
  CEMRRL_ASSIGN_OR_RETURN(auto uw, idl::Writer<idl::StatusMsg>::Create(p, ut, o.run_id));
  CEMRRL_ASSIGN_OR_RETURN(auto wr, idl::Reader<idl::PolicyWeightsMsg>::Create(p, wt, o.run_id));
  CEMRRL_ASSIGN_OR_RETURN(auto ur, idl::Reader<idl::StatusMsg>::Create(p, ut, o.run_id));
  return ActorTransport{.participant = std::move(p),
                        .transition_topic = std::move(tt),
                        .weights_topic = std::move(wt),
                        .stats_topic = std::move(st),
                        .status_topic = std::move(ut),
                        .transitions = std::move(tw),
                        .stats = std::move(sw),
                        .status = std::move(uw),
                        .weights = std::move(wr),
                        .learner_status = std::move(ur),
                        .validator = idl::Validator(std::move(layout))};
}

void ActorTransport::SetResendWindow(int window, int envs) {
  resend_window_episodes = std::max(0, window);
  retained.assign(static_cast<size_t>(std::max(0, envs)), {});
  held_acked.assign(retained.size(), std::nullopt);
  ack_progress.assign(retained.size(), std::chrono::steady_clock::now());
  std::random_device entropy;
  while (actor_instance == 0) actor_instance = (uint64_t{entropy()} << 32) | entropy();
}

size_t ActorTransport::Unacknowledged(int env) const {
  if (env < 0 || static_cast<size_t>(env) >= retained.size()) return 0;
  const std::deque<RetainedEpisode>& q = retained[static_cast<size_t>(env)];
  const std::optional<uint64_t>& held = held_acked[static_cast<size_t>(env)];
  size_t n = 0;
  for (auto e = q.rbegin(); e != q.rend() && !(held && e->episode <= *held); ++e) n += e->finished;
  return n;
}

size_t ActorTransport::UnacknowledgedTotal() const {
  size_t n = 0;
  for (size_t env = 0; env < retained.size(); ++env) n += Unacknowledged(static_cast<int>(env));
  return n;
}

void ActorTransport::Retain(const idl::TransitionMsg& msg) {
  if (resend_window_episodes == 0 || msg.env_id >= retained.size()) return;
  std::deque<RetainedEpisode>& q = retained[msg.env_id];
  if (msg.step.t == 0 || q.empty() || q.back().finished) q.push_back({msg.episode_id, false, {}});
  q.back().steps.push_back(msg);
  q.back().finished = msg.step.last();
  const std::optional<uint64_t>& held = held_acked[msg.env_id];
  const size_t keep = static_cast<size_t>(kKeepPerWindow) * static_cast<size_t>(resend_window_episodes);
  while (q.size() > keep + 1 && q.front().finished && held && q.front().episode <= *held) {
    if (unprotected_episodes++ == 0) {
      spdlog::warn("env {}: more than {} episodes the learner holds but has not checkpointed; "
                   "the oldest are no longer kept for a resend (checkpoint more often, or "
                   "raise distributed.resend_window_episodes)",
                   msg.env_id, keep);
    }
    q.pop_front();
  }
}

void ActorTransport::Acknowledge(uint32_t env, uint64_t held, uint64_t checkpointed_plus_one) {
  if (env >= retained.size()) return;
  if (!held_acked[env] || held != *held_acked[env]) ack_progress[env] = std::chrono::steady_clock::now();
  held_acked[env] = held;  // a restarted learner holds less than its predecessor did
  std::deque<RetainedEpisode>& q = retained[env];
  while (checkpointed_plus_one > 0 && !q.empty() && q.front().finished &&
         q.front().episode < checkpointed_plus_one) {
    q.pop_front();
  }
}

Status ActorTransport::WriteWithBackpressure(const idl::TransitionMsg& msg,
                                             const std::atomic<bool>& stop, int64_t* stalls,
                                             std::chrono::steady_clock::time_point deadline) {
  for (;;) {
    Status st = transitions.Write(msg);
    if (st.ok() || st.code() != ErrorCode::kUnavailable) return st;
    // The learner's reader is full: faithful back-pressure. Keep the sample, retry.
    if (++*stalls == 1) spdlog::info("transition writer blocked by a full learner queue");
    if (stop.load()) return OkStatus();
    if (std::chrono::steady_clock::now() >= deadline) return st;
  }
}

Status ActorTransport::ResendIfDue(const std::atomic<bool>& stop, int64_t* stalls,
                                   std::chrono::steady_clock::time_point deadline) {
  if (resend_window_episodes == 0) return OkStatus();
  Result<uint64_t> matched = transitions.ReadersEverMatched();
  if (matched.ok() && *matched > readers_matched) {
    // The learner we started with has nothing to be resent.
    resend_due |= readers_matched != 0;
    readers_matched = *matched;
  }
  if (!resend_due && LearnerStatusAge() < kLearnerDeadAfterS) {
    const auto now = std::chrono::steady_clock::now();
    for (size_t env = 0; env < retained.size(); ++env) {
      const double quiet = std::chrono::duration<double>(now - ack_progress[env]).count();
      if (quiet > kGapResendAfterS && Unacknowledged(static_cast<int>(env)) > 0) {
        spdlog::info("env {}: the learner is alive but has taken none of its {} unacknowledged "
                     "episode(s) for {:.0f} s (lost in transit): writing them again",
                     env, Unacknowledged(static_cast<int>(env)), quiet);
        resend_due = true;
        ack_progress[env] = now;  // at most one resend per period
      }
    }
  }
  if (!resend_due) return OkStatus();
  int64_t episodes = 0, steps = 0;
  for (const std::deque<RetainedEpisode>& q : retained) {
    for (const RetainedEpisode& e : q) {
      for (const idl::TransitionMsg& msg : e.steps) {
        CEMRRL_RETURN_IF_ERROR(WriteWithBackpressure(msg, stop, stalls, deadline));
        if (stop.load()) return OkStatus();
        ++steps;
      }
      episodes += e.finished;
    }
  }
  transitions.Flush();
  resend_due = false;
  resent_episodes += episodes;
  resent_steps += steps;
  spdlog::info("resent {} unacknowledged episode(s) and the open one's steps ({} steps) to "
               "the learner",
               episodes, steps);
  return OkStatus();
}

bool ActorTransport::FollowedAlive() const {
  return followed.has_value() &&
         std::chrono::duration<double>(std::chrono::steady_clock::now() - followed_seen).count() <
             kLearnerDeadAfterS;
}

Result<bool> ActorTransport::PollWeights(std::chrono::milliseconds timeout, int64_t have,
                                         nn::PolicyWeights* out) {
  const bool held_due = held.has_value() && !FollowedAlive();
  CEMRRL_ASSIGN_OR_RETURN(size_t n, weights.Take(&weights_batch, 8,
                                                 held_due ? std::chrono::milliseconds(0) : timeout));
  if (n == 0 && !held_due) return false;
  validator.DropInvalid(&weights_batch);
  const idl::PolicyWeightsMsg* best = nullptr;
  const bool first = weights_seen < 0;
  bool restarted = false;
  // The followed instance is gone: its successor's newest weights, as if they came now.
  if (held_due) {
    weights_batch.insert(weights_batch.begin(), std::move(*held));
    held.reset();
  }
  for (const idl::PolicyWeightsMsg& m : weights_batch) {
    const int64_t v = static_cast<int64_t>(m.version);
    if (followed && m.instance != *followed) {
      if (FollowedAlive()) {
        if (warned_instances.insert(m.instance).second) {
          spdlog::warn("policy weights v{} from learner instance {:016x} ignored: the learner "
                       "instance {:016x} this actor follows is alive (a second learner with "
                       "run id '{}'?)",
                       m.version, m.instance, *followed, m.run_id);
        }
        held = m;
        continue;
      }
      restarted = true;  // the followed instance is gone: this one speaks for the learner
      followed = m.instance;
      best = &m;
    } else if (v < weights_seen && m.instance == 0) {
      restarted = true;  // no instance ids: a lower version can only be a new learner
      best = &m;
    } else if (v > (best ? static_cast<int64_t>(best->version) : have)) {
      best = &m;
    }
    if (!followed) followed = m.instance;
    if (m.instance == *followed) followed_seen = std::chrono::steady_clock::now();
    weights_seen = v;
  }
  if (best == nullptr) return false;
  *out = idl::FromWeightsMsg(*best);
  if (first || restarted) version_base = out->version;  // > 0: a resumed learner
  if (restarted) {
    spdlog::info("policy weights v{} (v{} before) from a new learner instance {:016x}; taking them",
                 out->version, have, best->instance);
    learner_version = out->version;  // the old instance's versions no longer bound the lag
  }
  learner_version = std::max(learner_version, out->version);
  return true;
}

void ActorTransport::PollStatus() {
  Result<size_t> n = learner_status.Take(&status_batch, 64, std::chrono::milliseconds(0));
  if (!n.ok()) return;
  validator.DropInvalid(&status_batch);
  for (const idl::StatusMsg& s : status_batch) {
    if (s.role == "actor") {
      actor_episodes[s.process_id] = static_cast<int64_t>(s.episodes);
      continue;
    }
    // Episodes a learner dropped (assembly order, backlog) never reach the actor-critic.
    if (s.role == "learner-intrinsic" || s.role == "learner-ac") {
      learner_dropped[s.role + "/" + s.process_id] = static_cast<int64_t>(s.dropped_episodes);
    }
    if (s.role == "learner-ac" && followed && s.instance == *followed) {
      followed_seen = std::chrono::steady_clock::now();
    }
    if (s.role != "learner-ac" || retired_pids.count(s.pid) != 0) continue;
    // A second live learner's counters must not replace those of the one we follow.
    if (followed && s.instance != *followed && FollowedAlive()) continue;
    if (s.pid != learner_pid && learner_pid != 0) {
      // A new instance (restarted, with or without --resume) speaks for the learner now.
      retired_pids.insert(learner_pid);
      learner_version = static_cast<int64_t>(s.policy_version);
    }
    learner_version = std::max(learner_version, static_cast<int64_t>(s.policy_version));
    if (s.pid != learner_pid) {
      // A restarted learner counts from 0: episodes before it will never reach it. The
      // first learner started before the actors (launcher), so nothing predates it; the
      // actors' counts here are stale (~1 Hz), so never let the baseline go negative,
      // which would count phantom episodes in flight for the rest of the run.
      const bool restart = learner_pid != 0;
      learner_pid = s.pid;
      actor_baseline = 0;
      if (restart) {
        for (const auto& [id, e] : actor_episodes) actor_baseline += e;
        actor_baseline = std::max<int64_t>(0, actor_baseline - static_cast<int64_t>(s.episodes));
      }
    }
    learner_episodes = static_cast<int64_t>(s.episodes);
    learner_seen = std::chrono::steady_clock::now();
    for (size_t i = 0; i + idl::kAckFields <= s.acked.size(); i += idl::kAckFields) {
      if (s.acked[i] == actor_id && s.acked[i + 2] == actor_instance) {
        Acknowledge(static_cast<uint32_t>(s.acked[i + 1]), s.acked[i + 3], s.acked[i + 4]);
      }
    }
  }
}

int64_t ActorTransport::EpisodesInFlight(const std::string& own_id, int64_t own_episodes,
                                         int64_t ingested) const {
  int64_t produced = own_episodes;
  for (const auto& [id, e] : actor_episodes) produced += id == own_id ? 0 : e;
  int64_t dropped = 0;
  for (const auto& [id, d] : learner_dropped) dropped += d;
  return std::max<int64_t>(0, produced - actor_baseline - ingested - dropped);
}

double ActorTransport::LearnerStatusAge() const {
  if (learner_pid == 0) return std::numeric_limits<double>::infinity();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - learner_seen).count();
}

void ActorTransport::HoldForReader(const std::atomic<bool>& stop) {
  Result<int> readers = transitions.MatchedReaders();
  if (!readers.ok() || *readers > 0) return;
  spdlog::warn("no transition reader (the learner is down, restarting or stalled): holding "
               "the episode until one is back");
  const auto t0 = std::chrono::steady_clock::now();
  while (!stop.load() && !transitions.WaitForReaders(1, std::chrono::milliseconds(100)).ok()) {
  }
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  held_s += waited;
  if (!stop.load()) spdlog::info("a transition reader is back after {:.1f} s", waited);
}

Status ActorTransport::WriteTransition(const idl::TransitionMsg& msg,
                                       const std::atomic<bool>& stop, int64_t* stalls,
                                       bool faithful) {
  if (!faithful) return WriteWithBackpressure(msg, stop, stalls);
  HoldForReader(stop);
  CEMRRL_RETURN_IF_ERROR(ResendIfDue(stop, stalls));
  CEMRRL_RETURN_IF_ERROR(WriteWithBackpressure(msg, stop, stalls));
  Retain(msg);
  return OkStatus();
}

}  // namespace cemrrl::run
