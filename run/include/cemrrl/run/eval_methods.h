// Methods `cemrrl eval` can play: a name for the table row and a factory that builds the
// per-step joint policy for one scenario model.
#pragma once

#include <functional>
#include <string>

#include "cemrrl/base/result.h"
#include "cemrrl/planner/crowd_forecast.h"
#include "cemrrl/planner/team_planner.h"
#include "cemrrl/proto/config.pb.h"
#include "cemrrl/sim/baseline.h"
#include "cemrrl/sim/env.h"

namespace cemrrl::run {

using EvalPolicy = std::function<sim::JointAction(const sim::Env&)>;

struct EvalMethod {
  std::string name;  // table row label
  std::function<Result<EvalPolicy>(const sim::WorldModel&)> make;
};

// The table's name of a run's method: "MR-SAC", "CEMRRL", "CEMRRL-Att", "MR-SAC-Att",
// "MR-Att-RL", or the ablation ("EB-PE", "NF-PE", "NF-EB"); " (residual)" appended for a
// residual policy (scenario residual_scale > 0), so tables never average it with a plain one.
std::string MethodName(const proto::RunConfig& c);

// The scripted ORCA formation baseline ("ORCA-formation", privileged: reads the true state).
// A controller other than the paper's (BaselineParams{}) names its changes in the row.
EvalMethod BaselineMethod(const sim::BaselineParams& controller = {});

// Every method's make() refuses a test world with residual_scale > 0: residual checkpoints and
// files bring their own controller, so such a world would add a second one (or, for the
// baselines, a controller under the controller).
Status PlainTestWorld(const sim::WorldModel& model);

// The same controller, each robot running it on its own noisy perception (the information a
// learned policy has; a residual policy's controller), "ORCA-formation (perceived)".
// tracker: the controller's position filter (gain 1: none).
EvalMethod PerceivedBaselineMethod(const sim::TrackerSettings& tracker = {},
                                   const sim::BaselineParams& controller = {});

// The model-predictive team planner on the true state with the crowd's exact future
// ("Oracle (privileged)"): the ceiling row. Its horizon and samples name the row.
EvalMethod OracleMethod(const planner::PlannerParams& params);

// The same planner run by each robot on its own tracked perception, predicting the crowd
// with `crowd` (orca: the simulator's own crowd model, a model-privileged reference;
// constant_velocity: the fair competitor), "MPC planner (perceived, ...)".
EvalMethod PlannerMethod(const planner::PlannerParams& params, planner::CrowdModel crowd,
                         const sim::TrackerSettings& tracker = {});

// The trained policies of a checkpoint, acting deterministically (tanh of the mean; the
// greedy action for MR-Att-RL).
// Errors (exit 2): missing, truncated or corrupt file; architecture mismatch.
Result<EvalMethod> CheckpointMethod(const std::string& path);

// A run folder's policy: the checkpoint chosen on validation seeds when the run validated
// (checkpoints/best.ckpt), else its newest checkpoint with the actors. NotFound naming the
// folder when it has neither.
Result<std::string> RunFolderPolicy(const std::string& run_dir);

// An exported team policy (`cemrrl export`), run through the deployable library exactly as a
// robot would run it. Errors (exit 2): missing, truncated or damaged file; a view mismatch.
// `source` names where the path came from in errors (a flag or a config field).
Result<EvalMethod> PolicyFileMethod(const std::string& path,
                                    const std::string& source = "--policy");

}  // namespace cemrrl::run
