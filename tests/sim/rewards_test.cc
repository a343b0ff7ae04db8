// Every branch of docs/behaviour.md §3 for both profiles, with numbers checkable by hand.
#include "cemrrl/sim/rewards.h"

#include <cmath>

#include <gtest/gtest.h>

#include "cemrrl/sim/scenario.h"

namespace cemrrl::sim {
namespace {

struct LeaderCase {
  Profile profile;
  double d_min;
  bool reached;
  double before, after;
  double expected;
};

TEST(RewardsTest, LeaderEveryBranchBothProfiles) {
  const LeaderCase cases[] = {
      // paper: collision, discomfort (0.5·0.1 − 0.1), discomfort wins over goal, goal, else 0
      {Profile::kPaper, -0.1, false, 3.0, 2.0, -0.25},
      {Profile::kPaper, 0.1, false, 3.0, 2.0, -0.05},
      {Profile::kPaper, 0.1, true, 0.4, 0.2, -0.05},
      {Profile::kPaper, 0.5, true, 0.4, 0.2, 100.0},
      {Profile::kPaper, 0.5, false, 3.0, 2.0, 0.0},
      // reference: −5, 2.5·(0.1 − 0.2), +10, progress 2·(3 − 2.75)
      {Profile::kReference, -0.1, true, 3.0, 2.0, -5.0},
      {Profile::kReference, 0.1, false, 3.0, 2.0, -0.25},
      {Profile::kReference, 0.5, true, 0.4, 0.2, 10.0},
      {Profile::kReference, 0.5, false, 3.0, 2.75, 0.5},
      {Profile::kReference, 0.5, false, 2.75, 3.0, -0.5},
  };
  for (const LeaderCase& c : cases) {
    const WorldModel m = ProfilePreset(c.profile);
    EXPECT_NEAR(LeaderReward(m, c.d_min, c.reached, c.before, c.after), c.expected, 1e-12)
        << "profile " << static_cast<int>(c.profile) << " d " << c.d_min;
  }
}

struct FollowerCase {
  Profile profile;
  double d_min, e, expected;
};

TEST(RewardsTest, FollowerEveryBranchBothProfiles) {
  const double t15 = std::tanh(1.5);  // F(0.6) = −tanh(4.5 − 3)
  const FollowerCase cases[] = {
      {Profile::kPaper, -0.1, 0.0, -0.25},
      {Profile::kPaper, 0.1, 0.0, -0.05},
      {Profile::kPaper, 0.5, 0.1, 1.0},
      {Profile::kPaper, 0.5, 0.4, 0.0},  // −tanh(3 − 3)
      {Profile::kPaper, 0.5, 0.6, -t15},
      {Profile::kPaper, 0.5, 0.2, t15},  // −tanh(1.5 − 3)
      {Profile::kPaper, 0.5, 1.5, -1.0},
      {Profile::kPaper, 0.5, 3.0, -2.0},
      // reference: −33.5 + F(e) on collision, 2.5·(d − 0.2), tail −e
      {Profile::kReference, -0.1, 0.1, -32.5},
      {Profile::kReference, -0.1, 3.0, -36.5},
      {Profile::kReference, 0.1, 3.0, -0.25},
      {Profile::kReference, 0.5, 0.1, 1.0},
      {Profile::kReference, 0.5, 1.5, -1.0},
      {Profile::kReference, 0.5, 2.5, -2.5},
  };
  for (const FollowerCase& c : cases) {
    const WorldModel m = ProfilePreset(c.profile);
    // The shaping terms are off in both presets: e_before, e_after do not matter.
    EXPECT_NEAR(FollowerReward(m, c.d_min, c.e, 5.0, 1.0), c.expected, 1e-12)
        << "profile " << static_cast<int>(c.profile) << " d " << c.d_min << " e " << c.e;
  }
}

TEST(RewardsTest, FollowerOffsetAndFormationProgressApplyWithoutCollision) {
  WorldModel m = ProfilePreset(Profile::kPaper);
  m.rewards.formation_offset = 1.0;
  m.rewards.formation_progress = 2.0;
  m.rewards.follower_collision = -50.0;
  // Formation error 1.5 → 1.2: F = −1, plus offset 1, plus 2·0.3.
  EXPECT_NEAR(FollowerReward(m, 0.5, 1.2, 1.5, 1.2), -1.0 + 1.0 + 0.6, 1e-12);
  // Moving away from the slot costs: 1.2 → 1.5.
  EXPECT_NEAR(FollowerReward(m, 0.5, 1.5, 1.2, 1.5), -1.0 + 1.0 - 0.6, 1e-12);
  // Discomfort keeps the shaping; a collision does not get it.
  EXPECT_NEAR(FollowerReward(m, 0.1, 1.5, 1.5, 1.5), -0.05 + 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(FollowerReward(m, -0.1, 0.1, 1.5, 0.1), -50.0);
}

TEST(RewardsTest, LeaderStepCostOnEveryStepButCollisionAndGoal) {
  WorldModel m = ProfilePreset(Profile::kPaper);
  m.rewards.leader_step = -0.1;
  m.rewards.progress_scale = 2.0;
  m.rewards.collision = -50.0;
  m.rewards.success = 25.0;
  EXPECT_NEAR(LeaderReward(m, 0.5, false, 3.0, 2.75), 0.5 - 0.1, 1e-12);  // progress
  EXPECT_NEAR(LeaderReward(m, 0.5, false, 3.0, 3.0), -0.1, 1e-12);        // waiting
  EXPECT_NEAR(LeaderReward(m, 0.1, false, 3.0, 2.0), -0.05 - 0.1, 1e-12);  // discomfort
  EXPECT_DOUBLE_EQ(LeaderReward(m, 0.5, true, 0.4, 0.2), 25.0);
  EXPECT_DOUBLE_EQ(LeaderReward(m, -0.1, false, 3.0, 2.0), -50.0);
  // A scenario parameter like the other reward terms.
  Result<WorldModel> s = MakeScenario("circle_crossing(reward_leader_step=-0.25)");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_DOUBLE_EQ(s->rewards.leader_step, -0.25);
}

// reward_discomfort_additive: the discomfort penalty joins the other terms instead of
// replacing them, so skimming a pedestrian is never better than keeping clear of it.
TEST(RewardsTest, AdditiveDiscomfortKeepsFormationAndProgress) {
  WorldModel m = ProfilePreset(Profile::kPaper);
  m.rewards.formation_offset = 1.0;
  m.rewards.progress_scale = 2.0;
  m.rewards.leader_step = -0.1;
  // As written: out of formation (F = −2) a follower near a pedestrian gets −0.05 + 1, more
  // than the −2 + 1 of keeping clear.
  EXPECT_NEAR(FollowerReward(m, 0.1, 3.0, 3.0, 3.0), -0.05 + 1.0, 1e-12);
  EXPECT_NEAR(FollowerReward(m, 0.5, 3.0, 3.0, 3.0), -2.0 + 1.0, 1e-12);
  EXPECT_NEAR(LeaderReward(m, 0.1, false, 3.0, 2.5), -0.05 - 0.1, 1e-12);  // progress lost
  m.rewards.discomfort_additive = true;
  EXPECT_NEAR(FollowerReward(m, 0.1, 3.0, 3.0, 3.0), -0.05 - 2.0 + 1.0, 1e-12);
  EXPECT_LT(FollowerReward(m, 0.1, 3.0, 3.0, 3.0), FollowerReward(m, 0.5, 3.0, 3.0, 3.0));
  EXPECT_NEAR(FollowerReward(m, 0.1, 0.1, 0.1, 0.1), -0.05 + 1.0 + 1.0, 1e-12);  // in slot
  EXPECT_NEAR(LeaderReward(m, 0.1, false, 3.0, 2.5), -0.05 + 1.0 - 0.1, 1e-12);
  EXPECT_NEAR(LeaderReward(m, 0.1, true, 0.4, 0.2), -0.05 + 100.0, 1e-12);  // goal kept
  EXPECT_DOUBLE_EQ(LeaderReward(m, -0.1, true, 0.4, 0.2), m.rewards.collision);
  EXPECT_DOUBLE_EQ(FollowerReward(m, -0.1, 3.0, 3.0, 3.0), m.rewards.follower_collision);
  Result<WorldModel> s = MakeScenario("circle_crossing(reward_discomfort_additive=true)");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_TRUE(s->rewards.discomfort_additive);
  EXPECT_FALSE(MakeScenario("circle_crossing(reward_discomfort_additive=maybe)").ok());
}

TEST(RewardsTest, ShapingTailDiffersByProfile) {
  EXPECT_DOUBLE_EQ(FormationShaping(Profile::kPaper, 1.999), -1.0);
  EXPECT_DOUBLE_EQ(FormationShaping(Profile::kPaper, 2.0), -2.0);
  EXPECT_DOUBLE_EQ(FormationShaping(Profile::kReference, 2.0), -2.0);
  EXPECT_DOUBLE_EQ(FormationShaping(Profile::kReference, 7.0), -7.0);
  EXPECT_DOUBLE_EQ(FormationShaping(Profile::kPaper, 0.199), 1.0);
}

}  // namespace
}  // namespace cemrrl::sim
