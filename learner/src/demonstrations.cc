#include "cemrrl/learner/demonstrations.h"

#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "cemrrl/base/check.h"
#include "cemrrl/planner/planner_policy.h"
#include "cemrrl/sim/baseline.h"
#include "cemrrl/sim/env.h"

namespace cemrrl::learner {

namespace {

// The teacher's joint action for the env's current (true) state.
std::function<sim::JointAction(const sim::Env&)> MakeTeacher(const sim::WorldModel& model,
                                                             const Teacher& teacher) {
  planner::PlannerParams params;
  params.clearance = teacher.planner_clearance;
  const bool elite_mean = teacher.planner_elite_mean;
  if (teacher.kind == Teacher::Kind::kOracle) {
    auto oracle = std::make_shared<planner::OraclePolicy>(model, params);
    return [oracle, elite_mean](const sim::Env& env) {
      const sim::JointAction executed = oracle->Act(env);
      return elite_mean ? oracle->last_elite_mean() : executed;
    };
  }
  if (teacher.kind == Teacher::Kind::kPerceivedPlanner) {
    // A pass-through tracker: env.perception() is already what the student's view is built
    // from (tracked when the world has perception_filter < 1).
    auto planner = std::make_shared<planner::PerceivedPlannerPolicy>(
        model, params, planner::CrowdModel::kConstantVelocity, sim::TrackerSettings{});
    return [planner, elite_mean](const sim::Env& env) {
      const sim::JointAction executed = planner->Act(env);
      return elite_mean ? planner->last_elite_mean() : executed;
    };
  }
  auto controller = std::make_shared<sim::FormationBaseline>(model);
  return [controller](const sim::Env& env) { return controller->Act(env); };
}

}  // namespace

int CollectDemonstrations(const sim::WorldModel& model, bool attention_view, const Teacher& teacher,
                           int episodes, uint64_t env_seed, nn::Demonstrations* out,
                           std::array<nn::Policy*, nn::kRobots>* student) {
  sim::Env env(model, env_seed);
  const auto teacher_act = MakeTeacher(model, teacher);
  const int od = attention_view ? env.attention_obs_dim() : env.mlp_obs_dim();
  CEMRRL_CHECK(out->size == 0 || out->obs_dim == od);
  out->obs_dim = od;
  std::array<std::vector<float>, nn::kRobots> obs, action;  // this episode's steps
  std::array<float, nn::kActionDim> student_action{};
  int successes = 0;
  for (int e = 0; e < episodes; ++e) {
    if (e > 0) env.Reset();
    for (auto& v : obs) v.clear();
    for (auto& v : action) v.clear();
    while (!env.done()) {
      const sim::JointAction label = teacher_act(env);
      sim::JointAction act = label;
      for (int r = 0; r < nn::kRobots; ++r) {
        const size_t at = obs[r].size();
        obs[r].resize(at + od);
        std::span<float> o(obs[r].data() + at, od);
        if (attention_view) {
          env.AttentionObs(r, o);
        } else {
          env.MlpObs(r, o);
        }
        for (int k = 0; k < nn::kActionDim; ++k) {
          action[r].push_back(static_cast<float>(label[r * nn::kActionDim + k]));
        }
        if (student != nullptr) {
          float log_prob = 0.0f;
          (*student)[r]->Act(o, nullptr, /*deterministic=*/true, student_action, &log_prob);
          for (int k = 0; k < nn::kActionDim; ++k) act[r * nn::kActionDim + k] = student_action[k];
        }
      }
      env.Step(act);
    }
    const bool success = env.metrics().outcome == sim::Outcome::kSuccess;
    successes += success ? 1 : 0;
    if (student == nullptr && !success) continue;
    for (int r = 0; r < nn::kRobots; ++r) {
      out->obs[r].insert(out->obs[r].end(), obs[r].begin(), obs[r].end());
      out->action[r].insert(out->action[r].end(), action[r].begin(), action[r].end());
    }
    out->size += static_cast<int64_t>(action[0].size() / nn::kActionDim);
    ++out->episodes;
  }
  return successes;
}

}  // namespace cemrrl::learner
