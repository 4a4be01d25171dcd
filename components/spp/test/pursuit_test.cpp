// Tests of the pursuit helper (pursuit.hpp: the intercept prediction and eq. 36's virtual
// obstacle) and of the planner in pursuit (Goal::target).
#include "planner.hpp"
#include "pursuit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>
#include <numbers>

namespace ocp::spp {
namespace {


TEST(Intercept, HeadOnAndTailChaseHaveTheClosedFormTimes) {
  // Head on: closing speed V + v.
  Intercept i = predict_intercept(Vec2(0, 0), 25.0, Vec2(800, 0), Vec2(-15, 0), 300.0);
  EXPECT_TRUE(i.solved);
  EXPECT_NEAR(i.time_to_go_s, 800.0 / 40.0, 1e-9);
  EXPECT_NEAR((i.point_ne_m - Vec2(500, 0)).norm(), 0.0, 1e-9);
  // Tail chase: V - v.
  i = predict_intercept(Vec2(0, 0), 25.0, Vec2(800, 0), Vec2(15, 0), 300.0);
  EXPECT_NEAR(i.time_to_go_s, 800.0 / 10.0, 1e-9);
  // Crossing: |r + v t| = V t holds at the solution.
  i = predict_intercept(Vec2(10, -20), 25.0, Vec2(500, 300), Vec2(3, -14), 300.0);
  ASSERT_TRUE(i.solved);
  EXPECT_NEAR((i.point_ne_m - Vec2(10, -20)).norm(), 25.0 * i.time_to_go_s, 1e-9);
  // Equal speeds, approaching: the linear case.
  i = predict_intercept(Vec2(0, 0), 15.0, Vec2(300, 0), Vec2(-15, 0), 300.0);
  EXPECT_NEAR(i.time_to_go_s, 10.0, 1e-9);
}

TEST(Intercept, ATargetThatOutrunsTheUavHasNoInterceptAndTheCap) {
  const Intercept i = predict_intercept(Vec2(0, 0), 25.0, Vec2(800, 0), Vec2(30, 0), 120.0);
  EXPECT_FALSE(i.solved);
  EXPECT_EQ(i.time_to_go_s, 120.0);
  EXPECT_NEAR((i.point_ne_m - Vec2(800 + 30 * 120.0, 0)).norm(), 0.0, 1e-9);
}

TEST(Eq36, TurnDirectionIsRightForHeadingIncreasing) {
  // Heading north (0): a sink to the east is a right turn.
  EXPECT_EQ(turn_direction(Vec2(0, 0), 0.0, Vec2(100, 50)), 1);
  EXPECT_EQ(turn_direction(Vec2(0, 0), 0.0, Vec2(100, -50)), -1);
  EXPECT_EQ(turn_direction(Vec2(0, 0), 0.5 * std::numbers::pi, Vec2(100, 50)), -1);   // heading east, sink north: left
  EXPECT_EQ(turn_direction(Vec2(0, 0), 0.5 * std::numbers::pi, Vec2(-100, 50)), 1);   // sink south: right
  EXPECT_EQ(turn_direction(Vec2(0, 0), 0.0, Vec2(100, 0)), 0);
}

TEST(Eq36, VirtualObstacleIsBesideTheUavAwayFromTheTurn) {
  const double r = 110.0;
  const double gap = 11.0;
  for (double heading : {0.0, 0.7, -2.0}) {
    const Vec2 uav(30, -40);
    const Vec2 h(std::cos(heading), std::sin(heading));
    const Vec2 right(-std::sin(heading), std::cos(heading));
    for (double side : {1.0, -1.0}) {
      const Vec2 sink = uav + 500.0 * h + side * 300.0 * right;  // ahead, to the right (+) / left
      const FieldCircle c = turn_radius_obstacle(uav, heading, sink, r, gap);
      EXPECT_EQ(c.radius_m, r);
      const Vec2 d = c.center_ne_m - uav;
      EXPECT_NEAR(d.norm(), r + gap, 1e-9);
      EXPECT_NEAR(d.dot(h), 0.0, 1e-9);               // abeam: the heading is tangent to it
      EXPECT_LT(d.dot(right) * side, 0.0);            // on the side away from the turn
    }
  }
}

TEST(Eq36, VirtualObstacleMakesTheStreamlineStartAlongTheHeading) {
  // The paper's point of eq. (36): without it the eq. (30) streamline from the UAV heads
  // straight for the sink (an instantaneous turn); with it the stream direction at the UAV is
  // nearly the heading and the path turns towards the sink with a radius of the order of R_min.
  const double r = 110.0;
  for (double bearing_deg : {30.0, 60.0, -45.0}) {
    const double b = bearing_deg * std::numbers::pi / 180.0;
    const Vec2 sink = 800.0 * Vec2(std::cos(b), std::sin(b));
    const FieldCircle c = turn_radius_obstacle(Vec2(0, 0), 0.0, sink, r, 0.1 * r);
    FlowField with;
    with.build(sink, 1.0, 0.0, std::span<const FieldCircle>(&c, 1));
    FlowField without;
    without.build(sink, 1.0, 0.0, {});
    Vec2 dw, dn;
    ASSERT_TRUE(stream_direction(with, Vec2(0, 0), dw));
    ASSERT_TRUE(stream_direction(without, Vec2(0, 0), dn));
    const double jump_with = std::fabs(std::atan2(dw(1), dw(0)));
    const double jump_without = std::fabs(std::atan2(dn(1), dn(0)));
    std::printf("sink at %+.0f deg: initial heading jump %.1f deg without eq. 36, %.1f deg with\n",
                bearing_deg, jump_without * 180.0 / std::numbers::pi, jump_with * 180.0 / std::numbers::pi);
    EXPECT_NEAR(jump_without, std::fabs(b), 1e-9);
    EXPECT_LT(jump_with, 0.25 * jump_without);
  }
}

TEST(Pursuit, SinkIsTheTargetAtThePlannedRendezvousTime) {
  Planner planner;
  UavState uav;
  uav.position_ne_m = Vec2(0, 0);
  uav.heading_rad = 0.0;
  uav.speed_mps = 25.0;
  // Target 900 m ahead-right moving west-southwest at 15 m/s, estimate 0.4 s old.
  const Vec2 tp(900, 300);
  const Vec2 tv(-6, -13.75);
  const PlanResult r = planner.plan(uav, Goal::target(tp, tv, 9.6), {}, 10.0);
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_TRUE(r.intercept_solved);
  EXPECT_TRUE(r.has_virtual_obstacle);
  EXPECT_NEAR((r.sink_ne_m - (tp + tv * (0.4 + r.time_to_go_s))).norm(), 0.0, 1e-9);
  // The refinement makes the path's duration and the time to go agree (to a sample, or to the
  // last refinement's change).
  const double duration = r.trajectory.back().t_s - 10.0;
  EXPECT_NEAR(duration, r.time_to_go_s, 1.0);
  EXPECT_NEAR((r.trajectory.back().position_ne_m - r.sink_ne_m).norm(), 0.0, 1e-9);
}

TEST(Pursuit, FirstTurnIsFlyableForTargetsAllAround) {
  // UAV heading north at 25 m/s; a 15 m/s target 800 m away at bearings all around (the paper's
  // pursuit starts nearly opposite); the best path's curvature against 1/R_min.
  Planner planner;
  int flyable = 0;
  int n = 0;
  double worst = 0.0;
  for (int deg = -180; deg < 180; deg += 15) {
    const double b = deg * std::numbers::pi / 180.0;
    UavState uav;
    uav.speed_mps = 25.0;
    const Vec2 tp = 800.0 * Vec2(std::cos(b), std::sin(b));
    const Vec2 tv = 15.0 * Vec2(std::cos(b + 2.5), std::sin(b + 2.5));
    const PlanResult r = planner.plan(uav, Goal::target(tp, tv, 0.0), {}, 0.0);
    ASSERT_TRUE(r.ok()) << deg << ": " << r.reason;
    const PathOption& best = r.options[static_cast<std::size_t>(r.best)];
    worst = std::max(worst, best.max_curvature_1pm * planner.options().min_turn_radius_m);
    flyable += best.flyable ? 1 : 0;
    ++n;
  }
  std::printf("pursuit: %d of %d bearings flyable, worst kappa R_min %.3f\n", flyable, n, worst);
  EXPECT_EQ(flyable, n);
}

/// Max discrete curvature x R_min of the eq. (30) streamline from the UAV (origin, heading north)
/// over its first 400 m, eq. (36)'s circle on `side` (+1 right, -1 left) or none (0), including
/// the jump from the UAV's heading (over one 2.5 m output sample).
double first_turn_kr(double bearing_rad, int side, double r, double gap) {
  const Vec2 sink = 800.0 * Vec2(std::cos(bearing_rad), std::sin(bearing_rad));
  std::vector<MovingCircle> mc;
  if (side != 0) {
    MovingCircle m;
    m.center_ne_m = Vec2(0.0, side * (r + gap));
    m.radius_m = r;
    mc.push_back(m);
  }
  MovingField field;
  field.reset(sink, 1.0, 0.0, mc, ImageOptions{});
  Streamline line;
  integrate_streamline(field, Vec2(0, 0), 0.0, 25.0, StreamlineOptions{}, line);
  std::vector<Vec2> pts{Vec2(0, 0)};
  std::vector<double> t{0.0};
  resample_streamline(line, 2.5, 2.5, pts, t);
  if (pts.size() > 161) pts.resize(161);
  return max_discrete_curvature(pts, 0.0, 2.5) * r;
}

TEST(Eq36, TheSideAwayFromTheTurnIsGentlerForSinksUpTo45DegOff) {
  // Which side eq. (36)'s circle goes, measured on the eq. (30) streamline from the UAV (first
  // 400 m, the jump from the UAV's heading included), gap 0.1 R_min (on the circle itself the
  // streamline runs into the rear stagnation point). Measured: away from the turn is gentler
  // for sinks 15-45 deg off the heading, towards the turn for 60-75 deg; either side is 3-8 times
  // gentler than no circle (an instantaneous heading change), but neither is flyable
  // (kappa R_min > 1) beyond ~15 deg: the planner's tangent lead-ins are (README.md, "Pursuit").
  const double r = 110.0;
  std::printf("eq. 36 first turn, max kappa R_min over 400 m (gap 0.1 R_min): bearing: none / "
              "toward / away\n");
  for (double deg : {15.0, 30.0, 45.0, 60.0, 75.0}) {
    const double b = deg * std::numbers::pi / 180.0;
    const double none = first_turn_kr(b, 0, r, 0.1 * r);
    const double toward = first_turn_kr(b, +1, r, 0.1 * r);
    const double away = first_turn_kr(b, -1, r, 0.1 * r);
    std::printf("  %4.0f deg: %7.2f / %5.2f / %5.2f\n", deg, none, toward, away);
    if (deg <= 45.0) {
      EXPECT_LT(away, toward) << deg;
    }
    EXPECT_LT(std::min(away, toward), 0.3 * none) << deg;
  }
}

struct PursuitRun {
  double closest_m = 1e300;
  double time_s = 0.0;
  int plans = 0;
  int eq36_best = 0;  // cycles whose best option was an eq. (36) one
};

/// Kinematic closed loop: plan at 1 Hz from the UAV's state, fly the first second of the
/// returned trajectory exactly, repeat. The target moves straight at 15 m/s; the planner gets
/// its position and velocity with white noise (sigma_m per axis, sigma_m / 10 m/s). Closest
/// approach: along the flown polyline against the true target (sampled every 5 ms).
PursuitRun pursue(std::uint32_t seed, double sigma_m) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  // Without real obstacles the circulation only acts on eq. (36)'s circle: two values suffice
  // here (the default five give the same rendezvous at 2.5 times the cost).
  PlannerOptions o;
  o.circulation_ratios = {0.0, 0.3};
  o.pursuit_refinements = 1;
  Planner planner(o);
  UavState uav;
  uav.speed_mps = 25.0;
  // The paper's set-up: the UAV nearly opposite to the target's direction (target north-bound,
  // UAV south-bound), the target ahead and to the side.
  uav.heading_rad = std::numbers::pi + 0.2 * n(rng);
  const double th = 0.1 * n(rng);
  const Vec2 tv = 15.0 * Vec2(std::cos(th), std::sin(th));
  const Vec2 tp = Vec2(-300.0, 500.0) + 60.0 * Vec2(n(rng), n(rng));
  PursuitRun run;
  double t = 0.0;
  for (int cycle = 0; cycle < 90 && run.closest_m > 0.5; ++cycle) {
    const Vec2 est = tp + tv * t + sigma_m * Vec2(n(rng), n(rng));
    const Vec2 vest = tv + 0.1 * sigma_m * Vec2(n(rng), n(rng));
    const PlanResult r = planner.plan(uav, Goal::target(est, vest, t), {}, t);
    if (!r.ok()) break;
    ++run.plans;
    run.eq36_best += r.options[static_cast<std::size_t>(r.best)].virtual_obstacle ? 1 : 0;
    const std::vector<TrajectoryPoint>& tr = r.trajectory;
    std::size_t k = 0;
    for (; k + 1 < tr.size() && tr[k].t_s < t + 1.0 - 1e-9; ++k) {
      for (int i = 0; i < 20; ++i) {
        const double u = i / 20.0;
        const double tt = tr[k].t_s + u * (tr[k + 1].t_s - tr[k].t_s);
        const Vec2 p = tr[k].position_ne_m + u * (tr[k + 1].position_ne_m - tr[k].position_ne_m);
        run.closest_m = std::min(run.closest_m, (p - (tp + tv * tt)).norm());
      }
    }
    run.closest_m = std::min(run.closest_m, (tr[k].position_ne_m - (tp + tv * tr[k].t_s)).norm());
    uav.position_ne_m = tr[k].position_ne_m;
    uav.heading_rad = tr[k].heading_rad;
    t = tr[k].t_s;
    run.time_s = t;
  }
  return run;
}

TEST(Pursuit, ClosedLoopRendezvousWithAConstantVelocityTarget) {
  // Perfect target knowledge: every seed must meet the target (closest approach below 2 m, in
  // about the paper's time: its first rendezvous was at 40.7 s). With noisy estimates
  // (sigma 10 m per axis, fresh each cycle, the paper's tracker error) the closest approach is
  // of the order of the noise: reported, and bounded loosely (median below 2 sigma).
  std::vector<double> exact, noisy;
  int eq36 = 0;
  int plans = 0;
  double tmax = 0.0;
  for (std::uint32_t seed = 1; seed <= 6; ++seed) {
    const PursuitRun a = pursue(seed, 0.0);
    exact.push_back(a.closest_m);
    tmax = std::max(tmax, a.time_s);
    eq36 += a.eq36_best;
    plans += a.plans;
    EXPECT_LT(a.closest_m, 2.0) << "seed " << seed;
    noisy.push_back(pursue(100 + seed, 10.0).closest_m);
  }
  std::sort(noisy.begin(), noisy.end());
  std::printf("pursuit, 6 seeds: exact estimate closest approach max %.2f m (rendezvous by %.0f s; "
              "eq. 36 option best in %d of %d cycles); sigma 10 m: closest approach",
              *std::max_element(exact.begin(), exact.end()), tmax, eq36, plans);
  for (double d : noisy) std::printf(" %.1f", d);
  std::printf(" m\n");
  EXPECT_LT(noisy[noisy.size() / 2], 20.0);
}

}  // namespace
}  // namespace ocp::spp
