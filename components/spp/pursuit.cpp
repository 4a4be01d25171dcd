// Intercept prediction and eq. (36)'s virtual turn-radius obstacle.
#include "pursuit.hpp"

#include <cmath>

namespace ocp::spp {

Intercept predict_intercept(const Vec2& uav_ne_m, double uav_speed_mps, const Vec2& target_ne_m,
                            const Vec2& target_velocity_ne_mps, double max_time_to_go_s) {
  Intercept out;
  const Vec2 r = target_ne_m - uav_ne_m;
  const double a = target_velocity_ne_mps.squaredNorm() - uav_speed_mps * uav_speed_mps;
  const double b = 2.0 * r.dot(target_velocity_ne_mps);
  const double c = r.squaredNorm();
  double tau = -1.0;
  if (c == 0.0) {
    tau = 0.0;
  } else if (std::fabs(a) < 1e-12 * (uav_speed_mps * uav_speed_mps + 1.0)) {
    // Equal speeds: linear, b tau + c = 0.
    if (b < 0.0) tau = -c / b;
  } else {
    const double disc = b * b - 4.0 * a * c;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      // Stable roots of a tau^2 + b tau + c (c > 0).
      const double q = -0.5 * (b + std::copysign(sq, b));
      const double t1 = q / a;
      const double t2 = (q != 0.0) ? c / q : -1.0;
      const double lo = std::fmin(t1, t2);
      const double hi = std::fmax(t1, t2);
      tau = lo >= 0.0 ? lo : hi;
    }
  }
  if (tau >= 0.0 && std::isfinite(tau) && tau <= max_time_to_go_s) {
    out.time_to_go_s = tau;
    out.solved = true;
  } else {
    out.time_to_go_s = max_time_to_go_s;
  }
  out.point_ne_m = target_ne_m + target_velocity_ne_mps * out.time_to_go_s;
  return out;
}

int turn_direction(const Vec2& uav_ne_m, double heading_rad, const Vec2& sink_ne_m) {
  const Vec2 d = sink_ne_m - uav_ne_m;
  const Vec2 h(std::cos(heading_rad), std::sin(heading_rad));
  // z = north + i east: the cross product h x d > 0 for a sink clockwise of the heading seen
  // from above, i.e. to the right (heading increases towards it).
  const double cr = h(0) * d(1) - h(1) * d(0);
  if (cr > 0.0) return 1;
  if (cr < 0.0) return -1;
  return 0;
}

FieldCircle turn_radius_obstacle(const Vec2& uav_ne_m, double heading_rad, const Vec2& sink_ne_m,
                                 double min_turn_radius_m, double gap_m) {
  const int turn = turn_direction(uav_ne_m, heading_rad, sink_ne_m);
  // Right normal of the heading (cos chi, sin chi) in (north, east): (-sin chi, cos chi).
  const Vec2 right(-std::sin(heading_rad), std::cos(heading_rad));
  // Away from the turn: turning right, the circle on the left; turning left, on the right; dead
  // ahead/behind (turn == 0), on the left.
  const double side = turn < 0 ? 1.0 : -1.0;
  FieldCircle c;
  c.radius_m = min_turn_radius_m;
  c.center_ne_m = uav_ne_m + side * (min_turn_radius_m + gap_m) * right;
  return c;
}

}  // namespace ocp::spp
