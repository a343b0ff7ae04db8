// RunConfig -> TrainOptions: the shipped paper / reference configs map to the numbers of docs/behaviour.md §5,
// ablations switch the right terms, bad values name their field.
#include "cemrrl/learner/options.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "cemrrl/idl/config.h"
#include "cemrrl/sim/observation.h"

namespace cemrrl::learner {
namespace {

proto::RunConfig Load(const std::string& name) {
  Result<proto::RunConfig> c =
      idl::LoadConfig(std::string(CEMRRL_SOURCE_DIR) + "/deploy/configs/" + name);
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return *c;
}

TrainOptions Map(const proto::RunConfig& c) {
  Result<TrainOptions> o = MakeTrainOptions(c);
  EXPECT_TRUE(o.ok()) << o.status().ToString();
  return *o;
}

TEST(Options, PaperConfigMapsToSpecNumbers) {
  const TrainOptions o = Map(Load("paper.pbtxt"));
  EXPECT_EQ(o.world.profile, sim::Profile::kPaper);
  EXPECT_EQ(o.world.num_humans, 5);
  EXPECT_EQ(o.world.max_steps, 84);
  EXPECT_EQ(o.dims.obs_dim, sim::kSelfDim + 7 * sim::kRowDim);  // self + 2 robots + 5 peds
  EXPECT_EQ(o.dims.joint_dim, sim::kJointDim);
  EXPECT_FALSE(o.attention);
  EXPECT_TRUE(o.intrinsic_enabled);
  EXPECT_DOUBLE_EQ(o.sac.gamma_step, std::pow(0.99, 0.25));
  EXPECT_DOUBLE_EQ(o.sac.reward_scale, 1.0);
  EXPECT_DOUBLE_EQ(o.sac.intrinsic_coef, 1.0);
  EXPECT_DOUBLE_EQ(o.sac.initial_alpha, 0.01);
  EXPECT_DOUBLE_EQ(o.sac.tau, 0.005);
  EXPECT_TRUE(o.sac.entropy_in_reward);
  EXPECT_EQ(o.sac.actor_hidden, (std::vector<int>{256, 256}));
  EXPECT_EQ(o.actor.encoder.obs_dim, o.dims.obs_dim);
  EXPECT_EQ(o.intrinsic.rnd.sizes, (std::vector<int>{sim::kJointDim, 128, 16}));
  EXPECT_EQ(o.intrinsic.embed.sizes, (std::vector<int>{sim::kJointDim, 128, 128, 128, 16}));
  EXPECT_EQ(o.intrinsic.inverse.sizes, (std::vector<int>{32, 128, 128, 128, 6}));
  EXPECT_TRUE(o.intrinsic.rnd.layer_norm);
  EXPECT_FALSE(o.intrinsic.orthogonal_init);
  EXPECT_FALSE(o.intrinsic.rnd_mse_loss);
  EXPECT_DOUBLE_EQ(o.intrinsic.alpha, 0.5);
  EXPECT_DOUBLE_EQ(o.intrinsic.lambda, 0.1);
  EXPECT_DOUBLE_EQ(o.intrinsic.beta_init, 0.01);
  EXPECT_DOUBLE_EQ(o.intrinsic.target_joint_entropy, -6.0);
  EXPECT_TRUE(o.intrinsic.terms.novelty && o.intrinsic.terms.bonus && o.intrinsic.terms.entropy);
  // kappa_s(0) = 0.2 / 5001^0.78, kappa_f(0) = 0.2 / 2001^0.95, base 5e-4.
  EXPECT_DOUBLE_EQ(o.slow.LearningRate(0), 0.2 / std::pow(5001.0, 0.78) + 5e-4);
  EXPECT_DOUBLE_EQ(o.fast.LearningRate(10), 0.2 / std::pow(2011.0, 0.95) + 5e-4);
  EXPECT_EQ(o.warmup_episodes, 10);
  EXPECT_EQ(o.ac_batch, 256);
  EXPECT_TRUE(o.ac_trajectory_uniform);
  EXPECT_FALSE(o.timeouts_terminal);
  EXPECT_FALSE(o.sac.followers_bootstrap_at_goal);  // paper: every success is terminal
  EXPECT_EQ(o.ac_replay_capacity, 200000);
  EXPECT_EQ(o.intrinsic_updates_per_step, 1);
  EXPECT_EQ(o.intrinsic_batch, 256);
}

TEST(Options, ReferenceConfigMapsToSpecNumbers) {
  const TrainOptions o = Map(Load("reference.pbtxt"));
  EXPECT_EQ(o.world.profile, sim::Profile::kReference);
  EXPECT_EQ(o.world.max_steps, 81);
  EXPECT_DOUBLE_EQ(o.sac.gamma_step, 0.99);
  EXPECT_DOUBLE_EQ(o.sac.reward_scale, 10.0);
  EXPECT_DOUBLE_EQ(o.sac.intrinsic_coef, 0.1);
  EXPECT_DOUBLE_EQ(o.sac.initial_alpha, 1.0);
  EXPECT_FALSE(o.ac_trajectory_uniform);
  EXPECT_TRUE(o.timeouts_terminal);
  EXPECT_TRUE(o.intrinsic.orthogonal_init);
  EXPECT_TRUE(o.intrinsic.rnd_mse_loss);
  EXPECT_FALSE(o.intrinsic.rnd.layer_norm);
  EXPECT_EQ(o.intrinsic.rnd.sizes, (std::vector<int>{sim::kJointDim, 128, 128, 128, 128, 16}));
  EXPECT_EQ(o.intrinsic.embed.sizes, (std::vector<int>{sim::kJointDim, 128, 128, 16}));
  EXPECT_EQ(o.intrinsic.inverse.sizes, (std::vector<int>{32, 128, 128, 6}));
  EXPECT_DOUBLE_EQ(o.slow.base, 5e-10);
  EXPECT_DOUBLE_EQ(o.fast.base, 5e-10);
}

TEST(Options, AlgorithmsAndAblations) {
  proto::RunConfig c = Load("paper.pbtxt");
  c.set_algorithm(proto::RunConfig::MR_SAC);
  TrainOptions o = Map(c);
  EXPECT_FALSE(o.intrinsic_enabled);
  EXPECT_FALSE(o.sac.entropy_in_reward);

  c.set_algorithm(proto::RunConfig::CEMRRL_ATT);
  o = Map(c);
  EXPECT_TRUE(o.attention && o.sac.attention && o.actor.encoder.attention);
  EXPECT_EQ(o.dims.att_rows, 7);  // 2 robots + 5 pedestrians
  EXPECT_EQ(o.dims.obs_dim, sim::kSelfDim + 7 * sim::kRowDim);
  EXPECT_EQ(o.sac.attention_shape.model_dim, 64);

  c.set_algorithm(proto::RunConfig::CEMRRL);
  c.set_ablation(proto::RunConfig::EB_PE);
  o = Map(c);
  EXPECT_FALSE(o.intrinsic.terms.novelty);
  EXPECT_TRUE(o.intrinsic.terms.bonus && o.intrinsic.terms.entropy);
  c.set_ablation(proto::RunConfig::NF_PE);
  o = Map(c);
  EXPECT_FALSE(o.intrinsic.terms.bonus);
  c.set_ablation(proto::RunConfig::NF_EB);
  o = Map(c);
  EXPECT_FALSE(o.intrinsic.terms.entropy);
  EXPECT_FALSE(o.sac.entropy_in_reward);  // the temperature returns to the SAC losses
}

TEST(Options, MrAttRlMapsToPerRobotDoubleDqnOnTheAttentionView) {
  proto::RunConfig c = Load("paper.pbtxt");
  c.set_algorithm(proto::RunConfig::MR_ATT_RL);
  c.mutable_sac()->set_ac_updates_per_episode(4);
  c.mutable_networks()->clear_critic_hidden();
  c.mutable_networks()->add_critic_hidden(48);
  TrainOptions o = Map(c);
  EXPECT_TRUE(o.value_based);
  EXPECT_FALSE(o.intrinsic_enabled);
  EXPECT_TRUE(o.attention && o.dqn.attention && o.actor.encoder.attention);
  EXPECT_EQ(o.dims.att_rows, 7);
  EXPECT_EQ(o.actor.head, nn::PolicyHead::kEpsilonGreedyQ);
  EXPECT_EQ(o.dqn.actions.size(), 1 + 5 * 7);  // stop + 5 speeds x 7 turn rates (unicycle)
  EXPECT_EQ(o.actor.actions.size(), o.dqn.actions.size());
  EXPECT_EQ(o.dqn.hidden, std::vector<int>{48});  // networks.critic_hidden
  EXPECT_DOUBLE_EQ(o.dqn.epsilon.start, 0.5);     // CrowdNav's schedule by default
  EXPECT_DOUBLE_EQ(o.dqn.epsilon.end, 0.1);
  EXPECT_EQ(o.dqn.epsilon.decay_updates, 4000 * 4);  // episodes past warm-up, in versions
  EXPECT_EQ(o.dqn.target_update_interval, 200);
  EXPECT_DOUBLE_EQ(o.dqn.gamma_step, o.sac.gamma_step);
  EXPECT_DOUBLE_EQ(o.dqn.gamma_step, std::pow(0.99, 0.25));

  c.mutable_dqn()->set_turn_rates(9);
  EXPECT_EQ(Map(c).dqn.actions.size(), 1 + 5 * 9);
  c.set_profile(proto::RunConfig::REFERENCE);
  c.set_scenario("circle_crossing(profile=reference)");
  EXPECT_EQ(Map(c).dqn.actions.size(), 1 + 5 * 16);  // holonomic: 16 headings
  c.mutable_dqn()->set_speeds(0);
  const Result<TrainOptions> bad = MakeTrainOptions(c);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("dqn.speeds"), std::string::npos) << bad.status().message();
}

TEST(Options, NearestPedestriansSetsTheMlpView) {
  proto::RunConfig c = Load("paper.pbtxt");
  c.mutable_networks()->set_nearest_pedestrians(3);
  const TrainOptions o = Map(c);
  EXPECT_EQ(o.world.k_nearest, 3);
  EXPECT_EQ(o.dims.obs_dim, sim::MlpObsDim(3));
}

void ExpectError(const proto::RunConfig& c, const std::string& field) {
  Result<TrainOptions> o = MakeTrainOptions(c);
  ASSERT_FALSE(o.ok()) << field;
  EXPECT_EQ(o.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(o.status().message().find(field), std::string::npos) << o.status().ToString();
}

TEST(Options, ErrorsNameTheField) {
  const proto::RunConfig base = Load("paper.pbtxt");
  proto::RunConfig c = base;
  c.set_scenario("circle_crossing(humans=x)");
  ExpectError(c, "scenario");
  c = base;
  c.set_profile(proto::RunConfig::REFERENCE);  // scenario says profile=paper
  ExpectError(c, "profile");
  c = base;
  c.set_algorithm(proto::RunConfig::MR_SAC);
  c.set_ablation(proto::RunConfig::NF_PE);
  ExpectError(c, "ablation");
  c = base;
  c.mutable_sac()->set_batch_size(0);
  ExpectError(c, "sac.batch_size");
  c = base;
  c.mutable_networks()->set_log_std_max(3);
  ExpectError(c, "log_std");
  c = base;
  c.mutable_imitation()->set_weight(1.0);  // a cloning term without demonstrations
  ExpectError(c, "imitation.demo_episodes");
  c = base;
  c.mutable_imitation()->set_demo_episodes(10);
  c.mutable_imitation()->set_dagger_rounds(2);  // rounds of zero episodes
  ExpectError(c, "imitation.dagger_episodes");
  c = base;
  c.mutable_imitation()->set_demo_episodes(-1);
  ExpectError(c, "imitation.demo_episodes");
  c = base;
  c.mutable_imitation()->set_critic_warmup_episodes(100);  // nothing to warm up after
  ExpectError(c, "imitation.demo_episodes");
  c = base;
  c.mutable_imitation()->set_objective(proto::ImitationConfig::SQUARED_ERROR);
  ExpectError(c, "imitation.demo_episodes");
  c = base;
  c.set_scenario("circle_crossing(humans=5,humans_max=9,profile=paper)");
  {
    const TrainOptions o = Map(c);  // MLP: one width for every density
    EXPECT_EQ(o.world.humans_max, 9);
  }
  c.set_algorithm(proto::RunConfig::CEMRRL_ATT);
  ExpectError(c, "humans_max needs an MLP method");
  c = base;
  c.mutable_imitation()->set_teacher(proto::ImitationConfig::ORACLE);  // a teacher of nothing
  ExpectError(c, "imitation.demo_episodes");
  c = base;
  c.mutable_imitation()->set_demo_episodes(10);
  c.mutable_imitation()->set_planner_clearance(0.3);  // the controller has no clearance
  ExpectError(c, "imitation.teacher");
  c.mutable_imitation()->set_teacher(proto::ImitationConfig::ORACLE);
  {
    const TrainOptions o = Map(c);
    EXPECT_EQ(o.teacher.kind, Teacher::Kind::kOracle);
    EXPECT_DOUBLE_EQ(o.teacher.planner_clearance, 0.3);
    EXPECT_FALSE(o.teacher.planner_elite_mean);
  }
  c.mutable_imitation()->set_planner_clearance(-0.1);
  ExpectError(c, "imitation.planner_clearance");
  c.mutable_imitation()->set_planner_clearance(0.1);
  c.mutable_imitation()->set_teacher(proto::ImitationConfig::PERCEIVED_PLANNER);
  c.mutable_imitation()->set_planner_label(proto::ImitationConfig::ELITE_MEAN);
  {
    const TrainOptions o = Map(c);
    EXPECT_EQ(o.teacher.kind, Teacher::Kind::kPerceivedPlanner);
    EXPECT_TRUE(o.teacher.planner_elite_mean);
  }
  c = base;
  c.mutable_imitation()->set_demo_episodes(10);
  c.mutable_imitation()->set_planner_label(proto::ImitationConfig::ELITE_MEAN);
  ExpectError(c, "imitation.teacher");
  c = base;
  c.mutable_imitation()->set_demo_episodes(10);
  c.mutable_imitation()->set_critic_warmup_episodes(-1);
  ExpectError(c, "imitation.critic_warmup_episodes");
  c = base;
  c.mutable_sac()->set_critic_warmup_episodes(-1);
  ExpectError(c, "sac.critic_warmup_episodes");
  c = base;
  c.mutable_sac()->set_residual_anchor(0.3);  // no residual control to anchor
  ExpectError(c, "sac.residual_anchor");
  c = base;
  c.mutable_sac()->set_residual_anchor(std::nan(""));
  ExpectError(c, "sac.residual_anchor");
  c = base;
  c.mutable_sac()->set_residual_anchor_q_filter(true);  // nothing to filter
  ExpectError(c, "sac.residual_anchor_q_filter");
}

// Residual control: the actors start at mu = 0 and cloning the controller's absolute actions
// is refused; sac.critic_warmup_episodes needs no demonstrations.
TEST(Options, ResidualScenarioZeroesTheInitialMeanAndRefusesCloning) {
  proto::RunConfig c = Load("shaped.pbtxt");
  Result<TrainOptions> plain = MakeTrainOptions(c);
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  EXPECT_FALSE(plain->sac.zero_initial_mean);
  c.set_scenario(c.scenario().substr(0, c.scenario().size() - 1) + ",residual_scale=0.5)");
  c.mutable_sac()->set_critic_warmup_episodes(300);
  Result<TrainOptions> residual = MakeTrainOptions(c);
  ASSERT_TRUE(residual.ok()) << residual.status().ToString();
  EXPECT_TRUE(residual->sac.zero_initial_mean);
  EXPECT_EQ(residual->world.residual_scale, 0.5);
  EXPECT_EQ(residual->critic_warmup_episodes, 300);
  c.mutable_imitation()->set_demo_episodes(10);
  ExpectError(c, "imitation.demo_episodes");
}

// Every shipped config maps to options under every algorithm it can be run with (an
// ablation only with the CEMRRL family, behaviour cloning not with MR-Att-RL), read from the
// folder so new configs are covered.
TEST(Options, EveryShippedConfigMapsUnderEveryAlgorithm) {
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(CEMRRL_SOURCE_DIR) +
                                                           "/deploy/configs")) {
    if (e.path().extension() != ".pbtxt") continue;
    ++files;
    proto::RunConfig c = Load(e.path().filename().string());
    const bool ablated = c.ablation() != proto::RunConfig::NONE;
    for (const auto a : {proto::RunConfig::CEMRRL, proto::RunConfig::MR_SAC,
                         proto::RunConfig::CEMRRL_ATT, proto::RunConfig::MR_SAC_ATT,
                         proto::RunConfig::MR_ATT_RL}) {
      const bool cemrrl = a == proto::RunConfig::CEMRRL || a == proto::RunConfig::CEMRRL_ATT;
      if (ablated && !cemrrl) continue;
      if (a == proto::RunConfig::MR_ATT_RL && c.imitation().demo_episodes() > 0) continue;
      c.set_algorithm(a);
      const Result<TrainOptions> o = MakeTrainOptions(c);
      EXPECT_TRUE(o.ok()) << e.path() << " " << proto::RunConfig::Algorithm_Name(a) << ": "
                          << o.status().ToString();
    }
  }
  EXPECT_GE(files, 6);
}

TEST(Options, CloneWeightFadesLinearlyToZero) {
  TrainOptions o;
  o.demo_episodes = 10;
  o.clone_weight = 2.0;
  o.clone_anneal_episodes = 100;
  EXPECT_DOUBLE_EQ(CloneWeight(o, 0), 2.0);
  EXPECT_DOUBLE_EQ(CloneWeight(o, 25), 1.5);
  EXPECT_DOUBLE_EQ(CloneWeight(o, 100), 0.0);
  EXPECT_DOUBLE_EQ(CloneWeight(o, 500), 0.0);
  o.clone_anneal_episodes = 0;  // never fades
  EXPECT_DOUBLE_EQ(CloneWeight(o, 500), 2.0);
  o.demo_episodes = 0;  // no demonstrations, no term
  EXPECT_DOUBLE_EQ(CloneWeight(o, 0), 0.0);
}

}  // namespace
}  // namespace cemrrl::learner
