// ocp.spf.SrSpf: the paper's square-root sigma point filter (Appendix A) as a component, with
// three models chosen in the descriptor:
//   aircraft_aero    the primary approach: 12 states + the 22 Table 2 derivatives (34 states)
//   aircraft_coeffs  the two-step method's online part: 12 states + C_D .. C_n (18 states); the
//                    least-squares fit to the derivatives runs at the end of the run
//   target           constant-velocity target from pseudorange and bearing (4 states; 6 with the
//                    measurement origin's GPS error), measured from the navigation solution
// Core: sr_spf.hpp (filter), aero_model.hpp, two_step.hpp, target_tracker.hpp.
#include "sr_spf.hpp"
#include "actuator_input.hpp"
#include "aero_model.hpp"
#include "target_tracker.hpp"
#include "two_step.hpp"

#include "components/aircraft_sim/aircraft_sim_component.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/estimation_traits.hpp>
#include <ocp/msg/target_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <array>
#include <cmath>
#include <deque>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>

namespace ocp::spf {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;


/// Packs a lower-triangular matrix row by row (idl/estimation.idl).
void pack_lower(const Mat& S, std::vector<double>& out) {
  out.clear();
  for (Eigen::Index i = 0; i < S.rows(); ++i)
    for (Eigen::Index j = 0; j <= i; ++j) out.push_back(S(i, j));
}

/// The 12 aircraft states from the first sensor report: what a filter started cold can claim.
aircraft::StateVector<double> initial_aircraft_state(const sim::SensorSample& s,
                                                     double heading_rad) {
  using namespace ocp::aircraft;
  StateVector<double> x = StateVector<double>::Zero();
  x(kV) = std::isfinite(s.airspeed_mps) ? s.airspeed_mps : 25.0;
  x(kAlpha) = std::isfinite(s.alpha_rad) ? s.alpha_rad : 0.0;
  x(kBeta) = std::isfinite(s.beta_rad) ? s.beta_rad : 0.0;
  x(kTheta) = x(kAlpha);  // level flight: theta = alpha
  x(kP) = std::isfinite(s.gyro_radps(0)) ? s.gyro_radps(0) : 0.0;
  x(kQ) = std::isfinite(s.gyro_radps(1)) ? s.gyro_radps(1) : 0.0;
  x(kR) = std::isfinite(s.gyro_radps(2)) ? s.gyro_radps(2) : 0.0;
  x(kPsi) = heading_rad;
  if (s.gps_position_m.allFinite()) {
    x(kX) = s.gps_position_m(0);
    x(kY) = s.gps_position_m(1);
    x(kH) = s.gps_position_m(2);
  } else if (std::isfinite(s.baro_altitude_m)) {
    x(kH) = s.baro_altitude_m;
  }
  return x;
}

}  // namespace

