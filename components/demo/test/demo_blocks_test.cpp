#include "demo_blocks.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace ocp::demo {
namespace {

TEST(SquareWave, IsHighInTheFirstHalfOfEachPeriod) {
  SquareWave w{2.0, 4.0, -1.0};
  EXPECT_EQ(w.at(0.0), 1.0);
  EXPECT_EQ(w.at(1.999), 1.0);
  EXPECT_EQ(w.at(2.0), -1.0);
  EXPECT_EQ(w.at(5.0), 1.0);
}

TEST(PiController, ProportionalPartIsKpTimesError) {
  PiController pi({.kp = 2.0, .ki = 0.0, .u_min = -10, .u_max = 10});
  EXPECT_DOUBLE_EQ(pi.step(1.0, 0.25, 0.02), 1.5);
}

TEST(PiController, IntegralAccumulatesErrorTimesDt) {
  PiController pi({.kp = 0.0, .ki = 1.0, .u_min = -10, .u_max = 10});
  pi.step(1.0, 0.0, 0.5);
  EXPECT_DOUBLE_EQ(pi.step(1.0, 0.0, 0.5), 1.0);
}

TEST(PiController, DoesNotWindUpWhileSaturated) {
  PiController pi({.kp = 1.0, .ki = 10.0, .u_min = -1, .u_max = 1});
  for (int i = 0; i < 1000; ++i) EXPECT_LE(pi.step(5.0, 0.0, 0.01), 1.0);
  // The integral stopped growing when the output saturated, so reversing the error brings the
  // output off the limit at once instead of after a long unwinding.
  EXPECT_LT(pi.integral(), 0.2);
  EXPECT_LT(pi.step(-5.0, 0.0, 0.01), 0.0);
}

TEST(FirstOrderPlant, EulerStepMatchesTheFormula) {
  FirstOrderPlant p({.pole_radps = 2.0, .gain = 3.0, .x0 = 1.0});
  EXPECT_DOUBLE_EQ(p.step(1.0, 0.1), 1.0 + 0.1 * (3.0 - 2.0));
}

TEST(FirstOrderPlant, ConvergesToTheStaticGain) {
  FirstOrderPlant p({.pole_radps = 1.0, .gain = 2.0, .x0 = 0.0});
  for (int i = 0; i < 10000; ++i) p.step(1.0, 0.01);
  EXPECT_NEAR(p.x(), 2.0, 1e-9);
}

TEST(RunningStats, MatchesTheDirectFormulas) {
  RunningStats s;
  for (double v : {3.0, -1.0, 4.0, 1.5}) s.add(v);
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, (3.0 - 1.0 + 4.0 + 1.5) / 4);
  EXPECT_EQ(s.min, -1.0);
  EXPECT_EQ(s.max, 4.0);
}

}  // namespace
}  // namespace ocp::demo
