// The lockstep executor's semantics, shown on real deployments with real Fast DDS writers and
// readers in this process. Each test runs on its own DDS domain (tests run in parallel).
#include "test_util.hpp"

#include <ocp/msg/signal_traits.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <algorithm>

namespace ocp::test {
namespace {

const std::string kDemo = std::string(OCP_SOURCE_DIR) + "/deployments/demo_feedback.yaml";

std::vector<double> values(const RunResult& r, const std::string& topic, std::size_t i = 0) {
  std::vector<double> v;
  for (const auto& l : r.trace)
    if (l.topic == topic) v.push_back(decode<msg::Signal>(l).value()[i]);
  return v;
}

std::vector<std::int64_t> stamps(const RunResult& r, const std::string& topic) {
  std::vector<std::int64_t> v;
  for (const auto& l : r.trace)
    if (l.topic == topic) v.push_back(decode<msg::Signal>(l).header().stamp_ns());
  return v;
}

// The one-tick-delay rule, computed by hand for the demo (tick 100 Hz; set point 10 Hz,
// amplitude 1; PI kp 2, ki 1, 50 Hz; plant dx/dt = -x + 2u, 100 Hz, x0 0). A task at tick k
// sees only samples stamped before t_k, so every hop adds exactly one tick.
TEST(Lockstep, DemoFeedbackFirstTicksMatchHandComputedReference) {
  const RunResult r = run_deployment(kDemo, 11, {"stop.after_s=0.07"});
  const auto u = values(r, "/demo/command");
  const auto y = values(r, "/demo/measurement");
  const auto sp = values(r, "/demo/setpoint");
  ASSERT_EQ(y.size(), 7u);  // plant at every tick 0..6
  ASSERT_EQ(u.size(), 4u);  // controller at ticks 0, 2, 4, 6
  ASSERT_EQ(sp.size(), 1u); // set point at tick 0
  EXPECT_EQ(sp[0], 1.0);

  // Tick 0: the controller sees nothing yet and falls back to 0; the plant publishes x0 = 0.
  EXPECT_EQ(u[0], 0.0);
  EXPECT_EQ(y[0], 0.0);
  // Tick 1: the plant sees u(t0) = 0: x stays 0.
  EXPECT_EQ(y[1], 0.0);
  // Tick 2: the controller sees sp(t0) = 1 and y(t1) = 0: e = 1, integral 0.02.
  const double u2 = 2.0 * 1.0 + 1.0 * (0.02 * 1.0);
  EXPECT_DOUBLE_EQ(u[1], u2);
  // The plant at tick 2 still sees u(t0) = 0 (u(t2) is stamped t2, not before t2).
  EXPECT_EQ(y[2], 0.0);
  // Tick 3: the plant publishes x(t3) = 0 and integrates u(t2).
  EXPECT_EQ(y[3], 0.0);
  const double x4 = 0.0 + 0.01 * (2.0 * u2 - 0.0);
  // Tick 4: the controller sees y(t3) = 0 again: integral 0.04.
  const double u4 = 2.0 * 1.0 + 1.0 * (0.02 + 0.02);
  EXPECT_DOUBLE_EQ(u[2], u4);
  EXPECT_DOUBLE_EQ(y[4], x4);
  const double x5 = x4 + 0.01 * (2.0 * u2 - x4);
  EXPECT_DOUBLE_EQ(y[5], x5);
  // Tick 6: the controller sees y(t5) = x5.
  const double e6 = 1.0 - x5;
  const double u6 = 2.0 * e6 + 1.0 * (0.04 + 0.02 * e6);
  EXPECT_DOUBLE_EQ(u[3], u6);
  const double x6 = x5 + 0.01 * (2.0 * u4 - x5);
  EXPECT_DOUBLE_EQ(y[6], x6);

  // Outputs carry the logical time of the tick that produced them.
  const auto ys = stamps(r, "/demo/measurement");
  for (std::size_t k = 0; k < ys.size(); ++k) EXPECT_EQ(ys[k], static_cast<std::int64_t>(k) * 10'000'000);
  const auto us = stamps(r, "/demo/command");
  for (std::size_t i = 0; i < us.size(); ++i) EXPECT_EQ(us[i], static_cast<std::int64_t>(i) * 20'000'000);
}

TEST(Lockstep, DemoFeedbackTwoRunsAreBitIdentical) {
  const RunResult a = run_deployment(kDemo, 12, {"stop.after_s=5"}, "a.txt");
  const RunResult b = run_deployment(kDemo, 12, {"stop.after_s=5"}, "b.txt");
  ASSERT_EQ(a.trace.size(), 500u + 250u + 50u);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < a.trace.size(); ++i) {
    ASSERT_EQ(a.trace[i].topic, b.trace[i].topic) << "sample " << i;
    ASSERT_EQ(a.trace[i].cdr, b.trace[i].cdr) << "sample " << i << " on " << a.trace[i].topic;
  }
  // And the loop does track the set point (the run is not trivially constant).
  const auto y = values(a, "/demo/measurement");
  EXPECT_NEAR(y[199], 1.0, 0.1);  // t = 1.99 s, set point 1 since t = 0
  EXPECT_LT(y[399], 0.1);         // t = 3.99 s, set point 0 since t = 2 s
}

TEST(Lockstep, ComponentOrderInTheDescriptorChangesNoTopic) {
  // The same deployment with its components listed in the reverse order: logical execution
  // time makes the order in which tasks of one tick run irrelevant.
  std::string text = read_file(kDemo);
  const auto pos = text.find("components:");
  const std::string head = text.substr(0, pos);
  const std::string reversed = head + R"(components:
  plant:
    type: ocp.demo.FirstOrderPlant
    tasks: {step: {rate_hz: 100}}
    params: {pole_radps: 1.0, gain: 2.0}
    ports: {command: /demo/command, measurement: /demo/measurement}
  controller:
    type: ocp.demo.PiController
    tasks: {step: {rate_hz: 50}}
    params: {kp: 2.0, ki: 1.0, u_min: -5.0, u_max: 5.0}
    ports:
      setpoint: /demo/setpoint
      measurement: {topic: /demo/measurement, max_age_s: 0.05}
      command: /demo/command
  setpoint:
    type: ocp.demo.SetPoint
    tasks: {step: {rate_hz: 10}}
    params: {amplitude: 1.0, period_s: 4.0}
    ports: {setpoint: /demo/setpoint}
)";
  const std::string file = write_file("reversed.yaml", reversed);
  const RunResult a = run_deployment(kDemo, 13, {"stop.after_s=3"}, "fwd.txt");
  const RunResult b = run_deployment(file, 13, {"stop.after_s=3"}, "rev.txt");
  EXPECT_NE(a.trace.front().topic, b.trace.front().topic);  // the order did change
  EXPECT_EQ(by_topic(a.trace), by_topic(b.trace));
}