class SrSpfComponent final : public Component {
 public:
  explicit SrSpfComponent(ComponentContext& ctx)
      : ctx_(ctx),
        sensors_(ctx.input<msg::SensorReport>("sensors", {.policy = InputPolicy::kQueue, .depth = 32, .required = false, .description = "sensor reports: each one is a filter step (aircraft models); the GPS fixes, the measurements' origin (target model, origin navigation)"})),
        surfaces_(ctx.input<msg::ControlSurfaces>("surfaces", {.policy = InputPolicy::kQueue, .depth = 64, .required = false, .description = "commanded surfaces (aircraft models): the filter's u, averaged over each step as the plant held them"})),
        target_in_(ctx.input<msg::TargetMeasurement>("target_measurement", {.policy = InputPolicy::kQueue, .depth = 32, .required = false, .description = "pseudorange and bearing (target model)"})),
        estimate_(ctx.output<msg::StateEstimate>("estimate", {.required = false, .description = "mean and square-root covariance, NIS"})),
        target_out_(ctx.output<msg::TargetEstimate>("target", {.required = false, .description = "target track (target model)"})),
        recoveries_(ctx.counter("recoveries")),
        no_origin_(ctx.counter("measurements_without_origin")),
        updates_(ctx.counter("updates")),
        steps_(ctx.counter("steps")) {
    const auto model = ctx.param<std::string>("model", {.description = "which estimation model", .choices = {"aircraft_aero", "aircraft_coeffs", "target"}});
    sigma_f_ = ctx.param<double>("sigma_f", {.default_value = std::sqrt(3.0), .min = 1e-3, .description = "sigma-point scaling of eq. (5)"});
    if (model == "target") {
      model_ = Model::kTarget;
      TargetTrackerParams tp;
      tp.accel_sigma_mps2 = ctx.param<double>("target.accel_sigma_mps2", {.unit = "m/s^2", .default_value = tp.accel_sigma_mps2, .min = 0.0});
      tp.initial_velocity_sigma_mps = ctx.param<double>("target.initial_velocity_sigma_mps", {.unit = "m/s", .default_value = tp.initial_velocity_sigma_mps, .min = 1e-3});
      tp.sigma_range_m = ctx.param<double>("target.sigma_range_m", {.unit = "m", .default_value = 1.0, .min = 1e-6});
      tp.sigma_bearing_rad = kDeg * ctx.param<double>("target.sigma_bearing_deg", {.unit = "deg", .default_value = 1.0, .min = 1e-6});
      tp.sigma_f = sigma_f_;
      const auto origin = ctx.param<std::string>("target.origin", {.default_value = "navigation",
          .description = "where the range and bearing are measured from: navigation, the payload's GPS fix on `sensors` "
                         "extrapolated to the measurement's time with the GPS velocity; measurement, the message's "
                         "uav_position_m (the simulator's truth: an exact origin)",
          .choices = {"navigation", "measurement"}});
      origin_navigation_ = origin == "navigation";
      origin_sigma_m_ = ctx.param<double>("target.origin_sigma_m", {.unit = "m", .default_value = 1.5, .min = 0.0,
          .description = "1-sigma horizontal error of a GPS fix, per axis (sim/sensors' default)"});
      origin_velocity_sigma_mps_ = ctx.param<double>("target.origin_velocity_sigma_mps", {.unit = "m/s", .default_value = 0.1, .min = 0.0,
          .description = "1-sigma error of the GPS velocity used to extrapolate a fix, per axis"});
      origin_accel_sigma_mps2_ = ctx.param<double>("target.origin_accel_sigma_mps2", {.unit = "m/s^2", .default_value = 3.0, .min = 0.0,
          .description = "the UAV's acceleration the straight-line extrapolation misses, 1-sigma per axis (a 30 deg bank turn: 5.7)"});
      tp.origin_states = ctx.param<bool>("target.origin_states", {.default_value = true,
          .description = "estimate each fix's error (2 more states, target_tracker.hpp); false: treat it as white noise"});
      target_id_ = static_cast<std::uint32_t>(ctx.param<std::int64_t>("target.id", {.default_value = 1, .min = 0.0, .max = 4.0e9}));
      try {
        tracker_.emplace(tp);
      } catch (const std::invalid_argument& e) {
        ctx.config_error("target", "parameters the tracker accepts", e.what());
      }
      ctx.periodic("step", this, &SrSpfComponent::step_target, {.default_rate_hz = 10.0, .description = "predict, update with the measurements received"});
      return;
    }
    model_ = model == "aircraft_coeffs" ? Model::kCoeffs : Model::kAero;
    // What the filter knows of the aircraft: every parameter, from the descriptor (defaults:
    // the project's values). The 22 derivatives (aero model) are estimated instead, from priors.
    std::map<std::string, double> known;
    for (const auto& info : aircraft::aircraft_param_info())
      known[info.key] = ctx.param<double>("known." + info.key, {.unit = info.unit, .default_value = info.default_value, .description = "the filter's model (not the simulator's truth)"});
    const Derivatives table2 = table2_defaults();
    for (int i = 0; i < kNumDerivatives; ++i)
      prior_(i) = ctx.param<double>("prior." + table2_keys()[static_cast<std::size_t>(i)], {.unit = "1/rad", .default_value = table2(i), .description = "initial guess"});
    const double prior_fraction = ctx.param<double>("prior_sigma_fraction", {.default_value = 0.3, .min = 0.0, .description = "1-sigma of each initial guess, as a fraction of |guess|"});
    const double prior_floor = ctx.param<double>("prior_sigma_floor", {.unit = "1/rad", .default_value = 0.01, .min = 1e-9});
    AeroProcessNoise pn;
    pn.derivative_fraction_per_sqrt_s = ctx.param<double>("process.derivative_fraction_per_sqrt_s", {.unit = "1/sqrt(s)", .default_value = pn.derivative_fraction_per_sqrt_s, .min = 0.0, .description = "random-walk intensity of the derivatives, fraction of |prior|"});
    pn.derivative_floor = ctx.param<double>("process.derivative_floor", {.unit = "1/rad", .default_value = pn.derivative_floor, .min = 0.0});
    pn.airspeed_mps2 = ctx.param<double>("process.airspeed_mps2", {.unit = "m/s^2", .default_value = pn.airspeed_mps2, .min = 0.0});
    pn.flow_angle_radps = ctx.param<double>("process.flow_angle_radps", {.unit = "rad/s", .default_value = pn.flow_angle_radps, .min = 0.0});
    pn.body_rate_radps2 = ctx.param<double>("process.body_rate_radps2", {.unit = "rad/s^2", .default_value = pn.body_rate_radps2, .min = 0.0});
    pn.attitude_radps = ctx.param<double>("process.attitude_radps", {.unit = "rad/s", .default_value = pn.attitude_radps, .min = 0.0});
    pn.position_mps = ctx.param<double>("process.position_mps", {.unit = "m/s", .default_value = pn.position_mps, .min = 0.0});
    coeff_sigma_per_sqrt_s_ = ctx.param<double>("process.coefficient_per_sqrt_s", {.unit = "1/sqrt(s)", .default_value = 0.02, .min = 0.0, .description = "aircraft_coeffs: random walk of C_D .. C_n"});
    fault_at_s_ = ctx.param<double>("input_fault.at_s", {.unit = "s", .default_value = -1.0, .description = "from this time on the aileron signal given to the filter is scaled (the paper's failure report); < 0: never"});
    fault_aileron_scale_ = ctx.param<double>("input_fault.aileron_scale", {.default_value = 1.0, .description = "0.5: the paper's experiment 2"});
    const auto lags = ctx.param<std::vector<double>>("actuator_lag_s", {.unit = "s", .default_value = std::vector<double>{0.25, 0.02, 0.02, 0.02, 0.0}, .min = 0.0, .max = 10.0,
        .description = "the filter's actuator model: first-order lag per input (thrust, elevator, aileron, rudder, flap); the simulator's defaults", .size = 5});
    for (std::size_t c = 0; c < 5; ++c) lag_s_[c] = lags[c];
    const auto rates = ctx.param<std::vector<double>>("actuator_rate_max", {.unit = "N/s, rad/s", .default_value = std::vector<double>{40.0, 3.5, 3.5, 3.5, 0.5}, .min = 0.0,
        .description = "the filter's actuator model: rate limit per input (thrust, elevator, aileron, rudder, flap), 0: none; the simulator's defaults", .size = 5});
    for (std::size_t c = 0; c < 5; ++c) rate_max_[c] = rates[c] > 0.0 ? rates[c] : std::numeric_limits<double>::infinity();
    // The simulator's step at t_j uses the newest command stamped before t_j (one 0.01 s tick
    // later) and holds the actuator output of the step's end over the step (half a step
    // earlier on average): 0.005 s net at 100 Hz. Damping derivatives are sensitive to it
    // (docs/results.md: C_m_q came out -1.3 with 0 and -7.3 with 0.01 against -4.58).
    delay_ns_ = static_cast<TimeNs>(std::llround(1e9 * ctx.param<double>("input_delay_s", {.unit = "s", .default_value = 0.005, .min = 0.0, .max = 1.0,
        .description = "from a command's stamp to its effect on the plant, before the actuator lag"})));
    const double rate = ctx.task_rate_hz("step", 20.0);
    cfg_.dt_s = 1.0 / rate;
    cfg_.rk4_substeps = static_cast<int>(ctx.param<std::int64_t>("rk4_substeps", {.default_value = 1, .min = 1.0, .max = 20.0}));
    try {
      cfg_.known = aircraft::aircraft_params_from_map(known);
      if (model_ == Model::kAero) {
        aero_.emplace(cfg_);
        filter_.emplace(kAeroNumStates, kAeroNumStates, kNumMeasurementRows, SrSpfOptions{.sigma_f = sigma_f_, .additive_process_noise = true});
        const auto q = aero_process_noise_sigma(pn, prior_, cfg_.dt_s);
        sqrt_Q_ = q.asDiagonal();
        derivative_sigma_ = derivative_sigma(prior_, prior_fraction, prior_floor);
      } else {
        coeffs_.emplace(cfg_);
        filter_.emplace(kCoeffNumStates, kCoeffNumStates, kNumMeasurementRows, SrSpfOptions{.sigma_f = sigma_f_, .additive_process_noise = true});
        Eigen::Matrix<double, kCoeffNumStates, 1> q;
        const auto qa = aero_process_noise_sigma(pn, prior_, cfg_.dt_s);
        q.head<kNumAircraftStates>() = qa.head<kNumAircraftStates>();
        q.tail<kNumCoefficients>().setConstant(coeff_sigma_per_sqrt_s_ * std::sqrt(cfg_.dt_s));
        sqrt_Q_ = q.asDiagonal();
      }
      const double wind_allowance = ctx.param<double>("gps_wind_allowance_mps", {.unit = "m/s", .default_value = 1.0, .min = 0.0, .description = "added to the GPS velocity noise: the model assumes still air"});
      sqrt_R_ = measurement_noise_sqrt(with_wind_allowance(default_measurement_noise_sigma(), wind_allowance));
    } catch (const std::invalid_argument& e) {
      ctx.config_error("", "parameters the estimation model accepts", e.what());
    }
    ctx.periodic("step", this, &SrSpfComponent::step_aircraft, {.default_rate_hz = 20.0, .description = "one SR-SPF step per sensor report received"});
  }

