// The paper's "two-step method" of aerodynamic identification (section "Aerodynamic Model
// Estimation Using the SR-SPF", the column "Two step" of Table 2): step 1, online, an SR-SPF
// estimates the six raw non-dimensional coefficients C_D, C_Y, C_L, C_l, C_m, C_n as random
// walks alongside the 12 aircraft states (only six added states, which "typically reduces
// variation in the parameter estimates"); step 2, offline, a linear least-squares fit of eq. (35)
// to the time series of estimated coefficients gives the 22 Table 2 derivatives. AERO.md has the
// layouts, the defaults and the fit's choices.
//
// Step 1, the 18-state estimation model (same f / h form as aero_model.hpp, eqs. 1-2, A1-A2):
//   state   x = [V alpha q theta p phi r psi beta x_p y_p h | C_D C_Y C_L C_l C_m C_n]   (18)
//   f       aircraft part: RK4 of aircraft::dynamics_from_coefficients() (forces and moments
//             from the coefficient states, held over the step) in the configured steady wind,
//             plus w[0..11]; coefficient part: C_{k+1} = C_k + w[12..17] (random walk)
//   h       the 16 rows of aero_model.hpp (gyro, accel, air data, baro, GPS), with the
//             accelerometer from specific_force_from_coefficients(), selected by valid_mask,
//             plus v (16)
//
// Step 2, fit_derivatives(): per coefficient equation of eq. (35), as the model expands it
// (sim/aircraft/README.md):
//   C_D - [C_D0 + C_D_delta_f df + C_D_k C_L^2]  = C_D_alpha alpha + C_D_delta_e de
//   C_Y                                           = C_Y_beta beta + C_Y_r r^ + C_Y_p p^ + C_Y_delta_r dr
//   C_L - [C_L0 + C_L_delta_e de]                 = C_L_alpha alpha + C_L_q q^ + C_L_delta_f df
//   C_l                                           = C_l_beta beta + C_l_r r^ + C_l_p p^ + C_l_delta_r dr + C_l_delta_a da
//   C_m - [C_m0 + C_m_delta_f df]                 = C_m_alpha alpha + C_m_q q^ + C_m_delta_e de
//   C_n                                           = C_n_beta beta + C_n_r r^ + C_n_p p^ + C_n_delta_r dr + C_n_delta_a da
// (p^ = p b / 2V, q^ = q c / 2V, r^ = r b / 2V). The bracketed terms are not estimated by the
// primary approach either: by default they are subtracted as known (from `known`, with C_L^2
// the sample's own C_L), so both methods identify the same 22 numbers under the same
// assumptions; with TwoStepOptions::fit_intercepts the constant terms C_D0, C_L0, C_m0 (and
// C_Y0, C_l0, C_n0, which the model takes as zero) are fitted as intercepts instead. Solved by
// SVD of the column-scaled regressor matrix; standard errors from the residual variance
// RSS / (N - rank), inflated for lag-1 autocorrelated residuals (a filter's estimates are not
// independent samples); a derivative whose regressor is unexcited or collinear with others (it
// has a component in the numerical null space) is reported unidentifiable, and the fit is then
// not ok. Never throws. The force coefficients are fitted against the state at which the
// accelerometer saw them, the moment coefficients against the middle of the filter step over
// which the gyros saw their effect (two_step_sample(x, x_previous, u)).
#pragma once

#include "components/sr_spf/aero_model.hpp"

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/aircraft_params.hpp"
#include "sim/sensors/sensor_suite.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace ocp::spf {

inline constexpr int kNumCoefficients = 6;
inline constexpr int kCoeffNumStates = kNumAircraftStates + kNumCoefficients;  // 18

/// The six coefficients in state order (= aircraft::AeroCoefficientValues' member order).
enum CoefficientIndex : int {
  kCoeffDrag = 0,   // C_D
  kCoeffSide = 1,   // C_Y
  kCoeffLift = 2,   // C_L
  kCoeffRoll = 3,   // C_l
  kCoeffPitch = 4,  // C_m
  kCoeffYaw = 5,    // C_n
};

/// Index of coefficient i in the 18-state vector.
constexpr int coefficient_state(int i) { return kNumAircraftStates + i; }

/// "C_D", "C_Y", "C_L", "C_l", "C_m", "C_n".
const std::vector<std::string>& coefficient_names();

using CoefficientArray = std::array<double, kNumCoefficients>;

template <typename T, typename Vector>
aircraft::AeroCoefficientValues<T> coefficient_values(const Vector& c) {
  return aircraft::AeroCoefficientValues<T>{T(c[0]), T(c[1]), T(c[2]),
                                            T(c[3]), T(c[4]), T(c[5])};
}

/// Eq. (35)'s six coefficients at (x, u) with the derivatives of `params` (e.g. an initial guess
/// for the coefficient states, or test data).
CoefficientArray coefficients_at(const aircraft::AircraftParams& params,
                                 const aircraft::StateVector<double>& x,
                                 const aircraft::InputVector<double>& u);

