// HIL over MAVLink (deployments/hil_waypoint_flight.yaml, hil_failsafe.yaml): the vehicle process
// (simulator, flight computer, MAVLink endpoint) and the payload process (bridge, SPP) share only
// MAVLink v2 over UDP loopback, in real time, launched as a user launches them. From each
// process's trace: the flight computer enters the external mode on the payload's request and
// flies the SPP's way points towards the goal; the payload's view of the vehicle (telemetry)
// follows the simulator's truth; with the bridge stopped the flight computer loiters 0.5 s after
// the last setpoint, and flies the way points again once the bridge is back. The payload process
// killed (SIGKILL) or stopped (SIGSTOP, SIGCONT) during the flight: the vehicle loiters and flies
// on, the launcher names the dead process (supervision.optional), the link resumes after a stop.
#include "../ocp_core/test/test_util.hpp"
#include "exe_util.hpp"

#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <map>
#include <numbers>
#include <regex>
#include <string>
#include <thread>
#include <tuple>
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

/// A counter of the run summary ("<instance> counters: ... name=value ..."), -1 when absent.
long long summary_counter(const std::string& out, const std::string& instance, const std::string& name) {
  std::smatch m;
  const std::regex re(instance + " counters:[^\\n]*[ ]" + name + "=(-?[0-9]+)");
  return std::regex_search(out, m, re) ? std::stoll(m[1]) : -1;
}

