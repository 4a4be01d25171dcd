// The paper's target tracker ("Pursuit of a Moving Target Using SR-SPF + SPP": a constant-
// velocity target observed through a pseudorange, sigma_R = 1 m, and a bearing, sigma_theta =
// 1 deg, the SR-SPF run at 10 Hz) on the generic SR-SPF (sr_spf.hpp, eqs. A1-A10).
//
//   state        x = [north, east, v_north, v_east]   [m, m, m/s, m/s]  (ocp::sim::TargetStateIndex)
//   process      x_{k+1} = F(dt) x_k + G(dt) w,  G = [dt^2/2 I; dt I],  w ~ N(0, sigma_a^2 I_2)
//                (discrete white-noise acceleration; F from sim/target's constant_velocity_step)
//   measurement  y = [R, theta] + v,  v ~ N(0, diag(sigma_R^2, sigma_theta^2)), with R and theta
//                the horizontal range and the bearing from north (positive east) from the UAV's
//                (north, east) given with each measurement (sim/target's range_bearing, the same
//                function the simulator measures with); the bearing residual is wrapped to
//                (-pi, pi] (wrap_angle), also between sigma points.
//   n = 4, n_w = 2, n_v = 2: n_a = 8, 17 sigma points.
//
// Inputs per step: dt and an optional measurement (range, bearing, UAV position). Outputs: state,
// its square-root covariance, the StepReport (for the component's health). No threads, no time
// of its own: the caller's step defines time (a step predicts by dt, then updates).
//
// The measurement origin. A payload measures from where the UAV is, but knows only where its
// navigation solution says it is (a GPS fix extrapolated to the measurement time): that origin's
// error enters every measurement as a range error along the line of sight and a bearing error
// of (error across the line of sight) / R. Each measurement carries the origin's error
// covariance, split into the fix's error C_fix (the same draw for every measurement extrapolated
// from one fix, origin_fix_id) and a white part C_white (the extrapolation). The white part always
// inflates the measurement noise, linearized at the predicted range:
//     R_v = diag(sigma_R^2, sigma_theta^2) + J C_white J^T,  J = d[R, theta]/d origin
//         = -[u^T; n^T / R]   (u: unit line of sight, n: u turned +90 deg)
// The fix part, with TargetTrackerParams::origin_states (the default), is estimated: the state is
// augmented with the origin's correction b (true origin = given origin + b, 2 states), the
// measurement is h = [R, theta](p - origin - b) + v, b is constant between fixes, and a
// measurement from a new fix draws b anew (b = 0, P_bb = C_fix, P_xb = 0: GPS fixes with
// independent errors), which keeps the correlation of the measurements of one fix. Without
// origin_states, C_fix is added to C_white (white: over-confident by about the number of
// measurements per fix when the origin's error dominates). With zero origin covariances the
// tracker is the one above, bit for bit (n = 4).
//
// Initialization: the first measurement sets the position to uav + R [cos theta, sin theta] with
// the polar-to-Cartesian covariance (sigma_R^2 along the line of sight, (R^2 + sigma_R^2)
// sigma_theta^2 across it: the second-order term keeps it positive definite at R = 0) plus the
// origin's covariance (correlated with b when augmented), and the velocity to 0 with
// initial_velocity_sigma_mps on each axis. Steps before it do nothing.
#pragma once

#include "sr_spf.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <optional>

