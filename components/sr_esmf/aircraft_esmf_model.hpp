// The SR-ESMF's aircraft model: the 12-state SeaScan model of sim/aircraft (paper eq. 32, the
// project's state order aircraft::StateIndex: V alpha q theta p phi r psi beta x y h), inputs
// thrust and surfaces (eq. 33, aircraft::InputIndex), a bounded process disturbance, and the
// sensor report as the measurement (eq. 8), in the EsmfModel form (esmf_model.hpp).
// Middleware-free: std, Eigen, sim/aircraft, sim/sensors (with the sensor suite's measurement-row
// layout, sim/sensors/measurement_rows.hpp, which the SR-SPF's models use too: both estimators
// read a sensor report the same way).
//
//   f       x_k+1 = RK4 of aircraft::dynamics() over dt (rk4_substeps steps), u held, in the
//           configured steady wind                                               (eq. 7 / 34)
//   w_k     in E(0, Q), Q^(1/2) = diag(rate_i dt): per-state disturbance rates (unmodelled
//           accelerations, turbulence, unknown wind, the filter's integration error)  (eq. 9)
//   h       the rows of the sensor report present in the measurement, in sim::MeasurementRow
//           order: gyro p q r | accel x y z | V alpha beta | baro h | GPS N E U, GPS vN vE vU,
//           then this filter's own rows 16-18: the flight computer's attitude solution
//           phi theta psi (sim::ideal_measurements(), the simulator's own models)  (eq. 8)
//   v_k     each sensor's error in its bounded-mode ellipsoid (sim::SensorErrorBounds: noise
//           plus constant bias): measurement_blocks(), one block per ellipsoid, for the
//           filter's sequential updates; measurement_bound_sqrt() is the product bound
//           blockdiag(E_b / a_b), a_b = n_b / sum n (least volume of that family)  (eq. 9)
//   remainders  f and h over the state box by interval hyper-duals (remainder.hpp)  (B2-B3, B7-B8)
//
// Only sensors with a positive definite bound in `sensor_bounds` are used (a Gaussian-mode
// sensor has no bound and cannot be part of a guarantee); aircraft_measurement() drops the rest.
#pragma once

#include "esmf_model.hpp"

