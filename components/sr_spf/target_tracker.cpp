// Target tracker on the SR-SPF; the model is described in target_tracker.hpp.
#include "target_tracker.hpp"

#include "sim/target/target_model.hpp"

#include <Eigen/Cholesky>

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
  filter_.reset(Vec::Zero(kStates), Mat::Zero(kStates, kStates));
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

StepReport TargetTracker::step(double dt_s, const std::optional<TargetMeasurement>& m) {
  StepReport report;
  const bool finite_m = m && std::isfinite(m->range_m) && std::isfinite(m->bearing_rad) &&
                        m->uav_position_ne_m.allFinite();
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
    const auto [x0, S0] = initial_estimate(params_, *m);
    filter_.reset(x0, S0);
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
    const sim::TargetState<double> xs = x;
    sim::TargetState<double> out = sim::constant_velocity_step(xs, dt_s_);
    // G(dt) w: a constant acceleration w over the step.
    out.head<2>() += (0.5 * dt_s_ * dt_s_) * w;
    out.tail<2>() += dt_s_ * w;
    return out;
  };
  if (!m) return filter_.step(f, sqrt_Q_, nullptr, nullptr, sqrt_R_);

  uav_ne_m_ = m->uav_position_ne_m;
  y_(sim::kRange) = m->range_m;
  y_(sim::kBearing) = m->bearing_rad;
  const MeasurementFn h = [this](const Vec& x, const Vec& v) -> Vec {
    const sim::TargetState<double> xs = x;
    const sim::RangeBearing<double> z = sim::range_bearing(xs, sim::PositionNe<double>(uav_ne_m_));
    return z + v;  // the bearing may leave (-pi, pi] by v: the residual wraps
  };
  const ResidualFn residual = [](const Vec& y, const Vec& y_hat) -> Vec {
    Vec d = y - y_hat;
    d(sim::kBearing) = sim::wrap_angle(d(sim::kBearing));
    return d;
  };
  return filter_.step(f, sqrt_Q_, &h, &y_, sqrt_R_, residual);
}

}  // namespace ocp::spf
