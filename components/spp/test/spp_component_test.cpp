// ocp.spp.Spp through the component harness: a plan to the goal around an obstacle, way points
// that advance as the UAV flies, stale inputs, parameters.
#include <ocp/msg/estimation_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/testing/harness.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace ocp::spp {
namespace {

using testing::Harness;

msg::VehicleState uav(double north_m, double east_m) {
  msg::VehicleState s;
  s.airspeed_mps(25.0);
  s.x_m(north_m);
  s.y_m(east_m);
  s.h_m(100.0);
  return s;
}

TEST(SppComponent, PlansToTheGoalAroundAnObstacleAndPublishesWayPoints) {
  Harness h("ocp.spp.Spp", "params: {goal: {north_m: 1500, east_m: 0}, altitude_m: 120}\n"
                           "tasks: {plan: {rate_hz: 1}, guide: {rate_hz: 10}}");
  msg::Obstacles o;
  msg::Obstacle ob;
  ob.id(1);
  ob.center_m({700.0, 0.0});
  ob.radius_m(50.0);
  o.obstacles().push_back(ob);
  h.send("obstacles", o);
  h.send("state", uav(0.0, 0.0));
  h.run_for(0.05);
  EXPECT_EQ(h.counter("plans"), 1);
  EXPECT_EQ(h.counter("no_path"), 0);
  const auto path = h.last<msg::Path>("path");
  ASSERT_GT(path.points().size(), 10u);
  double clearance = 1e9;
  for (const auto& p : path.points())
    clearance = std::min(clearance, std::hypot(p.position_m()[0] - 700.0, p.position_m()[1]) - 50.0);
  EXPECT_GT(clearance, 5.0);  // the guard: radius + safety_margin_m
  const auto w = h.last<msg::Waypoints>("waypoints");
  ASSERT_GE(w.waypoints().size(), 3u);
  EXPECT_EQ(w.current(), 1);
  EXPECT_EQ(w.waypoints()[0].position_m()[2], 120.0);
  // Past the first leg's end: the guide task advances the active way point.
  const auto& next = w.waypoints()[1].position_m();
  h.send("state", uav(next[0], next[1]));
  h.run_for(0.2);
  EXPECT_GE(h.last<msg::Waypoints>("waypoints").current(), 2);
}

TEST(SppComponent, AStaleStateKeepsTheLastPlanAndSaysSo) {
  Harness h("ocp.spp.Spp", "params: {goal: {north_m: 1000}}");
  h.send("state", uav(0.0, 0.0));
  h.run_for(1.5);  // the state is 0.5 s old at most: stale at the second plan
  EXPECT_EQ(h.counter("plans"), 1);
  EXPECT_EQ(h.counter("stale_inputs"), 1);
  EXPECT_TRUE(h.degraded());
}

TEST(SppComponent, PursuitWaitsForATrackWithoutCountingItStale) {
  Harness h("ocp.spp.Spp", "params: {mode: pursuit}");
  h.send("state", uav(0.0, 0.0));
  h.run_for(0.3);
  EXPECT_EQ(h.counter("plans"), 0);
  EXPECT_EQ(h.counter("stale_inputs"), 0);
  msg::TargetEstimate t;
  t.position_m({600.0, 100.0});
  t.velocity_mps({-15.0, 0.0});
  h.send("target", t);
  h.run_until(0.9);
  h.send("state", uav(0.0, 0.0));
  h.run_until(1.01);  // the second plan, at t = 1 s
  EXPECT_EQ(h.counter("plans"), 1);
  EXPECT_FALSE(h.published<msg::Waypoints>("waypoints").empty());
}

TEST(SppComponent, PlannerOptionsAreValidated) {
  const auto d = Harness::diagnose("ocp.spp.Spp", "params: {min_turn_radius_m: 0.5, terminal_max_angle_deg: 200}");
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].key, "components.dut.params.min_turn_radius_m");
  EXPECT_EQ(d[1].key, "components.dut.params.terminal_max_angle_deg");
}

}  // namespace
}  // namespace ocp::spp
