// The actor process's DDS endpoints (private to cemrrl_actor_process).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "cemrrl/run/actor_process.h"
#include "cemrrl/idl/endpoints.h"
#include "cemrrl/idl/participant.h"
#include "cemrrl/idl/validate.h"
#include "cemrrl/nn/experience.h"

namespace cemrrl::run {

struct ActorTransport {
  // Endpoints on options.run_id; weights validated against the policy layout.
  static Result<ActorTransport> Create(const ActorProcessOptions& options, int obs_dim,
                                       int joint_dim, uint64_t fingerprint, size_t params);

  // Takes every pending weights message (waiting up to `timeout` for the first); returns
  // the newest valid one in *out (version > *have) and true, else false. The actor follows
  // one learner instance (PolicyWeightsMsg::instance) at a time: weights of another instance
  // are held back while the followed one is alive (its Status or weights seen within
  // kLearnerDeadAfterS) and taken once it is gone, whatever their version: a learner
  // restarted without --resume counts from 0 again, and the lag bound restarts from it.
  // Weights without an instance (0) keep the older rule: a version below the last one seen
  // means a new learner.
  Result<bool> PollWeights(std::chrono::milliseconds timeout, int64_t have,
                           nn::PolicyWeights* out);
  // Reads cemrrl/status: the actor-critic learner's newest version and ingested episodes,
  // and every actor's produced episodes (a restarted learner, new pid, rebases the count).
  void PollStatus();
  // Episodes produced by all actors (ours: `own_episodes`, the others' from their status)
  // since the learner started that it has not ingested (it reports `ingested`) nor that a
  // learner reported dropped (those never arrive). Never negative.
  int64_t EpisodesInFlight(const std::string& own_id, int64_t own_episodes,
                           int64_t ingested) const;
  // Seconds since the last actor-critic learner status arrived (infinity: none yet).
  // Status is periodic: an old one says nothing about what the learner holds now.
  double LearnerStatusAge() const;
  // Writes, retrying while the reliable writer is blocked by a full reader (back-pressure
  // from a faithful learner) until `stop`; *stalls counts the retries. `faithful` adds:
  // - it first waits while no learner reads transitions: a write to nobody succeeds and is
  //   lost, so a dead, restarting or stalled (past its lease) learner pauses the actors
  //   instead of letting them play on;
  // - the message is retained until acknowledged (below), and whatever is retained is
  //   written again first when a learner came back (ResendIfDue).
  Status WriteTransition(const idl::TransitionMsg& msg, const std::atomic<bool>& stop,
                         int64_t* stalls, bool faithful);

  // Resends. DDS reliability ends with a reader: what sat in a crashed learner's queues, or
  // was unacknowledged when a stalled one's lease ran out, is gone, and so is what a crashed
  // learner ingested after its last checkpoint. So a faithful actor keeps each env's
  // episodes until the actor-critic learner's status says its newest written checkpoint
  // holds them (StatusMsg::acked), and writes them again, in order and from step 0, when a
  // new learner instance appears or its transition reader comes back; the learner refuses
  // what it already holds.
  // - Unacknowledged(env): finished episodes the learner does not hold yet. Reaching
  //   `window` (0: nothing kept) holds that env: this is the back-pressure.
  // - Held but not yet checkpointed: kept too, up to kKeepPerWindow · window finished
  //   episodes per env; beyond that the oldest are let go (unprotected_episodes counts
  //   them): a crash then loses them, and the launcher's accounting says so.
  void SetResendWindow(int window, int envs);
  size_t Unacknowledged(int env) const;
  size_t UnacknowledgedTotal() const;  // over every env
  // If a transition reader matched since the last look (a new learner instance, or the
  // same one back after its lease ran out): every env's retained episodes, oldest first,
  // the open one last. A new reader is the trigger, not a new instance's weights or
  // status: those may come before its reader, and a resend before it would go to nobody.
  // A resend cut short by `stop` stays due: the next call starts it again (the learner
  // refuses the episodes it already took). `deadline`: give up (kUnavailable) past it, even
  // unstopped (at exit: Linger).
  Status ResendIfDue(const std::atomic<bool>& stop, int64_t* stalls,
                     std::chrono::steady_clock::time_point deadline =
                         std::chrono::steady_clock::time_point::max());

