// The SR-SPF on the SeaScan with the sensor report as its clock: what the components
// ocp.sr_spf.AircraftAero and ocp.sr_spf.TwoStep run, middleware-free.
//
//   AircraftAero   the paper's primary approach (section "Aerodynamic Model Estimation Using the
//                  SR-SPF"): the 12 states of eq. (32) and the 22 derivatives of Table 2 as
//                  random walks (aero_model.hpp, 34 states)
//   TwoStep        the two-step method's online part: the 12 states and the six raw
//                  coefficients C_D .. C_n (two_step.hpp, 18 states); the least-squares fit to
//                  the derivatives (step 2) runs on the collected samples at the end (report())
//
// One filter step per sensor report: u is the plant's applied input over the step, reconstructed
// from the commanded surfaces (plant_input.hpp); y the report's rows (sim/sensors'
// measurement-row layout) of the sensors it carries. The filter starts from the first report
// (initial_aircraft_state()) with the derivatives' priors.
#pragma once

#include "aero_model.hpp"
#include "plant_input.hpp"
#include "sr_spf.hpp"
#include "smoother.hpp"
#include "two_step.hpp"

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/aircraft_params.hpp"
#include "sim/sensors/sensor_suite.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace ocp::spf {

/// What both aircraft models are configured with (the parameters both components share).
struct AircraftFilterParams {
  double sigma_f = 1.7320508075688772;  ///< sqrt(3), eq. (5)
  aircraft::AircraftParams known;       ///< the filter's model, not the simulator's truth
  AeroProcessNoise process;
  PlantInputParams input;
  int rk4_substeps = 1;
  double gps_wind_allowance_mps = 1.0;

  template <class V>
  void visit_common(V& v);
  template <class V>
  void visit_tail(V& v);
};

/// A change detector on the body-rate innovations (fault estimation at any time, without a
/// failure model): per axis a one-sided CUSUM g = max(0, g + z^2 - drift) of the gyro row's
/// normalized innovation z; when g passes `threshold` the model changed on that axis, and the
/// covariance of its control derivatives is released (roll: C_l_delta_a, C_l_delta_r; pitch:
/// C_m_delta_e; yaw: C_n_delta_r, C_n_delta_a) to release_fraction |value| + release_floor,
/// so the next control activity learns the new value; then the axis rests for hold_s.
struct ChangeDetectorParams {
  bool enabled = true;
  double drift = 2.0;       // healthy flight: mean z^2 0.25, z^2 > 9 in 0.03 % of the steps
  double threshold = 15.0;  // a halved aileron: z^2 of 14 and 13 at the first doublet
  double release_fraction = 0.5;
  double release_floor = 0.05;    ///< [1/rad]
  double hold_s = 3.0;
  /// On an alarm the filter goes back to where the CUSUM run began (the change-time estimate:
  /// the last step with g = 0), releases there and replays the steps since, so the innovations
  /// that raised the alarm are not spent on the other derivatives first; at most this far back.
  double replay_s = 2.0;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, {.description = "release the control derivatives' covariance when the body-rate innovations say the model changed"});
    v("drift", drift, {.min = 1.0, .description = "CUSUM drift: z^2 above this accumulates (z: the gyro row's normalized innovation)"});
    v("threshold", threshold, {.min = 1.0, .description = "CUSUM decision level"});
    v("release_fraction", release_fraction, {.min = 0.0, .description = "1-sigma after a release, fraction of |value|"});
    v("release_floor", release_floor, {.unit = "1/rad", .min = 0.0});
    v("hold_s", hold_s, {.unit = "s", .min = 0.0, .description = "an axis rests this long after a release"});
    v("replay_s", replay_s, {.unit = "s", .min = 0.0, .max = 30.0, .description = "on an alarm, release where the CUSUM run began and replay the steps since (at most this far back); 0: release at the alarm"});
  }
};

