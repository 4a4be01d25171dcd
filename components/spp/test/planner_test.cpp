// Tests of the planner (planner.hpp): configuration errors, run-time statuses, the outputs'
// shape (time-indexed trajectory, way points, all options), the guarantee as a randomized
// property over thousands of seeded layouts (single, several and moving obstacles, checked
// independently of the planner's own guard), and the rejection of leaking options.
#include "planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>
#include <numbers>

namespace ocp::spp {
namespace {


UavState uav_at(const Vec2& p, double heading, double speed = 25.0) {
  UavState u;
  u.position_ne_m = p;
  u.heading_rad = heading;
  u.speed_mps = speed;
  u.altitude_m = 300.0;
  return u;
}

Obstacle obstacle(std::uint32_t id, const Vec2& c, double r, const Vec2& v = Vec2::Zero(),
                  double t_ref = 0.0) {
  Obstacle o;
  o.id = id;
  o.center_ne_m = c;
  o.radius_m = r;
  o.velocity_ne_mps = v;
  o.t_ref_s = t_ref;
  return o;
}

/// An independent check of the guarantee: every segment sampled densely (positions and obstacle
/// centres interpolated in time), distance >= radius + margin. Returns the smallest clearance.
double dense_clearance(const std::vector<TrajectoryPoint>& tr, const std::vector<Obstacle>& obs,
                       double margin) {
  // Plain doubles (cheap also without optimization: thousands of layouts go through this).
  double c = 1e300;
  for (std::size_t k = 0; k + 1 < tr.size(); ++k) {
    const double ax = tr[k].position_ne_m(0), ay = tr[k].position_ne_m(1);
    const double bx = tr[k + 1].position_ne_m(0), by = tr[k + 1].position_ne_m(1);
    const double ta = tr[k].t_s, tb = tr[k + 1].t_s;
    for (const Obstacle& o : obs) {
      const double cx = o.center_ne_m(0), cy = o.center_ne_m(1);
      const double vx = o.velocity_ne_mps(0), vy = o.velocity_ne_mps(1);
      const double r = o.radius_m + margin;
      for (int i = 0; i <= 16; ++i) {
        const double s = i / 16.0;
        const double t = ta + s * (tb - ta) - o.t_ref_s;
        const double dx = ax + s * (bx - ax) - (cx + vx * t);
        const double dy = ay + s * (by - ay) - (cy + vy * t);
        c = std::min(c, std::sqrt(dx * dx + dy * dy) - r);
      }
    }
  }
  return c;
}

TEST(PlannerOptions, ConfigurationErrorsNameTheField) {
  PlannerOptions o;
  o.min_turn_radius_m = -1.0;
  try {
    Planner p(o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("PlannerOptions.min_turn_radius_m = -1"), std::string::npos)
        << e.what();
  }
  PlannerOptions l;
  l.lead_ins[3].radius_factor = 0.5;
  EXPECT_THROW(Planner{l}, std::invalid_argument);
  PlannerOptions e;
  e.circulation_ratios.clear();
  EXPECT_THROW(Planner{e}, std::invalid_argument);
  EXPECT_NO_THROW(Planner{});
  EXPECT_EQ(PlannerOptions{}.lead_ins.size() * PlannerOptions{}.circulation_ratios.size(), 100u);
}

TEST(Planner, BadInputsAreAStatusNotAnException) {
  Planner planner;
  const std::vector<Obstacle> none;
  UavState u = uav_at(Vec2(0, 0), 0.0);
  u.speed_mps = 0.0;
  EXPECT_EQ(planner.plan(u, Goal::point(Vec2(500, 0)), none, 0.0).status, PlanStatus::kInvalidInput);
  u = uav_at(Vec2(std::nan(""), 0), 0.0);
  EXPECT_EQ(planner.plan(u, Goal::point(Vec2(500, 0)), none, 0.0).status, PlanStatus::kInvalidInput);
  const std::vector<Obstacle> bad = {obstacle(3, Vec2(100, 0), -5.0)};
  const PlanResult r = planner.plan(uav_at(Vec2(0, 0), 0.0), Goal::point(Vec2(500, 0)), bad, 0.0);
  EXPECT_EQ(r.status, PlanStatus::kInvalidInput);
  EXPECT_NE(r.reason.find("obstacle 3"), std::string::npos) << r.reason;
}

TEST(Planner, UavInsideAGuardCircleGivesNoPathWithTheReason) {
  Planner planner;
  const std::vector<Obstacle> obs = {obstacle(12, Vec2(20, 0), 18.0)};  // guard 23 m > 20 m
  const PlanResult r = planner.plan(uav_at(Vec2(0, 0), 0.0), Goal::point(Vec2(500, 0)), obs, 0.0);
  EXPECT_EQ(r.status, PlanStatus::kNoPath);
  EXPECT_NE(r.reason.find("inside obstacle 12"), std::string::npos) << r.reason;
  EXPECT_TRUE(r.trajectory.empty());
}

TEST(Planner, GoalInsideAnObstacleGivesNoPath) {
  Planner planner;
  const std::vector<Obstacle> obs = {obstacle(4, Vec2(500, 10), 30.0)};
  const PlanResult r = planner.plan(uav_at(Vec2(0, 0), 0.0), Goal::point(Vec2(500, 0)), obs, 0.0);
  EXPECT_EQ(r.status, PlanStatus::kNoPath);
  EXPECT_NE(r.reason.find("goal"), std::string::npos) << r.reason;
}

TEST(Planner, OpenFieldGoalAheadIsTheStraightLineAsATimeIndexedTrajectory) {
  Planner planner;
  const std::vector<Obstacle> none;
  const PlanResult r = planner.plan(uav_at(Vec2(10, 20), 0.0), Goal::point(Vec2(510, 20)), none, 100.0);
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_EQ(r.options.size(), 100u);  // 20 lead-ins x 5 circulations (tangent ones found at 0)
  const PathOption& best = r.options[static_cast<std::size_t>(r.best)];
  EXPECT_TRUE(best.flyable);
  EXPECT_NEAR(best.length_m, 500.0, 1e-6);
  ASSERT_GE(r.trajectory.size(), 2u);
  EXPECT_EQ(r.trajectory.front().position_ne_m, Vec2(10, 20));
  EXPECT_NEAR((r.trajectory.back().position_ne_m - Vec2(510, 20)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(r.trajectory.back().t_s - 100.0, 500.0 / 25.0, 1e-6);
  for (std::size_t k = 1; k + 1 < r.trajectory.size(); ++k) {
    EXPECT_NEAR(r.trajectory[k].t_s - r.trajectory[k - 1].t_s, 0.1, 1e-9);
    EXPECT_NEAR(r.trajectory[k].heading_rad, 0.0, 1e-9);
    EXPECT_EQ(r.trajectory[k].speed_mps, 25.0);
  }
  EXPECT_EQ(r.altitude_m, 300.0);
  // A straight line decimates to its two ends.
  ASSERT_EQ(r.waypoints.size(), 2u);
  EXPECT_EQ(r.waypoints.back().position_ne_m, r.trajectory.back().position_ne_m);
}

TEST(Planner, PopUpObstacleAheadIsAvoidedWithTheGuardsClearance) {
  // The paper's experiment 4: a 30 m obstacle 200 m ahead of the UAV at 25 m/s.
  Planner planner;
  const std::vector<Obstacle> obs = {obstacle(1, Vec2(200, 0), 30.0)};
  const PlanResult r = planner.plan(uav_at(Vec2(0, 0), 0.0), Goal::point(Vec2(600, 0)), obs, 0.0);
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_EQ(r.options.size(), 100u);
  const PathOption& best = r.options[static_cast<std::size_t>(r.best)];
  EXPECT_EQ(best.status, OptionStatus::kAccepted);
  EXPECT_GE(best.min_clearance_m, 0.0);
  EXPECT_GE(dense_clearance(r.trajectory, obs, planner.options().safety_margin_m), -1e-9);
  // The symmetric eq. (27) streamline (no circulation, from the UAV on the axis) runs into the
  // front stagnation point: rejected, not returned.
  EXPECT_EQ(r.options[0].status, OptionStatus::kStagnation);
  // Way points: legs clear of the obstacle, samples within tolerance of them.
  ASSERT_GE(r.waypoints.size(), 3u);
  EXPECT_LE(r.waypoints.size(), planner.options().max_waypoints);
  std::size_t k = 0;
  for (std::size_t w = 0; w + 1 < r.waypoints.size(); ++w) {
    const Vec2 a = r.waypoints[w].position_ne_m;
    const Vec2 b = r.waypoints[w + 1].position_ne_m;
    EXPECT_GE(segment_segment_distance(a, b, obs[0].center_ne_m, obs[0].center_ne_m),
              obs[0].radius_m + planner.options().safety_margin_m);
    while (k < r.trajectory.size() && r.trajectory[k].t_s <= r.waypoints[w + 1].t_s) {
      EXPECT_LE(detail::point_segment_distance(r.trajectory[k].position_ne_m, a, b),
                planner.options().waypoint_tolerance_m + 1e-9);
      ++k;
    }
  }
  // Curvature sign: going round the obstacle the path turns both ways.
  double kmin = 0.0, kmax = 0.0;
  for (const TrajectoryPoint& p : r.trajectory) {
    kmin = std::min(kmin, p.curvature_1pm);
    kmax = std::max(kmax, p.curvature_1pm);
  }
  EXPECT_LT(kmin, 0.0);
  EXPECT_GT(kmax, 0.0);
}

TEST(Planner, GoalBehindIsReachedByATangentLeadInWithoutAHeadingJump) {
  Planner planner;
  const std::vector<Obstacle> none;
  const PlanResult r = planner.plan(uav_at(Vec2(0, 0), 0.0), Goal::point(Vec2(-600, 150)), none, 0.0);
  ASSERT_TRUE(r.ok()) << r.reason;
  const PathOption& best = r.options[static_cast<std::size_t>(r.best)];
  EXPECT_EQ(best.lead_in.kind, LeadIn::Kind::kTangent);
  EXPECT_TRUE(best.flyable) << best.max_curvature_1pm * planner.options().min_turn_radius_m;
  // The eq. (30) streamline from the UAV heads straight for the goal: a ~166 deg jump.
  EXPECT_FALSE(r.options[0].flyable);
  // The goal is behind and to the right (east > 0): turn right, positive curvature at the start.
  EXPECT_EQ(turn_direction(Vec2(0, 0), 0.0, Vec2(-600, 150)), 1);
  EXPECT_GT(r.trajectory[1].curvature_1pm, 0.0);
  EXPECT_NEAR(r.trajectory[1].curvature_1pm, 1.0 / planner.options().min_turn_radius_m, 1e-3);
}

TEST(Planner, TurnHysteresisKeepsTheFirstTurnsDirectionWhenTheOtherIsBarelyCheaper) {
  // The goal dead astern, then a hair to the other side: without hysteresis the second plan
  // turns the other way; with it, the same way as the first (the pursuit's post-pass case).
  const std::vector<Obstacle> none;
  const auto first_turn = [](const PlanResult& r) {
    return r.trajectory.size() > 1 ? (r.trajectory[1].curvature_1pm > 0.0 ? 1 : -1) : 0;
  };
  for (const double hysteresis : {0.0, 0.05}) {
    PlannerOptions o;
    o.turn_hysteresis = hysteresis;
    Planner planner(o);
    const PlanResult a = planner.plan(uav_at(Vec2(0, 0), 0.0), Goal::point(Vec2(-800, 3)), none, 0.0);
    ASSERT_TRUE(a.ok()) << a.reason;
    EXPECT_EQ(first_turn(a), 1);  // the goal a little to the right: turn right
    EXPECT_EQ(planner.last_turn_sign(), 1);
    const PlanResult b = planner.plan(uav_at(Vec2(0, 0), 0.0), Goal::point(Vec2(-800, -3)), none, 1.0);
    ASSERT_TRUE(b.ok()) << b.reason;
    EXPECT_EQ(first_turn(b), hysteresis > 0.0 ? 1 : -1) << "hysteresis " << hysteresis;
  }
  // Far to the left, the hysteresis does not keep a much longer right turn.
  Planner planner;
  ASSERT_TRUE(planner.plan(uav_at(Vec2(0, 0), 0.0), Goal::point(Vec2(-800, 3)), none, 0.0).ok());
  const PlanResult c = planner.plan(uav_at(Vec2(0, 0), 0.0), Goal::point(Vec2(-300, -400)), none, 1.0);
  ASSERT_TRUE(c.ok()) << c.reason;
  EXPECT_EQ(first_turn(c), -1);
  PlannerOptions bad;
  bad.turn_hysteresis = -1.0;
  EXPECT_THROW(Planner{bad}, std::invalid_argument);
}

TEST(Planner, RequireFlyableTurnsAnUnflyableBestIntoNoPath) {
  PlannerOptions o;
  o.require_flyable = true;
  o.lead_ins = {LeadIn{}};          // eq. (30) from the UAV only
  o.circulation_ratios = {0.0};
  Planner planner(o);
  const std::vector<Obstacle> none;
  const PlanResult r = planner.plan(uav_at(Vec2(0, 0), 0.0), Goal::point(Vec2(-600, 150)), none, 0.0);
  EXPECT_EQ(r.status, PlanStatus::kNoPath);
  EXPECT_NE(r.reason.find("none flyable"), std::string::npos) << r.reason;
}

TEST(Planner, MovingObstacleIsAvoidedWhereItIsWhenThePathGetsThere) {
  // An obstacle crossing the straight line at the time the UAV would be there.
  Planner planner;
  // UAV at 25 m/s reaches north = 300 m at t = 12 s; the obstacle reaches east = 0 then.
  const std::vector<Obstacle> obs = {obstacle(5, Vec2(300, -180), 30.0, Vec2(0, 15.0), 0.0)};
  const PlanResult r = planner.plan(uav_at(Vec2(0, 0), 0.0), Goal::point(Vec2(700, 0)), obs, 0.0);
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_GE(dense_clearance(r.trajectory, obs, planner.options().safety_margin_m), -1e-9);
  // The straight line would have hit it.
  const std::vector<TrajectoryPoint> line = {{0.0, Vec2(0, 0), 0, 25, 0}, {28.0, Vec2(700, 0), 0, 25, 0}};
  EXPECT_LT(dense_clearance(line, obs, planner.options().safety_margin_m), 0.0);
}

TEST(Planner, LeakingSuperpositionIsRejectedNotReturnedAndRepairedByMoreImages) {
  // Two obstacles side by side with a gap of 0.1 radius: with one image level, no inflation and
  // no merging, eq. (27) superposed leaks (leak_test: up to ~15 % of the radius); the streamline
  // from 54.7 m off the axis, which passes the outer side of one circle, enters it by ~8 m.
  const double a = 50.0;
  const std::vector<Obstacle> obs = {obstacle(1, Vec2(300, a + 2.5), a), obstacle(2, Vec2(300, -a - 2.5), a)};
  PlannerOptions o;
  o.safety_margin_m = 0.0;
  o.field_inflation = 0.0;
  o.merge_overlapping = false;
  o.images.levels = 1;
  o.max_repairs = 0;
  o.lead_ins = {LeadIn{}};
  o.circulation_ratios = {0.0};
  // Unguarded: the raw streamline of that field from the UAV.
  {
    std::vector<MovingCircle> mc;
    for (const Obstacle& ob : obs) {
      MovingCircle m;
      m.center_ne_m = ob.center_ne_m;
      m.radius_m = ob.radius_m;
      mc.push_back(m);
    }
    MovingField field;
    field.reset(Vec2(800, 0), 1.0, 0.0, mc, o.images);
    Streamline line;
    integrate_streamline(field, Vec2(0, -54.7), 0.0, 25.0, StreamlineOptions{}, line);
    double worst = 1e9;
    for (std::size_t k = 0; k + 1 < line.points.size(); ++k) {
      for (const Obstacle& ob : obs) {
        worst = std::min(worst, detail::point_segment_distance(ob.center_ne_m, line.points[k],
                                                               line.points[k + 1]) - ob.radius_m);
      }
    }
    EXPECT_LT(worst, -5.0) << "the unguarded superposition should leak here";
  }
  Planner leaky(o);
  const PlanResult r = leaky.plan(uav_at(Vec2(0, -54.7), 0.0), Goal::point(Vec2(800, 0)), obs, 0.0);
  EXPECT_EQ(r.status, PlanStatus::kNoPath);
  ASSERT_EQ(r.options.size(), 1u);
  EXPECT_EQ(r.options[0].status, OptionStatus::kEntersObstacle);
  EXPECT_NE(r.reason.find("entered an obstacle"), std::string::npos) << r.reason;
  EXPECT_TRUE(r.trajectory.empty());
  // The repair rounds (one more image level and a larger inflation each) find a clear path.
  o.max_repairs = 2;
  Planner repaired(o);
  const PlanResult r2 = repaired.plan(uav_at(Vec2(0, -54.7), 0.0), Goal::point(Vec2(800, 0)), obs, 0.0);
  ASSERT_TRUE(r2.ok()) << r2.reason;
  EXPECT_GE(r2.repairs, 1);
  EXPECT_GE(dense_clearance(r2.trajectory, obs, 0.0), -1e-9);
  // The defaults (2 levels, 15 % inflation, merging of close pairs) plan it directly.
  Planner defaults;
  const PlanResult r3 = defaults.plan(uav_at(Vec2(0, -54.7), 0.0), Goal::point(Vec2(800, 0)), obs, 0.0);
  ASSERT_TRUE(r3.ok()) << r3.reason;
  EXPECT_GE(dense_clearance(r3.trajectory, obs, defaults.options().safety_margin_m), -1e-9);
}

// --- the guarantee as a property over seeded random layouts -------------------------------

enum class Layout { kSingle, kSeveral, kMoving };

struct PropertyStats {
  int layouts = 0;
  int ok = 0;
  int no_path = 0;
  int options_rejected_obstacle = 0;
  int options = 0;
  double worst_clearance = 1e300;
};

PropertyStats run_property(Layout kind, int layouts, std::uint32_t seed) {
  // A reduced option set (4 lead-ins x 3 circulations) and a coarse output keep thousands of
  // plans within a second or two also without optimization; the guard is the same code.
  PlannerOptions o;
  o.lead_ins = {LeadIn{}, LeadIn{LeadIn::Kind::kTangent, 2 * std::numbers::pi, 1.0, 0.0},
                LeadIn{LeadIn::Kind::kTangent, -2 * std::numbers::pi, 1.0, 0.0},
                LeadIn{LeadIn::Kind::kArc, 0.5, 1.0, 0.0}};
  o.circulation_ratios = {0.0, -0.5, 0.5};
  o.output_dt_s = 0.4;
  o.integration_step_m = 20.0;
  o.images.levels = 2;
  o.pursuit_refinements = 0;
  Planner planner(o);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PropertyStats st;
  for (int n = 0; n < layouts; ++n) {
    const UavState uav = uav_at(Vec2(0, 0), 2.0 * std::numbers::pi * u(rng), 20.0 + 10.0 * u(rng));
    const double range = 250.0 + 250.0 * u(rng);
    const double bearing = 2.0 * std::numbers::pi * u(rng);
    const Vec2 goal = range * Vec2(std::cos(bearing), std::sin(bearing));
    std::vector<Obstacle> obs;
    const int count = kind == Layout::kSingle ? 1 : 2 + static_cast<int>(u(rng) * 5.0);
    for (int j = 0; j < count; ++j) {
      // Near the straight line, often close to each other (pairs that leak).
      Vec2 c;
      if (j > 0 && u(rng) < 0.4) {
        const double th = 2.0 * std::numbers::pi * u(rng);
        c = obs.back().center_ne_m + (obs.back().radius_m + 25.0 + 15.0 * u(rng)) *
                                         Vec2(std::cos(th), std::sin(th));
      } else {
        c = (0.2 + 0.6 * u(rng)) * goal + 80.0 * Vec2(u(rng) - 0.5, u(rng) - 0.5);
      }
      Vec2 v = Vec2::Zero();
      if (kind == Layout::kMoving && u(rng) < 0.7) {
        const double th = 2.0 * std::numbers::pi * u(rng);
        v = (2.0 + 13.0 * u(rng)) * Vec2(std::cos(th), std::sin(th));
        c -= v * (0.5 * range / uav.speed_mps);  // so that it crosses the region mid-flight
      }
      obs.push_back(obstacle(static_cast<std::uint32_t>(j), c, 10.0 + 30.0 * u(rng), v, 0.0));
    }
    const PlanResult r = planner.plan(uav, Goal::point(goal), obs, 0.0);
    ++st.layouts;
    for (const PathOption& op : r.options) {
      ++st.options;
      st.options_rejected_obstacle += op.status == OptionStatus::kEntersObstacle ? 1 : 0;
    }
    if (r.status == PlanStatus::kNoPath) ++st.no_path;
    if (!r.ok()) continue;
    ++st.ok;
    // The guarantee, checked two independent ways on what was returned.
    std::vector<Vec2> pts;
    std::vector<double> ts;
    for (const TrajectoryPoint& p : r.trajectory) {
      pts.push_back(p.position_ne_m);
      ts.push_back(p.t_s);
    }
    const Intrusion in = check_path(pts, ts, obs, o.safety_margin_m);
    EXPECT_TRUE(in.clear) << "layout " << n << " seed " << seed;
    const double c = dense_clearance(r.trajectory, obs, o.safety_margin_m);
    st.worst_clearance = std::min(st.worst_clearance, c);
    EXPECT_GE(c, -1e-9) << "layout " << n << " seed " << seed;
    EXPECT_NEAR((r.trajectory.back().position_ne_m - goal).norm(), 0.0, 1e-9);
  }
  return st;
}

void report(const char* what, const PropertyStats& s) {
  std::printf("%s: %d layouts, %d paths, %d no path; %d of %d options rejected for entering an "
              "obstacle; smallest clearance of a returned path %.3f m\n",
              what, s.layouts, s.ok, s.no_path, s.options_rejected_obstacle, s.options,
              s.worst_clearance);
}

TEST(PlannerProperty, NoReturnedPathEntersAnInflatedObstacleSingle) {
  const PropertyStats s = run_property(Layout::kSingle, 1000, 101);
  report("single", s);
  EXPECT_GE(s.ok, s.layouts * 9 / 10);  // not vacuous: most layouts have a path
}

TEST(PlannerProperty, NoReturnedPathEntersAnInflatedObstacleSeveral) {
  const PropertyStats s = run_property(Layout::kSeveral, 1000, 202);
  report("several", s);
  EXPECT_GE(s.ok, s.layouts * 7 / 10);
  EXPECT_GT(s.options_rejected_obstacle, 0);  // the guard had something to reject
}

TEST(PlannerProperty, NoReturnedPathEntersAnInflatedObstacleMoving) {
  const PropertyStats s = run_property(Layout::kMoving, 1000, 303);
  report("moving", s);
  EXPECT_GE(s.ok, s.layouts * 7 / 10);
  EXPECT_GT(s.options_rejected_obstacle, 0);
}

TEST(Waypoints, LegsStayWithinToleranceAndClearOfObstacles) {
  // A quarter circle of radius 200 m about (0, 200) sampled every 2.5 m; an obstacle inside the
  // bend, 30 m from the arc (its centre 170 m from the arc's centre).
  std::vector<TrajectoryPoint> tr;
  for (int k = 0; k <= 126; ++k) {
    const double th = std::min(k * 2.5 / 200.0, 0.5 * std::numbers::pi);
    tr.push_back({0.1 * k, Vec2(200.0 * std::sin(th), 200.0 * (1.0 - std::cos(th))), th, 25.0, 0.005});
  }
  const Vec2 c = Vec2(0, 200) + 170.0 * Vec2(std::sin(0.8), -std::cos(0.8));
  const std::vector<Obstacle> obs = {obstacle(1, c, 20.0)};
  // Tight tolerance: the sagitta L^2 / (8 R) <= 3 m limits legs to ~69 m, about 5 of them.
  const std::vector<Waypoint> w = decimate_to_waypoints(tr, obs, 2.0, 3.0, 1.0);
  ASSERT_GE(w.size(), 3u);
  EXPECT_LE(w.size(), 8u);
  EXPECT_EQ(w.front().position_ne_m, tr.front().position_ne_m);
  EXPECT_EQ(w.back().position_ne_m, tr.back().position_ne_m);
  for (std::size_t i = 0; i + 1 < w.size(); ++i) {
    for (const TrajectoryPoint& p : tr) {
      if (p.t_s > w[i].t_s && p.t_s < w[i + 1].t_s) {
        EXPECT_LE(detail::point_segment_distance(p.position_ne_m, w[i].position_ne_m,
                                                 w[i + 1].position_ne_m),
                  3.0 + 1e-9);
      }
    }
  }
  // Loose tolerance (60 m): the tolerance alone would cut the corner through the obstacle; the
  // legs must still clear it by radius + margin.
  const std::vector<Waypoint> loose = decimate_to_waypoints(tr, obs, 2.0, 60.0, 1.0);
  EXPECT_GE(loose.size(), 3u);
  for (std::size_t i = 0; i + 1 < loose.size(); ++i) {
    EXPECT_GE(segment_segment_distance(loose[i].position_ne_m, loose[i + 1].position_ne_m, c, c), 22.0);
  }
  const std::vector<Obstacle> none;
  EXPECT_EQ(decimate_to_waypoints(tr, none, 2.0, 60.0, 1.0).size(), 2u);  // one chord: 59 m sagitta
}

TEST(Planner, WithoutObstaclesEveryCirculationGivesTheOptionsItWouldAlone) {
  // No circle: the circulation has nothing to act on, and the options of every circulation are
  // those of the first. Each must equal what a planner with that one circulation integrates.
  const UavState uav = uav_at(Vec2(10, -20), 0.7);
  const Goal goal = Goal::point(Vec2(1500, 400));
  Planner all;
  const PlanResult r = all.plan(uav, goal, {}, 3.0);
  ASSERT_EQ(r.status, PlanStatus::kOk);
  const std::vector<double> gammas = PlannerOptions{}.circulation_ratios;
  ASSERT_EQ(r.options.size(), gammas.size() * default_lead_ins().size());
  std::size_t i = 0;
  int accepted = 0;
  for (const double gamma : gammas) {
    PlannerOptions o;
    o.circulation_ratios = {gamma};
    Planner one(o);
    const PlanResult q = one.plan(uav, goal, {}, 3.0);
    accepted += q.accepted;
    for (const PathOption& opt : q.options) {
      ASSERT_LT(i, r.options.size());
      const PathOption& c = r.options[i++];
      EXPECT_EQ(c.circulation_ratio, gamma);
      EXPECT_EQ(c.status, opt.status);
      EXPECT_EQ(c.cost, opt.cost);
      ASSERT_EQ(c.points.size(), opt.points.size());
      for (std::size_t k = 0; k < c.points.size(); ++k) ASSERT_EQ(c.points[k], opt.points[k]);
    }
  }
  EXPECT_EQ(i, r.options.size());
  EXPECT_EQ(r.accepted, accepted);
}

// The greedy decimation as specified (every leg's samples checked one by one): the reference
// the planner's linear-time version must reproduce bit for bit.
std::vector<Waypoint> reference_decimation(const std::vector<TrajectoryPoint>& tr,
                                           const std::vector<Obstacle>& obstacles, double margin,
                                           double tol, double slack) {
  std::vector<Waypoint> out;
  if (tr.empty()) return out;
  const auto ok = [&](std::size_t a, std::size_t b) {
    for (std::size_t k = a + 1; k < b; ++k)
      if (detail::point_segment_distance(tr[k].position_ne_m, tr[a].position_ne_m, tr[b].position_ne_m) > tol) return false;
    for (const Obstacle& o : obstacles) {
      const Vec2 c0 = o.center_at(tr[a].t_s - (o.moving() ? slack : 0.0));
      const Vec2 c1 = o.center_at(tr[b].t_s + (o.moving() ? slack : 0.0));
      if (!(segment_segment_distance(tr[a].position_ne_m, tr[b].position_ne_m, c0, c1) >= o.radius_m + margin)) return false;
    }
    return true;
  };
  out.push_back({tr[0].position_ne_m, tr[0].t_s, tr[0].speed_mps});
  std::size_t a = 0;
  while (a + 1 < tr.size()) {
    std::size_t best = a + 1;
    for (std::size_t b = a + 2; b < tr.size() && ok(a, b); ++b) best = b;
    out.push_back({tr[best].position_ne_m, tr[best].t_s, tr[best].speed_mps});
    a = best;
  }
  return out;
}

TEST(Waypoints, TheLinearDecimationEqualsTheSampleBySampleOneBitForBit) {
  // Random flights: straight stretches with noise, gentle and hard turns, reversals, repeated
  // samples, far from the origin; tolerances from a decimetre to 60 m, with and without
  // (moving) obstacles; and samples exactly on the tolerance.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int trajectories = 0, waypoints = 0;
  for (int n = 0; n < 400; ++n) {
    std::vector<TrajectoryPoint> tr;
    Vec2 p(u01(rng) < 0.2 ? 1e5 * u01(rng) : 0.0, 1000.0 * (u01(rng) - 0.5));
    double chi = 6.3 * u01(rng), turn = 0.0;
    const double step = u01(rng) < 0.1 ? 0.0 : 0.5 + 5.0 * u01(rng);
    const double noise = u01(rng) < 0.5 ? 0.0 : 0.3 * u01(rng);
    const int count = 50 + static_cast<int>(600 * u01(rng));
    for (int k = 0; k < count; ++k) {
      if (u01(rng) < 0.03) turn = (u01(rng) - 0.5) * (u01(rng) < 0.2 ? 1.5 : 0.08);
      if (u01(rng) < 0.01) chi += std::numbers::pi;  // a reversal
      chi += turn;
      p += step * Vec2(std::cos(chi), std::sin(chi)) + noise * Vec2(u01(rng) - 0.5, u01(rng) - 0.5);
      tr.push_back({0.1 * k, p, chi, 25.0, 0.0});
    }
    std::vector<Obstacle> obs;
    if (n % 3 == 1) obs.push_back(obstacle(1, tr[tr.size() / 2].position_ne_m + Vec2(40.0, 0.0), 15.0));
    if (n % 3 == 2) obs.push_back(obstacle(2, tr[tr.size() / 3].position_ne_m, 10.0, Vec2(3.0, -2.0)));
    const double tol = std::pow(10.0, -1.0 + 2.8 * u01(rng));
    const std::vector<Waypoint> fast = decimate_to_waypoints(tr, obs, 2.0, tol, 1.0);
    const std::vector<Waypoint> ref = reference_decimation(tr, obs, 2.0, tol, 1.0);
    ASSERT_EQ(fast.size(), ref.size()) << "trajectory " << n << ", tolerance " << tol;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      ASSERT_EQ(fast[i].position_ne_m, ref[i].position_ne_m) << n << " " << i;
      ASSERT_EQ(fast[i].t_s, ref[i].t_s) << n << " " << i;
    }
    ++trajectories;
    waypoints += static_cast<int>(ref.size());
  }
  EXPECT_EQ(trajectories, 400);
  EXPECT_GT(waypoints, 2000);  // the legs were cut often, not only at the ends

  // A sample exactly at the tolerance from the chord, and one just beyond: kept, then cut.
  const auto three = [](double offset) {
    return std::vector<TrajectoryPoint>{{0.0, Vec2(0, 0), 0.0, 25.0, 0.0},
                                        {0.1, Vec2(5, offset), 0.0, 25.0, 0.0},
                                        {0.2, Vec2(10, 0), 0.0, 25.0, 0.0}};
  };
  EXPECT_EQ(decimate_to_waypoints(three(3.0), {}, 2.0, 3.0, 1.0).size(), 2u);
  EXPECT_EQ(decimate_to_waypoints(three(std::nextafter(3.0, 4.0)), {}, 2.0, 3.0, 1.0).size(), 3u);
  // A non-finite sample is left to the sample-by-sample test, as before.
  std::vector<TrajectoryPoint> bad = three(1.0);
  bad[1].position_ne_m.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(decimate_to_waypoints(bad, {}, 2.0, 3.0, 1.0).size(), reference_decimation(bad, {}, 2.0, 3.0, 1.0).size());
}

}  // namespace
}  // namespace ocp::spp
