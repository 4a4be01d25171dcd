// Tests of the NMPC controller's cycle (controller.hpp): the reference x_pla,k from a path and
// from the original track, the obstacles enlarged by the set's support and half the span, the
// fallbacks (previous feasible plan, least violating plan, wings level), and that no input,
// however bad, gives a non-finite command.
#include "controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace ocp::nmpc {
namespace {

using namespace ocp::aircraft;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

ControllerParams params() {
  ControllerParams p;
  p.max_time_s = 5.0;
  p.max_evaluations = 400;
  p.altitude_m = 100.0;
  return p;
}

CycleInput level_flight(const NmpcController& c) {
  CycleInput in;
  in.t_s = 10.0;
  in.x0 = c.trim().state;
  in.x0(kH) = 100.0;
  in.u_applied = c.trim().input;
  for (int i = 0; i <= 60; ++i)  // north along east = 0, 25 m/s
    in.path.push_back({in.t_s + 0.5 * i, Eigen::Vector3d(12.5 * i, 0.0, 100.0), 25.0});
  return in;
}

TEST(NmpcController, TheReferenceFollowsThePathFromTheNearestPointAtItsSpeed) {
  const NmpcController c(params());
  aircraft::StateVector<double> x = c.trim().state;
  x(kX) = 100.0;
  x(kY) = 7.0;  // beside the path
  x(kH) = 100.0;
  std::vector<PathSample> path;
  for (int i = 0; i <= 40; ++i) path.push_back({0.5 * i, Eigen::Vector3d(12.5 * i, 0.0, 100.0), 25.0});
  const std::vector<Vec> ref = c.reference(x, path);
  ASSERT_EQ(ref.size(), 21u);
  for (int k = 0; k <= 20; ++k) {
    EXPECT_NEAR(ref[static_cast<std::size_t>(k)](kX), 100.0 + 25.0 * 0.4 * k, 1e-9);
    EXPECT_NEAR(ref[static_cast<std::size_t>(k)](kY), 0.0, 1e-9);
    EXPECT_NEAR(ref[static_cast<std::size_t>(k)](kPhi), 0.0, 1e-12);  // a straight path: wings level
    EXPECT_NEAR(ref[static_cast<std::size_t>(k)](kPsi), 0.0, 1e-12);
  }
  // A circle of 100 m radius flown at 25 m/s asks for tan(phi) = V^2 / (g R).
  path.clear();
  for (int i = 0; i <= 200; ++i) {
    const double a = 0.25 * i / 4.0;  // 25 m/s on a 100 m circle: 0.25 rad/s
    path.push_back({0.25 * i, Eigen::Vector3d(100.0 * std::sin(a), 100.0 * (1.0 - std::cos(a)), 100.0), 25.0});
  }
  x(kX) = 0.0;
  x(kY) = 0.0;
  const std::vector<Vec> turn = c.reference(x, path);
  EXPECT_NEAR(turn[10](kPhi), std::atan(25.0 * 25.0 / (9.80665 * 100.0)), 0.03);
}

TEST(NmpcController, ObstaclesAreEnlargedByTheSetsSupportAndHalfTheSpan) {
  ControllerParams p = params();
  p.max_evaluations = 3000;
  NmpcController c(p);
  CycleInput in = level_flight(c);
  in.obstacles = {{in.x0(kX) + 150.0, 15.0, 20.0}};
  // A set whose position ellipse has semi-axes 6 m north and 2 m east: its support along the
  // direction to the obstacle, |diag(6, 2) d|.
  Eigen::MatrixXd L = Eigen::MatrixXd::Identity(12, 12) * 0.01;
  L(kX, kX) = 6.0;
  L(kY, kY) = 2.0;
  in.set_sqrt_shape = L;
  const CycleOutput out = c.cycle(in);
  const Eigen::Vector2d dir = Eigen::Vector2d(150.0, 15.0).normalized();
  EXPECT_NEAR(out.obstacle_margin_m, std::hypot(6.0 * dir.x(), 2.0 * dir.y()) + 1.52, 1e-9);
  ASSERT_TRUE(out.plan.feasible) << to_string(out.plan.status);
  EXPECT_EQ(out.fallback, CycleOutput::Fallback::kNone);
  EXPECT_GE(out.min_clearance_m, -1e-6);  // clear of the enlarged circle at every predicted step
  for (std::size_t k = 1; k < out.plan.x.size(); ++k)
    EXPECT_GE(std::hypot(out.plan.x[k](kX) - in.obstacles[0].north_m, out.plan.x[k](kY) - 15.0), 20.0 + out.obstacle_margin_m - 1e-6);
  EXPECT_FALSE(out.no_set);
  // Without a set only the half span (and the extra margin) enlarges it.
  in.set_sqrt_shape.resize(0, 0);
  NmpcController d(p);
  const CycleOutput no_set = d.cycle(in);
  EXPECT_TRUE(no_set.no_set);
  EXPECT_NEAR(no_set.obstacle_margin_m, 1.52, 1e-12);
}

TEST(NmpcController, AfterTheObstacleTheReferenceIsTheOriginalTrack) {
  ControllerParams p = params();
  p.track_heading_rad = 0.0;  // north through the origin
  NmpcController c(p);
  CycleInput in = level_flight(c);
  for (PathSample& s : in.path) s.position_neu_m.y() = 40.0;  // a path beside the track
  in.x0(kY) = 30.0;
  in.obstacles = {{in.x0(kX) - 200.0, 0.0, 30.0}};  // behind: the track is the reference
  const CycleOutput out = c.cycle(in);
  EXPECT_TRUE(out.on_track);
  EXPECT_NEAR(out.reference_x.back()(kY), 0.0, 1e-9);
  in.obstacles = {{in.x0(kX) + 150.0, 0.0, 30.0}};  // ahead: the planner's path
  const CycleOutput ahead = c.cycle(in);
  EXPECT_FALSE(ahead.on_track);
  EXPECT_NEAR(ahead.reference_x.back()(kY), 40.0, 1e-9);
}

TEST(NmpcController, AnInfeasibleProblemFliesThePreviousPlanOrTheLeastViolatingOne) {
  ControllerParams p = params();
  p.max_evaluations = 60;
  NmpcController c(p);
  CycleInput in = level_flight(c);
  const CycleOutput first = c.cycle(in);
  ASSERT_TRUE(first.plan.feasible);
  // 16 m/s, below the 18 m/s bound and too slow to regain it in one step: nothing is feasible,
  // and the last plan (which clears every obstacle) flies at this time.
  in.t_s += 0.05;
  in.x0(kV) = 16.0;
  const CycleOutput second = c.cycle(in);
  EXPECT_FALSE(second.plan.feasible);
  EXPECT_EQ(second.plan.status, Status::kNoFeasiblePlan);
  EXPECT_EQ(second.fallback, CycleOutput::Fallback::kPreviousPlan);
  EXPECT_EQ(second.command, first.plan.u[0]);  // 0.05 s on: still the plan's first step
  // An obstacle appears round the aircraft: the last plan runs into it, so this solve's least
  // violating plan flies.
  in.x0(kV) = c.trim().state(kV);
  in.obstacles = {{in.x0(kX) + 20.0, in.x0(kY), 40.0}};
  const CycleOutput third = c.cycle(in);
  EXPECT_FALSE(third.plan.feasible);
  EXPECT_EQ(third.fallback, CycleOutput::Fallback::kLeastViolation);
  EXPECT_EQ(third.command, third.plan.u[0]);
  // Past the last plan's horizon, nothing feasible and no obstacle: the least violating plan.
  in.t_s += 20.0;
  in.obstacles.clear();
  in.x0(kV) = 16.0;
  const CycleOutput late = c.cycle(in);
  EXPECT_EQ(late.fallback, CycleOutput::Fallback::kLeastViolation);
  EXPECT_TRUE(late.command.allFinite());
}

TEST(NmpcController, NonFiniteInputsGiveAFlaggedFallbackNeverANonFiniteCommand) {
  NmpcController c(params());
  CycleInput in = level_flight(c);
  in.x0(kV) = kNan;
  const CycleOutput a = c.cycle(in);
  EXPECT_EQ(a.plan.status, Status::kInvalidInput);
  EXPECT_NE(a.fallback, CycleOutput::Fallback::kNone);
  EXPECT_TRUE(a.command.allFinite());
  in = level_flight(c);
  in.path[3].position_neu_m.x() = kNan;    // a bad path point is left out
  in.obstacles = {{kNan, 0.0, 30.0}};      // a bad obstacle is left out
  in.u_applied->setConstant(kNan);         // no rate bound's u_{-1}
  Eigen::MatrixXd L = Eigen::MatrixXd::Identity(12, 12);
  L(0, 0) = kNan;                          // a bad set: treated as none
  in.set_sqrt_shape = L;
  const CycleOutput b = c.cycle(in);
  EXPECT_TRUE(b.command.allFinite());
  EXPECT_TRUE(b.no_set);
  EXPECT_TRUE(b.plan.feasible) << to_string(b.plan.status);
}

TEST(NmpcController, ParametersThatDefineNoProblemAreRejected) {
  ControllerParams p = params();
  p.move_blocks = {5, 5};  // sums to 10, not 20
  EXPECT_THROW(NmpcController{p}, std::invalid_argument);
  p = params();
  p.alpha = 1.0;
  EXPECT_THROW(NmpcController{p}, std::invalid_argument);
  p = params();
  p.horizon = 0;
  p.move_blocks.clear();
  EXPECT_THROW(NmpcController{p}, std::invalid_argument);
}

}  // namespace
}  // namespace ocp::nmpc
