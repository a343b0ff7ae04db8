// The social formation navigation world (docs/behaviour.md §1–3): an immutable WorldModel
// (what the scenario and profile fix) and a mutable WorldState stepped by free functions
// (MuJoCo's model/data split). Robots: leader 0, followers 1 and 2. Pedestrians: ORCA agents
// that do not see the robots.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/sim/geometry.h"
#include "cemrrl/sim/orca.h"

namespace cemrrl::sim {

inline constexpr int kNumRobots = 3;
inline constexpr int kActionDim = 2;  // per robot

enum class Profile { kPaper, kReference };
enum class Kinematics { kUnicycle, kHolonomic };
// Ours: how a residual policy's action a (each component in [−1, 1]) acts on the controller
// (WorldModel::residual_mode).
enum class ResidualMode { kAction, kPreferred, kParameters };
// Precedence when several hold in one step: collision > success > timeout.
enum class Outcome { kRunning, kSuccess, kCollision, kTimeout };
const char* OutcomeName(Outcome o);
const char* ResidualModeName(ResidualMode m);  // as the scenario parameter spells it
// Ours: how a position tracker (perception_filter, residual_filter) predicts an agent one
// step on. The world moves each agent by its new velocity, and that new velocity is what is
// perceived after the step, so the measured velocity is the one that moved it:
// - kLastVelocity: by the last estimate's velocity, the one measured a step earlier. It lags
//   by a step whenever an agent turns, brakes or accelerates (every tracked run before
//   2026-12-22 used it, so it stays the default);
// - kMeasuredVelocity: by the velocity measured now, which does not lag.
enum class TrackerPrediction { kLastVelocity, kMeasuredVelocity };
const char* TrackerPredictionName(TrackerPrediction p);  // as the scenario parameter spells it
// The inverse of TrackerPredictionName; nullopt for a name that is neither.
std::optional<TrackerPrediction> TrackerPredictionFromName(std::string_view name);
// One position tracker: the gain of its filter in (0, 1] (1: it passes perceptions
// through), how it predicts an agent one step on, and whether each robot takes its own
// velocity along its heading (WorldModel::tracker_self_along_heading).
struct TrackerSettings {
  double gain = 1.0;
  TrackerPrediction prediction = TrackerPrediction::kLastVelocity;
  bool self_along_heading = false;
};

// Reward constants of docs/behaviour.md §3; the profile picks the branch structure.
struct RewardParams {
  double collision = -0.25;        // paper: −0.25; reference leader −5, follower −33.5 + F(e)
  double follower_collision = -0.25;
  double discomfort_dist = 0.2;    // d_min below this is discomfort
  double discomfort_scale = 0.5;   // paper 0.5·d − 0.1; reference 2.5·(d − 0.2)
  double success = 100.0;          // paper 100; reference 10
  double progress_scale = 0.0;     // reference: 2·(‖p_t − g‖ − ‖p_{t+1} − g‖)
  // Ours, off in both profiles (deploy/configs/shaped.pbtxt turns them on): a constant
  // added to every non-collision follower reward, so that staying alive out of formation
  // is not worse than crashing; and potential-based formation shaping k·(e_t − e_{t+1}).
  double formation_offset = 0.0;
  double formation_progress = 0.0;
  // Ours, off in both profiles: a constant on every leader step that neither collides nor
  // reaches the goal (< 0: a time cost; the progress term alone lets the leader wait for free).
  double leader_step = 0.0;
  // Ours, off in both profiles: the discomfort penalty is added to the robot's other terms
  // instead of replacing them. As written (if/else), a follower out of formation (-2 per
  // step) earns about 1.9 more per step by staying within 0.2 m of a pedestrian, and a leader
  // there loses its progress term, so approaching a pedestrian is paid and shaping breaks.
  bool discomfort_additive = false;
};

struct WorldModel {
  Profile profile = Profile::kPaper;
  int num_humans = 5;
  // Ours (0: off): above num_humans, each episode draws its number of pedestrians uniformly
  // from [num_humans, humans_max], so one policy trains on every density it will meet.
  int humans_max = 0;
  double time_step = 0.25;  // s
  int max_steps = 84;       // episode truncated after this many steps (21 s paper)