TEST(Lockstep, MessageTriggeredTaskRunsOneTickLaterWithEverySampleInOrder) {
  const std::string file = write_file("collect.yaml", R"(
deployment: collect
clock: {tick_hz: 100}
stop: {after_s: 0.1}
components:
  ramp_a: {type: test.Ramp, tasks: {step: {rate_hz: 100}}, ports: {out: /t/ramp}}
  ramp_b: {type: test.Ramp, tasks: {step: {rate_hz: 50}}, ports: {out: /t/ramp}}
  collect: {type: test.Collect, ports: {in: /t/ramp, out: /t/collected}}
)");
  const RunResult r = run_deployment(file, 14);
  std::vector<msg::Signal> c;
  for (const auto& l : r.trace)
    if (l.topic == "/t/collected") c.push_back(decode<msg::Signal>(l));
  // Ticks 1..9 each see the samples of the previous tick: two on even ticks, one on odd.
  ASSERT_EQ(c.size(), 9u);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double k = c[i].value()[2];
    EXPECT_EQ(k, static_cast<double>(i + 1));
    const double prev = k - 1;
    const bool both = static_cast<int>(prev) % 2 == 0;
    EXPECT_EQ(c[i].value()[0], both ? 2.0 : 1.0) << "tick " << k;
    EXPECT_EQ(c[i].value()[1], both ? 2 * prev : prev) << "tick " << k;
    EXPECT_EQ(c[i].header().stamp_ns(), static_cast<std::int64_t>(k) * 10'000'000);
    // Two samples with the same stamp come in source-id order, whoever ran first.
    if (both) {
      EXPECT_LT(c[i].value()[3], c[i].value()[4]);
    }
  }
}

