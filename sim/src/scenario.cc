// Scenario registry, "name(k=v,...)" parser and the parameter table that makes every
// WorldModel field settable by name. The built-in registrations live in this file on
// purpose: a static library drops object files nobody references, and MakeScenario is.
#include "cemrrl/sim/scenario.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <mutex>
#include <optional>
#include <system_error>

#include "cemrrl/sim/baseline.h"
#include "cemrrl/sim/observation.h"

namespace cemrrl::sim {
namespace {

struct Registered {
  std::string description;
  ScenarioFactory factory;
};

std::map<std::string, Registered>& Registry() {
  static std::map<std::string, Registered> registry;
  return registry;
}
std::mutex& RegistryMutex() {
  static std::mutex mu;
  return mu;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const std::string& s : v) {
    if (!out.empty()) out += ", ";
    out += s;
  }
  return out;
}

// ---- value parsers --------------------------------------------------------------------

Status BadValue(std::string_view key, std::string_view value, std::string_view want) {
  return InvalidArgument("scenario parameter '" + std::string(key) + "': bad value '" +
                         std::string(value) + "' (expected " + std::string(want) + ")");
}

Result<double> ParseDouble(std::string_view key, std::string_view v) {
  double x = 0.0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  if (ec != std::errc() || end != v.data() + v.size() || !std::isfinite(x)) {
    return BadValue(key, v, "a finite number");
  }
  return x;
}

Result<int> ParseInt(std::string_view key, std::string_view v) {
  int x = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  if (ec != std::errc() || end != v.data() + v.size()) return BadValue(key, v, "an integer");
  return x;
}

Result<bool> ParseBool(std::string_view key, std::string_view v) {
  if (v == "1" || v == "true") return true;
  if (v == "0" || v == "false") return false;
  return BadValue(key, v, "0, 1, true or false");
}

// ---- the parameter table ----------------------------------------------------------------
// One row per name the scenario string accepts: the setter the parser calls, the getter the
// listing (`cemrrl scenarios`, `cemrrl config --resolved`) prints, and the help it shows, so
// what is parsed and what is documented come from the same row.

using Setter = std::function<Status(WorldModel&, std::string_view key, std::string_view v)>;
// The value as the scenario string would write it; nullopt where one value cannot say it
// (noise when obs_noise and action_noise differ).
using Getter = std::function<std::optional<std::string>(const WorldModel&)>;

// When BuildModel applies a row: the profile preset before everything, the time limit after
// everything (it needs the final Δt and profile), the rest in between.
enum class Stage { kPreset, kField, kLast };

struct ParamRow {
  std::string name;
  std::string help;
  Setter set;
  Getter get;
  Stage stage = Stage::kField;
};

std::string FormatDouble(double x) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), x);
  return ec == std::errc() ? std::string(buf, end) : std::to_string(x);
}

template <typename T>
using Access = std::function<T*(WorldModel&)>;

// Reads through the same accessor the setter writes through (const_cast: the accessor only
// computes an address).
template <typename T>
const T& Read(const Access<T>& at, const WorldModel& m) {
  return *at(const_cast<WorldModel&>(m));
}

ParamRow DoubleRow(std::string name, std::string help, Access<double> at) {
  return {std::move(name), std::move(help),
          [at](WorldModel& m, std::string_view k, std::string_view v) -> Status {
            CEMRRL_ASSIGN_OR_RETURN(*at(m), ParseDouble(k, v));
            return OkStatus();
          },
          [at](const WorldModel& m) -> std::optional<std::string> {
            return FormatDouble(Read(at, m));
          }};
}
ParamRow IntRow(std::string name, std::string help, Access<int> at) {
  return {std::move(name), std::move(help),
          [at](WorldModel& m, std::string_view k, std::string_view v) -> Status {
            CEMRRL_ASSIGN_OR_RETURN(*at(m), ParseInt(k, v));
            return OkStatus();
          },
          [at](const WorldModel& m) -> std::optional<std::string> {
            return std::to_string(Read(at, m));
          }};
}
ParamRow BoolRow(std::string name, std::string help, Access<bool> at) {
  return {std::move(name), std::move(help),
          [at](WorldModel& m, std::string_view k, std::string_view v) -> Status {
            CEMRRL_ASSIGN_OR_RETURN(*at(m), ParseBool(k, v));
            return OkStatus();
          },
          [at](const WorldModel& m) -> std::optional<std::string> {
            return Read(at, m) ? "true" : "false";
          }};
}

