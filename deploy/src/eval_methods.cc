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

}  // namespace cemrrl::deploy
