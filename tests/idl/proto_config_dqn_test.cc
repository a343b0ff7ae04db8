// MR-Att-RL's dqn { } block (docs/behaviour.md §5.8) and the fields that belong to one method
// only: a dqn field set away from its default is refused for every other algorithm, and the
// SAC fields MR_ATT_RL cannot use are refused for it, each in one line naming the field. A
// config written out with every default (`cemrrl config --resolved`) still loads.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cemrrl/idl/config.h"

namespace cemrrl::idl {
namespace {

std::string SmokePath() { return std::string(CEMRRL_SOURCE_DIR) + "/deploy/configs/smoke.pbtxt"; }

std::string LoadError(const std::vector<std::string>& overrides) {
  const Result<RunConfig> c = LoadConfig(SmokePath(), overrides);
  return c.ok() ? std::string() : c.status().message();
}

bool Contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

TEST(ProtoConfigDqn, DqnFieldsAreRefusedForEveryOtherAlgorithm) {
  const std::vector<std::string> fields = {
      "dqn.epsilon_start=0.9",         "dqn.epsilon_end=0.01",   "dqn.epsilon_decay_episodes=10",
      "dqn.target_update_interval=7", "dqn.huber_delta=2",      "dqn.speeds=3",
      "dqn.turn_rates=9",             "dqn.headings=8"};
  for (const char* algo : {"CEMRRL", "MR_SAC", "CEMRRL_ATT", "MR_SAC_ATT"}) {
    for (const std::string& f : fields) {
      const std::string err = LoadError({std::string("algorithm=") + algo, f});
      const std::string path = f.substr(0, f.find('='));
      EXPECT_TRUE(Contains(err, "(--set " + path + "): field " + path +
                                    ": applies to algorithm MR_ATT_RL only (this config's "
                                    "algorithm is " + algo + ")"))
          << algo << " " << f << ": " << err;
      EXPECT_EQ(err.find('\n'), std::string::npos) << err;
      // The same value is fine where it belongs.
      EXPECT_EQ(LoadError({"algorithm=MR_ATT_RL", f}), "") << f;
    }
    // Set to its default, a dqn field does nothing and is accepted.
    EXPECT_EQ(LoadError({std::string("algorithm=") + algo, "dqn.epsilon_end=0.1"}), "") << algo;
  }
}

TEST(ProtoConfigDqn, SacFieldsMrAttRlCannotUseAreRefusedForIt) {
  const std::vector<std::pair<std::string, std::string>> fields = {
      {"sac.tau=0.01", "dqn.target_update_interval"},
      {"sac.initial_alpha=0.2", "no temperature"},
      {"sac.target_entropy=-1", "no temperature"},
      {"networks.critic_separate_twins=true", "one network per robot"},
      {"networks.critic_layer_norm=true", "no LayerNorm"},
      {"imitation.demo_episodes=10", "behaviour cloning"}};
  for (const auto& [set, why] : fields) {
    const std::string path = set.substr(0, set.find('='));
    const std::string err = LoadError({"algorithm=MR_ATT_RL", set});
    EXPECT_TRUE(Contains(err, "field " + path + ": does not apply to MR_ATT_RL (")) << err;
    EXPECT_TRUE(Contains(err, why)) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
    // MR-SAC-Att takes them (imitation needs more fields than demo_episodes alone).
    if (path != "imitation.demo_episodes") {
      EXPECT_EQ(LoadError({"algorithm=MR_SAC_ATT", set}), "") << set;
    }
  }
  // Fields both methods read are fine.
  EXPECT_EQ(LoadError({"algorithm=MR_ATT_RL", "sac.gamma=0.95", "sac.reward_scale=2",
                       "sac.ac_updates_per_episode=4", "sac.followers_bootstrap_at_goal=true",
                       "sac.sampling=TRANSITION_UNIFORM", "sac.timeouts_terminal=true"}),
            "");
}

TEST(ProtoConfigDqn, ReferenceProfilePresetsAndResolvedConfigsLoad) {
  // The reference profile presets sac.initial_alpha = 1.0: not a choice of the file.
  EXPECT_EQ(LoadError({"algorithm=MR_ATT_RL", "profile=REFERENCE",
                       "scenario=circle_crossing(humans=1,profile=reference)"}),
            "");
  // Every field written out at its default, as `cemrrl config --resolved` prints it.
  for (const char* algo : {"MR_SAC", "MR_ATT_RL"}) {
    const std::vector<std::string> sets = {std::string("algorithm=") + algo};
    const Result<RunConfig> c = LoadConfig(SmokePath(), sets);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    const std::string text = ConfigToTextWithDefaults(*c);
    EXPECT_TRUE(Contains(text, "epsilon_start: 0.5")) << text;
    const Result<RunConfig> again = ParseConfig(text, "resolved.pbtxt");
    EXPECT_TRUE(again.ok()) << algo << ": " << again.status().ToString();
  }
}

TEST(ProtoConfigDqn, RangesAreCheckedWithTheFileLocation) {
  const Result<RunConfig> c =
      ParseConfig("algorithm: MR_ATT_RL\ndqn {\n  epsilon_end: 1.5\n}\n", "q.pbtxt");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().message(), "q.pbtxt:3:3: field dqn.epsilon_end: must be in [0, 1], got 1.5");
  for (const char* bad : {"dqn.epsilon_start=-0.1", "dqn.epsilon_decay_episodes=-1",
                          "dqn.target_update_interval=0", "dqn.huber_delta=0", "dqn.speeds=0",
                          "dqn.turn_rates=0", "dqn.headings=-2"}) {
    const std::string path = std::string(bad).substr(0, std::string(bad).find('='));
    const std::string err = LoadError({"algorithm=MR_ATT_RL", bad});
    EXPECT_TRUE(Contains(err, "field " + path + ": must be")) << bad << ": " << err;
  }
}

}  // namespace
}  // namespace cemrrl::idl