#define CEMRRL_FIELD(expr) [](WorldModel& m) { return &(expr); }

// name_x, name_y of a Vec2.
void AddVec(std::vector<ParamRow>& t, const std::string& name, const std::string& help,
            Vec2 WorldModel::*f) {
  t.push_back(DoubleRow(name + "_x", help + ", x (m)", [f](WorldModel& m) { return &(m.*f).x; }));
  t.push_back(DoubleRow(name + "_y", help + ", y (m)", [f](WorldModel& m) { return &(m.*f).y; }));
}
// name1_x ... name2_y of a follower pair.
void AddPair(std::vector<ParamRow>& t, const std::string& name, const std::string& help,
             std::array<Vec2, 2> WorldModel::*f) {
  for (int i = 0; i < 2; ++i) {
    const std::string n = name + std::to_string(i + 1);
    const std::string h = help + ", follower " + std::to_string(i + 1);
    t.push_back(DoubleRow(n + "_x", h + ", x (m)", [f, i](WorldModel& m) { return &(m.*f)[i].x; }));
    t.push_back(DoubleRow(n + "_y", h + ", y (m)", [f, i](WorldModel& m) { return &(m.*f)[i].y; }));
  }
}

Status SetKinematics(WorldModel& m, std::string_view k, std::string_view v) {
  if (v == "unicycle") m.kinematics = Kinematics::kUnicycle;
  else if (v == "holonomic") m.kinematics = Kinematics::kHolonomic;
  else return BadValue(k, v, "unicycle or holonomic");
  return OkStatus();
}

Status SetResidualMode(WorldModel& m, std::string_view k, std::string_view v) {
  if (v == "action") m.residual_mode = ResidualMode::kAction;
  else if (v == "preferred") m.residual_mode = ResidualMode::kPreferred;
  else if (v == "parameters") m.residual_mode = ResidualMode::kParameters;
  else return BadValue(k, v, "action, preferred or parameters");
  return OkStatus();
}

Status SetTrackerPrediction(WorldModel& m, std::string_view k, std::string_view v) {
  const std::optional<TrackerPrediction> p = TrackerPredictionFromName(v);
  if (!p) return BadValue(k, v, "last_velocity or measured_velocity");
  m.tracker_prediction = *p;
  return OkStatus();
}

Status SetNoise(WorldModel& m, std::string_view k, std::string_view v) {
  CEMRRL_ASSIGN_OR_RETURN(const double sigma, ParseDouble(k, v));
  m.obs_noise = sigma;
  m.action_noise = sigma;
  return OkStatus();
}

// Reference: the code's timeout at limit − 1 gives 81 steps for 20 s (docs/behaviour.md §1),
// i.e. one step more than limit / Δt.
int StepsForTimeLimit(const WorldModel& m, double seconds) {
  const int steps = static_cast<int>(std::lround(seconds / m.time_step));
  return m.profile == Profile::kReference ? steps + 1 : steps;
}
double TimeLimitOf(const WorldModel& m) {
  return (m.profile == Profile::kReference ? m.max_steps - 1 : m.max_steps) * m.time_step;
}

Status NoSetter(WorldModel&, std::string_view, std::string_view) { return OkStatus(); }

