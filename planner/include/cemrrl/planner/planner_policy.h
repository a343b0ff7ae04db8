// The team planner as a policy of an env, in the two ways the evaluation compares:
// - the oracle (privileged): one planner for the team on the true state, the crowd's exact
//   future (scripted events included); its rows bound what any policy can do here;
// - the perceived planner: each robot plans the whole team from its own tracked perception
//   (the estimates the residual policies get) and executes its own action, decentralised
//   like the learned actors.
// Both are deterministic per episode: each episode's sampler is seeded from its start.
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include "cemrrl/planner/crowd_forecast.h"
#include "cemrrl/planner/team_planner.h"
#include "cemrrl/sim/env.h"
#include "cemrrl/sim/orca.h"

namespace cemrrl::planner {

class OraclePolicy {
 public:
  OraclePolicy(const sim::WorldModel& model, const PlannerParams& params);
  // Precondition: !env.done().
  sim::JointAction Act(const sim::Env& env);
  // After Act: the planner's elite mean for that step (TeamPlanner::elite_mean_action).
  sim::JointAction last_elite_mean() const { return planner_.elite_mean_action(); }

 private:
  sim::WorldModel model_;
  TeamPlanner planner_;
  sim::OrcaSolver orca_;
  CrowdForecast forecast_;
};

class PerceivedPlannerPolicy {
 public:
  // crowd: kOrca or kConstantVelocity (kExact would read the truth). tracker: the filter
  // each robot runs on what it perceives (sim::TrackerSettings{} passes it through).
  PerceivedPlannerPolicy(const sim::WorldModel& model, const PlannerParams& params,
                         CrowdModel crowd, const sim::TrackerSettings& tracker);
  sim::JointAction Act(const sim::Env& env);
  // After Act: robot i's own component of its planner's elite mean, for every i.
  sim::JointAction last_elite_mean() const;

 private:
  sim::WorldModel model_;
  CrowdModel crowd_;
  std::array<std::unique_ptr<TeamPlanner>, sim::kNumRobots> planners_;
  sim::PerceptionTracker tracker_;
  sim::OrcaSolver orca_;
  CrowdForecast forecast_;
  sim::WorldState estimate_;
};

// The seed of an episode's planner: a hash of its start, so an episode plans the same
// whatever was played before it.
uint64_t EpisodeSeed(const sim::WorldState& start, uint64_t stream);

}  // namespace cemrrl::planner
