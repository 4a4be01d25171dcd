#include "components/aircraft_io/aircraft_io.hpp"

#include <ocp/time.hpp>

#include <cmath>
#include <cstddef>

namespace ocp::aircraft_io {

sim::SensorSample to_sample(const msg::SensorReport& r) {
  sim::SensorSample s;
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
  s.gps_time_s = r.gps_stamp_ns() >= 0 ? to_seconds(r.gps_stamp_ns()) : sim::SensorSample::kNaN;
  return s;
}

msg::SensorReport to_report(const sim::SensorSample& s, std::uint32_t valid_mask) {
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
  m.gps_stamp_ns(std::isfinite(s.gps_time_s)
                     ? static_cast<std::int64_t>(std::llround(s.gps_time_s * 1e9))
                     : -1);
  return m;
}

aircraft::InputVector<double> to_input(const msg::ControlSurfaces& c) {
  aircraft::InputVector<double> u;
  u << c.thrust_n(), c.elevator_rad(), c.aileron_rad(), c.rudder_rad(), c.flap_rad();
  return u;
}

msg::ControlSurfaces to_surfaces(const aircraft::InputVector<double>& u) {
  msg::ControlSurfaces s;
  s.thrust_n(u(aircraft::kThrust));
  s.elevator_rad(u(aircraft::kElevator));
  s.aileron_rad(u(aircraft::kAileron));
  s.rudder_rad(u(aircraft::kRudder));
  s.flap_rad(u(aircraft::kFlap));
  return s;
}

aircraft::StateVector<double> to_state(const msg::VehicleState& s) {
  aircraft::StateVector<double> x;
  x << s.airspeed_mps(), s.alpha_rad(), s.q_radps(), s.theta_rad(), s.p_radps(), s.phi_rad(),
      s.r_radps(), s.psi_rad(), s.beta_rad(), s.x_m(), s.y_m(), s.h_m();
  return x;
}

msg::VehicleState to_vehicle_state(const aircraft::StateVector<double>& x) {
  using namespace ocp::aircraft;
  msg::VehicleState s;
  s.airspeed_mps(x(kV));
  s.alpha_rad(x(kAlpha));
  s.q_radps(x(kQ));
  s.theta_rad(x(kTheta));
  s.p_radps(x(kP));
  s.phi_rad(x(kPhi));
  s.r_radps(x(kR));
  s.psi_rad(x(kPsi));
  s.beta_rad(x(kBeta));
  s.x_m(x(kX));
  s.y_m(x(kY));
  s.h_m(x(kH));
  return s;
}

std::vector<double> pack_lower(const Eigen::MatrixXd& lower) {
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(lower.rows() * (lower.rows() + 1) / 2));
  for (Eigen::Index i = 0; i < lower.rows(); ++i)
    for (Eigen::Index j = 0; j <= i; ++j) out.push_back(lower(i, j));
  return out;
}

}  // namespace ocp::aircraft_io
