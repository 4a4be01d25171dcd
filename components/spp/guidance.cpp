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

void WindEstimate::update(double dt_s, const Vec2& v, double heading_rad, double airspeed_mps) {
  const Vec2 w = v - airspeed_mps * Vec2(std::cos(heading_rad), std::sin(heading_rad));
  if (!w.allFinite() || !(dt_s >= 0.0)) return;
  if (!started_) {
    wind_ = w;
    started_ = true;
    return;
  }
  wind_ += (w - wind_) * std::min(1.0, dt_s / tau_s_);
}

double ground_turn_radius_m(double min_turn_radius_m, double airspeed_mps, double wind_speed_mps) {
  if (!(airspeed_mps > 1.0) || !std::isfinite(wind_speed_mps)) return min_turn_radius_m;
  const double k = (airspeed_mps + std::fabs(wind_speed_mps)) / airspeed_mps;
  return min_turn_radius_m * k * k;
}

bool GoAround::update(const UavState& u, const Vec2& target, const Vec2& target_velocity, double range_m,
                      double ahead_angle_rad) {
  const Vec2 los = target - u.position_ne_m;
  const double range = los.norm();
  const Vec2 course(std::cos(u.heading_rad), std::sin(u.heading_rad));
  const double cos_off = range > 1e-6 ? los.dot(course) / range : 1.0;
  if (active_) {
    if (range >= range_m) {
      active_ = false;
      armed_ = false;
    }
    return active_;
  }
  if (!armed_) {
    if (cos_off >= std::cos(ahead_angle_rad)) armed_ = true;
    return false;
  }
  if (range_m > 0.0 && range < range_m && cos_off < 0.0) {
    active_ = true;
    ++count_;
    // The side of the target's track the UAV is on (a target at rest: the side of the UAV's
    // course the target is not on).
    const Vec2 along = target_velocity.norm() > 0.5 ? Vec2(target_velocity.normalized()) : course;
    const double cross = along.x() * (-los.y()) - along.y() * (-los.x());
    side_ = cross >= 0.0 ? 1.0 : -1.0;
  }
  return active_;
}

Vec2 GoAround::direction(const UavState& u, const Vec2& target_velocity) const {
  const Vec2 course(std::cos(u.heading_rad), std::sin(u.heading_rad));
  const double vt = target_velocity.norm();
  const Vec2 along = vt > 0.5 ? Vec2(target_velocity / vt) : course;
  const Vec2 right(-along.y(), along.x());  // 90 deg to the right of `along` (north-east)
  const double speed = std::max(u.speed_mps, 1.0);
  // Keep pace along the target's course; the rest of the ground speed sideways.
  const double a = vt > 0.5 ? std::min(vt / speed, 0.9) : 0.0;
  return (a * along + std::sqrt(1.0 - a * a) * side_ * right).normalized();
}

std::vector<Waypoint> go_around_waypoints(const UavState& u, const Vec2& direction, double length_m, double now_s) {
  const double speed = std::max(u.speed_mps, 1.0);
  const double l = std::max(length_m, 1.0);
  return {Waypoint{u.position_ne_m, now_s, u.speed_mps}, Waypoint{u.position_ne_m + direction * l, now_s + l / speed, u.speed_mps}};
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
  // The aim point: the intercept, with its offset from the present ground course line scaled by
  // aim_gain (> 1 turns harder on a predicted miss, as proportional navigation with N > 1 does:
  // the flight computer's course loop alone corrects a small lateral offset too slowly near the
  // pass). Re-aimed every cycle, the extra offset vanishes as the miss does.
  const Vec2 on_course = u.position_ne_m + course * d.dot(course);
  const Vec2 aim = on_course + (in.point_ne_m - on_course) * std::max(o.aim_gain, 0.0);
  const Vec2 da = aim - u.position_ne_m;
  const double dist_aim = std::max(da.norm(), 1e-3);
  const Vec2 run = aim + da / dist_aim * std::max(o.run_through_m, 1.0);
  const double t0 = now_s, t1 = t0 + in.time_to_go_s, t2 = t1 + std::max(o.run_through_m, 1.0) / std::max(u.speed_mps, 1.0);
  const std::array<Vec2, 3> pts{u.position_ne_m, aim, run};
  const std::array<double, 3> ts{t0, t1, t2};
  if (!obstacles.empty() && !check_path(pts, ts, obstacles, o.safety_margin_m).clear) return std::nullopt;
  std::vector<Waypoint> out;
  for (std::size_t i = 0; i < pts.size(); ++i) out.push_back(Waypoint{pts[i], ts[i], u.speed_mps});
  return out;
}

}  // namespace ocp::spp
