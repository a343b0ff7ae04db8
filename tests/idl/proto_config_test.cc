#include "cemrrl/idl/config.h"

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace cemrrl::idl {
namespace {

using google::protobuf::util::MessageDifferencer;

std::string ConfigPath(const std::string& name) {
  return std::string(CEMRRL_SOURCE_DIR) + "/deploy/configs/" + name;
}

// Writes `text` to a fresh temp file and returns its path.
std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

bool Contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

TEST(ProtoConfig, EveryShippedConfigLoadsAndValidates) {
  // Every file in the folder, so a config added later is covered without editing this test.
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(ConfigPath(""))) {
    if (e.path().extension() == ".pbtxt") names.push_back(e.path().filename().string());
  }
  ASSERT_GE(names.size(), 6u);  // paper, reference, shaped, tuned, default, smoke
  for (const std::string& name : names) {
    const Result<RunConfig> cfg = LoadConfig(ConfigPath(name));
    ASSERT_TRUE(cfg.ok()) << name << ": " << cfg.status().ToString();
    EXPECT_FALSE(cfg->run_id().empty()) << name;
    EXPECT_FALSE(cfg->networks().actor_hidden().empty()) << name;
  }
}

TEST(ProtoConfig, ProfilesCarryTheirSpecValues) {
  const Result<RunConfig> paper = LoadConfig(ConfigPath("paper.pbtxt"));
  const Result<RunConfig> ref = LoadConfig(ConfigPath("reference.pbtxt"));
  ASSERT_TRUE(paper.ok() && ref.ok());
  EXPECT_DOUBLE_EQ(paper->sac().initial_alpha(), 0.01);
  EXPECT_DOUBLE_EQ(ref->sac().initial_alpha(), 1.0);
  EXPECT_DOUBLE_EQ(paper->step_size().base(), 5e-4);
  EXPECT_DOUBLE_EQ(ref->step_size().base(), 5e-10);
  EXPECT_EQ(paper->sac().sampling(), proto::SacConfig::TRAJECTORY_UNIFORM);
  EXPECT_EQ(ref->sac().sampling(), proto::SacConfig::TRANSITION_UNIFORM);
  EXPECT_EQ(ref->networks().rnd_hidden_size(), 4);
}

TEST(ProtoConfig, SchemaDefaultsAreThePaperValues) {
  const Result<RunConfig> cfg = ParseConfig("run_id: \"x\"", "mem");
  ASSERT_TRUE(cfg.ok()) << cfg.status().ToString();
  EXPECT_EQ(cfg->sac().batch_size(), 256);
  EXPECT_EQ(cfg->sac().replay_capacity(), 200000);
  EXPECT_DOUBLE_EQ(cfg->intrinsic().lambda(), 0.1);
  EXPECT_EQ(cfg->train().warmup_episodes(), 10);
  ASSERT_EQ(cfg->eval().humans_size(), 3);  // filled by ApplyProfileDefaults
  EXPECT_EQ(cfg->eval().humans(2), 9);
  EXPECT_EQ(cfg->networks().embedding_hidden_size(), 3);
}

TEST(ProtoConfig, ReferenceProfileIsAPresetThatExplicitFieldsOverride) {
  const Result<RunConfig> cfg = ParseConfig(
      "profile: REFERENCE\nsac { reward_scale: 3 }\nnetworks { rnd_hidden: [64] }\n", "mem");
  ASSERT_TRUE(cfg.ok()) << cfg.status().ToString();
  EXPECT_DOUBLE_EQ(cfg->sac().initial_alpha(), 1.0);  // preset
  EXPECT_DOUBLE_EQ(cfg->sac().reward_scale(), 3.0);   // explicit wins
  EXPECT_DOUBLE_EQ(cfg->step_size().base(), 5e-10);
  EXPECT_EQ(cfg->sac().discount_rule(), proto::SacConfig::PER_STEP);
  EXPECT_TRUE(cfg->sac().timeouts_terminal());
  EXPECT_EQ(cfg->networks().embedding_hidden_size(), 2);
  ASSERT_EQ(cfg->networks().rnd_hidden_size(), 1);
  EXPECT_EQ(cfg->networks().rnd_hidden(0), 64);
  EXPECT_NE(cfg->scenario().find("profile=reference"), std::string::npos);
  // The reference.pbtxt spelled out in full equals the bare preset on those fields.
  const Result<RunConfig> file = LoadConfig(ConfigPath("reference.pbtxt"));
  const Result<RunConfig> preset = ParseConfig("profile: REFERENCE", "mem");
  ASSERT_TRUE(file.ok() && preset.ok());
  EXPECT_TRUE(MessageDifferencer::Equivalent(file->sac(), preset->sac()));
  EXPECT_TRUE(MessageDifferencer::Equivalent(file->step_size(), preset->step_size()));
  EXPECT_TRUE(MessageDifferencer::Equivalent(file->intrinsic(), preset->intrinsic()));
}

TEST(ProtoConfig, ScenarioProfileMustAgree) {
  const Result<RunConfig> cfg =
      ParseConfig("profile: REFERENCE\nscenario: \"circle_crossing(profile=paper)\"", "p.pbtxt");
  ASSERT_FALSE(cfg.ok());
  EXPECT_TRUE(Contains(cfg.status().message(), "p.pbtxt:2:")) << cfg.status().message();
  EXPECT_TRUE(Contains(cfg.status().message(), "field scenario")) << cfg.status().message();
}

TEST(ProtoConfig, WrongFieldNameGivesFileLineAndPath) {
  const std::string path =
      WriteTemp("bad_name.pbtxt", "run_id: \"x\"\nsac {\n  batch_size: 8\n  batchsize: 8\n}\n");
  const Result<RunConfig> cfg = LoadConfig(path);
  ASSERT_FALSE(cfg.ok());
  const std::string& msg = cfg.status().message();
  EXPECT_EQ(cfg.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_TRUE(Contains(msg, path + ":4:")) << msg;
  EXPECT_TRUE(Contains(msg, "batchsize")) << msg;
  EXPECT_TRUE(Contains(msg, "field path sac.batchsize")) << msg;
  EXPECT_FALSE(Contains(msg, "\n")) << "one line: " << msg;
}

TEST(ProtoConfig, WrongValueTypeIsAnError) {
  const Result<RunConfig> cfg =
      ParseConfig("train {\n  episodes: \"many\"\n}\n", "cfg.pbtxt");
  ASSERT_FALSE(cfg.ok());
  EXPECT_TRUE(Contains(cfg.status().message(), "cfg.pbtxt:2:")) << cfg.status().message();
  EXPECT_TRUE(Contains(cfg.status().message(), "train.episodes")) << cfg.status().message();
  const Result<RunConfig> bad_enum = ParseConfig("profile: PAPR\n", "cfg.pbtxt");
  ASSERT_FALSE(bad_enum.ok());
  EXPECT_TRUE(Contains(bad_enum.status().message(), "PAPR")) << bad_enum.status().message();
  // protobuf reports enum errors at the next token; we point at the value's own line.
  EXPECT_TRUE(Contains(bad_enum.status().message(), "cfg.pbtxt:1:10:"))
      << bad_enum.status().message();
}

TEST(ProtoConfig, OutOfRangeValueNamesFileAndFieldPath) {
  const std::string path = WriteTemp("bad_gamma.pbtxt", "run_id: \"x\"\nsac {\n  gamma: 1.5\n}\n");
  const Result<RunConfig> cfg = LoadConfig(path);
  ASSERT_FALSE(cfg.ok());
  const std::string& msg = cfg.status().message();
  EXPECT_TRUE(Contains(msg, path + ":3:")) << msg;
  EXPECT_TRUE(Contains(msg, "sac.gamma")) << msg;
  EXPECT_TRUE(Contains(msg, "1.5")) << msg;
  const Result<RunConfig> batch = ParseConfig("sac { batch_size: 0 }", "b.pbtxt");
  ASSERT_FALSE(batch.ok());
  EXPECT_TRUE(Contains(batch.status().message(), "sac.batch_size")) << batch.status().message();
  const Result<RunConfig> window =
      ParseConfig("distributed { resend_window_episodes: -1 }", "w.pbtxt");
  ASSERT_FALSE(window.ok());
  EXPECT_TRUE(Contains(window.status().message(), "distributed.resend_window_episodes"))
      << window.status().message();
  EXPECT_TRUE(ParseConfig("distributed { resend_window_episodes: 0 }", "w0.pbtxt").ok())
      << "0 turns resends off";
}

TEST(ProtoConfig, OverridesApplyByFieldPath) {
  const std::vector<std::string> overrides = {
      "sac.batch_size=64", "--set profile=REFERENCE", "networks.actor_hidden=32, 16,8",
      "distributed.lockstep=true", "distributed.num_actors=1", "run_id=my-run",
      "scenario=open_field(humans=0)"};
  const Result<RunConfig> cfg = LoadConfig(ConfigPath("paper.pbtxt"), overrides);
  ASSERT_TRUE(cfg.ok()) << cfg.status().ToString();
  EXPECT_EQ(cfg->sac().batch_size(), 64);
  EXPECT_EQ(cfg->profile(), RunConfig::REFERENCE);
  ASSERT_EQ(cfg->networks().actor_hidden_size(), 3);
  EXPECT_EQ(cfg->networks().actor_hidden(1), 16);
  EXPECT_TRUE(cfg->distributed().lockstep());
  EXPECT_EQ(cfg->run_id(), "my-run");
  EXPECT_EQ(cfg->scenario(), "open_field(humans=0)");
}

TEST(ProtoConfig, BadOverridesNameThePath) {
  const auto err = [](const std::string& o) {
    const std::vector<std::string> overrides = {o};
    const Result<RunConfig> cfg = LoadConfig(ConfigPath("smoke.pbtxt"), overrides);
    EXPECT_FALSE(cfg.ok()) << o;
    return cfg.ok() ? std::string() : cfg.status().message();
  };
  EXPECT_TRUE(Contains(err("sac.batchsize=3"), "sac.batchsize"));
  EXPECT_TRUE(Contains(err("sac.batch_size=abc"), "abc"));
  EXPECT_TRUE(Contains(err("sac.batch_size=abc"), "sac.batch_size"));
  EXPECT_TRUE(Contains(err("profile=NOPE"), "profile"));
  EXPECT_TRUE(Contains(err("sac=3"), "is a message"));
  EXPECT_TRUE(Contains(err("seed.x=3"), "not a message"));
  EXPECT_TRUE(Contains(err("no_equals_sign"), "FIELD.PATH=VALUE"));
  // Valid syntax, invalid value: validation blames the override.
  const std::string range = err("sac.gamma=0");
  EXPECT_TRUE(Contains(range, "sac.gamma")) << range;
  EXPECT_TRUE(Contains(range, "--set")) << range;
}

TEST(ProtoConfig, MissingFileIsNotFound) {
  const std::string path = ::testing::TempDir() + "/does_not_exist.pbtxt";
  const Result<RunConfig> cfg = LoadConfig(path);
  ASSERT_FALSE(cfg.ok());
  EXPECT_EQ(cfg.status().code(), ErrorCode::kNotFound);
  EXPECT_TRUE(Contains(cfg.status().message(), path));
}

TEST(ProtoConfig, TextRoundTrip) {
  const Result<RunConfig> cfg = LoadConfig(ConfigPath("reference.pbtxt"));
  ASSERT_TRUE(cfg.ok());
  const Result<RunConfig> again = ParseConfig(ConfigToText(*cfg), "roundtrip");
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->SerializeAsString(), cfg->SerializeAsString());
}

TEST(ProtoConfig, BadEnumValuesListTheValidOnes) {
  const Result<RunConfig> file = ParseConfig("seed: 3\nalgorithm: MRSAC\n", "e.pbtxt");
  ASSERT_FALSE(file.ok());
  EXPECT_TRUE(Contains(file.status().message(), "valid: CEMRRL, MR_SAC, CEMRRL_ATT, MR_SAC_ATT, MR_ATT_RL"))
      << file.status().message();
  const std::vector<std::string> overrides = {"sac.sampling=UNIFORM"};
  const Result<RunConfig> set = LoadConfig(ConfigPath("smoke.pbtxt"), overrides);
  ASSERT_FALSE(set.ok());
  EXPECT_TRUE(Contains(set.status().message(), "valid: TRAJECTORY_UNIFORM, TRANSITION_UNIFORM"))
      << set.status().message();
}

TEST(ProtoConfig, ScenarioParametersCanBeSetByPath) {
  const std::vector<std::string> overrides = {"scenario.reward_success=25",
                                              "--set scenario.humans=7"};
  const Result<RunConfig> cfg = ParseConfig("scenario: \"sudden_stop(humans=5, stop_at=3)\"",
                                            "s.pbtxt", overrides);
  ASSERT_TRUE(cfg.ok()) << cfg.status().ToString();
  EXPECT_EQ(cfg->scenario(), "sudden_stop(humans=7,stop_at=3,reward_success=25)");
  // Unset scenario: the edit applies to the profile's default string, so it still agrees
  // with the profile (the reference default names profile=reference).
  const Result<RunConfig> ref = ParseConfig("profile: REFERENCE", "r.pbtxt", overrides);
  ASSERT_TRUE(ref.ok()) << ref.status().ToString();
  EXPECT_EQ(ref->scenario(), "circle_crossing(humans=7,profile=reference,reward_success=25)");
  const Result<RunConfig> bare = ParseConfig("scenario: \"open_field\"", "b.pbtxt", overrides);
  ASSERT_TRUE(bare.ok()) << bare.status().ToString();
  EXPECT_EQ(bare->scenario(), "open_field(reward_success=25,humans=7)");
  const std::vector<std::string> bad = {"scenario.=3"};
  const Result<RunConfig> err = ParseConfig("", "x.pbtxt", bad);
  ASSERT_FALSE(err.ok());
  EXPECT_TRUE(Contains(err.status().message(), "scenario.PARAMETER=VALUE"))
      << err.status().message();
}

TEST(ProtoConfig, TextWithDefaultsWritesEveryField) {
  const Result<RunConfig> cfg = LoadConfig(ConfigPath("smoke.pbtxt"));
  ASSERT_TRUE(cfg.ok());
  const std::string plain = ConfigToText(*cfg);
  const std::string full = ConfigToTextWithDefaults(*cfg);
  for (const char* field : {"followers_bootstrap_at_goal: false", "tau: 0.005",
                            "novelty_loss: L2_NORM", "max_policy_lag: 2",
                            "validation_seed: 2000000000"}) {
    EXPECT_TRUE(Contains(full, field)) << field;
  }
  EXPECT_FALSE(Contains(plain, "tau:")) << "smoke.pbtxt sets tau? then pick another field";
  // Same effective configuration: only presence differs.
  const Result<RunConfig> again = ParseConfig(full, "full");
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(ConfigToTextWithDefaults(*again), full);
  EXPECT_EQ(again->sac().tau(), cfg->sac().tau());
  EXPECT_EQ(again->scenario(), cfg->scenario());
}

}  // namespace
}  // namespace cemrrl::idl
