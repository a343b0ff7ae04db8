#include "cemrrl/planner/crowd_forecast.h"

#include <cmath>

#include "cemrrl/base/check.h"

namespace cemrrl::planner {

const char* CrowdModelName(CrowdModel model) {
  switch (model) {
    case CrowdModel::kExact:
      return "exact";
    case CrowdModel::kOrca:
      return "orca";
    case CrowdModel::kConstantVelocity:
      return "constant_velocity";
  }
  return "?";
}

namespace {

void Record(const sim::WorldState& s, int k, CrowdForecast* out) {
  for (int j = 0; j < out->humans; ++j) out->positions[k * out->humans + j] = s.humans[j].position;
}

void RecordVelocities(const sim::WorldState& s, int k, CrowdForecast* out) {
  for (int j = 0; j < out->humans; ++j) out->velocities[k * out->humans + j] = s.humans[j].velocity;
}

// A robot's belief about where each pedestrian is going: on along its perceived velocity
// (far enough that the preferred velocity stays a unit vector over any horizon), or staying
// put when it stands still.
void IntentFromVelocity(const sim::WorldModel& model, sim::WorldState* s) {
  const double far = 4.0 * model.circle_radius + 100.0;
  for (sim::Agent& h : s->humans) {
    const double speed = sim::Norm(h.velocity);
    h.goal = speed > 1e-6 ? h.position + h.velocity * (far / speed) : h.position;
  }
}

}  // namespace

void Forecast(const sim::WorldModel& model, const sim::WorldState& state, CrowdModel crowd,
              int horizon, sim::OrcaSolver* orca, CrowdForecast* out) {
  CEMRRL_CHECK(horizon >= 1 && out != nullptr);
  out->horizon = horizon;
  out->humans = static_cast<int>(state.humans.size());
  out->positions.resize((horizon + 1) * out->humans);
  out->velocities.resize(horizon * out->humans);
  out->radii.resize(out->humans);
  for (int j = 0; j < out->humans; ++j) out->radii[j] = state.humans[j].radius;

  if (crowd == CrowdModel::kConstantVelocity) {
    for (int k = 0; k <= horizon; ++k) {
      for (int j = 0; j < out->humans; ++j) {
        const sim::Agent& h = state.humans[j];
        out->positions[k * out->humans + j] = h.position + h.velocity * (k * model.time_step);
        if (k < horizon) out->velocities[k * out->humans + j] = h.velocity;
      }
    }
    return;
  }
  CEMRRL_CHECK(orca != nullptr);
  sim::WorldState s = state;
  sim::WorldModel stepping = model;
  if (crowd == CrowdModel::kOrca) {
    // A robot knows neither the pedestrians' goals nor the scenario's scripted events.
    stepping.stop_ped = -1;
    stepping.reverse_ped = -1;
    s.human_stopped.assign(s.humans.size(), false);
    IntentFromVelocity(model, &s);
  }
  if (s.human_stopped.size() != s.humans.size()) s.human_stopped.resize(s.humans.size(), false);
  Record(s, 0, out);
  for (int k = 0; k < horizon; ++k) {
    sim::StepPedestrians(stepping, orca, &s);
    RecordVelocities(s, k, out);
    Record(s, k + 1, out);
  }
}

}  // namespace cemrrl::planner
