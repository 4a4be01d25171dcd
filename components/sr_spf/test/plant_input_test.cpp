// The filter's input (plant_input.hpp): the plant's applied input reconstructed from the
// commands, against the closed forms of a held command through a first-order lag; the delay and
// the input fault.
#include "plant_input.hpp"

#include "sim/actuators/actuator_bank.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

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

// The plant-step mode against the simulator's own actuators (an independent implementation):
// commands at random times, the bank stepped at 100 Hz with the newest command stamped before
// each step, the filter's input the average of the bank's held outputs over each filter step.
void expect_plant_steps_match_the_bank(std::int64_t filter_step_ns, std::uint32_t seed) {
  PlantInputParams p;
  p.plant_step_s = 0.01;
  p.delay_s = 0.0;
  PlantInputModel m(p);
  const InputVector<double> trim = command(10.8, 0.005, 0.0);
  sim::ActuatorBank bank({}, {}, trim);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> surface(-0.3, 0.3), thrust(0.0, 30.0);
  std::uniform_int_distribution<std::int64_t> gap(1'000'000, 40'000'000);
  std::vector<std::pair<std::int64_t, InputVector<double>>> commands{{0, trim}};
  for (std::int64_t t = gap(rng); t < 3'000'000'000; t += gap(rng)) {
    InputVector<double> c;
    c << thrust(rng), surface(rng), surface(rng), surface(rng), 0.0;
    commands.emplace_back(t, c);
  }
  const std::int64_t h = 10 * kMs;
  std::vector<InputVector<double>> held;  // the bank's output over [j h, (j + 1) h)
  std::size_t next = 0;
  InputVector<double> in_force = trim;
  for (std::int64_t j = 0; j * h < 3'000'000'000; ++j) {
    while (next < commands.size() && commands[next].first < j * h) in_force = commands[next++].second;
    held.push_back(bank.step(static_cast<double>(j) * 0.01, 0.01, in_force));
  }
  std::size_t fed = 0;
  double worst = 0.0;
  for (std::int64_t t0 = 0; t0 + filter_step_ns <= 2'900'000'000; t0 += filter_step_ns) {
    const std::int64_t t1 = t0 + filter_step_ns;
    while (fed < commands.size() && commands[fed].first < t1) {  // what has arrived by t1
      m.add_command(commands[fed].first, commands[fed].second);
      ++fed;
    }
    InputVector<double> expected = InputVector<double>::Zero();
    for (std::int64_t j = t0 / h; j < t1 / h; ++j) expected += held[static_cast<std::size_t>(j)];
    expected /= static_cast<double>(t1 / h - t0 / h);
    worst = std::max(worst, (m.held_input(t0, t1) - expected).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-12) << "filter step " << filter_step_ns << " ns, seed " << seed;
}

TEST(PlantInputModel, PlantStepsReproduceTheSimulatorsActuatorsExactly) {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    expect_plant_steps_match_the_bank(10 * kMs, seed);
    expect_plant_steps_match_the_bank(20 * kMs, seed);
    expect_plant_steps_match_the_bank(50 * kMs, seed);
  }
}

}  // namespace
}  // namespace ocp::spf
