// Oracle tests of the pursuit evaluator on encounters whose closest approaches are known in
// closed form.
#include "components/evaluators/pursuit_evaluator.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace ocp::eval {
namespace {

constexpr TimeNs kStep = 10'000'000;  // 100 Hz

// The target flies north at 10 m/s from the origin. The UAV meets it head-on 2 m to its east
// at t = 10 s (closing at 40 m/s), flies on, and comes back from behind 1 m to its west, passing
// at t = 25 s. The tracker is 0.5 m north of the truth with P = 0.25 I.
struct TwoPasses {
  PursuitEvaluator ev{{}};
  explicit TwoPasses(double end_s = 35.0, bool with_track = true) {
    for (int k = 0; k <= static_cast<int>(std::lround(end_s * 100)); ++k) {
      const TimeNs t = k * kStep;
      const double ts = k * 0.01;
      const Eigen::Vector2d target(10.0 * ts, 0.0);
      if (k % 10 == 0) {
        ev.add_target(t, target, {10.0, 0.0});
        if (with_track) ev.add_track(t, target + Eigen::Vector2d(0.5, 0.0), {10.0, 0.0}, Eigen::Matrix2d::Identity() * 0.25);
      }
      const Eigen::Vector2d rel = ts < 20.0 ? Eigen::Vector2d(400.0 - 40.0 * ts, 2.0) : Eigen::Vector2d(-200.0 + 40.0 * (ts - 20.0), -1.0);
      ev.add_uav(t, target + rel);
    }
    ev.finish();
  }
};

TEST(PursuitEvaluator, EachEncounterIsOnePassAtItsClosestApproach) {
  const TwoPasses run;
  const PursuitMeasures& m = run.ev.measures();
  ASSERT_EQ(m.passes.size(), 2u);
  EXPECT_NEAR(m.passes[0].t_s, 10.0, 1e-9);
  EXPECT_NEAR(m.passes[0].miss_m, 2.0, 1e-9);
  EXPECT_NEAR(m.passes[1].t_s, 25.0, 1e-9);
  EXPECT_NEAR(m.passes[1].miss_m, 1.0, 1e-9);
  // At the pass: the estimate 0.5 m off, its own sqrt(trace P) = sqrt(0.5), the UAV's offset from it.
  EXPECT_NEAR(m.passes[0].track_error_m, 0.5, 1e-9);
  EXPECT_NEAR(m.passes[0].sigma_radial_m, std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(m.passes[0].aim_error_m, std::hypot(0.5, 2.0), 1e-9);
  EXPECT_NEAR(m.rms_track_error_m, 0.5, 1e-12);
  EXPECT_NEAR(m.nees_mean, 1.0, 1e-12);  // 0.5^2 / 0.25
  EXPECT_EQ(m.track_samples, 351);
  const auto l = m.list();
  EXPECT_EQ(l[0].first, "passes");
  EXPECT_EQ(l[0].second, 2.0);
  EXPECT_EQ(l[1].first, "max_miss_m");
  EXPECT_NEAR(l[1].second, 2.0, 1e-9);
  EXPECT_EQ(l[11].first, "pass2_miss_m");
}

// Between samples: the closest approach of the relative motion within the steps either side.
TEST(PursuitEvaluator, ThePassIsRefinedBetweenSamples) {
  PursuitEvaluator ev({});
  ev.add_target(0, {0.0, 0.0}, {0.0, 0.0});
  // Relative x = 100 - 40 t crosses 0 at t = 2.5 s, between the 10 ms samples 2.49 and 2.50 if
  // shifted by 4 ms: the samples are at 2.496 - 0.004 etc.
  for (int k = 0; k <= 600; ++k) {
    const double ts = k * 0.01 + 0.004;
    ev.add_uav(static_cast<TimeNs>(std::llround(ts * 1e9)), {100.0 - 40.0 * ts, 3.0});
  }
  ev.finish();
  ASSERT_EQ(ev.measures().passes.size(), 1u);
  EXPECT_NEAR(ev.measures().passes[0].miss_m, 3.0, 1e-9);
  EXPECT_NEAR(ev.measures().passes[0].t_s, 2.5, 1e-6);
  EXPECT_TRUE(std::isnan(ev.measures().passes[0].track_error_m));  // no track
}

// An encounter still open at the end counts if its minimum came before the last sample.
TEST(PursuitEvaluator, AnOpenEncounterCountsOnlyIfItsMinimumIsBehind) {
  EXPECT_EQ(TwoPasses(26.0).ev.measures().passes.size(), 2u);   // past the second closest approach
  EXPECT_EQ(TwoPasses(24.0).ev.measures().passes.size(), 1u);   // still closing
  EXPECT_EQ(TwoPasses(5.0).ev.measures().passes.size(), 0u);
  EXPECT_TRUE(std::isnan(TwoPasses(35.0, false).ev.measures().rms_track_error_m));
}

}  // namespace
}  // namespace ocp::eval
