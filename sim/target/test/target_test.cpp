// Tests of the pursuit target: closed-form propagation and move-target commands, the range-
// bearing function against hand-computed geometry (including bearings across +-pi), its
// Jacobian against finite differences and AutoDiff, the angle wrap, and the sensor's schedule,
// noise statistics, bounded mode and determinism.
#include "sim/target/target.hpp"
#include "sim/target/target_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>
#include <numbers>

namespace ocp::sim {
namespace {

constexpr double kDt = 0.01;
constexpr double kDeg = std::numbers::pi / 180.0;

TargetState<double> state(double n, double e, double vn, double ve) {
  TargetState<double> x;
  x << n, e, vn, ve;
  return x;
}

TEST(TargetTrajectory, ConstantVelocityPropagationIsExact) {
  TargetParams p;
  p.initial_position_ne_m = Eigen::Vector2d(100.0, -200.0);
  p.initial_velocity_ne_mps = Eigen::Vector2d(9.0, 12.0);  // 15 m/s
  p.start_time_s = 2.0;
  p.altitude_m = 30.0;
  const TargetTrajectory traj(p);
  for (int k = 0; k <= 1000; ++k) {
    const double t = 2.0 + 0.37 * k;
    const TargetState<double> x = traj.state_at(t);
    EXPECT_EQ(x(kTargetNorth), 100.0 + 9.0 * (t - 2.0));
    EXPECT_EQ(x(kTargetEast), -200.0 + 12.0 * (t - 2.0));
    EXPECT_EQ(x(kTargetVelNorth), 9.0);
    EXPECT_EQ(x(kTargetVelEast), 12.0);
  }
  EXPECT_EQ(traj.position_neu_at(12.0), Eigen::Vector3d(190.0, -80.0, 30.0));
  // Before the start: the first segment extrapolated backwards.
  EXPECT_EQ(traj.state_at(0.0), state(82.0, -224.0, 9.0, 12.0));

  // The tracker's discrete model agrees: 1000 steps of dt from the start.
  TargetState<double> x = traj.state_at(2.0);
  for (int k = 0; k < 1000; ++k) x = constant_velocity_step(x, kDt);
  EXPECT_LT((x - traj.state_at(12.0)).norm(), 1e-9);
  const TargetState<double> y = traj.state_at(3.0);
  EXPECT_EQ(constant_velocity_transition(0.5) * y, constant_velocity_step(y, 0.5));
}

TEST(TargetTrajectory, VelocityCommandTakesEffectAtItsTimeAndKeepsPositionContinuous) {
  TargetParams p;  // from the origin at 15 m/s north
  p.commands.push_back(TargetCommand::velocity(10.0, Eigen::Vector2d(0.0, -15.0)));
  const TargetTrajectory traj(p);
  EXPECT_EQ(traj.segment_count(), 2u);
  EXPECT_EQ(traj.state_at(9.99), state(15.0 * 9.99, 0.0, 15.0, 0.0));
  EXPECT_EQ(traj.state_at(10.0), state(150.0, 0.0, 0.0, -15.0));  // right-continuous
  EXPECT_EQ(traj.state_at(14.0), state(150.0, -60.0, 0.0, -15.0));
}

TEST(TargetTrajectory, PositionCommandMovesTheTargetAndKeepsItsVelocity) {
  TargetParams p;
  p.commands.push_back(TargetCommand::position(5.0, Eigen::Vector2d(-40.0, 70.0)));
  const TargetTrajectory traj(p);
  EXPECT_EQ(traj.state_at(4.0), state(60.0, 0.0, 15.0, 0.0));
  EXPECT_EQ(traj.state_at(5.0), state(-40.0, 70.0, 15.0, 0.0));
  EXPECT_EQ(traj.state_at(7.0), state(-10.0, 70.0, 15.0, 0.0));
}

TEST(TargetTrajectory, CommandsAtTheSameTimeCombineAndRunTimeCommandsAppend) {
  TargetParams p;
  p.commands.push_back(TargetCommand::position(5.0, Eigen::Vector2d(0.0, 0.0)));
  p.commands.push_back(TargetCommand::velocity(5.0, Eigen::Vector2d(3.0, 4.0)));
  TargetTrajectory traj(p);
  EXPECT_EQ(traj.segment_count(), 2u);
  EXPECT_EQ(traj.state_at(7.0), state(6.0, 8.0, 3.0, 4.0));

  EXPECT_TRUE(traj.command(TargetCommand::velocity(9.0, Eigen::Vector2d(-1.0, 0.0))));
  EXPECT_EQ(traj.state_at(11.0), state(10.0, 16.0, -1.0, 0.0));
  // Rejected without effect: earlier than the latest segment, or not finite.
  EXPECT_FALSE(traj.command(TargetCommand::velocity(8.0, Eigen::Vector2d(1.0, 1.0))));
  EXPECT_FALSE(traj.command(TargetCommand::position(12.0, Eigen::Vector2d(std::nan(""), 0.0))));
  EXPECT_EQ(traj.segment_count(), 3u);
  EXPECT_EQ(traj.state_at(11.0), state(10.0, 16.0, -1.0, 0.0));
}

template <typename Fn>
void expect_invalid(Fn fn, const std::string& text) {
  try {
    fn();
    ADD_FAILURE() << "no exception; expected one mentioning " << text;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(TargetTrajectory, InvalidParametersThrowNamingTheField) {
  TargetParams p;
  p.commands.push_back(TargetCommand::velocity(5.0, Eigen::Vector2d(1.0, 0.0)));
  p.commands.push_back(TargetCommand::velocity(4.0, Eigen::Vector2d(1.0, 0.0)));
  expect_invalid([&] { TargetTrajectory t(p); }, "TargetParams.commands[1].time_s = 4");
  p = {};
  p.start_time_s = 1.0;
  p.commands.push_back(TargetCommand::velocity(0.5, Eigen::Vector2d(1.0, 0.0)));
  expect_invalid([&] { TargetTrajectory t(p); }, "TargetParams.commands[0].time_s = 0.5");
  p = {};
  p.initial_velocity_ne_mps(1) = INFINITY;
  expect_invalid([&] { TargetTrajectory t(p); }, "TargetParams.initial_velocity_ne_mps");
  p = {};
  p.commands.push_back(TargetCommand::position(1.0, Eigen::Vector2d(std::nan(""), 0.0)));
  expect_invalid([&] { TargetTrajectory t(p); }, "TargetParams.commands[0].position_ne_m");

  RangeBearingSensorParams s;
  s.rate_hz = 30.0;
  expect_invalid([&] { RangeBearingSensor r(s, kDt, 1); }, "RangeBearingSensorParams.rate_hz = 30");
  s = {};
  s.noise.sigma(kBearing) = -1.0;
  expect_invalid([&] { RangeBearingSensor r(s, kDt, 1); }, "RangeBearingSensorParams.noise.sigma");
}

TEST(RangeBearing, MatchesHandComputedGeometry) {
  struct Case {
    double tn, te, un, ue;  // target, UAV (north, east)
    double range, bearing;
  };
  const double r101 = std::sqrt(100.0 * 100.0 + 1.0);
  const std::vector<Case> cases = {
      {100.0, 0.0, 0.0, 0.0, 100.0, 0.0},                  // due north
      {0.0, 100.0, 0.0, 0.0, 100.0, std::numbers::pi / 2},              // due east
      {0.0, -100.0, 0.0, 0.0, 100.0, -std::numbers::pi / 2},            // due west
      {-100.0, 0.0, 0.0, 0.0, 100.0, std::numbers::pi},                 // due south: +pi, not -pi
      {-100.0, -0.0, 0.0, 0.0, 100.0, std::numbers::pi},                // a -0 east offset too
      {3.0, 4.0, 0.0, 0.0, 5.0, std::atan2(4.0, 3.0)},     // 3-4-5, 53.13 deg
      {13.0, 24.0, 10.0, 20.0, 5.0, std::atan2(4.0, 3.0)},  // the same, UAV offset
      {-90.0, 21.0, 10.0, 20.0, r101, std::numbers::pi - std::atan(0.01)},   // just east of south
      {-90.0, 19.0, 10.0, 20.0, r101, -std::numbers::pi + std::atan(0.01)},  // just west of south
      {-1.0, -1.0, 0.0, 0.0, std::sqrt(2.0), -3.0 * std::numbers::pi / 4},   // south-west
  };
  for (const Case& c : cases) {
    const RangeBearing<double> z =
        range_bearing(state(c.tn, c.te, 7.0, -3.0), Eigen::Vector2d(c.un, c.ue));
    EXPECT_NEAR(z(kRange), c.range, 1e-12) << c.tn << " " << c.te;
    EXPECT_NEAR(z(kBearing), c.bearing, 1e-12) << c.tn << " " << c.te;
    EXPECT_GT(z(kBearing), -std::numbers::pi);
    EXPECT_LE(z(kBearing), std::numbers::pi);
  }
}

TEST(RangeBearing, WrapAngleMapsIntoMinusPiExclusivePiInclusive) {
  EXPECT_EQ(wrap_angle(0.0), 0.0);
  EXPECT_EQ(wrap_angle(std::numbers::pi), std::numbers::pi);
  EXPECT_EQ(wrap_angle(-std::numbers::pi), std::numbers::pi);
  EXPECT_NEAR(wrap_angle(3.0 * std::numbers::pi), std::numbers::pi, 1e-15);
  EXPECT_GT(wrap_angle(3.0 * std::numbers::pi), -std::numbers::pi);
  EXPECT_NEAR(wrap_angle(2.0 * std::numbers::pi), 0.0, 1e-15);
  EXPECT_NEAR(wrap_angle(-1.5 * std::numbers::pi), 0.5 * std::numbers::pi, 1e-15);
  EXPECT_NEAR(wrap_angle(1.5 * std::numbers::pi), -0.5 * std::numbers::pi, 1e-15);
  EXPECT_NEAR(wrap_angle(std::numbers::pi + 1e-3), -std::numbers::pi + 1e-3, 1e-12);
  EXPECT_NEAR(wrap_angle(100.0), 100.0 - 32.0 * std::numbers::pi, 1e-12);
  EXPECT_TRUE(std::isnan(wrap_angle(std::nan(""))));
  EXPECT_TRUE(std::isnan(wrap_angle(INFINITY)));
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> uni(-1e4, 1e4);
  for (int i = 0; i < 100000; ++i) {
    const double a = uni(rng);
    const double w = wrap_angle(a);
    ASSERT_GT(w, -std::numbers::pi);
    ASSERT_LE(w, std::numbers::pi);
    ASSERT_NEAR(std::remainder(a - w, 2.0 * std::numbers::pi), 0.0, 1e-11);
  }
}

TEST(RangeBearing, JacobianMatchesCentralDifferencesAndAutoDiff) {
  using Ad = Eigen::AutoDiffScalar<Eigen::Vector4d>;
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> uni(-500.0, 500.0);
  for (int trial = 0; trial < 500; ++trial) {
    const TargetState<double> x = state(uni(rng), uni(rng), uni(rng) / 30, uni(rng) / 30);
    const Eigen::Vector2d uav(uni(rng), uni(rng));
    if ((x.head<2>() - uav).norm() < 1.0) continue;
    const Eigen::Matrix<double, 2, 4> h = range_bearing_jacobian(x, uav);
    Eigen::Matrix<double, 2, 4> fd;
    for (int j = 0; j < 4; ++j) {
      const double step = 1e-5;
      TargetState<double> xp = x, xm = x;
      xp(j) += step;
      xm(j) -= step;
      const Eigen::Vector2d d = range_bearing(xp, uav) - range_bearing(xm, uav);
      fd.col(j) = Eigen::Vector2d(d(0), wrap_angle(d(1))) / (2 * step);
    }
    ASSERT_LT((h - fd).cwiseAbs().maxCoeff(), 1e-7) << trial;

    TargetState<Ad> xa;
    for (int j = 0; j < 4; ++j) xa(j) = Ad(x(j), Eigen::Vector4d::Unit(j));
    const RangeBearing<Ad> za = range_bearing(xa, uav);
    ASSERT_LT(std::abs(za(kRange).value() - range_bearing(x, uav)(kRange)), 1e-12);
    for (int i = 0; i < 2; ++i) {
      ASSERT_LT((za(i).derivatives().transpose() - h.row(i)).cwiseAbs().maxCoeff(), 1e-12);
    }
    const Eigen::Matrix2d hu = range_bearing_jacobian_uav(x, uav);
    EXPECT_EQ(hu, Eigen::Matrix2d(-h.leftCols<2>()));
  }
}

TEST(RangeBearingSensor, ReportsAtItsRateWithItsLatency) {
  RangeBearingSensorParams p;
  p.noise = NoiseParams<2>{};  // exact, to see the delay
  p.rate_hz = 10.0;
  p.latency_s = 0.05;  // 5 steps
  RangeBearingSensor sensor(p, kDt, 4);
  TargetParams tp;  // north at 15 m/s from the origin
  const TargetTrajectory traj(tp);
  int count = 0;
  for (int k = 0; k < 1005; ++k) {  // 10 s of samples, the last reported 5 steps later
    const double t = k * kDt;
    const Eigen::Vector2d uav(-100.0, 0.0);
    const RangeBearingMeasurement m = sensor.step(t, traj.state_at(t), uav);
    EXPECT_EQ(m.valid, k >= 5 && (k - 5) % 10 == 0) << k;
    if (!m.valid) continue;
    ++count;
    const double truth_time = (k - 5) * kDt;
    EXPECT_EQ(m.time_s, truth_time);
    EXPECT_EQ(m.range_m, range_bearing(traj.state_at(truth_time), uav)(kRange));
    EXPECT_EQ(m.bearing_rad, 0.0);
  }
  EXPECT_EQ(count, 100);
}

TEST(RangeBearingSensor, NoiseHasThePapersSigmaAndBearingsStayWrapped) {
  RangeBearingSensorParams p;  // sigma_R = 1 m, sigma_theta = 1 deg
  p.rate_hz = 100.0;
  RangeBearingSensor sensor(p, kDt, 8);
  // The target due south of the UAV: noisy bearings fall on both sides of +-pi.
  const TargetState<double> x = state(-200.0, 0.0, 0.0, 0.0);
  const Eigen::Vector2d uav(0.0, 0.0);
  constexpr int kN = 100000;
  double sr = 0.0, sr2 = 0.0, sb = 0.0, sb2 = 0.0;
  int negative = 0;
  for (int k = 0; k < kN; ++k) {
    const RangeBearingMeasurement m = sensor.step(k * kDt, x, uav);
    ASSERT_TRUE(m.valid);
    ASSERT_GT(m.bearing_rad, -std::numbers::pi);
    ASSERT_LE(m.bearing_rad, std::numbers::pi);
    negative += m.bearing_rad < 0.0;
    const double er = m.range_m - 200.0;
    const double eb = wrap_angle(m.bearing_rad - std::numbers::pi);
    sr += er;
    sr2 += er * er;
    sb += eb;
    sb2 += eb * eb;
  }
  EXPECT_NEAR(sr / kN, 0.0, 5.0 * 1.0 / std::sqrt(kN));
  EXPECT_NEAR(std::sqrt(sr2 / kN), 1.0, 0.015);
  EXPECT_NEAR(sb / kN, 0.0, 5.0 * kDeg / std::sqrt(kN));
  EXPECT_NEAR(std::sqrt(sb2 / kN) / kDeg, 1.0, 0.015);
  EXPECT_NEAR(negative / static_cast<double>(kN), 0.5, 0.01);
}

TEST(RangeBearingSensor, BoundedNoiseStaysInsideTheStatedEllipsoid) {
  RangeBearingSensorParams p;
  p.rate_hz = 100.0;
  p.noise.bounded = true;  // default bound 4 diag(sigma^2)
  p.noise.bias = Eigen::Vector2d(0.5, 0.2 * kDeg);
  RangeBearingSensor sensor(p, kDt, 9);
  const Eigen::Matrix2d e = sensor.error_bound();
  ASSERT_FALSE(e.isZero(0.0));
  const Eigen::LLT<Eigen::Matrix2d> llt(e);
  const TargetState<double> x = state(-200.0, 0.0, 0.0, 0.0);  // across +-pi again
  double max_norm = 0.0;
  for (int k = 0; k < 100000; ++k) {
    const RangeBearingMeasurement m = sensor.step(k * kDt, x, Eigen::Vector2d::Zero());
    const Eigen::Vector2d err(m.range_m - 200.0, wrap_angle(m.bearing_rad - std::numbers::pi));
    const double n = std::sqrt(err.dot(llt.solve(err)));
    ASSERT_LE(n, 1.0) << k;
    max_norm = std::max(max_norm, n);
  }
  EXPECT_GT(max_norm, 0.9);
}

TEST(RangeBearingSensor, SameSeedIsBitIdenticalAndDifferentSeedsDiffer) {
  const RangeBearingSensorParams p;
  RangeBearingSensor a(p, kDt, 123), b(p, kDt, 123), c(p, kDt, 124);
  const TargetTrajectory traj{TargetParams{}};
  int differ = 0;
  for (int k = 0; k < 1000; ++k) {
    const double t = k * kDt;
    const Eigen::Vector2d uav(-300.0 + 25.0 * t, 50.0);
    const RangeBearingMeasurement ma = a.step(t, traj.state_at(t), uav);
    const RangeBearingMeasurement mb = b.step(t, traj.state_at(t), uav);
    const RangeBearingMeasurement mc = c.step(t, traj.state_at(t), uav);
    ASSERT_EQ(ma.valid, mb.valid);
    ASSERT_EQ(ma.range_m, mb.range_m);
    ASSERT_EQ(ma.bearing_rad, mb.bearing_rad);
    differ += ma.valid && ma.range_m != mc.range_m;
  }
  EXPECT_EQ(differ, 100);
}

}  // namespace
}  // namespace ocp::sim