const std::vector<ParamRow>& ParamTable() {
  static const std::vector<ParamRow> table = [] {
    std::vector<ParamRow> t;
    t.push_back({"profile", "preset applied before every other parameter: paper or reference",
                 NoSetter,
                 [](const WorldModel& m) -> std::optional<std::string> {
                   return m.profile == Profile::kReference ? "reference" : "paper";
                 },
                 Stage::kPreset});
    t.push_back(IntRow("humans", "number of ORCA pedestrians", CEMRRL_FIELD(m.num_humans)));
    t.push_back(IntRow("humans_max",
                       "ours, 0 = off: each episode draws its number of pedestrians uniformly "
                       "from [humans, humans_max] (a mix of densities)",
                       CEMRRL_FIELD(m.humans_max)));
    t.push_back(DoubleRow("time_step", "simulation step Δt (s)", CEMRRL_FIELD(m.time_step)));
    t.push_back(IntRow("max_steps", "steps before the episode is truncated (timeout)",
                       CEMRRL_FIELD(m.max_steps)));
    t.push_back({"time_limit",
                 "episode length (s), applied after time_step: sets max_steps (reference: one "
                 "step more)",
                 NoSetter,
                 [](const WorldModel& m) -> std::optional<std::string> {
                   return FormatDouble(TimeLimitOf(m));
                 },
                 Stage::kLast});
    t.push_back({"kinematics", "robot motion model: unicycle (v, ω) or holonomic (vx, vy)",
                 SetKinematics,
                 [](const WorldModel& m) -> std::optional<std::string> {
                   return m.kinematics == Kinematics::kHolonomic ? "holonomic" : "unicycle";
                 }});
    t.push_back(DoubleRow("robot_radius", "robot radius (m)", CEMRRL_FIELD(m.robot_radius)));
    t.push_back(DoubleRow("robot_v_pref", "robot preferred speed (m/s)",
                          CEMRRL_FIELD(m.robot_v_pref)));
    t.push_back(DoubleRow("v_max", "robot top speed (m/s)", CEMRRL_FIELD(m.v_max)));
    t.push_back(DoubleRow("w_max", "unicycle top turn rate (rad/s)", CEMRRL_FIELD(m.w_max)));
    t.push_back(DoubleRow("holonomic_gain", "holonomic command = clip(gain·v_max·action)",
                          CEMRRL_FIELD(m.holonomic_gain)));
    t.push_back(DoubleRow("human_radius", "pedestrian radius (m)", CEMRRL_FIELD(m.human_radius)));
    t.push_back(DoubleRow("human_v_pref", "pedestrian preferred speed (m/s)",
                          CEMRRL_FIELD(m.human_v_pref)));
    t.push_back(DoubleRow("orca_neighbor_dist", "ORCA: agents farther than this are ignored (m)",
                          CEMRRL_FIELD(m.orca.neighbor_dist)));
    t.push_back(IntRow("orca_max_neighbors", "ORCA: nearest agents considered",
                       CEMRRL_FIELD(m.orca.max_neighbors)));
    t.push_back(DoubleRow("orca_time_horizon", "ORCA: collision-avoidance horizon (s)",
                          CEMRRL_FIELD(m.orca.time_horizon)));
    t.push_back(DoubleRow("orca_radius_padding", "ORCA: radius margin (m)",
                          CEMRRL_FIELD(m.orca.radius_padding)));
    t.push_back(DoubleRow("circle_radius", "pedestrians start and aim on this circle (m)",
                          CEMRRL_FIELD(m.circle_radius)));
    AddVec(t, "circle_center", "centre of the pedestrians' circle", &WorldModel::circle_center);
    t.push_back(DoubleRow("start_jitter", "pedestrian start/goal jitter, each coordinate ± (m)",
                          CEMRRL_FIELD(m.start_jitter)));
    t.push_back(DoubleRow("min_start_separation", "least distance between sampled starts (m)",
                          CEMRRL_FIELD(m.min_start_separation)));
    AddVec(t, "leader_start", "leader start", &WorldModel::leader_start);
    AddVec(t, "leader_goal", "leader goal", &WorldModel::leader_goal);
    t.push_back(BoolRow("randomize_layout", "rotate the robot layout by a random angle each episode",
                        CEMRRL_FIELD(m.randomize_layout)));
    AddPair(t, "follower_start", "start offset from the leader's start",
            &WorldModel::follower_start_offsets);
    AddPair(t, "formation", "formation slot f^i relative to the leader",
            &WorldModel::formation_offsets);
    AddPair(t, "follower_goal", "goal offset from the leader's goal (when not in travel frame)",
            &WorldModel::follower_goal_offsets);
    t.push_back(BoolRow("formation_in_travel_frame",
                        "formation slots rotate with the layout (false: world frame, reference)",
                        CEMRRL_FIELD(m.formation_in_travel_frame)));
    t.push_back(BoolRow("dmin_counts_robots",
                        "the discomfort distance d_min counts other robots, not only pedestrians",
                        CEMRRL_FIELD(m.dmin_counts_robots)));
    t.push_back({"noise", "sets obs_noise and action_noise together", SetNoise,
                 [](const WorldModel& m) -> std::optional<std::string> {
                   if (m.obs_noise != m.action_noise) return std::nullopt;
                   return FormatDouble(m.obs_noise);
                 }});
    t.push_back(DoubleRow("obs_noise", "σ of Gaussian noise on perceived positions, velocities",
                          CEMRRL_FIELD(m.obs_noise)));
    t.push_back(DoubleRow("action_noise", "σ of Gaussian noise on executed commands",
                          CEMRRL_FIELD(m.action_noise)));
    t.push_back(IntRow("stop_ped", "pedestrian that stops suddenly (-1: none)",
                       CEMRRL_FIELD(m.stop_ped)));
    t.push_back(DoubleRow("stop_at", "time it stops (s)", CEMRRL_FIELD(m.stop_at)));
    t.push_back(IntRow("reverse_ped", "pedestrian that turns back (-1: none)",
                       CEMRRL_FIELD(m.reverse_ped)));
    t.push_back(DoubleRow("reverse_at", "time it turns back (s)", CEMRRL_FIELD(m.reverse_at)));
    t.push_back(DoubleRow("reward_collision", "leader's reward for a collision",
                          CEMRRL_FIELD(m.rewards.collision)));
    t.push_back(DoubleRow("reward_follower_collision",
                          "follower's reward for a collision (reference adds F(e))",
                          CEMRRL_FIELD(m.rewards.follower_collision)));
    t.push_back(DoubleRow("reward_discomfort_dist", "d_min below this is discomfort (m)",
                          CEMRRL_FIELD(m.rewards.discomfort_dist)));
    t.push_back(DoubleRow("reward_discomfort_scale",
                          "k in the discomfort reward k·(d_min − reward_discomfort_dist)",
                          CEMRRL_FIELD(m.rewards.discomfort_scale)));
    t.push_back(DoubleRow("reward_success", "leader's reward for reaching its goal",
                          CEMRRL_FIELD(m.rewards.success)));
    t.push_back(DoubleRow("reward_progress_scale",
                          "k in the leader's progress reward k·(‖p_t − g‖ − ‖p_t+1 − g‖)",
                          CEMRRL_FIELD(m.rewards.progress_scale)));
    t.push_back(DoubleRow("reward_formation_offset",
                          "ours: constant on every non-collision follower reward",
                          CEMRRL_FIELD(m.rewards.formation_offset)));
    t.push_back(DoubleRow("reward_formation_progress",
                          "ours: k in the follower shaping k·(e_t − e_t+1)",
                          CEMRRL_FIELD(m.rewards.formation_progress)));
    t.push_back(DoubleRow("reward_leader_step",
                          "ours: constant on every leader step without collision or goal",
                          CEMRRL_FIELD(m.rewards.leader_step)));
    t.push_back(BoolRow("reward_discomfort_additive",
                        "ours: the discomfort penalty adds to the other terms instead of "
                        "replacing them",
                        CEMRRL_FIELD(m.rewards.discomfort_additive)));
    t.push_back(IntRow("k_nearest", "pedestrian rows in the MLP observation (nearest first)",
                       CEMRRL_FIELD(m.k_nearest)));
    t.push_back(DoubleRow("residual_scale",
                          "ours: > 0 makes actions corrections of this scale to the scripted "
                          "controller run on each robot's perception (0: off)",
                          CEMRRL_FIELD(m.residual_scale)));
    t.push_back(DoubleRow("residual_filter",
                          "ours: gain of the residual controller's position filter (1: none)",
                          CEMRRL_FIELD(m.residual_filter)));
    t.push_back({"residual_mode",
                 "ours: how a residual action acts on the controller: action (added to its "
                 "action), preferred (shifts its preferred velocity before its ORCA solve) or "
                 "parameters (scales its preferred velocity and pedestrian margin)",
                 SetResidualMode, [](const WorldModel& m) -> std::optional<std::string> {
                   return ResidualModeName(m.residual_mode);
                 }});
    t.push_back(DoubleRow("perception_filter",
                          "ours: gain of each robot's position tracker, read by the policy, "
                          "the intrinsic learner and the residual controller (1: none)",
                          CEMRRL_FIELD(m.perception_filter)));
    t.push_back({"tracker_prediction",
                 "ours: how the position trackers predict an agent one step on: by the "
                 "velocity measured a step earlier (last_velocity) or the one measured now "
                 "(measured_velocity), which moved it",
                 SetTrackerPrediction, [](const WorldModel& m) -> std::optional<std::string> {
                   return TrackerPredictionName(m.tracker_prediction);
                 }});
    t.push_back(BoolRow("tracker_self_along_heading",
                        "ours: each robot's tracker takes its own velocity along the heading it "
                        "faces now (a unicycle moves only along its heading), for the policy "
                        "and the residual controller",
                        CEMRRL_FIELD(m.tracker_self_along_heading)));
    t.push_back(BoolRow("controller_full_avoidance",
                        "ours, residual control: the controller takes all of avoiding a "
                        "pedestrian (who does not see the robots) instead of ORCA's half",
                        CEMRRL_FIELD(m.controller_full_avoidance)));
    t.push_back(DoubleRow("controller_human_margin",
                          "ours, residual control: clearance the controller's solve adds to "
                          "pedestrians (m)",
                          CEMRRL_FIELD(m.controller_human_margin)));
    return t;
  }();
  return table;
}

