#include "aircraft_esmf_model.hpp"

#include <Eigen/Cholesky>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <numbers>

namespace ocp::esmf {

namespace {

// The seven error blocks of the 19-row layout, in row order; GPS position and velocity share the
// kSensorGps bit (one receiver, one fix) but have their own error ellipsoids.
struct Block {
  std::uint32_t bit;
  int first_row;
  int rows;
};
constexpr std::array<Block, 7> kBlocks{{
    {sim::kSensorGyro, sim::kRowGyroP, 3},
    {sim::kSensorAccel, sim::kRowAccelX, 3},
    {sim::kSensorAirData, sim::kRowAirspeed, 3},
    {sim::kSensorBaro, sim::kRowBaro, 1},
    {sim::kSensorGps, sim::kRowGpsNorth, 3},
    {sim::kSensorGps, sim::kRowGpsVelNorth, 3},
    {sim::kSensorAttitude, kRowAttitudeRoll, 3},
}};

std::array<Eigen::MatrixXd, 7> bound_matrices(const sim::SensorErrorBounds& b) {
  return {Eigen::MatrixXd(b.gyro),         Eigen::MatrixXd(b.accel),
          Eigen::MatrixXd(b.air_data),     Eigen::MatrixXd(b.baro),
          Eigen::MatrixXd(b.gps_position), Eigen::MatrixXd(b.gps_velocity),
          Eigen::MatrixXd(b.attitude)};
}

constexpr std::array<const char*, 7> kBoundNames{
    {"gyro", "accel", "air_data", "baro", "gps_position", "gps_velocity", "attitude"}};

[[noreturn]] void reject(const std::string& field, const std::string& value,
                         const std::string& expected) {
  throw std::invalid_argument("AircraftEsmfConfig." + field + " = " + value + ": expected " +
                              expected);
}

std::string show(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

}  // namespace

void validate_aircraft_esmf_config(const AircraftEsmfConfig& c) {
  if (c.rk4_substeps < 1 || c.rk4_substeps > 1000) {
    reject("rk4_substeps", std::to_string(c.rk4_substeps), "1 to 1000");
  }
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(c.wind_ned_mps(i))) {
      reject("wind_ned_mps[" + std::to_string(i) + "]", show(c.wind_ned_mps(i)), "a finite value");
    }
  }
  const AircraftDisturbanceBound& d = c.disturbance;
  const std::array<std::pair<const char*, double>, 5> rates{{
      {"disturbance.airspeed_mps2", d.airspeed_mps2},
      {"disturbance.flow_angle_radps", d.flow_angle_radps},
      {"disturbance.body_rate_radps2", d.body_rate_radps2},
      {"disturbance.attitude_radps", d.attitude_radps},
      {"disturbance.position_mps", d.position_mps},
  }};
  for (const auto& [name, value] : rates) {
    // Zero is allowed (a state without disturbance), negative or non-finite is not.
    if (!(value >= 0.0 && std::isfinite(value))) reject(name, show(value), "a finite value >= 0");
  }
  const AircraftWindCover& w = c.wind_cover;
  if (!(w.deviation_mps >= 0.0 && std::isfinite(w.deviation_mps)))
    reject("wind_cover.deviation_mps", show(w.deviation_mps), "a finite value >= 0");
  if (!(w.change_rate_mps2 >= 0.0 && std::isfinite(w.change_rate_mps2)))
    reject("wind_cover.change_rate_mps2", show(w.change_rate_mps2), "a finite value >= 0");
  if (!(w.change_per_period_mps >= 0.0 && std::isfinite(w.change_per_period_mps)) || !(w.period_s > 0.0))
    reject("wind_cover.change_per_period_mps", show(w.change_per_period_mps), "a finite value >= 0 and a period > 0");
  if (!(w.min_airspeed_mps > 0.0 && w.max_airspeed_mps >= w.min_airspeed_mps && std::isfinite(w.max_airspeed_mps)))
    reject("wind_cover.min_airspeed_mps", show(w.min_airspeed_mps), "0 < min_airspeed_mps <= max_airspeed_mps");
  const auto bounds = bound_matrices(c.sensor_bounds);
  for (std::size_t i = 0; i < bounds.size(); ++i) {
    const Eigen::MatrixXd& e = bounds[i];
    const std::string field = std::string("sensor_bounds.") + kBoundNames[i];
    if (!e.allFinite()) reject(field, "(non-finite)", "a finite matrix");
    if (e.isZero(0.0)) continue;
    if (!e.isApprox(e.transpose(), 1e-12)) reject(field, "(not symmetric)", "a symmetric matrix");
    if (Eigen::LLT<Eigen::MatrixXd>(e).info() != Eigen::Success) {
      reject(field, "(not positive definite)", "a positive definite matrix, or zero (unused)");
    }
  }
  try {
    aircraft::validate_aircraft_params(c.params);
  } catch (const std::invalid_argument& ex) {
    throw std::invalid_argument(std::string("AircraftEsmfConfig.params: ") + ex.what());
  }
}

