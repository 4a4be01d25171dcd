// The simulator adapter's message conversions, shared with the estimators' adapters:
// msg::SensorReport (idl/vehicle.idl) <-> sim::SensorSample (sim/sensors), field by field (the
// names match), and the Eigen <-> parameter vector conversions. Header-only, adapter side
// (*_component.cpp): the cores never see messages.
#pragma once

#include "sim/sensors/sensor_suite.hpp"

#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/time.hpp>

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace ocp::sim {

/// The report's fields as a SensorSample stamped with the report's time (gps_time_s from
/// gps_stamp_ns; NaN when the report has had no fix).
inline SensorSample to_sample(const msg::SensorReport& r) {
  SensorSample s;
  s.time_s = to_seconds(r.header().stamp_ns());
  s.valid_mask = r.valid_mask();
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    s.gyro_radps(i) = r.gyro_radps()[k];
    s.accel_mps2(i) = r.accel_mps2()[k];
    s.gps_position_m(i) = r.gps_position_m()[k];
    s.gps_velocity_mps(i) = r.gps_velocity_mps()[k];
    s.attitude_rad(i) = r.attitude_rad()[k];
  }
  s.airspeed_mps = r.airspeed_mps();
  s.alpha_rad = r.alpha_rad();
  s.beta_rad = r.beta_rad();
  s.baro_altitude_m = r.baro_altitude_m();
  s.gps_time_s = r.gps_stamp_ns() >= 0 ? to_seconds(r.gps_stamp_ns()) : SensorSample::kNaN;
  return s;
}

/// The sample as a report with `valid_mask` (the header is stamped on publication).
inline msg::SensorReport to_report(const SensorSample& s, std::uint32_t valid_mask) {
  msg::SensorReport m;
  m.valid_mask(valid_mask);
  for (std::size_t i = 0; i < 3; ++i) {
    const int k = static_cast<int>(i);
    m.gyro_radps()[i] = s.gyro_radps(k);
    m.accel_mps2()[i] = s.accel_mps2(k);
    m.gps_position_m()[i] = s.gps_position_m(k);
    m.gps_velocity_mps()[i] = s.gps_velocity_mps(k);
    m.attitude_rad()[i] = s.attitude_rad(k);
  }
  m.airspeed_mps(s.airspeed_mps);
  m.alpha_rad(s.alpha_rad);
  m.beta_rad(s.beta_rad);
  m.baro_altitude_m(s.baro_altitude_m);
  m.gps_stamp_ns(std::isfinite(s.gps_time_s) ? static_cast<std::int64_t>(std::llround(s.gps_time_s * 1e9)) : -1);
  return m;
}

/// A parameter vector (of size N: the descriptor checks .size) as an Eigen vector, and back.
template <int N>
Eigen::Matrix<double, N, 1> to_vec(const std::vector<double>& v) {
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) out(i) = v[static_cast<std::size_t>(i)];
  return out;
}
template <int N>
std::vector<double> from_vec(const Eigen::Matrix<double, N, 1>& v) {
  return std::vector<double>(v.data(), v.data() + N);
}

}  // namespace ocp::sim
