#include "components/sr_spf/aero_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <numbers>

namespace ocp::spf {

namespace detail {

// A wrong size is a broken invariant of the caller, in a hot path (docs/style.md, errors).
void demand_size(const Vec& v, Eigen::Index expected, const char* function, const char* what) {
  if (v.size() == expected) return;
  std::fprintf(stderr, "ocp::spf::%s: %s has %ld rows, expected %ld\n", function, what,
               static_cast<long>(v.size()), static_cast<long>(expected));
  std::abort();
}

}  // namespace detail

namespace {

void check_finite_positive(double value, const char* field, std::ostringstream& errors) {
  if (!std::isfinite(value) || value <= 0.0) {
    errors << "AeroModelConfig." << field << " = " << value << ": expected a finite value > 0; ";
  }
}

}  // namespace

const std::vector<std::string>& table2_keys() {
  static const std::vector<std::string> keys{
      "C_D_alpha", "C_D_delta_e", "C_Y_beta",  "C_Y_r",       "C_Y_p",       "C_Y_delta_r",
      "C_L_alpha", "C_L_q",       "C_L_delta_f", "C_l_beta",  "C_l_r",       "C_l_p",
      "C_l_delta_r", "C_l_delta_a", "C_m_alpha", "C_m_q",     "C_m_delta_e", "C_n_beta",
      "C_n_r",     "C_n_p",       "C_n_delta_r", "C_n_delta_a"};
  return keys;
}

Derivatives derivatives_of(const aircraft::AircraftParams& params) {
  const auto members = derivative_members<double>();
  Derivatives out;
  for (int i = 0; i < kNumDerivatives; ++i) out(i) = params.aero.*members[i];
  return out;
}

Derivatives table2_defaults() { return derivatives_of(aircraft::AircraftParams{}); }

void validate_aero_model_config(const AeroModelConfig& config) {
  std::ostringstream errors;
  check_finite_positive(config.dt_s, "dt_s", errors);
  if (config.rk4_substeps < 1 || config.rk4_substeps > 1000) {
    errors << "AeroModelConfig.rk4_substeps = " << config.rk4_substeps
           << ": expected 1 to 1000; ";
  }
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(config.wind_ned_mps(i))) {
      errors << "AeroModelConfig.wind_ned_mps[" << i << "] = " << config.wind_ned_mps(i)
             << ": expected a finite value; ";
    }
  }
  const std::string e = errors.str();
  if (!e.empty()) throw std::invalid_argument(e.substr(0, e.size() - 2));
  try {
    aircraft::validate_aircraft_params(config.known);
  } catch (const std::invalid_argument& ex) {
    throw std::invalid_argument(std::string("AeroModelConfig.known: ") + ex.what());
  }
}

AeroModel::AeroModel(const AeroModelConfig& config) : config_(config) {
  validate_aero_model_config(config_);
}

aircraft::AircraftParams AeroModel::params_at(const Vec& x) const {
  detail::demand_size(x, state_dim(), "AeroModel::params_at", "x");
  return params_with_derivatives<double>(config_.known, x.segment<kNumDerivatives>(kNumAircraftStates));
}

namespace {
// The wind f and h use: the wind states' value, or the configured steady wind.
Eigen::Vector3d wind_of(const AeroModelConfig& c, const Vec& x) {
  return c.wind_states ? Eigen::Vector3d(x.segment<kNumWindStates>(kWindState)) : c.wind_ned_mps;
}
}  // namespace

Vec AeroModel::f(const Vec& x, const Vec& u, const Vec& w) const {
  detail::demand_size(u, kNumInputs, "aero_f", "u");
  const Eigen::MatrixXd pieces = u;
  return f_pieces(x, pieces, w);
}

Vec AeroModel::f_pieces(const Vec& x, const Eigen::MatrixXd& pieces, const Vec& w) const {
  detail::demand_size(x, state_dim(), "aero_f", "x");
  detail::demand_size(w, state_dim(), "aero_f", "w");
  if (pieces.rows() != kNumInputs || pieces.cols() < 1) {
    std::fprintf(stderr, "ocp::spf::aero_f: pieces is %ld x %ld, expected 5 x m, m >= 1\n",
                 static_cast<long>(pieces.rows()), static_cast<long>(pieces.cols()));
    std::abort();
  }
  const Eigen::Matrix<double, kNumInputs, Eigen::Dynamic> p = pieces;
  const State<double> x34 = x.head<kAeroNumStates>();
  // Additive process noise: w[0..11] on the aircraft states, w[12..33] the derivatives' random
  // walk (theta_{k+1} = theta_k + w_theta), w[34..36] the wind's.
  Vec next = x;
  next.head<kAeroNumStates>() = step_pieces<double>(x34, p, wind_of(config_, x));
  return next + w;
}

Vec AeroModel::h(const Vec& x, const Vec& u, const Vec& v, std::uint32_t mask) const {
  detail::demand_size(x, state_dim(), "aero_h", "x");
  detail::demand_size(u, kNumInputs, "aero_h", "u");
  detail::demand_size(v, kMeasurementNoiseDim, "aero_h", "v");
  const State<double> x34 = x.head<kAeroNumStates>();
  const MeasurementVector y = measure_all<double>(x34, u, wind_of(config_, x)) + v;
  return select_rows(y, mask);
}

