#include "cemrrl/run/eval_methods.h"

#include <cstdio>
#include <memory>

#include "cemrrl/planner/planner_policy.h"
#include "cemrrl/sim/baseline.h"

namespace cemrrl::run {

Status PlainTestWorld(const sim::WorldModel& model) {
  if (model.residual_scale == 0.0) return OkStatus();
  return InvalidArgument("the evaluation scenario sets residual_scale; leave it out (it is a "
                         "property of a policy: a residual checkpoint or file applies its own)");
}

namespace {

// ", full avoidance, margin 0.2" for the controller's departures from the paper's.
std::string ControllerChanges(const sim::BaselineParams& controller) {
  std::string s;
  if (controller.full_avoidance_of_humans) s += ", full avoidance";
  if (controller.human_margin != sim::BaselineParams{}.human_margin) {
    char margin[48];
    std::snprintf(margin, sizeof(margin), ", margin %g", controller.human_margin);
    s += margin;
  }
  return s;
}

}  // namespace

EvalMethod BaselineMethod(const sim::BaselineParams& controller) {
  EvalMethod m;
  m.name = "ORCA-formation";
  if (const std::string changes = ControllerChanges(controller); !changes.empty()) {
    m.name += " (" + changes.substr(2) + ")";
  }
  m.make = [controller](const sim::WorldModel& model) -> Result<EvalPolicy> {
    CEMRRL_RETURN_IF_ERROR(PlainTestWorld(model));
    auto baseline = std::make_shared<sim::FormationBaseline>(model, controller);
    return EvalPolicy([baseline](const sim::Env& env) { return baseline->Act(env); });
  };
  return m;
}

EvalMethod PerceivedBaselineMethod(const sim::TrackerSettings& tracker,
                                   const sim::BaselineParams& controller) {
  EvalMethod m;
  m.name = "ORCA-formation (perceived";
  if (tracker.gain != 1.0) {
    char gain[32];
    std::snprintf(gain, sizeof(gain), ", filter %g", tracker.gain);
    m.name += gain;
    if (tracker.prediction != sim::TrackerPrediction::kLastVelocity) {
      m.name += std::string(", ") + sim::TrackerPredictionName(tracker.prediction);
    }
    if (tracker.self_along_heading) m.name += ", self along heading";
  }
  m.name += ControllerChanges(controller) + ")";
  m.make = [tracker, controller](const sim::WorldModel& model) -> Result<EvalPolicy> {
    CEMRRL_RETURN_IF_ERROR(PlainTestWorld(model));
    auto perceiving = std::make_shared<sim::ResidualController>(model, tracker, controller);
    return EvalPolicy([perceiving](const sim::Env& env) {
      return perceiving->Executed(env, sim::JointAction{}, 0.0);
    });
  };
  return m;
}

namespace {

std::string PlannerSettings(const planner::PlannerParams& p) {
  return "H " + std::to_string(p.horizon) + ", N " + std::to_string(p.samples) + "x" +
         std::to_string(p.iterations);
}

}  // namespace

EvalMethod OracleMethod(const planner::PlannerParams& params) {
  EvalMethod m;
  m.name = "Oracle (privileged, " + PlannerSettings(params) + ")";
  m.make = [params](const sim::WorldModel& model) -> Result<EvalPolicy> {
    CEMRRL_RETURN_IF_ERROR(PlainTestWorld(model));
    CEMRRL_RETURN_IF_ERROR(planner::ValidatePlannerParams(params));
    auto oracle = std::make_shared<planner::OraclePolicy>(model, params);
    return EvalPolicy([oracle](const sim::Env& env) { return oracle->Act(env); });
  };
  return m;
}

EvalMethod PlannerMethod(const planner::PlannerParams& params, planner::CrowdModel crowd,
                         const sim::TrackerSettings& tracker) {
  EvalMethod m;
  m.name = std::string("MPC planner (perceived, ") + planner::CrowdModelName(crowd) + ", " +
           PlannerSettings(params);
  if (tracker.gain != 1.0) {
    char gain[32];
    std::snprintf(gain, sizeof(gain), ", filter %g", tracker.gain);
    m.name += gain;
  }
  m.name += ")";
  m.make = [params, crowd, tracker](const sim::WorldModel& model) -> Result<EvalPolicy> {
    CEMRRL_RETURN_IF_ERROR(PlainTestWorld(model));
    CEMRRL_RETURN_IF_ERROR(planner::ValidatePlannerParams(params));
    auto p = std::make_shared<planner::PerceivedPlannerPolicy>(model, params, crowd, tracker);
    return EvalPolicy([p](const sim::Env& env) { return p->Act(env); });
  };
  return m;
}

}  // namespace cemrrl::run
