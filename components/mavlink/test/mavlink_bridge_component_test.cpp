// ocp.io.MavlinkBridge through the component harness, in real time over UDP loopback, with
// node-mavlink as the autopilot (tests/mcap_js/mavlink_vehicle.mjs): the vehicle's telemetry
// becomes the state topic, the payload's way point becomes a 20 Hz PX4 offboard setpoint
// stream, the offboard request comes after a second of it and stops once the vehicle reports
// offboard, heartbeats go both ways, and neither side counts a bad or unknown frame. Also the
// configuration errors.
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/testing/harness.hpp>

#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>

namespace ocp::mavlink {
namespace {

using testing::Harness;

std::map<std::string, std::string> fields_of(const std::string& line) {
  std::map<std::string, std::string> m;
  std::istringstream s(line);
  for (std::string kv; s >> kv;) {
    const auto eq = kv.find('=');
    if (eq != std::string::npos) m[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  return m;
}

TEST(MavlinkBridgeComponent, NodeMavlinkAsThePx4VehicleStreamsTelemetryAndTakesOffboardSetpoints) {
  const std::string js = std::string(OCP_SOURCE_DIR) + "/tests/mcap_js";
  const bool required = std::getenv("OCP_REQUIRE_INDEPENDENT_CHECKS") != nullptr && std::string(std::getenv("OCP_REQUIRE_INDEPENDENT_CHECKS")) == "1";
  if (std::system("command -v node >/dev/null 2>&1") != 0 || !std::ifstream(js + "/node_modules/node-mavlink/package.json")) {
    if (required) FAIL() << "node or tests/mcap_js/node_modules/node-mavlink missing (scripts/mcap_js_setup.sh)";
    GTEST_SKIP() << "node or node-mavlink missing: run scripts/mcap_js_setup.sh";
  }
  const int vehicle_port = 21000 + static_cast<int>(::getpid() % 20000) * 2, bridge_port = vehicle_port + 1;
  Harness h("ocp.io.MavlinkBridge", "tasks: {io: {rate_hz: 50}}\nparams: {udp: {bind_port: " + std::to_string(bridge_port) +
                                         ", remote_port: " + std::to_string(vehicle_port) + "}}");
  const std::string cmd = "node '" + js + "/mavlink_vehicle.mjs' " + std::to_string(vehicle_port) + " " + std::to_string(bridge_port) + " 3.2 2>&1";
  FILE* vehicle = ::popen(cmd.c_str(), "r");
  ASSERT_NE(vehicle, nullptr);
  char ready[64] = {};
  ASSERT_NE(std::fgets(ready, sizeof ready, vehicle), nullptr);  // node listens: READY
  ASSERT_EQ(std::string(ready), "READY\n");
  msg::Waypoints w;
  w.current(1);
  for (const auto& p : {std::array<double, 3>{0.0, 0.0, 100.0}, std::array<double, 3>{800.0, 40.0, 120.0}}) {
    msg::Waypoint q;
    q.position_m({p[0], p[1], p[2]});
    w.waypoints().push_back(q);
  }
  // 2.6 s in real time: a way point list every 50 ms, the bridge's task every 20 ms.
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 130; ++i) {
    if (i % 5 == 0) h.send("waypoints", w);
    h.run_for(0.02);
    std::this_thread::sleep_until(start + std::chrono::milliseconds(20 * (i + 1)));
  }
  const std::int64_t requests_then = h.counter("mode_requests");
  std::string out, line;
  char buf[512];
  while (std::fgets(buf, sizeof buf, vehicle) != nullptr) out += buf;
  ::pclose(vehicle);
  std::istringstream lines(out);
  for (std::string l; std::getline(lines, l);)
    if (l.rfind("VEHICLE ", 0) == 0) line = l;
  ASSERT_FALSE(line.empty()) << out;
  const auto v = fields_of(line);
  std::printf("%s\n", line.c_str());
  // The vehicle's side: about 20 Hz of setpoints for ~2.6 s, the target's values, heartbeats,
  // one offboard request (the vehicle then reports offboard), no bad or unknown packet.
  EXPECT_GE(std::stoi(v.at("setpoints")), 40);
  EXPECT_LE(std::stoi(v.at("setpoints")), 60);
  EXPECT_EQ(v.at("last"), "800,40,-120");  // NED: the way point's up is -z
  EXPECT_GE(std::stoi(v.at("heartbeats")), 2);
  EXPECT_EQ(std::stoi(v.at("mode_requests")), 1);
  // After a second of stream (on the vehicle's clock; datagrams on loopback arrive within ms).
  EXPECT_GE(std::stod(v.at("offboard_at")) - std::stod(v.at("first_setpoint_at")), 0.95);
  EXPECT_EQ(v.at("invalid"), "0");
  EXPECT_EQ(v.at("unknown"), "0");
  // The bridge's side: the vehicle's telemetry as the state, the request not repeated once
  // offboard is reported, no bad or unknown frame.
  const auto s = h.last<msg::VehicleState>("state");
  EXPECT_FLOAT_EQ(static_cast<float>(s.phi_rad()), 0.1f);
  EXPECT_FLOAT_EQ(static_cast<float>(s.psi_rad()), 1.0f);
  EXPECT_DOUBLE_EQ(s.y_m(), -5.0);
  EXPECT_DOUBLE_EQ(s.h_m(), 100.0);
  EXPECT_GT(s.x_m(), 10.0);
  EXPECT_NEAR(s.airspeed_mps(), 25.0, 1e-4);
  EXPECT_GE(h.counter("received"), 150);  // 100 telemetry messages a second
  EXPECT_EQ(requests_then, 1);
  EXPECT_EQ(h.counter("bad_crc"), 0);
  EXPECT_EQ(h.counter("unknown_messages"), 0);
  // The vehicle has gone: the link is lost after its timeout, and said so.
  for (int i = 0; i < 100; ++i) h.run_for(0.02);
  EXPECT_EQ(h.counter("link_losses"), 1);
  EXPECT_TRUE(h.degraded());
}

TEST(MavlinkBridgeComponent, AddressesAndModesAreCheckedByKey) {
  auto rejected = [](const std::string& entry, const std::string& key) {
    const auto d = Harness::diagnose("ocp.io.MavlinkBridge", entry);
    bool found = false;
    for (const auto& x : d) found = found || x.str().find(key) != std::string::npos;
    EXPECT_TRUE(found) << entry << " -> " << (d.empty() ? std::string("accepted") : d.front().str());
  };
  rejected("params: {udp: {remote_address: 999.1.1.1}}", "udp");
  rejected("params: {udp: {bind_port: 70000}}", "bind_port");
  rejected("params: {autopilot: inav}", "autopilot");
  rejected("params: {setpoint_rate_hz: 1}", "setpoint_rate_hz");  // PX4 leaves offboard below 2 Hz
  EXPECT_TRUE(Harness::diagnose("ocp.io.MavlinkBridge", "params: {autopilot: ardupilot, udp: {bind_port: 0}}").empty());
}

}  // namespace
}  // namespace ocp::mavlink
