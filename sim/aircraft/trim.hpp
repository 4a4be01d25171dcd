// Trim (equilibrium) and linearisation of the SeaScan model (aircraft_model.hpp), in double.
//
// trim() finds the steady flight condition for a given airspeed, altitude, turn rate and flight-
// path angle: wings-level flight for turn_rate = 0, a steady coordinated turn otherwise.
//
//   unknowns  z = [alpha, beta, phi, theta, T, delta_e, delta_a, delta_r]
//   residual  r = [Vdot, alphadot, betadot, pdot, qdot, rdot, hdot - V sin(gamma), a_y]
//
// The angular rates follow from the turn: psidot = Omega with phidot = thetadot = 0 gives
// p = -Omega sin(theta), q = Omega sin(phi) cos(theta), r = Omega cos(phi) cos(theta) (the inverse
// of the Euler kinematics), so phidot = thetadot = 0 and psidot = Omega hold by construction.
// "Coordinated" is a zero lateral specific force a_y (the slip ball centred). The flap is held at
// the requested value. In calm air (the trim is air-relative; a steady wind only adds a drift).
//
// Newton's method on r(z) = 0 with the Jacobian from Eigen's AutoDiff (exact, no step size to
// tune), a full-pivot LU solve and a backtracking line search on |r|. Failure is a status, never
// an exception: the numeric core runs inside tasks that must not unwind.
#pragma once

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/aircraft_params.hpp"

#include <Eigen/Core>

namespace ocp::aircraft {

struct TrimRequest {
  double airspeed_mps = 25.0;
  double altitude_m = 0.0;
  double turn_rate_radps = 0.0;        // psidot; > 0 turns right
  double flight_path_angle_rad = 0.0;  // gamma, climb positive (air-relative)
  double flap_rad = 0.0;               // held, not solved for
  double heading_rad = 0.0;            // psi of the returned state (does not affect the trim)
};

struct TrimOptions {
  int max_iterations = 50;
  double residual_tolerance = 1e-12;  // on max |r_i| (m/s^2 and rad/s^2 mixed: all O(1) scale)
};

enum class TrimStatus {
  kConverged,
  kInvalidRequest,     // non-finite or out-of-domain request (V <= 0, |gamma| >= 90 deg, ...)
  kMaxIterations,      // no convergence within max_iterations
  kSingularJacobian,   // the Newton system lost rank (e.g. a control with no effect)
  kLineSearchFailed,   // no step along the Newton direction reduced |r|
  kNonFinite,          // the model returned NaN or infinity along the way
};

const char* to_string(TrimStatus status);

struct TrimResult {
  TrimStatus status = TrimStatus::kInvalidRequest;
  StateVector<double> state = StateVector<double>::Zero();       // trim state (x = y = 0)
  InputVector<double> input = InputVector<double>::Zero();       // trim input
  StateVector<double> state_derivative = StateVector<double>::Zero();  // f(state, input, 0)
  int iterations = 0;
  double residual_norm = 0.0;      // max |r_i| at the returned point
  bool thrust_within_limit = false;  // 0 <= T <= thrust_max_n
  bool converged() const { return status == TrimStatus::kConverged; }
};

TrimResult trim(const AircraftParams& params, const TrimRequest& request,
                const TrimOptions& options = TrimOptions{});

/// Jacobians of xdot = f(x, u, w) at (x, u, w) by AutoDiff: A = df/dx, B = df/du, W = df/dw.
struct Linearization {
  Eigen::Matrix<double, kNumStates, kNumStates> a;
  Eigen::Matrix<double, kNumStates, kNumInputs> b;
  Eigen::Matrix<double, kNumStates, 3> w;
};

Linearization linearize(const AircraftParams& params, const StateVector<double>& x,
                        const InputVector<double>& u,
                        const Vector3<double>& wind_ned_mps = Vector3<double>::Zero());

}  // namespace ocp::aircraft
