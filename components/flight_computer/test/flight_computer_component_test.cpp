// ocp.flight_computer.FlightComputer through the component harness, and its flight plan
// configuration (FlightPlanConfig).
#include "flight_computer.hpp"

#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/testing/harness.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace ocp::fc {
namespace {

using testing::Harness;

msg::VehicleState level_flight(double north_m, double east_m, double psi_rad) {
  msg::VehicleState s;
  s.airspeed_mps(25.0);
  s.alpha_rad(0.0645);
  s.theta_rad(0.0645);
  s.psi_rad(psi_rad);
  s.x_m(north_m);
  s.y_m(east_m);
  s.h_m(100.0);
  return s;
}

TEST(FlightPlanConfig, WaypointRowsTakeThePlansAltitudeAndAirspeedUnlessGiven) {
  FlightPlanConfig c;
  c.altitude_m = 120.0;
  c.airspeed_mps = 22.0;
  c.loop = true;
  c.waypoints.push_back({100.0, 0.0, std::nullopt, std::nullopt});
  c.waypoints.push_back({0.0, 100.0, 80.0, 30.0});
  const WaypointPlan p = c.plan();
  ASSERT_EQ(p.waypoints.size(), 2u);
  EXPECT_TRUE(p.loop);
  EXPECT_EQ(p.waypoints[0].altitude_m, 120.0);
  EXPECT_EQ(p.waypoints[0].airspeed_mps, 22.0);
  EXPECT_EQ(p.waypoints[1].altitude_m, 80.0);
  EXPECT_EQ(p.waypoints[1].airspeed_mps, 30.0);
}

TEST(FlightComputerComponent, FlysTheConfiguredOrbitAndReportsTheMode) {
  Harness h("ocp.flight_computer.FlightComputer",
            "params: {mode: orbit, altitude_m: 100, pattern: {radius_m: 200, center_north_m: 300}}\n"
            "tasks: {control: {rate_hz: 50}}");
  h.send("state", level_flight(0.0, 0.0, 0.0));
  h.run_for(0.2);
  const auto status = h.last<msg::AutopilotStatus>("status");
  EXPECT_EQ(status.mode(), msg::kApModeOrbit);
  EXPECT_EQ(h.counter("nav_invalid_steps"), 0);
  const auto s = h.last<msg::ControlSurfaces>("surfaces");
  EXPECT_TRUE(std::isfinite(s.thrust_n()));
  EXPECT_LE(std::abs(s.aileron_rad()), FlightComputerParams{}.aileron_limit_rad);
}

TEST(FlightComputerComponent, AStaleStateIsInvalidNavigationAndHoldsTheMode) {
  Harness h("ocp.flight_computer.FlightComputer", "params: {mode: bow_tie}");
  h.send("state", level_flight(0.0, 0.0, 0.0));
  h.run_for(0.5);  // max_age_s 0.2: stale from t = 0.2 s on
  EXPECT_GT(h.counter("nav_invalid_steps"), 0);
  EXPECT_EQ(h.last<msg::AutopilotStatus>("status").mode(), msg::kApModeHold);
  EXPECT_NE(h.last<msg::AutopilotStatus>("status").flags() & msg::kApNavInvalid, 0u);
}

TEST(FlightComputerComponent, ExternalWaypointsSetTheCourseInExternalMode) {
  Harness h("ocp.flight_computer.FlightComputer", "params: {mode: external, airspeed_mps: 25}");
  msg::Waypoints w;
  msg::Waypoint a;
  a.position_m({500.0, 500.0, 110.0});
  a.airspeed_mps(25.0);
  w.waypoints().push_back(a);
  h.send("state", level_flight(0.0, 0.0, 0.0));
  h.send("waypoints", w);
  h.run_for(0.1);
  const auto status = h.last<msg::AutopilotStatus>("status");
  EXPECT_EQ(status.mode(), msg::kApModeExternal);
  EXPECT_NEAR(status.course_command_rad(), M_PI / 4, 0.35);  // towards the north-east way point
  EXPECT_EQ(h.counter("rejected_commands"), 0);
}

TEST(FlightComputerComponent, ModeWaypointsNeedsAListAndGainsAreChecked) {
  std::string all;
  for (const auto& d : Harness::diagnose("ocp.flight_computer.FlightComputer",
                                         "params: {mode: waypoints, autopilot: {pitch_kp: -1}}"))
    all += d.str() + "\n";
  EXPECT_NE(all.find("params.waypoints: expected a way-point list for mode waypoints, found nothing"), std::string::npos) << all;
  EXPECT_NE(all.find("params.autopilot.pitch_kp: expected a number >= 0, found '-1'"), std::string::npos) << all;
}

}  // namespace
}  // namespace ocp::fc