sim::SensorSuiteParams bounded_sensor_suite_params() {
  sim::SensorSuiteParams p;
  p.gyro.noise.bounded = true;
  p.accel.noise.bounded = true;
  p.air_data.noise.bounded = true;
  p.baro.noise.bounded = true;
  p.gps.position.bounded = true;
  p.gps.velocity.bounded = true;
  p.attitude.noise.bounded = true;
  return p;
}

sim::SensorErrorBounds default_bounded_sensor_errors() {
  return sim::sensor_error_bounds(bounded_sensor_suite_params());
}

Eigen::Matrix<double, kAircraftStateDim, 1> disturbance_semi_axes(const AircraftDisturbanceBound& b,
                                                                  double dt) {
  using namespace aircraft;
  Eigen::Matrix<double, kAircraftStateDim, 1> s;
  s(kV) = b.airspeed_mps2 * dt;
  s(kAlpha) = b.flow_angle_radps * dt;
  s(kBeta) = b.flow_angle_radps * dt;
  s(kP) = b.body_rate_radps2 * dt;
  s(kQ) = b.body_rate_radps2 * dt;
  s(kR) = b.body_rate_radps2 * dt;
  s(kTheta) = b.attitude_radps * dt;
  s(kPhi) = b.attitude_radps * dt;
  s(kPsi) = b.attitude_radps * dt;
  s(kX) = b.position_mps * dt;
  s(kY) = b.position_mps * dt;
  s(kH) = b.position_mps * dt;
  return s;
}

AircraftEsmfModel::AircraftEsmfModel(const AircraftEsmfConfig& config) : config_(config) {
  validate_aircraft_esmf_config(config_);
  // h predicts the GPS velocity with the told wind: its bound also holds the wind's deviation
  // (the Minkowski sum with the ball of that radius, outer ellipsoid of least trace).
  const double dev = config_.wind_cover.deviation_mps;
  Eigen::Matrix3d& gv = config_.sensor_bounds.gps_velocity;
  if (dev > 0.0 && !gv.isZero(0.0)) {
    const double a = std::sqrt(gv.trace()) / (std::sqrt(gv.trace()) + std::sqrt(3.0) * dev);
    gv = gv / a + dev * dev / (1.0 - a) * Eigen::Matrix3d::Identity();
  }
  const auto bounds = bound_matrices(config_.sensor_bounds);
  usable_mask_ = 0;
  std::uint32_t unusable = 0;
  for (std::size_t i = 0; i < kBlocks.size(); ++i) {
    if (bounds[i].isZero(0.0)) {
      unusable |= kBlocks[i].bit;
      block_sqrt_[i] = Eigen::MatrixXd::Zero(kBlocks[i].rows, kBlocks[i].rows);
    } else {
      usable_mask_ |= kBlocks[i].bit;
      block_sqrt_[i] = Eigen::LLT<Eigen::MatrixXd>(bounds[i]).matrixL();
    }
  }
  // GPS is usable only when both of its ellipsoids are given.
  usable_mask_ &= ~unusable;
}

