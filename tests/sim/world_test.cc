// ResetWorld / StepWorld: kinematics and bounds, swept collisions, termination precedence,
// layout, reference pre-move formation reward, sudden stop and reversal.
#include "cemrrl/sim/world.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "cemrrl/sim/rewards.h"
#include "cemrrl/sim/scenario.h"

namespace cemrrl::sim {
namespace {

constexpr double kPi = std::numbers::pi;

// Paper profile without noise or layout rotation.
WorldModel QuietModel(int humans, Profile profile = Profile::kPaper) {
  WorldModel m = ProfilePreset(profile);
  m.num_humans = humans;
  m.obs_noise = 0.0;
  m.action_noise = 0.0;
  m.randomize_layout = false;
  return m;
}

struct World {
  explicit World(const WorldModel& model) : m(model), rng(1), orca(model.orca) {
    ResetWorld(m, rng, &s);
  }
  StepResult Step(const JointAction& a) { return StepWorld(m, a, rng, &orca, &s); }
  WorldModel m;
  Rng rng;
  OrcaSolver orca;
  WorldState s;
};

// Pins pedestrian j at p: stopped, goal = p.
void PinHuman(WorldState* s, int j, Vec2 p) {
  s->humans[j].position = p;
  s->humans[j].goal = p;
  s->humans[j].velocity = Vec2{};
  s->human_stopped[j] = true;
}

// Moves the robots far from the pedestrians (who ignore them) so nothing collides.
void ParkRobots(WorldState* s) {
  for (int i = 0; i < kNumRobots; ++i) s->robots[i].position = Vec2{50.0 + 2.0 * i, 50.0};
}

TEST(WorldTest, UnicycleUsesHeadingBeforeUpdate) {
  World w(QuietModel(0));
  w.s.robots[0].heading = 0.0;
  const Vec2 p0 = w.s.robots[0].position;
  w.Step({1.0, 0.5, 0.0, 0.0, 0.0, 0.0});
  EXPECT_NEAR(w.s.robots[0].position.x, p0.x + 0.25, 1e-12);  // Δt·v·cos 0
  EXPECT_NEAR(w.s.robots[0].position.y, p0.y, 1e-12);
  EXPECT_NEAR(w.s.robots[0].heading, 0.25 * 0.5 * kPi / 2.0, 1e-12);  // Δt·w
  EXPECT_NEAR(w.s.robots[0].velocity.x, 1.0, 1e-12);
}

TEST(WorldTest, UnicycleCommandsAreClippedToBounds) {
  World w(QuietModel(0));
  w.s.robots[1].heading = kPi / 2.0;
  const Vec2 p1 = w.s.robots[1].position;
  w.Step({0.0, 0.0, 5.0, -7.0, 0.0, 0.0});  // out of [−1, 1]: v = v_max, w = −w_max
  EXPECT_NEAR(w.s.robots[1].position.y, p1.y + 0.25, 1e-12);
  EXPECT_NEAR(w.s.robots[1].heading, kPi / 2.0 - 0.25 * kPi / 2.0, 1e-12);
}

TEST(WorldTest, ActionNoiseKeepsCommandsInBounds) {
  WorldModel m = QuietModel(0);
  m.action_noise = 0.5;
  World w(m);
  for (int t = 0; t < 20 && w.s.outcome == Outcome::kRunning; ++t) {
    const Vec2 before = w.s.robots[0].position;
    const double psi = w.s.robots[0].heading;
    w.Step({1.0, 1.0, 0.0, 0.0, 0.0, 0.0});
    EXPECT_LE(Norm(w.s.robots[0].position - before), 0.25 + 1e-12);
    EXPECT_LE(std::abs(std::remainder(w.s.robots[0].heading - psi, 2 * kPi)),
              0.25 * kPi / 2.0 + 1e-12);
  }
}

TEST(WorldTest, HolonomicNoiseKeepsSpeedBounded) {
  WorldModel m = QuietModel(0, Profile::kReference);
  m.action_noise = 0.5;
  World w(m);
  for (int t = 0; t < 20 && w.s.outcome == Outcome::kRunning; ++t) {
    w.Step({0.0, 1.0, 0.0, 0.0, 0.0, 0.0});
    EXPECT_LE(Norm(w.s.robots[0].velocity), 1.0 + 1e-12);
    EXPECT_LE(Norm(w.s.robots[1].velocity), 1.0 + 1e-12);
  }
}

TEST(WorldTest, HolonomicCommandIsGainThenNormClip) {
  WorldModel m = QuietModel(0, Profile::kReference);
  const Vec2 diag = ActionToCommand(m, 1.0, 1.0);  // 1.3·(1, 1) clipped to norm 1
  EXPECT_NEAR(diag.x, std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(diag.y, std::sqrt(0.5), 1e-12);
  const Vec2 half = ActionToCommand(m, 0.5, 0.0);  // 0.65 < 1: unclipped
  EXPECT_NEAR(half.x, 0.65, 1e-12);
  EXPECT_NEAR(half.y, 0.0, 1e-12);
  World w(m);
  const Vec2 p0 = w.s.robots[0].position;
  w.Step({-0.5, 0.0, 0.0, 0.0, 0.0, 0.0});
  EXPECT_NEAR(w.s.robots[0].position.x, p0.x - 0.25 * 0.65, 1e-12);
  EXPECT_NEAR(w.s.robots[0].position.y, p0.y, 1e-12);
}

TEST(WorldTest, SweepCatchesFastPassThrough) {
  WorldModel m = QuietModel(1);
  m.kinematics = Kinematics::kHolonomic;
  m.holonomic_gain = 1.0;
  m.v_max = 12.0;  // 3 m per step
  World w(m);
  PinHuman(&w.s, 0, Vec2{0.0, 0.0});
  w.s.robots[0].position = Vec2{-1.5, 0.0};
  // Both end points are 1.5 m from the pedestrian: a point-in-time check sees no contact.
  ASSERT_GT(1.5, w.s.robots[0].radius + w.s.humans[0].radius);
  const StepResult r = w.Step({1.0, 0.0, 0.0, 0.0, 0.0, 0.0});
  EXPECT_NEAR(w.s.robots[0].position.x, 1.5, 1e-12);
  EXPECT_EQ(r.outcome, Outcome::kCollision);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_NEAR(r.d_min[0], -0.6, 1e-12);  // passes through the centre: 0 − 0.3 − 0.3
  EXPECT_DOUBLE_EQ(r.rewards[0], -0.25);
  EXPECT_EQ(r.hit_pedestrian, 0b001);  // the leader, with a pedestrian
  EXPECT_EQ(r.hit_robot, 0);
}

// Leader and follower 1 head-on, 0.7 m apart, closing at 2 m/s (0.5 m per step): they
// touch mid-step and end 0.2 m apart, d = 0.2 − 0.6 = −0.4.
void HeadOnRobots(World* w) {
  w->s.robots[0].position = Vec2{0.0, 0.0};
  w->s.robots[0].heading = 0.0;
  w->s.robots[1].position = Vec2{0.7, 0.0};
  w->s.robots[1].heading = kPi;
  w->s.robots[2].position = Vec2{0.0, -10.0};
}

TEST(WorldTest, RobotRobotSweepCountsInPaperDmin) {
  World w(QuietModel(1));
  PinHuman(&w.s, 0, Vec2{0.0, 20.0});
  HeadOnRobots(&w);
  const StepResult r = w.Step({1.0, 0.0, 1.0, 0.0, 0.0, 0.0});
  EXPECT_EQ(r.outcome, Outcome::kCollision);
  EXPECT_NEAR(r.d_min[0], -0.4, 1e-12);
  EXPECT_NEAR(r.d_min[1], -0.4, 1e-12);
  EXPECT_DOUBLE_EQ(r.rewards[0], -0.25);
  EXPECT_EQ(r.hit_robot, 0b011);  // leader and follower 1, with each other
  EXPECT_EQ(r.hit_pedestrian, 0);
  EXPECT_EQ(w.s.outcome, Outcome::kCollision);
}

TEST(WorldTest, ReferenceDminIgnoresRobotsButRobotCollisionStillEnds) {
  WorldModel m = QuietModel(1, Profile::kReference);
  m.kinematics = Kinematics::kUnicycle;  // reuse the head-on set-up
  World w(m);
  PinHuman(&w.s, 0, Vec2{0.0, 20.0});
  HeadOnRobots(&w);
  const StepResult r = w.Step({1.0, 0.0, 1.0, 0.0, 0.0, 0.0});
  EXPECT_EQ(r.outcome, Outcome::kCollision);
  EXPECT_NEAR(r.d_min[0], 20.0 - 0.6, 1e-9);  // pedestrians only
  EXPECT_NEAR(r.d_min[2], Norm(Vec2{0.0, -10.0} - Vec2{0.0, 20.0}) - 0.6, 1e-9);
  EXPECT_DOUBLE_EQ(r.rewards[0], -5.0);  // the collision still costs
}

TEST(WorldTest, CollisionBeatsSuccessInTheSameStep) {
  World w(QuietModel(1));
  w.s.robots[0].position = w.s.robots[0].goal - Vec2{0.1, 0.0};  // reaches with v = 0
  PinHuman(&w.s, 0, w.s.robots[1].position + Vec2{0.4, 0.0});   // overlaps follower 1
  const StepResult r = w.Step({0.0, 0.0, 0.0, 0.0, 0.0, 0.0});
  EXPECT_EQ(r.outcome, Outcome::kCollision);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(w.s.outcome, Outcome::kCollision);
  EXPECT_DOUBLE_EQ(r.rewards[1], -0.25);
  EXPECT_EQ(r.hit_pedestrian, 0b010);  // follower 1 only
}

TEST(WorldTest, SuccessBeatsTimeout) {
  WorldModel m = QuietModel(0);
  m.max_steps = 1;
  World w(m);
  w.s.robots[0].position = w.s.robots[0].goal - Vec2{0.1, 0.0};
  const StepResult r = w.Step({0.0, 0.0, 0.0, 0.0, 0.0, 0.0});
  EXPECT_EQ(r.outcome, Outcome::kSuccess);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_DOUBLE_EQ(r.rewards[0], 100.0);
}

TEST(WorldTest, TimeoutTruncatesAtMaxSteps) {
  WorldModel m = QuietModel(0);
  m.max_steps = 3;
  World w(m);
  StepResult r;
  for (int t = 0; t < 3; ++t) {
    EXPECT_EQ(w.s.outcome, Outcome::kRunning);
    r = w.Step({0.0, 0.0, 0.0, 0.0, 0.0, 0.0});
  }
  EXPECT_EQ(r.outcome, Outcome::kTimeout);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_NEAR(w.s.time, 0.75, 1e-12);
}

TEST(WorldTest, NanActionEndsEpisodeWithoutMoving) {
  World w(QuietModel(2));
  const Vec2 p0 = w.s.robots[0].position;
  const StepResult r = w.Step({std::nan(""), 0.0, 0.0, 0.0, 0.0, 0.0});
  EXPECT_TRUE(r.numerical_error);
  EXPECT_TRUE(r.truncated);
  EXPECT_NE(w.s.outcome, Outcome::kRunning);
  EXPECT_EQ(w.s.robots[0].position, p0);
}

TEST(WorldTest, RotatedLayoutKeepsFormationGeometry) {
  WorldModel m = QuietModel(5);
  m.randomize_layout = true;
  Rng rng(11);
  WorldState s;
  for (int e = 0; e < 20; ++e) {
    ResetWorld(m, rng, &s);
    const double phi = s.layout_angle;
    const Vec2 l0 = Rotate(m.leader_start, phi);
    EXPECT_NEAR(Norm(s.robots[0].position - l0), 0.0, 1e-12);
    for (int f = 1; f <= 2; ++f) {
      const Vec2 slot = Rotate(m.formation_offsets[f - 1], phi);
      EXPECT_NEAR(Norm(s.robots[f].goal - s.robots[0].goal - slot), 0.0, 1e-9);
      EXPECT_NEAR(Norm(s.robots[f].position - l0 - Rotate(m.follower_start_offsets[f - 1], phi)),
                  0.0, 1e-12);
      // Initial headings face the goal.
      const Vec2 to_goal = s.robots[f].goal - s.robots[f].position;
      EXPECT_NEAR(s.robots[f].heading, std::atan2(to_goal.y, to_goal.x), 1e-12);
    }
    // Followers trail the leader: slot behind it along the travel direction.
    const Vec2 travel = Normalized(s.robots[0].goal - s.robots[0].position);
    EXPECT_LT(Dot(s.formation_world[0], travel), 0.0);
    // Pedestrians: goal opposite about the centre, starts ≥ 0.8 m from all starts/goals.
    for (size_t j = 0; j < s.humans.size(); ++j) {
      EXPECT_NEAR(Norm(s.humans[j].goal + s.humans[j].start), 0.0, 1e-12);
      for (size_t k = 0; k < j; ++k) {
        EXPECT_GE(Norm(s.humans[j].start - s.humans[k].start), 0.8);
        EXPECT_GE(Norm(s.humans[j].start - s.humans[k].goal), 0.8);
      }
      for (const Agent& r : s.robots) {
        EXPECT_GE(Norm(s.humans[j].start - r.start), 0.8);
        EXPECT_GE(Norm(s.humans[j].start - r.goal), 0.8);
      }
    }
  }
}

TEST(WorldTest, ReferenceLayoutIsFixedAndWorldFrame) {
  World w(QuietModel(5, Profile::kReference));
  EXPECT_NEAR(Norm(w.s.robots[1].position - Vec2{2.0, -4.0}), 0.0, 1e-12);
  EXPECT_NEAR(Norm(w.s.robots[2].goal - Vec2{-1.5, 2.677}), 0.0, 1e-12);
  EXPECT_NEAR(Norm(w.s.formation_world[0] - Vec2{1.5, 1.3229}), 0.0, 1e-12);
  for (const Agent& h : w.s.humans) {
    EXPECT_NEAR(Norm(h.start - Vec2{-1.1, 0.0}), 3.3, 0.5 * std::sqrt(2.0) + 1e-9);
  }
}

TEST(WorldTest, ReferenceFollowerRewardUsesPreMoveFormationError) {
  World w(QuietModel(0, Profile::kReference));
  // Follower 1 exactly on its slot (e = 0), then driven away at full speed.
  w.s.robots[1].position = w.s.robots[0].position + w.s.formation_world[0];
  const StepResult r = w.Step({0.0, 0.0, 1.0, 0.0, 0.0, 0.0});
  EXPECT_NEAR(r.formation_error[0], 0.25, 1e-12);       // post-move e
  EXPECT_GT(r.formation_error[0], 0.2);                 // F(post) would be < 1
  EXPECT_DOUBLE_EQ(r.rewards[1], 1.0);                  // F(pre) = F(0)
}

// The shaping terms wired through one real step (not just the reward functions): a follower
// driven toward its slot earns offset + k (e_before - e_after) on top of F(e_after), one
// driven away pays it; the leader's progress uses its goal distance before and after.
TEST(WorldTest, ShapingTermsUseTheStepsBeforeAndAfterValues) {
  WorldModel m = QuietModel(0);
  m.rewards.formation_offset = 1.0;
  m.rewards.formation_progress = 2.0;
  m.rewards.progress_scale = 2.0;
  m.rewards.leader_step = -0.1;
  World w(m);
  const Vec2 slot = w.s.robots[0].position + w.s.formation_world[0];
  // Follower 1 one metre behind its slot along x, facing it; follower 2 on its slot.
  w.s.robots[1].position = slot - Vec2{1.0, 0.0};
  w.s.robots[1].heading = 0.0;
  w.s.robots[2].position = w.s.robots[0].position + w.s.formation_world[1];
  const Vec2 goal = w.s.robots[0].goal;
  const double leader_before = Norm(w.s.robots[0].position - goal);
  w.s.robots[0].heading = std::atan2(goal.y - w.s.robots[0].position.y,
                                     goal.x - w.s.robots[0].position.x);
  // Leader drives toward its goal at half speed, follower 1 at full speed toward its slot.
  const StepResult r = w.Step({0.5, 0.0, 1.0, 0.0, 0.0, 0.0});
  const double leader_after = Norm(w.s.robots[0].position - goal);
  EXPECT_LT(leader_after, leader_before);
  EXPECT_NEAR(r.rewards[0], 2.0 * (leader_before - leader_after) - 0.1, 1e-9);
  const double e_after = r.formation_error[0];
  EXPECT_LT(e_after, 1.0);  // closer to the slot (the leader moved 0.125 m, it 0.25 m)
  EXPECT_NEAR(r.rewards[1], FormationShaping(Profile::kPaper, e_after) + 1.0 + 2.0 * (1.0 - e_after),
              1e-9);

  World back(m);
  back.s.robots[1].position = back.s.robots[0].position + back.s.formation_world[0];
  back.s.robots[1].heading = kPi;  // drives away from its slot
  const StepResult away = back.Step({0.0, 0.0, 1.0, 0.0, 0.0, 0.0});
  EXPECT_NEAR(away.formation_error[0], 0.25, 1e-9);
  EXPECT_NEAR(away.rewards[1], FormationShaping(Profile::kPaper, 0.25) + 1.0 - 2.0 * 0.25, 1e-9);
}

TEST(WorldTest, SuddenStopFreezesThePedestrian) {
  Result<WorldModel> m = MakeScenario("sudden_stop(stop_ped=1,stop_at=1.0,noise=0)");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  World w(*m);
  ParkRobots(&w.s);
  const JointAction zero{};
  Vec2 before = w.s.humans[1].position;
  w.Step(zero);
  EXPECT_GT(Norm(w.s.humans[1].position - before), 0.05);  // walking before t_s
  while (w.s.time < 1.0 - 1e-9) w.Step(zero);
  before = w.s.humans[1].position;
  for (int t = 0; t < 10 && w.s.outcome == Outcome::kRunning; ++t) {
    w.Step(zero);
    EXPECT_EQ(w.s.humans[1].position, before);
    EXPECT_EQ(w.s.humans[1].velocity, Vec2{});
  }
}

TEST(WorldTest, ReversalSendsThePedestrianBack) {
  Result<WorldModel> m = MakeScenario("reversal(reverse_ped=0,reverse_at=1.5,noise=0,humans=1)");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  World w(*m);
  ParkRobots(&w.s);
  const JointAction zero{};
  const Vec2 start = w.s.humans[0].start;
  const Vec2 first_goal = w.s.humans[0].goal;
  while (w.s.time < 1.5 - 1e-9) w.Step(zero);
  EXPECT_EQ(w.s.humans[0].goal, first_goal);  // not yet reversed at t < t_r
  const double away = Norm(w.s.humans[0].position - start);
  EXPECT_GT(away, 1.0);
  w.Step(zero);  // the step starting at t_r reverses
  EXPECT_EQ(w.s.humans[0].goal, start);
  for (int t = 0; t < 6 && w.s.outcome == Outcome::kRunning; ++t) w.Step(zero);
  EXPECT_LT(Norm(w.s.humans[0].position - start), away - 0.5);
}

}  // namespace
}  // namespace cemrrl::sim
