// Orders transitions of each (actor, env) stream into whole episodes for the intrinsic
// learner, which must see one episode at a time, steps 0, 1, 2, ... A missing or
// out-of-order step drops the episode (counted): its episodic matrix C_t would be wrong.
#pragma once

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "cemrrl/idl/messages.h"
#include "cemrrl/nn/experience.h"

namespace cemrrl::learner {

struct AssembledEpisode {
  std::vector<nn::StepInfo> infos;  // [t]
  std::vector<nn::Step> steps;      // [t], next_obs filled (bridge FillNextObs)
};

struct AssemblerCounters {
  int64_t episodes = 0;          // completed
  int64_t dropped_episodes = 0;  // a step missing / out of order / a restart mid-episode
  int64_t dropped_steps = 0;     // steps of dropped or never-started episodes
};

class EpisodeAssembler {
 public:
  // Adds a validated transition. Returns true when it completed its episode; then *done
  // holds it (its old buffers are recycled).
  bool Add(const idl::TransitionMsg& msg, AssembledEpisode* done);

  // Steps held in unfinished episodes.
  size_t open_steps() const;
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

  std::map<std::pair<uint32_t, uint32_t>, Stream> streams_;
  AssemblerCounters counters_;
};

}  // namespace cemrrl::learner
