// Target tracker on the SR-SPF; the model is described in target_tracker.hpp.
#include "target_tracker.hpp"

#include "sim/target/target_model.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ocp::spf {

namespace {

void require_positive(const std::string& field, double v) {
  if (!std::isfinite(v) || v <= 0.0) {
    std::ostringstream s;
    s.precision(17);
    s << "TargetTrackerParams." << field << " = " << v << ": expected a finite value > 0";
    throw std::invalid_argument(s.str());
  }
}

SrSpfOptions filter_options(const TargetTrackerParams& p) {
  validate_target_tracker_params(p);
  SrSpfOptions o;
  o.sigma_f = p.sigma_f;
  o.reject_inflation = p.reject_inflation;
  return o;
}

}  // namespace

void validate_target_tracker_params(const TargetTrackerParams& p) {
  require_positive("accel_sigma_mps2", p.accel_sigma_mps2);
  require_positive("initial_velocity_sigma_mps", p.initial_velocity_sigma_mps);
  require_positive("sigma_range_m", p.sigma_range_m);
  require_positive("sigma_bearing_rad", p.sigma_bearing_rad);
  require_positive("sigma_f", p.sigma_f);
  if (!std::isfinite(p.reject_inflation) || p.reject_inflation < 1.0) {
    std::ostringstream s;
    s.precision(17);
    s << "TargetTrackerParams.reject_inflation = " << p.reject_inflation
      << ": expected a finite value >= 1";
    throw std::invalid_argument(s.str());
  }
}

TargetTracker::TargetTracker(const TargetTrackerParams& params)
    : params_(params),
      filter_(kStates, kProcessNoise, kMeasurementNoise, filter_options(params)) {
  sqrt_Q_ = params_.accel_sigma_mps2 * Mat::Identity(kProcessNoise, kProcessNoise);
  sqrt_R_ = Mat::Zero(kMeasurementNoise, kMeasurementNoise);
  sqrt_R_(sim::kRange, sim::kRange) = params_.sigma_range_m;
  sqrt_R_(sim::kBearing, sim::kBearing) = params_.sigma_bearing_rad;
  y_ = Vec::Zero(sim::kRangeBearingDim);
}

void TargetTracker::reset() {
  initialized_ = false;
  fix_id_ = 0;
  if (filter_.n() != kStates) filter_ = SrSpf(kStates, kProcessNoise, kMeasurementNoise, filter_.options());
  filter_.reset(Vec::Zero(kStates), Mat::Zero(kStates, kStates));
}

Eigen::Vector2d TargetTracker::origin_correction() const {
  if (!origin_estimated()) return Eigen::Vector2d::Zero();
  return filter_.x().segment<kOriginStates>(kStates);
}

Eigen::Matrix2d TargetTracker::origin_correction_covariance() const {
  if (!origin_estimated()) return Eigen::Matrix2d::Zero();
  const Mat Sb = filter_.S().bottomRows(kOriginStates);
  return Sb * Sb.transpose();
}

std::pair<Eigen::Vector4d, Eigen::Matrix4d> TargetTracker::initial_estimate(
    const TargetTrackerParams& p, const TargetMeasurement& m) {
  const double r = m.range_m;
  const double c = std::cos(m.bearing_rad);
  const double s = std::sin(m.bearing_rad);
  const Eigen::Vector2d along(c, s);    // line of sight, north-east
  const Eigen::Vector2d across(-s, c);  // perpendicular to it
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  x.head<2>() = m.uav_position_ne_m + r * along;
  const double sr2 = p.sigma_range_m * p.sigma_range_m;
  const double cross2 = (r * r + sr2) * p.sigma_bearing_rad * p.sigma_bearing_rad;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P.topLeftCorner<2, 2>() = sr2 * along * along.transpose() + cross2 * across * across.transpose();
  P.bottomRightCorner<2, 2>() = p.initial_velocity_sigma_mps * p.initial_velocity_sigma_mps *
                                Eigen::Matrix2d::Identity();
  const Eigen::Matrix4d S = P.llt().matrixL();
  return {x, S};
}