  // Robots.
  Kinematics kinematics = Kinematics::kUnicycle;
  double robot_radius = 0.3;
  double robot_v_pref = 1.0;
  double v_max = 1.0;              // m/s
  double w_max = 1.5707963267948966;  // rad/s (unicycle)
  double holonomic_gain = 1.3;     // reference: a = clip(1.3·tanh(u)), norm ≤ v_max

  // Pedestrians (ORCA).
  double human_radius = 0.3;
  double human_v_pref = 1.0;
  OrcaParams orca;
  double circle_radius = 5.0;
  Vec2 circle_center{0.0, 0.0};
  double start_jitter = 0.5;       // each coordinate ± this
  double min_start_separation = 0.8;

  // Robot layout and formation (leader frame: y along leader start→goal, x to its right).
  Vec2 leader_start{0.0, -4.0};
  Vec2 leader_goal{0.0, 4.0};
  bool randomize_layout = true;    // rotate the whole robot layout by φ ~ U[0, 2π)
  std::array<Vec2, 2> follower_start_offsets{Vec2{2.0, 0.0}, Vec2{-2.0, 0.0}};
  std::array<Vec2, 2> formation_offsets{Vec2{1.5, -1.3229}, Vec2{-1.5, -1.3229}};
  // true: f^i is in the travel frame (rotated with the layout) and follower i's goal is
  // leader goal + R·f^i. false (reference): f^i is world-frame and follower i's goal is
  // leader goal + follower_goal_offsets[i] (the code's (±1.5, 2.677)).
  bool formation_in_travel_frame = true;
  std::array<Vec2, 2> follower_goal_offsets{Vec2{1.5, -1.323}, Vec2{-1.5, -1.323}};
  bool dmin_counts_robots = true;         // reference: pedestrians only

  // Noise (σ of Gaussian), on observations and on executed actions.
  double obs_noise = 0.05;
  double action_noise = 0.05;

  // Unprecedented behaviours: pedestrian index, time (s); −1 = off.
  int stop_ped = -1;
  double stop_at = 0.0;
  int reverse_ped = -1;
  double reverse_at = 0.0;