Vec aero_f(const AeroModel& model, const Vec& x, const Vec& u, const Vec& w) {
  return model.f(x, u, w);
}

Vec aero_h(const AeroModel& model, const Vec& x, const Vec& u, const Vec& v, std::uint32_t mask) {
  return model.h(x, u, v, mask);
}

Derivatives derivative_sigma(const Derivatives& guess, double fraction, double floor) {
  Derivatives out;
  for (int i = 0; i < kNumDerivatives; ++i) out(i) = std::max(fraction * std::abs(guess(i)), floor);
  return out;
}

AircraftStateSigma default_initial_state_sigma() {
  constexpr double kDeg = std::numbers::pi / 180.0;
  AircraftStateSigma s;
  s(aircraft::kV) = 1.0;             // m/s: a few pitot samples
  s(aircraft::kAlpha) = 2.0 * kDeg;  // vane, plus gusts
  s(aircraft::kQ) = 0.05;            // rad/s
  s(aircraft::kTheta) = 3.0 * kDeg;  // levelled attitude
  s(aircraft::kP) = 0.05;
  s(aircraft::kPhi) = 3.0 * kDeg;
  s(aircraft::kR) = 0.05;
  s(aircraft::kPsi) = 10.0 * kDeg;   // from the GPS track, wind unknown
  s(aircraft::kBeta) = 2.0 * kDeg;
  s(aircraft::kX) = 5.0;             // m: GPS, a few sigma
  s(aircraft::kY) = 5.0;
  s(aircraft::kH) = 5.0;
  return s;
}

Eigen::MatrixXd aero_initial_sqrt_covariance(const AircraftStateSigma& state_sigma,
                                             const Derivatives& derivative_sigma) {
  Vec d(kAeroNumStates);
  d << state_sigma, derivative_sigma;
  return d.asDiagonal();
}

Eigen::Matrix<double, kAeroNumStates, 1> aero_process_noise_sigma(
    const AeroProcessNoise& n, const Derivatives& derivative_scale, double dt_s) {
  using namespace aircraft;
  Eigen::Matrix<double, kAeroNumStates, 1> s;
  s(kV) = n.airspeed_mps2 * dt_s;
  s(kAlpha) = n.flow_angle_radps * dt_s;
  s(kBeta) = n.flow_angle_radps * dt_s;
  s(kP) = n.body_rate_radps2 * dt_s;
  s(kQ) = n.body_rate_radps2 * dt_s;
  s(kR) = n.body_rate_radps2 * dt_s;
  s(kPhi) = n.attitude_radps * dt_s;
  s(kTheta) = n.attitude_radps * dt_s;
  s(kPsi) = n.attitude_radps * dt_s;
  s(kX) = n.position_mps * dt_s;
  s(kY) = n.position_mps * dt_s;
  s(kH) = n.position_mps * dt_s;
  const double sqrt_dt = std::sqrt(dt_s);
  for (int i = 0; i < kNumDerivatives; ++i) {
    s(derivative_state(i)) = n.derivative_fraction_per_sqrt_s *
                             std::max(std::abs(derivative_scale(i)), n.derivative_floor) * sqrt_dt;
  }
  return s;
}

Eigen::MatrixXd aero_process_noise_sqrt(const AeroModel& model, const AeroProcessNoise& levels) {
  const Vec s = aero_process_noise_sigma(levels, derivatives_of(model.config().known),
                                         model.config().dt_s);
  return s.asDiagonal();
}

MeasurementVector measurement_noise_sigma(const sim::SensorSuiteParams& p) {
  MeasurementVector s;
  s.segment<3>(kRowGyroP) = p.gyro.noise.sigma;
  s.segment<3>(kRowAccelX) = p.accel.noise.sigma;
  s.segment<3>(kRowAirspeed) = p.air_data.noise.sigma;
  s(kRowBaro) = p.baro.noise.sigma(0);
  s.segment<3>(kRowGpsNorth) = p.gps.position.sigma;
  s.segment<3>(kRowGpsVelNorth) = p.gps.velocity.sigma;
  return s;
}

MeasurementVector default_measurement_noise_sigma() {
  return measurement_noise_sigma(sim::SensorSuiteParams{});
}

MeasurementVector with_wind_allowance(const MeasurementVector& sigma, double wind_sigma_mps) {
  MeasurementVector out = sigma;
  out(kRowGpsVelNorth) = std::hypot(sigma(kRowGpsVelNorth), wind_sigma_mps);
  out(kRowGpsVelEast) = std::hypot(sigma(kRowGpsVelEast), wind_sigma_mps);
  out(kRowGpsVelUp) = std::hypot(sigma(kRowGpsVelUp), 0.5 * wind_sigma_mps);
  return out;
}

Eigen::MatrixXd measurement_noise_sqrt(const MeasurementVector& sigma) {
  return Vec(sigma).asDiagonal();
}

}  // namespace ocp::spf