Eigen::Matrix2d TargetTracker::measurement_sqrt_noise(const TargetTrackerParams& p, double range_m,
                                                      double bearing_rad, const Eigen::Matrix2d& C) {
  // J = d[R, theta] / d origin = -[u^T; n^T / R]: moving the origin along the line of sight
  // shortens the range, across it turns the bearing (the range floored at 1 m: at the target
  // the bearing is undefined, and its noise then dominates anyway).
  const double r = std::max(range_m, 1.0);
  const Eigen::Vector2d u(std::cos(bearing_rad), std::sin(bearing_rad));
  const Eigen::Vector2d n(-u.y(), u.x());
  Eigen::Matrix2d J;
  J.row(sim::kRange) = -u.transpose();
  J.row(sim::kBearing) = -n.transpose() / r;
  Eigen::Matrix2d Rv = J * C * J.transpose();
  Rv(sim::kRange, sim::kRange) += p.sigma_range_m * p.sigma_range_m;
  Rv(sim::kBearing, sim::kBearing) += p.sigma_bearing_rad * p.sigma_bearing_rad;
  return Rv.llt().matrixL();
}

void TargetTracker::initialize(const TargetMeasurement& m) {
  const auto [x0, S0] = initial_estimate(params_, m);
  const bool augment = params_.origin_states && !m.origin_fix_covariance_m2.isZero();
  Eigen::Matrix2d white = m.origin_white_covariance_m2;
  if (!augment) white += m.origin_fix_covariance_m2;
  if (!augment) {
    if (filter_.n() != kStates) filter_ = SrSpf(kStates, kProcessNoise, kMeasurementNoise, filter_.options());
    if (white.isZero()) {
      filter_.reset(x0, S0);
    } else {
      Eigen::Matrix4d P = S0 * S0.transpose();
      P.topLeftCorner<2, 2>() += white;  // the origin's error moves the first fix with it
      filter_.reset(x0, Eigen::Matrix4d(P.llt().matrixL()));
    }
    return;
  }
  // Augmented: the position's error is the origin's correction b plus the polar error, so
  // P_pb = C_fix (target error = b + e, b's estimate 0).
  constexpr int n = kStates + kOriginStates;
  const Eigen::Matrix2d fix =
      m.origin_fix_covariance_m2 + kOriginSigmaFloorM * kOriginSigmaFloorM * Eigen::Matrix2d::Identity();
  Eigen::Matrix<double, n, n> P = Eigen::Matrix<double, n, n>::Zero();
  P.topLeftCorner<kStates, kStates>() = S0 * S0.transpose();
  P.topLeftCorner<2, 2>() += fix + white;
  P.block<2, 2>(0, kStates) = fix;
  P.block<2, 2>(kStates, 0) = fix;
  P.bottomRightCorner<2, 2>() = fix;
  Eigen::Matrix<double, n, 1> x = Eigen::Matrix<double, n, 1>::Zero();
  x.head<kStates>() = x0;
  if (filter_.n() != n) filter_ = SrSpf(n, kProcessNoise, kMeasurementNoise, filter_.options());
  filter_.reset(x, Eigen::Matrix<double, n, n>(P.llt().matrixL()));
  fix_id_ = m.origin_fix_id;
}

void TargetTracker::redraw_origin(const TargetMeasurement& m) {
  // The previous fix's error no longer enters any measurement (marginalized out); the new one
  // is independent of everything estimated so far. The target's block of S is untouched.
  Vec x = filter_.x();
  Mat S = filter_.S();
  const Eigen::Matrix2d fix =
      m.origin_fix_covariance_m2 + kOriginSigmaFloorM * kOriginSigmaFloorM * Eigen::Matrix2d::Identity();
  x.segment<kOriginStates>(kStates).setZero();
  S.block(kStates, 0, kOriginStates, kStates).setZero();
  S.block(kStates, kStates, kOriginStates, kOriginStates) = Eigen::Matrix2d(fix.llt().matrixL());
  filter_.reset(x, S);
  fix_id_ = m.origin_fix_id;
}

