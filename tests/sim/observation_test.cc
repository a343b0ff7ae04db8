#include "cemrrl/sim/observation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace cemrrl::sim {
namespace {

constexpr double kPi = std::numbers::pi;

Agent MakeAgent(Vec2 p, Vec2 v, double heading, Vec2 goal) {
  Agent a;
  a.position = p;
  a.velocity = v;
  a.heading = heading;
  a.goal = goal;
  a.start = p;
  return a;
}

// Leader at the origin facing +y toward (0, 4); followers left/right of it; formation
// slots (±1.5, −1.3229) (travel frame == world frame here); one pedestrian at (1, 2).
WorldState MakeTinyState() {
  WorldState s;
  s.formation_world = {Vec2{1.5, -1.3229}, Vec2{-1.5, -1.3229}};
  s.robots[0] = MakeAgent({0, 0}, {0, 0.5}, kPi / 2, {0, 4});
  s.robots[1] = MakeAgent({2, 0}, {0, 0}, kPi / 2, Vec2{0, 4} + s.formation_world[0]);
  s.robots[2] = MakeAgent({-2, 0}, {0, 0}, kPi / 2, Vec2{0, 4} + s.formation_world[1]);
  s.humans.push_back(MakeAgent({1, 2}, {-1, 0}, kPi, {-4, 2}));
  s.human_stopped.assign(1, false);
  return s;
}

WorldState MakeRandomState(uint64_t seed, int humans) {
  Rng rng(seed);
  WorldState s;
  for (int i = 0; i < 2; ++i) s.formation_world[i] = {rng.Uniform(-2, 2), rng.Uniform(-2, 0)};
  for (int i = 0; i < kNumRobots; ++i) {
    s.robots[i] = MakeAgent({rng.Uniform(-4, 4), rng.Uniform(-4, 4)},
                            {rng.Uniform(-1, 1), rng.Uniform(-1, 1)}, rng.Uniform(-kPi, kPi),
                            {rng.Uniform(-4, 4), rng.Uniform(-4, 4)});
  }
  for (int j = 0; j < humans; ++j) {
    s.humans.push_back(MakeAgent({rng.Uniform(-5, 5), rng.Uniform(-5, 5)},
                                 {rng.Uniform(-1, 1), rng.Uniform(-1, 1)}, 0.0,
                                 {rng.Uniform(-5, 5), rng.Uniform(-5, 5)}));
  }
  s.human_stopped.assign(humans, false);
  return s;
}

WorldModel NoiselessModel(int humans) {
  WorldModel m;
  m.num_humans = humans;
  m.obs_noise = 0.0;
  return m;
}

// Every view of every robot, concatenated: MLP (K = 5), attention, joint.
std::vector<float> AllViews(const WorldModel& m, const WorldState& s, Rng* rng) {
  std::array<Perception, kNumRobots> per;
  for (int i = 0; i < kNumRobots; ++i) Perceive(m, s, i, rng, &per[i]);
  const int n = static_cast<int>(s.humans.size());
  const int mlp = MlpObsDim(5), att = kSelfDim + (2 + n) * kRowDim;
  std::vector<float> out(kNumRobots * (mlp + att) + kJointDim, -999.0f);
  std::span<float> rest(out);
  for (int i = 0; i < kNumRobots; ++i) {
    MlpView(s, per[i], i, 5, rest.first(mlp));
    AttentionView(s, per[i], i, rest.subspan(mlp, att));
    rest = rest.subspan(mlp + att);
  }
  JointView(s, per, rest);
  return out;
}

Vec2 Transform(Vec2 p, double th, Vec2 t) { return Rotate(p, th) + t; }

void TransformAgent(double th, Vec2 t, Agent* a) {
  a->position = Transform(a->position, th, t);
  a->goal = Transform(a->goal, th, t);
  a->start = Transform(a->start, th, t);
  a->velocity = Rotate(a->velocity, th);
  a->heading += th;
}

TEST(Observation, SizesAndEveryValueWritten) {
  EXPECT_EQ(kSelfDim, 9);
  EXPECT_EQ(kRowDim, 10);
  EXPECT_EQ(MlpObsDim(5), 9 + 7 * 10);
  EXPECT_EQ(kJointDim, 3 * 19);
  for (int n : {0, 3, 5, 9}) {
    const std::vector<float> v = AllViews(NoiselessModel(n), MakeRandomState(n + 1, n), nullptr);
    EXPECT_EQ(v.size(), static_cast<size_t>(3 * (79 + 9 + (2 + n) * 10) + 57));
    for (float x : v) {
      EXPECT_TRUE(std::isfinite(x));
      EXPECT_NE(x, -999.0f);  // the sentinel was overwritten everywhere
    }
  }
}

TEST(Observation, InvariantUnderRotationAndTranslationOfTheWorld) {
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const WorldModel m = NoiselessModel(7);
    WorldState s = MakeRandomState(seed, 7);
    const std::vector<float> before = AllViews(m, s, nullptr);
    Rng rng(seed * 77);
    const double th = rng.Uniform(-kPi, kPi);
    const Vec2 t{rng.Uniform(-10, 10), rng.Uniform(-10, 10)};
    for (Agent& a : s.robots) TransformAgent(th, t, &a);
    for (Agent& a : s.humans) TransformAgent(th, t, &a);
    for (Vec2& f : s.formation_world) f = Rotate(f, th);
    const std::vector<float> after = AllViews(m, s, nullptr);
    ASSERT_EQ(before.size(), after.size());
    for (size_t k = 0; k < before.size(); ++k) {
      ASSERT_NEAR(before[k], after[k], 2e-5) << "seed " << seed << " index " << k;
    }
  }
}