#undef CEMRRL_FIELD

const ParamRow* FindParam(std::string_view name) {
  for (const ParamRow& row : ParamTable()) {
    if (row.name == name) return &row;
  }
  return nullptr;
}

std::string ValidParamNames() {
  std::vector<std::string> names;
  for (const ParamRow& row : ParamTable()) names.push_back(row.name);
  std::sort(names.begin(), names.end());
  return Join(names);
}

// Ranges that would break the simulator or the observation builders.
Status Validate(const WorldModel& m) {
  auto bad = [](const std::string& what) {
    return InvalidArgument("scenario: " + what);
  };
  if (m.num_humans < 0 || m.num_humans > kMaxObservedHumans) {
    return bad("humans=" + std::to_string(m.num_humans) + " out of [0, " +
               std::to_string(kMaxObservedHumans) + "]");
  }
  if (m.humans_max != 0 && (m.humans_max <= m.num_humans || m.humans_max > kMaxObservedHumans)) {
    return bad("humans_max=" + std::to_string(m.humans_max) + " must be 0 (off) or in (humans=" +
               std::to_string(m.num_humans) + ", " + std::to_string(kMaxObservedHumans) + "]");
  }
  if (m.time_step <= 0.0) return bad("time_step must be > 0");
  if (m.max_steps <= 0) return bad("max_steps (time_limit) must give at least 1 step");
  if (m.k_nearest < 0) return bad("k_nearest must be >= 0");
  if (m.obs_noise < 0.0 || m.action_noise < 0.0) return bad("noise must be >= 0");
  if (!(m.residual_scale >= 0.0 && m.residual_scale <= 2.0)) {
    return bad("residual_scale must lie in [0, 2] (0: off)");
  }
  if (!(m.residual_filter > 0.0 && m.residual_filter <= 1.0)) {
    return bad("residual_filter must lie in (0, 1] (1: no filter)");
  }
  if (!(m.perception_filter > 0.0 && m.perception_filter <= 1.0)) {
    return bad("perception_filter must lie in (0, 1] (1: no filter)");
  }
  const bool tracks =
      m.perception_filter < 1.0 || (m.residual_scale > 0.0 && m.residual_filter < 1.0);
  if (m.tracker_prediction != TrackerPrediction::kLastVelocity && !tracks) {
    return bad(std::string("tracker_prediction=") + TrackerPredictionName(m.tracker_prediction) +
               " needs a tracker: perception_filter < 1, or residual_filter < 1 with "
               "residual_scale > 0");
  }
  if (m.tracker_self_along_heading && !tracks) {
    return bad("tracker_self_along_heading=true needs a tracker: perception_filter < 1, or "
               "residual_filter < 1 with residual_scale > 0");
  }
  if (m.tracker_self_along_heading && m.kinematics != Kinematics::kUnicycle) {
    return bad("tracker_self_along_heading=true needs kinematics=unicycle (a holonomic robot "
               "does not move along its heading)");
  }
  if (m.residual_mode != ResidualMode::kAction && m.residual_scale <= 0.0) {
    return bad(std::string("residual_mode=") + ResidualModeName(m.residual_mode) +
               " needs residual_scale > 0 (residual control)");
  }
  if (m.residual_mode == ResidualMode::kParameters && m.residual_scale >= 1.0) {
    return bad("residual_mode=parameters needs residual_scale < 1 (a factor 1 + scale*a "
               "must stay positive)");
  }
  if (m.perception_filter < 1.0 && m.residual_filter < 1.0) {
    return bad("perception_filter and residual_filter both filter: the residual controller "
               "already reads the tracked perception, so set residual_filter=1");
  }
  if (!(m.controller_human_margin >= 0.0 && m.controller_human_margin <= 1.0)) {
    return bad("controller_human_margin must lie in [0, 1] m");
  }
  if (ChangesTheController(ControllerParams(m)) && m.residual_scale <= 0.0) {
    return bad("controller_full_avoidance and controller_human_margin set the controller of "
               "residual control: they need residual_scale > 0");
  }
  if (m.stop_ped < -1 || m.stop_ped >= m.num_humans) {
    return bad("stop_ped=" + std::to_string(m.stop_ped) + " is not -1 or a pedestrian index");
  }
  if (m.reverse_ped < -1 || m.reverse_ped >= m.num_humans) {
    return bad("reverse_ped=" + std::to_string(m.reverse_ped) +
               " is not -1 or a pedestrian index");
  }
  return OkStatus();
}