/// The 18-state model. Uses AeroModelConfig (known: only the non-aerodynamic parameters enter
/// f and h, the coefficients come from the state). Construction validates; f and h never throw.
class CoeffModel {
 public:
  static constexpr int kStateDim = kCoeffNumStates;                  // n  = 18
  static constexpr int kProcessNoiseDim = kCoeffNumStates;           // nw = 18 (additive)
  static constexpr int kMeasurementNoiseDim = kNumMeasurementRows;   // nv = 16 (additive)

  template <typename T>
  using State = Eigen::Matrix<T, kCoeffNumStates, 1>;

  CoeffModel() : CoeffModel(AeroModelConfig{}) {}
  explicit CoeffModel(const AeroModelConfig& config);

  const AeroModelConfig& config() const { return config_; }

  /// Eq. (1) (x: 18, u: 5, w: 18).
  Vec f(const Vec& x, const Vec& u, const Vec& w) const;
  /// Eq. (2) restricted to the rows of `mask` (x: 18, u: 5, v: 16).
  Vec h(const Vec& x, const Vec& u, const Vec& v, std::uint32_t mask) const;

  /// Noise-free f in any scalar.
  template <typename T>
  State<T> step(const State<T>& x, const aircraft::InputVector<T>& u) const {
    const aircraft::AircraftParamsT<T> p = known_as<T>();
    const auto c = coefficient_values<T>(x.template tail<kNumCoefficients>());
    aircraft::StateVector<T> xa = x.template head<kNumAircraftStates>();
    const aircraft::Vector3<T> wind = config_.wind_ned_mps.template cast<T>();
    const double dt = config_.dt_s / config_.rk4_substeps;
    for (int i = 0; i < config_.rk4_substeps; ++i) {
      xa = aircraft::rk4_step_from_coefficients(xa, u, c, wind, p, dt);
    }
    State<T> out = x;  // coefficients: random walk, unchanged without noise
    out.template head<kNumAircraftStates>() = xa;
    return out;
  }

  /// Noise-free h in any scalar, all 16 rows.
  template <typename T>
  Eigen::Matrix<T, kNumMeasurementRows, 1> measure_all(const State<T>& x,
                                                       const aircraft::InputVector<T>& u) const {
    const aircraft::AircraftParamsT<T> p = known_as<T>();
    const auto c = coefficient_values<T>(x.template tail<kNumCoefficients>());
    const aircraft::StateVector<T> xa = x.template head<kNumAircraftStates>();
    const aircraft::Vector3<T> wind = config_.wind_ned_mps.template cast<T>();
    // ideal_measurements() with the accelerometer replaced: its own accelerometer uses p's
    // derivatives, which this model does not have.
    sim::IdealMeasurements<T> m = sim::ideal_measurements(xa, u, wind, p);
    m.accel_mps2 = aircraft::specific_force_from_coefficients(xa, u, c, p);
    return stack_measurements(m);
  }

 private:
  template <typename T>
  aircraft::AircraftParamsT<T> known_as() const {
    if constexpr (std::is_same_v<T, double>) {
      return config_.known;
    } else {
      return config_.known.template cast<T>();
    }
  }

  AeroModelConfig config_;
};

/// f of eq. (1) for the filter: model.f(x, u, w).
Vec coeff_f(const CoeffModel& model, const Vec& x, const Vec& u, const Vec& w);
/// h of eq. (2) for the filter: model.h(x, u, v, mask).
Vec coeff_h(const CoeffModel& model, const Vec& x, const Vec& u, const Vec& v, std::uint32_t mask);

/// Coefficient process noise: random walk, 1-sigma per step = rate * dt. The coefficients move
/// with every state and control (C_l by ~0.01 in one step of an aileron doublet), and the
/// random walk must follow them with a lag well below a step, or the fit reads the lag as
/// damping (AERO.md); the defaults are ten times the rates of change seen in a multi-axis
/// manoeuvre, tuned on the simulator as the paper tuned on its two. The aircraft-state part is
/// the 34-state model's.
struct CoeffProcessNoise {
  AeroProcessNoise aircraft;  // its derivative_* fields are not used
  CoefficientArray rate_per_s{0.3, 0.3, 3.0, 1.5, 1.5, 0.1};  // C_D C_Y C_L C_l C_m C_n
};

/// 1-sigma per step of the 18 process-noise components for steps of dt_s.
Eigen::Matrix<double, kCoeffNumStates, 1> coeff_process_noise_sigma(const CoeffProcessNoise& levels,
                                                                     double dt_s);
/// sqrt(Q): diag(sigma), 18 x 18.
Eigen::MatrixXd coeff_process_noise_sqrt(const CoeffModel& model,
                                         const CoeffProcessNoise& levels = CoeffProcessNoise{});

