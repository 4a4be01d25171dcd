// The three SR-SPF components through the component harness: each model's estimate message,
// its artefacts at the end of a run, and the tracker's origins.
#include "components/aircraft_io/aircraft_io.hpp"

#include <ocp/msg/estimation_traits.hpp>
#include <ocp/msg/target_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/testing/harness.hpp>

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace ocp::spf {
namespace {

using testing::Harness;

msg::SensorReport level_report(double t_s) {
  sim::SensorSample s;
  s.time_s = t_s;
  s.gps_time_s = t_s;
  s.valid_mask = sim::kSensorGyro | sim::kSensorAccel | sim::kSensorAirData | sim::kSensorBaro | sim::kSensorGps;
  s.gyro_radps.setZero();
  s.accel_mps2 << 0.0, 0.0, -9.8;
  s.airspeed_mps = 25.0, s.alpha_rad = 0.0645, s.beta_rad = 0.0;
  s.baro_altitude_m = 100.0;
  s.gps_position_m << 25.0 * t_s, 0.0, 100.0;
  s.gps_velocity_mps << 25.0, 0.0, 0.0;
  s.attitude_rad.setZero();
  return aircraft_io::to_report(s, s.valid_mask);
}

msg::ControlSurfaces trim() {
  msg::ControlSurfaces u;
  u.thrust_n(10.76);
  u.elevator_rad(0.0049);
  return u;
}

void feed(Harness& h, int reports) {
  for (int k = 0; k < reports; ++k) {
    const TimeNs t = k * 50'000'000;
    h.send("surfaces", trim(), t);
    h.send("sensors", level_report(to_seconds(t)), t);
  }
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(AircraftAeroComponent, EstimatesTheStatesAndThe22DerivativesFromTheReports) {
  Harness h("ocp.sr_spf.AircraftAero", "tasks: {step: {rate_hz: 20}}");
  feed(h, 10);
  h.run_until(0.51);
  const auto e = h.last<msg::StateEstimate>("estimate");
  EXPECT_EQ(e.model(), msg::kModelAircraftAero);
  EXPECT_EQ(e.dim(), 34);
  EXPECT_EQ(e.mean().size(), 34u);
  EXPECT_EQ(e.sqrt_covariance().size(), 34u * 35u / 2u);
  EXPECT_EQ(e.innovation_dim(), 16);
  EXPECT_GT(e.nis(), 0.0);
  EXPECT_EQ(h.counter("steps"), 9);  // the first report starts the filter
  EXPECT_EQ(h.counter("updates"), 9);
}

TEST(TwoStepComponent, WritesTheHistoryAndTheFittedTableAtTheEnd) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("ocp_two_step_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  {
    Harness h("ocp.sr_spf.TwoStep", "", {.output_dir = dir.string()});
    feed(h, 10);
    h.run_until(0.51);
    const auto e = h.last<msg::StateEstimate>("estimate");
    EXPECT_EQ(e.model(), msg::kModelAircraftCoeffs);
    EXPECT_EQ(e.dim(), 18);
    h.stop();
  }
  const std::string history = slurp(dir / "dut.history.csv");
  EXPECT_EQ(history.rfind("t_s,C_D,C_D_sigma", 0), 0u) << history.substr(0, 80);
  EXPECT_EQ(std::count(history.begin(), history.end(), '\n'), 10);  // header + 9 steps
  const std::string table = slurp(dir / "dut.derivatives.md");
  EXPECT_NE(table.find("| derivative | two-step | 2 SE |"), std::string::npos) << table;
  EXPECT_NE(table.find("| C_L_q |"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(AircraftAeroComponent, ABadKnownParameterIsAConfigurationError) {
  const auto d = Harness::diagnose("ocp.sr_spf.AircraftAero", "params: {known: {mass_kg: -1}}");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].expected, "parameters the estimation model accepts");
  EXPECT_NE(d[0].found.find("mass_kg"), std::string::npos);
}

msg::TargetMeasurement range_bearing(double range_m, double bearing_rad, double uav_north_m) {
  msg::TargetMeasurement z;
  z.range_m(range_m);
  z.bearing_rad(bearing_rad);
  z.uav_position_m({uav_north_m, 0.0, 100.0});
  return z;
}

TEST(TargetTrackerComponent, TracksFromTheMessagesOriginAndPublishesTheTrackAtTheStamp) {
  Harness h("ocp.sr_spf.TargetTracker", "params: {origin: measurement}");
  for (int k = 0; k < 10; ++k) h.send("target_measurement", range_bearing(1000.0, 0.0, 0.0), k * 100'000'000);
  h.run_until(1.05);
  const auto t = h.last<msg::TargetEstimate>("target");
  EXPECT_EQ(t.target_id(), 1u);
  EXPECT_NEAR(t.position_m()[0], 1000.0, 5.0);
  EXPECT_NEAR(t.position_m()[1], 0.0, 5.0);
  EXPECT_EQ(h.counter("steps"), 10);
  EXPECT_EQ(h.counter("measurements_without_origin"), 0);
}

TEST(TargetTrackerComponent, WithoutAGpsFixANavigationOriginMeasurementIsSkippedAndCounted) {
  Harness h("ocp.sr_spf.TargetTracker");
  h.send("target_measurement", range_bearing(1000.0, 0.0, 0.0), 0);
  h.run_until(0.15);
  EXPECT_EQ(h.counter("measurements_without_origin"), 1);
  EXPECT_TRUE(h.published<msg::TargetEstimate>("target").empty());
  EXPECT_TRUE(h.degraded());
  h.send("sensors", level_report(0.2), 200'000'000);
  h.send("target_measurement", range_bearing(1000.0, 0.0, 0.0), 250'000'000);
  h.run_until(0.35);
  EXPECT_EQ(h.counter("steps"), 1);
  EXPECT_FALSE(h.published<msg::TargetEstimate>("target").empty());
}

}  // namespace
}  // namespace ocp::spf