Result<Profile> ParseProfile(const ScenarioParams& params) {
  const auto it = params.find("profile");
  if (it == params.end() || it->second == "paper") return Profile::kPaper;
  if (it->second == "reference") return Profile::kReference;
  return BadValue("profile", it->second, "paper or reference");
}

// Profile preset, then the scenario's own defaults, then every given parameter.
Result<WorldModel> BuildModel(const ScenarioParams& params,
                              const std::function<void(WorldModel&)>& scenario_defaults) {
  CEMRRL_ASSIGN_OR_RETURN(const Profile profile, ParseProfile(params));
  WorldModel m = ProfilePreset(profile);
  scenario_defaults(m);
  std::optional<double> time_limit;
  for (const auto& [key, value] : params) {
    const ParamRow* row = FindParam(key);
    if (row == nullptr) {
      return InvalidArgument("unknown scenario parameter '" + key + "'; valid: " +
                             ValidParamNames());
    }
    if (row->stage == Stage::kPreset) continue;
    if (row->stage == Stage::kLast) {
      CEMRRL_ASSIGN_OR_RETURN(time_limit, ParseDouble(key, value));
      continue;
    }
    CEMRRL_RETURN_IF_ERROR(row->set(m, key, value));
  }
  if (time_limit) m.max_steps = StepsForTimeLimit(m, *time_limit);
  m.orca.time_step = m.time_step;
  CEMRRL_RETURN_IF_ERROR(Validate(m));
  return m;
}

