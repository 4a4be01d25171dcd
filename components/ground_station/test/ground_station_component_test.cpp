// ocp.ground_station.GroundStation through the component harness: the timeline's commands at
// their times, the obstacle set they build, the end of the mission, located row errors.
#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/testing/harness.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace ocp::gs {
namespace {

using testing::Harness;

TEST(GroundStationComponent, IssuesTheTimelineAndKeepsTheObstacleSet) {
  Harness h("ocp.ground_station.GroundStation",
            "params:\n"
            "  timeline:\n"
            "    - {at_s: 0.2, command: popup_obstacle, north_m: 300, east_m: 40, radius_m: 30}\n"
            "    - {at_s: 0.5, command: remove_obstacle, id: 1}\n"
            "    - {at_s: 0.7, command: end_mission}\n"
            "tasks: {step: {rate_hz: 10}}");
  h.run_for(0.4);
  const auto cmds = h.published<msg::GroundCommand>("commands");
  ASSERT_EQ(cmds.size(), 1u);
  EXPECT_EQ(cmds[0].command(), msg::kCmdPopupObstacle);
  EXPECT_EQ(cmds[0].header().stamp_ns(), 200'000'000);
  const auto obstacles = h.last<msg::Obstacles>("obstacles");
  ASSERT_EQ(obstacles.obstacles().size(), 1u);
  EXPECT_EQ(obstacles.obstacles()[0].radius_m(), 30.0);
  EXPECT_EQ(obstacles.obstacles()[0].center_m()[0], 300.0);
  h.run_for(0.2);
  EXPECT_TRUE(h.last<msg::Obstacles>("obstacles").obstacles().empty());
  EXPECT_TRUE(h.stop_request().empty());
  h.run_for(0.2);
  EXPECT_NE(h.stop_request().find("end of the mission timeline"), std::string::npos);
  EXPECT_EQ(h.counter("commands_issued"), 3);
}

TEST(GroundStationComponent, AnObstacleAheadOfTheUavWaitsForItsTelemetry) {
  Harness h("ocp.ground_station.GroundStation",
            "params: {timeline: [{at_s: 0, command: popup_obstacle, distance_ahead_m: 200, radius_m: 20}]}");
  h.run_for(0.3);
  EXPECT_TRUE(h.published<msg::GroundCommand>("commands").empty());
  EXPECT_TRUE(h.degraded());  // says it waits
  msg::VehicleState s;
  s.x_m(10.0);
  s.y_m(0.0);
  s.psi_rad(M_PI / 2);  // heading east
  h.send("uav", s);
  h.run_for(0.2);
  const auto cmds = h.published<msg::GroundCommand>("commands");
  ASSERT_EQ(cmds.size(), 1u);
  EXPECT_NEAR(cmds[0].args()[0], 10.0, 1e-9);   // north
  EXPECT_NEAR(cmds[0].args()[1], 200.0, 1e-9);  // 200 m east
}

TEST(GroundStationComponent, ABadRowIsReportedWithItsKey) {
  std::string all;
  for (const auto& d : Harness::diagnose("ocp.ground_station.GroundStation",
                                         "params: {timeline: [{at_s: 1, command: stop_component}, {at_s: 2, command: fly}]}"))
    all += d.str() + "\n";
  EXPECT_NE(all.find("params.timeline[0].target: expected a component instance name, found nothing"), std::string::npos) << all;
  EXPECT_NE(all.find("params.timeline[1].command: expected one of:"), std::string::npos) << all;
}

}  // namespace
}  // namespace ocp::gs
