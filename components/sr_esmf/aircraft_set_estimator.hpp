// The SR-ESMF on the SeaScan with the sensor report as its clock: what the component
// ocp.sr_esmf.SrEsmf runs, middleware-free (std, Eigen, sim/aircraft, sim/sensors).
//
// One filter step per sensor report, in stamp order: predict (B1-B6) from the last report's
// stamp to this one with the plant's applied input, one RK4 substep per plant step, then update
// (B7-B15) with the report's sensors. The filter starts from the first report in which every
// state is measured directly (gyro, air data, attitude, GPS, baro), with the set those sensors'
// own bounds give (start_set()), so the first set holds the truth by construction; after a
// failed step it starts again the same way.
//
// Timing assumptions (README.md): every reading of a report is the state at the report's stamp
// (a GPS fix of another time is left out, gps_fix_at_report_time()); the applied inputs are the
// plant's, stamped at the start of the step they are applied over.
#pragma once

#include "aircraft_esmf_model.hpp"
#include "ellipsoid.hpp"
#include "sr_esmf.hpp"

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/aircraft/aircraft_params.hpp"
#include "sim/sensors/sensor_suite.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ocp::esmf {

/// The sensors the first set is built from: each state measured directly.
inline constexpr std::uint32_t kDirectSensors = sim::kSensorGyro | sim::kSensorAirData |
                                                sim::kSensorBaro | sim::kSensorGps |
                                                sim::kSensorAttitude;

/// The estimator as a descriptor configures it (the parameters of ocp.sr_esmf.SrEsmf).
struct AircraftSetEstimatorConfig {
  aircraft::AircraftParams known;                 ///< the filter's model, not the simulator's truth
  int rk4_substeps = 5;
  Eigen::Vector3d wind_ned_mps = Eigen::Vector3d::Zero();
  AircraftDisturbanceBound disturbance;
  /// The sensors' sigmas: each bound is (N + 2) diag(sigma^2), as the simulator's bounded mode.
  sim::SensorSuiteParams sensors = bounded_sensor_suite_params();
  /// Used sensors: gyro, accel, air data, baro, GPS, attitude.
  std::array<bool, 6> use{true, true, true, true, true, true};
  double suspect_for_s = 10.0;
  double initial_margin = 1.0;
  SrEsmfOptions options;
  std::vector<double> trace_state_weights = std::vector<double>(kAircraftStateDim, 1.0);

  template <class V>
  void visit(V& v);
  template <class E>
  void check(E& error) const {
    if ((use_mask() & kDirectSensors) != kDirectSensors)
      error("sensors", "gyro, air_data, baro, gps and attitude in use (the first set is built from them)",
            "one of them with use: false");
  }

  /// The kSensor* bits of the used sensors.
  std::uint32_t use_mask() const;
  /// The filter's options with the state weights (empty when all are 1).
  SrEsmfOptions filter_options() const;
  /// The model's configuration; throws std::invalid_argument for sigmas that give no bound.
  AircraftEsmfConfig model_config() const;
};

/// What one sensor report did.
struct SetStep {
  bool published = false;       ///< a set for the report's stamp (started, updated or failed)
  std::int64_t state_time_ns = 0;
  bool invalid = false;         ///< a failed step: the set no longer holds the truth; restart
  bool inexact_input = false;   ///< the applied input held over the step (one was missing)
  bool block_skipped = false;   ///< a measurement block left out (non-finite, skipped update)
  bool disjoint = false;        ///< the delta check fired (B15)
  bool suspect = false;         ///< within suspect_for_s of a fired delta check
  std::vector<std::string> anomalies;  ///< for the health topic, in order
};

/// Cumulative counts, for the health topic.
struct SetEstimatorCounts {
  std::int64_t steps = 0, updates = 0, disjoint_updates = 0, inflation_steps = 0,
               skipped_blocks = 0, failed_steps = 0, restarts = 0, steps_without_input = 0,
               inexact_inputs = 0, misaligned_gps_fixes = 0, nonfinite_readings = 0,
               skipped_updates = 0;
};

class AircraftSetEstimator {
 public:
  using Filter = SrEsmf<AircraftEsmfModel>;
  /// Throws std::invalid_argument naming the problem (a bound, the model).
  explicit AircraftSetEstimator(const AircraftSetEstimatorConfig& config);

  /// An input the plant applied from `stamp_ns` on (non-finite ones are left out).
  void add_applied_input(std::int64_t stamp_ns, const aircraft::InputVector<double>& u);
  /// One sensor report: the first set, or a predict and an update.
  SetStep step(std::int64_t stamp_ns, const sim::SensorSample& s);
  /// After a batch of reports: while no set is carried, only the newest applied input can matter.
  void end_batch();

  /// The current set (valid once a step published one).
  Ellipsoid<kAircraftStateDim> set() const { return filter_.ellipsoid(); }
  double delta() const { return filter_.delta(); }
  const Filter& filter() const { return filter_; }
  const SetEstimatorCounts& counts() const { return counts_; }