TEST(Hil, TheSppFliesTheVehicleOverMavlinkInTheExternalMode) {
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/hil_waypoint_flight.yaml";
  const std::string trace = temp_path("hil.trace");
  ASSERT_EQ(run({"launch", file, "--stop-after", "10", "--trace", trace}, temp_path("hil.out")), 0) << slurp(temp_path("hil.out"));
  // End-to-end latency (telemetry sample -> bridge -> SPP -> bridge -> endpoint), measured on
  // this machine's clock: reported, with its samples, not bounded here (wall clock).
  const std::string out = slurp(temp_path("hil.out"));
  const long long samples = summary_counter(out, "endpoint", "latency_samples"), p50 = summary_counter(out, "endpoint", "latency_p50_ms"),
                  p99 = summary_counter(out, "endpoint", "latency_p99_ms"), worst = summary_counter(out, "endpoint", "latency_max_ms");
  std::printf("real-time HIL end-to-end latency: %lld samples, p50 %lld ms, p99 %lld ms, max %lld ms\n", samples, p50, p99, worst);
  EXPECT_GE(samples, 5) << out;  // one per plan (1 Hz) and per way point advanced
  EXPECT_GE(p50, 0);
  EXPECT_LE(p50, p99);
  EXPECT_LE(p99, worst);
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

// A HIL flight of hil_waypoint_flight.yaml on its own UDP ports, started as a user starts it;
// returns the launcher's pid and the payload container's (from the launcher's start-up line),
// once the run has started.
struct HilRun {
  pid_t launcher = -1, payload = -1;
  std::string out, trace;
};

HilRun start_hil(const std::string& name, int vehicle_port, int payload_port, double stop_s,
                 std::vector<std::string> extra = {}) {
  HilRun r;
  r.out = temp_path(name + ".out");
  r.trace = temp_path(name + ".trace");
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/hil_waypoint_flight.yaml";
  std::vector<std::string> args{"launch", file, "--stop-after", std::to_string(stop_s), "--trace", r.trace,
                      "--set", "components.endpoint.params.udp.bind_port=" + std::to_string(vehicle_port),
                      "--set", "components.endpoint.params.udp.remote_port=" + std::to_string(payload_port),
                      "--set", "components.bridge.params.udp.bind_port=" + std::to_string(payload_port),
                      "--set", "components.bridge.params.udp.remote_port=" + std::to_string(vehicle_port)};
  args.insert(args.end(), extra.begin(), extra.end());
  r.launcher = start(args, r.out);
  if (!wait_for_text(r.out, "; starting")) return r;
  const std::string text = slurp(r.out);
  std::smatch m;
  if (std::regex_search(text, m, std::regex("payload \\(pid (\\d+)\\)"))) r.payload = std::stoi(m[1]);
  return r;
}

/// The time of the payload's last sample (its telemetry view of the vehicle, 50 Hz). A killed
/// process's trace may end in a cut line: left out.
double last_payload_time(const std::vector<TraceLine>& payload) {
  double t = -1.0;
  for (const auto& l : payload)
    if (l.topic == "/payload/vehicle") {
      try {
        t = to_seconds(decode<msg::VehicleState>(l).header().stamp_ns());
      } catch (const std::exception&) {
      }
    }
  return t;
}

TEST(Hil, AKilledPayloadLeavesTheVehicleLoiteringAndTheLauncherNamesIt) {
  HilRun r = start_hil("hil_kill", 14780, 14740, 9.0);
  ASSERT_GT(r.payload, 0) << slurp(r.out);
  std::this_thread::sleep_for(std::chrono::milliseconds(4500));  // in the external mode from ~1-3 s
  ASSERT_EQ(kill(r.payload, SIGKILL), 0);
  const int status = wait_exit(r.launcher);
  const std::string text = slurp(r.out);
  EXPECT_EQ(status, 1) << text;  // a process died: the run reports it
  EXPECT_NE(text.find("process payload was killed by signal 9 (SIGKILL)"), std::string::npos) << text;
  EXPECT_NE(text.find("the others keep running"), std::string::npos) << text;
  EXPECT_NE(kill(r.payload, 0), 0);
  const auto vehicle = read_trace(r.trace + ".vehicle");
  // The run time at which the launcher saw the death (it reaps every 20 ms): at most 20 ms after
  // the kill. (The payload's own trace ends earlier: a killed process loses its unwritten buffer.)
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex("SIGKILL\\) at t = ([0-9.]+) s"))) << text;
  const double t_last = std::stod(m[1]);
  ASSERT_GT(t_last, 3.0);
  ASSERT_LT(last_payload_time(read_trace(r.trace + ".payload")), t_last);
  const auto st = statuses(vehicle);
  double external = -1.0, loiter = -1.0;
  for (const Sample& s : st) {
    if (s.t <= t_last && s.status.mode() == msg::kApModeExternal) external = s.t;
    if (s.t > t_last && s.status.mode() == msg::kApModeOrbit && loiter < 0.0) loiter = s.t;
  }
  ASSERT_GT(external, 0.0) << "not in the external mode before the kill";
  ASSERT_GT(loiter, 0.0) << "no failsafe loiter after the kill";
  // The endpoint's 0.5 s without a setpoint, one flight-computer period (50 Hz), and the
  // real-time scheduling of two tasks.
  EXPECT_LE(loiter - t_last, 0.5 + 0.02 + 0.06);
  std::printf("killed, seen at t = %.2f s: loiter %.3f s later\n", t_last, loiter - t_last);
  EXPECT_EQ(st.back().status.mode(), msg::kApModeOrbit);
  EXPECT_GT(st.back().t, t_last + 3.0) << "the vehicle did not fly on";
  // The vehicle keeps flying: its altitude within 10 m of the altitude at the kill.
  double h0 = std::nan(""), worst = 0.0;
  for (const auto& l : vehicle)
    if (l.topic == "/sim/state") {
      const auto x = decode<msg::VehicleState>(l);
      const double t = to_seconds(x.header().stamp_ns());
      if (t < t_last) continue;
      if (std::isnan(h0)) h0 = x.h_m();
      worst = std::max(worst, std::abs(x.h_m() - h0));
    }
  ASSERT_FALSE(std::isnan(h0));
  EXPECT_LT(worst, 10.0);
}

