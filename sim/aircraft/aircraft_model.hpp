// SeaScan nonlinear 6-DOF aircraft model: the one model shared by the simulator, the estimators
// (SR-SPF, SR-ESMF) and the NMPC.
//
//   state  x = [V alpha q theta p phi r psi beta x y h]   (paper eq. 32, this order)
//   input  u = [T delta_e delta_a delta_r delta_f]        (paper eq. 33, this order)
//   wind   w = [w_N w_E w_D]                              (paper eq. 34's w_k)
//   xdot = dynamics(x, u, w, params)       continuous time
//   x_{k+1} = rk4_step(x, u, w, params, dt)  paper eq. (34) as one RK4 step with u, w held
//   c = aero_coefficients(x, u, params)      the six coefficients of eq. (35)
//   dynamics_from_coefficients(x, u, c, w, params), rk4_step_from_coefficients(...),
//   specific_force_from_coefficients(x, u, c, params): the same equations with the six
//     coefficient values given (the SR-SPF's "two-step" estimator carries them as states);
//     dynamics() is dynamics_from_coefficients() at c = aero_coefficients(), one implementation
//
// Frames and units (SI, angles in rad):
//  - earth frame: local North-East-Down, flat earth, constant gravity; the position states are
//    x = north [m], y = east [m], h = altitude = -down [m] (up positive);
//  - body frame: x forward, y right wing, z down, origin at the centre of gravity;
//  - Euler angles psi, theta, phi: yaw-pitch-roll (3-2-1) from earth to body;
//  - V, alpha, beta: the velocity of the aircraft relative to the air mass, in body axes
//    (u, v, w) = V (cos alpha cos beta, sin beta, sin alpha cos beta); wind axes x_w along it;
//  - p, q, r: body angular rates relative to the earth frame [rad/s].
//
// Equations (derivation in README.md):
//  - translational dynamics in wind axes, m (dv/dt + omega x v) = F_aero + F_thrust + m g,
//    projected on x_w, y_w, z_w, which gives Vdot, betadot, alphadot;
//  - rotational dynamics in body axes with Ixz (J omegadot = M - omega x J omega, solved in closed
//    form with the usual inertia constants c1..c9);
//  - 3-2-1 Euler-angle kinematics; position from the ground velocity = air velocity + wind;
//  - aerodynamic coefficients: linear expansion of paper eq. (35) (aircraft_params.hpp).
//
// Wind (eq. 34's w_k): the velocity of the air mass in NED [m/s], uniform around the aircraft.
//  - In the steady-wind form dynamics(x, u, w, params) the wind enters the position kinematics
//    only (ground velocity = air velocity + w). A constant uniform wind moves the air mass and the
//    aircraft together, so it leaves Vdot, alphadot, betadot and the moments unchanged; that is
//    exact, not an approximation.
//  - A wind that changes along the flight path (gusts, turbulence, shear) also changes the air-
//    relative velocity: the wind-rate form dynamics(x, u, w, wdot, params) takes
//    wdot = dw/dt along the trajectory (NED, m/s^2) and adds the apparent acceleration
//    -C_bn wdot to the translational equations. Rotational gust effects (p, q, r gusts) are not
//    modelled.
//
// Scalar types: every function is a template on the scalar T of x, u and w, and instantiates with
// double, Eigen::AutoDiffScalar (Jacobians), Interval (interval.hpp: guaranteed enclosures) and
// HyperDual<B> (hyper_dual.hpp: Hessians, also over intervals). To keep that possible the code
// never branches on T and uses only + - * /, sin, cos, exp, log. Parameters have their own scalar
// P (double, or T itself to differentiate with respect to aerodynamic derivatives); derived
// constants (inertia combinations, 1/m) are computed in T so that interval evaluation encloses the
// real-valued model, not a rounded one.
//
// Domain of validity: V > 0, |beta| < 90 deg, |theta| < 90 deg (Euler singularity),
// 0 <= h < 11 km (ISA troposphere), small angles of attack (linear aerodynamics, no stall).
#pragma once

