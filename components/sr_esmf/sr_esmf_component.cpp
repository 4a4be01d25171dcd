// ocp.est.SrEsmf: the DDS adapter of the square-root extended set-membership filter
// (sr_esmf.hpp; the paper's section "Square Root Extended Set-Membership Filter", eqs. 7-16,
// Appendix B). Thin: it turns sensor reports and the surfaces the plant applied into filter
// steps, and the filter's set into an EllipsoidalSet. README.md has ports, parameters and
// health.
//
// One filter step per sensor report, in stamp order: predict (B1-B6) from the last report's
// stamp to this one with the plant's applied input, one per plant step, then update (B7-B15)
// with the report's sensors. The filter starts from the first report in which every state is measured
// directly (gyro, air data, attitude, GPS, baro), with the set those sensors' own bounds give,
// so the first set holds the truth by construction; after a failure it starts again the same way.
#include "aircraft_esmf_model.hpp"
#include "sr_esmf.hpp"

#include "components/aircraft_sim/aircraft_sim_component.hpp"
#include "sim/aircraft/aircraft_params.hpp"
#include "sim/sensors/sensor_suite.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/estimation_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ocp::esmf {
namespace {

using Filter = SrEsmf<AircraftEsmfModel>;


/// Half-widths of an ellipsoid's projections on its axes: sqrt(E_ii).
Eigen::Vector3d axis_bounds(const Eigen::Matrix3d& e) { return e.diagonal().cwiseSqrt(); }

constexpr std::uint32_t kDirectSensors =
    sim::kSensorGyro | sim::kSensorAirData | sim::kSensorBaro | sim::kSensorGps |
    sim::kSensorAttitude;

}  // namespace

