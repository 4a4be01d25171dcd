#include "aircraft_set_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace ocp::esmf {
namespace {

constexpr double kPi = std::numbers::pi;

/// Half-widths of an ellipsoid's projections on its axes: sqrt(E_ii).
Eigen::Vector3d axis_bounds(const Eigen::Matrix3d& e) { return e.diagonal().cwiseSqrt(); }

double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

}  // namespace

AircraftWindCover WindCoverParams::cover() const {
  double w20 = 0.0;
  if (turbulence == Turbulence::kLight) w20 = sim::w20_mps(sim::TurbulenceSeverity::kLight);
  if (turbulence == Turbulence::kModerate) w20 = sim::w20_mps(sim::TurbulenceSeverity::kModerate);
  if (turbulence == Turbulence::kSevere) w20 = sim::w20_mps(sim::TurbulenceSeverity::kSevere);
  w20 = turbulence_w20_mps.value_or(w20);
  const sim::TurbulenceEnvelope t = sim::bounded_turbulence_envelope(
      w20, min_altitude_m, max_altitude_m, min_airspeed_mps, max_airspeed_mps, turbulence_period_s,
      max_turn_rate_radps);
  AircraftWindCover c;
  c.deviation_mps = steady_error_mps + gust_mps + t.magnitude_mps;
  c.change_rate_mps2 = gust_rate_mps2;
  c.change_per_period_mps = t.period_change_mps;
  c.period_s = turbulence_period_s;
  c.min_airspeed_mps = min_airspeed_mps;
  c.max_airspeed_mps = max_airspeed_mps;
  return c;
}

std::uint32_t AircraftSetEstimatorConfig::use_mask() const {
  const std::uint32_t bits[] = {sim::kSensorGyro, sim::kSensorAccel, sim::kSensorAirData,
                                sim::kSensorBaro, sim::kSensorGps, sim::kSensorAttitude};
  std::uint32_t mask = 0;
  for (std::size_t i = 0; i < use.size(); ++i)
    if (use[i]) mask |= bits[i];
  return mask;
}

SrEsmfOptions AircraftSetEstimatorConfig::filter_options() const {
  SrEsmfOptions o = options;
  // Re-established sets replace a broken one: a block whose set misses the predicted one is
  // left out (not inflated until they meet, which would shrink the set onto a wrong state).
  if (reestablish) o.max_inflations = 0;
  if (std::any_of(trace_state_weights.begin(), trace_state_weights.end(), [](double w) { return w != 1.0; }))
    o.state_weights = Eigen::Map<const Eigen::VectorXd>(trace_state_weights.data(), kAircraftStateDim);
  return o;
}

AircraftEsmfConfig AircraftSetEstimatorConfig::model_config() const {
  AircraftEsmfConfig c;
  c.params = known;
  c.rk4_substeps = rk4_substeps;
  c.wind_ned_mps = wind_ned_mps;
  c.disturbance = disturbance;
  c.wind_cover = wind_cover.cover();
  c.sensor_bounds = sim::sensor_error_bounds(sensors);
  return c;
}

AircraftSetEstimator::AircraftSetEstimator(const AircraftSetEstimatorConfig& config)
    : filter_(AircraftEsmfModel(config.model_config()), config.filter_options()),
      bounds_(config.model_config().sensor_bounds),
      use_mask_(config.use_mask()),
      initial_margin_(config.initial_margin),
      suspect_for_ns_(static_cast<std::int64_t>(1e9 * config.suspect_for_s)),
      suspect_delta_(config.suspect_delta),
      reestablish_(config.reestablish) {
  position_tube_ = config.position_tube;
}

