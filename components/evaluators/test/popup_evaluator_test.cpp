// Oracle tests of the pop-up evaluator's measures on flights whose answers are known in closed
// form, and of the summary file.
#include "components/evaluators/popup_evaluator.hpp"
#include "components/evaluators/summary.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace ocp::eval {
namespace {

using aircraft::kX;
using aircraft::kY;

constexpr TimeNs kStep = 10'000'000;  // 100 Hz

AircraftState at(double north, double east) {
  AircraftState x = AircraftState::Zero();
  x(aircraft::kV) = 25.0;
  x(kX) = north;
  x(kY) = east;
  return x;
}

// North at 25 m/s along east = 40 m, a 30 m cylinder at (200, 0) from t = 1 s: the closest
// approach is abeam, 40 - 30 - 1.52 m; before the pop-up nothing counts.
TEST(PopupEvaluator, ClearanceOfAStraightPassIsTheOffsetLessRadiusAndHalfSpan) {
  PopupEvaluator ev({});
  for (int k = 0; k <= 1600; ++k) {
    const TimeNs t = k * kStep;
    if (k == 100) ev.add_obstacles(t, {{200.0, 0.0, 0.0, 0.0, 30.0}});
    ev.add_truth(t, at(-50.0 + 0.25 * k, 40.0));
  }
  const PopupMeasures& m = ev.measures();
  EXPECT_TRUE(m.obstacle_seen);
  EXPECT_DOUBLE_EQ(m.popup_s, 1.0);
  EXPECT_NEAR(m.min_clearance_m, 40.0 - 30.0 - 1.52, 1e-12);
  EXPECT_DOUBLE_EQ(m.max_offset_m, 40.0);
  EXPECT_TRUE(std::isnan(m.recovery_s));  // 40 m off the track throughout
}

// A moving obstacle: the clearance is taken where the obstacle is at each step.
TEST(PopupEvaluator, AMovingObstacleIsJudgedWhereItIsAtEachStep) {
  PopupEvaluator ev({});
  ev.add_obstacles(0, {{100.0, 100.0, 0.0, -10.0, 5.0}});  // moving west at 10 m/s
  for (int k = 0; k <= 1000; ++k) ev.add_truth(k * kStep, at(100.0, 0.0));  // hovering at (100, 0)
  // It reaches east = 0 at t = 10 s: the aircraft is inside it.
  EXPECT_NEAR(ev.measures().min_clearance_m, -5.0 - 1.52, 1e-9);
}

// Off the track by 20 m until t = 10 s, then on it: recovered once 5 s on the track (within 5 m,
// course within 10 deg) past the obstacle, counted from the pop-up at 2 s: 10 - 2 = 8 s.
TEST(PopupEvaluator, RecoveryIsTheTimeFromThePopupToTheStartOfFiveSecondsOnTheTrack) {
  PopupEvaluator ev({});
  ev.add_obstacles(2 * kNsPerS, {{100.0, -500.0, 0.0, 0.0, 10.0}});
  for (int k = 0; k <= 2500; ++k) {
    const double t = k * 0.01;
    ev.add_truth(k * kStep, at(25.0 * t, t < 10.0 ? 20.0 : 0.0));
  }
  // The jump back to the track at 10 s points the course east for one baseline (0.1 s).
  EXPECT_NEAR(ev.measures().recovery_s, 10.1 - 2.0, 1e-9);
  EXPECT_DOUBLE_EQ(ev.measures().max_offset_m, 20.0);
}

// The same pass on a track heading east: the measures do not depend on the track's direction.
TEST(PopupEvaluator, ATrackInAnyDirectionGivesTheSameMeasures) {
  PopupEvaluatorParams p;
  p.track_heading_rad = std::numbers::pi / 2.0;
  PopupEvaluator ev(p);
  ev.add_obstacles(0, {{0.0, 200.0, 0.0, 0.0, 30.0}});
  for (int k = 0; k <= 2000; ++k) ev.add_truth(k * kStep, at(k < 1200 ? 40.0 : 0.0, -50.0 + 0.25 * k));
  EXPECT_NEAR(ev.measures().min_clearance_m, 40.0 - 30.0 - 1.52, 1e-12);
  EXPECT_NEAR(ev.measures().max_offset_m, 40.0, 1e-12);
  EXPECT_NEAR(ev.measures().recovery_s, 12.1, 1e-9);
}

TEST(PopupEvaluator, SetsAreJudgedAgainstTheTruthAtTheirStateTimes) {
  PopupEvaluator ev({});
  ev.add_obstacles(0, {{200.0, 0.0, 0.0, 0.0, 30.0}});
  for (int k = 0; k <= 100; ++k) ev.add_truth(k * kStep, at(0.25 * k, 50.0));
  const AircraftSqrtShape wide = AircraftSqrtShape::Identity() * 2.0, tight = AircraftSqrtShape::Identity() * 0.01;
  const Eigen::Vector2d half(3.0, 4.0);
  // At t = 0.5 s the truth is (12.5, 50): a centre 1 m off holds in the wide set, not the tight one.
  const AircraftState c = at(12.5 + 1.0, 50.0);
  ev.add_set(50 * kStep, 0, false, c, wide, {12.5, 50.0}, half);
  ev.add_set(50 * kStep, 8u, false, c, tight, {20.0, 50.0}, half);  // flagged, box misses
  ev.add_set(50 * kStep, 4, true, c, wide, {12.5, 50.0}, half);             // invalid: flagged only
  ev.add_set(50 * kStep + 5'000'000, 0, false, c, wide, {12.5, 50.0}, half);  // no truth at that time
  const PopupMeasures& m = ev.measures();
  EXPECT_EQ(m.sets, 4);
  EXPECT_EQ(m.sets_flagged, 2);
  EXPECT_EQ(m.sets_holding, 1);
  EXPECT_EQ(m.unflagged, 1);
  EXPECT_EQ(m.unflagged_holding, 1);
  EXPECT_EQ(m.boxes, 2);
  EXPECT_EQ(m.boxes_holding, 1);
  EXPECT_DOUBLE_EQ(m.max_box_half_width_m, 4.0);
  // Box clearance: the boxes' nearest points to the axis (200, 0): (15.5 or 23, 46).
  EXPECT_NEAR(m.min_box_clearance_m, std::hypot(200.0 - 23.0, 46.0) - 31.52, 1e-9);
  // The ellipses' support toward the axis, 2 (wide) and 0.01 (tight), from the centre (13.5, 50): the wide one is nearer.
  EXPECT_NEAR(m.min_ellipse_clearance_m, std::hypot(200.0 - 13.5, 50.0) - 2.0 - 31.52, 1e-9);
}

TEST(PopupEvaluator, PeakAileronCountsFromThePopupOnAndNmpcStatusesAreCounted) {
  PopupEvaluatorParams p;
  p.aileron_limit_rad = 0.5;
  PopupEvaluator ev(p);
  ev.add_aileron_command(0, -0.45);  // before the pop-up
  ev.add_obstacles(kStep, {{200.0, 0.0, 0.0, 0.0, 30.0}});
  ev.add_aileron_command(kStep, 0.1);
  ev.add_aileron_command(2 * kStep, -0.3);
  EXPECT_DOUBLE_EQ(ev.measures().peak_aileron_rad, 0.3);
  EXPECT_DOUBLE_EQ(ev.measures().peak_aileron_of_limit, 0.6);
  ev.add_nmpc_status(true, false, true, true);
  ev.add_nmpc_status(true, false, false, false);  // feasible, eq. (25) missed
  ev.add_nmpc_status(false, true, false, false);
  EXPECT_EQ(ev.measures().nmpc_status, 3);
  EXPECT_EQ(ev.measures().nmpc_feasible, 2);
  EXPECT_EQ(ev.measures().nmpc_fallbacks, 1);
  EXPECT_EQ(ev.measures().nmpc_budget_hits, 1);
  EXPECT_EQ(ev.measures().nmpc_contraction_violations, 1);
}

TEST(PopupEvaluator, WithoutAnObstacleNothingIsMeasured) {
  PopupEvaluator ev({});
  for (int k = 0; k < 100; ++k) ev.add_truth(k * kStep, at(k, 0.0));
  EXPECT_FALSE(ev.measures().obstacle_seen);
  EXPECT_TRUE(std::isnan(ev.measures().min_clearance_m));
  EXPECT_TRUE(std::isnan(ev.measures().peak_aileron_rad));
}

TEST(Summary, IsOneLinePerMeasureWithExactValuesAndNanForUnmeasured) {
  const std::string y = summary_yaml("ocp.eval.Popup", "popup_avoidance",
                                     {{"min_clearance_m", 0.1 + 0.2}, {"sets", 42.0}, {"recovery_s", std::nan("")}});
  EXPECT_EQ(y, "# ocp.eval.Popup measures of popup_avoidance\n"
               "min_clearance_m: 0.30000000000000004\nsets: 42\nrecovery_s: .nan\n");
}

}  // namespace
}  // namespace ocp::eval