namespace ocp::spf {

struct TargetTrackerParams {
  double accel_sigma_mps2 = 0.5;             // process noise, white acceleration per axis [m/s^2]
  double initial_velocity_sigma_mps = 20.0;  // per axis, at initialization [m/s]
  double sigma_range_m = 1.0;                // paper: sigma_R = 1 m
  double sigma_bearing_rad = 0.017453292519943295;  // paper: sigma_theta = 1 deg
  double sigma_f = 1.7320508075688772;       // eq. (5) scaling; sqrt(3): W0c = 0.958 > 0 at n_a = 8
  double reject_inflation = 1.0;             // SrSpfOptions::reject_inflation
  // Estimate the measurement origin's fix error (2 more states, reset at each new fix); false:
  // treat it as white measurement noise. Only matters for measurements with origin covariances.
  bool origin_states = true;
};

/// Throws std::invalid_argument naming the field ("TargetTrackerParams.sigma_range_m = -1:
/// expected a finite value > 0").
void validate_target_tracker_params(const TargetTrackerParams& params);

/// One pseudorange/bearing measurement, taken at the end of the step it is passed to.
struct TargetMeasurement {
  double range_m = 0.0;      // horizontal range [m]
  double bearing_rad = 0.0;  // from north, positive east [rad] (any branch; wrapped internally)
  Eigen::Vector2d uav_position_ne_m = Eigen::Vector2d::Zero();  // the origin: UAV (north, east) [m]
  // Error covariance of uav_position_ne_m [m^2], north-east (zero: the origin is exact). The fix
  // part is one draw per origin_fix_id (a GPS fix); the white part is independent per measurement.
  Eigen::Matrix2d origin_fix_covariance_m2 = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d origin_white_covariance_m2 = Eigen::Matrix2d::Zero();
  std::int64_t origin_fix_id = 0;
};

class TargetTracker {
 public:
  static constexpr int kStates = 4;        // the target's; the filter has kOriginStates more
  static constexpr int kOriginStates = 2;  // with origin_states: the origin's correction b
  static constexpr int kProcessNoise = 2;
  static constexpr int kMeasurementNoise = 2;

  /// Validates (throws std::invalid_argument naming the field).
  explicit TargetTracker(const TargetTrackerParams& params = {});

  /// Predict by dt_s (> 0 and finite once initialized; 0 is allowed: update only), then update
  /// with m when given. Before the first measurement: nothing (report.predicted = false); the
  /// first measurement initializes the state (report.message says so). Never throws.
  StepReport step(double dt_s, const std::optional<TargetMeasurement>& m);

  bool initialized() const { return initialized_; }
  /// Forget the track (the next measurement initializes again; state and covariance read 0).
  void reset();

  /// [north, east, v_north, v_east]; zeros before initialization.
  Eigen::Vector4d state() const { return filter_.x().head<kStates>(); }
  /// Lower-triangular S with P = S S^T (the target's marginal: the filter's S is ordered
  /// [target; b], so its leading 4 x 4 block is the marginal's factor).
  Eigen::Matrix4d sqrt_covariance() const { return filter_.S().topLeftCorner<kStates, kStates>(); }
  Eigen::Matrix4d covariance() const {
    const Eigen::Matrix4d S = sqrt_covariance();
    return S * S.transpose();
  }
  /// Whether the filter carries the origin's correction b (origin_states and a measurement with
  /// a fix covariance seen); b and its covariance (zeros otherwise).
  bool origin_estimated() const { return filter_.n() > kStates; }
  /// Origin error floor when b is drawn (keeps S positive definite for a zero C_fix) [m].
  static constexpr double kOriginSigmaFloorM = 1e-3;
  Eigen::Vector2d origin_correction() const;
  Eigen::Matrix2d origin_correction_covariance() const;

  const TargetTrackerParams& params() const { return params_; }
  const SrSpf& filter() const { return filter_; }

  /// The initial (x, S) the tracker uses for a first measurement (a pure function, for tests).
  /// (Without the origin's covariances: those of the tracker without origin states.)
  static std::pair<Eigen::Vector4d, Eigen::Matrix4d> initial_estimate(
      const TargetTrackerParams& params, const TargetMeasurement& m);

  /// The measurement noise's square root for a measurement at predicted range range_m and
  /// bearing bearing_rad with origin covariance C (added as J C J^T, see the header): a pure
  /// function, for tests.
  static Eigen::Matrix2d measurement_sqrt_noise(const TargetTrackerParams& params, double range_m,
                                                double bearing_rad, const Eigen::Matrix2d& C);

 private:
  // Start (or restart) the filter for measurement m; augmented when origin states apply.
  void initialize(const TargetMeasurement& m);
  // A new fix: b drawn anew (b = 0, P_bb = C_fix, uncorrelated with the target).
  void redraw_origin(const TargetMeasurement& m);

  TargetTrackerParams params_;
  SrSpf filter_;
  bool initialized_ = false;
  std::int64_t fix_id_ = 0;
  // Read by the model functions, which step() binds to `this` (a capture small enough for
  // std::function's inline storage: no allocation, and copies of the tracker stay valid).
  double dt_s_ = 0.0;
  Eigen::Vector2d uav_ne_m_ = Eigen::Vector2d::Zero();
  Mat sqrt_Q_, sqrt_R_, sqrt_R_step_;
  Vec y_;
};

}  // namespace ocp::spf
