#include "cemrrl/planner/planner_policy.h"

#include "cemrrl/base/check.h"
#include "cemrrl/base/hash.h"
#include "cemrrl/base/rng.h"

namespace cemrrl::planner {
namespace {

// Robot i's own action out of a plan for the whole team: each robot executes only its own.
void TakeOwn(const sim::JointAction& team, int i, sim::JointAction* action) {
  for (int k = 0; k < sim::kActionDim; ++k) {
    (*action)[i * sim::kActionDim + k] = team[i * sim::kActionDim + k];
  }
}

}  // namespace

uint64_t EpisodeSeed(const sim::WorldState& start, uint64_t stream) {
  uint64_t h = kFnv1aOffset;
  for (const sim::Agent& r : start.robots) h = Fnv1a64(&r.position, sizeof(r.position), h);
  for (const sim::Agent& p : start.humans) h = Fnv1a64(&p.position, sizeof(p.position), h);
  return DeriveSeed(h, stream);
}

OraclePolicy::OraclePolicy(const sim::WorldModel& model, const PlannerParams& params)
    : model_(model), planner_(model, params), orca_(sim::PedestrianOrcaParams(model)) {}

sim::JointAction OraclePolicy::Act(const sim::Env& env) {
  CEMRRL_CHECK(!env.done());
  const sim::WorldState& s = env.state();
  if (s.step == 0) planner_.Reset(EpisodeSeed(s, 0));
  Forecast(model_, s, CrowdModel::kExact, planner_.params().horizon, &orca_, &forecast_);
  return planner_.Plan(s, forecast_);
}

PerceivedPlannerPolicy::PerceivedPlannerPolicy(const sim::WorldModel& model,
                                               const PlannerParams& params, CrowdModel crowd,
                                               const sim::TrackerSettings& tracker)
    : model_(model), crowd_(crowd), tracker_(tracker), orca_(sim::PedestrianOrcaParams(model)) {
  CEMRRL_CHECK_MSG(crowd != CrowdModel::kExact, "a perceived planner cannot read the truth");
  for (auto& p : planners_) p = std::make_unique<TeamPlanner>(model, params);
}

sim::JointAction PerceivedPlannerPolicy::Act(const sim::Env& env) {
  CEMRRL_CHECK(!env.done());
  const sim::WorldState& s = env.state();
  const std::array<sim::Perception, sim::kNumRobots>& perceived = tracker_.Track(env);
  sim::JointAction action{};
  for (int i = 0; i < sim::kNumRobots; ++i) {
    if (s.step == 0) planners_[i]->Reset(EpisodeSeed(s, 1 + i));
    // What robot i knows: its perception of everyone (itself included), and what every
    // robot knows exactly: goals, radii, headings and the formation's slots.
    estimate_.robots = perceived[i].robots;
    estimate_.humans.assign(perceived[i].humans.begin(), perceived[i].humans.end());
    estimate_.human_stopped.assign(estimate_.humans.size(), false);
    estimate_.formation_world = s.formation_world;
    estimate_.time = s.time;
    estimate_.step = s.step;
    Forecast(model_, estimate_, crowd_, planners_[i]->params().horizon, &orca_, &forecast_);
    TakeOwn(planners_[i]->Plan(estimate_, forecast_), i, &action);
  }
  return action;
}

sim::JointAction PerceivedPlannerPolicy::last_elite_mean() const {
  sim::JointAction action{};
  for (int i = 0; i < sim::kNumRobots; ++i) TakeOwn(planners_[i]->elite_mean_action(), i, &action);
  return action;
}

}  // namespace cemrrl::planner
