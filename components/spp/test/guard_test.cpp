// The clearance guard (guard.hpp) against brute force: dense sampling of the same segments.
#include "guard.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace ocp::spp {
namespace {

using Eigen::Vector2d;

TEST(Guard, MinCenterDistanceMatchesDenseSamplingForMovingObstacles) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  for (int trial = 0; trial < 500; ++trial) {
    Obstacle o;
    o.center_ne_m = Vector2d(u(rng), u(rng));
    o.velocity_ne_mps = trial % 3 == 0 ? Vector2d::Zero() : Vector2d(0.2 * u(rng), 0.2 * u(rng));
    o.t_ref_s = 0.01 * u(rng);
    const Vector2d a(u(rng), u(rng));
    const Vector2d b(u(rng), u(rng));
    const double ta = 0.05 * u(rng);
    const double tb = ta + 0.1 + std::fabs(0.05 * u(rng));
    // Plain doubles: the brute force must stay cheap also without optimization.
    const Vector2d c0 = o.center_at(ta);
    const Vector2d c1 = o.center_at(tb);
    const double r0x = a(0) - c0(0), r0y = a(1) - c0(1);
    const double dx = (b(0) - c1(0)) - r0x, dy = (b(1) - c1(1)) - r0y;
    double brute = 1e300;
    for (int i = 0; i <= 4000; ++i) {
      const double s = i / 4000.0;
      const double ex = r0x + s * dx, ey = r0y + s * dy;
      brute = std::min(brute, std::sqrt(ex * ex + ey * ey));
    }
    const double exact = min_center_distance(o, a, ta, b, tb);
    EXPECT_LE(exact, brute + 1e-9);  // never optimistic
    // The sampled minimum is at most half a sample's travel above the true one.
    EXPECT_NEAR(exact, brute, 0.5 * std::hypot(dx, dy) / 4000.0 + 1e-9);
  }
}

TEST(Guard, SegmentSegmentDistanceMatchesDenseSampling) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (int trial = 0; trial < 500; ++trial) {
    const Vector2d p0(u(rng), u(rng)), p1(u(rng), u(rng)), q0(u(rng), u(rng)), q1(u(rng), u(rng));
    // Sample one segment densely; the distance from each sample to the other segment is exact.
    // Plain doubles: cheap also without optimization.
    const double ex = q1(0) - q0(0), ey = q1(1) - q0(1);
    const double e2 = ex * ex + ey * ey;
    double brute = 1e300;
    for (int i = 0; i <= 2000; ++i) {
      const double s = i / 2000.0;
      const double px = p0(0) + s * (p1(0) - p0(0)) - q0(0);
      const double py = p0(1) + s * (p1(1) - p0(1)) - q0(1);
      const double w = std::clamp((px * ex + py * ey) / e2, 0.0, 1.0);
      const double dx = w * ex - px, dy = w * ey - py;
      brute = std::min(brute, std::sqrt(dx * dx + dy * dy));
    }
    const double d = segment_segment_distance(p0, p1, q0, q1);
    EXPECT_LE(d, brute + 1e-12);
    EXPECT_NEAR(d, brute, 0.5 * (p1 - p0).norm() / 2000.0 + 1e-9);
  }
}

TEST(Guard, CatchesASegmentThatCrossesACircleBetweenItsEndpoints) {
  // Both endpoints are far outside; only the middle of the segment enters: a check of the
  // samples alone would miss it.
  Obstacle o;
  o.id = 9;
  o.center_ne_m = Vector2d(50, 0);
  o.radius_m = 10;
  const std::vector<Vector2d> pts = {Vector2d(0, 0), Vector2d(100, 3)};
  const std::vector<double> t = {0, 4};
  const Intrusion in = check_path(pts, t, std::span<const Obstacle>(&o, 1), 0.0);
  EXPECT_FALSE(in.clear);
  EXPECT_EQ(in.obstacle, 0);
  EXPECT_LT(in.clearance_m, -8.0);
  // A margin turns a clear segment into an intrusion.
  const std::vector<Vector2d> pts2 = {Vector2d(0, 12), Vector2d(100, 12)};
  EXPECT_TRUE(check_path(pts2, t, std::span<const Obstacle>(&o, 1), 1.0).clear);
  EXPECT_FALSE(check_path(pts2, t, std::span<const Obstacle>(&o, 1), 3.0).clear);
}

TEST(Guard, MovingObstacleIsCheckedAtTheSameTime) {
  // The obstacle crosses the path's line, but after the vehicle has passed: clear. Shifted in
  // time so that they meet: not clear.
  Obstacle o;
  o.center_ne_m = Vector2d(50, -100);
  o.velocity_ne_mps = Vector2d(0, 10);  // reaches the line east = 0 at t = 10 s
  o.radius_m = 10;
  const std::vector<Vector2d> pts = {Vector2d(0, 0), Vector2d(100, 0)};
  const std::vector<double> early = {0, 4};    // passes north = 50 at t = 2 s
  const std::vector<double> late = {8, 12};    // at t = 10 s
  EXPECT_TRUE(check_path(pts, early, std::span<const Obstacle>(&o, 1), 0.0).clear);
  EXPECT_FALSE(check_path(pts, late, std::span<const Obstacle>(&o, 1), 0.0).clear);
}

TEST(Guard, NonFiniteSegmentIsNeverClear) {
  Obstacle o;
  o.radius_m = 1;
  const std::vector<Vector2d> pts = {Vector2d(10, 10), Vector2d(std::nan(""), 0)};
  const std::vector<double> t = {0, 1};
  EXPECT_FALSE(check_path(pts, t, std::span<const Obstacle>(&o, 1), 0.0).clear);
}

}  // namespace
}  // namespace ocp::spp