class SrEsmfComponent final : public Component {
 public:
  explicit SrEsmfComponent(ComponentContext& ctx)
      : ctx_(ctx),
        sensors_(ctx.input<msg::SensorReport>("sensors", {.policy = InputPolicy::kQueue, .depth = 64, .description = "sensor reports (bounded-noise sensors): each one is a filter step"})),
        surfaces_(ctx.input<msg::ControlSurfaces>("surfaces", {.policy = InputPolicy::kQueue, .depth = 512, .description = "the input the plant applied (the simulator's achieved surfaces): f integrates one per RK4 substep, h takes the one at the report's time"})),
        set_(ctx.output<msg::EllipsoidalSet>("set", {.description = "the state set E(center, L L^T) (eq. 9), delta (B15)"})),
        steps_(ctx.counter("steps")),
        updates_(ctx.counter("updates")),
        disjoint_(ctx.counter("disjoint_updates")),
        inflations_(ctx.counter("inflation_steps")),
        skipped_(ctx.counter("skipped_blocks")),
        failures_(ctx.counter("failed_steps")),
        restarts_(ctx.counter("restarts")),
        no_input_(ctx.counter("steps_without_input")),
        inexact_inputs_(ctx.counter("inexact_inputs")),
        misaligned_(ctx.counter("misaligned_gps_fixes")),
        nonfinite_(ctx.counter("nonfinite_readings")),
        skipped_updates_(ctx.counter("skipped_updates")) {
    AircraftEsmfConfig config;
    std::map<std::string, double> known;
    for (const auto& info : aircraft::aircraft_param_info())
      known[info.key] = ctx.param<double>("known." + info.key, {.unit = info.unit, .default_value = info.default_value, .description = "the filter's model (not the simulator's truth)"});
    config.rk4_substeps = static_cast<int>(ctx.param<std::int64_t>("rk4_substeps", {.default_value = 5, .min = 1.0, .max = 1000.0, .description = "RK4 steps per filter step (f of eq. 7): one per plant step, to integrate the applied surfaces exactly"}));
    config.wind_ned_mps = sim::to_vec<3>(ctx.param<std::vector<double>>("wind_ned_mps", {.unit = "m/s", .default_value = std::vector<double>{0.0, 0.0, 0.0}, .description = "the steady wind f and h assume (north, east, down)", .size = 3}));
    AircraftDisturbanceBound& d = config.disturbance;
    d.airspeed_mps2 = ctx.param<double>("disturbance.airspeed_mps2", {.unit = "m/s^2", .default_value = d.airspeed_mps2, .min = 0.0, .description = "bound of w_k (eq. 9) per unit time"});
    d.flow_angle_radps = ctx.param<double>("disturbance.flow_angle_radps", {.unit = "rad/s", .default_value = d.flow_angle_radps, .min = 0.0});
    d.body_rate_radps2 = ctx.param<double>("disturbance.body_rate_radps2", {.unit = "rad/s^2", .default_value = d.body_rate_radps2, .min = 0.0});
    d.attitude_radps = ctx.param<double>("disturbance.attitude_radps", {.unit = "rad/s", .default_value = d.attitude_radps, .min = 0.0});
    d.position_mps = ctx.param<double>("disturbance.position_mps", {.unit = "m/s", .default_value = d.position_mps, .min = 0.0});
    // The sensors' bounds: the simulator's bounded mode, (N + 2) diag(sigma^2), from the same
    // sigmas (defaults: the simulator's), and which sensors to use.
    sim::SensorSuiteParams sp = bounded_sensor_suite_params();
    const auto sigma3 = [&](const std::string& name, const std::string& unit, Eigen::Vector3d& s) {
      s = sim::to_vec<3>(ctx.param<std::vector<double>>("sensors." + name + ".sigma", {.unit = unit, .default_value = sim::from_vec<3>(s), .min = 0.0, .description = "the bound is (N+2) diag(sigma^2), as the simulator's bounded mode", .size = 3}));
    };
    sigma3("gyro", "rad/s", sp.gyro.noise.sigma);
    sigma3("accel", "m/s^2", sp.accel.noise.sigma);
    sigma3("air_data", "m/s, rad, rad", sp.air_data.noise.sigma);
    sp.baro.noise.sigma(0) = ctx.param<double>("sensors.baro.sigma", {.unit = "m", .default_value = sp.baro.noise.sigma(0), .min = 0.0});
    sigma3("gps.position", "m", sp.gps.position.sigma);
    sigma3("gps.velocity", "m/s", sp.gps.velocity.sigma);
    sigma3("attitude", "rad", sp.attitude.noise.sigma);
    try {
      config.sensor_bounds = sim::sensor_error_bounds(sp);
    } catch (const std::invalid_argument& e) {
      ctx.config_error("sensors", "sigmas > 0 for bounded sensors", e.what());
      configured_ = false;
    }
    const std::array<std::pair<const char*, std::uint32_t>, 6> uses{{
        {"gyro", sim::kSensorGyro}, {"accel", sim::kSensorAccel}, {"air_data", sim::kSensorAirData},
        {"baro", sim::kSensorBaro}, {"gps", sim::kSensorGps}, {"attitude", sim::kSensorAttitude}}};
    for (const auto& [name, bit] : uses)
      if (ctx.param<bool>(std::string("sensors.") + name + ".use", {.default_value = true, .description = "intersect with this sensor's measurements"})) use_mask_ |= bit;
    if ((use_mask_ & kDirectSensors) != kDirectSensors) {
      ctx.config_error("sensors", "gyro, air_data, baro, gps and attitude in use (the first set is built from them)",
                       "one of them with use: false");
      configured_ = false;
    }
    suspect_for_ns_ = static_cast<TimeNs>(1e9 * ctx.param<double>("suspect_for_s", {.unit = "s", .default_value = 10.0, .min = 0.0,
        .description = "sets are flagged kSetSuspect for this long after a delta check fired (the assumptions were violated)"}));
    initial_margin_ = ctx.param<double>("initial_margin", {.default_value = 1.0, .min = 1.0, .max = 100.0, .description = "the first set: the direct sensors' bounds times this"});

    SrEsmfOptions options;
    const auto choice = ctx.param<std::string>("parameter_choice", {.default_value = std::string("trace"), .description = "beta_k, rho_k+1: eq. 15 (trace) or eq. 16 (volume)", .choices = {"trace", "volume"}});
    options.parameter_choice = choice == "volume" ? ParameterChoice::kVolume : ParameterChoice::kTrace;
    const auto weights = ctx.param<std::vector<double>>("trace_state_weights", {.default_value = std::vector<double>(kAircraftStateDim, 1.0), .min = 1e-6, .description = "trace mode: per-state factors on eq. 15's trace (state order of eq. 32); e.g. 3 on x, y, h for a tighter position, a looser attitude", .size = kAircraftStateDim});
    if (std::any_of(weights.begin(), weights.end(), [](double w) { return w != 1.0; }))
      options.state_weights = Eigen::Map<const Eigen::VectorXd>(weights.data(), kAircraftStateDim);
    options.inflation_factor = ctx.param<double>("inflation_factor", {.default_value = options.inflation_factor, .min = 1.0 + 1e-9, .description = "delta check: R_hat multiplied by this until the sets intersect"});
    options.max_inflations = static_cast<int>(ctx.param<std::int64_t>("max_inflations", {.default_value = options.max_inflations, .min = 0.0, .max = 1000.0}));
    options.inflate_process = ctx.param<bool>("inflate_process", {.default_value = options.inflate_process, .description = "also inflate the predicted set when the sets are disjoint"});
    if (!configured_) return;
    try {
      config.params = aircraft::aircraft_params_from_map(known);
      filter_.emplace(AircraftEsmfModel(config), options);
    } catch (const std::invalid_argument& e) {
      ctx.config_error("known", "a configuration the SR-ESMF accepts", e.what());
      return;
    }
    bounds_ = config.sensor_bounds;
    ctx.periodic("step", this, &SrEsmfComponent::step, {.default_rate_hz = 20.0, .description = "a filter step per sensor report received"});
  }

