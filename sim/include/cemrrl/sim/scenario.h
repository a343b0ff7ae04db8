// Scenarios register themselves and are created from a string (OpenSpiel style):
//   circle_crossing(humans=7,profile=paper)
//   circle_crossing(humans=5,stop_ped=2,stop_at=3.0)
// Every WorldModel field may be set as a parameter; the profile preset is applied first.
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

// Names of every registered scenario, sorted.
std::vector<std::string> RegisteredScenarios();

// Registers at static-initialisation time: static ScenarioRegistrar r("name", factory);
struct ScenarioRegistrar {
  ScenarioRegistrar(const std::string& name, ScenarioFactory factory);
};

// The profile preset (SPEC §1–3 table columns).
WorldModel ProfilePreset(Profile profile);

}  // namespace cemrrl::sim