  RewardParams rewards;
  int k_nearest = 5;  // pedestrian rows in the MLP observation view
  // Ours, 0 (off) in both profiles: residual control. When > 0 a robot's action a is a
  // correction to the scripted formation controller run on that robot's own perception:
  // Env executes clip(base + residual_scale·a, −1, 1). A zero action is the controller.
  double residual_scale = 0.0;
  // Ours, residual control only: the controller smooths each perceived position over time,
  // estimate ← prediction + residual_filter·(measurement − prediction), the prediction moving
  // the last estimate one step on (tracker_prediction); 1 = no filter.
  double residual_filter = 1.0;
  // Ours, residual control only, with s = residual_scale:
  // - kAction: the executed action is clip(controller + s·a, −1, 1);
  // - kPreferred: a shifts the robot's preferred velocity by s·v_max·a (along its heading and
  //   to its left) before the controller's ORCA solve and safety filter, which then make the
  //   request collision-aware;
  // - kParameters: a sets two of the controller's parameters for this robot and step: its
  //   preferred velocity × (1 + s·a0) and the margin around pedestrians in its solve,
  //   human_margin·(1 + s·a1). The policy tunes the controller as it goes.
  ResidualMode residual_mode = ResidualMode::kAction;
  // Ours, 1 (off) in both profiles: every robot tracks what it perceives, as a perception
  // stack would, with the same filter (gain perception_filter), and everything downstream
  // reads the estimate: the policy's views, the intrinsic learner's joint view and the
  // residual controller. With it the policy sees exactly what its controller acts on.
  double perception_filter = 1.0;
  // Ours: the prediction of both trackers above (TrackerPrediction).
  TrackerPrediction tracker_prediction = TrackerPrediction::kLastVelocity;
  // Ours, off in both profiles: each robot's tracker takes its own velocity as the measured
  // one projected onto the heading the robot faces now (sim::AlongHeading). A unicycle moves
  // only along its heading, and the world turned it after moving it, so the measured
  // velocity points along the heading it had: the projection is the velocity it carries into
  // the next step, and it drops the noise across the heading.
  bool tracker_self_along_heading = false;
  // Ours, residual control only: the controller a residual policy corrects, by two of its
  // parameters (sim::BaselineParams; the defaults are the paper's ORCA baseline's). ORCA
  // lets each agent take half of avoiding another, but pedestrians do not see the robots:
  // controller_full_avoidance makes the robots take all of it for pedestrians, and
  // controller_human_margin is the clearance the robots' solve adds to pedestrians.
  bool controller_full_avoidance = false;
  double controller_human_margin = 0.3;
};

// The tracker each robot of `model` runs on what it perceives (perception_filter).
TrackerSettings PerceptionTrackerOf(const WorldModel& model);
// The filter that a residual policy's controller in `model` ran on the raw perception: the
// robots' tracker or its own (residual_filter). The scenario refuses both at once, so a world
// without a tracker reproduces it with this one filter.
TrackerSettings ControllerTrackerOf(const WorldModel& model);

struct Agent {
  Vec2 position;
  Vec2 velocity;
  double heading = 0.0;  // rad (robots; pedestrians face their velocity)
  Vec2 goal;
  Vec2 start;
  double radius = 0.3;
  double v_pref = 1.0;
};

struct WorldState {
  std::array<Agent, kNumRobots> robots;  // goal of a follower = leader goal + its slot
  std::vector<Agent> humans;
  std::vector<bool> human_stopped;
  double layout_angle = 0.0;             // φ
  std::array<Vec2, 2> formation_world;   // formation offsets f^i rotated into the world
  int step = 0;
  double time = 0.0;
  Outcome outcome = Outcome::kRunning;
};

// Result of one step; rewards[i] is robot i's extrinsic reward.
struct StepResult {
  std::array<double, kNumRobots> rewards{};
  std::array<double, kNumRobots> d_min{};            // swept separation (docs/behaviour.md §2)
  std::array<double, 2> formation_error{};           // e^i after the move, followers 1, 2
  bool terminated = false;  // collision or success: no bootstrapping past it
  bool truncated = false;   // time limit, or numerical trouble
  bool numerical_error = false;  // a NaN/Inf action or velocity: nothing moved, episode ended
  Outcome outcome = Outcome::kRunning;
  // Who collided this step (bit i = robot i), with a pedestrian / with another robot.
  uint8_t hit_pedestrian = 0, hit_robot = 0;
};

// Robot actions in policy space: each component in [−1, 1] (tanh output), robot-major.
using JointAction = std::array<double, kNumRobots * kActionDim>;

// Samples a new episode's start (pedestrians by rejection, robot layout) into *state.
// Every agent starts at rest, heading toward its goal (our choice).
void ResetWorld(const WorldModel& model, Rng& rng, WorldState* state);

// One simulation step in the order of docs/behaviour.md §2. `rng` supplies the action
// noise; `orca` is the env's solver (scratch reuse). Must not be called once
// state->outcome != kRunning. Actions are clipped to [−1, 1]; noise is added to the executed
// command and clipped again to the bounds. A robot–robot collision ends the episode in both
// profiles. A NaN/Inf action or velocity sets numerical_error, moves nothing and ends the
// episode (truncated). No allocation in steady state (per-thread scratch).
StepResult StepWorld(const WorldModel& model, const JointAction& action, Rng& rng,
                     OrcaSolver* orca, WorldState* state);

// The pedestrians' half of StepWorld alone: the scripted behaviours, ORCA among
// pedestrians, their move, and the clock; the robots are left where they are. Pedestrians
// never see the robots, so stepped from the true state this is their exact future whatever
// the robots do (what a privileged planner may know). Bit for bit what StepWorld does to them.
void StepPedestrians(const WorldModel& model, OrcaSolver* orca, WorldState* state);

// Maps a policy-space action to the executed command before noise: unicycle
// (v, w) = (a0·v_max, a1·w_max); holonomic (vx, vy) = ClipNorm(gain·v_max·(a0, a1), v_max),
// i.e. the reference's 1.3·tanh(u) norm-clipped to 1, since a = tanh(u) already.
Vec2 ActionToCommand(const WorldModel& model, double a0, double a1);

// Formation error e^i = ‖p^i − p⁰ − f^i‖ for follower i ∈ {1, 2}.
double FormationError(const WorldState& state, int follower);

}  // namespace cemrrl::sim
