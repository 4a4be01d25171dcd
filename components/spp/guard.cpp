// Exact clearance of piecewise-linear paths against circles moving at constant velocity.
#include "guard.hpp"

#include <algorithm>
#include <cmath>

namespace ocp::spp {

using Eigen::Vector2d;

double min_center_distance(const Obstacle& o, const Vector2d& a, double ta, const Vector2d& b,
                           double tb) {
  // r(tau) = r0 + tau (r1 - r0), tau in [0, 1]: both the path point and the centre are linear in
  // time over the segment, hence so is their difference.
  const Vector2d r0 = a - o.center_at(ta);
  const Vector2d r1 = b - o.center_at(tb);
  const Vector2d d = r1 - r0;
  const double dd = d.squaredNorm();
  double tau = 0.0;
  if (dd > 0.0) tau = std::clamp(-r0.dot(d) / dd, 0.0, 1.0);
  return (r0 + tau * d).norm();
}

namespace {
double point_segment(const Vector2d& q, const Vector2d& a, const Vector2d& b) {
  const Vector2d ab = b - a;
  const double l2 = ab.squaredNorm();
  double u = 0.0;
  if (l2 > 0.0) u = std::clamp((q - a).dot(ab) / l2, 0.0, 1.0);
  return (a + u * ab - q).norm();
}
double cross(const Vector2d& u, const Vector2d& v) { return u(0) * v(1) - u(1) * v(0); }
}  // namespace

double segment_segment_distance(const Vector2d& p0, const Vector2d& p1, const Vector2d& q0,
                                const Vector2d& q1) {
  // Proper intersection: the endpoints of each segment lie on opposite sides of the other.
  const double d1 = cross(p1 - p0, q0 - p0);
  const double d2 = cross(p1 - p0, q1 - p0);
  const double d3 = cross(q1 - q0, p0 - q0);
  const double d4 = cross(q1 - q0, p1 - q0);
  if (((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) &&
      ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))) {
    return 0.0;
  }
  // Otherwise the minimum is attained at an endpoint of one of them (touching and collinear
  // cases included: the endpoint distance is then 0).
  return std::min({point_segment(p0, q0, q1), point_segment(p1, q0, q1), point_segment(q0, p0, p1),
                   point_segment(q1, p0, p1)});
}

bool check_segment(std::span<const Obstacle> obstacles, double margin_m, const Vector2d& a,
                   double ta, const Vector2d& b, double tb, std::size_t segment_index,
                   Intrusion& result) {
  bool ok = true;
  for (std::size_t j = 0; j < obstacles.size(); ++j) {
    const Obstacle& o = obstacles[j];
    const double c = min_center_distance(o, a, ta, b, tb) - (o.radius_m + margin_m);
    result.clearance_m = std::min(result.clearance_m, c);
    // Not finite (a NaN position) counts as an intrusion: never accept what cannot be checked.
    if (!(c >= 0.0)) {
      if (result.clear) {
        result.clear = false;
        result.obstacle = static_cast<int>(j);
        result.segment = segment_index;
      }
      ok = false;
    }
  }
  return ok;
}

Intrusion check_path(std::span<const Vector2d> points, std::span<const double> t_s,
                     std::span<const Obstacle> obstacles, double margin_m) {
  Intrusion r;
  const std::size_t n = std::min(points.size(), t_s.size());
  if (n == 1) {
    check_segment(obstacles, margin_m, points[0], t_s[0], points[0], t_s[0], 0, r);
  }
  for (std::size_t k = 0; k + 1 < n; ++k) {
    if (!check_segment(obstacles, margin_m, points[k], t_s[k], points[k + 1], t_s[k + 1], k, r)) {
      break;
    }
  }
  return r;
}

}  // namespace ocp::spp