 private:
  void step(const Tick&) {
    if (!filter_) return;
    for (const auto& c : surfaces_.take()) {
      aircraft::InputVector<double> u;
      u << c.thrust_n(), c.elevator_rad(), c.aileron_rad(), c.rudder_rad(), c.flap_rad();
      if (u.allFinite()) applied_.emplace_back(c.header().stamp_ns(), u);
    }
    for (const auto& r : sensors_.take()) filter_step(r.header().stamp_ns(), sim::to_sample(r));
    // Not started: only the newest applied input can matter.
    if (!filter_->initialized() || restart_pending_) {
      while (applied_.size() > 1) applied_.pop_front();
    }
  }

  /// The input over (t0, t1] (eq. 7's u_k): the surfaces the plant applied, one per plant step
  /// (its RK4 step to t uses what it publishes at t), as one RK4 substep each. When the one
  /// stamped t1 is missing (a gap, surfaces from elsewhere): their mean, or the last one, held
  /// over the step, counted in health and flagged kSetInexactInput. `u` is the one stamped t1:
  /// h of eq. 8 at the report's time. nullopt: none known yet.
  std::optional<AircraftInput> input_over(TimeNs t0, TimeNs t1) {
    std::vector<aircraft::InputVector<double>> in;
    bool at_end = false;
    while (!applied_.empty() && applied_.front().first <= t1) {
      if (applied_.front().first > t0) in.push_back(applied_.front().second);
      at_end = applied_.front().first == t1;
      last_input_ = applied_.front().second;
      applied_.pop_front();
    }
    if (!last_input_) return std::nullopt;
    AircraftInput u(*last_input_);
    if (!in.empty() && at_end) {
      u.substeps = std::move(in);  // one RK4 step per plant step
      return u;
    }
    inexact_inputs_.increment();  // u held over the step: substeps stay empty
    if (!in.empty()) {
      aircraft::InputVector<double> mean = aircraft::InputVector<double>::Zero();
      for (const auto& v : in) mean += v / static_cast<double>(in.size());
      u = AircraftInput(mean);
    }
    return u;
  }

