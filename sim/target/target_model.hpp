// The pursuit target's model and measurement functions (paper, "Pursuit of a Moving Target Using
// SR-SPF + SPP": a target moving along a straight line at constant velocity, V_tar = 15 m/s,
// observed through a pseudorange with sigma_R = 1 m and a bearing with sigma_theta = 1 deg).
// Plain const functions, templated on the scalar, so that the tracker (a 4-state constant-
// velocity filter) reuses exactly what the simulator measures with.
//
//   target state  x = [north, east, v_north, v_east]        [m, m, m/s, m/s]  (TargetStateIndex)
//   UAV position  (north, east)                              [m]   (the aircraft's x, y states)
//   measurement   z = h(x, uav) = [R, theta]                 (RangeBearingIndex)
//       R     = sqrt(dn^2 + de^2),  (dn, de) = target - UAV, the horizontal range [m]
//       theta = atan2(de, dn), bearing from the UAV to the target, from north, positive east
//               (clockwise seen from above), wrapped to (-pi, pi] [rad]
//   dynamics      x_{k+1} = F(dt) x_k, F = [I dt I; 0 I]     (constant velocity)
//
// Range is 2-D (horizontal) on purpose: the tracker's state is horizontal, the target's altitude
// is constant and the UAV's is known, so a horizontal range keeps h a function of the 4 states
// alone and keeps the range informative right down to the overflight (a slant range would be
// dominated by the altitude difference at rendezvous). h and its Jacobian are undefined at zero
// range (the bearing has no direction there); callers must not linearise at R = 0.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <numbers>
#include <type_traits>

namespace ocp::sim {

inline constexpr int kTargetStates = 4;
inline constexpr int kRangeBearingDim = 2;

/// Target state indices.
enum TargetStateIndex : int {
  kTargetNorth = 0,     // [m]
  kTargetEast = 1,      // [m]
  kTargetVelNorth = 2,  // [m/s]
  kTargetVelEast = 3,   // [m/s]
};

/// Measurement indices.
enum RangeBearingIndex : int {
  kRange = 0,    // horizontal range [m]
  kBearing = 1,  // bearing from north, positive east, (-pi, pi] [rad]
};

template <typename T>
using TargetState = Eigen::Matrix<T, kTargetStates, 1>;
template <typename T>
using RangeBearing = Eigen::Matrix<T, kRangeBearingDim, 1>;
template <typename T>
using PositionNe = Eigen::Matrix<T, 2, 1>;

/// The angle a + 2 pi k in (-pi, pi] (with pi the double nearest to it). NaN and infinities give
/// NaN. Exact: std::remainder is computed without rounding.
inline double wrap_angle(double a_rad) {
  double r = std::remainder(a_rad, 2.0 * std::numbers::pi);  // in [-pi, pi]
  if (r <= -std::numbers::pi) r += 2.0 * std::numbers::pi;
  return r;
}

/// One constant-velocity step of dt_s.
template <typename T>
TargetState<T> constant_velocity_step(const TargetState<T>& x, double dt_s) {
  TargetState<T> out = x;
  out(kTargetNorth) = x(kTargetNorth) + x(kTargetVelNorth) * dt_s;
  out(kTargetEast) = x(kTargetEast) + x(kTargetVelEast) * dt_s;
  return out;
}

/// The transition matrix F(dt) of constant_velocity_step.
inline Eigen::Matrix4d constant_velocity_transition(double dt_s) {
  Eigen::Matrix4d f = Eigen::Matrix4d::Identity();
  f(kTargetNorth, kTargetVelNorth) = dt_s;
  f(kTargetEast, kTargetVelEast) = dt_s;
  return f;
}

/// z = h(x, uav) = [horizontal range, bearing] (see the header comment). U may differ from T
/// (e.g. a double UAV position with an AutoDiff target state). For floating-point T the bearing
/// is wrapped to (-pi, pi]; for other scalars (AutoDiff) it is atan2's value, which differs only
/// for a target due south within rounding (0 > de > about -1e-16 |dn|), where it is -pi, not pi.
template <typename T, typename U>
RangeBearing<T> range_bearing(const TargetState<T>& target, const PositionNe<U>& uav_position_ne_m) {
  using std::atan2;
  using std::sqrt;
  const T dn = target(kTargetNorth) - uav_position_ne_m(0);
  // + 0.0 turns a -0 east offset into +0, so a target due south has bearing +pi, not -pi.
  const T de = (target(kTargetEast) - uav_position_ne_m(1)) + 0.0;
  RangeBearing<T> z;
  z(kRange) = sqrt(dn * dn + de * de);
  z(kBearing) = atan2(de, dn);
  if constexpr (std::is_floating_point_v<T>) z(kBearing) = wrap_angle(z(kBearing));
  return z;
}

/// dh/dx at (x, uav), 2 x 4:
///     [ dn/R     de/R    0 0 ]
///     [ -de/R^2  dn/R^2  0 0 ]
/// (the velocities do not enter h). Undefined (division by zero) at R = 0.
template <typename T, typename U>
Eigen::Matrix<T, kRangeBearingDim, kTargetStates> range_bearing_jacobian(
    const TargetState<T>& target, const PositionNe<U>& uav_position_ne_m) {
  using std::sqrt;
  const T dn = target(kTargetNorth) - uav_position_ne_m(0);
  const T de = target(kTargetEast) - uav_position_ne_m(1);
  const T r2 = dn * dn + de * de;
  const T r = sqrt(r2);
  Eigen::Matrix<T, kRangeBearingDim, kTargetStates> h;
  h.setZero();
  h(kRange, kTargetNorth) = dn / r;
  h(kRange, kTargetEast) = de / r;
  h(kBearing, kTargetNorth) = -de / r2;
  h(kBearing, kTargetEast) = dn / r2;
  return h;
}

/// dh/d(uav north, east), 2 x 2: the negative of the position columns of range_bearing_jacobian
/// (for a tracker that accounts for the UAV's own position uncertainty).
template <typename T, typename U>
Eigen::Matrix<T, kRangeBearingDim, 2> range_bearing_jacobian_uav(
    const TargetState<T>& target, const PositionNe<U>& uav_position_ne_m) {
  return -range_bearing_jacobian(target, uav_position_ne_m).template leftCols<2>();
}

}  // namespace ocp::sim