  /// The first set from one report's direct readings: each state within its sensor's bound
  /// (`bounds` the sensors' error ellipsoids), so the box of half-widths c holds the truth and
  /// the ellipsoid margin sqrt(n) c around it (B4) holds the box. Heading: psi of the report
  /// moved to the turn nearest `heading_reference_rad` when given (a restart keeps the turn
  /// count of the set it replaces). nullopt unless every direct sensor is in the report, the
  /// GPS fix is of the report's time and every reading is finite.
  static std::optional<Ellipsoid<kAircraftStateDim>> start_set(
      const sim::SensorSample& s, const sim::SensorErrorBounds& bounds, double margin,
      std::optional<double> heading_reference_rad);

  /// The kSensor* bits of the sensors whose every reported value is finite.
  static std::uint32_t finite_sensors(const sim::SensorSample& s);

 private:
  /// The input over (t0, t1] (eq. 7's u_k): the plant's applied inputs, one RK4 substep each;
  /// when the one stamped t1 is missing, their mean (or the last one) held over the step.
  /// `u` is the one stamped t1 (h at the report's time). nullopt: none known yet.
  std::optional<AircraftInput> input_over(std::int64_t t0, std::int64_t t1, bool* inexact);
  void fail(std::int64_t stamp, const std::string& what, SetStep& out);

  Filter filter_;
  sim::SensorErrorBounds bounds_;
  std::uint32_t use_mask_;
  double initial_margin_;
  std::int64_t suspect_for_ns_;
  std::deque<std::pair<std::int64_t, aircraft::InputVector<double>>> applied_;
  std::optional<aircraft::InputVector<double>> last_input_;
  std::int64_t last_stamp_ = 0;
  std::int64_t last_disjoint_ = -1;          // state time of the last fired delta check
  std::int64_t last_disjoint_report_ = -1;   // when an anomaly last said so
  std::int64_t disjoint_since_report_ = 0;
  bool restart_pending_ = false;
  SetEstimatorCounts counts_;
};

template <class V>
void AircraftSetEstimatorConfig::visit(V& v) {
  v("known", known);
  v("rk4_substeps", rk4_substeps, {.min = 1.0, .max = 1000.0, .description = "RK4 steps per filter step (f of eq. 7): one per plant step, to integrate the applied surfaces exactly"});
  v("wind_ned_mps", wind_ned_mps, {.unit = "m/s", .description = "the steady wind f and h assume (north, east, down)"});
  v("disturbance.airspeed_mps2", disturbance.airspeed_mps2, {.unit = "m/s^2", .min = 0.0, .description = "bound of w_k (eq. 9) per unit time"});
  v("disturbance.flow_angle_radps", disturbance.flow_angle_radps, {.unit = "rad/s", .min = 0.0});
  v("disturbance.body_rate_radps2", disturbance.body_rate_radps2, {.unit = "rad/s^2", .min = 0.0});
  v("disturbance.attitude_radps", disturbance.attitude_radps, {.unit = "rad/s", .min = 0.0});
  v("disturbance.position_mps", disturbance.position_mps, {.unit = "m/s", .min = 0.0});
  const char* bound = "the bound is (N+2) diag(sigma^2), as the simulator's bounded mode";
  v("sensors.gyro.sigma", sensors.gyro.noise.sigma, {.unit = "rad/s", .min = 0.0, .description = bound});
  v("sensors.accel.sigma", sensors.accel.noise.sigma, {.unit = "m/s^2", .min = 0.0, .description = bound});
  v("sensors.air_data.sigma", sensors.air_data.noise.sigma, {.unit = "m/s, rad, rad", .min = 0.0, .description = bound});
  v("sensors.baro.sigma", sensors.baro.noise.sigma(0), {.unit = "m", .min = 0.0});
  v("sensors.gps.position.sigma", sensors.gps.position.sigma, {.unit = "m", .min = 0.0, .description = bound});
  v("sensors.gps.velocity.sigma", sensors.gps.velocity.sigma, {.unit = "m/s", .min = 0.0, .description = bound});
  v("sensors.attitude.sigma", sensors.attitude.noise.sigma, {.unit = "rad", .min = 0.0, .description = bound});
  const char* names[] = {"gyro", "accel", "air_data", "baro", "gps", "attitude"};
  for (std::size_t i = 0; i < use.size(); ++i)
    v(std::string("sensors.") + names[i] + ".use", use[i], {.description = "intersect with this sensor's measurements"});
  v("suspect_for_s", suspect_for_s, {.unit = "s", .min = 0.0, .description = "sets are flagged kSetSuspect for this long after a delta check fired (the assumptions were violated)"});
  v("initial_margin", initial_margin, {.min = 1.0, .max = 100.0, .description = "the first set: the direct sensors' bounds times this"});
  v("parameter_choice", options.parameter_choice, {.description = "beta_k, rho_k+1: eq. 15 (trace) or eq. 16 (volume)", .choices = {"trace", "volume"}});
  v("trace_state_weights", trace_state_weights, {.min = 1e-6, .description = "trace mode: per-state factors on eq. 15's trace (state order of eq. 32); e.g. 3 on x, y, h for a tighter position, a looser attitude", .size = kAircraftStateDim});
  v("inflation_factor", options.inflation_factor, {.min = 1.0 + 1e-9, .description = "delta check: R_hat multiplied by this until the sets intersect"});
  v("max_inflations", options.max_inflations, {.min = 0.0, .max = 1000.0});
  v("inflate_process", options.inflate_process, {.description = "also inflate the predicted set when the sets are disjoint"});
}

}  // namespace ocp::esmf
