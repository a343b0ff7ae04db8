// What a team planner believes the pedestrians will do over its horizon. Pedestrians never
// see the robots, so a forecast does not depend on the plan: one forecast per planning step
// serves every sampled action sequence.
#pragma once

#include <span>
#include <vector>

#include "cemrrl/sim/env.h"
#include "cemrrl/sim/orca.h"
#include "cemrrl/sim/world.h"

namespace cemrrl::planner {

struct CrowdForecast {
  int horizon = 0;
  int humans = 0;
  // position(k, j): pedestrian j at the start of planned step k, k = 0 .. horizon;
  // velocity(k, j): its velocity during step k, k = 0 .. horizon − 1.
  std::vector<sim::Vec2> positions, velocities;
  std::vector<double> radii;

  sim::Vec2 position(int k, int j) const { return positions[k * humans + j]; }
  sim::Vec2 velocity(int k, int j) const { return velocities[k * humans + j]; }
};

// How a planner predicts the crowd.
enum class CrowdModel {
  // The simulator itself, stepped from the true state, scripted events included: the
  // pedestrians' exact future (the oracle's, privileged).
  kExact,
  // ORCA among pedestrians from a perceived state, each heading on along its current
  // velocity at its preferred speed (a robot knows neither goals nor scripted events). Our
  // pedestrians *are* ORCA, so this is the simulator's crowd model: a model-privileged
  // reference, not a fair competitor.
  kOrca,
  // Every pedestrian keeps its perceived velocity: the fair competitor.
  kConstantVelocity,
};
const char* CrowdModelName(CrowdModel model);

// Forecasts `horizon` steps from `state` (the truth for kExact, a robot's estimate
// otherwise). `orca` is scratch for the ORCA models (the pedestrians' solver settings:
// sim::PedestrianOrcaParams). Allocates only when the horizon or the crowd grows.
void Forecast(const sim::WorldModel& model, const sim::WorldState& state, CrowdModel crowd,
              int horizon, sim::OrcaSolver* orca, CrowdForecast* out);

}  // namespace cemrrl::planner
