// ocp.sr_esmf.SrEsmf through the component harness: the set message of each report, the status
// bits, the health counters, configuration errors.
#include "aircraft_set_estimator.hpp"

#include "components/aircraft_io/aircraft_io.hpp"

#include <ocp/msg/estimation_traits.hpp>
#include <ocp/testing/harness.hpp>

#include <gtest/gtest.h>

#include <string>

namespace ocp::esmf {
namespace {

using namespace ocp::aircraft;
using testing::Harness;

msg::SensorReport report_at(TimeNs stamp) {
  StateVector<double> x;
  x << 25.0, 0.06, 0.0, 0.06, 0.0, 0.0, 0.0, 0.5, 0.0, 10.0, 20.0, 100.0;
  sim::SensorSample s;
  s.time_s = to_seconds(stamp);
  s.gps_time_s = s.time_s;
  s.valid_mask = kDirectSensors;
  s.gyro_radps = Eigen::Vector3d(x(kP), x(kQ), x(kR));
  s.airspeed_mps = x(kV), s.alpha_rad = x(kAlpha), s.beta_rad = x(kBeta);
  s.attitude_rad = Eigen::Vector3d(x(kPhi), x(kTheta), x(kPsi));
  s.gps_position_m = Eigen::Vector3d(x(kX), x(kY), x(kH));
  s.gps_velocity_mps = Eigen::Vector3d(25.0 * std::cos(0.5), 25.0 * std::sin(0.5), 0.0);
  s.baro_altitude_m = x(kH);
  msg::SensorReport r = aircraft_io::to_report(s, s.valid_mask);
  return r;
}

TEST(SrEsmfComponent, TheFirstReportGivesASetThenAReportWithoutInputsAnInvalidOne) {
  Harness h("ocp.sr_esmf.SrEsmf", "tasks: {step: {rate_hz: 20}}");
  h.send("sensors", report_at(0), 0);
  h.run_for(0.1);
  auto sets = h.published<msg::EllipsoidalSet>("set");
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_EQ(sets[0].state_time_ns(), 0);
  EXPECT_EQ(sets[0].status(), 0u);
  EXPECT_EQ(sets[0].dim(), kAircraftStateDim);
  EXPECT_EQ(sets[0].center()[kH], 100.0);
  EXPECT_EQ(sets[0].sqrt_shape().size(), static_cast<std::size_t>(kAircraftStateDim * (kAircraftStateDim + 1) / 2));
  h.send("sensors", report_at(50'000'000), 50'000'000);
  h.run_for(0.1);
  sets = h.published<msg::EllipsoidalSet>("set");
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_EQ(sets[1].status(), msg::kSetInvalid);
  EXPECT_EQ(h.counter("failed_steps"), 1);
  EXPECT_EQ(h.counter("steps_without_input"), 1);
  EXPECT_TRUE(h.degraded());
}

TEST(SrEsmfComponent, AppliedInputsCarryTheSetToTheNextReport) {
  Harness h("ocp.sr_esmf.SrEsmf", "tasks: {step: {rate_hz: 20}}\nparams: {rk4_substeps: 5}");
  msg::ControlSurfaces u;
  u.thrust_n(10.8);
  u.elevator_rad(0.005);
  h.send("sensors", report_at(0), 0);
  for (int k = 0; k <= 5; ++k) h.send("surfaces", u, k * 10'000'000);
  h.send("sensors", report_at(50'000'000), 50'000'000);
  h.run_until(0.11);  // the step task at t = 0.05 s and 0.1 s
  const auto sets = h.published<msg::EllipsoidalSet>("set");
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_EQ(sets[1].state_time_ns(), 50'000'000);
  EXPECT_EQ(sets[1].status() & (msg::kSetInvalid | msg::kSetInexactInput), 0u);
  EXPECT_EQ(h.counter("steps"), 1);
}

TEST(SrEsmfComponent, ConfigurationErrorsNameTheKey) {
  std::string all;
  for (const auto& d : Harness::diagnose("ocp.sr_esmf.SrEsmf",
                                         "params: {sensors: {gps: {use: false}}, parameter_choice: fixed}"))
    all += d.str() + "\n";
  EXPECT_NE(all.find("params.sensors: expected gyro, air_data, baro, gps and attitude in use"), std::string::npos) << all;
  EXPECT_NE(all.find("params.parameter_choice: expected one of: trace, volume, found 'fixed'"), std::string::npos) << all;
}

}  // namespace
}  // namespace ocp::esmf