// ---- "name(k=v,...)" ------------------------------------------------------------------

Status Malformed(std::string_view spec, size_t pos, const std::string& why) {
  return InvalidArgument("malformed scenario string '" + std::string(spec) + "' at column " +
                         std::to_string(pos + 1) + ": " + why);
}

Result<ScenarioSpec> ParseSpec(std::string_view spec) {
  ScenarioSpec out;
  const size_t open = spec.find('(');
  out.name = std::string(Trim(spec.substr(0, open)));
  if (out.name.empty()) return Malformed(spec, 0, "missing scenario name");
  if (open == std::string_view::npos) return out;
  const size_t close = spec.rfind(')');
  if (close == std::string_view::npos || close < open) {
    return Malformed(spec, spec.size(), "missing ')'");
  }
  if (!Trim(spec.substr(close + 1)).empty()) {
    return Malformed(spec, close + 1, "text after ')'");
  }
  const std::string_view body = spec.substr(open + 1, close - open - 1);
  size_t start = 0;
  while (start <= body.size() && !Trim(body).empty()) {
    size_t comma = body.find(',', start);
    if (comma == std::string_view::npos) comma = body.size();
    const std::string_view item = body.substr(start, comma - start);
    const size_t col = open + 1 + start;
    const size_t eq = item.find('=');
    if (eq == std::string_view::npos) return Malformed(spec, col, "expected key=value");
    const std::string key(Trim(item.substr(0, eq)));
    const std::string value(Trim(item.substr(eq + 1)));
    if (key.empty()) return Malformed(spec, col, "empty parameter name");
    if (value.empty()) return Malformed(spec, col, "empty value for '" + key + "'");
    if (!out.params.emplace(key, value).second) {
      return Malformed(spec, col, "parameter '" + key + "' given twice");
    }
    start = comma + 1;
  }
  return out;
}

