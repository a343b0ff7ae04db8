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

EvalMethod BaselineMethod() {
  EvalMethod m;
  m.name = "ORCA-formation";
  m.make = [](const sim::WorldModel& model) -> Result<EvalPolicy> {
    CEMRRL_RETURN_IF_ERROR(PlainTestWorld(model));
    auto baseline = std::make_shared<sim::FormationBaseline>(model);
    return EvalPolicy([baseline](const sim::Env& env) { return baseline->Act(env); });
  };
  return m;
}

EvalMethod PerceivedBaselineMethod(double position_filter, sim::TrackerPrediction prediction) {
  EvalMethod m;
  m.name = "ORCA-formation (perceived";
  if (position_filter != 1.0) {
    char gain[32];
    std::snprintf(gain, sizeof(gain), ", filter %g", position_filter);
    m.name += gain;
    if (prediction != sim::TrackerPrediction::kLastVelocity) {
      m.name += std::string(", ") + sim::TrackerPredictionName(prediction);
    }
  }
  m.name += ")";
  m.make = [position_filter, prediction](const sim::WorldModel& model) -> Result<EvalPolicy> {
    CEMRRL_RETURN_IF_ERROR(PlainTestWorld(model));
    auto controller =
        std::make_shared<sim::ResidualController>(model, position_filter, prediction);
    return EvalPolicy([controller](const sim::Env& env) {
      return controller->Executed(env, sim::JointAction{}, 0.0);
    });
  };
  return m;
}

}  // namespace cemrrl::deploy
