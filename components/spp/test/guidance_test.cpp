// Tests of the guidance between plans (guidance.hpp): the run-through leg, the advance of the
// active way point, terminal guidance's geometry and its limits, the wind estimate, the ground
// turn radius and the go-around.
#include "guidance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace ocp::spp {
namespace {

UavState uav_at(Vec2 p, double heading_rad, double speed_mps = 25.0) {
  UavState u;
  u.position_ne_m = p;
  u.heading_rad = heading_rad;
  u.speed_mps = speed_mps;
  return u;
}

TEST(Guidance, OverGroundUsesTheGpsVelocityAboveOneMetrePerSecond) {
  const UavState a = uav_over_ground(Vec2(1, 2), 100.0, 0.3, 25.0, Vec2(0.0, 20.0));
  EXPECT_NEAR(a.heading_rad, std::numbers::pi / 2, 1e-12);
  EXPECT_EQ(a.speed_mps, 20.0);
  const UavState b = uav_over_ground(Vec2(1, 2), 100.0, 0.3, 25.0, Vec2(0.5, 0.5));
  EXPECT_EQ(b.heading_rad, 0.3);
  EXPECT_EQ(b.speed_mps, 25.0);
  const UavState c = uav_over_ground(Vec2(1, 2), 100.0, 0.3, 25.0, std::nullopt);
  EXPECT_EQ(c.altitude_m, 100.0);
  EXPECT_EQ(c.speed_mps, 25.0);
}

TEST(Guidance, RunThroughExtendsTheLastLegOnItsLine) {
  std::vector<Waypoint> w{{Vec2(0, 0), 0.0, 25.0}, {Vec2(100, 100), 5.0, 20.0}};
  run_through(w, 300.0);
  ASSERT_EQ(w.size(), 3u);
  EXPECT_NEAR((w[2].position_ne_m - Vec2(100, 100)).norm(), 300.0, 1e-9);
  EXPECT_NEAR(w[2].position_ne_m.x(), w[2].position_ne_m.y(), 1e-9);  // on the 45 deg line
  EXPECT_NEAR(w[2].t_s, 5.0 + 300.0 / 20.0, 1e-12);
  std::vector<Waypoint> one{{Vec2(0, 0), 0.0, 25.0}};
  run_through(one, 300.0);
  EXPECT_EQ(one.size(), 1u);
}

TEST(Guidance, TheActiveWaypointAdvancesWhenReachedOrPassedAlongItsLeg) {
  const std::vector<Waypoint> w{{Vec2(0, 0)}, {Vec2(100, 0)}, {Vec2(200, 0)}, {Vec2(300, 0)}};
  EXPECT_EQ(advance_waypoint(w, 1, Vec2(50, 0), 15.0), 1u);
  EXPECT_EQ(advance_waypoint(w, 1, Vec2(90, 5), 15.0), 2u);    // within 15 m of (100, 0)
  EXPECT_EQ(advance_waypoint(w, 1, Vec2(150, 40), 15.0), 2u);  // passed along the leg
  EXPECT_EQ(advance_waypoint(w, 1, Vec2(250, 0), 15.0), 3u);   // two at once
  EXPECT_EQ(advance_waypoint(w, 3, Vec2(400, 0), 15.0), 3u);   // the last stays active
}

TEST(Guidance, TerminalLegsAimAtTheInterceptPointAndRunThroughIt) {
  // Head on: the target 300 m ahead closing at 15 m/s; UAV at 25 m/s: intercept after 7.5 s.
  const UavState u = uav_at(Vec2(0, 0), 0.0);
  const auto legs = terminal_waypoints(u, Vec2(300, 0), Vec2(-15, 0), 10.0, {}, TerminalOptions{});
  ASSERT_TRUE(legs.has_value());
  ASSERT_EQ(legs->size(), 3u);
  EXPECT_NEAR(((*legs)[1].position_ne_m - Vec2(187.5, 0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((*legs)[1].t_s, 17.5, 1e-9);
  EXPECT_NEAR(((*legs)[2].position_ne_m - Vec2(487.5, 0)).norm(), 0.0, 1e-9);
  EXPECT_EQ((*legs)[0].position_ne_m, u.position_ne_m);
}

TEST(Guidance, NoTerminalLegsOutOfRangeBehindInsideTheTurnCircleOrThroughAnObstacle) {
  const TerminalOptions o;
  const UavState u = uav_at(Vec2(0, 0), 0.0);
  EXPECT_FALSE(terminal_waypoints(u, Vec2(500, 0), Vec2(-15, 0), 0.0, {}, o));   // beyond 400 m
  EXPECT_FALSE(terminal_waypoints(u, Vec2(-200, 0), Vec2(15, 0), 0.0, {}, o));   // behind
  EXPECT_FALSE(terminal_waypoints(u, Vec2(60, 90), Vec2(0, 0), 0.0, {}, o));     // inside R_min
  TerminalOptions off = o;
  off.range_m = 0.0;
  EXPECT_FALSE(terminal_waypoints(u, Vec2(300, 0), Vec2(-15, 0), 0.0, {}, off));
  Obstacle block;
  block.center_ne_m = Vec2(100, 0);
  block.radius_m = 20.0;
  const std::vector<Obstacle> obstacles{block};
  EXPECT_FALSE(terminal_waypoints(u, Vec2(300, 0), Vec2(-15, 0), 0.0, obstacles, o));
  block.center_ne_m = Vec2(100, 200);  // well clear of the line
  const std::vector<Obstacle> clear{block};
  EXPECT_TRUE(terminal_waypoints(u, Vec2(300, 0), Vec2(-15, 0), 0.0, clear, o));
}

TEST(Guidance, TheAimGainScalesTheInterceptsOffsetFromTheCourseLine) {
  // The target 300 m ahead, 30 m to the right, closing head on: the intercept lies 18.75 m
  // right of the course line (the target's offset carried with it); gain 2 aims at 37.5 m.
  const UavState u = uav_at(Vec2(0, 0), 0.0);
  TerminalOptions o;
  const auto one = terminal_waypoints(u, Vec2(300, 30), Vec2(-15, 0), 0.0, {}, o);
  o.aim_gain = 2.0;
  const auto two = terminal_waypoints(u, Vec2(300, 30), Vec2(-15, 0), 0.0, {}, o);
  ASSERT_TRUE(one && two);
  const Vec2 intercept = (*one)[1].position_ne_m;
  EXPECT_NEAR(intercept.y(), 30.0, 1e-9);  // the target's east does not change
  EXPECT_NEAR((*two)[1].position_ne_m.x(), intercept.x(), 1e-9);
  EXPECT_NEAR((*two)[1].position_ne_m.y(), 2.0 * intercept.y(), 1e-9);
  // On the course line the gain changes nothing.
  const auto ahead = terminal_waypoints(u, Vec2(300, 0), Vec2(-15, 0), 0.0, {}, o);
  ASSERT_TRUE(ahead);
  EXPECT_NEAR((*ahead)[1].position_ne_m.y(), 0.0, 1e-12);
}

TEST(Guidance, TheWindEstimateIsGroundVelocityMinusAirVelocityLowPassed) {
  WindEstimate w(10.0);
  // Heading north at 25 m/s air-relative, 20 m/s north and 5 m/s east over ground: wind (-5, 5).
  w.update(0.1, Vec2(20, 5), 0.0, 25.0);
  EXPECT_NEAR((w.wind_ne_mps() - Vec2(-5, 5)).norm(), 0.0, 1e-12);  // the first sample as it is
  // A step to calm: after one time constant (100 steps of 0.1 s) about e^-1 of it is left.
  for (int i = 0; i < 100; ++i) w.update(0.1, Vec2(25, 0), 0.0, 25.0);
  EXPECT_NEAR(w.wind_ne_mps().norm(), std::sqrt(50.0) * std::pow(0.99, 100), 1e-9);
  w.update(0.1, Vec2(std::nan(""), 0), 0.0, 25.0);  // a bad sample is left out
  EXPECT_TRUE(w.wind_ne_mps().allFinite());
}

TEST(Guidance, TheGroundTurnRadiusGrowsWithTheSquareOfTheGroundSpeedRatio) {
  EXPECT_DOUBLE_EQ(ground_turn_radius_m(110.0, 25.0, 0.0), 110.0);
  EXPECT_NEAR(ground_turn_radius_m(110.0, 25.0, 8.0), 110.0 * (33.0 / 25.0) * (33.0 / 25.0), 1e-9);
  EXPECT_DOUBLE_EQ(ground_turn_radius_m(110.0, 0.0, 8.0), 110.0);  // no airspeed yet
}

TEST(Guidance, AfterAPassTheGoAroundOpensTheRangeSidewaysThenHandsBack) {
  // Head-on pass: the UAV flies north at 25 m/s, the target south at 15 m/s, just passed 50 m
  // behind it, 10 m to its left (west).
  GoAround g;
  const Vec2 vt(-15, 0);
  UavState u = uav_at(Vec2(0, 0), 0.0);
  EXPECT_FALSE(g.update(u, Vec2(600, -10), vt, 400.0, std::numbers::pi / 3));  // ahead: nothing
  EXPECT_TRUE(g.update(u, Vec2(-50, -10), vt, 400.0, std::numbers::pi / 3));
  EXPECT_EQ(g.count(), 1);
  // The UAV is east of the target's southbound track (on its left): the go-around keeps pace
  // with the target along its course and opens the range eastwards.
  const Vec2 d = g.direction(u, vt);
  EXPECT_NEAR(d.norm(), 1.0, 1e-12);
  EXPECT_NEAR(d.dot(vt.normalized()) * u.speed_mps, 15.0, 1e-9);  // pace along the target's course
  EXPECT_GT(d.y(), 0.0);                                           // away from it: east
  const auto w = go_around_waypoints(u, d, 400.0, 3.0);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_NEAR((w[1].position_ne_m - w[0].position_ne_m).norm(), 400.0, 1e-9);
  // Still near: active; 400 m away: hands back, and stays out until the target was ahead.
  EXPECT_TRUE(g.update(u, Vec2(-200, -10), vt, 400.0, std::numbers::pi / 3));
  EXPECT_FALSE(g.update(u, Vec2(-450, -10), vt, 400.0, std::numbers::pi / 3));
  u.heading_rad = std::numbers::pi / 2;  // turning back: the target behind-right, near
  EXPECT_FALSE(g.update(u, Vec2(-100, -300), vt, 400.0, std::numbers::pi / 3));
  u.heading_rad = std::numbers::pi;  // turned: the target ahead re-arms it
  EXPECT_FALSE(g.update(u, Vec2(-300, 0), vt, 400.0, std::numbers::pi / 3));
  EXPECT_TRUE(g.update(u, Vec2(100, 0), vt, 400.0, std::numbers::pi / 3));  // passed again
  EXPECT_EQ(g.count(), 2);
  GoAround off;
  EXPECT_FALSE(off.update(u, Vec2(100, 0), vt, 0.0, std::numbers::pi / 3));  // range 0: off
}

}  // namespace
}  // namespace ocp::spp