  void stop() override {
    if (model_ == Model::kTarget || !filter_ || !started_) return;
    std::string text = report();
    const std::string path = ctx_.output_path("derivatives.md");
    if (path.empty()) {
      ctx_.log().info("derivatives at the end of the run:\n{}", text);
    } else {
      std::ofstream(path) << text;
      ctx_.log().info("derivatives at the end of the run: {}", path);
    }
  }

 private:
  enum class Model { kAero, kCoeffs, kTarget };

  /// The input the plant applied over [t0, t1), averaged, per channel: the commands' zero-order
  /// hold, delayed by the plant's one tick, through the actuator's first-order lag with its rate
  /// limit (actuator_input.hpp, exact for piecewise-constant commands). With the input fault,
  /// the aileron signal the filter is given is scaled from fault_at_s on.
  aircraft::InputVector<double> held_input(TimeNs t0, TimeNs t1) {
    aircraft::InputVector<double> u;
    const TimeNs a = t0 - delay_ns_, b = t1 - delay_ns_;
    for (int c = 0; c < kNumInputs; ++c) {
      const double tau = lag_s_[static_cast<std::size_t>(c)];
      const double rate_max = rate_max_[static_cast<std::size_t>(c)];
      double y = lag_state_(c);
      double current = held_(c);
      double sum = 0.0;
      std::size_t i = 0;
      TimeNs from = a;
      while (from < b) {
        while (i < commands_.size() && commands_[i].first <= from) current = commands_[i++].second(c);
        TimeNs until = b;
        if (i < commands_.size() && commands_[i].first < until) until = commands_[i].first;
        const ActuatorPiece piece = advance_actuator(y, current, to_seconds(until - from), tau, rate_max);
        sum += piece.integral;
        y = piece.end;
        from = until;
      }
      u(c) = b > a ? sum / to_seconds(b - a) : y;
      lag_state_(c) = y;
    }
    // Consume the commands in force before b: the next interval starts there.
    while (!commands_.empty() && commands_.front().first <= b) {
      held_ = commands_.front().second;
      commands_.pop_front();
    }
    if (fault_at_s_ >= 0.0 && to_seconds(t0) >= fault_at_s_) u(aircraft::kAileron) *= fault_aileron_scale_;
    return u;
  }