// ---- built-in scenarios ---------------------------------------------------------------

Result<WorldModel> CircleCrossing(const ScenarioParams& p) {
  return BuildModel(p, [](WorldModel& m) { m.num_humans = 5; });
}
Result<WorldModel> OpenField(const ScenarioParams& p) {
  return BuildModel(p, [](WorldModel& m) { m.num_humans = 0; });
}
// The paper's unprecedented-behaviour tests: pedestrian 0 stops / turns back at 2 s.
Result<WorldModel> SuddenStop(const ScenarioParams& p) {
  return BuildModel(p, [](WorldModel& m) {
    m.num_humans = 5;
    m.stop_ped = 0;
    m.stop_at = 2.0;
  });
}
Result<WorldModel> Reversal(const ScenarioParams& p) {
  return BuildModel(p, [](WorldModel& m) {
    m.num_humans = 5;
    m.reverse_ped = 0;
    m.reverse_at = 2.0;
  });
}

const ScenarioRegistrar kCircleCrossing(
    "circle_crossing", "pedestrians cross a circle between antipodal points (the paper's scene)",
    CircleCrossing);
const ScenarioRegistrar kOpenField("open_field", "no pedestrians: formation keeping only",
                                   OpenField);
const ScenarioRegistrar kSuddenStop("sudden_stop",
                                    "circle_crossing; pedestrian 0 stops dead at 2 s", SuddenStop);
