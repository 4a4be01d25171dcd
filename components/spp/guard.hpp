// The SPP's obstacles and the clearance guard: the exact test the planner applies to every path
// option before it may be returned (README.md, "The guarantee"). Middleware-free: std and Eigen.
//
// A path is a sequence of samples (p_k, t_k) flown piecewise linearly: between two samples the
// vehicle moves at constant velocity from p_k to p_{k+1}. An obstacle is a circle whose centre
// moves at constant velocity. Over one segment the relative position r(t) = p(t) - c(t) is then
// linear in t, so its minimum norm over the segment has a closed form (no sampling): the guard is
// exact for that model, for static and moving obstacles alike.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <span>

namespace ocp::spp {

/// A circular obstacle in the horizontal plane (a vertical cylinder; altitude is not used). The
/// centre moves at constant velocity: centre_at(t) = center_ne_m + velocity_ne_mps (t - t_ref_s).
struct Obstacle {
  std::uint32_t id = 0;
  Eigen::Vector2d center_ne_m = Eigen::Vector2d::Zero();      // (north, east) at t_ref_s [m]
  Eigen::Vector2d velocity_ne_mps = Eigen::Vector2d::Zero();  // zero for a fixed obstacle
  double radius_m = 0.0;
  double t_ref_s = 0.0;  // the time center_ne_m refers to [s]

  Eigen::Vector2d center_at(double t_s) const {
    return center_ne_m + velocity_ne_mps * (t_s - t_ref_s);
  }
  bool moving() const { return velocity_ne_mps.squaredNorm() > 0.0; }
};

/// min over t in [ta, tb] of |p(t) - c(t)|, p moving linearly from a (at ta) to b (at tb), c the
/// obstacle's centre. With tb == ta the segment is taken whole against the centre at ta.
double min_center_distance(const Obstacle& o, const Eigen::Vector2d& a, double ta,
                           const Eigen::Vector2d& b, double tb);

/// Distance between two segments p0-p1 and q0-q1 (0 when they intersect).
double segment_segment_distance(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1,
                                const Eigen::Vector2d& q0, const Eigen::Vector2d& q1);

struct Intrusion {
  bool clear = true;                 // no segment comes closer than radius + margin
  int obstacle = -1;                 // index of the first obstacle entered (when !clear)
  std::size_t segment = 0;           // index of the first segment that enters
  double clearance_m = std::numeric_limits<double>::infinity();  // min (distance - radius - margin)
};

/// Checks one segment (a at ta to b at tb) against every obstacle inflated by margin_m; updates
/// `result` (clearance, and the first intrusion). Returns false when the segment enters.
bool check_segment(std::span<const Obstacle> obstacles, double margin_m, const Eigen::Vector2d& a,
                   double ta, const Eigen::Vector2d& b, double tb, std::size_t segment_index,
                   Intrusion& result);

/// The whole piecewise-linear path (points[k] at t_s[k]); stops at the first intrusion.
Intrusion check_path(std::span<const Eigen::Vector2d> points, std::span<const double> t_s,
                     std::span<const Obstacle> obstacles, double margin_m);

}  // namespace ocp::spp