TEST(Lockstep, StaleInputsAreSeenByTheTaskAndCountedInHealth) {
  const std::string file = write_file("watch.yaml", R"(
deployment: watch
clock: {tick_hz: 100}
stop: {after_s: 1}
components:
  ramp: {type: test.Ramp, tasks: {step: {rate_hz: 20}}, ports: {out: /t/ramp}}
  watch: {type: test.Watch, tasks: {step: {rate_hz: 100}}, params: {max_age_s: 0.025}, ports: {in: /t/ramp, out: /t/fresh}}
)");
  const RunResult r = run_deployment(file, 15);
  const auto fresh = values(r, "/t/fresh", 0);
  const auto age = values(r, "/t/fresh", 1);
  ASSERT_EQ(fresh.size(), 100u);
  EXPECT_EQ(fresh[0], 0.0);  // nothing visible at tick 0
  int stale = 1;
  for (std::size_t k = 1; k < 100; ++k) {
    // The newest visible ramp sample is from the last multiple of 5 before k.
    const double expected_age = 0.01 * static_cast<double>(((k - 1) % 5) + 1);
    EXPECT_NEAR(age[k], expected_age, 1e-12) << "tick " << k;
    EXPECT_EQ(fresh[k], expected_age <= 0.025 ? 1.0 : 0.0) << "tick " << k;
    stale += expected_age > 0.025;
  }
  EXPECT_EQ(stale, 60);
  EXPECT_NE(std::find(r.summary.warnings.begin(), r.summary.warnings.end(),
                      "watch.step: 60 stale inputs"),
            r.summary.warnings.end());
}

TEST(Lockstep, ATaskThatThrowsStopsOnlyItsComponentAndFailsTheRun) {
  const std::string file = write_file("thrower.yaml", R"(
deployment: thrower
clock: {tick_hz: 100}
stop: {after_s: 0.2}
components:
  ramp: {type: test.Ramp, tasks: {step: {rate_hz: 100}}, ports: {out: /t/ramp}}
  thrower: {type: test.Thrower, tasks: {step: {rate_hz: 100}}, params: {throw_at: 5}, ports: {out: /t/thrown}}
)");
  const RunResult r = run_deployment(file, 16);
  EXPECT_TRUE(r.summary.failed);
  EXPECT_EQ(r.summary.ticks, 20u);
  EXPECT_EQ(values(r, "/t/ramp").size(), 20u);
  EXPECT_EQ(values(r, "/t/thrown").size(), 5u);
  ASSERT_FALSE(r.summary.warnings.empty());
  EXPECT_NE(r.summary.warnings[0].find("thrower: FAILED: task step threw at t=0.05"), std::string::npos)
      << r.summary.warnings[0];
}

TEST(Lockstep, HealthIsPublishedPerComponentAtTheHealthRate) {
  const std::string file = write_file("health.yaml", R"(
deployment: health
clock: {tick_hz: 100}
stop: {after_s: 1}
health: {rate_hz: 10}
components:
  ramp: {type: test.Ramp, tasks: {step: {rate_hz: 100}}, ports: {out: /t/ramp}}
  monitor: {type: test.HealthMonitor, tasks: {step: {rate_hz: 100}}, ports: {health: /ocp/health, out: /t/seen}}
)");
  const RunResult r = run_deployment(file, 17);
  const auto seen = values(r, "/t/seen", 0);
  const auto count = values(r, "/t/seen", 1);
  ASSERT_EQ(seen.size(), 100u);
  // Health at ticks 0, 10, ..., 90 for 2 components, visible one tick later.
  EXPECT_EQ(seen[0], 0.0);
  EXPECT_EQ(seen[1], 2.0);
  EXPECT_EQ(seen[99], 20.0);
  // The ramp's task count in the health sample published at tick 90 (after its 91st run).
  EXPECT_EQ(count[99], 91.0);
}

