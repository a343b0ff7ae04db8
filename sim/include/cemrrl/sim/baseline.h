// The scripted, non-learning formation baseline ("traditional method"): ORCA for the
// robots plus a leader-follower formation law. It is a *privileged* controller: it reads
// the true world state (env.state()), not the noisy perceptions the learned policies get;
// the env still adds its action noise to what it commands. Measured with the defaults
// (paper profile, 1000 test episodes each): success 85% / 67% / 45% with 5 / 7 / 9
// pedestrians (the pedestrians, blind to the robots, cause most failures).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/sim/env.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/sim/orca.h"

namespace cemrrl::sim {

struct BaselineParams {
  double leader_speed = 1.0;    // m/s: leader's preferred cruise speed (≤ v_max)
  double slot_time = 1.0;       // s: followers close their slot error over this time
  // The leader slows by 1 / (1 + slow_gain·max(0, e − slow_error)) when the larger
  // follower formation error e is large, so followers (no faster than it) can catch up.
  double slow_error = 0.3;      // m
  double slow_gain = 2.0;       // 1/m
  double min_leader_speed = 0.3;  // fraction of the cruise speed the leader never goes below
  // Pedestrians do not see the robots, so ORCA's shared responsibility is an illusion:
  // their radii are inflated by this margin in the robots' solve.
  double human_margin = 0.3;    // m
  // Ours: the robots' solve takes all of avoiding a pedestrian instead of ORCA's half (the
  // paper's ORCA baseline, as CrowdNav's, shares it with pedestrians that never take theirs).
  bool full_avoidance_of_humans = false;
  double robot_margin = 0.05;   // m: added to the robots' own radii
  double reverse_speed = 0.0;   // fraction of v_max, see VelocityToAction
  // Unicycle safety filter on the executed forward speed (ORCA plans holonomic velocities
  // the robot can only turn toward): time-to-collision threshold, s (0 disables), and the
  // clearance added to pedestrians in it, m.
  double safety_ttc = 1.0;
  double safety_margin = 0.05;
  OrcaParams orca{10.0, 10, 5.0, 0.01, 0.25};  // the robots' solver (Δt set from the model)
};

// Policy-space action (each component in [−1, 1]) whose command tracks the world-frame
// velocity u for `robot`: unicycle turns toward u (w = angle error / Δt, clipped) and
// drives the projection of u on the current heading — except that a u behind the robot
// slower than reverse_speed·v_max is backed up to (turning toward −u); holonomic inverts
// ActionToCommand.
std::array<double, kActionDim> VelocityToAction(const WorldModel& model, const Agent& robot,
                                                Vec2 u, double reverse_speed = 0.0);

// A residual policy's say in one robot's solve (WorldModel::residual_mode); the default
// changes nothing.
struct ControllerAdjustment {
  double preferred_gain = 1.0;     // the robot's preferred velocity × this,
  Vec2 preferred_shift{};          // plus this (world frame, m/s), clipped to v_max;
  double human_margin_gain = 1.0;  // BaselineParams::human_margin × this in its solve
};

class FormationBaseline {
 public:
  explicit FormationBaseline(const WorldModel& model, BaselineParams params = {});

  // The joint action for the env's current (true) state. Precondition: !env.done().
  JointAction Act(const Env& env);

  // The action of `robot` alone in `state`, which need not be the truth: Env's residual
  // mode passes the robot's own perception of the world, so what it adds to the learned
  // action is what the robot itself could compute.
  // `adjustment` applies to this robot's solve.
  std::array<double, kActionDim> ActFor(const WorldState& state, int robot,
                                        const ControllerAdjustment& adjustment = {});

  // ORCA velocities of the three robots (world frame) for `state`, solved with robot
  // `adjusted`'s `adjustment` (−1: none); exposed for tests.
  std::array<Vec2, kNumRobots> DesiredVelocities(const WorldState& state, int adjusted = -1,
                                                 const ControllerAdjustment& adjustment = {});

  const BaselineParams& params() const { return params_; }

 private:
  Vec2 LeaderPreferred(const WorldState& state) const;
  Vec2 FollowerPreferred(const WorldState& state, int follower) const;
  double SafeForwardAction(const WorldState& state, int robot, double a0) const;
  double MinTimeToCollision(const WorldState& state, int robot, Vec2 velocity) const;
  std::array<double, kActionDim> RobotAction(const WorldState& state, int robot, Vec2 u) const;

  WorldModel model_;
  BaselineParams params_;
  OrcaSolver solver_;              // separate from the env's pedestrian solver
  std::vector<OrcaAgent> agents_;  // robots first, then pedestrians (scratch)
  std::vector<Vec2> velocities_;
};

// The controller that a residual policy trained in `trained` corrects: the baseline's
// defaults with the world's controller_* fields.
BaselineParams ControllerParams(const WorldModel& trained);
// The same from the two fields as a policy file carries them.
BaselineParams ControllerParams(bool full_avoidance_of_humans, double human_margin);

// Whether `controller` departs from the paper's baseline in a field that a scenario or a
// policy file can set (the controller_* fields), so that rows and refusals can say so.
bool ChangesTheController(const BaselineParams& controller);

// Residual control (WorldModel::residual_scale): each robot's executed action is the
// formation controller run on that robot's own perception plus scale·residual, clipped to
// [−1, 1]. Env applies it in residual mode; evaluation applies it to a residual policy's
// actions in a world without it, so the policy carries its controller with it.
class ResidualController {
 public:
  // tracker: the filter the controller ran on the perceptions of the policy's training
  // world (ControllerTrackerOf that world, in a world without a tracker). controller:
  // ControllerParams of that world.
  ResidualController(const WorldModel& model, const TrackerSettings& tracker,
                     const BaselineParams& controller = {});

  // Precondition: !env.done(). A non-finite residual component passes through unchanged,
  // so the world still ends the episode on it. The filter restarts at every episode's first
  // step and advances once per env step (a second call in the same step reuses it).
  JointAction Executed(const Env& env, const JointAction& residual, double scale);

 private:
  void Track(const Env& env);
  // Robot `robot`'s (finite) action (a0, a1) as a change to its solve (in-solve modes).
  ControllerAdjustment Adjustment(int robot, double a0, double a1, double scale) const;

  FormationBaseline baseline_;
  PerceptionTracker tracker_;
  // Per robot: the world as it perceives it (filtered), for the controller.
  std::array<WorldState, kNumRobots> estimate_;
  ResidualMode mode_;
  double v_max_;
};

// Plays `episodes` episodes of circle_crossing(humans=h,profile=...) for every h with the
// baseline (scenario h's episodes seeded seed + h·1'000'000 + k, so the default seed gives
// EvalSeed(h)) and returns one row per h, method "ORCA-formation". Errors: a bad profile.
Result<std::vector<EvalRow>> EvaluateBaseline(const std::vector<int>& humans_list, int episodes,
                                              uint64_t seed = kEvalSeedBase,
                                              const std::string& profile = "paper",
                                              const BaselineParams& params = {});

}  // namespace cemrrl::sim