  void filter_step(TimeNs stamp, const sim::SensorSample& s) {
    // Every reading is taken as the state at the report's stamp: the model leaves out a GPS fix
    // of another time (latency); counted here.
    if (!gps_fix_at_report_time(s)) misaligned_.increment();
    if (!filter_->initialized() || restart_pending_) {
      if (start_from(s)) {
        last_stamp_ = stamp;
        publish(stamp, 0);
      }
      return;
    }
    if (stamp <= last_stamp_) return;  // a report older than the set: nothing to do
    const std::optional<AircraftInput> u = input_over(last_stamp_, stamp);
    const double dt = to_seconds(stamp - last_stamp_);
    last_stamp_ = stamp;
    if (!u) {
      // Nothing applied is known yet: the set cannot be carried to this report's time.
      no_input_.increment();
      fail(stamp, "no applied input received yet");
      return;
    }
    std::uint32_t status = u->substeps.empty() ? msg::kSetInexactInput : 0u;
    const PredictStatus p = filter_->predict(*u, dt);
    if (!p.ok()) {
      fail(stamp, std::string("prediction failed: ") + to_string(p.code));
      return;
    }
    // A sensor whose reading is not finite is left out of this update (the predicted set still
    // holds the state: leaving out a measurement never breaks the guarantee).
    std::uint32_t finite = finite_sensors(s);
    // The heading row is unwrapped to the turn nearest the centre: right only while the set's
    // psi half-width plus the sensor's bound stays below pi.
    if (filter_->level_set().half_widths()(aircraft::kPsi) + std::sqrt(bounds_.attitude(2, 2)) >= sim::kPi) {
      finite &= ~sim::kSensorAttitude;
    }
    if ((s.valid_mask & use_mask_ & ~finite) != 0) {
      nonfinite_.increment();
      status |= msg::kSetBlockSkipped;
    }
    const AircraftMeasurement y =
        filter_->model().measurement(s, use_mask_ & finite, filter_->center()(aircraft::kPsi));
    const Status st = filter_->update(y, AircraftInput(u->u));
    steps_.increment();
    if (st.code == StatusCode::kOk) updates_.increment();
    if (st.sets_disjoint) {
      last_disjoint_ = stamp;
      disjoint_.increment();
      inflations_.increment(st.inflation_steps);
      status |= msg::kSetDisjoint;
      // An anomaly on the first, then at most one every 5 s with the count in between.
      ++disjoint_since_report_;
      if (last_disjoint_report_ < 0 || stamp - last_disjoint_report_ >= 5'000'000'000) {
        ctx_.report_anomaly("SR-ESMF at t = " + std::to_string(s.time_s) + " s: the measurement set and the predicted set do not intersect (max delta " + std::to_string(st.delta_max) + "), measurement bound inflated " + std::to_string(st.inflation_factor) + "x; " + std::to_string(disjoint_since_report_) + " such update(s) since the last report");
        last_disjoint_report_ = stamp;
        disjoint_since_report_ = 0;
      }
    }
    if (st.blocks_skipped > 0) {
      skipped_.increment(st.blocks_skipped);
      status |= msg::kSetBlockSkipped;
    }
    if (!st.ok() && st.code != StatusCode::kDisjointInflated && st.code != StatusCode::kDisjointSkipped) {
      // The update was skipped and the predicted set kept: still a valid set, one measurement
      // short.
      skipped_updates_.increment();
      status |= msg::kSetBlockSkipped;
      ctx_.report_anomaly("SR-ESMF at t = " + std::to_string(s.time_s) + " s: update skipped (" + to_string(st.code) + "), the predicted set kept");
    }
    if (last_disjoint_ >= 0 && stamp - last_disjoint_ < suspect_for_ns_) status |= msg::kSetSuspect;
    publish(stamp, status);
  }

  /// The kSensor* bits of the sensors whose every reported value is finite.
  static std::uint32_t finite_sensors(const sim::SensorSample& s) {
    std::uint32_t m = 0;
    if (s.gyro_radps.allFinite()) m |= sim::kSensorGyro;
    if (s.accel_mps2.allFinite()) m |= sim::kSensorAccel;
    if (std::isfinite(s.airspeed_mps) && std::isfinite(s.alpha_rad) && std::isfinite(s.beta_rad)) m |= sim::kSensorAirData;
    if (std::isfinite(s.baro_altitude_m)) m |= sim::kSensorBaro;
    if (s.gps_position_m.allFinite() && s.gps_velocity_mps.allFinite()) m |= sim::kSensorGps;
    if (s.attitude_rad.allFinite()) m |= sim::kSensorAttitude;
    return m;
  }

  /// A failed step leaves a set that no longer holds the truth at the report's time: say so and
  /// start again from the next report that measures every state.
  void fail(TimeNs stamp, const std::string& what) {
    failures_.increment();
    restart_pending_ = true;
    ctx_.report_anomaly("SR-ESMF at t = " + std::to_string(to_seconds(stamp)) + " s: " + what + "; restarting from the sensors");
    msg::EllipsoidalSet m = message(stamp, msg::kSetInvalid);
    set_.publish(m);
  }