AircraftMeasurement AircraftEsmfModel::measurement(const sim::SensorSample& sample,
                                                   std::uint32_t mask,
                                                   double heading_reference_rad) const {
  AircraftMeasurement y;
  y.mask = mask & sample.valid_mask & usable_mask_;
  if (!gps_fix_at_report_time(sample)) y.mask &= ~sim::kSensorGps;
  y.rows = sim::measurement_row_indices(y.mask);
  const Eigen::VectorXd spf_rows = sim::select_measurement(sample, y.mask);
  if ((y.mask & sim::kSensorAttitude) == 0) {
    y.values = spf_rows;
    return y;
  }
  y.rows.insert(y.rows.end(), {kRowAttitudeRoll, kRowAttitudePitch, kRowAttitudeHeading});
  y.values.resize(spf_rows.size() + 3);
  const double two_pi = 2.0 * std::numbers::pi;
  const double heading = sample.attitude_rad(sim::kHeading);
  const double turns = std::isfinite(heading_reference_rad)
                           ? std::round((heading_reference_rad - heading) / two_pi)
                           : 0.0;
  y.values << spf_rows, sample.attitude_rad(sim::kRoll), sample.attitude_rad(sim::kPitch),
      heading + two_pi * turns;
  return y;
}

Eigen::MatrixXd AircraftEsmfModel::process_bound_sqrt(double dt) const {
  return disturbance_semi_axes(config_, dt).asDiagonal();
}

Eigen::VectorXd minkowski_sum_semi_axes(const std::vector<Eigen::VectorXd>& semi_axes,
                                        const Eigen::VectorXd& scale) {
  std::vector<double> root_trace;
  double total = 0.0;
  for (const Eigen::VectorXd& s : semi_axes) {
    root_trace.push_back(std::sqrt(s.cwiseQuotient(scale).squaredNorm()));
    total += root_trace.back();
  }
  Eigen::VectorXd q = Eigen::VectorXd::Zero(scale.size());
  if (!(total > 0.0)) return q;
  for (std::size_t j = 0; j < semi_axes.size(); ++j) {
    if (!(root_trace[j] > 0.0)) continue;
    q += semi_axes[j].cwiseAbs2() / (root_trace[j] / total);
  }
  return q.cwiseSqrt();
}

Eigen::Matrix<double, kAircraftStateDim, 1> disturbance_semi_axes(const AircraftEsmfConfig& c,
                                                                  double dt) {
  using namespace aircraft;
  const Eigen::Matrix<double, kAircraftStateDim, 1> model = disturbance_semi_axes(c.disturbance, dt);
  const AircraftWindCover& w = c.wind_cover;
  if (!w.active()) return model;
  const AircraftParams& p = c.params;
  const double change = w.change_over(dt);  // |dw| over the step
  const double v_min = w.min_airspeed_mps;
  const double qbar = 0.5 * p.air_density_sea_level_kgpm3 * w.max_airspeed_mps * w.max_airspeed_mps;
  // The lift and drag slopes move V and alpha further over the step (about a tenth).
  const double force_share = 1.0 + 0.5 * dt * qbar * p.wing_area_m2 *
                                       (std::abs(p.aero.c_lift_alpha) + std::abs(p.aero.c_drag_alpha)) /
                                       (p.mass_kg * v_min);
  Eigen::VectorXd position = Eigen::VectorXd::Zero(kAircraftStateDim);
  position(kX) = position(kY) = position(kH) = w.deviation_mps * dt;
  // A ball through the three position axes: the ellipsoid with equal semi-axes holds it.
  Eigen::VectorXd flow = Eigen::VectorXd::Zero(kAircraftStateDim);
  flow(kV) = force_share * change;
  flow(kAlpha) = force_share * change / v_min;
  flow(kBeta) = force_share * change / v_min;
  // The moments' response, half a step of the flow angles' drift, each axis at its worst: the
  // box of the three, inside sqrt(3) times its half-widths.
  const double angle = change / v_min;
  Eigen::VectorXd rates = Eigen::VectorXd::Zero(kAircraftStateDim);
  rates(kQ) = qbar * p.wing_area_m2 * p.mean_chord_m * std::abs(p.aero.c_pitch_alpha) / p.iyy_kgm2 * angle * dt / 2;
  rates(kP) = qbar * p.wing_area_m2 * p.wing_span_m * std::abs(p.aero.c_roll_beta) / p.ixx_kgm2 * angle * dt / 2;
  rates(kR) = qbar * p.wing_area_m2 * p.wing_span_m * std::abs(p.aero.c_yaw_beta) / p.izz_kgm2 * angle * dt / 2;
  rates *= std::sqrt(3.0);
  // The attitudes integrate those rates over the step.
  rates(kPhi) = rates(kP) * dt / 2;
  rates(kTheta) = rates(kQ) * dt / 2;
  rates(kPsi) = rates(kR) * dt / 2;
  Eigen::VectorXd scale = model;
  for (int i = 0; i < kAircraftStateDim; ++i)
    if (!(scale(i) > 0.0)) scale(i) = 1.0;
  return minkowski_sum_semi_axes({model, position, flow, rates}, scale);
}

