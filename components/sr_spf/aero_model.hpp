// The SR-SPF's aircraft estimation model for online aerodynamic identification, the paper's
// "primary approach" (section "Aerodynamic Model Estimation Using the SR-SPF", with eq. 35 and
// Table 2): the 12 aircraft states of eq. (32) augmented with the 22 stability and control
// derivatives of Table 2 as random walks, in the f / h form the filter of eqs. (1)-(2) and
// Appendix A (A1, A2) calls per sigma point. Middleware-free: Eigen, std, sim/aircraft and
// sim/sensors only. AERO.md has the layouts, the defaults and why.
//
//   state   x = [V alpha q theta p phi r psi beta x_p y_p h | theta_1 .. theta_22]   (34)
//           the first 12 in eq. (32) order (aircraft::StateIndex), then the Table 2
//           derivatives in Table 2's order (DerivativeIndex, table2_keys())
//   input   u = [T delta_e delta_a delta_r delta_f]                                  (eq. 33)
//   f       x_{k+1} = f(x_k, u_k, w_k)                                                (eq. 1)
//             aircraft part: RK4 of aircraft::dynamics() over dt (rk4_substeps steps) with the
//               aerodynamic derivatives taken from x and every other parameter from the
//               configured `known` parameters, in the configured steady wind (zero by default),
//               plus w[0..11] (unmodelled accelerations, turbulence, the wind)
//             derivative part: theta_{k+1} = theta_k + w[12..33]  (random walk)
//   wind    optional (AeroModelConfig::wind_states): x gains [w_N w_E w_D] (37), the wind the
//           position kinematics and the GPS rows see, a random walk w_{k+1} = w_k + w[34..36];
//           without it the configured steady wind stands in
//   h       y_k = h(x_k, u_k, v_k)                                                    (eq. 2)
//             the rows of sim::ideal_measurements() at x's own derivatives (the accelerometer
//             depends on them: that is where the force derivatives become observable; the
//             moment derivatives become observable through f and the gyros) selected by the
//             sensor valid_mask, plus the same rows of v (v always has all 16 components)
//
// Measurement rows: the sensor suite's 16 (sim/sensors/measurement_rows.hpp), selected by
// valid_mask bit.
//
// The filter binds u and the mask per step, e.g.
//   auto f = [&](const Vec& x, const Vec& w) { return aero_f(model, x, u_k, w); };
//   auto h = [&](const Vec& x, const Vec& v) { return aero_h(model, x, u_k1, v, mask); };
//   y = select_measurement(sample, mask);
//
// Errors: the configuration is validated when an AeroModel is built (std::invalid_argument
// naming the field); a vector of the wrong size in f / h is a broken invariant and aborts with
// the function, the argument and both sizes (always on). f and h never throw.
#pragma once

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/aircraft_params.hpp"
#include "sim/sensors/measurement_rows.hpp"
#include "sim/sensors/sensor_suite.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

