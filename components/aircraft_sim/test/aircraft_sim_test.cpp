// The simulator core: its composition of model, wind, actuators and sensors.
#include "aircraft_sim.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace ocp::sim {
namespace {

using aircraft::InputVector;
using aircraft::StateVector;

AircraftSimParams calm_noise_free() {
  AircraftSimParams p;
  p.initial.altitude_m = 150.0;
  for (auto* n : {&p.sensors.gyro.noise, &p.sensors.accel.noise, &p.sensors.air_data.noise}) n->sigma.setZero();
  p.sensors.baro.noise.sigma.setZero();
  p.sensors.gps.position.sigma.setZero();
  p.sensors.gps.velocity.sigma.setZero();
  return p;
}

// In calm air with the trim command held and no noise, the simulator is the model's RK4 and
// the sensors read the truth.
TEST(AircraftSimulator, CalmAirTrimHeldMatchesTheModelAndSensorsReadTruth) {
  const AircraftSimParams p = calm_noise_free();
  AircraftSimulator sim(p, 1);
  StateVector<double> x = sim.trim().state;
  x(aircraft::kX) = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const StepResult r = sim.step(k * p.dt_s, sim.trim_input());
    ASSERT_EQ(r.status, kSimOk);
    EXPECT_EQ(r.truth, x) << "step " << k;
    EXPECT_EQ(r.sensors.gyro_radps(1), x(aircraft::kQ));
    x = aircraft::rk4_step(x, sim.trim_input(), Eigen::Vector3d::Zero().eval(), p.aircraft, p.dt_s);
  }
  EXPECT_NEAR(sim.state()(aircraft::kX), 25.0 * 10.0, 1e-6);
  EXPECT_NEAR(sim.state()(aircraft::kH), 150.0, 1e-6);
}

std::vector<StateVector<double>> fly(std::uint64_t seed, int steps) {
  AircraftSimParams p;
  p.wind.steady_speed_mps = 8.0;
  p.wind.steady_from_deg = 270.0;
  p.wind.turbulence_w20_mps = w20_mps(TurbulenceSeverity::kLight);
  AircraftSimulator sim(p, seed);
  std::vector<StateVector<double>> xs;
  for (int k = 0; k < steps; ++k) xs.push_back(sim.step(k * p.dt_s, sim.trim_input()).truth);
  return xs;
}

TEST(AircraftSimulator, SameSeedSameTrajectoryBitForBitOtherSeedOtherTurbulence) {
  const auto a = fly(7, 2000);
  const auto b = fly(7, 2000);
  const auto c = fly(8, 2000);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) ASSERT_EQ(a[k], b[k]) << "step " << k;
  double diff = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) diff = std::max(diff, (a[k] - c[k]).cwiseAbs().maxCoeff());
  EXPECT_GT(diff, 1e-3);
}

// The paper's 50 % aileron failure: the same aileron command gives half the roll acceleration.
// Measured over one step right after the command, from trim, relative to the trim response.
TEST(AircraftSimulator, HalfAileronEffectivenessHalvesTheRollAcceleration) {
  auto roll_accel = [](bool failed) {
    AircraftSimParams p = calm_noise_free();
    p.actuators.channels[aircraft::kAileron].rate_max_per_s = std::numeric_limits<double>::infinity();
    p.actuators.channels[aircraft::kAileron].lag_time_constant_s = 0.0;
    if (failed) p.failures.push_back({1.0, aircraft::kAileron, Failure::loss_of_effectiveness(0.5)});
    AircraftSimulator sim(p, 3);
    for (int k = 0; k < 100; ++k) sim.step(k * p.dt_s, sim.trim_input());
    InputVector<double> u = sim.trim_input();
    u(aircraft::kAileron) += 0.05;
    const double p0 = sim.state()(aircraft::kP);
    sim.step(1.0, u);
    return (sim.state()(aircraft::kP) - p0) / p.dt_s;
  };
  const double nominal = roll_accel(false);
  const double failed = roll_accel(true);
  ASSERT_GT(std::abs(nominal), 0.1);
  // Linear aerodynamics: half the deflection, half the moment; over one RK4 step the rate change
  // is proportional to it up to the O(dt) coupling through the changing state.
  EXPECT_NEAR(failed / nominal, 0.5, 0.01);
}

TEST(AircraftSimulator, CrashIsReportedAndTheStateStaysPut) {
  AircraftSimParams p = calm_noise_free();
  p.initial.altitude_m = 5.0;
  AircraftSimulator sim(p, 1);
  InputVector<double> u = sim.trim_input();
  u(aircraft::kElevator) -= 0.1;  // nose down
  u(aircraft::kThrust) = 0.0;
  std::uint32_t status = 0;
  double t = 0.0;
  for (int k = 0; k < 2000 && !(status & kSimCrashed); ++k, t += p.dt_s) status = sim.step(t, u).status;
  ASSERT_TRUE(status & kSimCrashed);
  const auto x = sim.state();
  EXPECT_TRUE(sim.step(t, u).status & kSimCrashed);
  EXPECT_EQ(sim.state(), x);
}

TEST(AircraftSimulator, BadParametersThrowNamingThem) {
  AircraftSimParams p;
  p.wind.steady_speed_mps = -1.0;
  EXPECT_THROW(AircraftSimulator(p, 1), std::invalid_argument);
  AircraftSimParams q;
  q.sensors.gps.rate_hz = 3.0;  // does not divide 100 Hz
  EXPECT_THROW(AircraftSimulator(q, 1), std::invalid_argument);
  AircraftSimParams r;
  r.aircraft.mass_kg = -2.0;
  EXPECT_THROW(AircraftSimulator(r, 1), std::invalid_argument);
}

TEST(AircraftSimulator, NonFiniteCommandKeepsTheLastAndIsFlagged) {
  AircraftSimParams p = calm_noise_free();
  AircraftSimulator sim(p, 1);
  InputVector<double> u = sim.trim_input();
  u(aircraft::kRudder) = std::nan("");
  const StepResult r = sim.step(0.0, u);
  EXPECT_TRUE(r.status & kSimInvalidCommand);
  EXPECT_TRUE(sim.state().allFinite());
}

}  // namespace
}  // namespace ocp::sim
