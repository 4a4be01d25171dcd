// ocp.fc.MavlinkEndpoint through the component harness, in real time over UDP loopback, with the
// payload side (bridge.hpp on its own UDP endpoint) as the peer: the external mode on the
// payload's request, the setpoint as the flight computer's way point stream, the failsafe loiter
// command 0.5 s after the payload falls silent, the external mode again on a new request, and
// the telemetry the payload receives; a payload that streams setpoints at ten times their rate
// among malformed datagrams.
#include "bridge.hpp"
#include "udp.hpp"

#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/testing/harness.hpp>

#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <random>
#include <thread>
#include <vector>

namespace ocp::mavlink {
namespace {

using testing::Harness;

TEST(MavlinkEndpointComponent, ExternalOnRequestFailsafeLoiterOnSilenceResumptionOnRequest) {
  const int vehicle_port = 23000 + static_cast<int>(::getpid() % 15000) * 2, payload_port = vehicle_port + 1;
  Harness h("ocp.fc.MavlinkEndpoint", "tasks: {io: {rate_hz: 50}}\nparams: {udp: {bind_port: " + std::to_string(vehicle_port) +
                                          ", remote_port: " + std::to_string(payload_port) + "}, flight_computer: autopilot}");
  UdpEndpoint payload_udp("127.0.0.1", payload_port, "127.0.0.1", vehicle_port);
  Bridge bridge{BridgeParams{}};
  Parser parser;
  msg::VehicleState s;
  s.airspeed_mps(25.0);
  s.h_m(100.0);
  const auto start = std::chrono::steady_clock::now();
  double last_setpoint = -1.0;
  // 0-3 s the payload streams; 3-4.5 s silent; 4.5-6.5 s back.
  for (int i = 0; i < 325; ++i) {
    const double t = 0.02 * i;
    const bool payload = t < 3.0 || t >= 4.5;
    s.x_m(25.0 * t);
    h.send("state", s);
    h.run_for(0.02);
    for (const auto& d : payload_udp.receive())
      for (const Frame& f : parser.feed(d)) bridge.receive(f, t);
    if (payload) {
      bridge.set_target(2000.0, 0.0, 120.0, t);
      for (const auto& f : bridge.frames_due(t)) {
        payload_udp.send(f);
        last_setpoint = t < 3.0 ? t : last_setpoint;
      }
    }
    std::this_thread::sleep_until(start + std::chrono::milliseconds(20 * (i + 1)));
  }
  const auto commands = h.published<msg::GroundCommand>("commands");
  ASSERT_EQ(commands.size(), 3u);  // external, loiter, external
  EXPECT_EQ(commands[0].command(), msg::kCmdExternal);
  EXPECT_EQ(commands[1].command(), msg::kCmdLoiter);
  EXPECT_EQ(commands[2].command(), msg::kCmdExternal);
  EXPECT_EQ(commands[1].target().to_string(), "autopilot");
  // The loiter where the aircraft was, 0.5 s (+ a period or two) after the last setpoint.
  const double loiter_t = to_seconds(commands[1].header().stamp_ns());
  EXPECT_GE(loiter_t - last_setpoint, 0.5);
  EXPECT_LE(loiter_t - last_setpoint, 0.5 + 0.1);
  EXPECT_NEAR(commands[1].args()[0], 25.0 * loiter_t, 25.0 * 0.05);
  EXPECT_DOUBLE_EQ(commands[1].args()[2], 100.0);
  EXPECT_DOUBLE_EQ(commands[1].args()[3], 150.0);
  // Resumed only after the payload asked again, a second into its new stream.
  EXPECT_GE(to_seconds(commands[2].header().stamp_ns()), 5.4);
  // The setpoint as the flight computer's way point.
  const auto w = h.last<msg::Waypoints>("waypoints");
  ASSERT_EQ(w.waypoints().size(), 1u);
  EXPECT_FLOAT_EQ(static_cast<float>(w.waypoints()[0].position_m()[0]), 2000.0f);
  EXPECT_FLOAT_EQ(static_cast<float>(w.waypoints()[0].position_m()[2]), 120.0f);
  // The payload got the vehicle's telemetry and sees it in the external mode.
  EXPECT_TRUE(bridge.external_mode());
  EXPECT_NEAR(bridge.telemetry().down, -100.0, 1e-4);
  EXPECT_GT(bridge.telemetry().north, 100.0);
  EXPECT_EQ(h.counter("failsafes"), 1);
  EXPECT_EQ(h.counter("resumptions"), 1);
  EXPECT_EQ(h.counter("bad_crc"), 0);
  EXPECT_EQ(parser.counts().bad_crc, 0u);
}

// Setpoints at 200 Hz (ten times the bridge's default 20 Hz) with a malformed datagram beside
// every real one (random bytes with frame markers, a frame cut short, a frame with a wrong CRC,
// a frame glued to garbage): the endpoint hands the flight computer one way point stream sample
// per cycle at most (50 Hz), keeps its 50 Hz telemetry (>= 95 % of it reaches the payload),
// enters the external mode once and never fails safe, and counts the bad frames.
TEST(MavlinkEndpointComponent, SetpointsAtTenTimesTheirRateAmongMalformedDatagramsAreRateLimited) {
  const int vehicle_port = 23000 + static_cast<int>(::getpid() % 15000) * 2 + 1000, payload_port = vehicle_port + 1;
  Harness h("ocp.fc.MavlinkEndpoint", "tasks: {io: {rate_hz: 50}}\nparams: {udp: {bind_port: " + std::to_string(vehicle_port) +
                                          ", remote_port: " + std::to_string(payload_port) + "}, flight_computer: autopilot}");
  UdpEndpoint payload_udp("127.0.0.1", payload_port, "127.0.0.1", vehicle_port);
  BridgeParams bp;
  bp.setpoint_rate_hz = 200.0;
  Bridge bridge{bp};
  Parser parser;
  std::mt19937 rng(7);
  msg::VehicleState s;
  s.airspeed_mps(25.0);
  s.h_m(100.0);
  constexpr int kCycles = 250;  // 5 s at 50 Hz
  const auto start = std::chrono::steady_clock::now();
  int setpoints = 0, attitudes = 0, malformed = 0;
  for (int i = 0; i < kCycles; ++i) {
    s.x_m(25.0 * 0.02 * i);
    h.send("state", s);
    h.run_for(0.02);
    for (const auto& d : payload_udp.receive())
      for (const Frame& f : parser.feed(d)) {
        bridge.receive(f, 0.02 * i);
        attitudes += f.message.id() == 30;  // ATTITUDE
      }
    for (int k = 0; k < 4; ++k) {  // four 5 ms slots per cycle: setpoints at 200 Hz
      const double t = 0.02 * i + 0.005 * k;
      bridge.set_target(2000.0, 0.0, 120.0, t);
      for (auto f : bridge.frames_due(t)) {
        payload_udp.send(f);
        setpoints += 1;
        std::vector<std::uint8_t> bad;
        switch (malformed++ % 4) {
          case 0:  // random bytes, frame markers among them
            bad.resize(1 + rng() % 300);
            for (auto& b : bad) b = (rng() % 8 == 0) ? 0xFD : static_cast<std::uint8_t>(rng());
            break;
          case 1:  // a frame cut short
            bad.assign(f.begin(), f.begin() + static_cast<std::ptrdiff_t>(f.size() / 2));
            break;
          case 2:  // a wrong CRC
            bad = f;
            bad.back() ^= 0x5A;
            break;
          default:  // garbage, then the frame, then garbage in one datagram
            bad = {0x00, 0xFD, 0x09, 0xFE};
            bad.insert(bad.end(), f.begin(), f.end());
            bad.insert(bad.end(), {0xFD, 0xFD, 0x01});
        }
        payload_udp.send(bad);
      }
    }
    std::this_thread::sleep_until(start + std::chrono::milliseconds(20 * (i + 1)));
  }
  const auto commands = h.published<msg::GroundCommand>("commands");
  ASSERT_EQ(commands.size(), 1u);  // the external mode, and no failsafe
  EXPECT_EQ(commands[0].command(), msg::kCmdExternal);
  EXPECT_EQ(h.counter("failsafes"), 0);
  // One way point sample per cycle at most, whatever arrives.
  const auto w = h.published<msg::Waypoints>("waypoints");
  EXPECT_GT(w.size(), 150u);            // external from about 1 s on
  EXPECT_LE(w.size(), static_cast<std::size_t>(kCycles));
  EXPECT_GT(setpoints, 3 * kCycles);    // about 4 a cycle were sent
  // Telemetry: 50 Hz from the first cycle.
  EXPECT_GE(attitudes, static_cast<int>(0.95 * kCycles)) << attitudes << " ATTITUDE of " << kCycles << " cycles";
  EXPECT_GT(h.counter("bad_crc"), 0);
  EXPECT_TRUE(bridge.external_mode());
  std::printf("%d setpoints and %d malformed datagrams in %d cycles: %zu way point samples to the flight computer, "
              "%d ATTITUDE back (%.1f %%), bad CRC %lld\n",
              setpoints, malformed, kCycles, w.size(), attitudes, 100.0 * attitudes / kCycles,
              static_cast<long long>(h.counter("bad_crc")));
}

}  // namespace
}  // namespace ocp::mavlink