  void step_aircraft(const Tick&) {
    if (!filter_) return;
    for (const auto& c : surfaces_.take()) {
      aircraft::InputVector<double> u;
      u << c.thrust_n(), c.elevator_rad(), c.aileron_rad(), c.rudder_rad(), c.flap_rad();
      if (!u.allFinite()) continue;
      if (!lag_initialized_) {  // the actuators start where the first command puts them (trim)
        held_ = lag_state_ = u;
        lag_initialized_ = true;
      }
      commands_.emplace_back(c.header().stamp_ns(), u);
    }
    for (const auto& r : sensors_.take()) {
      const sim::SensorSample s = sim::to_sample(r);
      const TimeNs stamp = r.header().stamp_ns();
      if (!started_) {
        start_from(s);
        last_stamp_ = stamp;
        continue;
      }
      const aircraft::InputVector<double> u = held_input(last_stamp_, stamp);
      last_stamp_ = stamp;
      const std::uint32_t mask = s.valid_mask;
      const Vec y = select_measurement(s, mask);
      const Vec uu = u;
      ProcessFn f;
      MeasurementFn h;
      if (aero_) {
        f = [&](const Vec& x, const Vec& w) { return aero_->f(x, uu, w); };
        h = [&](const Vec& x, const Vec& v) { return aero_->h(x, uu, v, mask); };
      } else {
        f = [&](const Vec& x, const Vec& w) { return coeffs_->f(x, uu, w); };
        h = [&](const Vec& x, const Vec& v) { return coeffs_->h(x, uu, v, mask); };
      }
      const bool measure = y.size() > 0 && y.allFinite();
      if (coeffs_) x_previous_ = filter_->x();  // the two-step sample's moment alignment
      const StepReport rep = filter_->step(f, sqrt_Q_, measure ? &h : nullptr, measure ? &y : nullptr, sqrt_R_);
      steps_.increment();
      if (rep.updated) updates_.increment();
      if (rep.recovered) {
        recoveries_.increment();
        ctx_.report_anomaly("SR-SPF step at t=" + std::to_string(s.time_s) + " s: " + rep.message);
      }
      last_nis_ = rep.nis;
      last_innovation_dim_ = rep.innovation_dim;
      status_ = rep.recovered ? 1u : 0u;
      // Forces paired with the state after the update, moments with the step's midpoint (AERO.md).
      if (coeffs_ && !rep.recovered) samples_.push_back(two_step_sample(filter_->x(), x_previous_, uu));
      write_history(s.time_s, uu);
    }
    if (started_) publish_estimate();
  }

