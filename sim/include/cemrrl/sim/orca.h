// Optimal Reciprocal Collision Avoidance (van den Berg et al., the RVO2 algorithm), our
// own implementation: agents only (no static obstacles). Pedestrians are driven by it; the
// scripted formation baseline uses it for the robots too.
#pragma once

#include <span>
#include <utility>
#include <vector>

#include "cemrrl/sim/geometry.h"

namespace cemrrl::sim {

// The values of docs/behaviour.md §1.
struct OrcaParams {
  double neighbor_dist = 10.0;  // m: agents farther than this are ignored
  int max_neighbors = 10;       // nearest this many agents are considered
  double time_horizon = 5.0;    // s
  double radius_padding = 0.01; // m: ORCA uses radius + padding
  double time_step = 0.25;      // s: the simulation step (collision resolution inside it)
};

struct OrcaAgent {
  Vec2 position;
  Vec2 velocity;
  Vec2 pref_velocity;
  double radius = 0.3;
  double max_speed = 1.0;
  // False for a neighbour that will not take its half of avoiding anyone (a pedestrian
  // that does not see the robots): agents that avoid it then take all of it.
  bool reciprocates = true;
};

// A half-plane constraint: velocities left of `direction` through `point` are allowed.
struct OrcaLine {
  Vec2 point;
  Vec2 direction;  // unit
};

// Computes ORCA velocities for a set of agents that all see each other. Keeps its scratch
// buffers between calls, so a solver per environment allocates nothing in steady state.
// Not thread-safe; one per thread / env.
class OrcaSolver {
 public:
  explicit OrcaSolver(OrcaParams params = {});

  // out[i] = new velocity of agent i (‖out[i]‖ ≤ max_speed); out.size() == agents.size().
  // Each agent considers its max_neighbors nearest others within neighbor_dist, with
  // radii inflated by radius_padding. `visible[j] == false` hides agent j from every
  // other agent (it still gets its own velocity); empty = all visible. (A contiguous
  // bool buffer, e.g. std::array<bool, N>; std::vector<bool> does not convert.)
  void ComputeVelocities(std::span<const OrcaAgent> agents, std::span<Vec2> out,
                         std::span<const bool> visible = {});

  // The new velocity of one agent given its neighbours (indices into `agents`, in the
  // order their half-planes are added: nearest first as ComputeVelocities does).
  Vec2 ComputeVelocity(std::span<const OrcaAgent> agents, int self,
                       std::span<const int> neighbors);

  // How many times linear program 3 (the infeasible fallback) ran, since construction.
  long lp3_fallbacks() const { return lp3_fallbacks_; }
  const OrcaParams& params() const { return params_; }

 private:
  // Fills neighbors_ with the visible agents within neighbor_dist of `self`, nearest first,
  // at most max_neighbors of them.
  void FindNeighbors(std::span<const OrcaAgent> agents, int self, std::span<const bool> visible);

  OrcaParams params_;
  std::vector<OrcaLine> lines_;
  std::vector<OrcaLine> projected_;
  std::vector<int> neighbors_;
  std::vector<std::pair<double, int>> dist_;
  long lp3_fallbacks_ = 0;
};

// The three linear programs of RVO2, exposed for tests.
// LP2: velocity satisfying all `lines`, within speed `radius`, closest to `opt` (or
// farthest in direction `opt` when `direction_opt`). Returns lines.size() on success, else
// the index of the first line that failed; *result holds the best velocity found so far.
int LinearProgram2(std::span<const OrcaLine> lines, double radius, Vec2 opt,
                   bool direction_opt, Vec2* result);
// LP3: when LP2 fails at `begin_line`, minimise the maximum violation of lines[begin_line:].
void LinearProgram3(std::span<const OrcaLine> lines, int begin_line, double radius,
                    Vec2* result, std::vector<OrcaLine>* scratch);

}  // namespace cemrrl::sim