Eigen::Vector3d position_disturbance_half_widths(const AircraftEsmfConfig& c, double dt) {
  using namespace aircraft;
  const Eigen::Matrix<double, kAircraftStateDim, 1> model = disturbance_semi_axes(c.disturbance, dt);
  // The wind cover's parts other than the position ball have no position component.
  const double ball = c.wind_cover.active() ? c.wind_cover.deviation_mps * dt : 0.0;
  return Eigen::Vector3d(model(kX) + ball, model(kY) + ball, model(kH) + ball);
}

Eigen::MatrixXd AircraftEsmfModel::measurement_bound_sqrt(const AircraftMeasurement& y) const {
  // v lies in the product of the present sensors' ellipsoids { v_b : v_b^T E_b^-1 v_b <= 1 };
  // for weights a_b > 0 summing to 1, sum_b a_b v_b^T E_b^-1 v_b <= 1, i.e. v in
  // E(0, blockdiag(E_b / a_b)). a_b = n_b / sum n maximises the log-volume sum n_b log a_b.
  int total_rows = 0;
  for (const Block& b : kBlocks) {
    if ((y.mask & b.bit) != 0) total_rows += b.rows;
  }
  const Eigen::Index m = static_cast<Eigen::Index>(y.rows.size());
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(m, m);
  if (total_rows != m) return out;  // rows inconsistent with the mask: the filter rejects it
  Eigen::Index at = 0;
  for (std::size_t i = 0; i < kBlocks.size(); ++i) {
    const Block& b = kBlocks[i];
    if ((y.mask & b.bit) == 0) continue;
    const double weight = static_cast<double>(b.rows) / total_rows;
    out.block(at, at, b.rows, b.rows) = block_sqrt_[i] / std::sqrt(weight);
    at += b.rows;
  }
  return out;
}

std::vector<MeasurementBlock> AircraftEsmfModel::measurement_blocks(
    const AircraftMeasurement& y) const {
  std::vector<MeasurementBlock> out;
  int at = 0;
  for (std::size_t i = 0; i < kBlocks.size(); ++i) {
    if ((y.mask & kBlocks[i].bit) == 0) continue;
    out.push_back(MeasurementBlock{at, kBlocks[i].rows, block_sqrt_[i]});
    at += kBlocks[i].rows;
  }
  // Rows inconsistent with the mask: no blocks; the filter falls back to the product bound,
  // which then rejects the measurement.
  if (at != static_cast<int>(y.rows.size())) out.clear();
  return out;
}

}  // namespace ocp::esmf
