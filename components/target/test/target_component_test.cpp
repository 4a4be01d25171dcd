// ocp.target.Target through the component harness, and its configuration (TargetConfig).
#include "sim/target/target.hpp"

#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/target_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/testing/harness.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace ocp::sim {
namespace {

using testing::Harness;

TEST(TargetConfig, CourseAndBearingSigmaInDegreesBecomeRadians) {
  TargetConfig c;
  c.speed_mps = 10.0;
  c.course_deg = 90.0;
  c.sigma_bearing_deg = 2.0;
  const TargetParams p = c.trajectory();
  EXPECT_NEAR(p.initial_velocity_ne_mps.x(), 0.0, 1e-12);
  EXPECT_NEAR(p.initial_velocity_ne_mps.y(), 10.0, 1e-12);
  const RangeBearingSensorParams s = c.sensor(10.0);
  EXPECT_EQ(s.rate_hz, 10.0);
  EXPECT_EQ(s.noise.sigma(1), 2.0 * std::numbers::pi / 180.0);
}

TEST(TargetComponent, MeasuresRangeAndBearingFromTheUavAndMovesOnCommand) {
  Harness h("ocp.target.Target",
            "params: {initial: {north_m: 1000, east_m: 0, speed_mps: 0}, sigma_range_m: 0, sigma_bearing_deg: 0}\n"
            "tasks: {step: {rate_hz: 10}}");
  msg::VehicleState uav;
  uav.h_m(100.0);
  h.send("uav", uav);
  h.run_for(0.3);
  const auto m = h.last<msg::TargetMeasurement>("measurement");
  EXPECT_NEAR(m.range_m(), 1000.0, 1e-6);
  EXPECT_NEAR(m.bearing_rad(), 0.0, 1e-9);
  msg::GroundCommand g;
  g.command(msg::kCmdMoveTarget);
  g.args({0.0, 500.0, NAN, NAN, 0, 0, 0, 0});
  h.send("ground", g);
  h.run_for(0.2);
  const auto truth = h.last<msg::TargetState>("truth");
  EXPECT_NEAR(truth.position_m()[1], 500.0, 1e-9);
  EXPECT_NEAR(h.last<msg::TargetMeasurement>("measurement").bearing_rad(), M_PI / 2, 1e-9);
}

TEST(TargetComponent, MovesOutOfTimeOrderAreReportedAtTheTable) {
  const auto d = Harness::diagnose("ocp.target.Target", "params: {moves: [{at_s: 5, v_north_mps: 1, v_east_mps: 0}, {at_s: 2, north_m: 0, east_m: 0}]}");
  ASSERT_FALSE(d.empty());
  EXPECT_EQ(d[0].key, "components.dut.params.moves");
  EXPECT_EQ(d[0].expected, "moves in time order");
  EXPECT_EQ(d[0].loc.line, 1);
  EXPECT_EQ(d[0].loc.column, 17);  // the list after "moves: "
}

TEST(TargetComponent, AMoveNeedsBothCoordinates) {
  std::string all;
  for (const auto& d : Harness::diagnose("ocp.target.Target", "params: {moves: [{at_s: 1, north_m: 5}]}"))
    all += d.str() + "\n";
  EXPECT_NE(all.find("params.moves[0].north_m: expected north_m and east_m together, found only one of them"), std::string::npos) << all;
}

}  // namespace
}  // namespace ocp::sim