#include "sim/aircraft/aircraft_params.hpp"

#include <Eigen/Core>

#include <cmath>

namespace ocp::aircraft {

inline constexpr int kNumStates = 12;
inline constexpr int kNumInputs = 5;

/// State indices, paper eq. (32) order.
enum StateIndex : int {
  kV = 0,      // airspeed [m/s]
  kAlpha = 1,  // angle of attack [rad]
  kQ = 2,      // pitch rate [rad/s]
  kTheta = 3,  // pitch angle [rad]
  kP = 4,      // roll rate [rad/s]
  kPhi = 5,    // roll (bank) angle [rad]
  kR = 6,      // yaw rate [rad/s]
  kPsi = 7,    // heading (yaw) angle [rad], not wrapped
  kBeta = 8,   // sideslip angle [rad]
  kX = 9,      // north position [m]
  kY = 10,     // east position [m]
  kH = 11,     // altitude, up positive [m]
};

/// Input indices, paper eq. (33) order.
enum InputIndex : int {
  kThrust = 0,    // propeller thrust [N]
  kElevator = 1,  // effective (symmetric elevon) elevator [rad]; > 0 pitches the nose up
  kAileron = 2,   // effective aileron [rad]; > 0 rolls right wing down
  kRudder = 3,    // effective rudder [rad]; > 0 yaws the nose right (C_n_delta_r > 0)
  kFlap = 4,      // effective flap [rad]; > 0 adds lift
};

template <typename T>
using StateVector = Eigen::Matrix<T, kNumStates, 1>;
template <typename T>
using InputVector = Eigen::Matrix<T, kNumInputs, 1>;
template <typename T>
using Vector3 = Eigen::Matrix<T, 3, 1>;

// ISA troposphere: rho = rho0 (1 - L h / T0)^(g M / (R L) - 1), with L = 0.0065 K/m,
// T0 = 288.15 K; the exponent is 4.255876. Written as exp(n log(.)) because the interval and
// hyper-dual types have exp and log but no real-exponent pow.
inline constexpr double kIsaLapseOverT0Pm = 0.0065 / 288.15;
inline constexpr double kIsaDensityExponent = 4.255876;

template <typename T, typename P>
T air_density(const T& altitude_m, const AircraftParamsT<P>& p) {
  using std::exp;
  using std::log;
  return p.air_density_sea_level_kgpm3 *
         exp(kIsaDensityExponent * log(1.0 - kIsaLapseOverT0Pm * altitude_m));
}

/// The six non-dimensional coefficients of paper eq. (35) at (x, u).
template <typename T>
struct AeroCoefficientValues {
  T c_drag;
  T c_side;
  T c_lift;
  T c_roll;
  T c_pitch;
  T c_yaw;
};

/// Aerodynamic and thrust loads at (x, u). Gravity is not included.
template <typename T>
struct ForcesAndMoments {
  AeroCoefficientValues<T> coefficients;
  T dynamic_pressure_pa;
  T drag_n;                     // along -x_w
  T side_n;                     // along +y_w
  T lift_n;                     // along -z_w
  Vector3<T> force_body_n;      // aerodynamic + thrust force, body axes
  Vector3<T> moment_body_nm;    // rolling, pitching, yawing moment about the CG, body axes
};

/// The six non-dimensional coefficients of eq. (35) at (x, u) with the derivatives of p: the
/// aerodynamic model alone (no loads). Needs only V, alpha, beta and the rates of x.
template <typename T, typename P>
AeroCoefficientValues<T> aero_coefficients(const StateVector<T>& x, const InputVector<T>& u,
                                           const AircraftParamsT<P>& p) {
  const AeroCoefficientsT<P>& a = p.aero;
  const T& airspeed = x(kV);
  const T& alpha = x(kAlpha);
  const T& beta = x(kBeta);
  const T& de = u(kElevator);
  const T& da = u(kAileron);
  const T& dr = u(kRudder);
  const T& df = u(kFlap);

  // Non-dimensional rates of eq. (35): p b / 2V, q c / 2V, r b / 2V.
  const T half_over_v = 0.5 / airspeed;
  const T p_hat = x(kP) * p.wing_span_m * half_over_v;
  const T q_hat = x(kQ) * p.mean_chord_m * half_over_v;
  const T r_hat = x(kR) * p.wing_span_m * half_over_v;

  // Eq. (35), expanded about zero.
  AeroCoefficientValues<T> c;
  c.c_lift = a.c_lift_0 + a.c_lift_alpha * alpha + a.c_lift_q * q_hat + a.c_lift_delta_e * de +
             a.c_lift_delta_f * df;
  c.c_drag = a.c_drag_0 + a.c_drag_alpha * alpha + a.c_drag_delta_e * de + a.c_drag_delta_f * df +
             a.c_drag_k * (c.c_lift * c.c_lift);
  c.c_side = a.c_side_beta * beta + a.c_side_p * p_hat + a.c_side_r * r_hat + a.c_side_delta_r * dr;
  c.c_roll = a.c_roll_beta * beta + a.c_roll_p * p_hat + a.c_roll_r * r_hat +
             a.c_roll_delta_a * da + a.c_roll_delta_r * dr;
  c.c_pitch = a.c_pitch_0 + a.c_pitch_alpha * alpha + a.c_pitch_q * q_hat +
              a.c_pitch_delta_e * de + a.c_pitch_delta_f * df;
  c.c_yaw = a.c_yaw_beta * beta + a.c_yaw_p * p_hat + a.c_yaw_r * r_hat + a.c_yaw_delta_a * da +
            a.c_yaw_delta_r * dr;
  return c;
}

namespace detail {

// Sines and cosines of the five angles, computed once per evaluation.
template <typename T>
struct Trig {
  T sa, ca, sb, cb, sphi, cphi, sth, cth, spsi, cpsi;
  explicit Trig(const StateVector<T>& x) {
    using std::cos;
    using std::sin;
    sa = sin(x(kAlpha));
    ca = cos(x(kAlpha));
    sb = sin(x(kBeta));
    cb = cos(x(kBeta));
    sphi = sin(x(kPhi));
    cphi = cos(x(kPhi));
    sth = sin(x(kTheta));
    cth = cos(x(kTheta));
    spsi = sin(x(kPsi));
    cpsi = cos(x(kPsi));
  }
};

// Rows of C_nb (body -> NED) for the 3-2-1 Euler angles.
template <typename T>
struct BodyToNed {
  T m[3][3];
  explicit BodyToNed(const Trig<T>& t) {
    m[0][0] = t.cth * t.cpsi;
    m[0][1] = t.sphi * t.sth * t.cpsi - t.cphi * t.spsi;
    m[0][2] = t.cphi * t.sth * t.cpsi + t.sphi * t.spsi;
    m[1][0] = t.cth * t.spsi;
    m[1][1] = t.sphi * t.sth * t.spsi + t.cphi * t.cpsi;
    m[1][2] = t.cphi * t.sth * t.spsi - t.sphi * t.cpsi;
    m[2][0] = -t.sth;
    m[2][1] = t.sphi * t.cth;
    m[2][2] = t.cphi * t.cth;
  }
};

// Loads from given values of the six coefficients (eq. 35's left-hand sides): the one place
// where coefficients become forces and moments, shared by the eq. (35) model (dynamics()) and
// the estimators that carry the coefficients themselves (dynamics_from_coefficients()).
template <typename T, typename P>
ForcesAndMoments<T> loads_from_coefficients(const StateVector<T>& x, const InputVector<T>& u,
                                            const AeroCoefficientValues<T>& c, const Trig<T>& t,
                                            const AircraftParamsT<P>& p) {
  using std::cos;
  using std::sin;
  const T& airspeed = x(kV);
  const T& thrust = u(kThrust);

  ForcesAndMoments<T> out;
  out.coefficients = c;
  const T rho = air_density(x(kH), p);
  out.dynamic_pressure_pa = 0.5 * rho * airspeed * airspeed;
  const T qs = out.dynamic_pressure_pa * p.wing_area_m2;

  out.drag_n = qs * c.c_drag;
  out.side_n = qs * c.c_side;
  out.lift_n = qs * c.c_lift;

  // Thrust along the body-fixed thrust line (cos eps, 0, -sin eps), eps = thrust incidence.
  const T cos_eps = cos(T(p.thrust_incidence_rad));
  const T sin_eps = sin(T(p.thrust_incidence_rad));

  // Wind-axes unit vectors in body coordinates: x_w = (ca cb, sb, sa cb),
  // y_w = (-ca sb, cb, -sa sb), z_w = (-sa, 0, ca). F = -D x_w + Y y_w - L z_w + thrust.
  out.force_body_n(0) = -out.drag_n * t.ca * t.cb - out.side_n * t.ca * t.sb +
                        out.lift_n * t.sa + thrust * cos_eps;
  out.force_body_n(1) = -out.drag_n * t.sb + out.side_n * t.cb;
  out.force_body_n(2) = -out.drag_n * t.sa * t.cb - out.side_n * t.sa * t.sb -
                        out.lift_n * t.ca - thrust * sin_eps;

  // Moments: eq. (35) coefficients are body-axis moments; a thrust line offset z_T below the CG
  // adds r x F = (0, z_T T cos eps, 0).
  const T qsb = qs * p.wing_span_m;
  out.moment_body_nm(0) = qsb * c.c_roll;
  out.moment_body_nm(1) = qs * p.mean_chord_m * c.c_pitch + thrust * p.thrust_offset_z_m * cos_eps;
  out.moment_body_nm(2) = qsb * c.c_yaw;
  return out;
}

}  // namespace detail

/// Aerodynamic and thrust loads at (x, u) from given coefficient values c (the six left-hand
/// sides of eq. 35, e.g. an estimator's coefficient states); p's aerodynamic derivatives are not
/// used.
template <typename T, typename P>
ForcesAndMoments<T> forces_and_moments_from_coefficients(const StateVector<T>& x,
                                                         const InputVector<T>& u,
                                                         const AeroCoefficientValues<T>& c,
                                                         const AircraftParamsT<P>& p) {
  return detail::loads_from_coefficients(x, u, c, detail::Trig<T>(x), p);
}

/// Aerodynamic and thrust loads at (x, u) (also the accelerometer model's input).
template <typename T, typename P>
ForcesAndMoments<T> forces_and_moments(const StateVector<T>& x, const InputVector<T>& u,
                                       const AircraftParamsT<P>& p) {
  return forces_and_moments_from_coefficients(x, u, aero_coefficients(x, u, p), p);
}

/// Specific force from given coefficient values c, body axes [m/s^2] (see
/// forces_and_moments_from_coefficients()).
template <typename T, typename P>
Vector3<T> specific_force_from_coefficients(const StateVector<T>& x, const InputVector<T>& u,
                                            const AeroCoefficientValues<T>& c,
                                            const AircraftParamsT<P>& p) {
  const ForcesAndMoments<T> fm = forces_and_moments_from_coefficients(x, u, c, p);
  const T inv_mass = 1.0 / T(p.mass_kg);
  Vector3<T> out;
  for (int i = 0; i < 3; ++i) out(i) = fm.force_body_n(i) * inv_mass;
  return out;
}

/// Specific force (what an ideal accelerometer at the CG measures), body axes [m/s^2].
template <typename T, typename P>
Vector3<T> specific_force_body(const StateVector<T>& x, const InputVector<T>& u,
                               const AircraftParamsT<P>& p) {
  return specific_force_from_coefficients(x, u, aero_coefficients(x, u, p), p);
}

/// Air-relative velocity in body axes (u, v, w) [m/s].
template <typename T>
Vector3<T> body_air_velocity(const StateVector<T>& x) {
  using std::cos;
  using std::sin;
  const T cb = cos(x(kBeta));
  Vector3<T> out;
  out(0) = x(kV) * cos(x(kAlpha)) * cb;
  out(1) = x(kV) * sin(x(kBeta));
  out(2) = x(kV) * sin(x(kAlpha)) * cb;
  return out;
}

/// Ground (inertial) velocity in NED [m/s]: air velocity rotated to NED plus the wind.
template <typename T>
Vector3<T> ground_velocity_ned(const StateVector<T>& x, const Vector3<T>& wind_ned_mps) {
  const detail::Trig<T> t(x);
  const detail::BodyToNed<T> c(t);
  const Vector3<T> vb = body_air_velocity(x);
  Vector3<T> out;
  for (int i = 0; i < 3; ++i) {
    out(i) = c.m[i][0] * vb(0) + c.m[i][1] * vb(1) + c.m[i][2] * vb(2) + wind_ned_mps(i);
  }
  return out;
}

/// xdot with the six coefficients of eq. (35) given as values c instead of computed from p's
/// derivatives (the "two-step" estimator carries them as states); otherwise exactly dynamics()
/// (wind-rate form), which is this function at c = aero_coefficients(x, u, p).
template <typename T, typename P>
StateVector<T> dynamics_from_coefficients(const StateVector<T>& x, const InputVector<T>& u,
                                          const AeroCoefficientValues<T>& c,
                                          const Vector3<T>& wind_ned_mps,
                                          const Vector3<T>& wind_rate_ned_mps2,
                                          const AircraftParamsT<P>& p) {
  const detail::Trig<T> t(x);
  const detail::BodyToNed<T> cnb(t);
  const ForcesAndMoments<T> fm = detail::loads_from_coefficients(x, u, c, t, p);

  const T& airspeed = x(kV);
  const T& pr = x(kP);
  const T& qr = x(kQ);
  const T& rr = x(kR);
  const T& thrust = u(kThrust);

  const T mass = T(p.mass_kg);
  const T g = T(p.gravity_mps2);

  // Thrust projected on wind axes: the thrust line (cos eps, 0, -sin eps) makes the angle
  // alpha + eps with the stability x axis, so X_T = T cb cos(alpha + eps),
  // Y_T = -T sb cos(alpha + eps), Z_T = -T sin(alpha + eps).
  using std::cos;
  using std::sin;
  const T cos_eps = cos(T(p.thrust_incidence_rad));
  const T sin_eps = sin(T(p.thrust_incidence_rad));
  const T cos_ae = t.ca * cos_eps - t.sa * sin_eps;
  const T sin_ae = t.sa * cos_eps + t.ca * sin_eps;
  const T thrust_xw = thrust * t.cb * cos_ae;
  const T thrust_yw = -(thrust * t.sb * cos_ae);
  const T thrust_zw = -(thrust * sin_ae);

  // Gravity g (-sth, sphi cth, cphi cth) in body axes, projected on x_w, y_w, z_w.
  const T g1 = g * (-t.ca * t.cb * t.sth + t.sb * t.sphi * t.cth + t.sa * t.cb * t.cphi * t.cth);
  const T g2 = g * (t.ca * t.sb * t.sth + t.cb * t.sphi * t.cth - t.sa * t.sb * t.cphi * t.cth);
  const T g3 = g * (t.sa * t.sth + t.ca * t.cphi * t.cth);

  // Changing wind: the air-relative acceleration gains -C_bn wdot (C_bn = C_nb^T).
  Vector3<T> wind_rate_body;
  for (int i = 0; i < 3; ++i) {
    wind_rate_body(i) = cnb.m[0][i] * wind_rate_ned_mps2(0) + cnb.m[1][i] * wind_rate_ned_mps2(1) +
                        cnb.m[2][i] * wind_rate_ned_mps2(2);
  }
  const T w1 = t.ca * t.cb * wind_rate_body(0) + t.sb * wind_rate_body(1) +
               t.sa * t.cb * wind_rate_body(2);
  const T w2 = -t.ca * t.sb * wind_rate_body(0) + t.cb * wind_rate_body(1) -
               t.sa * t.sb * wind_rate_body(2);
  const T w3 = -t.sa * wind_rate_body(0) + t.ca * wind_rate_body(2);

  StateVector<T> xdot;
  // Wind-axes force equations: dv/dt = Vdot x_w + V betadot y_w + V cb alphadot z_w, and
  // (omega x v) . y_w = V (r ca - p sa), (omega x v) . z_w = V (p ca sb - q cb + r sa sb).
  xdot(kV) = (thrust_xw - fm.drag_n) / mass + g1 - w1;
  xdot(kBeta) = (fm.side_n + thrust_yw) / (mass * airspeed) + (g2 - w2) / airspeed +
                pr * t.sa - rr * t.ca;
  const T v_cb = airspeed * t.cb;
  xdot(kAlpha) = (thrust_zw - fm.lift_n) / (mass * v_cb) + (g3 - w3) / v_cb + qr -
                 (t.sb / t.cb) * (pr * t.ca + rr * t.sa);

  // Body-axis moment equations with Ixz, J = [Ixx 0 -Ixz; 0 Iyy 0; -Ixz 0 Izz]:
  // J omegadot = M - omega x (J omega), solved in closed form (Stevens and Lewis' c1..c9).
  const T ixx = T(p.ixx_kgm2);
  const T iyy = T(p.iyy_kgm2);
  const T izz = T(p.izz_kgm2);
  const T ixz = T(p.ixz_kgm2);
  const T gamma = ixx * izz - ixz * ixz;
  const T c1 = ((iyy - izz) * izz - ixz * ixz) / gamma;
  const T c2 = ((ixx - iyy + izz) * ixz) / gamma;
  const T c3 = izz / gamma;
  const T c4 = ixz / gamma;
  const T c5 = (izz - ixx) / iyy;
  const T c6 = ixz / iyy;
  const T c7 = 1.0 / iyy;
  const T c8 = (ixx * (ixx - iyy) + ixz * ixz) / gamma;
  const T c9 = ixx / gamma;
  const T& roll_moment = fm.moment_body_nm(0);
  const T& pitch_moment = fm.moment_body_nm(1);
  const T& yaw_moment = fm.moment_body_nm(2);
  xdot(kP) = (c1 * rr + c2 * pr) * qr + c3 * roll_moment + c4 * yaw_moment;
  xdot(kQ) = c5 * pr * rr - c6 * (pr * pr - rr * rr) + c7 * pitch_moment;
  xdot(kR) = (c8 * pr - c2 * rr) * qr + c4 * roll_moment + c9 * yaw_moment;

  // 3-2-1 Euler-angle kinematics.
  const T q_sphi_r_cphi = qr * t.sphi + rr * t.cphi;
  xdot(kPhi) = pr + q_sphi_r_cphi * (t.sth / t.cth);
  xdot(kTheta) = qr * t.cphi - rr * t.sphi;
  xdot(kPsi) = q_sphi_r_cphi / t.cth;

  // Position: ground velocity = C_nb (u, v, w) + wind; h is up.
  const T ub = airspeed * t.ca * t.cb;
  const T vb = airspeed * t.sb;
  const T wb = airspeed * t.sa * t.cb;
  xdot(kX) = cnb.m[0][0] * ub + cnb.m[0][1] * vb + cnb.m[0][2] * wb + wind_ned_mps(0);
  xdot(kY) = cnb.m[1][0] * ub + cnb.m[1][1] * vb + cnb.m[1][2] * wb + wind_ned_mps(1);
  xdot(kH) = -(cnb.m[2][0] * ub + cnb.m[2][1] * vb + cnb.m[2][2] * wb + wind_ned_mps(2));
  return xdot;
}

/// dynamics_from_coefficients() in a steady wind.
template <typename T, typename P>
StateVector<T> dynamics_from_coefficients(const StateVector<T>& x, const InputVector<T>& u,
                                          const AeroCoefficientValues<T>& c,
                                          const Vector3<T>& wind_ned_mps,
                                          const AircraftParamsT<P>& p) {
  return dynamics_from_coefficients(x, u, c, wind_ned_mps, Vector3<T>::Zero().eval(), p);
}

/// xdot = f(x, u, w, wdot): wind-rate form (see the header comment for how the wind enters).
template <typename T, typename P>
StateVector<T> dynamics(const StateVector<T>& x, const InputVector<T>& u,
                        const Vector3<T>& wind_ned_mps, const Vector3<T>& wind_rate_ned_mps2,
                        const AircraftParamsT<P>& p) {
  return dynamics_from_coefficients(x, u, aero_coefficients(x, u, p), wind_ned_mps,
                                    wind_rate_ned_mps2, p);
}

/// xdot = f(x, u, w): steady uniform wind (enters the position kinematics only).
template <typename T, typename P>
StateVector<T> dynamics(const StateVector<T>& x, const InputVector<T>& u,
                        const Vector3<T>& wind_ned_mps, const AircraftParamsT<P>& p) {
  return dynamics(x, u, wind_ned_mps, Vector3<T>::Zero().eval(), p);
}

namespace detail {

// One classical RK4 step of dt_s of xdot = rhs(x, w, wdot) with the wind varying as
// w(t0 + tau) = w + wdot tau over the step. Coefficient-wise updates (no Eigen scalar-times-matrix
// with a double) so that every scalar type works without extra Eigen traits.
template <typename T, typename Rhs>
StateVector<T> rk4(const StateVector<T>& x, const Vector3<T>& wind_ned_mps,
                   const Vector3<T>& wind_rate_ned_mps2, double dt_s, const Rhs& rhs) {
  const auto add_scaled = [](const StateVector<T>& a, const StateVector<T>& b, double s) {
    StateVector<T> out;
    for (int i = 0; i < kNumStates; ++i) out(i) = a(i) + b(i) * s;
    return out;
  };
  const auto wind_at = [&](double tau_s) {
    Vector3<T> out;
    for (int i = 0; i < 3; ++i) out(i) = wind_ned_mps(i) + wind_rate_ned_mps2(i) * tau_s;
    return out;
  };
  const double h = dt_s;
  const StateVector<T> k1 = rhs(x, wind_ned_mps, wind_rate_ned_mps2);
  const StateVector<T> k2 = rhs(add_scaled(x, k1, 0.5 * h), wind_at(0.5 * h), wind_rate_ned_mps2);
  const StateVector<T> k3 = rhs(add_scaled(x, k2, 0.5 * h), wind_at(0.5 * h), wind_rate_ned_mps2);
  const StateVector<T> k4 = rhs(add_scaled(x, k3, h), wind_at(h), wind_rate_ned_mps2);
  StateVector<T> out;
  for (int i = 0; i < kNumStates; ++i) {
    out(i) = x(i) + (k1(i) + 2.0 * k2(i) + 2.0 * k3(i) + k4(i)) * (h / 6.0);
  }
  return out;
}

}  // namespace detail

/// One classical fourth-order Runge-Kutta step of dt_s with u held and the wind varying as
/// w(t0 + tau) = w + wdot tau over the step (wdot = 0: steady wind).
template <typename T, typename P>
StateVector<T> rk4_step(const StateVector<T>& x, const InputVector<T>& u,
                        const Vector3<T>& wind_ned_mps, const Vector3<T>& wind_rate_ned_mps2,
                        const AircraftParamsT<P>& p, double dt_s) {
  return detail::rk4(x, wind_ned_mps, wind_rate_ned_mps2, dt_s,
                     [&](const StateVector<T>& xs, const Vector3<T>& w, const Vector3<T>& wd) {
                       return dynamics(xs, u, w, wd, p);
                     });
}

/// RK4 step of dynamics_from_coefficients(): u and the coefficient values c held over the step
/// (as an estimator's random-walk coefficient states are), the wind as in rk4_step().
template <typename T, typename P>
StateVector<T> rk4_step_from_coefficients(const StateVector<T>& x, const InputVector<T>& u,
                                          const AeroCoefficientValues<T>& c,
                                          const Vector3<T>& wind_ned_mps,
                                          const Vector3<T>& wind_rate_ned_mps2,
                                          const AircraftParamsT<P>& p, double dt_s) {
  return detail::rk4(x, wind_ned_mps, wind_rate_ned_mps2, dt_s,
                     [&](const StateVector<T>& xs, const Vector3<T>& w, const Vector3<T>& wd) {
                       return dynamics_from_coefficients(xs, u, c, w, wd, p);
                     });
}

/// rk4_step_from_coefficients() in a steady wind.
template <typename T, typename P>
StateVector<T> rk4_step_from_coefficients(const StateVector<T>& x, const InputVector<T>& u,
                                          const AeroCoefficientValues<T>& c,
                                          const Vector3<T>& wind_ned_mps,
                                          const AircraftParamsT<P>& p, double dt_s) {
  return rk4_step_from_coefficients(x, u, c, wind_ned_mps, Vector3<T>::Zero().eval(), p, dt_s);
}

/// RK4 step in a steady wind.
template <typename T, typename P>
StateVector<T> rk4_step(const StateVector<T>& x, const InputVector<T>& u,
                        const Vector3<T>& wind_ned_mps, const AircraftParamsT<P>& p, double dt_s) {
  return rk4_step(x, u, wind_ned_mps, Vector3<T>::Zero().eval(), p, dt_s);
}

/// The model with its parameters bound: the `f(x, u, w)` / `step(x, u, w, dt)` form the
/// estimators and the simulator plug in. Construction validates the parameters (throws
/// std::invalid_argument naming the bad key); evaluation never throws.
class AircraftModel {
 public:
  AircraftModel() : AircraftModel(AircraftParams{}) {}
  explicit AircraftModel(const AircraftParams& params) : params_(params) {
    validate_aircraft_params(params_);
  }

