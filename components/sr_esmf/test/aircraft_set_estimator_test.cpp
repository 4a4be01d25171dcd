// The SR-ESMF estimator the component runs (aircraft_set_estimator.hpp): the first set from one
// report's direct readings, restarts, what a report without an applied input does, and the
// configuration's checks.
#include "aircraft_set_estimator.hpp"

#include "sim/aircraft/trim.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace ocp::esmf {
namespace {

using namespace ocp::aircraft;

StateVector<double> some_state() {
  StateVector<double> x;
  x << 24.0, 0.06, 0.02, 0.07, -0.1, 0.3, 0.05, 2.0, 0.01, 120.0, -40.0, 110.0;
  return x;
}

/// A report whose direct readings are the state plus an error at `fraction` of each sensor's
/// bound along one axis (<= 1: within the bound).
sim::SensorSample report_of(const StateVector<double>& x, double fraction, double t_s = 1.0) {
  const sim::SensorErrorBounds b = default_bounded_sensor_errors();
  auto half = [](const Eigen::Matrix3d& e) { return Eigen::Vector3d(e.diagonal().cwiseSqrt()); };
  sim::SensorSample s;
  s.time_s = t_s;
  s.gps_time_s = t_s;
  s.valid_mask = kDirectSensors;
  const double f = fraction / std::sqrt(3.0);  // inside the ellipsoid along the diagonal
  s.gyro_radps = Eigen::Vector3d(x(kP), x(kQ), x(kR)) + f * half(b.gyro);
  s.accel_mps2.setZero();
  const Eigen::Vector3d air = Eigen::Vector3d(x(kV), x(kAlpha), x(kBeta)) + f * half(b.air_data);
  s.airspeed_mps = air(0), s.alpha_rad = air(1), s.beta_rad = air(2);
  s.attitude_rad = Eigen::Vector3d(x(kPhi), x(kTheta), x(kPsi)) + f * half(b.attitude);
  s.gps_position_m = Eigen::Vector3d(x(kX), x(kY), x(kH)) + f * half(b.gps_position);
  s.gps_velocity_mps = sim::ideal_measurements(x, InputVector<double>::Zero().eval(),
                                               Eigen::Vector3d::Zero().eval(), AircraftParams{})
                           .gps_velocity_mps;
  s.baro_altitude_m = x(kH) + fraction * std::sqrt(b.baro(0, 0));
  return s;
}

TEST(StartSet, HoldsEveryStateWhoseReadingsAreWithinTheirBounds) {
  const StateVector<double> x = some_state();
  const sim::SensorErrorBounds b = default_bounded_sensor_errors();
  for (double fraction : {0.0, 0.5, 0.999, -0.999}) {
    const auto e = AircraftSetEstimator::start_set(report_of(x, fraction), b, 1.0, std::nullopt);
    ASSERT_TRUE(e.has_value());
    EXPECT_TRUE(e->contains(x)) << "fraction " << fraction;
  }
  // The box's corner: every state at its bound at once is still inside (sqrt(n) of B4).
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto e = AircraftSetEstimator::start_set(report_of(x, 0.0), b, 1.0, std::nullopt);
  for (int k = 0; k < 200; ++k) {
    StateVector<double> y = x;
    y(kP) += u(rng) * std::sqrt(b.gyro(0, 0)), y(kV) += u(rng) * std::sqrt(b.air_data(0, 0));
    y(kPsi) += u(rng) * std::sqrt(b.attitude(2, 2)), y(kH) += u(rng) * std::sqrt(b.baro(0, 0));
    EXPECT_TRUE(e->contains(y));
  }
}

TEST(StartSet, NeedsEveryDirectSensorAFixOfTheReportsTimeAndFiniteReadings) {
  const StateVector<double> x = some_state();
  const sim::SensorErrorBounds b = default_bounded_sensor_errors();
  sim::SensorSample s = report_of(x, 0.0);
  s.valid_mask &= ~sim::kSensorAttitude;
  EXPECT_FALSE(AircraftSetEstimator::start_set(s, b, 1.0, std::nullopt));
  s = report_of(x, 0.0);
  s.gps_time_s = s.time_s - 0.1;  // a fix of another time
  EXPECT_FALSE(AircraftSetEstimator::start_set(s, b, 1.0, std::nullopt));
  s = report_of(x, 0.0);
  s.baro_altitude_m = std::nan("");
  EXPECT_FALSE(AircraftSetEstimator::start_set(s, b, 1.0, std::nullopt));
}

TEST(StartSet, ARestartKeepsTheHeadingsTurnCount) {
  const StateVector<double> x = some_state();
  const auto e = AircraftSetEstimator::start_set(report_of(x, 0.0), default_bounded_sensor_errors(), 1.0,
                                                 x(kPsi) + 4.0 * std::numbers::pi + 0.1);
  ASSERT_TRUE(e.has_value());
  EXPECT_NEAR(e->center(kPsi), x(kPsi) + 4.0 * std::numbers::pi, 1e-9);
}

TEST(AircraftSetEstimator, StartsThenFailsWithoutAnAppliedInputAndStartsAgain) {
  const AircraftSetEstimatorConfig config;
  AircraftSetEstimator est(config);
  const StateVector<double> x = some_state();
  SetStep s = est.step(1'000'000'000, report_of(x, 0.2, 1.0));
  EXPECT_TRUE(s.published);
  EXPECT_FALSE(s.invalid);
  EXPECT_TRUE(est.set().contains(x));
  s = est.step(1'050'000'000, report_of(x, 0.2, 1.05));  // no applied input known
  EXPECT_TRUE(s.invalid);
  ASSERT_EQ(s.anomalies.size(), 1u);
  EXPECT_NE(s.anomalies[0].find("no applied input received yet"), std::string::npos);
  EXPECT_EQ(est.counts().steps_without_input, 1);
  EXPECT_EQ(est.counts().failed_steps, 1);
  s = est.step(1'100'000'000, report_of(x, 0.2, 1.1));  // the restart
  EXPECT_TRUE(s.published);
  EXPECT_FALSE(s.invalid);
  EXPECT_EQ(est.counts().restarts, 1);
}

TEST(AircraftSetEstimator, PredictsAndUpdatesWithThePlantsInputs) {
  AircraftSetEstimatorConfig c;
  c.rk4_substeps = 5;
  AircraftSetEstimator est(c);
  TrimRequest req;
  req.altitude_m = 110.0;
  const TrimResult trim = aircraft::trim(AircraftParams{}, req);
  ASSERT_TRUE(trim.converged());
  StateVector<double> x = trim.state;
  est.step(0, report_of(x, 0.3, 0.0));
  // The plant: one RK4 step per 0.01 s with the trim input, stamped at each step's start.
  for (int k = 0; k < 5; ++k) {
    est.add_applied_input(k * 10'000'000, trim.input);
    x = rk4_step(x, trim.input, Eigen::Vector3d::Zero().eval(), AircraftParams{}, 0.01);
  }
  est.add_applied_input(50'000'000, trim.input);
  const SetStep s = est.step(50'000'000, report_of(x, -0.3, 0.05));
  EXPECT_TRUE(s.published);
  EXPECT_FALSE(s.inexact_input);
  EXPECT_FALSE(s.invalid);
  EXPECT_TRUE(est.set().contains(x));
  EXPECT_EQ(est.counts().updates, 1);
}

TEST(AircraftSetEstimatorConfig, TheDirectSensorsMustBeUsed) {
  AircraftSetEstimatorConfig c;
  std::vector<std::string> errors;
  auto report = [&](const std::string& key, const std::string& expected, const std::string&) {
    errors.push_back(key + ": " + expected);
  };
  c.check(report);
  EXPECT_TRUE(errors.empty());
  c.use[4] = false;  // GPS
  c.check(report);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].rfind("sensors: ", 0), 0u);
  c.use[4] = true;
  c.use[1] = false;  // the accelerometer is not needed for the first set
  EXPECT_EQ(c.use_mask() & sim::kSensorAccel, 0u);
  errors.clear();
  c.check(report);
  EXPECT_TRUE(errors.empty());
}

}  // namespace
}  // namespace ocp::esmf