  void start_from(const sim::SensorSample& s) {
    const Vec gv = s.gps_velocity_mps;
    const double heading = gv.allFinite() && std::hypot(gv(0), gv(1)) > 1.0 ? std::atan2(gv(1), gv(0)) : 0.0;
    const aircraft::StateVector<double> xa = initial_aircraft_state(s, heading);
    const AircraftStateSigma sa = default_initial_state_sigma();
    if (aero_) {
      Vec x0(kAeroNumStates);
      x0.head<kNumAircraftStates>() = xa;
      x0.tail<kNumDerivatives>() = prior_;
      filter_->reset(x0, aero_initial_sqrt_covariance(sa, derivative_sigma_));
    } else {
      Vec x0(kCoeffNumStates);
      x0.head<kNumAircraftStates>() = xa;
      const auto c = coefficients_at(cfg_.known, xa, aircraft::InputVector<double>::Zero());
      for (int i = 0; i < kNumCoefficients; ++i) x0(kNumAircraftStates + i) = c[static_cast<std::size_t>(i)];
      Mat S0 = Mat::Zero(kCoeffNumStates, kCoeffNumStates);
      S0.topLeftCorner<kNumAircraftStates, kNumAircraftStates>() = sa.asDiagonal();
      for (int i = 0; i < kNumCoefficients; ++i) S0(kNumAircraftStates + i, kNumAircraftStates + i) = 0.05;
      filter_->reset(x0, S0);
    }
    started_ = true;
  }