/// The wind the aero filter assumes or estimates (AERO.md, "Wind states").
struct WindStateParams {
  bool estimate = false;                       ///< three wind states (a random walk each)
  std::array<double, 3> ned_mps{0.0, 0.0, 0.0};  ///< the steady wind told; the estimate's start
  double initial_sigma_mps = 3.0;              ///< 1-sigma of that start, per axis
  /// Random-walk intensity, horizontal and vertical. Dryden turbulence of standard deviation
  /// sigma and time constant T = L / V changes the wind by about sigma sqrt(3 / T) per sqrt(s)
  /// over a short step (the second-order form's slope at 0): light turbulence at 100 m and
  /// 25 m/s, 1.06 sqrt(3 / 10.5) and 0.77 sqrt(3 / 4) m/s.
  std::array<double, 2> walk_mps_per_sqrt_s{0.6, 0.7};

  template <class V>
  void visit(V& v) {
    v("estimate", estimate, {.description = "estimate the wind (three states, NED): the GPS rows then see air velocity plus that wind; false: the steady wind below is the truth to the filter"});
    v("ned_mps", ned_mps, {.unit = "m/s", .description = "the steady wind told to the filter (NED); with estimate, where the estimate starts"});
    v("initial_sigma_mps", initial_sigma_mps, {.unit = "m/s", .min = 0.0, .description = "with estimate: 1-sigma of the start, per axis"});
    v("walk_mps_per_sqrt_s", walk_mps_per_sqrt_s, {.unit = "m/s/sqrt(s)", .min = 0.0, .description = "with estimate: random-walk intensity, horizontal and vertical (turbulence: sigma sqrt(3 L / V) per sqrt(s))"});
  }
};

/// ocp.sr_spf.AircraftAero's parameters.
struct AeroEstimatorParams : AircraftFilterParams {
  Derivatives prior = table2_defaults();   ///< initial guess of the 22 derivatives
  double prior_sigma_fraction = 0.3;       ///< 1-sigma of each guess, fraction of |guess|
  double prior_sigma_floor = 0.01;         ///< ... at least this [1/rad]
  /// Random walk of the control derivatives (C_*_delta_*), fraction of |prior| per sqrt(s);
  /// unset: process.derivative_fraction_per_sqrt_s. The change detector makes up for a smaller one.
  std::optional<double> control_fraction_per_sqrt_s;
  ChangeDetectorParams change_detector;
  WindStateParams wind;

  template <class V>
  void visit(V& v);
};

/// ocp.sr_spf.TwoStep's parameters.
struct TwoStepEstimatorParams : AircraftFilterParams {
  /// Random walk of C_D .. C_n: fast enough for the smoothed estimates to follow a manoeuvre
  /// (AERO.md, "Step 1's smoother": 0.02 left C_m_q 76 % off, 0.3 to 3 within 12-40 %).
  double coefficient_per_sqrt_s = 0.3;
  /// Step 1's estimates are smoothed over this much of the following flight before the fit
  /// (smoother.hpp; AERO.md, "Step 1's smoother"); 0: the filtered estimates.
  double smoother_lag_s = 1.0;

  template <class V>
  void visit(V& v);
};

/// A two-step sample from smoothed estimates x_{k|N}, x_{k+1|N}: the forces at x with u_at_x
/// (the input the plant applies at t_k), the moments at the midpoint with u_over_step (the
/// average input over [t_k, t_k+1]).
TwoStepSample smoothed_sample(const Vec& x, const Vec& u_at_x, const Vec& x_next, const Vec& u_over_step);

/// The 12 aircraft states a filter started cold can claim from one sensor report: air data,
/// body rates, theta = alpha (level flight), the heading given, the GPS position (or the baro
/// altitude); defaults for what the report lacks.
aircraft::StateVector<double> initial_aircraft_state(const sim::SensorSample& s, double heading_rad);

/// The heading a filter started from one report takes: the GPS ground course above 1 m/s, else 0.
double initial_heading(const sim::SensorSample& s);

/// One filter step's outcome.
struct AircraftStepResult {
  StepReport report;
  double time_s = 0.0;                       ///< the sensor report's time
  aircraft::InputVector<double> u;           ///< the input the step used (after the input fault)
};

