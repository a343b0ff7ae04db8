// Orders transitions of each (actor, env) stream into whole episodes for the intrinsic
// learner, which must see one episode at a time, steps 0, 1, 2, ... A missing or
// out-of-order step drops the episode (counted): its episodic matrix C_t would be wrong.
// An actor that resends (a learner came back, actor_transport.h) starts again at step 0 of
// an episode no newer than the open one: the open one is replaced, not counted as dropped.
// Memory is bounded: at most max_streams streams ever get state (the Validator refuses ids
// outside the run's range before they arrive here; the cap holds even without it), and an
// open episode grows one step per step index, which the Validator bounds by max_steps.
#pragma once

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "cemrrl/idl/messages.h"
#include "cemrrl/nn/experience.h"

namespace cemrrl::run {

struct AssembledEpisode {
  std::vector<nn::StepInfo> infos;  // [t]
  std::vector<nn::Step> steps;      // [t], next_obs filled (bridge FillNextObs)
  uint64_t actor_instance = 0;      // TransitionMsg::actor_instance of its steps
};

struct AssemblerCounters {
  int64_t episodes = 0;          // completed
  int64_t dropped_episodes = 0;  // a step missing / out of order / a restart mid-episode
  int64_t resent_restarts = 0;   // an open episode replaced by its actor's resend (not lost)
  int64_t dropped_steps = 0;     // steps of dropped or never-started episodes
  int64_t refused_steps = 0;     // steps of a new stream beyond max_streams: no state made
};

class EpisodeAssembler {
 public:
  // Without a known stream range (the Validator's num_actors x envs_per_actor).
  static constexpr size_t kDefaultMaxStreams = 4096;
  explicit EpisodeAssembler(size_t max_streams = kDefaultMaxStreams)
      : max_streams_(max_streams) {}

  // Adds a validated transition. Returns true when it completed its episode; then *done
  // holds it (its old buffers are recycled).
  bool Add(const idl::TransitionMsg& msg, AssembledEpisode* done);

  // Steps held in unfinished episodes.
  size_t open_steps() const;
  size_t streams() const { return streams_.size(); }
  size_t max_streams() const { return max_streams_; }
  const AssemblerCounters& counters() const { return counters_; }

 private:
  struct Stream {
    bool open = false;
    uint64_t episode = 0;
    uint64_t skip_episode = UINT64_MAX;  // a dropped episode: its later steps are ignored
    AssembledEpisode ep;
    size_t len = 0;
  };
  void Drop(Stream* s);

  size_t max_streams_;
  std::map<std::pair<uint32_t, uint32_t>, Stream> streams_;
  AssemblerCounters counters_;
};

}  // namespace cemrrl::run
