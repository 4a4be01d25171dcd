// HIL over MAVLink (deployments/hil_waypoint_flight.yaml, hil_failsafe.yaml): the vehicle process
// (simulator, flight computer, MAVLink endpoint) and the payload process (bridge, SPP) share only
// MAVLink v2 over UDP loopback, in real time, launched as a user launches them. From each
// process's trace: the flight computer enters the external mode on the payload's request and
// flies the SPP's way points towards the goal; the payload's view of the vehicle (telemetry)
// follows the simulator's truth; with the bridge stopped the flight computer loiters 0.5 s after
// the last setpoint, and flies the way points again once the bridge is back.
#include "../ocp_core/test/test_util.hpp"
#include "exe_util.hpp"

#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace ocp::test {
namespace {

struct Sample {
  double t;
  msg::AutopilotStatus status;
};

std::vector<Sample> statuses(const std::vector<TraceLine>& trace) {
  std::vector<Sample> out;
  for (const auto& l : trace)
    if (l.topic == "/ap/status") {
      const auto s = decode<msg::AutopilotStatus>(l);
      out.push_back({to_seconds(s.header().stamp_ns()), s});
    }
  return out;
}

TEST(Hil, TheSppFliesTheVehicleOverMavlinkInTheExternalMode) {
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/hil_waypoint_flight.yaml";
  const std::string trace = temp_path("hil.trace");
  ASSERT_EQ(run({"launch", file, "--stop-after", "10", "--trace", trace, "-q"}, temp_path("hil.out")), 0) << slurp(temp_path("hil.out"));
  const auto vehicle = read_trace(trace + ".vehicle");
  const auto payload = read_trace(trace + ".payload");
  const auto st = statuses(vehicle);
  ASSERT_FALSE(st.empty());
  double external_from = -1.0;
  for (const Sample& s : st)
    if (s.status.mode() == msg::kApModeExternal && external_from < 0.0) external_from = s.t;
  EXPECT_GT(external_from, 0.9);   // after a second of setpoints
  EXPECT_LT(external_from, 3.0);
  EXPECT_EQ(st.back().status.mode(), msg::kApModeExternal);
  // The aircraft turned from north towards the goal (north-east) and the payload's telemetry
  // view is the simulator's state within one report's latency.
  msg::VehicleState last_truth, last_seen;
  for (const auto& l : vehicle)
    if (l.topic == "/sim/state") last_truth = decode<msg::VehicleState>(l);
  int seen = 0;
  for (const auto& l : payload)
    if (l.topic == "/payload/vehicle") {
      last_seen = decode<msg::VehicleState>(l);
      ++seen;
    }
  EXPECT_GT(seen, 350);  // 50 Hz telemetry for ~10 s
  const double course = std::atan2(last_truth.y_m(), last_truth.x_m()) * 180.0 / std::numbers::pi;
  EXPECT_GT(last_truth.y_m(), 20.0) << "the aircraft did not turn towards the goal";
  EXPECT_GT(course, 5.0);
  EXPECT_NEAR(last_seen.x_m(), last_truth.x_m(), 3.0);  // 25 m/s x at most ~0.1 s of latency
  EXPECT_NEAR(last_seen.h_m(), last_truth.h_m(), 1.0);
}

TEST(Hil, AStoppedPayloadMakesTheVehicleLoiterAndItsReturnResumesTheExternalMode) {
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/hil_failsafe.yaml";
  const std::string trace = temp_path("hil_failsafe.trace");
  ASSERT_EQ(run({"launch", file, "--trace", trace, "-q"}, temp_path("hil_failsafe.out")), 0) << slurp(temp_path("hil_failsafe.out"));
  const auto st = statuses(read_trace(trace + ".vehicle"));
  ASSERT_FALSE(st.empty());
  double loiter_from = -1.0, external_again = -1.0;
  for (const Sample& s : st) {
    if (s.t > 6.0 && s.status.mode() == msg::kApModeOrbit && loiter_from < 0.0) loiter_from = s.t;
    if (loiter_from > 0.0 && s.status.mode() == msg::kApModeExternal && external_again < 0.0) external_again = s.t;
  }
  // Stopped at 6 s (the ground command takes effect at the next step): loiter within 0.5 s of
  // the last setpoint plus the endpoint's and the flight computer's periods (and real-time jitter).
  ASSERT_GT(loiter_from, 0.0) << "no failsafe loiter";
  EXPECT_GE(loiter_from, 6.4);
  EXPECT_LE(loiter_from, 6.8);
  // Started again at 10 s: external once the bridge has streamed a second and asked.
  ASSERT_GT(external_again, 0.0) << "the external mode did not resume";
  EXPECT_GE(external_again, 10.9);
  EXPECT_LE(external_again, 13.0);
  EXPECT_EQ(st.back().status.mode(), msg::kApModeExternal);
}

}  // namespace
}  // namespace ocp::test
