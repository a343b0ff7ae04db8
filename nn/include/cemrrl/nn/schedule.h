// Polynomially decaying step sizes (docs/behaviour.md §5.4): kappa(e) = a / (b + e)^p, and the learning rate
// kappa(e) + base, e = number of actor-critic updates so far. Also MR-Att-RL's linearly
// decaying exploration rate epsilon (docs/behaviour.md §5.8).
#pragma once

#include <cstdint>

namespace cemrrl::nn {

struct PolySchedule {
  double a = 0.2;
  double b = 5001.0;
  double p = 0.78;
  double base = 5e-4;  // paper; the reference profile uses 5e-10

  // kappa(e) = a / (b + e)^p (no base).
  double Kappa(int64_t e) const;
  // kappa(e) + base.
  double LearningRate(int64_t e) const { return Kappa(e) + base; }
};

// epsilon(u) = start + (end - start) * min(1, u / decay_updates), u = the policy version
// (actor-critic updates behind the weights acting); decay_updates <= 0: end throughout.
struct EpsilonSchedule {
  double start = 0.5;
  double end = 0.1;
  int64_t decay_updates = 0;

  double At(int64_t updates) const;
};

// Slow timescale (actor-critic): kappa_s(e) = 0.2 / (5001 + e)^0.78.
PolySchedule SlowSchedule(double base = 5e-4);
// Fast timescale (intrinsic nets, beta): kappa_f(e) = 0.2 / (2001 + e)^0.95.
PolySchedule FastSchedule(double base = 5e-4);

}  // namespace cemrrl::nn
