#include "cemrrl/sim/world.h"

#include <algorithm>

namespace cemrrl::sim {
const char* OutcomeName(Outcome o) {
  switch (o) {
    case Outcome::kRunning: return "running";
    case Outcome::kSuccess: return "success";
    case Outcome::kCollision: return "collision";
    case Outcome::kTimeout: return "timeout";
  }
  return "unknown";
}

const char* ResidualModeName(ResidualMode m) {
  switch (m) {
    case ResidualMode::kAction: return "action";
    case ResidualMode::kPreferred: return "preferred";
    case ResidualMode::kParameters: return "parameters";
  }
  return "unknown";
}

const char* TrackerPredictionName(TrackerPrediction p) {
  switch (p) {
    case TrackerPrediction::kLastVelocity: return "last_velocity";
    case TrackerPrediction::kMeasuredVelocity: return "measured_velocity";
  }
  return "unknown";
}

std::optional<TrackerPrediction> TrackerPredictionFromName(std::string_view name) {
  for (const TrackerPrediction p :
       {TrackerPrediction::kLastVelocity, TrackerPrediction::kMeasuredVelocity}) {
    if (name == TrackerPredictionName(p)) return p;
  }
  return std::nullopt;
}

TrackerSettings PerceptionTrackerOf(const WorldModel& model) {
  return {model.perception_filter, model.tracker_prediction, model.tracker_self_along_heading};
}

TrackerSettings ControllerTrackerOf(const WorldModel& model) {
  TrackerSettings tracker = PerceptionTrackerOf(model);
  tracker.gain = std::min(model.residual_filter, model.perception_filter);
  return tracker;
}
}  // namespace cemrrl::sim