TEST(Observation, HandCheckedLeaderView) {
  const WorldModel m = NoiselessModel(1);
  const WorldState s = MakeTinyState();
  Perception p;
  Perceive(m, s, 0, nullptr, &p);
  std::vector<float> v(MlpObsDim(5));
  MlpView(s, p, 0, 5, v);
  // Frame: ρ = π/2, so world (x, y) maps to (y, −x).
  const std::vector<float> self = {4, 0.5f, 0, 1, 0, 0.3f, 1, 0, 0};
  const std::vector<float> f1 = {0, -2, -0.5f, 0, 0.3f, 0.6f, 2, 0, 0, 1};
  const std::vector<float> f2 = {0, 2, -0.5f, 0, 0.3f, 0.6f, 2, 0, 0, 1};
  const std::vector<float> ped = {2, -1, -0.5f, 1, 0.3f, 0.6f, std::sqrt(5.0f), 1, 0, 0};
  std::vector<float> want = self;
  for (const auto* row : {&f1, &f2, &ped}) want.insert(want.end(), row->begin(), row->end());
  want.resize(MlpObsDim(5), 0.0f);  // 4 zero pedestrian rows
  ASSERT_EQ(v.size(), want.size());
  for (size_t k = 0; k < v.size(); ++k) EXPECT_NEAR(v[k], want[k], 1e-6) << k;
}

TEST(Observation, HandCheckedFollowerSelfAndLeaderRow) {
  const WorldModel m = NoiselessModel(1);
  const WorldState s = MakeTinyState();
  Perception p;
  Perceive(m, s, 1, nullptr, &p);
  std::vector<float> self(kSelfDim);
  SelfFeatures(s, p, 1, self);
  // Follower 1 at (2, 0), goal (1.5, 2.6771): ρ = atan2(2.6771, −0.5).
  const double rho = std::atan2(2.6771, -0.5);
  const Vec2 err = Rotate(Vec2{-0.5, -1.3229}, -rho);  // p⁰ + f¹ − p¹
  EXPECT_NEAR(self[0], std::hypot(0.5, 2.6771), 1e-6);
  EXPECT_NEAR(self[1], 0.0, 1e-6);
  EXPECT_NEAR(self[3], std::cos(kPi / 2 - rho), 1e-6);
  EXPECT_NEAR(self[4], std::sin(kPi / 2 - rho), 1e-6);
  EXPECT_NEAR(self[7], err.x, 1e-6);
  EXPECT_NEAR(self[8], err.y, 1e-6);
  std::vector<float> rows((2 + 1) * kRowDim);
  AllRows(s, p, 1, rows);
  const Vec2 rel = Rotate(Vec2{-2, 0}, -rho), rel_v = Rotate(Vec2{0, 0.5}, -rho);
  EXPECT_NEAR(rows[0], rel.x, 1e-6);
  EXPECT_NEAR(rows[1], rel.y, 1e-6);
  EXPECT_NEAR(rows[2], rel_v.x, 1e-6);
  EXPECT_NEAR(rows[3], rel_v.y, 1e-6);
  EXPECT_NEAR(rows[6], 2.0, 1e-6);
}

TEST(Observation, OneHotTypesPerObserver) {
  const WorldModel m = NoiselessModel(2);
  const WorldState s = MakeRandomState(3, 2);
  // Expected (pedestrian, leader, follower) one-hot of rows 0, 1 (robots) and 2, 3 (peds).
  const int robot_types[3][2] = {{2, 2}, {1, 2}, {1, 2}};
  for (int i = 0; i < kNumRobots; ++i) {
    Perception p;
    Perceive(m, s, i, nullptr, &p);
    std::vector<float> rows(4 * kRowDim);
    AllRows(s, p, i, rows);
    for (int r = 0; r < 4; ++r) {
      const int type = r < 2 ? robot_types[i][r] : 0;
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(rows[r * kRowDim + 7 + c], c == type ? 1.0f : 0.0f) << i << " " << r;
      }
    }
  }
}

