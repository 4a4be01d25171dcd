// Tests of the actuator bank: limits, rate limit, the exact first-order lag, the failure modes
// (loss of effectiveness checked through the aircraft model's roll acceleration, stuck,
// floating, clear), scheduled and commanded injection, and the run-time input checks.
#include "sim/actuators/actuator_bank.hpp"

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/trim.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace ocp::sim {
namespace {

using ocp::aircraft::kAileron;
using ocp::aircraft::kElevator;
using ocp::aircraft::kFlap;
using ocp::aircraft::kRudder;
using ocp::aircraft::kThrust;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Every channel a pure pass-through within its limits (no lag, no rate limit).
ActuatorParams pass_through() {
  ActuatorParams p;
  for (auto& c : p.channels) {
    c.rate_max_per_s = kInf;
    c.lag_time_constant_s = 0.0;
  }
  return p;
}

ActuatorVector command_with(int channel, double value) {
  ActuatorVector c = ActuatorVector::Zero();
  c(channel) = value;
  return c;
}

template <typename Fn>
void expect_invalid(Fn&& fn, const std::string& field) {
  try {
    fn();
    ADD_FAILURE() << "no exception for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'" + field + "'"), std::string::npos) << e.what();
  }
}

TEST(ActuatorParams, InvalidValuesThrowNamingTheChannelAndField) {
  ActuatorParams p;
  p.channels[kElevator].position_min = 1.0;  // above max
  expect_invalid([&] { validate_actuator_params(p); }, "elevator.position_min");
  p = ActuatorParams{};
  p.channels[kAileron].rate_max_per_s = 0.0;
  expect_invalid([&] { ActuatorBank bank(p); }, "aileron.rate_max_per_s");
  p = ActuatorParams{};
  p.channels[kThrust].lag_time_constant_s = -0.1;
  expect_invalid([&] { validate_actuator_params(p); }, "thrust.lag_time_constant_s");
  p = ActuatorParams{};
  p.channels[kFlap].position_max = NAN;
  expect_invalid([&] { validate_actuator_params(p); }, "flap.position_max");

  expect_invalid([] { ActuatorBank bank({}, {{1.0, 7, Failure::none()}}); }, "schedule[0].channel");
  expect_invalid(
      [] {
        ActuatorBank bank({}, {{1.0, kAileron, Failure::none()},
                               {2.0, kAileron, Failure::loss_of_effectiveness(1.5)}});
      },
      "schedule[1].failure.effectiveness");
  expect_invalid([] { ActuatorBank bank({}, {{0.0, kRudder, Failure::stuck_at(1.0)}}); },
                 "schedule[0].failure.position");
  EXPECT_NO_THROW(ActuatorBank bank(ActuatorParams{}));
}

TEST(ActuatorBank, PositionLimitsClampTheCommand) {
  ActuatorBank bank(pass_through());
  ActuatorVector cmd;
  cmd << 50.0, 1.0, -1.0, 0.2, -0.1;
  const ActuatorVector out = bank.step(0.0, 0.01, cmd);
  EXPECT_EQ(out(kThrust), 30.0);
  EXPECT_EQ(out(kElevator), 0.35);
  EXPECT_EQ(out(kAileron), -0.35);
  EXPECT_NEAR(out(kRudder), 0.2, 1e-15);
  EXPECT_EQ(out(kFlap), 0.0);  // the flap does not go negative
}

TEST(ActuatorBank, RateLimitRampsAtTheMaximumRate) {
  ActuatorParams p = pass_through();
  p.channels[kAileron].rate_max_per_s = 2.0;
  ActuatorBank bank(p);
  const double dt = 0.01;
  for (int k = 1; k <= 20; ++k) {
    const ActuatorVector out = bank.step((k - 1) * dt, dt, command_with(kAileron, 0.3));
    const double expected = std::min(0.3, 2.0 * dt * k);
    EXPECT_NEAR(out(kAileron), expected, 1e-12) << k;
  }
  // Both directions.
  const ActuatorVector down = bank.step(0.2, dt, command_with(kAileron, -0.3));
  EXPECT_NEAR(down(kAileron), 0.3 - 0.02, 1e-12);
}

