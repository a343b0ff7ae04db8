// Scenarios register themselves and are created from a string (OpenSpiel style):
//   circle_crossing(humans=7,profile=paper)
//   circle_crossing(humans=5,stop_ped=2,stop_at=3.0)
// Every WorldModel field may be set as a parameter; the profile preset is applied first,
// then the scenario's defaults, then the given parameters (in any order). Names: the field
// name (humans = num_humans, noise sets obs_noise and action_noise, time_limit in s →
// max_steps), Vec2 fields as <name>_x / <name>_y, follower pairs as <name>1_x ... <name>2_y
// (follower_start, formation, follower_goal), OrcaParams as orca_<field>, RewardParams as
// reward_<field>. Built in: circle_crossing (humans=5), open_field (humans=0),
// sudden_stop (pedestrian 0 stops at 2 s), reversal (pedestrian 0 turns back at 2 s).
// `cemrrl scenarios` lists every scenario and parameter with its default.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/sim/world.h"

namespace cemrrl::sim {

using ScenarioParams = std::map<std::string, std::string>;
using ScenarioFactory = std::function<Result<WorldModel>(const ScenarioParams&)>;

// Parses "name(k=v,...)" and builds the model. Errors name the bad part and list what
// exists, e.g. "unknown scenario 'foo'; registered: circle_crossing, open_field".
Result<WorldModel> MakeScenario(std::string_view spec);

// The grammar MakeScenario reads, without building: "name(k=v,...)" split into its name and
// parameters (errors name the column), and written back ("name" alone without parameters,
// else in key order).
struct ScenarioSpec {
  std::string name;
  ScenarioParams params;
};
Result<ScenarioSpec> ParseScenarioSpec(std::string_view spec);
std::string FormatScenarioSpec(const ScenarioSpec& spec);

// Names of every registered scenario, sorted.
std::vector<std::string> RegisteredScenarios();

struct ScenarioInfo {
  std::string name;
  std::string description;  // one line
};
// Every registered scenario with its description, sorted by name.
std::vector<ScenarioInfo> RegisteredScenarioInfo();

// Every parameter the scenario string accepts, in a reading order (model, robots,
// pedestrians, layout, noise, events, rewards, observation), with a one-line meaning. The
// parser uses the same table, so this list is exactly what MakeScenario accepts.
struct ScenarioParam {
  std::string name;
  std::string help;
};
std::vector<ScenarioParam> ScenarioParameters();

// The value of parameter `name` in `model`, written as the scenario string takes it (so
// "name(<param>=<value>)" rebuilds the same model). NotFound for an unknown name;
// FailedPrecondition where no single value says it (noise when obs_noise != action_noise).
Result<std::string> ScenarioParamValue(const WorldModel& model, std::string_view name);

// Registers at static-initialisation time:
//   static ScenarioRegistrar r("name", "one-line description", factory);
struct ScenarioRegistrar {
  ScenarioRegistrar(const std::string& name, std::string description, ScenarioFactory factory);
};

// The profile preset (the profile columns of docs/behaviour.md §1–3).
WorldModel ProfilePreset(Profile profile);

}  // namespace cemrrl::sim