  idl::Participant participant;
  idl::Topic<idl::TransitionMsg> transition_topic;
  idl::Topic<idl::PolicyWeightsMsg> weights_topic;
  idl::Topic<idl::EpisodeStatsMsg> stats_topic;
  idl::Topic<idl::StatusMsg> status_topic;
  idl::Writer<idl::TransitionMsg> transitions;
  idl::Writer<idl::EpisodeStatsMsg> stats;
  idl::Writer<idl::StatusMsg> status;
  idl::Reader<idl::PolicyWeightsMsg> weights;
  idl::Reader<idl::StatusMsg> learner_status;
  idl::Validator validator;
  std::vector<idl::PolicyWeightsMsg> weights_batch{};
  std::vector<idl::StatusMsg> status_batch{};
  int64_t learner_version = -1;
  int64_t learner_episodes = -1;
  uint32_t learner_pid = 0;
  std::map<std::string, int64_t> actor_episodes{};  // process id -> episodes (status)
  int64_t actor_baseline = 0;                     // all actors' episodes at learner start
  std::map<std::string, int64_t> learner_dropped{};  // role/process id -> dropped episodes
  std::chrono::steady_clock::time_point learner_seen{};  // last learner-ac status, if any
  int64_t weights_seen = -1;           // newest version received on the weights topic
  int64_t version_base = -1;           // first version taken from this learner instance
  std::set<uint32_t> retired_pids{};     // earlier learner-ac instances: late statuses ignored
  // The learner instance whose weights we take, when it was last heard of, and the newest
  // weights of another instance held back while it lives.
  static constexpr double kLearnerDeadAfterS = 3.0;  // 3 missed 1 Hz statuses
  std::optional<uint64_t> followed{};
  std::chrono::steady_clock::time_point followed_seen{};
  std::optional<idl::PolicyWeightsMsg> held{};
  std::set<uint64_t> warned_instances{};
  bool FollowedAlive() const;
  void HoldForReader(const std::atomic<bool>& stop);
  double held_s = 0;  // seconds HoldForReader waited

  uint32_t actor_id = 0;
  uint64_t actor_instance = 0;  // random, nonzero: TransitionMsg::actor_instance
  int64_t resent_episodes = 0, resent_steps = 0;

  struct RetainedEpisode {
    uint64_t episode = 0;
    bool finished = false;
    std::vector<idl::TransitionMsg> steps;
  };
  // Per env: when the learner last acknowledged a newer episode of it. A live learner that
  // takes none of an env's unacknowledged episodes for kGapResendAfterS has a gap in that
  // stream (episodes lost in transit while its reader never went away from our side: a
  // learner stalled past its lease drops what sat in its queue), and it refuses what follows
  // a gap, so ResendIfDue writes the retained episodes again.
  static constexpr double kGapResendAfterS = 10.0;
  std::vector<std::chrono::steady_clock::time_point> ack_progress{};
  void Retain(const idl::TransitionMsg& msg);
  void Acknowledge(uint32_t env, uint64_t held, uint64_t checkpointed_plus_one);
  Status WriteWithBackpressure(const idl::TransitionMsg& msg, const std::atomic<bool>& stop,
                               int64_t* stalls,
                               std::chrono::steady_clock::time_point deadline =
                                   std::chrono::steady_clock::time_point::max());
  int resend_window_episodes = 0;
  std::vector<std::deque<RetainedEpisode>> retained{};  // [env]
  uint64_t readers_matched = 0;  // ReadersEverMatched at the last look (0: none yet)
  // A reader came and its resend has not been written whole yet: a stop (or the deadline)
  // that cut it short leaves it due, so the exit's Linger writes it again from the start.
  bool resend_due = false;
  static constexpr int kKeepPerWindow = 4;
  std::vector<std::optional<uint64_t>> held_acked{};  // [env] newest episode the learner holds
  int64_t unprotected_episodes = 0;  // let go held but not checkpointed (see above)
};

}  // namespace cemrrl::run