  const AircraftParams& params() const { return params_; }

  template <typename T>
  StateVector<T> f(const StateVector<T>& x, const InputVector<T>& u,
                   const Vector3<T>& wind_ned_mps) const {
    return dynamics(x, u, wind_ned_mps, params_);
  }
  template <typename T>
  StateVector<T> f(const StateVector<T>& x, const InputVector<T>& u,
                   const Vector3<T>& wind_ned_mps, const Vector3<T>& wind_rate_ned_mps2) const {
    return dynamics(x, u, wind_ned_mps, wind_rate_ned_mps2, params_);
  }
  template <typename T>
  StateVector<T> step(const StateVector<T>& x, const InputVector<T>& u,
                      const Vector3<T>& wind_ned_mps, double dt_s) const {
    return rk4_step(x, u, wind_ned_mps, params_, dt_s);
  }
  template <typename T>
  StateVector<T> step(const StateVector<T>& x, const InputVector<T>& u,
                      const Vector3<T>& wind_ned_mps, const Vector3<T>& wind_rate_ned_mps2,
                      double dt_s) const {
    return rk4_step(x, u, wind_ned_mps, wind_rate_ned_mps2, params_, dt_s);
  }

 private:
  AircraftParams params_;
};

}  // namespace ocp::aircraft