class AircraftEstimator {
 public:
  enum class Model { kAero, kTwoStep };

  /// Throws std::invalid_argument for a configuration the model rejects. `dt_s`: the filter
  /// step (the component's task period).
  AircraftEstimator(const AeroEstimatorParams& params, double dt_s);
  AircraftEstimator(const TwoStepEstimatorParams& params, double dt_s);

  Model model() const { return model_; }
  /// A commanded-surfaces sample (the plant's input, reconstructed by PlantInputModel).
  void add_command(std::int64_t stamp_ns, const aircraft::InputVector<double>& u) {
    input_.add_command(stamp_ns, u);
  }
  /// One sensor report. The first starts the filter (nullopt); each later one is a step.
  std::optional<AircraftStepResult> step(std::int64_t stamp_ns, const sim::SensorSample& s);

  bool started() const { return started_; }
  const SrSpf& filter() const { return filter_; }
  double last_nis() const { return last_nis_; }
  int last_innovation_dim() const { return last_innovation_dim_; }
  bool last_recovered() const { return last_recovered_; }
  /// Releases by the change detector so far (roll, pitch, yaw).
  const std::array<int, 3>& releases() const { return releases_; }
  /// Two-step: the samples collected for step 2.
  /// The two-step samples so far (with the smoother, those that left its window).
  const std::vector<TwoStepSample>& samples() const { return samples_; }

  /// The history CSV (one line per step): time, each estimated parameter and its 1-sigma, the
  /// NIS, the input the step used and the estimated body rates.
  std::string history_header() const;
  std::string history_row(const AircraftStepResult& r) const;
  /// The derivative table at the end of the run (Markdown): the estimates with 2 sigma, or the
  /// two-step fit with 2 standard errors.
  std::string report() const;

 private:
  AircraftEstimator(Model model, const AircraftFilterParams& common, double dt_s);
  void start(const sim::SensorSample& s);
  /// What one filter step is given (kept for the detector's replay).
  struct StepInput {
    double time_s = 0.0;
    std::uint32_t mask = 0;
    Vec y;
    Vec u;                   // the average input over the step
    Eigen::MatrixXd pieces;  // the plant's input steps, or empty
  };
  StepReport filter_step(const StepInput& in);
  /// The change detector after an update: the axes whose CUSUM passed its threshold (bit per
  /// axis), and where the earliest of their runs began.
  int detect_changes(const StepReport& report, std::uint32_t mask, double t_s, double& run_start_s);
  /// Releases the control derivatives of the axes in `axes` at the filter's present state.
  void release(int axes);

  Model model_;
  AeroModelConfig cfg_;
  std::optional<AeroModel> aero_;
  std::optional<CoeffModel> coeffs_;
  SrSpf filter_;
  PlantInputModel input_;
  Derivatives prior_ = Derivatives::Zero();
  Derivatives derivative_sigma_ = Derivatives::Zero();
  Mat sqrt_Q_, sqrt_R_;
  bool started_ = false;
  std::int64_t last_stamp_ = 0;
  double last_nis_ = std::nan("");
  int last_innovation_dim_ = 0;
  bool last_recovered_ = false;
  std::vector<TwoStepSample> samples_;
  /// The two-step samples from the smoother's estimates as they leave its window: x_{k|N}
  /// with x_{k-1|N} and the step's input.
  void take_smoothed(const std::vector<Vec>& estimates);
  std::optional<FixedLagSmoother> smoother_;
  struct StepInputs {
    Vec at_report;  // the input the plant applies at the step's end (the report)
    Vec average;    // over the step
  };
  std::deque<StepInputs> smoother_inputs_;  // of the step that gave each window entry (empty: none)
  struct SmoothedEnd {
    Vec x;         // the last smoothed estimate paired so far
    StepInputs u;  // its step's inputs
  };
  SmoothedEnd smoothed_end_;
  /// The sample of `end` and the next smoothed estimate x (with its step's inputs u), if both
  /// are complete; x becomes the end.
  static void pair_smoothed(const Vec& x, const StepInputs& u, SmoothedEnd& end, std::vector<TwoStepSample>& out);
  ChangeDetectorParams detector_;
  std::array<double, 3> cusum_{};
  std::array<double, 3> rest_until_s_{-1.0, -1.0, -1.0};
  std::array<double, 3> run_start_s_{};
  struct Snapshot {
    Vec x;
    Mat S;
    StepInput input;  // the step taken from (x, S)
  };
  std::deque<Snapshot> recent_;  // the last replay_s of steps, for the detector's replay
  std::array<int, 3> releases_{};
  WindStateParams wind_;
};

