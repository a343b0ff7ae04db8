#include "cemrrl/nn/schedule.h"

#include <cmath>

namespace cemrrl::nn {

double PolySchedule::Kappa(int64_t e) const {
  return a / std::pow(b + static_cast<double>(e), p);
}

PolySchedule SlowSchedule(double base) { return PolySchedule{0.2, 5001.0, 0.78, base}; }
PolySchedule FastSchedule(double base) { return PolySchedule{0.2, 2001.0, 0.95, base}; }

}  // namespace cemrrl::nn
