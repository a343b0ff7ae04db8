// RolloutActor: step records, episode bookkeeping, seeding, the double-buffered weight swap
// at episode boundaries; EvaluatePolicy (deterministic test episodes).
#include "cemrrl/actor/rollout_actor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "cemrrl/actor/evaluate.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/sim/observation.h"
#include "cemrrl/sim/scenario.h"

namespace cemrrl::actor {
namespace {

ActorOptions MakeOptions(bool attention = false, int envs = 1) {
  ActorOptions o;
  Result<sim::WorldModel> m = sim::MakeScenario("circle_crossing(humans=2,time_limit=3)");
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  o.model = *m;
  o.attention_view = attention;
  o.num_envs = envs;
  const int obs_dim = attention ? sim::kSelfDim + (2 + o.model.num_humans) * sim::kRowDim
                                : sim::MlpObsDim(o.model.k_nearest);
  o.policy.encoder.obs_dim = obs_dim;
  o.policy.encoder.attention = attention;
  if (attention) {
    o.policy.encoder.rows = 2 + o.model.num_humans;
    o.policy.encoder.shape.model_dim = 8;
    o.policy.encoder.shape.heads = 2;
    o.policy.encoder.shape.ffn_dim = 16;
  }
  o.policy.hidden = {16};
  o.env_seed = 11;
  o.noise_seed = 12;
  return o;
}

// Weights with every value = v, in the layout of the actor's policies.
nn::PolicyWeights ConstantWeights(const ActorOptions& o, int64_t version, float v) {
  nn::Policy p(o.policy);
  nn::PolicyWeights w;
  w.version = version;
  w.fingerprint = p.fingerprint();
  for (auto& r : w.robots) r.assign(p.values().size(), v);
  return w;
}

struct Episode {
  std::vector<nn::Step> steps;
  std::vector<nn::StepInfo> infos;
  EpisodeStats stats;
};

Episode PlayEpisode(RolloutActor* a, int env = 0) {
  Episode e;
  for (;;) {
    nn::Step s;
    nn::StepInfo i;
    const bool done = a->StepEnv(env, &s, &i, &e.stats);
    e.steps.push_back(s);
    e.infos.push_back(i);
    if (done) return e;
  }
}

TEST(RolloutActor, StepRecordsAreConsistent) {
  for (bool attention : {false, true}) {
    RolloutActor a(MakeOptions(attention));
    const Episode e = PlayEpisode(&a);
    ASSERT_FALSE(e.steps.empty());
    EXPECT_EQ(e.stats.metrics.steps, static_cast<int>(e.steps.size()));
    double ret0 = 0;
    for (size_t t = 0; t < e.steps.size(); ++t) {
      const nn::Step& s = e.steps[t];
      EXPECT_EQ(s.obs.size(), static_cast<size_t>(nn::kRobots * a.obs_dim()));
      EXPECT_EQ(s.next_joint.size(), static_cast<size_t>(sim::kJointDim));
      EXPECT_EQ(e.infos[t].t, static_cast<int>(t));
      EXPECT_EQ(e.infos[t].episode, 0u);
      for (float x : s.action) EXPECT_LE(std::abs(x), 1.0f);
      for (float lp : s.log_prob) EXPECT_TRUE(std::isfinite(lp));
      if (t + 1 < e.steps.size()) {
        EXPECT_FALSE(s.terminated || s.truncated);
        EXPECT_EQ(s.next_obs, e.steps[t + 1].obs);  // next_obs of t is obs of t + 1
      } else {
        EXPECT_TRUE(s.terminated || s.truncated);
      }
      const bool success_end =
          t + 1 == e.steps.size() && e.stats.metrics.outcome == sim::Outcome::kSuccess;
      EXPECT_EQ(s.success, success_end) << "t=" << t;
      ret0 += s.reward[0];
    }
    EXPECT_NEAR(ret0, e.stats.metrics.ext_return[0], 1e-4);
    EXPECT_EQ(PlayEpisode(&a).infos[0].episode, 1u);  // ids increase per stream
  }
}

TEST(RolloutActor, SameSeedsSameSteps) {
  RolloutActor a(MakeOptions()), b(MakeOptions());
  ActorOptions other = MakeOptions();
  other.noise_seed = 99;
  RolloutActor c(other);
  const Episode ea = PlayEpisode(&a), eb = PlayEpisode(&b), ec = PlayEpisode(&c);
  ASSERT_EQ(ea.steps.size(), eb.steps.size());
  for (size_t t = 0; t < ea.steps.size(); ++t) {
    EXPECT_EQ(ea.steps[t].obs, eb.steps[t].obs);
    EXPECT_EQ(ea.steps[t].action, eb.steps[t].action);
  }
  EXPECT_NE(ea.steps[0].action, ec.steps[0].action);  // other policy noise
  EXPECT_EQ(ea.steps[0].obs, ec.steps[0].obs);        // same env seed
}

TEST(RolloutActor, WeightsSwapOnlyAtEpisodeBoundaries) {
  const ActorOptions o = MakeOptions();
  RolloutActor a(o);
  ASSERT_TRUE(a.SetWeights(ConstantWeights(o, 1, 0.01f)).ok());
  nn::Step s;
  nn::StepInfo info;
  EpisodeStats stats;
  bool done = a.StepEnv(0, &s, &info, &stats);
  EXPECT_EQ(info.policy_version, 1);
  // Mid-episode push: staged, not used until the next episode starts.
  ASSERT_TRUE(a.SetWeights(ConstantWeights(o, 2, -0.01f)).ok());
  EXPECT_EQ(a.staged_version(), 2);
  while (!done) {
    done = a.StepEnv(0, &s, &info, &stats);
    EXPECT_EQ(info.policy_version, 1);
    EXPECT_EQ(a.env_version(0), 1);
  }
  EXPECT_EQ(stats.policy_version, 1);
  a.StepEnv(0, &s, &info, &stats);
  EXPECT_EQ(info.policy_version, 2);
  // Older versions never replace newer staged ones.
  ASSERT_TRUE(a.SetWeights(ConstantWeights(o, 1, 0.5f)).ok());
  EXPECT_EQ(a.staged_version(), 2);
}

TEST(RolloutActor, SwapAtStepTakesEffectImmediately) {
  ActorOptions o = MakeOptions();
  o.swap_at_step = true;
  RolloutActor a(o);
  nn::Step s;
  nn::StepInfo info;
  a.StepEnv(0, &s, &info, nullptr);
  ASSERT_TRUE(a.SetWeights(ConstantWeights(o, 3, 0.02f)).ok());
  a.StepEnv(0, &s, &info, nullptr);
  EXPECT_EQ(info.policy_version, 3);
}

TEST(RolloutActor, RejectsForeignWeights) {
  const ActorOptions o = MakeOptions();
  RolloutActor a(o);
  nn::PolicyWeights w = ConstantWeights(o, 1, 0.0f);
  w.fingerprint ^= 1;
  EXPECT_EQ(a.SetWeights(w).code(), ErrorCode::kFailedPrecondition);
  w = ConstantWeights(o, 1, 0.0f);
  w.robots[2].pop_back();
  EXPECT_EQ(a.SetWeights(w).code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(a.staged_version(), -1);
}

TEST(RolloutActor, DeterministicActionsIgnoreNoiseSeed) {
  ActorOptions o = MakeOptions();
  o.deterministic = true;
  // Same published weights (a random init), different noise seeds.
  nn::Policy init(o.policy, 5);
  nn::PolicyWeights w = ConstantWeights(o, 1, 0.0f);
  for (auto& r : w.robots) r.assign(init.values().begin(), init.values().end());
  RolloutActor a(o);
  o.noise_seed = 1234;
  RolloutActor b(o);
  ASSERT_TRUE(a.SetWeights(w).ok());
  ASSERT_TRUE(b.SetWeights(w).ok());
  const Episode ea = PlayEpisode(&a), eb = PlayEpisode(&b);
  ASSERT_EQ(ea.steps.size(), eb.steps.size());
  EXPECT_EQ(ea.steps.back().action, eb.steps.back().action);
  EXPECT_NE(ea.steps[0].action, ea.steps[1].action);  // not a constant policy
}

TEST(RolloutActor, EnvsAreSeededIndependentlyAndRestartReplaysTheRng) {
  RolloutActor a(MakeOptions(false, 2));
  nn::Step s0, s1;
  nn::StepInfo i0, i1;
  a.StepEnv(0, &s0, &i0, nullptr);
  a.StepEnv(1, &s1, &i1, nullptr);
  EXPECT_NE(s0.obs, s1.obs);
  EXPECT_EQ(i1.env, 1);
  // A saved RNG + RestartAll gives the same next episode as an uninterrupted run.
  Episode rest = PlayEpisode(&a, 0);
  const Rng::Snapshot env_rng = a.env_rng(0).snapshot();
  const Rng::Snapshot noise_rng = a.noise_rng(0).snapshot();
  const Episode next = PlayEpisode(&a, 0);
  a.env_rng(0).restore(env_rng);
  a.noise_rng(0).restore(noise_rng);
  a.RestartAll();
  const Episode again = PlayEpisode(&a, 0);
  ASSERT_EQ(next.steps.size(), again.steps.size());
  EXPECT_EQ(next.steps.front().obs, again.steps.front().obs);
  EXPECT_EQ(next.steps.back().action, again.steps.back().action);
}

}  // namespace
}  // namespace cemrrl::actor


namespace cemrrl::actor {
namespace {

TEST(EvaluatePolicy, DeterministicAndRejectsForeignWeights) {
  const ActorOptions o = MakeOptions();
  nn::Policy init(o.policy, 3);
  nn::PolicyWeights w = ConstantWeights(o, 1, 0.0f);
  for (auto& r : w.robots) r.assign(init.values().begin(), init.values().end());
  const uint64_t seed = sim::EvalSeed(o.model.num_humans);
  Result<std::vector<sim::EpisodeMetrics>> a = EvaluatePolicy(o.model, o.policy, w, 3, seed);
  Result<std::vector<sim::EpisodeMetrics>> b = EvaluatePolicy(o.model, o.policy, w, 3, seed);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  ASSERT_EQ(a->size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NE((*a)[k].outcome, sim::Outcome::kRunning);
    EXPECT_EQ((*a)[k].ext_return, (*b)[k].ext_return);
  }
  w.fingerprint ^= 7;
  EXPECT_FALSE(EvaluatePolicy(o.model, o.policy, w, 1, seed).ok());
}

TEST(EvaluatePolicy, AttentionPolicyRunsWithMorePedestrians) {
  const ActorOptions o = MakeOptions(/*attention=*/true);
  nn::Policy init(o.policy, 3);
  nn::PolicyWeights w = ConstantWeights(o, 1, 0.0f);
  for (auto& r : w.robots) r.assign(init.values().begin(), init.values().end());
  sim::WorldModel more = o.model;
  more.num_humans = 4;  // trained with 2
  EXPECT_EQ(PolicyConfigFor(o.policy, more).encoder.rows, 6);
  Result<std::vector<sim::EpisodeMetrics>> r = EvaluatePolicy(more, o.policy, w, 2, 5);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->size(), 2u);
}

}  // namespace
}  // namespace cemrrl::actor
