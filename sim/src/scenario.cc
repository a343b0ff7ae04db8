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

#include "cemrrl/sim/observation.h"

namespace cemrrl::sim {
namespace {

std::map<std::string, ScenarioFactory>& Registry() {
  static std::map<std::string, ScenarioFactory> registry;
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

using Setter = std::function<Status(WorldModel&, std::string_view key, std::string_view v)>;

Setter Double(double WorldModel::*field) {
  return [field](WorldModel& m, std::string_view k, std::string_view v) -> Status {
    CEMRRL_ASSIGN_OR_RETURN(m.*field, ParseDouble(k, v));
    return OkStatus();
  };
}
template <typename Get>
Setter DoubleAt(Get get) {
  return [get](WorldModel& m, std::string_view k, std::string_view v) -> Status {
    CEMRRL_ASSIGN_OR_RETURN(*get(m), ParseDouble(k, v));
    return OkStatus();
  };
}
Setter Int(int WorldModel::*field) {
  return [field](WorldModel& m, std::string_view k, std::string_view v) -> Status {
    CEMRRL_ASSIGN_OR_RETURN(m.*field, ParseInt(k, v));
    return OkStatus();
  };
}
Setter BoolAt(bool* (*get)(WorldModel&)) {
  return [get](WorldModel& m, std::string_view k, std::string_view v) -> Status {
    CEMRRL_ASSIGN_OR_RETURN(*get(m), ParseBool(k, v));
    return OkStatus();
  };
}
Setter Bool(bool WorldModel::*field) {
  return [field](WorldModel& m, std::string_view k, std::string_view v) -> Status {
    CEMRRL_ASSIGN_OR_RETURN(m.*field, ParseBool(k, v));
    return OkStatus();
  };
}

Status SetKinematics(WorldModel& m, std::string_view k, std::string_view v) {
  if (v == "unicycle") m.kinematics = Kinematics::kUnicycle;
  else if (v == "holonomic") m.kinematics = Kinematics::kHolonomic;
  else return BadValue(k, v, "unicycle or holonomic");
  return OkStatus();
}

Status SetNoise(WorldModel& m, std::string_view k, std::string_view v) {
  CEMRRL_ASSIGN_OR_RETURN(const double sigma, ParseDouble(k, v));
  m.obs_noise = sigma;
  m.action_noise = sigma;
  return OkStatus();
}

void AddVec(std::map<std::string, Setter>& t, const std::string& name, Vec2 WorldModel::*f) {
  t[name + "_x"] = DoubleAt([f](WorldModel& m) { return &(m.*f).x; });
  t[name + "_y"] = DoubleAt([f](WorldModel& m) { return &(m.*f).y; });
}
void AddPair(std::map<std::string, Setter>& t, const std::string& name,
             std::array<Vec2, 2> WorldModel::*f) {
  for (int i = 0; i < 2; ++i) {
    const std::string n = name + std::to_string(i + 1);
    t[n + "_x"] = DoubleAt([f, i](WorldModel& m) { return &(m.*f)[i].x; });
    t[n + "_y"] = DoubleAt([f, i](WorldModel& m) { return &(m.*f)[i].y; });
  }
}

// Every settable field. "profile" and "time_limit" are handled by BuildModel (the preset
// comes first; the time limit needs the final Δt and profile).
const std::map<std::string, Setter>& ParamTable() {
  static const std::map<std::string, Setter> table = [] {
    std::map<std::string, Setter> t;
    t["humans"] = Int(&WorldModel::num_humans);
    t["time_step"] = Double(&WorldModel::time_step);
    t["max_steps"] = Int(&WorldModel::max_steps);
    t["kinematics"] = SetKinematics;
    t["robot_radius"] = Double(&WorldModel::robot_radius);
    t["robot_v_pref"] = Double(&WorldModel::robot_v_pref);
    t["v_max"] = Double(&WorldModel::v_max);
    t["w_max"] = Double(&WorldModel::w_max);
    t["holonomic_gain"] = Double(&WorldModel::holonomic_gain);
    t["human_radius"] = Double(&WorldModel::human_radius);
    t["human_v_pref"] = Double(&WorldModel::human_v_pref);
    t["orca_neighbor_dist"] = DoubleAt([](WorldModel& m) { return &m.orca.neighbor_dist; });
    t["orca_time_horizon"] = DoubleAt([](WorldModel& m) { return &m.orca.time_horizon; });
    t["orca_radius_padding"] = DoubleAt([](WorldModel& m) { return &m.orca.radius_padding; });
    t["orca_max_neighbors"] = [](WorldModel& m, std::string_view k, std::string_view v) {
      CEMRRL_ASSIGN_OR_RETURN(m.orca.max_neighbors, ParseInt(k, v));
      return OkStatus();
    };
    t["circle_radius"] = Double(&WorldModel::circle_radius);
    AddVec(t, "circle_center", &WorldModel::circle_center);
    t["start_jitter"] = Double(&WorldModel::start_jitter);
    t["min_start_separation"] = Double(&WorldModel::min_start_separation);
    AddVec(t, "leader_start", &WorldModel::leader_start);
    AddVec(t, "leader_goal", &WorldModel::leader_goal);
    t["randomize_layout"] = Bool(&WorldModel::randomize_layout);
    AddPair(t, "follower_start", &WorldModel::follower_start_offsets);
    AddPair(t, "formation", &WorldModel::formation_offsets);
    AddPair(t, "follower_goal", &WorldModel::follower_goal_offsets);
    t["formation_in_travel_frame"] = Bool(&WorldModel::formation_in_travel_frame);
    t["dmin_counts_robots"] = Bool(&WorldModel::dmin_counts_robots);
    t["noise"] = SetNoise;
    t["obs_noise"] = Double(&WorldModel::obs_noise);
    t["action_noise"] = Double(&WorldModel::action_noise);
    t["stop_ped"] = Int(&WorldModel::stop_ped);
    t["stop_at"] = Double(&WorldModel::stop_at);
    t["reverse_ped"] = Int(&WorldModel::reverse_ped);
    t["reverse_at"] = Double(&WorldModel::reverse_at);
    t["reward_collision"] = DoubleAt([](WorldModel& m) { return &m.rewards.collision; });
    t["reward_follower_collision"] =
        DoubleAt([](WorldModel& m) { return &m.rewards.follower_collision; });
    t["reward_discomfort_dist"] =
        DoubleAt([](WorldModel& m) { return &m.rewards.discomfort_dist; });
    t["reward_discomfort_scale"] =
        DoubleAt([](WorldModel& m) { return &m.rewards.discomfort_scale; });
    t["reward_success"] = DoubleAt([](WorldModel& m) { return &m.rewards.success; });
    t["reward_progress_scale"] = DoubleAt([](WorldModel& m) { return &m.rewards.progress_scale; });
    t["reward_formation_offset"] =
        DoubleAt([](WorldModel& m) { return &m.rewards.formation_offset; });
    t["reward_formation_progress"] =
        DoubleAt([](WorldModel& m) { return &m.rewards.formation_progress; });
    t["reward_leader_step"] = DoubleAt([](WorldModel& m) { return &m.rewards.leader_step; });
    t["reward_discomfort_additive"] =
        BoolAt([](WorldModel& m) { return &m.rewards.discomfort_additive; });
    t["k_nearest"] = Int(&WorldModel::k_nearest);
    return t;
  }();
  return table;
}

std::string ValidParamNames() {
  std::vector<std::string> names{"profile", "time_limit"};
  for (const auto& [name, setter] : ParamTable()) names.push_back(name);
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
  if (m.time_step <= 0.0) return bad("time_step must be > 0");
  if (m.max_steps <= 0) return bad("max_steps (time_limit) must give at least 1 step");
  if (m.k_nearest < 0) return bad("k_nearest must be >= 0");
  if (m.obs_noise < 0.0 || m.action_noise < 0.0) return bad("noise must be >= 0");
  if (m.stop_ped < -1 || m.stop_ped >= m.num_humans) {
    return bad("stop_ped=" + std::to_string(m.stop_ped) + " is not -1 or a pedestrian index");
  }
  if (m.reverse_ped < -1 || m.reverse_ped >= m.num_humans) {
    return bad("reverse_ped=" + std::to_string(m.reverse_ped) +
               " is not -1 or a pedestrian index");
  }
  return OkStatus();
}

// Time limit (s) → steps. Reference: the code's timeout at limit − 1 gives 81 steps for
// 20 s (docs/behaviour.md §1), i.e. one step more than limit / Δt.
int StepsForTimeLimit(const WorldModel& m, double seconds) {
  const int steps = static_cast<int>(std::lround(seconds / m.time_step));
  return m.profile == Profile::kReference ? steps + 1 : steps;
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
    if (key == "profile") continue;
    if (key == "time_limit") {
      CEMRRL_ASSIGN_OR_RETURN(time_limit, ParseDouble(key, value));
      continue;
    }
    const auto it = ParamTable().find(key);
    if (it == ParamTable().end()) {
      return InvalidArgument("unknown scenario parameter '" + key + "'; valid: " +
                             ValidParamNames());
    }
    CEMRRL_RETURN_IF_ERROR(it->second(m, key, value));
  }
  if (time_limit) m.max_steps = StepsForTimeLimit(m, *time_limit);
  m.orca.time_step = m.time_step;
  CEMRRL_RETURN_IF_ERROR(Validate(m));
  return m;
}

// ---- "name(k=v,...)" ------------------------------------------------------------------

struct ParsedSpec {
  std::string name;
  ScenarioParams params;
};

Status Malformed(std::string_view spec, size_t pos, const std::string& why) {
  return InvalidArgument("malformed scenario string '" + std::string(spec) + "' at column " +
                         std::to_string(pos + 1) + ": " + why);
}

Result<ParsedSpec> ParseSpec(std::string_view spec) {
  ParsedSpec out;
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

const ScenarioRegistrar kCircleCrossing("circle_crossing", CircleCrossing);
const ScenarioRegistrar kOpenField("open_field", OpenField);
const ScenarioRegistrar kSuddenStop("sudden_stop", SuddenStop);
const ScenarioRegistrar kReversal("reversal", Reversal);

}  // namespace

ScenarioRegistrar::ScenarioRegistrar(const std::string& name, ScenarioFactory factory) {
  std::lock_guard<std::mutex> lock(RegistryMutex());
  Registry()[name] = std::move(factory);
}

std::vector<std::string> RegisteredScenarios() {
  std::lock_guard<std::mutex> lock(RegistryMutex());
  std::vector<std::string> names;
  for (const auto& [name, factory] : Registry()) names.push_back(name);
  return names;  // std::map keeps them sorted
}

Result<WorldModel> MakeScenario(std::string_view spec) {
  CEMRRL_ASSIGN_OR_RETURN(ParsedSpec parsed, ParseSpec(spec));
  ScenarioFactory factory;
  {
    std::lock_guard<std::mutex> lock(RegistryMutex());
    const auto it = Registry().find(parsed.name);
    if (it != Registry().end()) factory = it->second;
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