StepReport TargetTracker::step(double dt_s, const std::optional<TargetMeasurement>& m) {
  StepReport report;
  const bool finite_m = m && std::isfinite(m->range_m) && std::isfinite(m->bearing_rad) &&
                        m->uav_position_ne_m.allFinite() && m->origin_fix_covariance_m2.allFinite() &&
                        m->origin_white_covariance_m2.allFinite() &&
                        m->origin_fix_covariance_m2.diagonal().minCoeff() >= 0.0 &&
                        m->origin_white_covariance_m2.diagonal().minCoeff() >= 0.0;
  if (!initialized_) {
    if (!m) {
      report.message = "not initialized: waiting for a first measurement";
      return report;
    }
    if (!finite_m) {
      report.non_finite = true;
      report.recovered = true;
      report.message = "measurement rejected: not finite (not initialized)";
      return report;
    }
    initialize(*m);
    initialized_ = true;
    report.innovation_dim = sim::kRangeBearingDim;
    report.message = "initialized from the first measurement";
    return report;
  }
  if (!std::isfinite(dt_s) || dt_s < 0.0) {
    report.invalid_input = true;
    report.recovered = true;
    report.message = "step rejected: dt_s = " + std::to_string(dt_s) + ", expected >= 0";
    return report;
  }

  dt_s_ = dt_s;
  const ProcessFn f = [this](const Vec& x, const Vec& w) -> Vec {
    Vec out = x;  // the origin's correction b (when estimated) is constant between fixes
    const sim::TargetState<double> xs = x.head<kStates>();
    out.head<kStates>() = sim::constant_velocity_step(xs, dt_s_);
    // G(dt) w: a constant acceleration w over the step.
    out.head<2>() += (0.5 * dt_s_ * dt_s_) * w;
    out.segment<2>(2) += dt_s_ * w;
    return out;
  };
  if (!m) return filter_.step(f, sqrt_Q_, nullptr, nullptr, sqrt_R_);

  // A non-finite measurement goes to the filter as before (it rejects it), but must not touch
  // the origin's state.
  if (finite_m && origin_estimated() && m->origin_fix_id != fix_id_) redraw_origin(*m);
  uav_ne_m_ = m->uav_position_ne_m;
  y_(sim::kRange) = m->range_m;
  y_(sim::kBearing) = m->bearing_rad;
  Eigen::Matrix2d white = m->origin_white_covariance_m2;
  if (!origin_estimated()) white += m->origin_fix_covariance_m2;
  const Mat* sqrt_R = &sqrt_R_;
  if (finite_m && !white.isZero()) {
    // Linearized at the predicted position (the origin's error is small against the range).
    const Eigen::Vector4d xp = sim::constant_velocity_step(sim::TargetState<double>(state()), dt_s);
    const sim::RangeBearing<double> z = sim::range_bearing(sim::TargetState<double>(xp),
                                                            sim::PositionNe<double>(uav_ne_m_));
    sqrt_R_step_ = measurement_sqrt_noise(params_, z(sim::kRange), z(sim::kBearing), white);
    sqrt_R = &sqrt_R_step_;
  }
  const MeasurementFn h = [this](const Vec& x, const Vec& v) -> Vec {
    const sim::TargetState<double> xs = x.head<kStates>();
    Eigen::Vector2d origin = uav_ne_m_;
    if (x.size() > kStates) origin += x.segment<kOriginStates>(kStates);  // the true origin
    const sim::RangeBearing<double> z = sim::range_bearing(xs, sim::PositionNe<double>(origin));
    return z + v;  // the bearing may leave (-pi, pi] by v: the residual wraps
  };
  const ResidualFn residual = [](const Vec& y, const Vec& y_hat) -> Vec {
    Vec d = y - y_hat;
    d(sim::kBearing) = sim::wrap_angle(d(sim::kBearing));
    return d;
  };
  return filter_.step(f, sqrt_Q_, &h, &y_, *sqrt_R, residual);
}

}  // namespace ocp::spf
