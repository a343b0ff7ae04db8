// Demonstrations for behaviour cloning, from the scripted formation controller
// (sim::FormationBaseline), the oracle planner (planner::OraclePolicy, which also knows the
// crowd's future) or the perceived planner (planner::PerceivedPlannerPolicy, constant-velocity
// crowd, on the env's own perceptions: what the student sees). The first two act on the true
// world state; what is recorded is what each
// robot's policy will see (its own noisy observation, MLP or attention view) next to the
// teacher's action for it, so a cloned policy learns to act from its perceptions alone.
//
// Cloning the teacher's own episodes alone fails here: a cloned team drifts into states the
// teacher never visits (too close to a pedestrian, out of its slot) and does not know how to
// leave them (97% collisions after 3,000 cloning steps). So the collection can also be
// DAgger's: the student acts and the teacher labels every state the student reaches.
#pragma once

#include <array>
#include <cstdint>

#include "cemrrl/nn/experience.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/sim/world.h"

namespace cemrrl::learner {

// Plays `episodes` episodes in one env seeded `env_seed` (its own stream, apart from the
// training, validation and test seeds) and appends (observation, teacher action) pairs to
// *out. Without a student the teacher acts and only its successful episodes are kept (a
// collision or timeout is a mistake, not something to imitate). With a student (three
// policies, deterministic actions) the student acts and every step is kept.
struct Teacher {
  enum class Kind { kFormationController, kOracle, kPerceivedPlanner };
  Kind kind = Kind::kFormationController;
  // The planners: their clearance (m), and whether to label with their search's elite mean
  // instead of the action they execute.
  double planner_clearance = 0.1;
  bool planner_elite_mean = false;
};

// Returns how many of the episodes succeeded (the teacher's, or the student's with one).
int CollectDemonstrations(const sim::WorldModel& model, bool attention_view, const Teacher& teacher,
                           int episodes, uint64_t env_seed, nn::Demonstrations* out,
                           std::array<nn::Policy*, nn::kRobots>* student = nullptr);

}  // namespace cemrrl::learner
