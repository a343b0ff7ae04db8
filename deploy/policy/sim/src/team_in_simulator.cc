#include "cemrrl/policy/team_in_simulator.h"

#include <algorithm>
#include <string>

namespace cemrrl::policy {

Result<TeamInSimulator> TeamInSimulator::For(const TeamPolicy& team,
                                             const sim::WorldModel& model) {
  const std::optional<sim::TrackerPrediction> prediction =
      sim::TrackerPredictionFromName(team.tracker_prediction());
  if (!prediction) {
    return InvalidArgument("tracker_prediction '" + team.tracker_prediction() +
                           "' is not one this simulator runs");
  }
  const sim::TrackerSettings tracker{team.perception_filter(), *prediction,
                                     team.tracker_self_along_heading()};
  TeamInSimulator in_simulator(team.attention(), tracker);
  if (team.residual_scale() > 0.0) {
    // In training the controller read the robots' tracked perception or filtered the raw one
    // itself (a file has one of the two filters): here it filters the raw one with that gain.
    sim::TrackerSettings controller_tracker = tracker;
    controller_tracker.gain = std::min(team.residual_filter(), team.perception_filter());
    in_simulator.controller_.emplace(
        model, controller_tracker,
        sim::ControllerParams(team.controller_full_avoidance(), team.controller_human_margin()));
    in_simulator.residual_scale_ = team.residual_scale();
  }
  return in_simulator;
}

void TeamInSimulator::View(const sim::Env& env, int robot, std::span<float> out) {
  tracker_.PolicyObs(env, robot, attention_, out);
}

sim::JointAction TeamInSimulator::Executed(const sim::Env& env, const sim::JointAction& actions) {
  return controller_ ? controller_->Executed(env, actions, residual_scale_) : actions;
}

}  // namespace cemrrl::policy
