// ORCA for agents only (van den Berg, Guy, Lin, Manocha, "Reciprocal n-body collision
// avoidance", 2011), structured as: neighbour query → one ORCA half-plane per neighbour →
// incremental 2-D linear program (LP1/LP2) → LP3 (minimise the maximum violation) when the
// half-planes have no common point inside the speed disc.
#include "cemrrl/sim/orca.h"

#include <algorithm>
#include <limits>

#include "cemrrl/base/check.h"

namespace cemrrl::sim {
namespace {

// Lines whose directions have |det| below this are treated as parallel.
constexpr double kParallelEps = 1e-9;

// Signed violation of half-plane `line` by velocity v: > 0 when v lies to its right
// (outside), in metres per second since `direction` is a unit vector.
inline double Violation(const OrcaLine& line, Vec2 v) {
  return Det(line.direction, line.point - v);
}

// ORCA half-plane from the smallest change u = push·unit_w of the relative velocity that
// leaves the velocity obstacle: boundary through v + share·u, normal unit_w, allowed side
// along unit_w. share = 1/2 is the paper's reciprocity (each agent takes half); 1 is for a
// neighbour that will not take its half.
inline OrcaLine ShareOfAvoidance(Vec2 velocity, Vec2 unit_w, double push, double share) {
  const Vec2 u = unit_w * push;
  return {velocity + u * share, Vec2{unit_w.y, -unit_w.x}};
}

// Not colliding: the velocity obstacle is the cone of the two tangents (legs) truncated by
// the cut-off circle of radius r/τ centred at p_rel/τ. Projects v_rel onto its boundary.
OrcaLine NonCollidingLine(Vec2 velocity, Vec2 rel_pos, Vec2 rel_vel, double r,
                          double inv_tau, double share) {
  const double dist_sq = AbsSq(rel_pos);
  const double r_sq = r * r;
  const Vec2 w = rel_vel - rel_pos * inv_tau;  // from cut-off centre to v_rel
  const double w_len_sq = AbsSq(w);
  const double dot1 = Dot(w, rel_pos);
  if (dot1 < 0.0 && dot1 * dot1 > r_sq * w_len_sq) {
    // Closest boundary point lies on the cut-off circle.
    const double w_len = std::sqrt(w_len_sq);
    return ShareOfAvoidance(velocity, w / w_len, r * inv_tau - w_len, share);
  }
  // Closest boundary point lies on a leg; pick the leg on w's side of p_rel.
  const double leg = std::sqrt(dist_sq - r_sq);
  Vec2 direction;
  if (Det(rel_pos, w) > 0.0) {
    direction = Vec2{rel_pos.x * leg - rel_pos.y * r, rel_pos.x * r + rel_pos.y * leg} /
                dist_sq;
  } else {
    direction = -Vec2{rel_pos.x * leg + rel_pos.y * r, -rel_pos.x * r + rel_pos.y * leg} /
                dist_sq;
  }
  const Vec2 u = direction * Dot(rel_vel, direction) - rel_vel;
  return {velocity + u * share, direction};
}

// Already overlapping: resolve within one time step, i.e. use the cut-off circle of
// radius r/Δt centred at p_rel/Δt (RVO2's collision branch).
OrcaLine CollidingLine(Vec2 velocity, Vec2 rel_pos, Vec2 rel_vel, double r,
                       double inv_dt, bool tie_sign, double share) {
  const Vec2 w = rel_vel - rel_pos * inv_dt;
  const double w_len = Norm(w);
  Vec2 unit_w;
  if (w_len > 1e-12) {
    unit_w = w / w_len;
  } else {
    // Degenerate (v_rel == p_rel/Δt): push straight apart; for coincident centres along
    // a fixed axis, opposite for the two agents of the pair so they separate.
    if (AbsSq(rel_pos) > 0.0) {
      unit_w = -Normalized(rel_pos);  // away from the neighbour (symmetric for the pair)
    } else {
      unit_w = tie_sign ? Vec2{1.0, 0.0} : Vec2{-1.0, 0.0};
    }
  }
  return ShareOfAvoidance(velocity, unit_w, r * inv_dt - w_len, share);
}

// LP1: optimise along line `line_no` subject to lines[0, line_no) and the speed disc.
bool LinearProgram1(std::span<const OrcaLine> lines, size_t line_no, double radius,
                    Vec2 opt, bool direction_opt, Vec2* result) {
  const OrcaLine& line = lines[line_no];
  const double dot = Dot(line.point, line.direction);
  const double disc = dot * dot + radius * radius - AbsSq(line.point);
  if (disc < 0.0) return false;  // the line misses the speed disc
  const double sqrt_disc = std::sqrt(disc);
  double t_left = -dot - sqrt_disc;
  double t_right = -dot + sqrt_disc;
  // Clip the interval [t_left, t_right] by every earlier half-plane.
  for (size_t i = 0; i < line_no; ++i) {
    const double denom = Det(line.direction, lines[i].direction);
    const double numer = Det(lines[i].direction, line.point - lines[i].point);
    if (std::abs(denom) <= kParallelEps) {
      if (numer < 0.0) return false;  // parallel and entirely outside line i
      continue;
    }
    const double t = numer / denom;
    if (denom >= 0.0) {
      t_right = std::min(t_right, t);
    } else {
      t_left = std::max(t_left, t);
    }
    if (t_left > t_right) return false;
  }
  double t;
  if (direction_opt) {
    t = Dot(opt, line.direction) > 0.0 ? t_right : t_left;
  } else {
    t = std::clamp(Dot(line.direction, opt - line.point), t_left, t_right);
  }
  *result = line.point + line.direction * t;
  return true;
}

// Projects line j onto line i for LP3: the bisector of the two (or the mid-line when
// they are antiparallel). Returns false when j is parallel to i and points the same way
// (then it never binds tighter than i).
bool ProjectLine(const OrcaLine& li, const OrcaLine& lj, OrcaLine* out) {
  const double determinant = Det(li.direction, lj.direction);
  if (std::abs(determinant) <= kParallelEps) {
    if (Dot(li.direction, lj.direction) > 0.0) return false;
    out->point = (li.point + lj.point) * 0.5;
  } else {
    out->point = li.point +
                 li.direction * (Det(lj.direction, li.point - lj.point) / determinant);
  }
  out->direction = Normalized(lj.direction - li.direction);
  return true;
}

}  // namespace

int LinearProgram2(std::span<const OrcaLine> lines, double radius, Vec2 opt,
                   bool direction_opt, Vec2* result) {
  // Start from the unconstrained optimum inside the disc.
  if (direction_opt) {
    *result = opt * radius;  // opt is a unit direction here
  } else {
    *result = ClipNorm(opt, radius);
  }
  // Seidel's incremental algorithm: only a violated line changes the optimum, and then
  // the new optimum lies on that line (LP1).
  for (size_t i = 0; i < lines.size(); ++i) {
    if (Violation(lines[i], *result) <= 0.0) continue;
    const Vec2 previous = *result;
    if (!LinearProgram1(lines, i, radius, opt, direction_opt, result)) {
      *result = previous;
      return static_cast<int>(i);
    }
  }
  return static_cast<int>(lines.size());
}

void LinearProgram3(std::span<const OrcaLine> lines, int begin_line, double radius,
                    Vec2* result, std::vector<OrcaLine>* scratch) {
  CEMRRL_CHECK(begin_line >= 0 && static_cast<size_t>(begin_line) <= lines.size());
  double distance = 0.0;  // the maximum violation achieved so far
  for (size_t i = static_cast<size_t>(begin_line); i < lines.size(); ++i) {
    if (Violation(lines[i], *result) <= distance) continue;
    // Minimise the violation of line i subject to not violating lines[0, i) more than
    // i itself: a 1-D LP on the bisectors, optimising perpendicular to line i.
    scratch->clear();
    for (size_t j = 0; j < i; ++j) {
      OrcaLine projected;
      if (ProjectLine(lines[i], lines[j], &projected)) scratch->push_back(projected);
    }
    const Vec2 previous = *result;
    const Vec2 inward{-lines[i].direction.y, lines[i].direction.x};
    if (LinearProgram2(*scratch, radius, inward, true, result) <
        static_cast<int>(scratch->size())) {
      // Only floating-point round-off can get here; keep the previous answer.
      *result = previous;
    }
    distance = Violation(lines[i], *result);
  }
}

OrcaSolver::OrcaSolver(OrcaParams params) : params_(params) {
  CEMRRL_CHECK(params_.time_horizon > 0.0 && params_.time_step > 0.0);
  CEMRRL_CHECK(params_.max_neighbors >= 0);
  const size_t k = static_cast<size_t>(params_.max_neighbors);
  lines_.reserve(k);
  projected_.reserve(k);
  neighbors_.reserve(k);
  dist_.reserve(k + 1);
}

void OrcaSolver::FindNeighbors(std::span<const OrcaAgent> agents, int self,
                               std::span<const bool> visible) {
  // Keeps dist_ sorted by squared distance, at most max_neighbors long. A linear scan with
  // insertion sort instead of RVO2's k-d tree: n ≤ ~20 here, and it is allocation-free.
  const size_t k = static_cast<size_t>(params_.max_neighbors);
  const double range_sq = params_.neighbor_dist * params_.neighbor_dist;
  const Vec2 p = agents[static_cast<size_t>(self)].position;
  dist_.clear();
  for (size_t j = 0; j < agents.size(); ++j) {
    if (static_cast<int>(j) == self || (!visible.empty() && !visible[j])) continue;
    const double d_sq = AbsSq(agents[j].position - p);
    if (d_sq >= range_sq) continue;
    if (dist_.size() == k && (k == 0 || d_sq >= dist_.back().first)) continue;
    if (dist_.size() == k) dist_.pop_back();
    dist_.emplace_back(d_sq, static_cast<int>(j));
    for (size_t m = dist_.size() - 1; m > 0 && dist_[m - 1].first > d_sq; --m) {
      std::swap(dist_[m - 1], dist_[m]);
    }
  }
  neighbors_.clear();
  for (const auto& [d_sq, j] : dist_) neighbors_.push_back(j);
}

void OrcaSolver::ComputeVelocities(std::span<const OrcaAgent> agents, std::span<Vec2> out,
                                   std::span<const bool> visible) {
  CEMRRL_CHECK(out.size() == agents.size());
  CEMRRL_CHECK(visible.empty() || visible.size() == agents.size());
  for (size_t i = 0; i < agents.size(); ++i) {
    FindNeighbors(agents, static_cast<int>(i), visible);
    out[i] = ComputeVelocity(agents, static_cast<int>(i), neighbors_);
  }
}

Vec2 OrcaSolver::ComputeVelocity(std::span<const OrcaAgent> agents, int self,
                                 std::span<const int> neighbors) {
  const OrcaAgent& a = agents[static_cast<size_t>(self)];
  const double inv_tau = 1.0 / params_.time_horizon;
  const double inv_dt = 1.0 / params_.time_step;
  // One ORCA half-plane per neighbour.
  lines_.clear();
  for (const int j : neighbors) {
    const OrcaAgent& b = agents[static_cast<size_t>(j)];
    const Vec2 rel_pos = b.position - a.position;
    const Vec2 rel_vel = a.velocity - b.velocity;
    const double r = a.radius + b.radius + 2.0 * params_.radius_padding;
    const double share = b.reciprocates ? 0.5 : 1.0;
    if (AbsSq(rel_pos) > r * r) {
      lines_.push_back(NonCollidingLine(a.velocity, rel_pos, rel_vel, r, inv_tau, share));
    } else {
      lines_.push_back(
          CollidingLine(a.velocity, rel_pos, rel_vel, r, inv_dt, self < j, share));
    }
  }
  // Closest velocity to the preferred one that satisfies all half-planes; else the one
  // that violates them least.
  Vec2 v;
  const int failed = LinearProgram2(lines_, a.max_speed, a.pref_velocity, false, &v);
  if (failed < static_cast<int>(lines_.size())) {
    LinearProgram3(lines_, failed, a.max_speed, &v, &projected_);
    ++lp3_fallbacks_;
  }
  return v;
}

}  // namespace cemrrl::sim
