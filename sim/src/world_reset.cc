// ResetWorld (docs/behaviour.md §1): robot layout (optionally rotated by φ), then
// pedestrians on the circle by rejection sampling against every placed agent's start and
// goal.
#include <cmath>
#include <numbers>

#include "cemrrl/base/check.h"
#include "cemrrl/sim/world.h"

namespace cemrrl::sim {
namespace {

// Enough for 9+ pedestrians on the paper and reference circles; if the rejection test
// cannot be met (absurd parameters) the last sample is kept rather than hanging.
constexpr int kMaxPlacementTries = 10000;

double HeadingTo(Vec2 from, Vec2 to) { return std::atan2(to.y - from.y, to.x - from.x); }

Agent MakeAgent(Vec2 start, Vec2 goal, double radius, double v_pref) {
  Agent a;
  a.position = start;
  a.start = start;
  a.goal = goal;
  a.velocity = Vec2{};
  a.heading = HeadingTo(start, goal);  // initial headings face the goal (ours)
  a.radius = radius;
  a.v_pref = v_pref;
  return a;
}

// Robots: leader start/goal rotated by φ about the origin, follower starts at
// leader start + R(φ)·offset, follower goals per the formation frame (docs/behaviour.md §1 table).
void PlaceRobots(const WorldModel& m, double phi, WorldState* s) {
  const Vec2 leader_start = Rotate(m.leader_start, phi);
  const Vec2 leader_goal = Rotate(m.leader_goal, phi);
  s->robots[0] = MakeAgent(leader_start, leader_goal, m.robot_radius, m.robot_v_pref);
  // Travel frame: y along leader start→goal, x to its right; R maps it into the world.
  const double travel = HeadingTo(leader_start, leader_goal) - std::numbers::pi / 2.0;
  for (int f = 0; f < 2; ++f) {
    Vec2 goal;
    if (m.formation_in_travel_frame) {
      s->formation_world[f] = Rotate(m.formation_offsets[f], travel);
      goal = leader_goal + s->formation_world[f];
    } else {
      s->formation_world[f] = m.formation_offsets[f];
      goal = leader_goal + Rotate(m.follower_goal_offsets[f], phi);
    }
    const Vec2 start = leader_start + Rotate(m.follower_start_offsets[f], phi);
    s->robots[f + 1] = MakeAgent(start, goal, m.robot_radius, m.robot_v_pref);
  }
}

bool TooClose(Vec2 p, const Agent& other, double min_sep) {
  const double s2 = min_sep * min_sep;
  return AbsSq(p - other.start) < s2 || AbsSq(p - other.goal) < s2;
}

// One pedestrian: θ ~ U[0, 2π) on the circle, jitter each coordinate, goal = opposite
// point about the centre; rejected while within min_start_separation of any agent's
// start or goal (the new goal's distances mirror the new start's, so checking it is moot).
Agent SampleHuman(const WorldModel& m, Rng& rng, const WorldState& s, int placed) {
  Vec2 offset;
  for (int tries = 0; tries < kMaxPlacementTries; ++tries) {
    const double theta = rng.Uniform(0.0, 2.0 * std::numbers::pi);
    offset = Vec2{m.circle_radius * std::cos(theta) + rng.Uniform(-m.start_jitter, m.start_jitter),
                  m.circle_radius * std::sin(theta) + rng.Uniform(-m.start_jitter, m.start_jitter)};
    const Vec2 p = m.circle_center + offset;
    bool ok = true;
    for (const Agent& r : s.robots) ok = ok && !TooClose(p, r, m.min_start_separation);
    for (int j = 0; j < placed && ok; ++j) ok = !TooClose(p, s.humans[j], m.min_start_separation);
    if (ok) break;
  }
  return MakeAgent(m.circle_center + offset, m.circle_center - offset, m.human_radius,
                   m.human_v_pref);
}

}  // namespace

void ResetWorld(const WorldModel& model, Rng& rng, WorldState* state) {
  CEMRRL_CHECK(state != nullptr);
  CEMRRL_CHECK(model.num_humans >= 0);
  state->step = 0;
  state->time = 0.0;
  state->outcome = Outcome::kRunning;
  state->layout_angle =
      model.randomize_layout ? rng.Uniform(0.0, 2.0 * std::numbers::pi) : 0.0;
  PlaceRobots(model, state->layout_angle, state);
  // Drawn only with a mix, so a fixed count's episodes keep their seeds' worlds.
  const int humans =
      model.humans_max > model.num_humans
          ? model.num_humans +
                static_cast<int>(rng.UniformInt(model.humans_max - model.num_humans + 1))
          : model.num_humans;
  state->humans.resize(humans);
  state->human_stopped.assign(humans, false);
  for (int j = 0; j < humans; ++j) {
    state->humans[j] = SampleHuman(model, rng, *state, j);
  }
}

}  // namespace cemrrl::sim
