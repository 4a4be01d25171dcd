#include "sim/aircraft/trim.hpp"

#include <Eigen/LU>
#include <unsupported/Eigen/AutoDiff>

#include <cmath>

namespace ocp::aircraft {
namespace {

constexpr int kNumUnknowns = 8;
enum TrimUnknown : int {
  kZAlpha = 0,
  kZBeta,
  kZPhi,
  kZTheta,
  kZThrust,
  kZElevator,
  kZAileron,
  kZRudder,
};

template <typename S>
using ZVector = Eigen::Matrix<S, kNumUnknowns, 1>;

template <typename S>
struct TrimPoint {
  StateVector<S> x;
  InputVector<S> u;
};

// The trim state and input for unknowns z (see trim.hpp for the turn kinematics).
template <typename S>
TrimPoint<S> assemble(const ZVector<S>& z, const TrimRequest& req) {
  using std::cos;
  using std::sin;
  TrimPoint<S> out;
  out.x.setZero();
  out.u.setZero();
  const double omega = req.turn_rate_radps;
  const S sphi = sin(z(kZPhi));
  const S cphi = cos(z(kZPhi));
  const S sth = sin(z(kZTheta));
  const S cth = cos(z(kZTheta));
  out.x(kV) = S(req.airspeed_mps);
  out.x(kAlpha) = z(kZAlpha);
  out.x(kBeta) = z(kZBeta);
  out.x(kPhi) = z(kZPhi);
  out.x(kTheta) = z(kZTheta);
  out.x(kPsi) = S(req.heading_rad);
  out.x(kH) = S(req.altitude_m);
  out.x(kP) = -(omega * sth);
  out.x(kQ) = omega * sphi * cth;
  out.x(kR) = omega * cphi * cth;
  out.u(kThrust) = z(kZThrust);
  out.u(kElevator) = z(kZElevator);
  out.u(kAileron) = z(kZAileron);
  out.u(kRudder) = z(kZRudder);
  out.u(kFlap) = S(req.flap_rad);
  return out;
}

template <typename S>
ZVector<S> residual(const ZVector<S>& z, const AircraftParams& params, const TrimRequest& req) {
  const TrimPoint<S> pt = assemble(z, req);
  const Vector3<S> calm = Vector3<S>::Zero();
  const StateVector<S> xdot = dynamics(pt.x, pt.u, calm, params);
  const Vector3<S> accel = specific_force_body(pt.x, pt.u, params);
  ZVector<S> r;
  r(0) = xdot(kV);
  r(1) = xdot(kAlpha);
  r(2) = xdot(kBeta);
  r(3) = xdot(kP);
  r(4) = xdot(kQ);
  r(5) = xdot(kR);
  r(6) = xdot(kH) - req.airspeed_mps * std::sin(req.flight_path_angle_rad);
  r(7) = accel(1);
  return r;
}

using Ad8 = Eigen::AutoDiffScalar<Eigen::Matrix<double, kNumUnknowns, 1>>;

void residual_and_jacobian(const ZVector<double>& z, const AircraftParams& params,
                           const TrimRequest& req, ZVector<double>* r,
                           Eigen::Matrix<double, kNumUnknowns, kNumUnknowns>* jac) {
  ZVector<Ad8> zad;
  for (int i = 0; i < kNumUnknowns; ++i) {
    zad(i) = Ad8(z(i), kNumUnknowns, i);
  }
  const ZVector<Ad8> rad = residual(zad, params, req);
  for (int i = 0; i < kNumUnknowns; ++i) {
    (*r)(i) = rad(i).value();
    jac->row(i) = rad(i).derivatives().transpose();
  }
}

// A starting point from the point-mass balance: lift carries the weight (times the load factor of
// the turn), thrust cancels drag plus the weight component along the path, the pitching moment
// is zero. Newton only needs it to lie in the basin of attraction, which for the linear
// aerodynamics of eq. (35) is large.
ZVector<double> initial_guess(const AircraftParams& p, const TrimRequest& req) {
  const AeroCoefficients& a = p.aero;
  const double rho = air_density(req.altitude_m, p);
  const double qs = 0.5 * rho * req.airspeed_mps * req.airspeed_mps * p.wing_area_m2;
  const double weight = p.mass_kg * p.gravity_mps2;
  const double phi = p.gravity_mps2 > 0.0
                         ? std::atan(req.airspeed_mps * req.turn_rate_radps / p.gravity_mps2)
                         : 0.0;
  const double gamma = req.flight_path_angle_rad;
  const double cl_needed = qs > 0.0 ? weight * std::cos(gamma) / (qs * std::cos(phi)) : 0.0;
  double alpha = 0.05;
  double elevator = 0.0;
  // Lift and pitch balance are linear in (alpha, delta_e): solve the 2x2 system when it is
  // regular, otherwise keep the defaults above.
  const double a11 = a.c_lift_alpha, a12 = a.c_lift_delta_e;
  const double a21 = a.c_pitch_alpha, a22 = a.c_pitch_delta_e;
  const double det = a11 * a22 - a12 * a21;
  const double b1 = cl_needed - a.c_lift_0 - a.c_lift_delta_f * req.flap_rad;
  const double b2 = -a.c_pitch_0 - a.c_pitch_delta_f * req.flap_rad;
  if (std::abs(det) > 1e-9) {
    alpha = (b1 * a22 - a12 * b2) / det;
    elevator = (a11 * b2 - a21 * b1) / det;
  }
  const double cl = a.c_lift_0 + a.c_lift_alpha * alpha + a.c_lift_delta_e * elevator;
  const double cd = a.c_drag_0 + a.c_drag_alpha * alpha + a.c_drag_delta_e * elevator +
                    a.c_drag_delta_f * req.flap_rad + a.c_drag_k * cl * cl;
  ZVector<double> z = ZVector<double>::Zero();
  z(kZAlpha) = alpha;
  z(kZPhi) = phi;
  z(kZTheta) = alpha * std::cos(phi) + gamma;
  z(kZThrust) = qs * cd + weight * std::sin(gamma);
  z(kZElevator) = elevator;
  return z;
}

bool request_is_valid(const AircraftParams& p, const TrimRequest& req) {
  const double values[] = {req.airspeed_mps, req.altitude_m, req.turn_rate_radps,
                           req.flight_path_angle_rad, req.flap_rad, req.heading_rad};
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  constexpr double kHalfPi = 1.5707963267948966;
  // The ISA troposphere of air_density() ends at 11 km; the Euler angles are singular at
  // |theta| = 90 deg, so a path angle near it cannot be trimmed either.
  return req.airspeed_mps > 0.0 && req.altitude_m > -1000.0 && req.altitude_m < 11000.0 &&
         std::abs(req.flight_path_angle_rad) < 0.9 * kHalfPi && p.mass_kg > 0.0;
}

}  // namespace

const char* to_string(TrimStatus status) {
  switch (status) {
    case TrimStatus::kConverged: return "converged";
    case TrimStatus::kInvalidRequest: return "invalid request";
    case TrimStatus::kMaxIterations: return "maximum iterations reached";
    case TrimStatus::kSingularJacobian: return "singular Jacobian";
    case TrimStatus::kLineSearchFailed: return "line search failed";
    case TrimStatus::kNonFinite: return "non-finite model output";
  }
  return "unknown";
}

TrimResult trim(const AircraftParams& params, const TrimRequest& request,
                const TrimOptions& options) {
  TrimResult result;
  if (!request_is_valid(params, request) || options.max_iterations < 1 ||
      !(options.residual_tolerance > 0.0)) {
    result.status = TrimStatus::kInvalidRequest;
    return result;
  }

  ZVector<double> z = initial_guess(params, request);
  ZVector<double> r;
  Eigen::Matrix<double, kNumUnknowns, kNumUnknowns> jac;
  result.status = TrimStatus::kMaxIterations;
  int iteration = 0;
  for (;; ++iteration) {
    residual_and_jacobian(z, params, request, &r, &jac);
    if (!r.allFinite() || !jac.allFinite()) {
      result.status = TrimStatus::kNonFinite;
      break;
    }
    if (r.lpNorm<Eigen::Infinity>() <= options.residual_tolerance) {
      result.status = TrimStatus::kConverged;
      break;
    }
    if (iteration >= options.max_iterations) break;

    const Eigen::FullPivLU<Eigen::Matrix<double, kNumUnknowns, kNumUnknowns>> lu(jac);
    if (lu.rank() < kNumUnknowns) {
      result.status = TrimStatus::kSingularJacobian;
      break;
    }
    const ZVector<double> dz = lu.solve(-r);

    // Backtracking (Armijo) on |r|^2: Newton's full step near the solution, shorter steps when
    // the first guess is far off (large bank angles).
    const double norm0 = r.squaredNorm();
    double lambda = 1.0;
    bool accepted = false;
    for (int k = 0; k < 30; ++k, lambda *= 0.5) {
      const ZVector<double> z_try = z + lambda * dz;
      const ZVector<double> r_try = residual(z_try, params, request);
      if (r_try.allFinite() && r_try.squaredNorm() <= (1.0 - 1e-4 * lambda) * norm0) {
        z = z_try;
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      result.status = TrimStatus::kLineSearchFailed;
      break;
    }
  }

  const TrimPoint<double> pt = assemble(z, request);
  result.state = pt.x;
  result.input = pt.u;
  result.state_derivative = dynamics(pt.x, pt.u, Vector3<double>::Zero().eval(), params);
  result.iterations = iteration;
  result.residual_norm = r.lpNorm<Eigen::Infinity>();
  result.thrust_within_limit =
      pt.u(kThrust) >= 0.0 && pt.u(kThrust) <= params.thrust_max_n;
  return result;
}

Linearization linearize(const AircraftParams& params, const StateVector<double>& x,
                        const InputVector<double>& u, const Vector3<double>& wind_ned_mps) {
  constexpr int kN = kNumStates + kNumInputs + 3;
  using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, kN, 1>>;
  StateVector<Ad> xa;
  InputVector<Ad> ua;
  Vector3<Ad> wa;
  for (int i = 0; i < kNumStates; ++i) xa(i) = Ad(x(i), kN, i);
  for (int i = 0; i < kNumInputs; ++i) ua(i) = Ad(u(i), kN, kNumStates + i);
  for (int i = 0; i < 3; ++i) wa(i) = Ad(wind_ned_mps(i), kN, kNumStates + kNumInputs + i);
  const StateVector<Ad> xdot = dynamics(xa, ua, wa, params);
  Linearization out;
  for (int i = 0; i < kNumStates; ++i) {
    const Eigen::Matrix<double, kN, 1>& d = xdot(i).derivatives();
    out.a.row(i) = d.head<kNumStates>().transpose();
    out.b.row(i) = d.segment<kNumInputs>(kNumStates).transpose();
    out.w.row(i) = d.tail<3>().transpose();
  }
  return out;
}

}  // namespace ocp::aircraft