  /// The first set: every state from its direct sensor, each within that sensor's bound, so the
  /// box of half-widths c holds the truth and the ellipsoid sqrt(n) c around it (B4) holds the box.
  bool start_from(const sim::SensorSample& s) {
    if ((s.valid_mask & kDirectSensors) != kDirectSensors || !gps_fix_at_report_time(s)) return false;
    using namespace ocp::aircraft;
    Eigen::Matrix<double, kAircraftStateDim, 1> x, c;
    const Eigen::Vector3d gyro = axis_bounds(bounds_.gyro), air = axis_bounds(bounds_.air_data),
                          att = axis_bounds(bounds_.attitude), gps = axis_bounds(bounds_.gps_position);
    x(kP) = s.gyro_radps(0), x(kQ) = s.gyro_radps(1), x(kR) = s.gyro_radps(2);
    c(kP) = gyro(0), c(kQ) = gyro(1), c(kR) = gyro(2);
    x(kV) = s.airspeed_mps, x(kAlpha) = s.alpha_rad, x(kBeta) = s.beta_rad;
    c(kV) = air(0), c(kAlpha) = air(1), c(kBeta) = air(2);
    x(kPhi) = s.attitude_rad(sim::kRoll), x(kTheta) = s.attitude_rad(sim::kPitch);
    x(kPsi) = s.attitude_rad(sim::kHeading);
    if (restart_pending_) {  // keep the heading's turn count of the set being replaced
      x(kPsi) += 2.0 * sim::kPi * std::round((filter_->center()(kPsi) - x(kPsi)) / (2.0 * sim::kPi));
    }
    c(kPhi) = att(sim::kRoll), c(kTheta) = att(sim::kPitch), c(kPsi) = att(sim::kHeading);
    x(kX) = s.gps_position_m(0), x(kY) = s.gps_position_m(1);
    c(kX) = gps(0), c(kY) = gps(1);
    x(kH) = s.baro_altitude_m;
    c(kH) = std::sqrt(bounds_.baro(0, 0));
    if (!x.allFinite()) return false;
    const double n = static_cast<double>(kAircraftStateDim);
    const Eigen::Matrix<double, kAircraftStateDim, 1> semi = initial_margin_ * std::sqrt(n) * c;
    filter_->initialize(x, semi.asDiagonal().toDenseMatrix());
    if (restart_pending_) restarts_.increment();
    restart_pending_ = false;
    return true;
  }

  msg::EllipsoidalSet message(TimeNs state_time, std::uint32_t status) const {
    msg::EllipsoidalSet m;
    m.state_time_ns(state_time);
    m.model(msg::kModelAircraft);
    m.dim(static_cast<std::uint16_t>(kAircraftStateDim));
    const Ellipsoid<kAircraftStateDim> e = filter_->ellipsoid();
    std::vector<double> center(e.center.data(), e.center.data() + kAircraftStateDim);
    std::vector<double> packed;
    packed.reserve(kAircraftStateDim * (kAircraftStateDim + 1) / 2);
    for (int i = 0; i < kAircraftStateDim; ++i)
      for (int j = 0; j <= i; ++j) packed.push_back(e.shape_sqrt(i, j));
    m.center(center);
    m.sqrt_shape(packed);
    m.delta(filter_->delta());
    m.status(status);
    return m;
  }

  void publish(TimeNs state_time, std::uint32_t status) {
    msg::EllipsoidalSet m = message(state_time, status);
    set_.publish(m);
  }

  ComponentContext ctx_;  // a copy: the constructor's argument does not outlive construction
  Input<msg::SensorReport> sensors_;
  Input<msg::ControlSurfaces> surfaces_;
  Output<msg::EllipsoidalSet> set_;
  Counter steps_, updates_, disjoint_, inflations_, skipped_, failures_, restarts_, no_input_, inexact_inputs_, misaligned_, nonfinite_, skipped_updates_;
  std::optional<Filter> filter_;
  sim::SensorErrorBounds bounds_;
  std::uint32_t use_mask_ = 0;
  double initial_margin_ = 1.0;
  std::deque<std::pair<TimeNs, aircraft::InputVector<double>>> applied_;
  std::optional<aircraft::InputVector<double>> last_input_;
  TimeNs last_disjoint_report_ = -1;
  std::int64_t disjoint_since_report_ = 0;
  TimeNs last_stamp_ = 0;
  bool restart_pending_ = false;
  bool configured_ = true;
  TimeNs suspect_for_ns_ = 10'000'000'000;
  TimeNs last_disjoint_ = -1;  // state time of the last fired delta check (-1: none)
};

}  // namespace ocp::esmf

OCP_REGISTER_COMPONENT("ocp.est.SrEsmf", ocp::esmf::SrEsmfComponent,
                       "square-root extended set-membership filter (Appendix B): a guaranteed "
                       "ellipsoid for the 12 aircraft states from bounded-noise sensors");