TEST(Hil, AStoppedPayloadProcessTriggersTheFailsafeAndResumesAfterContinue) {
  HilRun r = start_hil("hil_sigstop", 14880, 14840, 12.0, {"--set", "supervision.stall_report_s=1"});
  ASSERT_GT(r.payload, 0) << slurp(r.out);
  std::this_thread::sleep_for(std::chrono::milliseconds(4000));
  ASSERT_EQ(kill(r.payload, SIGSTOP), 0);
  const auto stopped_at = std::chrono::steady_clock::now();
  double reported_s = -1.0;
  while (std::chrono::steady_clock::now() - stopped_at < std::chrono::milliseconds(2000)) {
    if (reported_s < 0.0 && slurp(r.out).find("process payload silent for") != std::string::npos)
      reported_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - stopped_at).count();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(kill(r.payload, SIGCONT), 0);
  const int status = wait_exit(r.launcher);
  const std::string text = slurp(r.out);
  EXPECT_EQ(status, 0) << text;
  // The launcher names the silent process within the configured 1 s (+ its 100 ms heartbeat
  // and 20 ms checks), and again when it is heard.
  ASSERT_GE(reported_s, 0.0) << text;
  EXPECT_LE(reported_s, 1.0 + 0.1 + 0.05 + 0.05) << text;
  EXPECT_NE(text.find("process payload heard again"), std::string::npos) << text;
  EXPECT_EQ(text.find("process vehicle silent"), std::string::npos) << text;
  // The stop: the longest gap in the payload's samples.
  double gap_from = -1.0, gap_to = -1.0, prev = -1.0;
  for (const auto& l : read_trace(r.trace + ".payload"))
    if (l.topic == "/payload/vehicle") {
      const double t = to_seconds(decode<msg::VehicleState>(l).header().stamp_ns());
      if (prev >= 0.0 && t - prev > gap_to - gap_from) gap_from = prev, gap_to = t;
      prev = t;
    }
  ASSERT_GT(gap_to - gap_from, 1.5) << "the payload did not stop";
  const auto st = statuses(read_trace(r.trace + ".vehicle"));
  double loiter = -1.0, external_again = -1.0;
  bool external_before = false;
  for (const Sample& s : st) {
    external_before = external_before || (s.t <= gap_from && s.status.mode() == msg::kApModeExternal);
    if (s.t > gap_from && s.status.mode() == msg::kApModeOrbit && loiter < 0.0) loiter = s.t;
    if (loiter > 0.0 && s.t > gap_to && s.status.mode() == msg::kApModeExternal && external_again < 0.0) external_again = s.t;
  }
  EXPECT_TRUE(external_before);
  ASSERT_GT(loiter, 0.0) << "no failsafe loiter";
  EXPECT_LE(loiter - gap_from, 0.5 + 0.02 + 0.06);
  EXPECT_LT(loiter, gap_to);
  // Continued: the bridge streams again, sees the loiter in the heartbeats and asks for the
  // external mode after a second of setpoints.
  ASSERT_GT(external_again, 0.0) << "the external mode did not resume";
  EXPECT_LE(external_again - gap_to, 3.0);
  std::printf("stopped %.2f-%.2f s: named by the launcher %.3f s after the stop; loiter after %.3f s, external again %.2f s after the continue\n",
              gap_from, gap_to, reported_s, loiter - gap_from, external_again - gap_to);
  EXPECT_EQ(st.back().status.mode(), msg::kApModeExternal);
}

