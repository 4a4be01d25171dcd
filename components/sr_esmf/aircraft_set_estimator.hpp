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
#include "sim/wind/wind_model.hpp"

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

/// The wind the filter is not told, as a descriptor bounds it: the told wind's error, the gusts'
/// magnitude and rate, and bounded Dryden turbulence of a severity (the simulator's bounded mode,
/// sim/wind's bounded_turbulence_envelope over the flight envelope). cover() adds them up.
struct WindCoverParams {
  enum class Turbulence { kNone, kLight, kModerate, kSevere };
  double steady_error_mps = 0.0;
  double gust_mps = 0.0;
  double gust_rate_mps2 = 0.0;
  Turbulence turbulence = Turbulence::kNone;
  std::optional<double> turbulence_w20_mps;   ///< overrides `turbulence`
  double min_altitude_m = 30.0;
  double max_altitude_m = 300.0;
  double min_airspeed_mps = 15.0;
  double max_airspeed_mps = 40.0;
  double max_turn_rate_radps = 0.6;
  double turbulence_period_s = 0.05;          ///< the bounded turbulence's grid period

  template <class V>
  void visit(V& v) {
    v("steady_error_mps", steady_error_mps, {.unit = "m/s", .min = 0.0, .description = "bound on |the told wind_ned_mps - the true steady wind|"});
    v("gust_mps", gust_mps, {.unit = "m/s", .min = 0.0, .description = "bound on the gusts' magnitude (the simulator's 1-cosine gusts: |amplitude_ned_mps|)"});
    v("gust_rate_mps2", gust_rate_mps2, {.unit = "m/s^2", .min = 0.0, .description = "bound on their rate of change (1-cosine: pi |amplitude| / duration)"});
    v("turbulence", turbulence, {.description = "bounded Dryden turbulence of this severity (the simulator's turbulence_bounded)", .choices = {"none", "light", "moderate", "severe"}});
    v("turbulence_w20_mps", turbulence_w20_mps, {.unit = "m/s", .min = 0.0, .description = "overrides turbulence"});
    v("min_altitude_m", min_altitude_m, {.unit = "m", .min = 1.0});
    v("max_altitude_m", max_altitude_m, {.unit = "m", .min = 1.0});
    v("min_airspeed_mps", min_airspeed_mps, {.unit = "m/s", .min = 1.0, .description = "the flight envelope the bounds hold over"});
    v("max_airspeed_mps", max_airspeed_mps, {.unit = "m/s", .min = 1.0});
    v("max_turn_rate_radps", max_turn_rate_radps, {.unit = "rad/s", .min = 0.0});
    v("turbulence_period_s", turbulence_period_s, {.unit = "s", .min = 1e-3, .max = 1.0, .description = "the bounded turbulence's grid period (the simulator's turbulence_bounded_period_s)"});
  }
  template <class E>
  void check(E& error) const {
    if (max_altitude_m < min_altitude_m) error("max_altitude_m", ">= min_altitude_m", std::to_string(max_altitude_m));
    if (max_airspeed_mps < min_airspeed_mps) error("max_airspeed_mps", ">= min_airspeed_mps", std::to_string(max_airspeed_mps));
  }
  /// The bounds the filter covers: deviation = steady error + gusts + the turbulence's
  /// magnitude; change = the gusts' rate over the step + the turbulence's change per period.
  AircraftWindCover cover() const;
};