TEST(ActuatorBank, LagStepResponseIsTheExactExponential) {
  ActuatorParams p = pass_through();
  p.channels[kElevator].lag_time_constant_s = 0.05;
  ActuatorBank coarse(p);
  ActuatorBank fine(p);
  const double amplitude = 0.2;
  for (int k = 1; k <= 40; ++k) {
    const ActuatorVector out =
        coarse.step((k - 1) * 0.005, 0.005, command_with(kElevator, amplitude));
    const double t = 0.005 * k;
    EXPECT_NEAR(out(kElevator), amplitude * (1.0 - std::exp(-t / 0.05)), 1e-12) << t;
  }
  // 63.2 % at t = tau, and the exact discretisation does not depend on the step.
  for (int k = 0; k < 200; ++k) fine.step(k * 0.001, 0.001, command_with(kElevator, amplitude));
  EXPECT_NEAR(fine.outputs()(kElevator), coarse.outputs()(kElevator), 1e-12);
  ActuatorBank at_tau(p);
  for (int k = 0; k < 10; ++k) at_tau.step(k * 0.005, 0.005, command_with(kElevator, amplitude));
  EXPECT_NEAR(at_tau.outputs()(kElevator) / amplitude, 1.0 - std::exp(-1.0), 1e-12);
}

// The paper's 50 % aileron failure: the achieved deflection is halved, and because the model's
// aerodynamics are linear in delta_a, so is the roll acceleration it produces from trim.
TEST(ActuatorBank, HalfEffectivenessHalvesTheAileronAndTheRollAcceleration) {
  const ocp::aircraft::AircraftParams aircraft;
  ocp::aircraft::TrimRequest request;
  request.airspeed_mps = 25.0;
  const ocp::aircraft::TrimResult trim = ocp::aircraft::trim(aircraft, request);
  ASSERT_TRUE(trim.converged());
  ASSERT_EQ(trim.input(kAileron), 0.0);  // level trim: no aileron, so k scales the increment

  // Default channel dynamics (lag and rate limit): both banks drive identically.
  ActuatorBank nominal(ActuatorParams{}, {}, trim.input);
  ActuatorBank failed(ActuatorParams{}, {}, trim.input);
  ASSERT_TRUE(failed.inject(kAileron, Failure::loss_of_effectiveness(0.5)));
  ActuatorVector command = trim.input;
  command(kAileron) += 0.1;
  for (int k = 0; k < 100; ++k) {
    nominal.step(k * 0.01, 0.01, command);
    failed.step(k * 0.01, 0.01, command);
  }
  EXPECT_NEAR(nominal.outputs()(kAileron), 0.1, 1e-9);  // settled (0.02 s lag, 1 s)
  EXPECT_EQ(failed.outputs()(kAileron), 0.5 * nominal.outputs()(kAileron));
  EXPECT_EQ(failed.positions()(kAileron), nominal.positions()(kAileron));  // servo unaffected
  EXPECT_NEAR(failed.outputs()(kThrust), trim.input(kThrust), 1e-12);      // others untouched

  const ocp::aircraft::Vector3<double> calm = ocp::aircraft::Vector3<double>::Zero();
  const double pdot_trim =
      ocp::aircraft::dynamics(trim.state, trim.input, calm, aircraft)(ocp::aircraft::kP);
  const ocp::aircraft::InputVector<double> u_nominal = nominal.outputs();
  const ocp::aircraft::InputVector<double> u_failed = failed.outputs();
  const double pdot_nominal =
      ocp::aircraft::dynamics(trim.state, u_nominal, calm, aircraft)(ocp::aircraft::kP);
  const double pdot_failed =
      ocp::aircraft::dynamics(trim.state, u_failed, calm, aircraft)(ocp::aircraft::kP);
  const double ratio = (pdot_failed - pdot_trim) / (pdot_nominal - pdot_trim);
  std::printf("  pdot: trim %.3g, nominal %.6f, failed %.6f rad/s^2, ratio %.15f\n", pdot_trim,
              pdot_nominal, pdot_failed, ratio);
  EXPECT_GT(pdot_nominal - pdot_trim, 1.0);  // right wing down, several rad/s^2
  EXPECT_NEAR(ratio, 0.5, 1e-9);
}

TEST(ActuatorBank, StuckChannelIgnoresTheCommandAndClearResumesThroughTheRateLimit) {
  ActuatorParams p = pass_through();
  p.channels[kRudder].rate_max_per_s = 1.0;
  ActuatorBank bank(p);
  const double dt = 0.01;
  double t = 0.0;
  for (; t < 0.1 - 1e-12; t += dt) bank.step(t, dt, command_with(kRudder, 0.2));
  const double jam = bank.outputs()(kRudder);
  EXPECT_NEAR(jam, 0.1, 1e-12);
  ASSERT_TRUE(bank.inject(kRudder, Failure::stuck_at_current()));
  EXPECT_EQ(bank.failures()[kRudder].failure.mode, FailureMode::kStuck);
  EXPECT_EQ(bank.failures()[kRudder].failure.position, jam);
  for (int k = 0; k < 50; ++k, t += dt) {
    EXPECT_EQ(bank.step(t, dt, command_with(kRudder, -0.3 + 0.01 * k))(kRudder), jam);
  }
  // Stuck at a given position: immediately there.
  ASSERT_TRUE(bank.inject(kRudder, Failure::stuck_at(-0.25)));
  EXPECT_EQ(bank.step(t, dt, command_with(kRudder, 0.3))(kRudder), -0.25);
  t += dt;
  // Cleared: drives again from -0.25, at 1 rad/s.
  ASSERT_TRUE(bank.clear(kRudder));
  EXPECT_EQ(bank.failures()[kRudder].failure.mode, FailureMode::kNone);
  EXPECT_NEAR(bank.step(t, dt, command_with(kRudder, 0.3))(kRudder), -0.25 + 1.0 * dt, 1e-12);
}