void AircraftSetEstimator::bound_position(const std::optional<PositionBox>& carried,
                                          const sim::SensorSample& s, std::uint32_t used) {
  if (!position_tube_) return;
  using aircraft::kX;
  using aircraft::kY;
  const Eigen::Matrix<double, kAircraftStateDim, 1> w = filter_.level_set().half_widths();
  const Eigen::Matrix<double, kAircraftStateDim, 1>& c = filter_.center();
  Eigen::Vector2d lo(c(kX) - w(kX), c(kY) - w(kY));
  Eigen::Vector2d hi(c(kX) + w(kX), c(kY) + w(kY));
  const auto intersect = [&](const Eigen::Vector2d& l, const Eigen::Vector2d& h) {
    const Eigen::Vector2d l2 = lo.cwiseMax(l), h2 = hi.cwiseMin(h);
    if ((l2.array() > h2.array()).any()) return false;
    lo = l2;
    hi = h2;
    return true;
  };
  // The fix's own box: y = p + v with v in the GPS position bound (sim::SensorErrorBounds, the
  // same bound the update uses), so p is within y +- sqrt(diag) of that bound.
  const bool fix = (used & sim::kSensorGps) != 0 && s.has(sim::kSensorGps) &&
                   gps_fix_at_report_time(s) && s.gps_position_m.head<2>().allFinite() &&
                   bounds_.gps_position.topLeftCorner<2, 2>().allFinite() &&
                   bounds_.gps_position(0, 0) > 0.0 && bounds_.gps_position(1, 1) > 0.0;
  bool disjoint = false;
  if (fix) {
    const Eigen::Vector2d r(std::sqrt(bounds_.gps_position(0, 0)), std::sqrt(bounds_.gps_position(1, 1)));
    const Eigen::Vector2d y = s.gps_position_m.head<2>();
    disjoint = !intersect(y - r, y + r);
  }
  if (carried && !disjoint) disjoint = !intersect(carried->center - carried->half_width, carried->center + carried->half_width);
  if (disjoint) {
    // Bounds that hold the truth always meet: the assumptions were broken (a breakdown the
    // delta check may not see). Start the tube again from the set's own box.
    ++counts_.position_box_resets;
    lo = Eigen::Vector2d(c(kX) - w(kX), c(kY) - w(kY));
    hi = Eigen::Vector2d(c(kX) + w(kX), c(kY) + w(kY));
  }
  PositionBox b;
  b.center = 0.5 * (lo + hi);
  b.half_width = 0.5 * (hi - lo);
  position_box_ = b;
}

void AircraftSetEstimator::add_applied_input(std::int64_t stamp_ns,
                                             const aircraft::InputVector<double>& u) {
  if (u.allFinite()) applied_.emplace_back(stamp_ns, u);
}

void AircraftSetEstimator::end_batch() {
  if (!filter_.initialized() || restart_pending_) {
    while (applied_.size() > 1) applied_.pop_front();
  }
}

std::uint32_t AircraftSetEstimator::finite_sensors(const sim::SensorSample& s) {
  std::uint32_t m = 0;
  if (s.gyro_radps.allFinite()) m |= sim::kSensorGyro;
  if (s.accel_mps2.allFinite()) m |= sim::kSensorAccel;
  if (std::isfinite(s.airspeed_mps) && std::isfinite(s.alpha_rad) && std::isfinite(s.beta_rad))
    m |= sim::kSensorAirData;
  if (std::isfinite(s.baro_altitude_m)) m |= sim::kSensorBaro;
  if (s.gps_position_m.allFinite() && s.gps_velocity_mps.allFinite()) m |= sim::kSensorGps;
  if (s.attitude_rad.allFinite()) m |= sim::kSensorAttitude;
  return m;
}

std::optional<Ellipsoid<kAircraftStateDim>> AircraftSetEstimator::start_set(
    const sim::SensorSample& s, const sim::SensorErrorBounds& bounds, double margin,
    std::optional<double> heading_reference_rad) {
  if ((s.valid_mask & kDirectSensors) != kDirectSensors || !gps_fix_at_report_time(s))
    return std::nullopt;
  using namespace ocp::aircraft;
  Eigen::Matrix<double, kAircraftStateDim, 1> x, c;
  const Eigen::Vector3d gyro = axis_bounds(bounds.gyro), air = axis_bounds(bounds.air_data),
                        att = axis_bounds(bounds.attitude), gps = axis_bounds(bounds.gps_position);
  x(kP) = s.gyro_radps(0), x(kQ) = s.gyro_radps(1), x(kR) = s.gyro_radps(2);
  c(kP) = gyro(0), c(kQ) = gyro(1), c(kR) = gyro(2);
  x(kV) = s.airspeed_mps, x(kAlpha) = s.alpha_rad, x(kBeta) = s.beta_rad;
  c(kV) = air(0), c(kAlpha) = air(1), c(kBeta) = air(2);
  x(kPhi) = s.attitude_rad(sim::kRoll), x(kTheta) = s.attitude_rad(sim::kPitch);
  x(kPsi) = s.attitude_rad(sim::kHeading);
  if (heading_reference_rad) {
    x(kPsi) += 2.0 * kPi * std::round((*heading_reference_rad - x(kPsi)) / (2.0 * kPi));
  }
  c(kPhi) = att(sim::kRoll), c(kTheta) = att(sim::kPitch), c(kPsi) = att(sim::kHeading);
  x(kX) = s.gps_position_m(0), x(kY) = s.gps_position_m(1);
  c(kX) = gps(0), c(kY) = gps(1);
  x(kH) = s.baro_altitude_m;
  c(kH) = std::sqrt(bounds.baro(0, 0));
  if (!x.allFinite()) return std::nullopt;
  const double n = static_cast<double>(kAircraftStateDim);
  const Eigen::Matrix<double, kAircraftStateDim, 1> semi = margin * std::sqrt(n) * c;
  return Ellipsoid<kAircraftStateDim>{x, semi.asDiagonal().toDenseMatrix()};
}