/// The estimator as a descriptor configures it (the parameters of ocp.sr_esmf.SrEsmf).
struct AircraftSetEstimatorConfig {
  aircraft::AircraftParams known;                 ///< the filter's model, not the simulator's truth
  int rk4_substeps = 5;
  Eigen::Vector3d wind_ned_mps = Eigen::Vector3d::Zero();
  AircraftDisturbanceBound disturbance;
  WindCoverParams wind_cover;
  /// The sensors' sigmas: each bound is (N + 2) diag(sigma^2), as the simulator's bounded mode.
  sim::SensorSuiteParams sensors = bounded_sensor_suite_params();
  /// Used sensors: gyro, accel, air data, baro, GPS, attitude.
  std::array<bool, 6> use{true, true, true, true, true, true};
  double suspect_for_s = 10.0;
  double initial_margin = 1.0;
  /// After a fired delta check (the assumptions were violated: the set may not hold the state),
  /// the disjoint block is left out (max_inflations 0) and the set is re-established from the
  /// next report that measures every state, as the first set is; until then every set is
  /// flagged kSetSuspect (and for suspect_for_s after the check).
  bool reestablish = true;
  /// A set whose delta (B15) reaches this after an update is taken as broken too: the predicted
  /// and measured sets nearly missed each other, and the set shrinks onto their sliver. Healthy
  /// sets stay below about 0.3 in every tested condition (docs/results.md).
  double suspect_delta = 0.5;
  /// Carry the horizontal position bound from report to report (position_box()): between GPS
  /// fixes the ellipsoid's position directions grow by 1/(1 - rho) per update (B11); the tube
  /// grows only by the displacement's uncertainty.
  bool position_tube = true;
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

/// A horizontal position box (north, east) [m] that holds the true position: the set's own
/// projection intersected with a tube carried from report to report (position_tube).
struct PositionBox {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  Eigen::Vector2d half_width = Eigen::Vector2d::Zero();
  bool contains(const Eigen::Vector2d& p) const {
    return ((p - center).cwiseAbs().array() <= half_width.array()).all();
  }
  /// The box's support along a unit direction d: max over the box of d . (p - center).
  double support(const Eigen::Vector2d& d) const { return d.cwiseAbs().dot(half_width); }
};

/// What one sensor report did.
struct SetStep {
  bool published = false;       ///< a set for the report's stamp (started, updated or failed)
  std::int64_t state_time_ns = 0;
  bool invalid = false;         ///< a failed step: the set no longer holds the truth; restart
  bool inexact_input = false;   ///< the applied input held over the step (one was missing)
  bool block_skipped = false;   ///< a measurement block left out (non-finite, skipped update)
  bool disjoint = false;        ///< a breakdown: the delta check fired (B15) or a near miss
  bool suspect = false;         ///< within suspect_for_s of a breakdown, or not re-established yet
  bool reestablished = false;   ///< re-established from this report's direct readings
  std::vector<std::string> anomalies;  ///< for the health topic, in order
};

/// Cumulative counts, for the health topic.
struct SetEstimatorCounts {
  std::int64_t steps = 0, updates = 0, disjoint_updates = 0, inflation_steps = 0,
               skipped_blocks = 0, failed_steps = 0, restarts = 0, steps_without_input = 0,
               inexact_inputs = 0, misaligned_gps_fixes = 0, nonfinite_readings = 0,
               skipped_updates = 0, reestablished = 0, near_misses = 0,
               position_box_resets = 0;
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
  /// The horizontal position bound for the current set (nullopt: none, or position_tube off).
  /// The set's box intersected with the tube: the last bound moved by the displacement the
  /// model bounds over the step (the linear part over the prior set without its own position
  /// directions, the remainder box of B3, the disturbance bound of eq. 9), and with the GPS
  /// fix's own box when the report has one.
  const std::optional<PositionBox>& position_box() const { return position_box_; }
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
  /// The box of the current set intersected with `box` (when given) and the report's GPS fix.
  /// `used`: the kSensor* bits of the sensors the step's update used.
  void bound_position(const std::optional<PositionBox>& carried, const sim::SensorSample& s,
                      std::uint32_t used);

  std::optional<PositionBox> position_box_;
  bool position_tube_ = true;
  Filter filter_;
  sim::SensorErrorBounds bounds_;
  std::uint32_t use_mask_;
  double initial_margin_;
  std::int64_t suspect_for_ns_;
  std::deque<std::pair<std::int64_t, aircraft::InputVector<double>>> applied_;
  std::optional<aircraft::InputVector<double>> last_input_;
  std::int64_t last_stamp_ = 0;
  std::int64_t last_disjoint_ = -1;          // state time of the last breakdown (a fired delta check, a near miss)
  double suspect_delta_ = 0.5;
  std::int64_t last_disjoint_report_ = -1;   // when an anomaly last said so
  std::int64_t disjoint_since_report_ = 0;
  bool restart_pending_ = false;
  bool reestablish_ = false;       // configured
  bool reestablish_pending_ = false;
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
  v("wind_cover", wind_cover);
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
  v("reestablish", reestablish, {.description = "after a fired delta check, the set again from the next report that measures every state"});
  v("suspect_delta", suspect_delta, {.min = 0.0, .max = 1.0, .description = "a set's delta (B15) at or above this is a breakdown as a fired delta check is (1: only disjoint sets)"});
  v("position_tube", position_tube, {.description = "publish a horizontal position box: the set's box intersected with one carried from report to report by the displacement's bound and each GPS fix's box"});
  v("parameter_choice", options.parameter_choice, {.description = "beta_k, rho_k+1: eq. 15 (trace) or eq. 16 (volume)", .choices = {"trace", "volume"}});
  v("trace_state_weights", trace_state_weights, {.min = 1e-6, .description = "trace mode: per-state factors on eq. 15's trace (state order of eq. 32); e.g. 3 on x, y, h for a tighter position, a looser attitude", .size = kAircraftStateDim});
  v("inflation_factor", options.inflation_factor, {.min = 1.0 + 1e-9, .description = "delta check: R_hat multiplied by this until the sets intersect"});
  v("max_inflations", options.max_inflations, {.min = 0.0, .max = 1000.0});
  v("inflate_process", options.inflate_process, {.description = "also inflate the predicted set when the sets are disjoint"});
  v("sequential_blocks", options.sequential_blocks, {.description = "one intersection per sensor block (true) or one with the product bound of all (false)"});
}

}  // namespace ocp::esmf
