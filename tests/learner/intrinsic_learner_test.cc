// IntrinsicLearner and ActorCriticLearner on synthetic steps: streaming order, r_int per step,
// warm-up, dropped out-of-order input, timeouts-terminal handling, weight versions.
#include "cemrrl/learner/intrinsic_learner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "cemrrl/idl/config.h"
#include "cemrrl/learner/ac_learner.h"
#include "cemrrl/nn/policy.h"

namespace cemrrl::learner {
namespace {

TrainOptions SmallOptions(const std::vector<std::string>& overrides = {}) {
  const std::string text =
      "scenario: \"circle_crossing(humans=1,profile=paper)\"\ntrain { warmup_episodes: 1 }"
      "\nsac { batch_size: 8 replay_capacity: 500 }"
      "\nintrinsic { batch_size: 8 replay_capacity: 500 }"
      "\nnetworks { actor_hidden: [8] critic_hidden: [8] rnd_hidden: [8] rnd_out: 4"
      " embedding_hidden: [8] embedding_dim: 4 inverse_hidden: [8] }";
  Result<proto::RunConfig> c = idl::ParseConfig(text, "intrinsic_learner_test", overrides);
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  Result<TrainOptions> o = MakeTrainOptions(*c);
  EXPECT_TRUE(o.ok()) << o.status().ToString();
  return *o;
}

Step MakeStep(const TrainOptions& o, int t, bool last, float x) {
  Step s;
  s.obs.assign(kRobots * o.dims.obs_dim, x);
  s.next_obs.assign(kRobots * o.dims.obs_dim, x + 0.1f);
  s.joint.assign(o.dims.joint_dim, x + 0.01f * t);
  s.next_joint.assign(o.dims.joint_dim, x + 0.01f * (t + 1));
  s.action.fill(0.1f * (t % 3));
  s.log_prob.fill(-1.0f);
  s.reward.fill(0.5f);
  s.truncated = last;
  return s;
}

// Feeds an episode of `len` steps; returns whether the last step completed it.
bool Feed(IntrinsicLearner* l, const TrainOptions& o, uint64_t id, int len, ScoredEpisode* out,
          int64_t version = 0) {
  bool done = false;
  for (int t = 0; t < len; ++t) {
    StepInfo info;
    info.episode = id;
    info.t = t;
    info.policy_version = version;
    done = l->Ingest(info, MakeStep(o, t, t + 1 == len, 0.2f * id), out);
  }
  return done;
}

TEST(IntrinsicLearner, ScoresEveryStepAndWarmsUp) {
  const TrainOptions o = SmallOptions();
  IntrinsicLearner l(o);
  ASSERT_TRUE(l.enabled());
  ScoredEpisode ep;
  ASSERT_TRUE(Feed(&l, o, 0, 5, &ep));
  ASSERT_EQ(ep.steps.size(), 5u);
  EXPECT_EQ(ep.first.episode, 0u);
  double sum = 0;
  for (const Step& s : ep.steps) {
    EXPECT_GT(s.r_int, 0.0f);  // c_s = -beta * (-3) > 0 at least
    sum += s.r_int;
  }
  EXPECT_NEAR(ep.mean_r_int, sum / 5, 1e-6);
  EXPECT_EQ(l.counters().updates, 0);  // episode 0 is the warm-up
  ASSERT_TRUE(Feed(&l, o, 1, 4, &ep));
  EXPECT_EQ(l.counters().updates, 4);  // one per ingested step afterwards
  EXPECT_EQ(ep.intrinsic_updates, 4);
  EXPECT_EQ(l.replay()->num_episodes(), 2u);
}

// A rate limit of one round per 4 steps: rounds at steps 3, 7 and the last of a 10-step
// episode, every step still scored; an episode shorter than the limit keeps its last round.
TEST(IntrinsicLearner, StepsPerUpdateThinsTheRoundsNotTheScoring) {
  const TrainOptions o = SmallOptions({"intrinsic.steps_per_update=4"});
  IntrinsicLearner l(o);
  ScoredEpisode ep;
  ASSERT_TRUE(Feed(&l, o, 0, 5, &ep));  // warm-up
  ASSERT_TRUE(Feed(&l, o, 1, 10, &ep));
  EXPECT_EQ(l.counters().updates, 3);
  EXPECT_EQ(l.counters().steps, 15);
  for (const Step& s : ep.steps) EXPECT_GT(s.r_int, 0.0f);
  ASSERT_TRUE(Feed(&l, o, 2, 2, &ep));
  EXPECT_EQ(l.counters().updates, 4);
  ASSERT_TRUE(Feed(&l, o, 3, 8, &ep));  // steps 3 and 7 (the last): two rounds
  EXPECT_EQ(l.counters().updates, 6);
  const std::vector<std::string> zero = {"intrinsic.steps_per_update=0"};
  const Result<proto::RunConfig> bad = idl::ParseConfig("", "intrinsic_learner_test", zero);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("intrinsic.steps_per_update"), std::string::npos)
      << bad.status().ToString();
}

TEST(IntrinsicLearner, DropsOutOfOrderSteps) {
  const TrainOptions o = SmallOptions();
  IntrinsicLearner l(o);
  ScoredEpisode ep;
  StepInfo info;
  info.t = 3;  // no open episode
  EXPECT_FALSE(l.Ingest(info, MakeStep(o, 3, true, 0.f), &ep));
  EXPECT_EQ(l.counters().rejected_steps, 1);
  info.t = 0;
  EXPECT_FALSE(l.Ingest(info, MakeStep(o, 0, false, 0.f), &ep));
  info.t = 2;  // gap
  EXPECT_FALSE(l.Ingest(info, MakeStep(o, 2, true, 0.f), &ep));
  EXPECT_EQ(l.counters().rejected_steps, 2);
  ASSERT_TRUE(Feed(&l, o, 7, 3, &ep));  // a new step 0 abandons the open episode
  EXPECT_EQ(l.counters().abandoned_episodes, 1);
  EXPECT_EQ(ep.steps.size(), 3u);
}

TEST(IntrinsicLearner, MrSacPassesThroughWithZeroReward) {
  const TrainOptions o = SmallOptions({"algorithm=MR_SAC"});
  IntrinsicLearner l(o);
  EXPECT_FALSE(l.enabled());
  ScoredEpisode ep;
  ASSERT_TRUE(Feed(&l, o, 0, 3, &ep));
  ASSERT_TRUE(Feed(&l, o, 1, 3, &ep));
  for (const Step& s : ep.steps) EXPECT_EQ(s.r_int, 0.0f);
  EXPECT_EQ(l.counters().updates, 0);
  EXPECT_EQ(l.beta(), 0.0);
}

TEST(ActorCriticLearner, WarmupThenVersionedWeights) {
  const TrainOptions o = SmallOptions({"sac.ac_updates_per_episode=2"});
  IntrinsicLearner il(o);
  ActorCriticLearner ac(o);
  ScoredEpisode ep;
  Feed(&il, o, 0, 4, &ep);
  const nn::PolicyWeights w0 = ac.Weights();
  EXPECT_EQ(ac.IngestEpisode(ep).updates, 0);  // warm-up episode
  EXPECT_EQ(ac.Weights().robots, w0.robots);
  Feed(&il, o, 1, 4, &ep);
  const AcReport r = ac.IngestEpisode(ep);
  EXPECT_EQ(r.updates, 2);
  EXPECT_DOUBLE_EQ(r.lr, o.slow.LearningRate(1));
  const nn::PolicyWeights w2 = ac.Weights();
  EXPECT_EQ(w2.version, 2);
  EXPECT_EQ(w2.fingerprint, w0.fingerprint);
  EXPECT_NE(w2.robots[0], w0.robots[0]);
  EXPECT_EQ(ac.replay().size(), 8u);
}

TEST(ActorCriticLearner, CriticWarmupHoldsTheActorsWithoutDemonstrations) {
  // episode 0: replay warm-up; episodes 1, 2: critics only; episode 3 on: actors too.
  const TrainOptions o =
      SmallOptions({"sac.ac_updates_per_episode=2", "sac.critic_warmup_episodes=3"});
  IntrinsicLearner il(o);
  ActorCriticLearner ac(o);
  ScoredEpisode ep;
  const nn::PolicyWeights w0 = ac.Weights();
  for (uint64_t e = 0; e < 3; ++e) {
    Feed(&il, o, e, 4, &ep);
    ac.IngestEpisode(ep);
    EXPECT_EQ(ac.Weights().robots, w0.robots) << "episode " << e;
  }
  EXPECT_EQ(ac.updates(), 4);  // the critics did step
  Feed(&il, o, 3, 4, &ep);
  ac.IngestEpisode(ep);
  EXPECT_NE(ac.Weights().robots[0], w0.robots[0]);
}

TEST(ActorCriticLearner, ResidualAnchorKeepsTheCorrectionsSmall) {
  // The same episodes, with and without the anchor: the anchored actors' deterministic
  // residuals stay nearer 0 (the controller) on the batch observations.
  const auto mean_residual = [](double anchor) {
    const std::string residual = "scenario=circle_crossing(humans=1,profile=paper,residual_scale=0.5)";
    const TrainOptions o = SmallOptions(
        {residual, "sac.ac_updates_per_episode=8",
         "sac.residual_anchor=" + std::to_string(anchor), "step_size.base=0.005"});
    EXPECT_TRUE(o.sac.zero_initial_mean);
    IntrinsicLearner il(o);
    ActorCriticLearner ac(o);
    ScoredEpisode ep;
    AcReport last;
    for (uint64_t e = 0; e < 12; ++e) {
      Feed(&il, o, e, 6, &ep);
      last = ac.IngestEpisode(ep);
    }
    EXPECT_EQ(last.clone_weight, anchor);
    const nn::PolicyWeights w = ac.Weights();
    nn::Policy policy(o.actor);
    EXPECT_TRUE(policy.LoadValues(w.robots[0], w.fingerprint).ok());
    double sum = 0;
    for (int t = 0; t < 6; ++t) {
      const Step s = MakeStep(o, t, false, 0.f);
      float action[2], log_prob = 0;
      policy.Act(std::span<const float>(s.obs.data(), o.dims.obs_dim), nullptr, true, action,
                 &log_prob);
      sum += std::abs(action[0]) + std::abs(action[1]);
    }
    return sum;
  };
  const double free = mean_residual(0.0), anchored = mean_residual(50.0);
  EXPECT_GT(free, 1e-3);  // the critic does move the unanchored residual
  EXPECT_LT(anchored, 0.5 * free);
}

TEST(ActorCriticLearner, TimeoutsTerminalOnlyWhenConfigured) {
  for (bool terminal : {false, true}) {
    const TrainOptions o =
        SmallOptions({std::string("sac.timeouts_terminal=") + (terminal ? "true" : "false")});
    IntrinsicLearner il(o);
    ActorCriticLearner ac(o);
    ScoredEpisode ep;
    Feed(&il, o, 0, 3, &ep);  // ends truncated
    ac.IngestEpisode(ep);
    const RecordLayout layout(o.dims);
    float terminal_flags = 0;
    for (size_t i = 0; i < ac.replay().size(); ++i) {
      terminal_flags += ac.replay().record(i)[layout.terminated];
    }
    EXPECT_EQ(terminal_flags, terminal ? 1.0f : 0.0f);
  }
}

}  // namespace
}  // namespace cemrrl::learner
