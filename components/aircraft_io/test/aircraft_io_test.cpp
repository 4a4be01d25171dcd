// The message conversions: every field lands where the model's index names say, and round trips
// are exact.
#include "components/aircraft_io/aircraft_io.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace ocp::aircraft_io {
namespace {

TEST(AircraftIo, ControlSurfacesAreTheInputOfEq33InTheModelsOrder) {
  msg::ControlSurfaces c;
  c.thrust_n(12.5);
  c.elevator_rad(0.01);
  c.aileron_rad(-0.02);
  c.rudder_rad(0.03);
  c.flap_rad(0.04);
  const aircraft::InputVector<double> u = to_input(c);
  EXPECT_EQ(u(aircraft::kThrust), 12.5);
  EXPECT_EQ(u(aircraft::kElevator), 0.01);
  EXPECT_EQ(u(aircraft::kAileron), -0.02);
  EXPECT_EQ(u(aircraft::kRudder), 0.03);
  EXPECT_EQ(u(aircraft::kFlap), 0.04);
  EXPECT_EQ(to_input(to_surfaces(u)), u);
}

TEST(AircraftIo, VehicleStateIsTheStateOfEq32InTheModelsOrder) {
  msg::VehicleState s;
  s.airspeed_mps(25.0);
  s.alpha_rad(0.05);
  s.q_radps(0.1);
  s.theta_rad(0.06);
  s.p_radps(0.2);
  s.phi_rad(0.3);
  s.r_radps(0.4);
  s.psi_rad(1.5);
  s.beta_rad(0.01);
  s.x_m(100.0);
  s.y_m(-50.0);
  s.h_m(120.0);
  const aircraft::StateVector<double> x = to_state(s);
  EXPECT_EQ(x(aircraft::kV), 25.0);
  EXPECT_EQ(x(aircraft::kAlpha), 0.05);
  EXPECT_EQ(x(aircraft::kQ), 0.1);
  EXPECT_EQ(x(aircraft::kTheta), 0.06);
  EXPECT_EQ(x(aircraft::kP), 0.2);
  EXPECT_EQ(x(aircraft::kPhi), 0.3);
  EXPECT_EQ(x(aircraft::kR), 0.4);
  EXPECT_EQ(x(aircraft::kPsi), 1.5);
  EXPECT_EQ(x(aircraft::kBeta), 0.01);
  EXPECT_EQ(x(aircraft::kX), 100.0);
  EXPECT_EQ(x(aircraft::kY), -50.0);
  EXPECT_EQ(x(aircraft::kH), 120.0);
  EXPECT_EQ(to_state(to_vehicle_state(x)), x);
}

TEST(AircraftIo, SensorSamplesRoundTripThroughTheReportWithTheFixTime) {
  sim::SensorSample s;
  s.time_s = 0.0;
  s.valid_mask = sim::kSensorGyro | sim::kSensorGps;
  s.gyro_radps << 0.1, 0.2, 0.3;
  s.accel_mps2 << 1, 2, 3;
  s.gps_position_m << 10, 20, 30;
  s.gps_velocity_mps << 4, 5, 6;
  s.attitude_rad << 0.01, 0.02, 0.03;
  s.airspeed_mps = 24.0;
  s.alpha_rad = 0.04;
  s.beta_rad = -0.01;
  s.baro_altitude_m = 101.0;
  s.gps_time_s = 1.25;
  const msg::SensorReport r = to_report(s, s.valid_mask);
  EXPECT_EQ(r.gps_stamp_ns(), 1'250'000'000);
  const sim::SensorSample back = to_sample(r);
  EXPECT_EQ(back.valid_mask, s.valid_mask);
  EXPECT_EQ(back.gyro_radps, s.gyro_radps);
  EXPECT_EQ(back.accel_mps2, s.accel_mps2);
  EXPECT_EQ(back.gps_position_m, s.gps_position_m);
  EXPECT_EQ(back.gps_velocity_mps, s.gps_velocity_mps);
  EXPECT_EQ(back.attitude_rad, s.attitude_rad);
  EXPECT_EQ(back.airspeed_mps, 24.0);
  EXPECT_EQ(back.baro_altitude_m, 101.0);
  EXPECT_EQ(back.gps_time_s, 1.25);
  s.gps_time_s = sim::SensorSample::kNaN;  // no fix yet
  EXPECT_EQ(to_report(s, 0).gps_stamp_ns(), -1);
  EXPECT_TRUE(std::isnan(to_sample(to_report(s, 0)).gps_time_s));
}

TEST(AircraftIo, PackLowerListsTheLowerTriangleRowByRow) {
  Eigen::MatrixXd l(3, 3);
  l << 1, 0, 0, 2, 3, 0, 4, 5, 6;
  EXPECT_EQ(pack_lower(l), (std::vector<double>{1, 2, 3, 4, 5, 6}));
}

}  // namespace
}  // namespace ocp::aircraft_io
