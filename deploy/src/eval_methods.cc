#include "eval_methods.h"

#include <cstdio>
#include <memory>

#include "cemrrl/sim/baseline.h"

namespace cemrrl::deploy {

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

EvalMethod PerceivedBaselineMethod(double position_filter, sim::TrackerPrediction prediction,
                                   const sim::BaselineParams& controller,
                                   bool self_along_heading) {
  EvalMethod m;
  m.name = "ORCA-formation (perceived";
  if (position_filter != 1.0) {
    char gain[32];
    std::snprintf(gain, sizeof(gain), ", filter %g", position_filter);
    m.name += gain;
    if (prediction != sim::TrackerPrediction::kLastVelocity) {
      m.name += std::string(", ") + sim::TrackerPredictionName(prediction);
    }
    if (self_along_heading) m.name += ", self along heading";
  }
  m.name += ControllerChanges(controller) + ")";
  m.make = [position_filter, prediction, controller,
            self_along_heading](const sim::WorldModel& model) -> Result<EvalPolicy> {
    CEMRRL_RETURN_IF_ERROR(PlainTestWorld(model));
    auto perceiving = std::make_shared<sim::ResidualController>(
        model, position_filter, prediction, controller, self_along_heading);
    return EvalPolicy([perceiving](const sim::Env& env) {
      return perceiving->Executed(env, sim::JointAction{}, 0.0);
    });
  };
  return m;
}

}  // namespace cemrrl::deploy
