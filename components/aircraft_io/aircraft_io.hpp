// What several component adapters share about the aircraft: conversions between the vehicle
// messages (idl/vehicle.idl, idl/estimation.idl) and the simulator libraries' types
// (sim/aircraft, sim/sensors), field by field (the names match). Adapter-side: it includes the
// generated message types; the cores never see messages.
#pragma once

#include "sim/aircraft/aircraft_model.hpp"
#include "sim/sensors/sensor_suite.hpp"

#include <ocp/msg/vehicle_traits.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace ocp::aircraft_io {

/// The report's fields as a SensorSample stamped with the report's time (gps_time_s from
/// gps_stamp_ns; NaN when the report has had no fix).
sim::SensorSample to_sample(const msg::SensorReport& r);

/// The sample as a report with `valid_mask` (the header is stamped on publication).
msg::SensorReport to_report(const sim::SensorSample& s, std::uint32_t valid_mask);

/// Thrust and surfaces as the model's input u (eq. 33: T, delta_e, delta_a, delta_r, delta_f).
aircraft::InputVector<double> to_input(const msg::ControlSurfaces& c);
msg::ControlSurfaces to_surfaces(const aircraft::InputVector<double>& u);

/// The 12 states of eq. (32) in the model's order (aircraft::StateIndex), and back.
aircraft::StateVector<double> to_state(const msg::VehicleState& s);
msg::VehicleState to_vehicle_state(const aircraft::StateVector<double>& x);

/// A lower-triangular matrix packed row by row (the square roots in idl/estimation.idl).
std::vector<double> pack_lower(const Eigen::MatrixXd& lower);

}  // namespace ocp::aircraft_io