TEST(ActuatorBank, FloatingSurfaceRelaxesToItsFloatAngleWhateverTheCommand) {
  ActuatorBank bank(pass_through());
  bank.step(0.0, 0.01, command_with(kElevator, 0.3));
  ASSERT_NEAR(bank.outputs()(kElevator), 0.3, 1e-15);
  ASSERT_TRUE(bank.inject(kElevator, Failure::floating(-0.05, 0.2)));
  const double dt = 0.01;
  for (int k = 1; k <= 100; ++k) {
    const double cmd = (k % 2 == 0) ? 0.35 : -0.35;  // ignored
    const double out = bank.step(k * dt, dt, command_with(kElevator, cmd))(kElevator);
    EXPECT_NEAR(out, -0.05 + 0.35 * std::exp(-k * dt / 0.2), 1e-12) << k;
  }
  // A float position outside the limits, a negative time constant: rejected, nothing changes.
  EXPECT_FALSE(bank.inject(kElevator, Failure::floating(0.5, 0.2)));
  EXPECT_FALSE(bank.inject(kElevator, Failure::floating(0.0, -1.0)));
  EXPECT_EQ(bank.failures()[kElevator].failure.mode, FailureMode::kFloating);
}

TEST(ActuatorBank, ScheduledFailureBeginsAtItsTime) {
  // The paper's case: a 50 % aileron failure at t = 4775 s (here relative to a short run), and
  // a stuck flap that is cleared later.
  const double t_fail = 1.0;
  ActuatorBank bank(pass_through(),
                    {{2.0, kFlap, Failure::none()},
                     {t_fail, kAileron, Failure::loss_of_effectiveness(0.5)},
                     {0.5, kFlap, Failure::stuck_at(0.1)}});
  const double dt = 0.01;
  ActuatorVector cmd = ActuatorVector::Zero();
  cmd(kAileron) = 0.2;
  cmd(kFlap) = 0.3;
  for (int k = 0; k < 300; ++k) {
    const double t = k * dt;
    const ActuatorVector out = bank.step(t, dt, cmd);
    const bool failed = k >= 100;
    EXPECT_NEAR(out(kAileron), failed ? 0.1 : 0.2, 1e-15) << t;
    const bool flap_stuck = k >= 50 && k < 200;
    EXPECT_NEAR(out(kFlap), flap_stuck ? 0.1 : 0.3, 1e-15) << t;
    if (k == 100) {
      EXPECT_EQ(bank.failures()[kAileron].failure.mode, FailureMode::kEffectiveness);
      EXPECT_EQ(bank.failures()[kAileron].since_s, t_fail);
    }
  }
  EXPECT_EQ(bank.failures()[kFlap].failure.mode, FailureMode::kNone);
  EXPECT_EQ(bank.failures()[kFlap].since_s, 2.0);
}

TEST(ActuatorBank, BadInputsAreCountedAndNeverThrow) {
  ActuatorBank bank(pass_through());
  EXPECT_FALSE(bank.inject(5, Failure::stuck_at_current()));
  EXPECT_FALSE(bank.inject(-1, Failure::none()));
  EXPECT_FALSE(bank.inject(kAileron, Failure::loss_of_effectiveness(NAN)));
  bank.step(0.0, 0.01, command_with(kAileron, 0.2));
  ActuatorVector cmd = command_with(kAileron, NAN);
  cmd(kElevator) = 0.1;
  const ActuatorVector out = bank.step(0.01, 0.01, cmd);
  EXPECT_NEAR(out(kAileron), 0.2, 1e-15);  // last valid command held
  EXPECT_NEAR(out(kElevator), 0.1, 1e-15);
  EXPECT_EQ(bank.step(0.02, 0.0, cmd), out);  // dt = 0: unchanged
  EXPECT_EQ(bank.step(NAN, 0.01, cmd), out);
  EXPECT_EQ(bank.invalid_input_count(), 3u);
}

}  // namespace
}  // namespace ocp::sim
