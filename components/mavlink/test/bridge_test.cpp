// Tests of the payload side of the autopilot link (bridge.hpp), without sockets: heartbeats,
// the setpoint stream and its rate, the external-mode request after a second of stream until
// the autopilot reports the mode, no stale target streamed, telemetry and link liveness, and
// ArduPlane's guided targets.
#include "bridge.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

namespace ocp::mavlink {
namespace {

std::map<std::uint32_t, int> count_ids(const std::vector<Message>& ms) {
  std::map<std::uint32_t, int> n;
  for (const Message& m : ms) ++n[m.id()];
  return n;
}

Frame frame_of(const Message& m) { return Frame{Header{0, 1, 1, 0, 0}, m, false, 0, 0}; }

TEST(MavlinkBridge, Px4SetpointsStreamAtTheirRateAndOffboardIsAskedAfterASecond) {
  BridgeParams p;
  Bridge b(p);
  std::map<std::uint32_t, int> sent;
  double first_request = -1.0;
  for (int i = 0; i <= 200; ++i) {  // 2 s at 100 Hz, the target refreshed at 20 Hz
    const double t = 0.01 * i;
    if (i % 5 == 0) b.set_target(100.0, 20.0, 120.0, t);
    for (const Message& m : b.due(t)) {
      ++sent[m.id()];
      if (m.id() == 76 && first_request < 0.0) first_request = t;
      if (m.id() == 84) {
        EXPECT_FLOAT_EQ(static_cast<float>(m.get("x")), 100.0f);
        EXPECT_FLOAT_EQ(static_cast<float>(m.get("z")), -120.0f);  // NED: down
        EXPECT_EQ(m.get_uint("type_mask"), 0x0DF8u);
        EXPECT_EQ(m.get_uint("coordinate_frame"), 1u);
      }
      if (m.id() == 76) {
        EXPECT_EQ(m.get_uint("command"), 176u);
        EXPECT_EQ(m.get("param2"), 6.0);  // PX4 main mode offboard
      }
    }
  }
  EXPECT_EQ(sent[0], 3);           // heartbeats at 0, 1 and 2 s
  EXPECT_NEAR(sent[84], 41, 1);    // 20 Hz for 2 s
  EXPECT_EQ(sent[76], 2);          // at 1 s and again at 2 s: the mode is not reported yet
  EXPECT_NEAR(first_request, 1.0, 0.011);
  // The autopilot reports offboard: no more requests.
  Message hb(*find("HEARTBEAT"));
  hb.set_uint("custom_mode", 6u << 16);
  b.receive(frame_of(hb), 2.0);
  EXPECT_TRUE(b.external_mode());
  int requests = 0;
  for (int i = 201; i <= 400; ++i) {
    const double t = 0.01 * i;
    if (i % 5 == 0) b.set_target(100.0, 20.0, 120.0, t);
    requests += count_ids(b.due(t))[76];
  }
  EXPECT_EQ(requests, 0);
}

TEST(MavlinkBridge, AStaleTargetIsNeverStreamedAndTheModeTimerRestarts) {
  Bridge b(BridgeParams{});
  b.set_target(0.0, 0.0, 100.0, 0.0);
  int setpoints = 0;
  for (int i = 0; i <= 100; ++i) setpoints += count_ids(b.due(0.01 * i))[84];  // no refresh
  EXPECT_LE(setpoints, 11);  // 0 to 0.5 s only
  EXPECT_EQ(b.counts().stale_targets, 1u);
  // Fresh again at 1.0 s: the stream resumes and the external mode is asked 1 s later, not at once.
  double request = -1.0;
  for (int i = 100; i <= 250; ++i) {
    const double t = 0.01 * i;
    if (i % 5 == 0) b.set_target(0.0, 0.0, 100.0, t);
    for (const Message& m : b.due(t))
      if (m.id() == 76 && request < 0.0) request = t;
  }
  EXPECT_NEAR(request, 2.0, 0.011);
  // Non-finite targets are ignored.
  b.set_target(std::nan(""), 0.0, 100.0, 3.0);
  EXPECT_EQ(count_ids(b.due(3.6))[84], 0);
}

TEST(MavlinkBridge, TelemetryBecomesTheVehicleAndTheLinkIsLostAfterItsTimeout) {
  Bridge b(BridgeParams{});
  EXPECT_FALSE(b.link_alive(0.0));
  Message att(*find("ATTITUDE"));
  att.set("roll", 0.1), att.set("pitch", 0.05), att.set("yaw", -1.0), att.set("yawspeed", 0.2);
  Message pos(*find("LOCAL_POSITION_NED"));
  pos.set("x", 10.0), pos.set("y", -5.0), pos.set("z", -100.0), pos.set("vx", 25.0);
  b.receive(frame_of(att), 1.0);
  b.receive(frame_of(pos), 1.01);
  const Telemetry& t = b.telemetry();
  EXPECT_FLOAT_EQ(static_cast<float>(t.roll), 0.1f);
  EXPECT_FLOAT_EQ(static_cast<float>(t.yaw), -1.0f);
  EXPECT_FLOAT_EQ(static_cast<float>(t.r), 0.2f);
  EXPECT_FLOAT_EQ(static_cast<float>(t.down), -100.0f);
  EXPECT_FLOAT_EQ(static_cast<float>(t.v_north), 25.0f);
  EXPECT_TRUE(b.link_alive(2.5));
  EXPECT_FALSE(b.link_alive(2.52));  // 1.5 s after the last message
}

TEST(MavlinkBridge, ArduPlaneGetsGuidedTargetsInGlobalCoordinates) {
  BridgeParams p;
  p.autopilot = BridgeParams::Autopilot::kArduPlane;
  p.origin_lat_deg = 47.0;
  p.origin_lon_deg = 8.0;
  Bridge b(p);
  b.set_target(1000.0, 500.0, 120.0, 0.0);
  bool seen = false;
  for (const Message& m : b.due(0.0))
    if (m.id() == 73) {
      seen = true;
      EXPECT_EQ(m.get_uint("current"), 2u);  // guided "goto"
      EXPECT_EQ(m.get_uint("frame"), 6u);    // global, altitude relative to home
      EXPECT_NEAR(m.get_int("x") * 1e-7, 47.0 + 1000.0 / 6378137.0 * 180.0 / M_PI, 1e-7);
      EXPECT_NEAR(m.get_int("y") * 1e-7, 8.0 + 500.0 / (6378137.0 * std::cos(47.0 * M_PI / 180.0)) * 180.0 / M_PI, 1e-7);
      EXPECT_FLOAT_EQ(static_cast<float>(m.get("z")), 120.0f);
    }
  EXPECT_TRUE(seen);
  Message hb(*find("HEARTBEAT"));
  hb.set_uint("custom_mode", 15);
  b.receive(frame_of(hb), 0.1);
  EXPECT_TRUE(b.external_mode());
}

}  // namespace
}  // namespace ocp::mavlink