// hil_waypoint_flight_lockstep.yaml: the MAVLink frames over two topics in lockstep. Every topic
// (the link's datagrams included) is the same bytes in one process and in the descriptor's two,
// and from run to run; the flight and the SPP's way points are those of the mission without the
// link (hil_waypoint_flight_dds.yaml) within what the link changes.
TEST(Hil, InLockstepTheLinkIsBitIdenticalInAnyPlacementAndFliesTheMissionWithoutIt) {
  const std::string dir = std::string(OCP_SOURCE_DIR) + "/deployments/";
  const std::string single = temp_path("hil_lockstep_single.trace"), multi = temp_path("hil_lockstep_multi.trace"),
                    again = temp_path("hil_lockstep_again.trace"), dds = temp_path("hil_dds.trace");
  for (const auto& [file, trace, one] : {std::tuple{std::string("hil_waypoint_flight_lockstep"), single, true},
                                         std::tuple{std::string("hil_waypoint_flight_lockstep"), multi, false},
                                         std::tuple{std::string("hil_waypoint_flight_lockstep"), again, false},
                                         std::tuple{std::string("hil_waypoint_flight_dds"), dds, false}}) {
    std::vector<std::string> args{"launch", dir + file + ".yaml", "--domain", "62", "--trace", trace};
    if (one) args.push_back("--single-process");
    ASSERT_EQ(run(args, trace + ".out"), 0) << slurp(trace + ".out");
  }
  const auto a = topics_of({single});
  const auto b = topics_of({multi + ".vehicle", multi + ".payload"});
  ASSERT_EQ(a.count("/link/to_vehicle"), 1u);
  ASSERT_EQ(a.count("/link/to_payload"), 1u);
  EXPECT_GT(a.at("/link/to_vehicle").size(), 600u);  // setpoints at 20 Hz once the SPP has way points, heartbeats
  EXPECT_EQ(a.at("/sim/state").size(), 4000u);
  EXPECT_EQ(a, b);
  EXPECT_EQ(b, topics_of({again + ".vehicle", again + ".payload"}));
  // The flight: external mode after the second of stream, then the truth beside the DDS
  // mission's at the same times; the SPP's last way points beside its.
  const auto vehicle = read_trace(multi + ".vehicle");
  const auto st = statuses(vehicle);
  double external_from = -1.0;
  for (const Sample& s : st)
    if (s.status.mode() == msg::kApModeExternal && external_from < 0.0) external_from = s.t;
  EXPECT_GE(external_from, 1.0);
  EXPECT_LE(external_from, 3.0);
  const auto states = [](const std::vector<TraceLine>& trace) {
    std::vector<msg::VehicleState> out;
    for (const auto& l : trace)
      if (l.topic == "/sim/state") out.push_back(decode<msg::VehicleState>(l));
    return out;
  };
  const auto x_link = states(vehicle), x_dds = states(read_trace(dds + ".vehicle"));
  ASSERT_EQ(x_link.size(), x_dds.size());
  double worst = 0.0, worst_h = 0.0;
  for (std::size_t i = 0; i < x_link.size(); ++i) {
    worst = std::max(worst, std::hypot(x_link[i].x_m() - x_dds[i].x_m(), x_link[i].y_m() - x_dds[i].y_m()));
    worst_h = std::max(worst_h, std::abs(x_link[i].h_m() - x_dds[i].h_m()));
  }
  const auto last_waypoints = [](const std::vector<TraceLine>& trace) {
    msg::Waypoints w;
    for (const auto& l : trace)
      if (l.topic == "/spp/waypoints") w = decode<msg::Waypoints>(l);
    return w;
  };
  const msg::Waypoints w_link = last_waypoints(read_trace(multi + ".payload")), w_dds = last_waypoints(read_trace(dds + ".payload"));
  ASSERT_FALSE(w_link.waypoints().empty());
  ASSERT_FALSE(w_dds.waypoints().empty());
  const auto& end_link = w_link.waypoints().back().position_m();
  const auto& end_dds = w_dds.waypoints().back().position_m();
  const double waypoint_gap = std::hypot(end_link[0] - end_dds[0], end_link[1] - end_dds[1]);
  std::printf("lockstep HIL vs DDS: external from %.2f s; truth apart by at most %.2f m (altitude %.2f m) over %zu steps; "
              "last plan's final way point %.2f m apart (%zu vs %zu way points)\n",
              external_from, worst, worst_h, x_link.size(), waypoint_gap, w_link.waypoints().size(), w_dds.waypoints().size());
  // The link's mission turns towards the goal once the external mode is in (2.1 s: the SPP's
  // first plan from the telemetry, then the second of stream); the DDS mission from the start:
  // at 25 m/s and a goal 45 deg off the initial heading that is about 35 m across.
  EXPECT_LT(worst, 60.0);
  EXPECT_LT(worst_h, 5.0);
  EXPECT_LT(waypoint_gap, 10.0);
  // End-to-end latency in logical time: the same in every placement; one sample per way point
  // list decided from a new state. Its hops: the state to the endpoint's 50 Hz cycle, a tick
  // to the bridge's, a tick to the SPP, the list to the bridge, a tick back to the endpoint.
  const std::string out_one = slurp(single + ".out"), out_two = slurp(multi + ".out");
  const long long samples = summary_counter(out_two, "endpoint", "latency_samples"), p50 = summary_counter(out_two, "endpoint", "latency_p50_ms"),
                  p99 = summary_counter(out_two, "endpoint", "latency_p99_ms"), slowest = summary_counter(out_two, "endpoint", "latency_max_ms");
  std::printf("lockstep HIL end-to-end latency: %lld samples, p50 %lld ms, p99 %lld ms, max %lld ms\n", samples, p50, p99, slowest);
  EXPECT_GE(samples, 38);  // the 1 Hz plans of 40 s at least
  EXPECT_GE(p50, 50);      // five hops of at least a tick, two 50 Hz cycles
  EXPECT_LE(slowest, 200);
  for (const char* c : {"latency_samples", "latency_p50_ms", "latency_p99_ms", "latency_max_ms"})
    EXPECT_EQ(summary_counter(out_one, "endpoint", c), summary_counter(out_two, "endpoint", c)) << c;
}

}  // namespace
}  // namespace ocp::test