namespace ocp::spf {

using Vec = Eigen::VectorXd;

namespace detail {
/// Aborts with "ocp::spf::<function>: <what> has N rows, expected M" unless v has `expected`
/// rows: the always-on check of f and h (this core links nothing that has OCP_DEMAND).
void demand_size(const Vec& v, Eigen::Index expected, const char* function, const char* what);
}  // namespace detail

inline constexpr int kNumAircraftStates = aircraft::kNumStates;  // 12, eq. (32)
inline constexpr int kNumInputs = aircraft::kNumInputs;          // 5, eq. (33)
inline constexpr int kNumDerivatives = 22;                       // Table 2
inline constexpr int kAeroNumStates = kNumAircraftStates + kNumDerivatives;  // 34

/// The Table 2 derivatives, in Table 2's order (the "two step" column; the printed C_{v_r},
/// C_{l delta_nu}, C_{m delta_a} and C_{n delta} are C_Y_r, C_l_delta_r, C_m_delta_e and
/// C_n_delta_r, see sim/aircraft/README.md). State index = kNumAircraftStates + index. Case
/// matters as in the keys: kCL* is lift, kCl* is roll.
enum DerivativeIndex : int {
  kCDAlpha = 0,    // C_D_alpha
  kCDDeltaE = 1,   // C_D_delta_e
  kCYBeta = 2,     // C_Y_beta
  kCYR = 3,        // C_Y_r
  kCYP = 4,        // C_Y_p
  kCYDeltaR = 5,   // C_Y_delta_r
  kCLAlpha = 6,    // C_L_alpha
  kCLQ = 7,        // C_L_q
  kCLDeltaF = 8,   // C_L_delta_f
  kClBeta = 9,     // C_l_beta
  kClR = 10,       // C_l_r
  kClP = 11,       // C_l_p
  kClDeltaR = 12,  // C_l_delta_r
  kClDeltaA = 13,  // C_l_delta_a
  kCmAlpha = 14,   // C_m_alpha
  kCmQ = 15,       // C_m_q
  kCmDeltaE = 16,  // C_m_delta_e
  kCnBeta = 17,    // C_n_beta
  kCnR = 18,       // C_n_r
  kCnP = 19,       // C_n_p
  kCnDeltaR = 20,  // C_n_delta_r
  kCnDeltaA = 21,  // C_n_delta_a
};

/// Index of derivative i in the 34-state vector.
constexpr int derivative_state(int i) { return kNumAircraftStates + i; }

/// The 22 aircraft-parameter keys (aircraft_params.hpp spelling) in DerivativeIndex order.
const std::vector<std::string>& table2_keys();

using Derivatives = Eigen::Matrix<double, kNumDerivatives, 1>;
using AircraftStateSigma = Eigen::Matrix<double, kNumAircraftStates, 1>;

// --- Measurement layout: the sensor suite's rows (sim/sensors/measurement_rows.hpp) --------

using sim::kNumMeasurementRows;
using sim::MeasurementRow;
using enum sim::MeasurementRow;
using sim::MeasurementVector;
using sim::measurement_row_indices;
using sim::measurement_rows;
using sim::select_measurement;
using sim::select_rows;
using sim::stack_measurements;

// --- Derivatives <-> parameters ------------------------------------------------------------

/// Pointers to the 22 members of AeroCoefficientsT<P>, in DerivativeIndex order.
template <typename P>
constexpr std::array<P aircraft::AeroCoefficientsT<P>::*, kNumDerivatives> derivative_members() {
  using A = aircraft::AeroCoefficientsT<P>;
  return {&A::c_drag_alpha, &A::c_drag_delta_e, &A::c_side_beta,     &A::c_side_r,
          &A::c_side_p,     &A::c_side_delta_r, &A::c_lift_alpha,    &A::c_lift_q,
          &A::c_lift_delta_f, &A::c_roll_beta,  &A::c_roll_r,        &A::c_roll_p,
          &A::c_roll_delta_r, &A::c_roll_delta_a, &A::c_pitch_alpha, &A::c_pitch_q,
          &A::c_pitch_delta_e, &A::c_yaw_beta,  &A::c_yaw_r,         &A::c_yaw_p,
          &A::c_yaw_delta_r, &A::c_yaw_delta_a};
}

/// The `known` parameters with the 22 derivatives replaced by theta (in scalar T: double for the
/// filter, an AutoDiff scalar for Jacobians with respect to the derivatives).
template <typename T, typename Theta>
aircraft::AircraftParamsT<T> params_with_derivatives(const aircraft::AircraftParams& known,
                                                     const Eigen::MatrixBase<Theta>& theta) {
  aircraft::AircraftParamsT<T> out;
  if constexpr (std::is_same_v<T, double>) {
    out = known;
  } else {
    out = known.template cast<T>();
  }
  const auto members = derivative_members<T>();
  for (int i = 0; i < kNumDerivatives; ++i) out.aero.*members[i] = T(theta(i));
  return out;
}

/// The 22 derivatives of a parameter set, in DerivativeIndex order.
Derivatives derivatives_of(const aircraft::AircraftParams& params);

/// Table 2's values ("two step" column) = the project's default truth (AircraftParams{}).
/// Defaults for an initial guess when no better one is configured; a test of the filter against
/// the default simulator should start elsewhere (the filter does not know the truth).
Derivatives table2_defaults();

// --- The model -------------------------------------------------------------------------------

/// What the estimation model is built from. Validated by AeroModel's constructor.
struct AeroModelConfig {
  /// Every non-estimated parameter (mass, inertia, geometry, environment, thrust line, C_L0,
  /// C_D0, C_m0, C_L_delta_e, the flap terms, C_D_k): the filter's own knowledge, configured,
  /// never read from the simulator. Its 22 Table 2 values are ignored by f and h (the state's
  /// are used); derivatives_of(known) is a natural initial guess.
  aircraft::AircraftParams known;
  /// Filter step: the paper's payload ran at 20 Hz.
  double dt_s = 0.05;
  /// RK4 steps of dt_s / rk4_substeps per f. One step of 0.05 s errs by at most 7e-4 rad/s in
  /// the rates (|p| up to 1 rad/s; the roll subsidence, -8.2 rad/s, is the fastest mode), a
  /// seventh of the gyro's sigma; two substeps cut that twenty-fold for twice the cost.
  int rk4_substeps = 1;
  /// The steady wind f and h assume [m/s, NED]. Zero by default: the filter has no wind states,
  /// so an unknown wind is left to the process noise (see AERO.md on what that costs).
  Eigen::Vector3d wind_ned_mps = Eigen::Vector3d::Zero();
  /// Three more states, the wind [m/s, NED] (indices 34..36): the ground track (GPS) then
  /// measures air velocity plus the estimated wind instead of assuming wind_ned_mps. A gusty or
  /// turbulent wind that the filter does not have makes the GPS rows pull the air-relative
  /// states and the derivatives (AERO.md, "Wind states").
  bool wind_states = false;
};

inline constexpr int kNumWindStates = 3;
inline constexpr int kWindState = kAeroNumStates;  // first wind state, when present

/// Throws std::invalid_argument naming the field and value ("AeroModelConfig.dt_s = 0: expected
/// a finite value > 0") when the configuration is unusable.
void validate_aero_model_config(const AeroModelConfig& config);

/// The 34-state model. Construction validates; f and h never throw.
class AeroModel {
 public:
  static constexpr int kStateDim = kAeroNumStates;              // n  = 34
  static constexpr int kProcessNoiseDim = kAeroNumStates;       // nw = 34 (additive)
  static constexpr int kMeasurementNoiseDim = kNumMeasurementRows;  // nv = 16 (additive)