std::optional<AircraftInput> AircraftSetEstimator::input_over(std::int64_t t0, std::int64_t t1,
                                                              bool* inexact) {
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
  *inexact = true;  // u held over the step: substeps stay empty
  if (!in.empty()) {
    aircraft::InputVector<double> mean = aircraft::InputVector<double>::Zero();
    for (const auto& v : in) mean += v / static_cast<double>(in.size());
    u = AircraftInput(mean);
  }
  return u;
}

void AircraftSetEstimator::fail(std::int64_t stamp, const std::string& what, SetStep& out) {
  ++counts_.failed_steps;
  restart_pending_ = true;
  out.anomalies.push_back("SR-ESMF at t = " + std::to_string(seconds(stamp)) + " s: " + what +
                          "; restarting from the sensors");
  out.published = true;
  out.state_time_ns = stamp;
  out.invalid = true;
  position_box_.reset();
}

SetStep AircraftSetEstimator::step(std::int64_t stamp, const sim::SensorSample& s) {
  SetStep out;
  // Every reading is taken as the state at the report's stamp: the model leaves out a GPS fix
  // of another time (latency); counted here.
  if (!gps_fix_at_report_time(s)) ++counts_.misaligned_gps_fixes;
  if (!filter_.initialized() || restart_pending_) {
    const std::optional<double> reference =
        restart_pending_ ? std::optional<double>(filter_.center()(aircraft::kPsi)) : std::nullopt;
    const auto first = start_set(s, bounds_, initial_margin_, reference);
    if (first) {
      filter_.initialize(first->center, first->shape_sqrt);
      bound_position(std::nullopt, s, use_mask_ & finite_sensors(s));
      if (restart_pending_) ++counts_.restarts;
      restart_pending_ = false;
      reestablish_pending_ = false;
      last_stamp_ = stamp;
      out.published = true;
      out.state_time_ns = stamp;
    }
    return out;
  }
  if (stamp <= last_stamp_) return out;  // a report older than the set: nothing to do
  if (reestablish_pending_) {
    // The set again from this report's direct readings when they are all there (the heading's
    // turn count kept); otherwise the step as usual, flagged.
    if (const auto again = start_set(s, bounds_, initial_margin_, filter_.center()(aircraft::kPsi))) {
      filter_.initialize(again->center, again->shape_sqrt);
      bound_position(std::nullopt, s, use_mask_ & finite_sensors(s));
      ++counts_.reestablished;
      reestablish_pending_ = false;
      bool ignored = false;
      input_over(last_stamp_, stamp, &ignored);  // the inputs up to now are spent
      last_stamp_ = stamp;
      out.published = true;
      out.reestablished = true;
      out.state_time_ns = stamp;
      out.suspect = last_disjoint_ >= 0 && stamp - last_disjoint_ < suspect_for_ns_;
      return out;
    }
  }
  bool inexact = false;
  const std::optional<AircraftInput> u = input_over(last_stamp_, stamp, &inexact);
  if (inexact) ++counts_.inexact_inputs;
  const double dt = seconds(stamp - last_stamp_);
  last_stamp_ = stamp;
  if (!u) {
    // Nothing applied is known yet: the set cannot be carried to this report's time.
    ++counts_.steps_without_input;
    fail(stamp, "no applied input received yet", out);
    return out;
  }
  out.inexact_input = u->substeps.empty();
  const Ellipsoid<kAircraftStateDim> prior = filter_.ellipsoid();
  const PredictStatus p = filter_.predict(*u, dt);
  if (!p.ok()) {
    fail(stamp, std::string("prediction failed: ") + to_string(p.code), out);
    return out;
  }
  // The tube over the step. x_k+1 = f(x_k, u_k) + w_k (eq. 7) and f(x) is within
  // f(x_hat) + shift + A (x - x_hat) +- c over the prior set's box (B1-B3): the horizontal
  // position moves by (f(x) - x)_N,E = (new centre - prior centre) + (A - I) (x - x_hat) +- c
  // + w. Over the prior ellipsoid {x_hat + L z : |z| <= 1} the linear part of row i is within
  // +- |((A - I) L)_i|; f does not depend on north and east (a flat earth), so those columns of
  // A - I are zero and the set's own position spread does not enter. w_k: the disturbance's
  // position components (position_disturbance_half_widths()).
  std::optional<PositionBox> carried;
  if (position_tube_ && position_box_ && p.jacobian.rows() == kAircraftStateDim &&
      p.remainder_half_widths.size() == kAircraftStateDim) {
    // The disturbance's position components (each part's own bound; eq. 9's Q is their outer
    // ellipsoid, which holds the same sum).
    const Eigen::Vector3d q = position_disturbance_half_widths(filter_.model().config(), dt);
    PositionBox b = *position_box_;
    for (const int i : {aircraft::kX, aircraft::kY}) {
      Eigen::RowVectorXd a = p.jacobian.row(i);
      a(i) -= 1.0;
      const int k = i == aircraft::kX ? 0 : 1;
      const double spread = (a * prior.shape_sqrt).norm() + p.remainder_half_widths(i) + q(k);
      b.center(k) += filter_.center()(i) - prior.center(i);
      b.half_width(k) += spread * (1.0 + 1e-12) + 1e-9;  // rounding of the sums above
    }
    if (b.center.allFinite() && b.half_width.allFinite()) carried = b;
  }
  position_box_.reset();
  // A sensor whose reading is not finite is left out of this update (the predicted set still
  // holds the state: leaving out a measurement never breaks the guarantee).
  std::uint32_t finite = finite_sensors(s);
  // The heading row is unwrapped to the turn nearest the centre: right only while the set's
  // psi half-width plus the sensor's bound stays below pi.
  if (filter_.level_set().half_widths()(aircraft::kPsi) + std::sqrt(bounds_.attitude(2, 2)) >= kPi) {
    finite &= ~sim::kSensorAttitude;
  }
  if ((s.valid_mask & use_mask_ & ~finite) != 0) {
    ++counts_.nonfinite_readings;
    out.block_skipped = true;
  }
  const AircraftMeasurement y =
      filter_.model().measurement(s, use_mask_ & finite, filter_.center()(aircraft::kPsi));
  const Ellipsoid<kAircraftStateDim> predicted = filter_.ellipsoid();
  const Status st = filter_.update(y, AircraftInput(u->u));
  ++counts_.steps;
  if (st.code == StatusCode::kOk) ++counts_.updates;
  if (st.sets_disjoint) {
    last_disjoint_ = stamp;
    if (reestablish_) reestablish_pending_ = true;
    ++counts_.disjoint_updates;
    counts_.inflation_steps += st.inflation_steps;
    out.disjoint = true;
    // An anomaly on the first, then at most one every 5 s with the count in between.
    ++disjoint_since_report_;
    if (last_disjoint_report_ < 0 || stamp - last_disjoint_report_ >= 5'000'000'000) {
      out.anomalies.push_back(
          "SR-ESMF at t = " + std::to_string(s.time_s) +
          " s: the measurement set and the predicted set do not intersect (max delta " +
          std::to_string(st.delta_max) + "), measurement bound inflated " +
          std::to_string(st.inflation_factor) + "x; " + std::to_string(disjoint_since_report_) +
          " such update(s) since the last report");
      last_disjoint_report_ = stamp;
      disjoint_since_report_ = 0;
    }
  }
  if (st.blocks_skipped > 0) {
    counts_.skipped_blocks += st.blocks_skipped;
    out.block_skipped = true;
  }
  if (!st.sets_disjoint && filter_.delta() >= suspect_delta_) {
    // A near miss: the sets barely met, the update shrank the set onto their sliver.
    last_disjoint_ = stamp;
    ++counts_.near_misses;
    out.disjoint = true;
    if (reestablish_) reestablish_pending_ = true;
  }
  // A broken update is not kept: the predicted set stands (flagged) until the set is
  // re-established, so a set never collapses onto a wrong state.
  if (reestablish_pending_ && (st.sets_disjoint || filter_.delta() >= suspect_delta_))
    filter_.initialize(predicted.center, predicted.shape_sqrt);
  if (!st.ok() && st.code != StatusCode::kDisjointInflated && st.code != StatusCode::kDisjointSkipped) {
    // The update was skipped and the predicted set kept: still a valid set, one measurement
    // short.
    ++counts_.skipped_updates;
    out.block_skipped = true;
    // The set is still valid but too large for the model's bounds (a remainder over it not
    // finite): it is re-established from the sensors as after a breakdown.
    if (reestablish_ && st.code == StatusCode::kRemainderNotFinite) reestablish_pending_ = true;
    out.anomalies.push_back("SR-ESMF at t = " + std::to_string(s.time_s) + " s: update skipped (" +
                            to_string(st.code) + "), the predicted set kept");
  }
  out.suspect = reestablish_pending_ || (last_disjoint_ >= 0 && stamp - last_disjoint_ < suspect_for_ns_);
  bound_position(carried, s, (st.code == StatusCode::kOk || st.code == StatusCode::kNoRows) ? y.mask : 0u);
  out.published = true;
  out.state_time_ns = stamp;
  return out;
}

}  // namespace ocp::esmf