const ScenarioRegistrar kReversal("reversal", "circle_crossing; pedestrian 0 turns back at 2 s",
                                  Reversal);

}  // namespace

ScenarioRegistrar::ScenarioRegistrar(const std::string& name, std::string description,
                                     ScenarioFactory factory) {
  std::lock_guard<std::mutex> lock(RegistryMutex());
  Registry()[name] = Registered{std::move(description), std::move(factory)};
}

std::vector<std::string> RegisteredScenarios() {
  std::vector<std::string> names;
  for (const ScenarioInfo& s : RegisteredScenarioInfo()) names.push_back(s.name);
  return names;
}

std::vector<ScenarioInfo> RegisteredScenarioInfo() {
  std::lock_guard<std::mutex> lock(RegistryMutex());
  std::vector<ScenarioInfo> out;
  for (const auto& [name, r] : Registry()) out.push_back({name, r.description});
  return out;  // std::map keeps them sorted
}

std::vector<ScenarioParam> ScenarioParameters() {
  std::vector<ScenarioParam> out;
  for (const ParamRow& row : ParamTable()) out.push_back({row.name, row.help});
  return out;
}

Result<std::string> ScenarioParamValue(const WorldModel& model, std::string_view name) {
  const ParamRow* row = FindParam(name);
  if (row == nullptr) {
    return NotFound("unknown scenario parameter '" + std::string(name) + "'; valid: " +
                    ValidParamNames());
  }
  std::optional<std::string> value = row->get(model);
  if (!value) return FailedPrecondition("'" + std::string(name) + "' has no single value here");
  return *value;
}

Result<ScenarioSpec> ParseScenarioSpec(std::string_view spec) { return ParseSpec(spec); }

std::string FormatScenarioSpec(const ScenarioSpec& spec) {
  if (spec.params.empty()) return spec.name;
  std::string out = spec.name + "(";
  for (const auto& [key, value] : spec.params) {
    out += (out.back() == '(' ? "" : ",") + key + "=" + value;
  }
  return out + ")";
}

Result<WorldModel> MakeScenario(std::string_view spec) {
  CEMRRL_ASSIGN_OR_RETURN(ScenarioSpec parsed, ParseSpec(spec));
  ScenarioFactory factory;
  {
    std::lock_guard<std::mutex> lock(RegistryMutex());
    const auto it = Registry().find(parsed.name);
    if (it != Registry().end()) factory = it->second.factory;
  }
  if (!factory) {
    return NotFound("unknown scenario '" + parsed.name + "'; registered: " +
                    Join(RegisteredScenarios()));
  }
  return factory(parsed.params);
}

WorldModel ProfilePreset(Profile profile) {
  WorldModel m;  // the struct defaults are the paper profile
  m.profile = profile;
  if (profile == Profile::kPaper) return m;
  // Reference column of docs/behaviour.md §1–3.
  m.max_steps = 81;
  m.kinematics = Kinematics::kHolonomic;
  m.circle_radius = 3.3;
  m.circle_center = Vec2{-1.1, 0.0};
  m.randomize_layout = false;
  m.formation_offsets = {Vec2{1.5, 1.3229}, Vec2{-1.5, 1.3229}};
  m.formation_in_travel_frame = false;
  m.follower_goal_offsets = {Vec2{1.5, -1.323}, Vec2{-1.5, -1.323}};  // goals (±1.5, 2.677)
  m.dmin_counts_robots = false;
  m.obs_noise = 0.0;
  m.action_noise = 0.0;
  m.rewards.collision = -5.0;
  m.rewards.follower_collision = -33.5;
  m.rewards.discomfort_scale = 2.5;
  m.rewards.success = 10.0;
  m.rewards.progress_scale = 2.0;
  return m;
}

}  // namespace cemrrl::sim
