#include "cemrrl/nn/schedule.h"

#include <gtest/gtest.h>

namespace cemrrl::nn {
namespace {

TEST(ScheduleTest, SpecValues) {
  // kappa_s(0) = 0.2 / 5001^0.78 = 2.6047e-4; kappa_f(0) = 0.2 / 2001^0.95 = 1.4617e-4;
  // kappa_s(20000) = 0.2 / 25001^0.78 = 7.4237e-5.
  const PolySchedule slow = SlowSchedule();
  const PolySchedule fast = FastSchedule();
  EXPECT_NEAR(slow.Kappa(0), 2.61e-4, 0.01e-4);
  EXPECT_NEAR(fast.Kappa(0), 1.46e-4, 0.01e-4);
  EXPECT_NEAR(slow.Kappa(20000), 7.42e-5, 0.01e-5);
  EXPECT_NEAR(slow.LearningRate(0), 2.6047e-4 + 5e-4, 1e-8);
}

TEST(ScheduleTest, DecaysAndConstantsAreConfigurable) {
  const PolySchedule slow = SlowSchedule(5e-10);
  EXPECT_GT(slow.Kappa(10), slow.Kappa(11));
  EXPECT_NEAR(slow.LearningRate(0) - slow.Kappa(0), 5e-10, 1e-20);
  const PolySchedule custom{1.0, 1.0, 1.0, 0.0};  // 1 / (1 + e)
  EXPECT_DOUBLE_EQ(custom.LearningRate(3), 0.25);
}

TEST(ScheduleTest, EpsilonFallsLinearlyThenStays) {
  const EpsilonSchedule eps{0.5, 0.1, 4000};
  EXPECT_DOUBLE_EQ(eps.At(0), 0.5);      // start (also during the warm-up: version 0)
  EXPECT_DOUBLE_EQ(eps.At(2000), 0.3);   // mid-way
  EXPECT_DOUBLE_EQ(eps.At(1000), 0.4);
  EXPECT_DOUBLE_EQ(eps.At(4000), 0.1);   // end
  EXPECT_DOUBLE_EQ(eps.At(10000), 0.1);  // after the end: stays
  EXPECT_DOUBLE_EQ(eps.At(-5), 0.5);     // an unpublished (-1) version explores as version 0
  const EpsilonSchedule rising{0.0, 1.0, 10};
  EXPECT_DOUBLE_EQ(rising.At(5), 0.5);
  const EpsilonSchedule no_decay{0.9, 0.05, 0};
  EXPECT_DOUBLE_EQ(no_decay.At(0), 0.05);
}

}  // namespace
}  // namespace cemrrl::nn
