#pragma once
// A team policy file in our simulator, as its training world ran it (docs/observation.md,
// "Tracking" and "Residual policies"): each robot tracks what it perceives with the file's
// tracker, its actor reads the tracked view, and a residual file's corrections go onto the
// formation controller run on the same estimates. `cemrrl eval --policy` and the
// cemrrl-drive-team example both play files through it, so both judge a file as it was
// trained. A robot links cemrrl::policy alone, with its own perception stack in this place.
#include <optional>
#include <span>

#include "cemrrl/base/result.h"
#include "cemrrl/policy/team_policy.h"
#include "cemrrl/sim/baseline.h"
#include "cemrrl/sim/env.h"

namespace cemrrl::policy {

class TeamInSimulator {
 public:
  // For `team` playing in a world of `model` (which supplies the controller's world: time
  // step, radii, kinematics). Error: the file's tracker_prediction is not one this simulator
  // runs.
  static Result<TeamInSimulator> For(const TeamPolicy& team, const sim::WorldModel& model);

  // Robot `robot`'s view for env's current step, in the layout the file reads (attention or
  // MLP); `out` holds exactly that many values.
  void View(const sim::Env& env, int robot, std::span<float> out);
  // The joint action env executes for the actors' outputs (robot-major, each in (−1, 1)):
  // the outputs themselves, or a residual file's corrections on its controller.
  sim::JointAction Executed(const sim::Env& env, const sim::JointAction& actions);

 private:
  TeamInSimulator(bool attention, const sim::TrackerSettings& tracker)
      : attention_(attention), tracker_(tracker) {}

  bool attention_;
  sim::PerceptionTracker tracker_;
  std::optional<sim::ResidualController> controller_;  // residual files only
  double residual_scale_ = 0.0;
};

}  // namespace cemrrl::policy
