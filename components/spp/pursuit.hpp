// Target pursuit with the SPP (the paper's "Pursuit of a Moving Target Using SR-SPF + SPP", eq.
// (36)): the sink is the target's constant-velocity predicted position at the estimated time of
// rendezvous, and a virtual obstacle of radius R_min (the UAV's minimum turn radius) is placed
// beside the UAV,
//   (36)  omega(z) = -C ln(z) - C ln(R_min^2 / (z - b_side) + conj(b_side)),
// so that the stream direction at the UAV starts along the UAV's heading and the first turn has a
// radius of the order of R_min instead of an instantaneous heading change towards the target.
// Pure functions; the Planner calls them for a Goal of kind kTarget. Middleware-free.
#pragma once

#include "streamline.hpp"

namespace ocp::spp {

struct Intercept {
  Vec2 point_ne_m = Vec2::Zero();  // target position at t_now + time_to_go_s
  double time_to_go_s = 0.0;
  bool solved = false;             // false: no rendezvous at constant speeds (the target outruns
                                   // the UAV): time_to_go_s is then max_time_to_go_s
};

/// The earliest tau >= 0 with |target + v tau - uav| = V tau (both straight, constant speed):
/// (|v|^2 - V^2) tau^2 + 2 r.v tau + |r|^2 = 0, r = target - uav; capped at max_time_to_go_s.
Intercept predict_intercept(const Vec2& uav_ne_m, double uav_speed_mps, const Vec2& target_ne_m,
                            const Vec2& target_velocity_ne_mps, double max_time_to_go_s);

/// +1 when the sink is to the right of the heading (a right turn, heading increasing), -1 left,
/// 0 exactly on the heading line (dead ahead or behind).
int turn_direction(const Vec2& uav_ne_m, double heading_rad, const Vec2& sink_ne_m);

/// Eq. (36)'s circle b_side: radius R_min, centre at uav + (R_min + gap_m) n, n the unit normal to
/// the heading on the side away from the turn towards the sink (for a sink dead ahead or
/// behind: the left side). gap_m > 0 keeps the UAV off the circle: started on it, the streamline
/// runs along the circle into its rear stagnation point (README.md, "Pursuit").
FieldCircle turn_radius_obstacle(const Vec2& uav_ne_m, double heading_rad, const Vec2& sink_ne_m,
                                 double min_turn_radius_m, double gap_m);

}  // namespace ocp::spp
