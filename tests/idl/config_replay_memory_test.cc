// The config layer's replay memory estimate (config_validate.cc) mirrors
// learner::RecordLayout without being able to include it: this test holds the two together,
// reading the estimate's floats a transition from the refusal of an impossible capacity.
#include <gtest/gtest.h>

#include <regex>
#include <string>
#include <vector>

#include "cemrrl/idl/config.h"
#include "cemrrl/learner/batch.h"
#include "cemrrl/learner/options.h"

namespace cemrrl::idl {
namespace {

std::string SmokePath() { return std::string(CEMRRL_SOURCE_DIR) + "/deploy/configs/smoke.pbtxt"; }

// Floats a transition in the estimate for the config `overrides` make of smoke.pbtxt.
int EstimatedFloats(std::vector<std::string> overrides) {
  overrides.push_back("sac.replay_capacity=1000000000000");
  const Result<RunConfig> c = LoadConfig(SmokePath(), overrides);
  EXPECT_FALSE(c.ok());
  if (c.ok()) return -1;
  static const std::regex kFloats(R"(bytes a transition: ([0-9]+) floats)");
  std::smatch m;
  const std::string msg = c.status().message();
  if (!std::regex_search(msg, m, kFloats)) {
    ADD_FAILURE() << "no estimate in: " << msg;
    return -1;
  }
  return std::stoi(m[1].str());
}

int ExactFloats(const std::vector<std::string>& overrides) {
  const Result<RunConfig> c = LoadConfig(SmokePath(), overrides);
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  if (!c.ok()) return -1;
  const Result<learner::TrainOptions> o = learner::MakeTrainOptions(*c);
  EXPECT_TRUE(o.ok()) << o.status().ToString();
  return o.ok() ? learner::RecordLayout(o->dims).size : -1;
}

TEST(ConfigReplayMemory, EstimateIsTheRecordLayoutOfTheRun) {
  const std::vector<std::vector<std::string>> cases = {
      {},
      {"networks.nearest_pedestrians=0"},
      {"networks.nearest_pedestrians=32"},
      {"algorithm=MR_SAC"},
      {"algorithm=CEMRRL_ATT"},
      {"algorithm=CEMRRL_ATT", "scenario=circle_crossing(humans=9,profile=paper)"},
      {"algorithm=MR_SAC_ATT", "scenario=circle_crossing(humans=0,profile=paper)"},
      {"algorithm=CEMRRL_ATT", "scenario=circle_crossing( humans = 7 , profile=paper)"},
      {"profile=REFERENCE", "scenario=circle_crossing(humans=5,profile=reference)"},
  };
  for (const auto& overrides : cases) {
    std::string name;
    for (const std::string& o : overrides) name += o + " ";
    const int exact = ExactFloats(overrides);
    EXPECT_GT(exact, 0) << name;
    EXPECT_EQ(EstimatedFloats(overrides), exact) << name;
  }
}

// An attention scenario that does not name its pedestrians: the estimate assumes the most
// any view holds, never less than the run allocates.
TEST(ConfigReplayMemory, EstimateIsConservativeWhenTheScenarioHidesItsHumans) {
  const std::vector<std::string> overrides = {"algorithm=CEMRRL_ATT",
                                              "scenario=circle_crossing(profile=paper)"};
  EXPECT_GE(EstimatedFloats(overrides), ExactFloats(overrides));
}

}  // namespace
}  // namespace cemrrl::idl