  /// One CSV line per step (with --out): time, each estimated parameter and its 1-sigma, the NIS,
  /// the input u the step used (after input_fault) and the estimated body rates.
  void write_history(double t_s, const Vec& u) {
    if (!history_checked_) {
      history_checked_ = true;
      const std::string path = ctx_.output_path("history.csv");
      if (!path.empty()) {
        history_.open(path);
        history_ << "t_s";
        if (aero_) for (const auto& k : table2_keys()) history_ << "," << k << "," << k << "_sigma";
        else for (const auto& k : coefficient_names()) history_ << "," << k << "," << k << "_sigma";
        history_ << ",nis,u_thrust_n,u_elevator_rad,u_aileron_rad,u_rudder_rad,u_flap_rad,p_radps,q_radps,r_radps\n";
      }
    }
    if (!history_.is_open()) return;
    const Vec& x = filter_->x();
    const Mat& S = filter_->S();
    history_ << t_s;
    for (Eigen::Index k = kNumAircraftStates; k < x.size(); ++k)
      history_ << "," << x(k) << "," << S.row(k).norm();
    history_ << "," << last_nis_;
    for (Eigen::Index c = 0; c < u.size(); ++c) history_ << "," << u(c);
    history_ << "," << x(aircraft::kP) << "," << x(aircraft::kQ) << "," << x(aircraft::kR);
    history_ << "\n";
  }

  void publish_estimate() {
    msg::StateEstimate e;
    e.model(aero_ ? msg::kModelAircraftAero : msg::kModelAircraftCoeffs);
    const Vec& x = filter_->x();
    e.dim(static_cast<std::uint16_t>(x.size()));
    e.mean().assign(x.data(), x.data() + x.size());
    pack_lower(filter_->S(), e.sqrt_covariance());
    e.nis(std::isfinite(last_nis_) ? last_nis_ : -1.0);
    e.innovation_dim(static_cast<std::uint16_t>(last_innovation_dim_));
    e.status(status_);
    estimate_.publish(e);
  }

  std::string report() {
    char line[200];
    std::string out;
    if (aero_) {
      out += "| derivative | SR-SPF | 2 sigma |\n|---|---|---|\n";
      const Mat P = filter_->covariance();
      for (int i = 0; i < kNumDerivatives; ++i) {
        const int k = derivative_state(i);
        std::snprintf(line, sizeof line, "| %s | %.4f | %.4f |\n", table2_keys()[static_cast<std::size_t>(i)].c_str(),
                      filter_->x()(k), 2.0 * std::sqrt(P(k, k)));
        out += line;
      }
    } else {
      const TwoStepFit fit = fit_derivatives(samples_, cfg_.known);
      out += "| derivative | two-step | 2 SE |\n|---|---|---|\n";
      for (const auto& key : table2_keys()) {
        const auto v = fit.value.find(key);
        const auto se = fit.std_error.find(key);
        std::snprintf(line, sizeof line, "| %s | %.4f | %.4f |\n", key.c_str(),
                      v != fit.value.end() ? v->second : std::nan(""),
                      se != fit.std_error.end() ? 2.0 * se->second : std::nan(""));
        out += line;
      }
      out += "\n" + fit.message + " (" + std::to_string(fit.samples) + " samples)\n";
    }
    return out;
  }

