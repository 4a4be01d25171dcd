// The sensor suite's measurement vector: one row per measured quantity of the sensors a
// SensorSample carries (gyro, accelerometer, air data, barometer, GPS), in a fixed order, and
// the rows a valid_mask selects. The estimators' h functions (the SR-SPF's models, the
// SR-ESMF's) return these rows; the attitude solution (kSensorAttitude) is not among them (the
// SR-ESMF appends its rows after these). Middleware-free: Eigen, std.
//
// Rows, 16 in all, selected by valid_mask bit:
//   0-2 gyro p q r (kSensorGyro) | 3-5 accel x y z (kSensorAccel) | 6-8 V alpha beta
//   (kSensorAirData) | 9 baro h (kSensorBaro) | 10-12 GPS north east up, 13-15 GPS velocity
//   north east up (kSensorGps: one receiver, one fix, both blocks)
#pragma once

#include "sim/sensors/sensor_suite.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace ocp::sim {

inline constexpr int kNumMeasurementRows = 16;  // = nv, the measurement noise dimension

/// Rows of the full 16-row measurement vector (and of the measurement noise v).
enum MeasurementRow : int {
  kRowGyroP = 0,
  kRowGyroQ = 1,
  kRowGyroR = 2,
  kRowAccelX = 3,
  kRowAccelY = 4,
  kRowAccelZ = 5,
  kRowAirspeed = 6,
  kRowAlpha = 7,
  kRowBeta = 8,
  kRowBaro = 9,
  kRowGpsNorth = 10,
  kRowGpsEast = 11,
  kRowGpsUp = 12,
  kRowGpsVelNorth = 13,
  kRowGpsVelEast = 14,
  kRowGpsVelUp = 15,
};

using MeasurementVector = Eigen::Matrix<double, kNumMeasurementRows, 1>;

/// Number of rows a valid_mask selects (bits other than kSensorGyro..kSensorGps ignored).
int measurement_rows(std::uint32_t mask);

/// The rows of the full 16-row vector that a mask selects, in order (e.g. to cut a per-mask
/// sqrt(R) out of the full one).
std::vector<int> measurement_row_indices(std::uint32_t mask);

/// The selected rows of a full 16-row vector.
Eigen::VectorXd select_rows(const MeasurementVector& full, std::uint32_t mask);

/// The measurement y of a sensor sample, in row order. Takes the fields of the sensors in
/// `mask` as they are: pass mask = sample.valid_mask (or a subset), since a field whose bit is
/// clear holds an old value (NaN before the first).
Eigen::VectorXd select_measurement(const SensorSample& sample, std::uint32_t mask);

/// The ideal measurements stacked in row order.
template <typename T>
Eigen::Matrix<T, kNumMeasurementRows, 1> stack_measurements(const IdealMeasurements<T>& m) {
  Eigen::Matrix<T, kNumMeasurementRows, 1> y;
  for (int i = 0; i < 3; ++i) {
    y(kRowGyroP + i) = m.gyro_radps(i);
    y(kRowAccelX + i) = m.accel_mps2(i);
    y(kRowAirspeed + i) = m.air_data(i);
    y(kRowGpsNorth + i) = m.gps_position_m(i);
    y(kRowGpsVelNorth + i) = m.gps_velocity_mps(i);
  }
  y(kRowBaro) = m.baro_altitude_m;
  return y;
}

}  // namespace ocp::sim
