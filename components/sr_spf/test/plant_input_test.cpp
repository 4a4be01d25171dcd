// The filter's input (plant_input.hpp): the plant's applied input reconstructed from the
// commands, against the closed forms of a held command through a first-order lag; the delay and
// the input fault.
#include "plant_input.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace ocp::spf {
namespace {

using aircraft::InputVector;

InputVector<double> command(double thrust, double elevator, double aileron) {
  InputVector<double> u;
  u << thrust, elevator, aileron, 0.0, 0.0;
  return u;
}

constexpr std::int64_t kMs = 1'000'000;

TEST(PlantInputModel, AHeldFirstCommandIsTheInputOverEveryStep) {
  PlantInputModel m;
  const InputVector<double> trim = command(10.8, 0.005, 0.0);
  m.add_command(0, trim);
  for (int k = 0; k < 5; ++k)
    EXPECT_LT((m.held_input(k * 50 * kMs, (k + 1) * 50 * kMs) - trim).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(PlantInputModel, AStepThroughTheLagAveragesToTheExponentialsIntegral) {
  PlantInputParams p;
  p.rate_max.fill(0.0);  // no rate limit: the pure lag
  p.delay_s = 0.0;
  PlantInputModel m(p);
  m.add_command(0, command(10.0, 0.0, 0.0));
  m.add_command(0, command(10.0, 0.1, 0.0));  // the elevator steps to 0.1 at t = 0
  const double tau = p.lag_s[aircraft::kElevator], h = 0.05;
  const InputVector<double> u = m.held_input(0, 50 * kMs);
  EXPECT_NEAR(u(aircraft::kElevator), 0.1 + (0.0 - 0.1) * tau / h * (1.0 - std::exp(-h / tau)), 1e-15);
  // The next step starts where the lag ended.
  const double y1 = 0.1 + (0.0 - 0.1) * std::exp(-h / tau);
  const InputVector<double> u2 = m.held_input(50 * kMs, 100 * kMs);
  EXPECT_NEAR(u2(aircraft::kElevator), 0.1 + (y1 - 0.1) * tau / h * (1.0 - std::exp(-h / tau)), 1e-15);
  EXPECT_EQ(u(aircraft::kThrust), 10.0);
}

TEST(PlantInputModel, ACommandActsOnlyAfterTheDelay) {
  PlantInputParams p;
  p.lag_s.fill(0.0);
  p.rate_max.fill(0.0);
  p.delay_s = 0.01;
  PlantInputModel m(p);
  m.add_command(0, command(10.0, 0.0, 0.0));
  m.add_command(20 * kMs, command(10.0, 0.0, 0.2));  // acts from 30 ms on
  const InputVector<double> u = m.held_input(0, 50 * kMs);
  EXPECT_NEAR(u(aircraft::kAileron), 0.2 * 20.0 / 50.0, 1e-12);
}

TEST(PlantInputModel, TheInputFaultScalesTheAileronFromItsTimeOn) {
  PlantInputParams p;
  p.fault_at_s = 0.1;
  p.fault_aileron_scale = 0.5;
  PlantInputModel m(p);
  m.add_command(0, command(10.0, 0.0, 0.1));
  EXPECT_NEAR(m.held_input(50 * kMs, 100 * kMs)(aircraft::kAileron), 0.1, 1e-15);
  EXPECT_NEAR(m.held_input(100 * kMs, 150 * kMs)(aircraft::kAileron), 0.05, 1e-15);
}

TEST(PlantInputModel, NonFiniteCommandsAreLeftOut) {
  PlantInputModel m;
  m.add_command(0, command(10.0, 0.0, 0.0));
  m.add_command(10 * kMs, command(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0));
  EXPECT_TRUE(m.held_input(0, 50 * kMs).allFinite());
}

}  // namespace
}  // namespace ocp::spf