  /// Each measurement at its own time (its stamp: when the range and bearing were taken), in
  /// order; the published estimate is the track predicted to now (the header's stamp), so a
  /// reader extrapolates from the stamp. (Updating at the tracker's tick instead put the track
  /// one measurement period behind: 1.5 m at 15 m/s and 10 Hz.)
  void step_target(const Tick& tick) {
    if (!tracker_) return;
    if (origin_navigation_) take_fixes();
    for (const auto& z : target_in_.take()) {
      if (!std::isfinite(z.range_m()) || !std::isfinite(z.bearing_rad())) continue;
      const TimeNs at = z.header().stamp_ns();
      if (tracker_->initialized() && at < track_time_ns_) continue;  // older than the track: out of order
      TargetMeasurement m{z.range_m(), z.bearing_rad(), Eigen::Vector2d(z.uav_position_m()[0], z.uav_position_m()[1])};
      if (origin_navigation_ && !navigation_origin(at, m)) {
        no_origin_.increment();
        ctx_.report_anomaly("target measurement at t=" + std::to_string(to_seconds(at)) +
                            " s: no GPS fix at or before it on `sensors` (origin navigation): skipped");
        continue;
      }
      const double dt = tracker_->initialized() ? to_seconds(at - track_time_ns_) : 0.0;
      const StepReport rep = tracker_->step(dt, m);
      steps_.increment();
      if (rep.updated) updates_.increment();
      if (rep.recovered) {
        recoveries_.increment();
        ctx_.report_anomaly("target step at t=" + std::to_string(to_seconds(at)) + " s: " + rep.message);
      }
      track_time_ns_ = at;
    }
    if (!tracker_->initialized()) return;
    // The track at now: a predicted copy (the filter itself stays at the last measurement).
    TargetTracker now = *tracker_;
    if (tick.time_ns > track_time_ns_) now.step(to_seconds(tick.time_ns - track_time_ns_), std::nullopt);
    msg::TargetEstimate t;
    t.target_id(target_id_);
    const Eigen::Vector4d x = now.state();
    t.position_m({x(0), x(1)});
    t.velocity_mps({x(2), x(3)});
    std::vector<double> packed;
    pack_lower(now.sqrt_covariance(), packed);
    std::array<double, 10> a{};
    std::copy(packed.begin(), packed.end(), a.begin());
    t.sqrt_covariance(a);
    target_out_.publish(t);
  }

  /// The GPS fixes of the sensor reports received (each once, by its time of validity).
  void take_fixes() {
    for (const auto& r : sensors_.take()) {
      if ((r.valid_mask() & msg::kSensorGps) == 0 || r.gps_stamp_ns() < 0) continue;
      if (!fixes_.empty() && r.gps_stamp_ns() <= fixes_.back().stamp_ns) continue;  // the same fix again
      const GpsFix f{r.gps_stamp_ns(), Eigen::Vector2d(r.gps_position_m()[0], r.gps_position_m()[1]),
                     Eigen::Vector2d(r.gps_velocity_mps()[0], r.gps_velocity_mps()[1])};
      if (!f.position_ne_m.allFinite() || !f.velocity_ne_mps.allFinite()) continue;
      fixes_.push_back(f);
      if (fixes_.size() > kFixHistory) fixes_.pop_front();
    }
  }

