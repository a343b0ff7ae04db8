#include "cemrrl/sim/orca.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <numbers>
#include <vector>

#include "cemrrl/base/rng.h"

// Counts heap allocations so the steady-state no-allocation contract can be tested.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace
// GCC cannot see that this operator new and the deletes below pair up through malloc/free.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace cemrrl::sim {
namespace {

constexpr double kDt = 0.25;
constexpr double kOverlapTol = 1e-3;  // m: tolerated overlap of two agents' discs

// docs/behaviour.md §1 preferred velocity: (g − p) if ‖g − p‖ ≤ 1 else the unit vector toward g.
Vec2 PrefVelocity(Vec2 p, Vec2 g) {
  const Vec2 d = g - p;
  return AbsSq(d) <= 1.0 ? d : Normalized(d);
}

struct RunResult {
  bool all_reached = false;
  int steps = 0;
  double min_gap = 1e9;  // min over steps and pairs of (swept centre distance − r_a − r_b)
};

// Integrates p += dt·v with ORCA velocities until every agent is within 0.05 m of its goal.
RunResult Simulate(std::vector<OrcaAgent> agents, const std::vector<Vec2>& goals,
                   int max_steps, OrcaParams params = {}) {
  OrcaSolver solver(params);
  std::vector<Vec2> v(agents.size());
  RunResult res;
  for (res.steps = 0; res.steps < max_steps; ++res.steps) {
    bool reached = true;
    for (size_t i = 0; i < agents.size(); ++i) {
      reached = reached && Norm(goals[i] - agents[i].position) < 0.05;
      agents[i].pref_velocity = PrefVelocity(agents[i].position, goals[i]);
    }
    if (reached) {
      res.all_reached = true;
      break;
    }
    solver.ComputeVelocities(agents, v);
    for (size_t i = 0; i < agents.size(); ++i) {
      EXPECT_LE(Norm(v[i]), agents[i].max_speed + 1e-9);
      for (size_t j = i + 1; j < agents.size(); ++j) {
        const double d = MinDistanceOverStep(agents[j].position - agents[i].position,
                                             (v[j] - v[i]) * params.time_step);
        res.min_gap = std::min(res.min_gap, d - agents[i].radius - agents[j].radius);
      }
    }
    for (size_t i = 0; i < agents.size(); ++i) {
      agents[i].velocity = v[i];
      agents[i].position += v[i] * params.time_step;
    }
  }
  return res;
}

OrcaAgent MakeAgent(Vec2 p) {
  OrcaAgent a;
  a.position = p;
  return a;
}

TEST(Orca, HeadOnSwapWithoutOverlap) {
  for (const double offset : {0.0, 0.01}) {
    const std::vector<OrcaAgent> agents{MakeAgent({-5.0, 0.0}), MakeAgent({5.0, offset})};
    const std::vector<Vec2> goals{{5.0, 0.0}, {-5.0, offset}};
    const RunResult r = Simulate(agents, goals, 200);
    EXPECT_TRUE(r.all_reached) << "offset " << offset;
    EXPECT_GE(r.min_gap, -kOverlapTol) << "offset " << offset;
    EXPECT_LT(r.steps, 80);  // 10 m at 1 m/s is 40 steps; allow the detour
  }
}

// n agents on a circle of radius R swap to the antipodal points. Start positions are
// jittered by ±jitter per coordinate (as the pedestrian starts of docs/behaviour.md §1
// are): a perfectly symmetric ring is a known ORCA dead-lock (the ring jams when it has
// shrunk to contact), which RVO2's own circle demo also breaks with a perturbation.
struct CircleCase {
  int n;
  double circle_radius;
  double jitter;
  double agent_radius;
  double max_speed;
  OrcaParams params;
};

RunResult CircleSwap(const CircleCase& c, int max_steps) {
  Rng rng(static_cast<uint64_t>(c.n));
  std::vector<OrcaAgent> agents;
  std::vector<Vec2> goals;
  for (int i = 0; i < c.n; ++i) {
    const Vec2 p = Rotate({c.circle_radius, 0.0}, 2.0 * std::numbers::pi * i / c.n);
    OrcaAgent a = MakeAgent(p + Vec2{rng.Uniform(-c.jitter, c.jitter),
                                     rng.Uniform(-c.jitter, c.jitter)});
    a.radius = c.agent_radius;
    a.max_speed = c.max_speed;
    agents.push_back(a);
    goals.push_back(-p);
  }
  const RunResult r = Simulate(agents, goals, max_steps, c.params);
  std::printf("circle of %d: %d steps, min gap %.4f m\n", c.n, r.steps, r.min_gap);
  return r;
}

// RVO2's circle demo scale: radius 1.5, max speed 2 (preferred 1), τ = 10 s,
// neighbour distance 15 m, 10 neighbours, Δt = 0.25 s.
OrcaParams Rvo2DemoParams() {
  OrcaParams p;
  p.neighbor_dist = 15.0;
  p.time_horizon = 10.0;
  return p;
}

// Overlap tolerances below are in units of r_a + r_b. ORCA is collision-free only while
// every linear program is feasible; where a crowd makes one infeasible, LP3's least
// maximum violation lets discs overlap a little, the more the coarser Δt is relative to
// the radius (at Δt = 0.05 s the 60-agent circle stays within 1%).
// Pedestrians do not see the robots: an agent that knows a neighbour will not take its half
// of avoiding it takes all of it, twice ORCA's reciprocal change of velocity, and then a
// neighbour that holds its course (as such a pedestrian does) is cleared where, 1.4 m between them,
// taking half of it each step ends in contact.
TEST(Orca, ANeighbourThatDoesNotReciprocateIsAvoidedAlone) {
  OrcaAgent robot = MakeAgent({-1.0, 0.1});
  robot.velocity = robot.pref_velocity = {1.0, 0.0};
  OrcaAgent pedestrian = MakeAgent({1.0, 0.0});
  pedestrian.velocity = pedestrian.pref_velocity = {-1.0, 0.0};
  const auto robot_velocity = [&](bool reciprocates) {
    OrcaSolver solver;
    std::vector<OrcaAgent> agents{robot, pedestrian};
    agents[1].reciprocates = reciprocates;
    std::vector<Vec2> v(2);
    solver.ComputeVelocities(agents, v);
    return v[0];
  };
  const Vec2 half = robot_velocity(true) - robot.velocity;
  const Vec2 full = robot_velocity(false) - robot.velocity;
  ASSERT_GT(Norm(half), 1e-3);  // the pair is on a collision course within the horizon
  EXPECT_NEAR(full.x, 2.0 * half.x, 1e-12);
  EXPECT_NEAR(full.y, 2.0 * half.y, 1e-12);
  // Closed loop against a pedestrian that never turns: only the full share keeps clear.
  const auto min_gap = [&](bool reciprocates) {
    OrcaSolver solver;
    std::vector<OrcaAgent> agents{robot, pedestrian};
    agents[1].reciprocates = reciprocates;
    std::vector<Vec2> v(2);
    double gap = 1e9;
    for (int t = 0; t < 40; ++t) {
      solver.ComputeVelocities(agents, v);
      v[1] = pedestrian.velocity;
      gap = std::min(gap, MinDistanceOverStep(agents[1].position - agents[0].position,
                                              (v[1] - v[0]) * kDt) -
                              agents[0].radius - agents[1].radius);
      for (int i = 0; i < 2; ++i) {
        agents[i].velocity = v[i];
        agents[i].position += v[i] * kDt;
      }
    }
    return gap;
  };
  EXPECT_GE(min_gap(false), -kOverlapTol);
  EXPECT_LT(min_gap(true), -10.0 * kOverlapTol);  // half the change is too little this close
}

TEST(Orca, CircleSwap20) {
  const RunResult r = CircleSwap({20, 20.0, 1.0, 1.5, 2.0, Rvo2DemoParams()}, 800);
  EXPECT_TRUE(r.all_reached) << r.steps << " steps";
  EXPECT_GE(r.min_gap, -0.02 * 3.0);
}

TEST(Orca, CircleSwap60) {
  // 60 agents meet at the centre at once: many programs are infeasible there.
  const RunResult r = CircleSwap({60, 50.0, 1.0, 1.5, 2.0, Rvo2DemoParams()}, 2000);
  EXPECT_TRUE(r.all_reached) << r.steps << " steps";
  EXPECT_GE(r.min_gap, -0.13 * 3.0);
}

TEST(Orca, PedestrianCircleAtSpecScale) {
  // The pedestrians of docs/behaviour.md §1: radius 0.3, speed 1, circle of 5 m, jitter ±0.5,
  // default params.
  for (const int n : {5, 7, 9}) {
    const RunResult r = CircleSwap({n, 5.0, 0.5, 0.3, 1.0, OrcaParams{}}, 200);
    EXPECT_TRUE(r.all_reached) << n << " agents, " << r.steps << " steps";
    EXPECT_GE(r.min_gap, -0.05 * 0.6) << n << " agents";
  }
}

// A half-plane {v : n·v ≥ c} for unit normal n, in OrcaLine form (allowed side on the left).
OrcaLine HalfPlane(Vec2 n, double c) { return {n * c, Vec2{n.y, -n.x}}; }

double MaxViolation(std::span<const OrcaLine> lines, Vec2 v) {
  double m = -1e9;
  for (const OrcaLine& l : lines) m = std::max(m, Det(l.direction, l.point - v));
  return m;
}

TEST(LinearProgram, InfeasibleTriangleFallsBackToMinMaxViolation) {
  // n_k·v ≥ 0.8 for three normals 120° apart: Σ n_k = 0, so no v satisfies all three.
  std::vector<OrcaLine> lines;
  for (int k = 0; k < 3; ++k) {
    lines.push_back(HalfPlane(Rotate({1.0, 0.0}, 2.0 * std::numbers::pi * k / 3 + 0.3), 0.8));
  }
  Vec2 v;
  const int failed = LinearProgram2(lines, 1.0, {0.4, 0.2}, false, &v);
  ASSERT_LT(failed, 3);
  std::vector<OrcaLine> scratch;
  LinearProgram3(lines, failed, 1.0, &v, &scratch);
  EXPECT_LE(Norm(v), 1.0 + 1e-9);
  const double best = MaxViolation(lines, v);
  EXPECT_NEAR(best, 0.8, 1e-9);  // the optimum is v = 0 by symmetry
  Rng rng(3);
  for (int s = 0; s < 500; ++s) {
    const Vec2 alt = ClipNorm({rng.Uniform(-1, 1), rng.Uniform(-1, 1)}, 1.0);
    EXPECT_LE(best, MaxViolation(lines, alt) + 1e-9);
  }
}

TEST(LinearProgram, Lp3BeatsSampledVelocitiesOnRandomInfeasibleSets) {
  int infeasible = 0;
  for (uint64_t seed = 0; seed < 300; ++seed) {
    Rng rng(seed);
    std::vector<OrcaLine> lines;
    const int m = 2 + static_cast<int>(rng.UniformInt(10));
    for (int k = 0; k < m; ++k) {
      const Vec2 n = Rotate({1.0, 0.0}, rng.Uniform(0.0, 2.0 * std::numbers::pi));
      lines.push_back(HalfPlane(n, rng.Uniform(-0.5, 1.2)));
    }
    Vec2 v;
    const int failed =
        LinearProgram2(lines, 1.0, {rng.Uniform(-1, 1), rng.Uniform(-1, 1)}, false, &v);
    if (failed == m) continue;
    ++infeasible;
    std::vector<OrcaLine> scratch;
    LinearProgram3(lines, failed, 1.0, &v, &scratch);
    EXPECT_LE(Norm(v), 1.0 + 1e-9);
    const double best = MaxViolation(lines, v);
    for (int t = 0; t < 1000; ++t) {
      const Vec2 alt = ClipNorm({rng.Uniform(-1, 1), rng.Uniform(-1, 1)}, 1.0);
      ASSERT_LE(best, MaxViolation(lines, alt) + 1e-9) << "seed " << seed;
    }
  }
  EXPECT_GT(infeasible, 100);  // the generator really exercises LP3
}

TEST(LinearProgram, ConstraintBeyondSpeedDiscIsInfeasible) {
  const std::vector<OrcaLine> lines{HalfPlane(Normalized({1.0, 1.0}), 2.0)};
  Vec2 v;
  ASSERT_EQ(LinearProgram2(lines, 1.0, {0.0, 0.0}, false, &v), 0);
  std::vector<OrcaLine> scratch;
  LinearProgram3(lines, 0, 1.0, &v, &scratch);
  EXPECT_NEAR(v.x, std::sqrt(0.5), 1e-9);  // as far along the normal as the disc allows
  EXPECT_NEAR(v.y, std::sqrt(0.5), 1e-9);
}

TEST(LinearProgram, FeasibleRandomSetsAreSatisfiedAndOptimal) {
  for (uint64_t seed = 0; seed < 300; ++seed) {
    Rng rng(seed);
    // Every half-plane contains the point q, so the set is feasible.
    const Vec2 q = ClipNorm({rng.Uniform(-1, 1), rng.Uniform(-1, 1)}, 0.9);
    std::vector<OrcaLine> lines;
    const int m = 1 + static_cast<int>(rng.UniformInt(12));
    for (int k = 0; k < m; ++k) {
      const Vec2 n = Rotate({1.0, 0.0}, rng.Uniform(0.0, 2.0 * std::numbers::pi));
      lines.push_back(HalfPlane(n, Dot(n, q) - rng.Uniform(0.0, 0.5)));
    }
    const Vec2 opt{rng.Uniform(-1.5, 1.5), rng.Uniform(-1.5, 1.5)};
    Vec2 v;
    ASSERT_EQ(LinearProgram2(lines, 1.0, opt, false, &v), m) << "seed " << seed;
    EXPECT_LE(MaxViolation(lines, v), 1e-9) << "seed " << seed;
    EXPECT_LE(Norm(v), 1.0 + 1e-9);
    // q is feasible, so the optimum is at least as close to opt as q.
    EXPECT_LE(Norm(v - opt), Norm(q - opt) + 1e-9) << "seed " << seed;
    // Direction optimisation: no feasible point goes farther along the direction.
    Vec2 w;
    const Vec2 dir = Normalized(opt);
    ASSERT_EQ(LinearProgram2(lines, 1.0, dir, true, &w), m) << "seed " << seed;
    EXPECT_LE(MaxViolation(lines, w), 1e-9);
    EXPECT_GE(Dot(w, dir), Dot(q, dir) - 1e-9);
  }
}

TEST(Orca, CrowdUsesLp3FallbackAndStaysBounded) {
  // Nine agents packed (overlapping) on a 0.4 m grid, all heading for the centre.
  std::vector<OrcaAgent> agents;
  for (int i = 0; i < 9; ++i) {
    OrcaAgent a = MakeAgent({0.4 * (i % 3 - 1), 0.4 * (i / 3 - 1)});
    a.pref_velocity = ClipNorm(-a.position * 3.0, 1.0);
    a.velocity = a.pref_velocity;
    agents.push_back(a);
  }
  OrcaSolver solver;
  std::vector<Vec2> v(agents.size());
  solver.ComputeVelocities(agents, v);
  EXPECT_GT(solver.lp3_fallbacks(), 0);
  for (const Vec2& vi : v) {
    EXPECT_TRUE(IsFinite(vi));
    EXPECT_LE(Norm(vi), 1.0 + 1e-9);
  }
}

TEST(Orca, HiddenAgentDoesNotAffectOthers) {
  std::vector<OrcaAgent> agents{MakeAgent({0.0, 0.0}), MakeAgent({4.0, 0.2}),
                                MakeAgent({1.5, 0.0})};
  agents[0].pref_velocity = {1.0, 0.0};
  agents[1].pref_velocity = {-1.0, 0.0};
  agents[2].pref_velocity = {0.0, 0.0};
  OrcaSolver solver;
  std::vector<Vec2> all(3), masked(3), pair(2);
  solver.ComputeVelocities(agents, all);
  const bool visible[3] = {true, true, false};
  solver.ComputeVelocities(agents, masked, visible);
  solver.ComputeVelocities(std::span(agents).first(2), pair);
  // With agent 2 hidden, 0 and 1 act as if it were absent...
  EXPECT_EQ(masked[0], pair[0]);
  EXPECT_EQ(masked[1], pair[1]);
  // ...which differs from when it is seen (so the mask matters here)...
  EXPECT_GT(Norm(all[0] - masked[0]), 1e-3);
  // ...while agent 2 itself still sees everyone.
  EXPECT_EQ(masked[2], all[2]);
}

TEST(Orca, NeighbourQueryKeepsNearestWithinRange) {
  OrcaParams params;
  params.max_neighbors = 1;
  params.neighbor_dist = 3.0;
  std::vector<OrcaAgent> agents{MakeAgent({0.0, 0.0}), MakeAgent({1.0, 0.1}),
                                MakeAgent({1.2, -0.3}), MakeAgent({2.5, 0.0})};
  for (OrcaAgent& a : agents) a.pref_velocity = {1.0, 0.0};
  OrcaSolver solver(params);
  std::vector<Vec2> v(agents.size());
  solver.ComputeVelocities(agents, v);
  const int nearest[1] = {1};
  EXPECT_EQ(v[0], solver.ComputeVelocity(agents, 0, nearest));
  const int second[1] = {2};
  EXPECT_NE(v[0], solver.ComputeVelocity(agents, 0, second));
  // Out of range: an agent 3 m or farther away is ignored entirely.
  std::vector<OrcaAgent> far{MakeAgent({0.0, 0.0}), MakeAgent({3.05, 0.0})};
  far[0].pref_velocity = {1.0, 0.0};
  far[1].pref_velocity = {-1.0, 0.0};
  std::vector<Vec2> fv(2);
  solver.ComputeVelocities(far, fv);
  EXPECT_EQ(fv[0], far[0].pref_velocity);
}

TEST(Orca, NoAllocationInSteadyState) {
  std::vector<OrcaAgent> agents;
  for (int i = 0; i < 9; ++i) {
    OrcaAgent a = MakeAgent(Rotate({2.0, 0.0}, 0.7 * i));
    a.pref_velocity = Normalized(-a.position);
    agents.push_back(a);
  }
  OrcaSolver solver;
  std::vector<Vec2> v(agents.size());
  solver.ComputeVelocities(agents, v);  // warm-up may grow the scratch buffers
  const long before = g_allocations.load();
  for (int step = 0; step < 50; ++step) {
    solver.ComputeVelocities(agents, v);
    for (size_t i = 0; i < agents.size(); ++i) {
      agents[i].velocity = v[i];
      agents[i].position += v[i] * kDt;
    }
  }
  EXPECT_EQ(g_allocations.load(), before);
}

}  // namespace
}  // namespace cemrrl::sim
