// Exported-policy evaluation (`eval --policy team.policy`): the deployable library's
// inference, fed with the simulator's MLP view (or, for an attention file, the view of every
// perceived agent), so a file is judged exactly as a robot would run it.
#include <memory>
#include <vector>

#include "cemrrl/policy/team_in_simulator.h"
#include "cemrrl/policy/team_policy.h"
#include "cemrrl/sim/baseline.h"
#include "cemrrl/sim/observation.h"
#include "cemrrl/run/eval_methods.h"

namespace cemrrl::run {

Result<EvalMethod> PolicyFileMethod(const std::string& path, const std::string& source) {
  std::string error;
  std::optional<policy::TeamPolicy> loaded = policy::TeamPolicy::Load(path, &error);
  if (!loaded) return InvalidArgument(source + ": " + error);
  auto team = std::make_shared<policy::TeamPolicy>(std::move(*loaded));
  const int od = team->obs_dim();
  if (team->attention() ? team->self_dim() != sim::kSelfDim || team->row_dim() != sim::kRowDim
                        : (od - sim::kSelfDim) % sim::kRowDim != 0 ||
                              (od - sim::kSelfDim) / sim::kRowDim < 2) {
    return InvalidArgument(source + " '" + path + "': obs_dim " + std::to_string(od) +
                           " is not an observation of spec " +
                           std::to_string(policy::kObservationSpecVersion) +
                           " (MLP: 9 + 10 (2 + K); attention: self 9, rows of 10)");
  }
  EvalMethod m;
  const auto it = team->header().find("algorithm");
  m.name = (it != team->header().end() ? it->second : std::string("policy")) + " (exported)";
  m.make = [team, od, path, source](const sim::WorldModel& model) -> Result<EvalPolicy> {
    const bool attention = team->attention();
    if (!attention && sim::MlpObsDim(model.k_nearest) != od) {
      return InvalidArgument(source + " '" + path + "': reads " + std::to_string(od) +
                             " observation values, the scenario's MLP view has " +
                             std::to_string(sim::MlpObsDim(model.k_nearest)));
    }
    CEMRRL_RETURN_IF_ERROR(PlainTestWorld(model));
    auto obs = std::make_shared<std::vector<float>>(
        attention ? sim::kSelfDim + (2 + model.num_humans) * sim::kRowDim : od);
    // A residual file's corrections go onto the controller run on each robot's perception,
    // exactly as a residual checkpoint's do, so the two give the same table.
    Result<policy::TeamInSimulator> in_simulator = policy::TeamInSimulator::For(*team, model);
    if (!in_simulator.ok()) {
      return InvalidArgument(source + " '" + path + "': " + in_simulator.status().message());
    }
    auto robots = std::make_shared<policy::TeamInSimulator>(std::move(*in_simulator));
    return EvalPolicy([team, obs, robots](const sim::Env& env) {
      sim::JointAction joint{};
      for (int r = 0; r < sim::kNumRobots; ++r) {
        robots->View(env, r, *obs);
        const std::array<float, policy::kActionDim> a = team->Act(r, *obs);
        for (int k = 0; k < policy::kActionDim; ++k) joint[r * policy::kActionDim + k] = a[k];
      }
      return robots->Executed(env, joint);
    });
  };
  return m;
}

}  // namespace cemrrl::run