template <class V>
void AircraftFilterParams::visit_common(V& v) {
  v("sigma_f", sigma_f, {.min = 1e-3, .description = "sigma-point scaling of eq. (5)"});
  v("known", known);
}

template <class V>
void AircraftFilterParams::visit_tail(V& v) {
  v("process.airspeed_mps2", process.airspeed_mps2, {.unit = "m/s^2", .min = 0.0});
  v("process.flow_angle_radps", process.flow_angle_radps, {.unit = "rad/s", .min = 0.0});
  v("process.body_rate_radps2", process.body_rate_radps2, {.unit = "rad/s^2", .min = 0.0});
  v("process.attitude_radps", process.attitude_radps, {.unit = "rad/s", .min = 0.0});
  v("process.position_mps", process.position_mps, {.unit = "m/s", .min = 0.0});
}

template <class V>
void AeroEstimatorParams::visit(V& v) {
  visit_common(v);
  for (int i = 0; i < kNumDerivatives; ++i)
    v("prior." + table2_keys()[static_cast<std::size_t>(i)], prior(i), {.unit = "1/rad", .description = "initial guess"});
  v("prior_sigma_fraction", prior_sigma_fraction, {.min = 0.0, .description = "1-sigma of each initial guess, as a fraction of |guess|"});
  v("prior_sigma_floor", prior_sigma_floor, {.unit = "1/rad", .min = 1e-9});
  v("process.derivative_fraction_per_sqrt_s", process.derivative_fraction_per_sqrt_s, {.unit = "1/sqrt(s)", .min = 0.0, .description = "random-walk intensity of the derivatives, fraction of |prior|"});
  v("process.derivative_floor", process.derivative_floor, {.unit = "1/rad", .min = 0.0});
  v("process.control_fraction_per_sqrt_s", control_fraction_per_sqrt_s, {.unit = "1/sqrt(s)", .min = 0.0, .description = "the control derivatives' random walk; unset: derivative_fraction_per_sqrt_s"});
  visit_tail(v);
  v("change_detector", change_detector);
  v("wind", wind);
  v("", input);
  v("rk4_substeps", rk4_substeps, {.min = 1.0, .max = 20.0});
  v("gps_wind_allowance_mps", gps_wind_allowance_mps, {.unit = "m/s", .min = 0.0, .description = "added to the GPS velocity noise for the wind the model does not have; not used with wind.estimate"});
}

template <class V>
void TwoStepEstimatorParams::visit(V& v) {
  visit_common(v);
  visit_tail(v);
  v("process.coefficient_per_sqrt_s", coefficient_per_sqrt_s, {.unit = "1/sqrt(s)", .min = 0.0, .description = "random walk of C_D .. C_n"});
  v("smoother_lag_s", smoother_lag_s, {.unit = "s", .min = 0.0, .max = 60.0, .description = "step 1's estimates smoothed (fixed-lag unscented RTS) over this much of the following flight; 0: filtered"});
  v("", input);
  v("rk4_substeps", rk4_substeps, {.min = 1.0, .max = 20.0});
  v("gps_wind_allowance_mps", gps_wind_allowance_mps, {.unit = "m/s", .min = 0.0, .description = "added to the GPS velocity noise: the model assumes still air"});
}

}  // namespace ocp::spf
