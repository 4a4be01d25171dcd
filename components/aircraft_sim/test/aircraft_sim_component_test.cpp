// ocp.aircraft_sim.Aircraft through the component harness, and the descriptor configuration of
// its core (AircraftSimConfig: presets, tables, the report rate).
#include "aircraft_sim.hpp"

#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/testing/harness.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace ocp::sim {
namespace {

using testing::Harness;

std::string all_diagnostics(const std::vector<Diagnostic>& d) {
  std::string s;
  for (const auto& x : d) s += x.str() + "\n";
  return s;
}

TEST(AircraftSimConfig, PresetsSetTheDefaultsOfWhatTheyCover) {
  AircraftSimConfig c;
  c.turbulence = AircraftSimConfig::Turbulence::kModerate;
  c.sensors_bounded = true;
  c.sensor_bounded[3] = false;  // baro
  AircraftSimParams p = c.resolve(0.01);
  EXPECT_EQ(p.dt_s, 0.01);
  EXPECT_EQ(p.wind.turbulence_w20_mps, w20_mps(TurbulenceSeverity::kModerate));
  EXPECT_TRUE(p.sensors.gyro.noise.bounded);
  EXPECT_TRUE(p.sensors.gps.position.bounded);
  EXPECT_TRUE(p.sensors.gps.velocity.bounded);
  EXPECT_FALSE(p.sensors.baro.noise.bounded);
  c.turbulence_w20_mps = 2.0;  // the explicit value wins over the preset
  EXPECT_EQ(c.resolve(0.01).wind.turbulence_w20_mps, 2.0);
  EXPECT_EQ(AircraftSimConfig{}.resolve(0.01).wind.turbulence_w20_mps, 0.0);
}

TEST(AircraftSimConfig, ReportRateMustDivideTheStepRate) {
  AircraftSimConfig c;
  EXPECT_EQ(c.steps_per_report(100.0), 5u);
  c.report_rate_hz = 30.0;
  EXPECT_EQ(c.steps_per_report(100.0), 0u);
  c.report_rate_hz = 200.0;
  EXPECT_EQ(c.steps_per_report(100.0), 0u);
}

TEST(AircraftSimComponent, PublishesTheTrimmedTruthEveryStepAndAReportEveryFifth) {
  Harness h("ocp.aircraft_sim.Aircraft",
            "params: {initial: {airspeed_mps: 25, altitude_m: 120, heading_deg: 90}}\n"
            "tasks: {step: {rate_hz: 100}}");
  h.run_for(0.1);
  const auto states = h.published<msg::VehicleState>("state");
  ASSERT_EQ(states.size(), 10u);
  EXPECT_NEAR(states[0].airspeed_mps(), 25.0, 1e-9);
  EXPECT_NEAR(states[0].h_m(), 120.0, 1e-9);
  EXPECT_NEAR(states[0].psi_rad(), M_PI / 2, 1e-9);
  EXPECT_GT(states[9].y_m(), 2.0);  // flying east at 25 m/s
  EXPECT_EQ(h.published<msg::SensorReport>("sensors").size(), 2u);
  EXPECT_EQ(h.published<msg::ControlSurfaces>("surfaces").size(), 10u);
  // No command yet: the actuators hold the trim and nothing is stale.
  EXPECT_EQ(h.counter("stale_commands"), 0);
  EXPECT_FALSE(h.degraded());
}

TEST(AircraftSimComponent, AGroundCommandFailsTheActuatorItNames) {
  Harness h("ocp.aircraft_sim.Aircraft");
  msg::GroundCommand g;
  g.command(msg::kCmdActuatorFailure);
  g.args()[0] = 2;  // aileron
  g.args()[1] = msg::kFailureStuck;
  g.args()[2] = 0.1;
  h.send("ground", g);
  h.run_for(0.5);
  EXPECT_EQ(h.counter("failures_injected"), 1);
  EXPECT_NEAR(h.last<msg::ControlSurfaces>("surfaces").aileron_rad(), 0.1, 1e-9);
  msg::GroundCommand bad = g;
  bad.args()[1] = 7;  // no such kind
  h.send("ground", bad);
  h.tick();
  EXPECT_EQ(h.counter("failures_injected"), 1);
  EXPECT_TRUE(h.degraded());
}

TEST(AircraftSimComponent, BadTablesAndRatesAreReportedWhereTheyAreWritten) {
  const auto d = Harness::diagnose("ocp.aircraft_sim.Aircraft",
                                   "params:\n"
                                   "  report_rate_hz: 30\n"
                                   "  failures: [{at_s: 1, channel: aileron, kind: effectiveness, value: 2}]\n"
                                   "  sensor_faults: [{sensor: baro, at_s: 1, until_s: 2, offset: [1, 2]}]\n"
                                   "  wind: {gusts: [{start_s: 1, duration_s: 2, length_m: 50, amplitude_ned_mps: [0, 1, 0]}]}\n");
  const std::string all = all_diagnostics(d);
  ASSERT_EQ(d.size(), 4u) << all;
  EXPECT_NE(all.find("params.report_rate_hz: expected a rate dividing the step rate"), std::string::npos) << all;
  EXPECT_NE(all.find("params.failures[0].value: expected an effectiveness in [0, 1]"), std::string::npos) << all;
  EXPECT_NE(all.find("params.sensor_faults[0].offset: expected 1 value(s) for baro, found 2 value(s)"), std::string::npos) << all;
  EXPECT_NE(all.find("params.wind.gusts[0].duration_s: expected exactly one of duration_s, length_m > 0"), std::string::npos) << all;
}

TEST(AircraftSimComponent, ATableRowTakesItsDefaultsAndCarriesIntoTheSimulator) {
  Harness h("ocp.aircraft_sim.Aircraft",
            "params: {failures: [{at_s: 0.05, channel: elevator, kind: stuck, value: -0.05}]}");
  h.run_for(0.3);
  EXPECT_NEAR(h.last<msg::ControlSurfaces>("surfaces").elevator_rad(), -0.05, 1e-9);
}

}  // namespace
}  // namespace ocp::sim