/// Initial 1-sigma of the coefficient states: C_D 0.02, C_Y 0.02, C_L 0.2, C_l 0.01, C_m 0.02,
/// C_n 0.005 (a guess from eq. 35 at Table 2's values is good to about a tenth of trim C_L).
CoefficientArray default_coefficient_sigma();

/// Initial sqrt covariance (18 x 18, diagonal).
Eigen::MatrixXd coeff_initial_sqrt_covariance(const AircraftStateSigma& state_sigma,
                                              const CoefficientArray& coefficient_sigma);

// --- Step 2: the least-squares fit -----------------------------------------------------------

/// One sample of the step-1 estimate: the states, the inputs and the estimated coefficients.
/// Samples are in time order (the autocorrelation correction uses neighbours).
struct TwoStepSample {
  aircraft::StateVector<double> x;  // eq. (32) order: the regressors of C_D, C_Y, C_L (and of
                                    // C_l, C_m, C_n unless x_moments is set)
  aircraft::InputVector<double> u;  // eq. (33) order
  CoefficientArray coefficients;    // C_D C_Y C_L C_l C_m C_n
  /// The state the moment coefficients belong to, when it differs from x (see
  /// two_step_sample(x18, x18_previous, u)).
  std::optional<aircraft::StateVector<double>> x_moments;
  /// The input the moment coefficients belong to, when it differs from u (the smoothed
  /// samples: the input over the step that follows x).
  std::optional<aircraft::InputVector<double>> u_moments;
};

/// A sample from an 18-state estimate and the input applied at it, all six equations at x18.
TwoStepSample two_step_sample(const Vec& x18, const Vec& u);

/// A sample from a filter step, time-aligned for each equation: `x18` the estimate after the
/// update at t_{k+1}, `x18_previous` the one at t_k, `u` the input held over the step. The force
/// coefficients are paired with the aircraft state at t_{k+1} (the accelerometer there measures
/// them); the moment coefficients, which the filter learns from the rate change over the step,
/// with the midpoint of the two states. A misalignment of one step biases the damping
/// derivatives badly: a lag tau in C_m reads as a C_m_q error of about tau C_m_alpha 2V/c
/// (200 tau per second at 25 m/s), AERO.md.
TwoStepSample two_step_sample(const Vec& x18, const Vec& x18_previous, const Vec& u);

struct TwoStepOptions {
  /// false: C_D0, C_L0, C_m0 subtracted as known (C_Y0 = C_l0 = C_n0 = 0, as in the model);
  /// true: all six constant terms fitted as intercepts (keys C_D_0, C_Y_0, C_L_0, C_l_0, C_m_0,
  /// C_n_0 in the result).
  bool fit_intercepts = false;
  /// Singular values below rank_tolerance times the largest (of the column-scaled regressors)
  /// count as zero.
  double rank_tolerance = 1e-9;
  /// Inflate each equation's standard errors by sqrt((1 + rho) / (1 - rho)), rho the lag-1
  /// autocorrelation of its residuals in sample order (clamped to [0, 0.95]): the AR(1)
  /// correction for residuals that are not independent, as a filter's coefficient estimates are
  /// not (consecutive estimates share most of their information). rho ~ 0 for independent
  /// residuals, which leaves the errors unchanged.
  bool autocorrelation_correction = true;
};

struct TwoStepFit {
  std::map<std::string, double> value;      // Table 2 keys (+ intercepts); NaN: unidentifiable
  std::map<std::string, double> std_error;  // 1-sigma; +inf: unidentifiable; NaN: no residual dof
  std::vector<std::string> unidentifiable;  // Table 2 order (intercepts last)
  int samples = 0;
  CoefficientArray residual_rms{};          // per equation, sqrt(RSS / N)
  CoefficientArray residual_autocorrelation{};  // per equation, lag 1 (unclamped)
  std::array<int, kNumCoefficients> rank{};          // numerical rank per equation
  std::array<int, kNumCoefficients> unknowns{};      // regressors per equation
  bool ok = false;      // every derivative identifiable with residual dof > 0, all samples valid
  std::string message;  // what was fitted, or what went wrong
};

/// Step 2: fits the 22 Table 2 derivatives to the samples (see the header comment). `known`
/// supplies the geometry for p^, q^, r^ and the terms subtracted as known. A sample with a
/// non-finite value or V <= 0 makes the fit fail (ok = false, no values) naming it.
TwoStepFit fit_derivatives(const std::vector<TwoStepSample>& samples,
                           const aircraft::AircraftParams& known,
                           const TwoStepOptions& options = TwoStepOptions{});

/// `base` with every finite fitted value that is an aircraft parameter (the 22 derivatives, and
/// C_D_0, C_L_0, C_m_0 when fitted as intercepts); unidentifiable ones keep base's values.
/// Throws std::invalid_argument (naming the key) only if the result fails
/// validate_aircraft_params(), i.e. if `base` itself is invalid.
aircraft::AircraftParams apply_fit(const TwoStepFit& fit, const aircraft::AircraftParams& base);

}  // namespace ocp::spf