  template <typename T>
  using State = Eigen::Matrix<T, kAeroNumStates, 1>;

  AeroModel() : AeroModel(AeroModelConfig{}) {}
  explicit AeroModel(const AeroModelConfig& config);

  const AeroModelConfig& config() const { return config_; }
  /// 34, or 37 with wind states: the size of x and w in f and h.
  int state_dim() const { return kAeroNumStates + (config_.wind_states ? kNumWindStates : 0); }

  /// Eq. (1): f(x, u, w) (x: 34, u: 5, w: 34).
  Vec f(const Vec& x, const Vec& u, const Vec& w) const;
  /// Eq. (1) with the input changing within the step: column i of `pieces` (5 x m) is held
  /// over the i-th m-th of the step (the plant's own input steps, PlantInputModel's pieces);
  /// each piece takes rk4_substeps RK4 steps. pieces with one column is f.
  Vec f_pieces(const Vec& x, const Eigen::MatrixXd& pieces, const Vec& w) const;
  /// Eq. (2): h(x, u, v) restricted to the rows of `mask` (x: 34, u: 5, v: 16).
  Vec h(const Vec& x, const Vec& u, const Vec& v, std::uint32_t mask) const;

  /// `known` with the derivatives of the 34-state x.
  aircraft::AircraftParams params_at(const Vec& x) const;