  /// The measurement's origin from the payload's navigation: the newest fix valid at or before
  /// `at`, extrapolated to `at` with its velocity (target_tracker.hpp: the fix's error is one
  /// draw per fix, the extrapolation's is white). False without such a fix.
  bool navigation_origin(TimeNs at, TargetMeasurement& m) const {
    const GpsFix* fix = nullptr;
    for (auto it = fixes_.rbegin(); it != fixes_.rend(); ++it)
      if (it->stamp_ns <= at) {
        fix = &*it;
        break;
      }
    if (fix == nullptr) return false;
    const double tau = to_seconds(at - fix->stamp_ns);
    m.uav_position_ne_m = fix->position_ne_m + tau * fix->velocity_ne_mps;
    m.origin_fix_covariance_m2 = origin_sigma_m_ * origin_sigma_m_ * Eigen::Matrix2d::Identity();
    const double sv = origin_velocity_sigma_mps_ * tau, sa = 0.5 * origin_accel_sigma_mps2_ * tau * tau;
    m.origin_white_covariance_m2 = (sv * sv + sa * sa) * Eigen::Matrix2d::Identity();
    m.origin_fix_id = fix->stamp_ns;
    return true;
  }

  struct GpsFix {
    TimeNs stamp_ns = 0;  // time of validity
    Eigen::Vector2d position_ne_m, velocity_ne_mps;
  };
  static constexpr std::size_t kFixHistory = 16;  // 4 s at 4 Hz: the measurements lag by < 0.2 s

  ComponentContext ctx_;  // a copy: the constructor's argument does not outlive construction
  Input<msg::SensorReport> sensors_;
  Input<msg::ControlSurfaces> surfaces_;
  Input<msg::TargetMeasurement> target_in_;
  Output<msg::StateEstimate> estimate_;
  Output<msg::TargetEstimate> target_out_;
  Counter recoveries_, no_origin_, updates_, steps_;
  std::deque<GpsFix> fixes_;
  bool origin_navigation_ = true;
  double origin_sigma_m_ = 1.5, origin_velocity_sigma_mps_ = 0.1, origin_accel_sigma_mps2_ = 3.0;
  Model model_ = Model::kAero;
  double sigma_f_ = std::sqrt(3.0);
  AeroModelConfig cfg_;
  std::optional<AeroModel> aero_;
  std::optional<CoeffModel> coeffs_;
  std::optional<SrSpf> filter_;
  std::optional<TargetTracker> tracker_;
  TimeNs track_time_ns_ = 0;  // the time of the tracker's state: its last measurement's
  Derivatives prior_ = Derivatives::Zero();
  Derivatives derivative_sigma_ = Derivatives::Zero();
  Mat sqrt_Q_, sqrt_R_;
  double coeff_sigma_per_sqrt_s_ = 0.02;
  double fault_at_s_ = -1.0, fault_aileron_scale_ = 1.0;
  bool started_ = false;
  double last_nis_ = std::nan("");
  int last_innovation_dim_ = 0;
  std::uint32_t status_ = 0;
  std::vector<TwoStepSample> samples_;
  std::ofstream history_;
  bool history_checked_ = false;
  std::deque<std::pair<TimeNs, aircraft::InputVector<double>>> commands_;  // (acts from, u)
  aircraft::InputVector<double> held_ = aircraft::InputVector<double>::Zero();       // command in force
  aircraft::InputVector<double> lag_state_ = aircraft::InputVector<double>::Zero();  // actuator outputs
  bool lag_initialized_ = false;
  std::array<double, kNumInputs> lag_s_{};
  std::array<double, kNumInputs> rate_max_{};
  Vec x_previous_;
  TimeNs delay_ns_ = 0;
  TimeNs last_stamp_ = 0;
  std::uint32_t target_id_ = 1;
};

}  // namespace ocp::spf

OCP_REGISTER_COMPONENT("ocp.spf.SrSpf", ocp::spf::SrSpfComponent,
                       "square-root sigma point filter (Appendix A): aircraft states + Table 2 "
                       "derivatives, the two-step coefficients, or a pursuit target");
