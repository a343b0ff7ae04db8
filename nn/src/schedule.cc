#include "cemrrl/nn/schedule.h"

#include <algorithm>
#include <cmath>

namespace cemrrl::nn {

double PolySchedule::Kappa(int64_t e) const {
  return a / std::pow(b + static_cast<double>(e), p);
}

double EpsilonSchedule::At(int64_t updates) const {
  if (decay_updates <= 0) return end;
  const double progress =
      std::min(1.0, static_cast<double>(std::max<int64_t>(updates, 0)) / decay_updates);
  return start + (end - start) * progress;
}

PolySchedule SlowSchedule(double base) { return PolySchedule{0.2, 5001.0, 0.78, base}; }
PolySchedule FastSchedule(double base) { return PolySchedule{0.2, 2001.0, 0.95, base}; }

}  // namespace cemrrl::nn