#include "sim/sensors/measurement_rows.hpp"
#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/aircraft_params.hpp"
#include "sim/sensors/sensor_suite.hpp"

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace ocp::esmf {

inline constexpr int kAircraftStateDim = aircraft::kNumStates;  // 12

/// u_k of eq. 7 over one filter step: thrust and surfaces (eq. 33, aircraft::InputIndex) held
/// over the step, or one value per RK4 substep: what the plant applied in each of its own steps,
/// so that f integrates exactly the input the truth had (the simulator's actuators move within
/// a 0.05 s step; holding their mean instead costs more than the disturbance bound at a rate
/// limit, README.md). h (eq. 8) uses `u`: pass the input at the measurement's time.
struct AircraftInput {
  aircraft::InputVector<double> u = aircraft::InputVector<double>::Zero();
  /// Empty: u held over rk4_substeps RK4 steps. Otherwise one RK4 step of dt / size per entry,
  /// in time order (the plant's own steps).
  std::vector<aircraft::InputVector<double>> substeps;

  AircraftInput() = default;
  /// A held input (implicit: an InputVector is an input held over the step).
  AircraftInput(const aircraft::InputVector<double>& held) : u(held) {}  // NOLINT
};

/// Rows after the suite's 16 (sim::MeasurementRow): the attitude solution (sim kSensorAttitude),
/// which the SR-SPF does not use.
enum AttitudeRow : int {
  kRowAttitudeRoll = sim::kNumMeasurementRows,  // 16: phi
  kRowAttitudePitch,                            // 17: theta
  kRowAttitudeHeading,                          // 18: psi (unwrapped near the set, see measurement())
};
inline constexpr int kNumAircraftMeasurementRows = sim::kNumMeasurementRows + 3;

/// The rows of one sensor report the filter uses.
struct AircraftMeasurement {
  std::uint32_t mask = 0;  // sim::kSensor* bits of the sensors present
  std::vector<int> rows;   // indices into the 16-row layout (sim::MeasurementRow), in order
  Eigen::VectorXd values;  // y, in the order of rows
};

/// True unless the report carries a GPS fix whose time of validity is known and not the
/// report's own (a fix without a time, NaN, is taken as the report's).
inline bool gps_fix_at_report_time(const sim::SensorSample& s) {
  return !s.has(sim::kSensorGps) || !std::isfinite(s.gps_time_s) || s.gps_time_s == s.time_s;
}

/// Per-state disturbance rates: w_k in E(0, diag((rate dt)^2)) over a step of dt (eq. 9).
struct AircraftDisturbanceBound {
  double airspeed_mps2 = 0.5;       // V
  double flow_angle_radps = 0.02;   // alpha, beta
  double body_rate_radps2 = 0.05;   // p, q, r
  double attitude_radps = 0.002;    // theta, phi, psi
  double position_mps = 0.5;        // x, y, h (an unknown steady wind moves them)
};

/// The wind the filter is not told, bounded: its deviation from the told steady wind (gusts,
/// turbulence, an error of the told wind) and the rate it can change at, averaged over any
/// filter step. What the disturbance set and the GPS velocity's bound then also cover
/// (docs/algorithms.md, "The SR-ESMF in wind"):
///   position  a ball of radius deviation dt (the ground velocity is the air velocity plus it)
///   V, alpha, beta  the air velocity changes by the wind's change c = rate dt over the step, a
///             rotation of (dV, V cos(beta) dalpha, V dbeta): the ellipsoid with semi-axes
///             (c, c / V_min, c / V_min), times (1 + the lift and drag slopes' share)
///   p, q, r   the moments' response to those flow-angle changes over the step,
///             |C_m_alpha|, |C_l_beta|, |C_n_beta| at the largest dynamic pressure, half a step
///   GPS velocity  its bound plus the ball of radius deviation (h predicts it with the told wind)
/// The parts are summed as ellipsoids (their Minkowski sum's outer ellipsoid) with the model's
/// own disturbance set.
struct AircraftWindCover {
  double deviation_mps = 0.0;
  double change_rate_mps2 = 0.0;       ///< a smooth part's rate (gusts)
  double change_per_period_mps = 0.0;  ///< a rough part's change over up to one period (turbulence)
  double period_s = 0.05;
  double min_airspeed_mps = 15.0;
  double max_airspeed_mps = 40.0;
  bool active() const {
    return deviation_mps > 0.0 || change_rate_mps2 > 0.0 || change_per_period_mps > 0.0;
  }
  /// |w(t + dt) - w(t)| <= this.
  double change_over(double dt) const {
    return change_rate_mps2 * dt + std::ceil(dt / period_s - 1e-9) * change_per_period_mps;
  }
};

struct AircraftEsmfConfig {
  /// The filter's own aircraft parameters (configured, never read from the simulator).
  aircraft::AircraftParams params;
  /// RK4 steps per f (the simulator takes one per 0.01 s).
  int rk4_substeps = 1;
  /// The steady wind f and h assume [m/s, NED].
  Eigen::Vector3d wind_ned_mps = Eigen::Vector3d::Zero();
  AircraftDisturbanceBound disturbance;
  AircraftWindCover wind_cover;
  /// Error ellipsoid of each sensor (zero: the sensor is not used).
  sim::SensorErrorBounds sensor_bounds;
};

/// Throws std::invalid_argument naming the field, value and what was expected.
void validate_aircraft_esmf_config(const AircraftEsmfConfig& config);

/// The bounds of SensorSuiteParams{} with every sensor in bounded mode (E = (N + 2) diag(sigma^2),
/// the covariance-matched bound of sim/sensors/noise.hpp).
sim::SensorErrorBounds default_bounded_sensor_errors();

/// sim::SensorSuiteParams{} with every sensor switched to bounded mode (what
/// default_bounded_sensor_errors() describes).
sim::SensorSuiteParams bounded_sensor_suite_params();

/// Q^(1/2) semi-axes for a step of dt (state order).
Eigen::Matrix<double, kAircraftStateDim, 1> disturbance_semi_axes(const AircraftDisturbanceBound& b,
                                                                  double dt);

/// The semi-axes of the disturbance set for a step of dt: the model's (disturbance_semi_axes)
/// and the wind cover's parts, summed as ellipsoids (AircraftWindCover).
Eigen::Matrix<double, kAircraftStateDim, 1> disturbance_semi_axes(const AircraftEsmfConfig& c,
                                                                  double dt);

/// Bounds on the north, east and down components of the disturbance over dt: the model's part
/// plus the wind cover's ball, component by component (each part's own bound, not their outer
/// ellipsoid, which stretches every axis by its weight; AircraftSetEstimator's position tube).
Eigen::Vector3d position_disturbance_half_widths(const AircraftEsmfConfig& c, double dt);
/// The outer ellipsoid of the Minkowski sum of axis-aligned ellipsoids E(0, diag(s_j^2)):
/// E(0, sum_j diag(s_j^2) / a_j) with a_j > 0 summing to 1, a_j proportional to the root of
/// E_j's trace in units of `scale` (the least trace there). Returns its semi-axes.
Eigen::VectorXd minkowski_sum_semi_axes(const std::vector<Eigen::VectorXd>& semi_axes,
                                        const Eigen::VectorXd& scale);

class AircraftEsmfModel
    : public TemplatedModel<AircraftEsmfModel, kAircraftStateDim, AircraftInput,
                            AircraftMeasurement> {
 public:
  AircraftEsmfModel() : AircraftEsmfModel(AircraftEsmfConfig{}) {}
  /// Validates (throws std::invalid_argument naming the field).
  explicit AircraftEsmfModel(const AircraftEsmfConfig& config);

  const AircraftEsmfConfig& config() const { return config_; }
  /// The kSensor* bits of the sensors with a bound (usable in a measurement).
  std::uint32_t usable_mask() const { return usable_mask_; }

  /// The measurement from a report: the sensors of `mask` that sampled (valid_mask) and have a
  /// bound, all taken as the state at the report's time_s; a GPS fix of another time of validity
  /// (latency) is left out (gps_fix_at_report_time()). The attitude solution's heading is reported in (-pi, pi]; the state's psi is not
  /// wrapped, so the heading row is moved by the multiple of 2 pi that puts it nearest
  /// `heading_reference_rad` (the set's centre psi; the true psi is then that row's value within
  /// its error bound as long as the set's psi half-width is below pi minus that bound).
  AircraftMeasurement measurement(const sim::SensorSample& sample,
                                  std::uint32_t mask = 0xffffffffu,
                                  double heading_reference_rad = 0.0) const;

  template <typename T>
  Eigen::Matrix<T, kAircraftStateDim, 1> step(const Eigen::Matrix<T, kAircraftStateDim, 1>& x,
                                              const AircraftInput& u, double dt) const {
    const aircraft::Vector3<T> wind = config_.wind_ned_mps.template cast<T>();
    // One RK4 step per given input (the plant's own steps, dt / count each), else rk4_substeps
    // steps with u held.
    const int n = u.substeps.empty() ? config_.rk4_substeps : static_cast<int>(u.substeps.size());
    const double h = dt / n;
    aircraft::StateVector<T> out = x;
    for (int i = 0; i < n; ++i) {
      const aircraft::InputVector<double>& ui =
          u.substeps.empty() ? u.u : u.substeps[static_cast<std::size_t>(i)];
      out = aircraft::rk4_step(out, ui.template cast<T>().eval(), wind, config_.params, h);
    }
    return out;
  }

  template <typename T>
  Eigen::Matrix<T, Eigen::Dynamic, 1> measure(const Eigen::Matrix<T, kAircraftStateDim, 1>& x,
                                              const AircraftInput& u,
                                              const AircraftMeasurement& y) const {
    const aircraft::InputVector<T> ut = u.u.template cast<T>();
    const aircraft::Vector3<T> wind = config_.wind_ned_mps.template cast<T>();
    const Eigen::Matrix<T, sim::kNumMeasurementRows, 1> all =
        sim::stack_measurements(sim::ideal_measurements(x, ut, wind, config_.params));
    Eigen::Matrix<T, Eigen::Dynamic, 1> out(static_cast<Eigen::Index>(y.rows.size()));
    for (std::size_t i = 0; i < y.rows.size(); ++i) {
      const int r = y.rows[i];
      out(static_cast<Eigen::Index>(i)) = r < sim::kNumMeasurementRows ? all(r)
                                          : r == kRowAttitudeRoll      ? x(aircraft::kPhi)
                                          : r == kRowAttitudePitch     ? x(aircraft::kTheta)
                                                                       : x(aircraft::kPsi);
    }
    return out;
  }

  Eigen::MatrixXd process_bound_sqrt(double dt) const;
  Eigen::VectorXd measurement_values(const AircraftMeasurement& y) const { return y.values; }
  Eigen::MatrixXd measurement_bound_sqrt(const AircraftMeasurement& y) const;
  /// One block per sensor error ellipsoid present (GPS: position and velocity), each with its
  /// own bound (HasMeasurementBlocks).
  std::vector<MeasurementBlock> measurement_blocks(const AircraftMeasurement& y) const;

 private:
  AircraftEsmfConfig config_;
  std::uint32_t usable_mask_ = 0;
  // Lower triangular square roots of the seven error ellipsoids (gyro, accel, air data, baro, GPS
  // position, GPS velocity, attitude), in measurement-row order.
  std::array<Eigen::MatrixXd, 7> block_sqrt_;
};

}  // namespace ocp::esmf