  /// Noise-free f in any scalar (AutoDiff for Jacobians).
  template <typename T>
  State<T> step(const State<T>& x, const aircraft::InputVector<T>& u) const {
    const aircraft::AircraftParamsT<T> p =
        params_with_derivatives<T>(config_.known, x.template tail<kNumDerivatives>());
    aircraft::StateVector<T> xa = x.template head<kNumAircraftStates>();
    const aircraft::Vector3<T> wind = config_.wind_ned_mps.template cast<T>();
    const double dt = config_.dt_s / config_.rk4_substeps;
    for (int i = 0; i < config_.rk4_substeps; ++i) xa = aircraft::rk4_step(xa, u, wind, p, dt);
    State<T> out = x;  // derivatives: random walk, unchanged without noise
    out.template head<kNumAircraftStates>() = xa;
    return out;
  }

  /// Noise-free f with the input in pieces (columns of 5), each held over dt_s / pieces.
  template <typename T>
  State<T> step_pieces(const State<T>& x, const Eigen::Matrix<T, aircraft::kNumInputs, Eigen::Dynamic>& pieces) const {
    return step_pieces<T>(x, pieces, config_.wind_ned_mps.template cast<T>());
  }
  /// The same in a given steady wind [m/s, NED] (the wind states' value).
  template <typename T>
  State<T> step_pieces(const State<T>& x, const Eigen::Matrix<T, aircraft::kNumInputs, Eigen::Dynamic>& pieces,
                       const aircraft::Vector3<T>& wind) const {
    const aircraft::AircraftParamsT<T> p =
        params_with_derivatives<T>(config_.known, x.template tail<kNumDerivatives>());
    aircraft::StateVector<T> xa = x.template head<kNumAircraftStates>();
    const auto m = pieces.cols();
    const double dt = config_.dt_s / static_cast<double>(m * config_.rk4_substeps);
    for (Eigen::Index j = 0; j < m; ++j) {
      const aircraft::InputVector<T> u = pieces.col(j);
      for (int i = 0; i < config_.rk4_substeps; ++i) xa = aircraft::rk4_step(xa, u, wind, p, dt);
    }
    State<T> out = x;
    out.template head<kNumAircraftStates>() = xa;
    return out;
  }

  /// Noise-free h in any scalar, all 16 rows.
  template <typename T>
  Eigen::Matrix<T, kNumMeasurementRows, 1> measure_all(const State<T>& x,
                                                       const aircraft::InputVector<T>& u) const {
    return measure_all<T>(x, u, config_.wind_ned_mps.template cast<T>());
  }
  /// The same in a given wind [m/s, NED].
  template <typename T>
  Eigen::Matrix<T, kNumMeasurementRows, 1> measure_all(const State<T>& x, const aircraft::InputVector<T>& u,
                                                       const aircraft::Vector3<T>& wind) const {
    const aircraft::AircraftParamsT<T> p =
        params_with_derivatives<T>(config_.known, x.template tail<kNumDerivatives>());
    const aircraft::StateVector<T> xa = x.template head<kNumAircraftStates>();
    return stack_measurements(sim::ideal_measurements(xa, u, wind, p));
  }

