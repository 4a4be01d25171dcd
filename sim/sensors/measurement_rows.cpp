#include "sim/sensors/measurement_rows.hpp"

#include <array>

namespace ocp::sim {
namespace {

struct SensorBlock {
  std::uint32_t bit;
  int first_row;
  int rows;
};

// Row blocks in order. The GPS bit selects position and velocity (one receiver, one fix).
constexpr std::array<SensorBlock, 5> kBlocks{{
    {kSensorGyro, kRowGyroP, 3},
    {kSensorAccel, kRowAccelX, 3},
    {kSensorAirData, kRowAirspeed, 3},
    {kSensorBaro, kRowBaro, 1},
    {kSensorGps, kRowGpsNorth, 6},
}};

}  // namespace

int measurement_rows(std::uint32_t mask) {
  int rows = 0;
  for (const SensorBlock& b : kBlocks) {
    if ((mask & b.bit) != 0) rows += b.rows;
  }
  return rows;
}

std::vector<int> measurement_row_indices(std::uint32_t mask) {
  std::vector<int> out;
  out.reserve(kNumMeasurementRows);
  for (const SensorBlock& b : kBlocks) {
    if ((mask & b.bit) == 0) continue;
    for (int i = 0; i < b.rows; ++i) out.push_back(b.first_row + i);
  }
  return out;
}

Eigen::VectorXd select_rows(const MeasurementVector& full, std::uint32_t mask) {
  Eigen::VectorXd out(measurement_rows(mask));
  int row = 0;
  for (const SensorBlock& b : kBlocks) {
    if ((mask & b.bit) == 0) continue;
    out.segment(row, b.rows) = full.segment(b.first_row, b.rows);
    row += b.rows;
  }
  return out;
}

Eigen::VectorXd select_measurement(const SensorSample& s, std::uint32_t mask) {
  MeasurementVector full;
  full.segment<3>(kRowGyroP) = s.gyro_radps;
  full.segment<3>(kRowAccelX) = s.accel_mps2;
  full(kRowAirspeed) = s.airspeed_mps;
  full(kRowAlpha) = s.alpha_rad;
  full(kRowBeta) = s.beta_rad;
  full(kRowBaro) = s.baro_altitude_m;
  full.segment<3>(kRowGpsNorth) = s.gps_position_m;
  full.segment<3>(kRowGpsVelNorth) = s.gps_velocity_mps;
  return select_rows(full, mask);
}

}  // namespace ocp::sim
