#include "eval_methods.h"

#include <memory>

#include "cemrrl/sim/baseline.h"

namespace cemrrl::deploy {

EvalMethod BaselineMethod() {
  EvalMethod m;
  m.name = "ORCA-formation";
  m.make = [](const sim::WorldModel& model) -> Result<EvalPolicy> {
    auto baseline = std::make_shared<sim::FormationBaseline>(model);
    return EvalPolicy([baseline](const sim::Env& env) { return baseline->Act(env); });
  };
  return m;
}

EvalMethod PerceivedBaselineMethod() {
  EvalMethod m;
  m.name = "ORCA-formation (perceived)";
  m.make = [](const sim::WorldModel& model) -> Result<EvalPolicy> {
    auto controller = std::make_shared<sim::ResidualController>(model);
    return EvalPolicy([controller](const sim::Env& env) {
      return controller->Executed(env, sim::JointAction{}, 0.0);
    });
  };
  return m;
}

}  // namespace cemrrl::deploy
