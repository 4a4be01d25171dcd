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
  return disturbance_semi_axes(config_.disturbance, dt).asDiagonal();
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
