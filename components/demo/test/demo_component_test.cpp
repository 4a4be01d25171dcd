// The demo components through the component harness: ports, tasks, parameters and health as
// the loader and the lockstep executor handle them, with no DDS.
#include <ocp/msg/signal_traits.hpp>
#include <ocp/testing/harness.hpp>

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace ocp::demo {
namespace {

using testing::Harness;

msg::Signal scalar(double v) {
  msg::Signal s;
  s.size(1);
  s.value()[0] = v;
  return s;
}

TEST(PiControllerComponent, CommandsKpTimesTheErrorOneTickAfterItsInputs) {
  Harness h("ocp.demo.PiController", "params: {kp: 2, ki: 0}\ntasks: {step: {rate_hz: 100}}");
  h.send("setpoint", scalar(1.0));
  h.send("measurement", scalar(0.25));
  h.tick();
  const auto cmd = h.published<msg::Signal>("command");
  ASSERT_EQ(cmd.size(), 1u);
  EXPECT_DOUBLE_EQ(cmd[0].value()[0], 1.5);
  EXPECT_EQ(cmd[0].header().stamp_ns(), 0);
  EXPECT_EQ(h.counter("fallbacks"), 0);
}

TEST(PiControllerComponent, AStaleMeasurementGivesTheSafeCommandAndCountsAFallback) {
  Harness h("ocp.demo.PiController", "params: {kp: 2}\ntasks: {step: {rate_hz: 100}}");
  h.send("setpoint", scalar(1.0));
  h.send("measurement", scalar(0.0));
  h.run_for(0.1);  // max_age_s 0.1: the measurement stamped -1 ns is fresh until t = 0.1 s
  EXPECT_EQ(h.counter("fallbacks"), 0);
  h.run_for(0.05);
  EXPECT_GT(h.counter("fallbacks"), 0);
  EXPECT_EQ(h.last<msg::Signal>("command").value()[0], 0.0);
  EXPECT_GT(h.stale_inputs("step"), 0u);
}

TEST(PiControllerComponent, ParametersAreValidatedWhereTheyAreWritten) {
  const auto d = Harness::diagnose("ocp.demo.PiController", "params: {kp: -1, u_min: 2, u_max: 1, kd: 3}");
  ASSERT_EQ(d.size(), 3u);
  std::string all;
  for (const auto& x : d) all += x.str() + "\n";
  EXPECT_NE(all.find("harness:1:14: error: components.dut.params.kp: expected a number >= 0, found '-1'"), std::string::npos) << all;
  EXPECT_NE(all.find("components.dut.params.u_max: expected a limit >= u_min"), std::string::npos) << all;
  EXPECT_NE(all.find("the unknown parameter 'kd'"), std::string::npos) << all;
}

TEST(FirstOrderPlantComponent, PublishesItsStateThenIntegratesTheNewestCommand) {
  Harness h("ocp.demo.FirstOrderPlant", "params: {pole_radps: 1, gain: 2, x0: 1}");
  h.tick();
  h.send("command", scalar(0.5));
  h.tick();
  h.tick();
  const auto y = h.published<msg::Signal>("measurement");
  ASSERT_EQ(y.size(), 3u);
  EXPECT_EQ(y[0].value()[0], 1.0);
  // No command at t = 0: x1 = 1 + 0.01 (0 - 1); then u = 0.5: x2 = x1 + 0.01 (1 - x1).
  const double x1 = 1.0 + 0.01 * (0.0 - 1.0);
  EXPECT_DOUBLE_EQ(y[1].value()[0], x1);
  EXPECT_DOUBLE_EQ(y[2].value()[0], x1 + 0.01 * (2.0 * 0.5 - x1));
}

TEST(SetPointComponent, NeedsARateFromTheDescriptorAndPublishesTheWave) {
  const auto d = Harness::diagnose("ocp.demo.SetPoint");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].key, "components.dut.tasks.step.rate_hz");
  Harness h("ocp.demo.SetPoint", "params: {amplitude: 2, period_s: 0.2, offset: -1}\ntasks: {step: {rate_hz: 10}}");
  h.run_for(0.4);
  std::vector<double> v;
  for (const auto& s : h.published<msg::Signal>("setpoint")) v.push_back(s.value()[0]);
  EXPECT_EQ(v, (std::vector<double>{1.0, -1.0, 1.0, -1.0}));
}

TEST(SignalStatsComponent, RunsOnceForEveryTickThatBringsSamples) {
  Harness h("ocp.demo.SignalStats");
  h.tick();
  EXPECT_EQ(h.runs("update"), 0u);
  h.send("in", scalar(2.0));
  h.send("in", scalar(4.0));
  h.tick();
  h.tick();
  EXPECT_EQ(h.runs("update"), 1u);
  const auto s = h.last<msg::Signal>("stats");
  EXPECT_EQ(s.value()[0], 2.0);
  EXPECT_EQ(s.value()[1], 3.0);
}

}  // namespace
}  // namespace ocp::demo
