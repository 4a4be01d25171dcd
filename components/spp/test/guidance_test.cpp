// Tests of the guidance between plans (guidance.hpp): the run-through leg, the advance of the
// active way point, terminal guidance's geometry and its limits.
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

}  // namespace
}  // namespace ocp::spp