// Type-erased inputs (serialized_port.hpp): a component asking for topics by glob gets every
// sample written on them, as the bytes Fast DDS puts on the wire (the trace records what each
// writer wrote: the oracle), in stamp order.
TEST(Lockstep, SerializedInputsByGlobSeeEverySampleAsWrittenInStampOrder) {
  std::string text = read_file(kDemo);
  text += R"(
  tap:
    type: test.Tap
    tasks: {step: {rate_hz: 20}}
    params: {topics: ["/demo/*"]}
)";
  const std::string file = write_file("tap.yaml", text);
  const std::string out = temp_path("tap_out");
  std::filesystem::create_directories(out);
  const RunResult r = run_deployment(file, 30, {"stop.after_s=2", "processes.rec=[tap]"}, "tap_trace.txt", out);
  // What the tap wrote: "stamp topic hex".
  std::map<std::string, std::vector<std::vector<unsigned char>>> tapped;
  std::ifstream in(out + "/tap.tap.txt");
  long long stamp = 0, last = -1;
  std::string topic, hex;
  std::size_t n = 0;
  while (in >> stamp >> topic >> hex) {
    EXPECT_GE(stamp, last) << "line " << n;
    last = stamp;
    std::vector<unsigned char> b;
    for (std::size_t i = 0; i + 1 < hex.size(); i += 2)
      b.push_back(static_cast<unsigned char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
    tapped[topic].push_back(std::move(b));
    ++n;
  }
  auto written = by_topic(r.trace);
  ASSERT_EQ(tapped.size(), 3u);  // /demo/command, /demo/measurement, /demo/setpoint
  for (auto& [t, samples] : written) {
    // The tap sees samples stamped before its last step (t = 1.95 s): the trace has those and
    // the ones published at 1.95 s and later.
    ASSERT_TRUE(tapped.count(t)) << t;
    const auto& got = tapped.at(t);
    ASSERT_GT(got.size(), 0u);
    ASSERT_LE(got.size(), samples.size());
    EXPECT_GE(got.size() + 10, samples.size()) << t;
    for (std::size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i], samples[i]) << t << " sample " << i;
  }
  EXPECT_EQ(n, tapped["/demo/command"].size() + tapped["/demo/measurement"].size() + tapped["/demo/setpoint"].size());
}

// A serialized output re-publishes bytes as a sample of its type: what a replayer does. The
// relayed samples are the originals, stamped when the relay published them (one tick later),
// with the original sequence numbers and source id.
TEST(Lockstep, SerializedOutputRepublishesTheBytesWithTheStampOfNow) {
  const std::string file = write_file("relay.yaml", R"(
deployment: relay
clock: {tick_hz: 100}
stop: {after_s: 0.5}
components:
  ramp: {type: test.Ramp, tasks: {step: {rate_hz: 100}}, ports: {out: /t/ramp}}
  relay: {type: test.Relay, tasks: {step: {rate_hz: 100}}, params: {from: /t/ramp, to: /t/relayed}}
)");
  const RunResult r = run_deployment(file, 31);
  const auto topics = by_topic(r.trace);
  const auto& ramp = topics.at("/t/ramp");
  const auto& relayed = topics.at("/t/relayed");
  ASSERT_EQ(ramp.size(), 50u);
  ASSERT_EQ(relayed.size(), 49u);  // the last ramp sample would be relayed at t = 0.5 s
  for (std::size_t i = 0; i < relayed.size(); ++i) {
    const auto a = decode<msg::Signal>(TraceLine{"/t/ramp", ramp[i]});
    const auto b = decode<msg::Signal>(TraceLine{"/t/relayed", relayed[i]});
    EXPECT_EQ(a.value(), b.value());
    EXPECT_EQ(b.header().stamp_ns(), a.header().stamp_ns() + 10'000'000);
    EXPECT_EQ(b.header().seq(), a.header().seq());
    EXPECT_EQ(b.header().source_id(), a.header().source_id());
  }
}

}  // namespace
}  // namespace ocp::test
