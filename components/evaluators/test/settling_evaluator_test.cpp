// Oracle tests of the settling evaluator: an estimate that moves to its failed value on a known
// schedule, and a channel that moves at a known time.
#include "components/evaluators/settling_evaluator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

namespace ocp::eval {
namespace {

constexpr TimeNs kStep = 50'000'000;  // 20 Hz

std::map<std::string, double> measures(const SettlingEvaluator& ev) {
  std::map<std::string, double> m;
  for (const auto& [k, v] : ev.list()) m[k] = v;
  return m;
}

// Failure at 100 s, the aileron still until 110 s, the estimate 0.411 until 112 s, then at the
// expected 0.2055 but for every tenth sample from 116 s, 20 % off. Judged 3.025 s after the
// activity (between two samples).
TEST(SettlingEvaluator, TheClockStartsAtTheFirstActivityAfterTheFailure) {
  SettlingEvaluatorParams p;
  p.failure_at_s = 100.0;
  p.expected = 0.2055;
  p.settle_s = 3.025;
  SettlingEvaluator ev(p);
  for (int k = 0; k <= 4000; ++k) {  // 200 s
    const bool active = (k > 1000 && k < 1020) || k >= 2200;  // before the failure it does not count
    ev.add_command(k * kStep, active ? 0.1 : 0.0);
    double v = k < 2240 ? 0.411 : 0.2055;
    if (k >= 2320 && k % 10 == 0) v = 0.2055 * 1.2;
    ev.add_estimate(k * kStep, v);
  }
  const auto m = measures(ev);
  EXPECT_DOUBLE_EQ(m.at("activity_s"), 110.0);
  EXPECT_DOUBLE_EQ(m.at("settle_at_s"), 113.025);
  EXPECT_NEAR(m.at("error_at_settle"), 0.0, 1e-12);
  EXPECT_EQ(m.at("in_band_at_settle"), 1.0);
  // From 113.05 s to 200 s: 1740 estimates, 169 of them out (116 s, 116.5 s, ..., 200 s).
  EXPECT_EQ(m.at("estimates_after"), 1740.0);
  EXPECT_NEAR(m.at("fraction_in_band"), 1.0 - 169.0 / 1740.0, 1e-12);
  EXPECT_NEAR(m.at("value_end"), 0.2055 * 1.2, 1e-12);
}

TEST(SettlingEvaluator, ASlowEstimateIsOutsideTheBandAtTheSettlingTime) {
  SettlingEvaluatorParams p;
  p.failure_at_s = 10.0;
  p.expected = 1.0;
  p.settle_s = 3.025;
  SettlingEvaluator ev(p);
  for (int k = 0; k <= 600; ++k) {
    ev.add_command(k * kStep, k >= 240 ? -0.2 : 0.0);  // active from 12 s
    ev.add_estimate(k * kStep, k < 400 ? 2.0 : 1.0);    // settles at 20 s, 8 s after the activity
  }
  const auto m = measures(ev);
  EXPECT_DOUBLE_EQ(m.at("activity_s"), 12.0);
  EXPECT_NEAR(m.at("error_at_settle"), 1.0, 1e-12);
  EXPECT_EQ(m.at("in_band_at_settle"), 0.0);
  EXPECT_NEAR(m.at("fraction_in_band"), 201.0 / 300.0, 1e-12);  // 15.05 s .. 30 s: in band from 20 s
}

TEST(SettlingEvaluator, WithoutActivityNothingIsJudged) {
  SettlingEvaluator ev({});
  for (int k = 0; k < 100; ++k) ev.add_estimate(k * kStep, 0.3);
  const auto m = measures(ev);
  EXPECT_TRUE(std::isnan(m.at("activity_s")));
  EXPECT_TRUE(std::isnan(m.at("fraction_in_band")));
  EXPECT_EQ(m.at("estimates_after"), 0.0);
}

}  // namespace
}  // namespace ocp::eval
