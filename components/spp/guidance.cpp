#include "guidance.hpp"

#include <algorithm>
#include <array>

namespace ocp::spp {

UavState uav_over_ground(const Vec2& position_ne_m, double altitude_m, double heading_rad,
                         double airspeed_mps, std::optional<Vec2> gps_velocity_ne_mps) {
  UavState u;
  u.position_ne_m = position_ne_m;
  u.altitude_m = altitude_m;
  u.heading_rad = heading_rad;
  u.speed_mps = airspeed_mps;
  if (gps_velocity_ne_mps) {
    const Vec2& v = *gps_velocity_ne_mps;
    const double speed = std::hypot(v[0], v[1]);
    if (std::isfinite(speed) && speed > 1.0) {
      u.heading_rad = std::atan2(v[1], v[0]);
      u.speed_mps = speed;
    }
  }
  return u;
}

void run_through(std::vector<Waypoint>& waypoints, double run_through_m) {
  if (!(run_through_m > 0.0) || waypoints.size() < 2) return;
  const Waypoint& a = waypoints[waypoints.size() - 2];
  const Waypoint& b = waypoints.back();
  const Vec2 d = b.position_ne_m - a.position_ne_m;
  if (d.norm() > 1e-6) {
    Waypoint c = b;
    c.position_ne_m = b.position_ne_m + d.normalized() * run_through_m;
    c.t_s = b.t_s + run_through_m / std::max(b.speed_mps, 1.0);
    waypoints.push_back(c);
  }
}

std::size_t advance_waypoint(std::span<const Waypoint> w, std::size_t current, const Vec2& p,
                             double pass_radius_m) {
  while (current >= 1 && current + 1 < w.size()) {
    const Vec2 a = w[current - 1].position_ne_m, b = w[current].position_ne_m;
    const Vec2 ab = b - a;
    const double len2 = ab.squaredNorm();
    const double along = len2 > 0.0 ? (p - a).dot(ab) / len2 : 1.0;
    if ((p - b).norm() < pass_radius_m || along >= 1.0) {
      ++current;
    } else {
      break;
    }
  }
  return current;
}

std::optional<std::vector<Waypoint>> terminal_waypoints(const UavState& u, const Vec2& p, const Vec2& v,
                                                        double now_s, std::span<const Obstacle> obstacles,
                                                        const TerminalOptions& o) {
  if (o.range_m <= 0.0 || (p - u.position_ne_m).norm() > o.range_m) return std::nullopt;
  const Intercept in = predict_intercept(u.position_ne_m, u.speed_mps, p, v, o.max_time_to_go_s);
  const Vec2 d = in.point_ne_m - u.position_ne_m;
  const double dist = d.norm();
  if (!in.solved || dist < 1e-3) return std::nullopt;
  const Vec2 course(std::cos(u.heading_rad), std::sin(u.heading_rad));
  if (d.dot(course) < dist * std::cos(o.max_angle_rad)) return std::nullopt;
  // Reachable: outside the circle of radius R_min the UAV turns on towards it (inside it, a
  // direct leg would circle it: eq. 36's case, the planner's). `side`: the unit normal to the
  // course on the intercept's side (north-east: (-e, n) is 90 deg to the right).
  const double r_min = o.min_turn_radius_m;
  const Vec2 side = Vec2(-course.y(), course.x()) * (course.x() * d.y() - course.y() * d.x() >= 0.0 ? 1.0 : -1.0);
  if ((in.point_ne_m - (u.position_ne_m + r_min * side)).norm() < r_min) return std::nullopt;
  const Vec2 run = in.point_ne_m + d / dist * std::max(o.run_through_m, 1.0);
  const double t0 = now_s, t1 = t0 + in.time_to_go_s, t2 = t1 + std::max(o.run_through_m, 1.0) / std::max(u.speed_mps, 1.0);
  const std::array<Vec2, 3> pts{u.position_ne_m, in.point_ne_m, run};
  const std::array<double, 3> ts{t0, t1, t2};
  if (!obstacles.empty() && !check_path(pts, ts, obstacles, o.safety_margin_m).clear) return std::nullopt;
  std::vector<Waypoint> out;
  for (std::size_t i = 0; i < pts.size(); ++i) out.push_back(Waypoint{pts[i], ts[i], u.speed_mps});
  return out;
}

}  // namespace ocp::spp