 private:
  AeroModelConfig config_;
};

/// f of eq. (1) for the filter: model.f(x, u, w).
Vec aero_f(const AeroModel& model, const Vec& x, const Vec& u, const Vec& w);
/// h of eq. (2) for the filter: model.h(x, u, v, mask).
Vec aero_h(const AeroModel& model, const Vec& x, const Vec& u, const Vec& v, std::uint32_t mask);

// --- Defaults (AERO.md explains each number) -----------------------------------------------

/// 1-sigma of each derivative's initial guess: fraction * |guess|, at least floor [1/rad].
Derivatives derivative_sigma(const Derivatives& guess, double fraction = 0.3, double floor = 0.01);

/// Initial 1-sigma of the 12 aircraft states, eq. (32) order: what a filter started from one
/// sensor report (air data, attitude from a leveller, GPS) can claim.
AircraftStateSigma default_initial_state_sigma();

/// Initial sqrt covariance S_xx,0 of eq. (4) (34 x 34, diagonal, hence lower triangular).
Eigen::MatrixXd aero_initial_sqrt_covariance(const AircraftStateSigma& state_sigma,
                                             const Derivatives& derivative_sigma);

/// Process-noise levels. Aircraft-state part: a white acceleration-like disturbance held over
/// each step, 1-sigma per step = level * dt. Derivative part: random walk, 1-sigma per step =
/// derivative_fraction_per_sqrt_s * max(|scale|, derivative_floor) * sqrt(dt).
struct AeroProcessNoise {
  double airspeed_mps2 = 1.5;        // V: gust acceleration (light Dryden turbulence: ~1.6
                                     // m/s^2 rms per axis at 20 Hz), thrust model error
  double flow_angle_radps = 0.06;    // alpha, beta: that gust acceleration / 25 m/s
  double body_rate_radps2 = 0.05;    // p, q, r: eq. (35)'s truncation, rotational gusts
  double attitude_radps = 0.002;     // theta, phi, psi: the kinematics are exact; regularises
  double position_mps = 1.0;         // x_p, y_p, h: wind uncertainty (no wind states)
  double derivative_fraction_per_sqrt_s = 0.01;  // 1 % of |value| per sqrt(s)
  double derivative_floor = 0.01;                // [1/rad]
};

/// 1-sigma per step of the 34 process-noise components for steps of dt_s; `derivative_scale`
/// (typically the initial guess) sets each derivative's random-walk size.
Eigen::Matrix<double, kAeroNumStates, 1> aero_process_noise_sigma(
    const AeroProcessNoise& levels, const Derivatives& derivative_scale, double dt_s);

/// sqrt(Q) of eq. (4): diag(sigma), 34 x 34.
Eigen::MatrixXd aero_process_noise_sqrt(const AeroModel& model,
                                        const AeroProcessNoise& levels = AeroProcessNoise{});

/// The white-noise 1-sigma of each of the 16 rows in a sensor-suite configuration (biases and
/// bounded-mode settings are not represented; see AERO.md).
MeasurementVector measurement_noise_sigma(const sim::SensorSuiteParams& params);

/// measurement_noise_sigma(SensorSuiteParams{}): gyro 0.005 rad/s, accel 0.05 m/s^2, air data
/// 0.3 m/s and 0.5 deg, baro 1 m, GPS 1.5 / 1.5 / 3 m and 0.1 / 0.1 / 0.2 m/s.
MeasurementVector default_measurement_noise_sigma();

/// `sigma` with an allowance for the wind the model does not know (it predicts the GPS ground
/// velocity as the air velocity plus the configured steady wind): the GPS velocity rows become
/// hypot(sigma, wind_sigma_mps) horizontally and hypot(sigma, wind_sigma_mps / 2) vertically.
/// Without it, in turbulence the filter bends beta, psi and alpha to make the air velocity match
/// the ground velocity, and the derivatives with them (AERO.md); 1 m/s suits light turbulence.
MeasurementVector with_wind_allowance(const MeasurementVector& sigma, double wind_sigma_mps);

/// sqrt(R) of eq. (4): diag(sigma), 16 x 16 (the full v; h uses the rows of its mask).
Eigen::MatrixXd measurement_noise_sqrt(const MeasurementVector& sigma);

}  // namespace ocp::spf
