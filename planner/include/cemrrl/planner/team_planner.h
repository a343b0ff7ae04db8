// A model-predictive team planner: the cross-entropy method over the three robots' joint
// action sequences, re-planned every step. Each sampled sequence is rolled out with the
// robots' own kinematics (noise-free) against a crowd forecast and scored by the task's
// objective in its order of importance: reach the goal, touch nobody, then keep the
// formation, then be quick.
//
// Why CEM over action sequences rather than a space-time lattice: three unicycles make a
// 6-dimensional action per step, and a lattice over the joint team explodes with it, while a
// lattice per robot cannot see the formation. Sampling scales with the samples, not the
// dimensions, handles the unicycle's coupling of speed and heading with no special case,
// and its cost can be the task's own. CEM keeps the best sequence it has seen (MPPI averages
// all of them, which blurs the two sides of a pedestrian into a path through it).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/base/rng.h"
#include "cemrrl/planner/crowd_forecast.h"
#include "cemrrl/sim/world.h"

namespace cemrrl::planner {

struct PlannerParams {
  int horizon = 20;      // planned steps (Δt each): 5 s
  int samples = 256;     // sequences per CEM iteration
  int iterations = 3;    // CEM refinements per step
  int elites = 16;       // best sequences that set the next sampling distribution
  double initial_std = 0.6;  // sampling σ in action units ([−1, 1] per component)
  double min_std = 0.05;
  // The objective, in seconds: every planned step costs Δt until the leader's goal, and what
  // is left at the horizon costs its distance / v_max.
  // A contact k steps ahead costs collision_cost·collision_discount^k: an open-loop plan
  // that meets someone far ahead is likely mended by a later re-plan, so far contacts must
  // not make waiting look better than going (undiscounted, long horizons stall the team).
  double collision_cost = 1000.0;
  double collision_discount = 0.85;
  double clearance = 0.1;          // m: swept separation below this is penalised ...
  double clearance_cost = 20.0;    // ... by this per metre of shortfall, per pair and step
  // Per metre of formation error (both followers) per second. At 1 the team stalls behind a
  // blocked follower (60 % success at 9 pedestrians, 40 % timeouts); at 0 it scatters
  // (AFE 2.9 m); 0.3 keeps the learned policies' AFE (docs/results/planner/).
  double formation_cost = 0.3;
};

// One line naming the first bad field ("planner horizon: must be >= 1, got 0").
Status ValidatePlannerParams(const PlannerParams& params);

class TeamPlanner {
 public:
  // Precondition: ValidatePlannerParams(params).ok().
  TeamPlanner(const sim::WorldModel& model, const PlannerParams& params);

  // A new episode: forgets the warm start and reseeds the sampler.
  void Reset(uint64_t seed);

  // The first joint action of the best sequence for `state` (the robots as the planner
  // believes them; `state.humans` is not read: `forecast` is the crowd).
  sim::JointAction Plan(const sim::WorldState& state, const CrowdForecast& forecast);

  // The first joint action of the last iteration's elite mean: what the planner's search
  // settled on, without the best sample's own noise (a smoother label for a student).
  sim::JointAction elite_mean_action() const;

  // The objective of that best sequence (seconds; ≥ collision_cost: it foresees a contact).
  double last_cost() const { return best_cost_; }
  const PlannerParams& params() const { return params_; }

  // The objective of one action sequence (horizon × 6, robot-major per step) from `state`;
  // exposed for tests.
  double Cost(const sim::WorldState& state, const CrowdForecast& forecast,
              const std::vector<double>& sequence) const;

 private:
  static constexpr int kDim = sim::kNumRobots * sim::kActionDim;
  void HeadingToTargets(const sim::WorldState& state, std::vector<double>* sequence) const;

  sim::WorldModel model_;
  PlannerParams params_;
  Rng rng_;
  std::vector<double> mean_, std_, best_;  // horizon × kDim each
  bool warm_ = false;
  double best_cost_ = 0.0;
  // Scratch: the candidates of one iteration and their costs.
  std::vector<std::vector<double>> candidates_;
  std::vector<double> costs_;
  std::vector<int> order_;
};

}  // namespace cemrrl::planner