TEST(Observation, KNearestSortedAndZeroPadded) {
  const WorldModel m = NoiselessModel(7);
  WorldState s = MakeTinyState();
  s.humans.clear();
  // Distances from the leader (origin), deliberately out of order.
  const double dist[7] = {4.0, 1.0, 6.0, 2.5, 3.0, 0.9, 5.0};
  for (double d : dist) s.humans.push_back(MakeAgent({d * 0.6, d * 0.8}, {}, 0, {}));
  Perception p;
  Perceive(m, s, 0, nullptr, &p);
  std::vector<float> v(MlpObsDim(5));
  MlpView(s, p, 0, 5, v);
  const double want[5] = {0.9, 1.0, 2.5, 3.0, 4.0};
  for (int r = 0; r < 5; ++r) {
    const float* row = v.data() + kSelfDim + (2 + r) * kRowDim;
    EXPECT_NEAR(row[6], want[r], 1e-5) << r;
    EXPECT_EQ(row[7], 1.0f);
  }
  // Fewer pedestrians than K: the first 3 rows are real, the rest exactly zero.
  s.humans.resize(3);
  Perceive(m, s, 0, nullptr, &p);
  MlpView(s, p, 0, 5, v);
  const double want3[3] = {1.0, 4.0, 6.0};
  for (int r = 0; r < 3; ++r) EXPECT_NEAR(v[kSelfDim + (2 + r) * kRowDim + 6], want3[r], 1e-5);
  for (size_t k = kSelfDim + 5 * kRowDim; k < v.size(); ++k) EXPECT_EQ(v[k], 0.0f) << k;
}

TEST(Observation, AttentionAndJointViewsAreBuiltFromSelfAndRows) {
  const WorldModel m = NoiselessModel(4);
  const WorldState s = MakeRandomState(11, 4);
  std::array<Perception, kNumRobots> per;
  for (int i = 0; i < kNumRobots; ++i) Perceive(m, s, i, nullptr, &per[i]);
  std::vector<float> joint(kJointDim);
  JointView(s, per, joint);
  for (int i = 0; i < kNumRobots; ++i) {
    std::vector<float> self(kSelfDim), rows(6 * kRowDim), att(kSelfDim + 6 * kRowDim);
    SelfFeatures(s, per[i], i, self);
    AllRows(s, per[i], i, rows);
    AttentionView(s, per[i], i, att);
    for (int k = 0; k < kSelfDim; ++k) {
      EXPECT_EQ(att[k], self[k]);
      EXPECT_EQ(joint[i * kJointPerRobot + k], self[k]);
    }
    for (int k = 0; k < 6 * kRowDim; ++k) EXPECT_EQ(att[kSelfDim + k], rows[k]);
    for (int c = 0; c < kRowDim; ++c) {
      double mean = 0;
      for (int r = 0; r < 6; ++r) mean += rows[r * kRowDim + c] / 6.0;
      EXPECT_NEAR(joint[i * kJointPerRobot + kSelfDim + c], mean, 1e-5);
    }
  }
}

TEST(Observation, NoiseChangesValuesReproduciblyAndHasTheRightScale) {
  WorldModel m = NoiselessModel(5);
  m.obs_noise = 0.05;
  const WorldState s = MakeRandomState(5, 5);
  const std::vector<float> clean = AllViews(m, s, nullptr);
  Rng a(42), b(42), c(43);
  const std::vector<float> na = AllViews(m, s, &a), nb = AllViews(m, s, &b),
                           nc = AllViews(m, s, &c);
  EXPECT_EQ(na, nb);
  EXPECT_NE(na, clean);
  EXPECT_NE(na, nc);
  // Position errors have σ ≈ 0.05; radii and v_pref stay exact.
  Rng rng(7);
  double sum_sq = 0;
  int count = 0;
  for (int t = 0; t < 400; ++t) {
    Perception p;
    Perceive(m, s, t % 3, &rng, &p);
    for (int j = 0; j < 5; ++j) {
      const Vec2 e = p.humans[j].position - s.humans[j].position;
      sum_sq += AbsSq(e);
      count += 2;
      EXPECT_EQ(p.humans[j].radius, s.humans[j].radius);
    }
    EXPECT_EQ(p.robots[1].v_pref, s.robots[1].v_pref);
    EXPECT_EQ(p.robots[1].heading, s.robots[1].heading);
  }
  EXPECT_NEAR(std::sqrt(sum_sq / count), 0.05, 0.004);
  // obs_noise = 0 with an RNG is the noiseless view.
  m.obs_noise = 0.0;
  Rng d(42);
  EXPECT_EQ(AllViews(m, s, &d), clean);
}

}  // namespace
}  // namespace cemrrl::sim
