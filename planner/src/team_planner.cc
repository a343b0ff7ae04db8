#include "cemrrl/planner/team_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>

#include "cemrrl/base/check.h"
#include "cemrrl/sim/baseline.h"

namespace cemrrl::planner {
namespace {

Status FieldError(const char* field, const std::string& rule, double got) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g", got);
  return InvalidArgument(std::string("planner ") + field + ": " + rule + ", got " + buf);
}

double Clamp(double x) { return x < -1.0 ? -1.0 : (x > 1.0 ? 1.0 : x); }

// The robots of a rollout: what the world's step would do with a noise-free command.
struct Robots {
  std::array<sim::Vec2, sim::kNumRobots> position;
  std::array<double, sim::kNumRobots> heading;
};

}  // namespace

Status ValidatePlannerParams(const PlannerParams& p) {
  if (p.horizon < 1) return FieldError("horizon", "must be >= 1", p.horizon);
  if (p.samples < 1) return FieldError("samples", "must be >= 1", p.samples);
  if (p.iterations < 1) return FieldError("iterations", "must be >= 1", p.iterations);
  if (p.elites < 1 || p.elites > p.samples) {
    return FieldError("elites", "must be in [1, samples]", p.elites);
  }
  const std::pair<const char*, double> nonnegative[] = {
      {"initial_std", p.initial_std},       {"min_std", p.min_std},
      {"collision_cost", p.collision_cost}, {"clearance", p.clearance},
      {"clearance_cost", p.clearance_cost}, {"formation_cost", p.formation_cost}};
  if (!(p.collision_discount > 0.0 && p.collision_discount <= 1.0)) {
    return FieldError("collision_discount", "must be in (0, 1]", p.collision_discount);
  }
  for (const auto& [field, v] : nonnegative) {
    if (!(std::isfinite(v) && v >= 0.0)) return FieldError(field, "must be finite and >= 0", v);
  }
  return OkStatus();
}

TeamPlanner::TeamPlanner(const sim::WorldModel& model, const PlannerParams& params)
    : model_(model), params_(params) {
  CEMRRL_CHECK_MSG(ValidatePlannerParams(params).ok(), "%s",
                   ValidatePlannerParams(params).message().c_str());
  const size_t n = static_cast<size_t>(params_.horizon) * kDim;
  mean_.assign(n, 0.0);
  std_.assign(n, params_.initial_std);
  best_.assign(n, 0.0);
  candidates_.assign(params_.samples, std::vector<double>(n, 0.0));
  costs_.assign(params_.samples, 0.0);
  order_.resize(params_.samples);
}

void TeamPlanner::Reset(uint64_t seed) {
  rng_.Seed(seed);
  warm_ = false;
}

double TeamPlanner::Cost(const sim::WorldState& state, const CrowdForecast& forecast,
                         const std::vector<double>& sequence) const {
  const sim::WorldModel& m = model_;
  const double dt = m.time_step;
  const int horizon = std::min(params_.horizon, forecast.horizon);
  Robots r;
  for (int i = 0; i < sim::kNumRobots; ++i) {
    r.position[i] = state.robots[i].position;
    r.heading[i] = state.robots[i].heading;
  }
  const sim::Vec2 goal = state.robots[0].goal;
  double cost = 0.0;
  for (int k = 0; k < horizon; ++k) {
    std::array<sim::Vec2, sim::kNumRobots> v;
    std::array<double, sim::kNumRobots> heading;
    for (int i = 0; i < sim::kNumRobots; ++i) {
      const double* a = &sequence[k * kDim + i * sim::kActionDim];
      const sim::Vec2 cmd = sim::ActionToCommand(m, Clamp(a[0]), Clamp(a[1]));
      if (m.kinematics == sim::Kinematics::kUnicycle) {
        v[i] = sim::Vec2{std::cos(r.heading[i]), std::sin(r.heading[i])} * cmd.x;
        heading[i] = std::remainder(r.heading[i] + dt * cmd.y, 2.0 * std::numbers::pi);
      } else {
        v[i] = sim::ClipNorm(cmd, m.v_max);
        heading[i] = r.heading[i];
      }
    }
    // Swept separations over the step, as the world measures them.
    double shortfall = 0.0;
    bool contact = false;
    for (int i = 0; i < sim::kNumRobots && !contact; ++i) {
      const double ri = state.robots[i].radius;
      for (int j = 0; j < forecast.humans; ++j) {
        const double d =
            sim::MinDistanceOverStep(r.position[i] - forecast.position(k, j),
                                     (v[i] - forecast.velocity(k, j)) * dt) -
            ri - forecast.radii[j];
        if (d < 0.0) {
          contact = true;
          break;
        }
        if (d < params_.clearance) shortfall += params_.clearance - d;
      }
      for (int o = i + 1; o < sim::kNumRobots && !contact; ++o) {
        const double d = sim::MinDistanceOverStep(r.position[i] - r.position[o],
                                                  (v[i] - v[o]) * dt) -
                         ri - state.robots[o].radius;
        if (d < 0.0) contact = true;
      }
    }
    if (contact) return cost + params_.collision_cost * std::pow(params_.collision_discount, k);
    cost += params_.clearance_cost * shortfall;
    for (int i = 0; i < sim::kNumRobots; ++i) {
      r.position[i] += v[i] * dt;
      r.heading[i] = heading[i];
    }
    double formation = 0.0;
    for (int f = 1; f < sim::kNumRobots; ++f) {
      formation += sim::Norm(r.position[f] - r.position[0] - state.formation_world[f - 1]);
    }
    cost += params_.formation_cost * formation * dt;
    if (sim::Norm(r.position[0] - goal) < state.robots[0].radius) return cost;  // arrived
    cost += dt;
  }
  return cost + sim::Norm(r.position[0] - goal) / m.v_max;
}

