// The vehicle side of the link (vehicle_link.hpp) against the payload side (bridge.hpp), every
// message through the codec both ways at 100 Hz: the external mode entered on the payload's
// request after a second of setpoints; the failsafe (loiter at the position of the moment)
// 0.5 s after the payload falls silent and 0.5 s after its target goes stale; resumption only on
// a new request once setpoints stream again; requests without a stream rejected.
#include "bridge.hpp"
#include "vehicle_link.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

namespace ocp::mavlink {
namespace {

struct Loop {
  Bridge bridge{BridgeParams{}};
  VehicleLink vehicle{VehicleLinkParams{}};
  Parser to_vehicle, to_bridge;
  std::vector<VehicleLink::Transition> transitions;
  double last_setpoint_sent = -1.0;

  /// One 10 ms step: the payload's frames (unless silent), the vehicle's step and frames.
  void step(double t, bool payload_alive, bool target_fresh) {
    if (target_fresh) bridge.set_target(500.0, 0.0, 100.0, t);
    if (payload_alive)
      for (const auto& f : bridge.frames_due(t)) {
        for (const Frame& fr : to_vehicle.feed(f)) {
          if (fr.message.id() == 84) last_setpoint_sent = t;
          vehicle.receive(fr, t);
        }
      }
    VehicleReport s;
    s.north = 25.0 * t, s.down = -100.0, s.v_north = 25.0;
    for (const auto& f : vehicle.step(t, s))
      for (const Frame& fr : to_bridge.feed(f))
        if (payload_alive) bridge.receive(fr, t);
    for (auto& x : vehicle.take_transitions()) transitions.push_back(x);
  }
  void run(double from, double to, bool alive, bool fresh) {
    for (int i = static_cast<int>(std::lround(from * 100)); i < static_cast<int>(std::lround(to * 100)); ++i) step(0.01 * i, alive, fresh);
  }
};

TEST(MavlinkVehicleLink, ExternalOnRequestFailsafeOnSilenceAndResumptionOnRequest) {
  Loop l;
  l.run(0.0, 3.0, true, true);
  ASSERT_GE(l.transitions.size(), 1u);
  EXPECT_EQ(l.transitions[0].to, VehicleLink::Mode::kExternal);
  EXPECT_NEAR(l.transitions[0].t_s, 1.0, 0.011);  // the bridge asks after a second of stream
  EXPECT_EQ(l.vehicle.mode(), VehicleLink::Mode::kExternal);
  EXPECT_TRUE(l.bridge.external_mode());
  // The payload process dies at 3 s: loiter 0.5 s after the last setpoint (+ one step).
  const double last = l.last_setpoint_sent;
  l.run(3.0, 5.0, false, true);
  ASSERT_EQ(l.transitions.size(), 2u);
  EXPECT_EQ(l.transitions[1].to, VehicleLink::Mode::kFailsafeLoiter);
  EXPECT_GE(l.transitions[1].t_s - last, 0.5);
  EXPECT_LE(l.transitions[1].t_s - last, 0.5 + 0.011);
  EXPECT_NEAR(l.vehicle.loiter_center()[0], 25.0 * l.transitions[1].t_s, 1e-9);  // where it was
  EXPECT_NEAR(l.vehicle.loiter_center()[2], 100.0, 1e-9);
  // Back at 5 s: setpoints stream, but the vehicle stays in loiter until it is asked again,
  // which the bridge does after a second of stream (the vehicle's heartbeat says loiter).
  l.run(5.0, 5.9, true, true);
  EXPECT_EQ(l.vehicle.mode(), VehicleLink::Mode::kFailsafeLoiter);
  l.run(5.9, 7.0, true, true);
  ASSERT_EQ(l.transitions.size(), 3u);
  EXPECT_EQ(l.transitions[2].to, VehicleLink::Mode::kExternal);
  EXPECT_NEAR(l.transitions[2].t_s, 6.0, 0.06);  // with the next setpoint after the second of stream
  // The payload's planner goes stale at 7 s (the process alive, its target not refreshed): the
  // bridge stops streaming after 0.5 s, the vehicle loiters 0.5 s later.
  l.run(7.0, 9.0, true, false);
  ASSERT_EQ(l.transitions.size(), 4u);
  EXPECT_EQ(l.transitions[3].to, VehicleLink::Mode::kFailsafeLoiter);
  EXPECT_NEAR(l.transitions[3].t_s, 8.0, 0.06);
  EXPECT_EQ(l.to_vehicle.counts().bad_crc + l.to_bridge.counts().bad_crc, 0u);
}

TEST(MavlinkVehicleLink, TheEndToEndLatencyRunsFromTheTelemetrySampleToTheSetpointOnce) {
  // The vehicle stamps its telemetry with the state's sample time; the payload decides a target
  // from the telemetry it got and the bridge sends that telemetry's time_boot_ms with it; the
  // vehicle counts each basis once, from its sample time to the setpoint's arrival.
  Bridge bridge{BridgeParams{}};
  VehicleLink vehicle{VehicleLinkParams{}};
  Parser to_vehicle, to_bridge;
  std::uint64_t last_basis = 0;
  std::vector<long long> expected;
  for (int i = 0; i < 300; ++i) {  // 3 s at 100 Hz; the state sampled 15 ms before each step
    const double t = 0.01 * i;
    // Every 0.5 s the payload decides a target from the newest telemetry: basis its sample time.
    if (i % 50 == 0 && bridge.telemetry().position_boot_ms > 0) bridge.set_target(500.0, 0.0, 100.0, t, bridge.telemetry().position_boot_ms);
    else if (i % 5 == 0 && bridge.telemetry().position_boot_ms > 0) bridge.set_target(500.0, 0.0, 100.0, t, 0);  // a refresh with no new basis
    for (const auto& f : bridge.frames_due(t))
      for (const Frame& fr : to_vehicle.feed(f)) {
        // The setpoint's basis is the telemetry sample of the decision (sampled 15 ms before
        // its step, truncated to the ms); 4 ms on the way.
        if (fr.message.id() == 84 && fr.message.get_uint("time_boot_ms") > last_basis) {
          last_basis = fr.message.get_uint("time_boot_ms");
          expected.push_back(std::llround(1e3 * (t + 0.004)) - static_cast<long long>(last_basis));
        }
        vehicle.receive(fr, t + 0.004);
      }
    VehicleReport s;
    s.north = 25.0 * t, s.down = -100.0, s.v_north = 25.0;
    s.sample_t_s = t - 0.015;
    for (const auto& f : vehicle.step(t, s))
      for (const Frame& fr : to_bridge.feed(f)) bridge.receive(fr, t);
  }
  const LatencyStats& l = vehicle.latency();
  ASSERT_EQ(expected.size(), 5u);  // the decisions at 0.5 ... 2.5 s (none before the first telemetry)
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(l.count(), 5u);
  EXPECT_EQ(l.quantile(0.0), expected.front());
  EXPECT_EQ(l.quantile(0.5), expected[2]);
  EXPECT_EQ(l.max(), expected.back());
  // At least the 15 ms before the step and the 4 ms on the way; at most a telemetry period
  // (20 ms) and a setpoint period (50 ms) more.
  EXPECT_GE(expected.front(), 19);
  EXPECT_LE(expected.back(), 19 + 20 + 50);

  LatencyStats q;
  EXPECT_EQ(q.quantile(0.5), -1);
  for (int ms = 1; ms <= 100; ++ms) q.add(ms);
  q.add(250000);  // beyond the bins: counted in the last, the maximum kept
  EXPECT_EQ(q.count(), 101u);
  EXPECT_EQ(q.quantile(0.5), 51);
  EXPECT_EQ(q.quantile(0.99), 100);
  EXPECT_EQ(q.max(), 250000);
}

TEST(MavlinkVehicleLink, ARequestWithoutAStreamIsRejected) {
  VehicleLink v{VehicleLinkParams{}};
  Message req(*find("COMMAND_LONG"));
  req.set_uint("command", 176);
  req.set("param1", 1);
  req.set("param2", 6);
  v.receive(Frame{Header{0, 1, 191, 0, 0}, req, false, 0, 0}, 1.0);
  Parser p;
  int acks = 0;
  for (const auto& f : v.step(1.0, {}))
    for (const Frame& fr : p.feed(f))
      if (fr.message.id() == 77) {
        ++acks;
        EXPECT_EQ(fr.message.get_uint("result"), 1u);  // MAV_RESULT_TEMPORARILY_REJECTED
      }
  EXPECT_EQ(acks, 1);
  EXPECT_EQ(v.mode(), VehicleLink::Mode::kOwn);
}

}  // namespace
}  // namespace ocp::mavlink