void TeamPlanner::HeadingToTargets(const sim::WorldState& state,
                                   std::vector<double>* sequence) const {
  // The formation law with nobody around: the leader straight to its goal, each follower
  // to its slot behind the leader's planned position.
  sim::WorldState s = state;
  for (int k = 0; k < params_.horizon; ++k) {
    std::array<sim::Vec2, sim::kNumRobots> target;
    target[0] = s.robots[0].goal;
    for (int f = 1; f < sim::kNumRobots; ++f) {
      target[f] = s.robots[0].position + s.formation_world[f - 1];
    }
    for (int i = 0; i < sim::kNumRobots; ++i) {
      sim::Agent& robot = s.robots[i];
      const sim::Vec2 to = target[i] - robot.position;
      const double d = sim::Norm(to);
      const sim::Vec2 u = d > 1e-9 ? to * (std::min(model_.v_max, d / model_.time_step) / d)
                                   : sim::Vec2{};
      const std::array<double, sim::kActionDim> a = sim::VelocityToAction(model_, robot, u);
      (*sequence)[k * kDim + i * sim::kActionDim] = a[0];
      (*sequence)[k * kDim + i * sim::kActionDim + 1] = a[1];
      const sim::Vec2 cmd = sim::ActionToCommand(model_, a[0], a[1]);
      if (model_.kinematics == sim::Kinematics::kUnicycle) {
        robot.position += sim::Vec2{std::cos(robot.heading), std::sin(robot.heading)} *
                          (cmd.x * model_.time_step);
        robot.heading += model_.time_step * cmd.y;
      } else {
        robot.position += sim::ClipNorm(cmd, model_.v_max) * model_.time_step;
      }
    }
  }
}

sim::JointAction TeamPlanner::Plan(const sim::WorldState& state, const CrowdForecast& forecast) {
  const int h = params_.horizon;
  const size_t n = static_cast<size_t>(h) * kDim;
  if (warm_) {
    // Last step's best sequence, one step on; the last step repeated.
    std::rotate(best_.begin(), best_.begin() + kDim, best_.end());
    std::copy(best_.end() - 2 * kDim, best_.end() - kDim, best_.end() - kDim);
    mean_ = best_;
  } else {
    HeadingToTargets(state, &mean_);
    best_ = mean_;
  }
  std::fill(std_.begin(), std_.end(), params_.initial_std);
  best_cost_ = Cost(state, forecast, best_);

  for (int it = 0; it < params_.iterations; ++it) {
    for (int s = 0; s < params_.samples; ++s) {
      std::vector<double>& c = candidates_[s];
      if (it == 0 && s == 0) {
        c = mean_;  // the warm start itself
      } else if (it == 0 && s == 1) {
        std::fill(c.begin(), c.end(), 0.0);  // everybody stops
      } else if (it == 0 && s == 2) {
        HeadingToTargets(state, &c);
      } else {
        for (size_t d = 0; d < n; ++d) c[d] = Clamp(mean_[d] + std_[d] * rng_.Normal(0.0, 1.0));
      }
      costs_[s] = Cost(state, forecast, c);
    }
    std::iota(order_.begin(), order_.end(), 0);
    std::partial_sort(order_.begin(), order_.begin() + params_.elites, order_.end(),
                      [this](int a, int b) { return costs_[a] < costs_[b]; });
    if (costs_[order_[0]] < best_cost_) {
      best_cost_ = costs_[order_[0]];
      best_ = candidates_[order_[0]];
    }
    for (size_t d = 0; d < n; ++d) {
      double mean = 0.0;
      for (int e = 0; e < params_.elites; ++e) mean += candidates_[order_[e]][d];
      mean /= params_.elites;
      double var = 0.0;
      for (int e = 0; e < params_.elites; ++e) {
        const double x = candidates_[order_[e]][d] - mean;
        var += x * x;
      }
      mean_[d] = mean;
      std_[d] = std::max(params_.min_std, std::sqrt(var / params_.elites));
    }
  }
  warm_ = true;
  sim::JointAction action{};
  std::copy(best_.begin(), best_.begin() + kDim, action.begin());
  return action;
}

sim::JointAction TeamPlanner::elite_mean_action() const {
  sim::JointAction action{};
  std::copy(mean_.begin(), mean_.begin() + kDim, action.begin());
  return action;
}

}  // namespace cemrrl::planner
