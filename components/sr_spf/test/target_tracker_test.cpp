// Tests of the target tracker (target_tracker.hpp) against sim/target's TargetTrajectory and
// RangeBearingSensor (the simulator's own target and sensor): NEES consistency over 50 seeds
// with a target that moves by the tracker's own model, the paper's constant-velocity pursuit
// geometry (position error RMS after convergence, the paper reported sigma ~ 10 m), and a target
// crossing due south of the UAV (bearings across +-pi) against the same run rotated by 180 deg.
#include "target_tracker.hpp"

#include "chi_square.hpp"
#include "sim/target/target.hpp"
#include "sim/target/target_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <vector>
#include <numbers>

namespace ocp::spf {
namespace {

constexpr double kDt = 0.1;  // 10 Hz, the paper's rate
constexpr double kDeg = std::numbers::pi / 180.0;

std::optional<TargetMeasurement> to_measurement(const sim::RangeBearingMeasurement& z,
                                                const Eigen::Vector2d& uav) {
  if (!z.valid) return std::nullopt;
  TargetMeasurement m;
  m.range_m = z.range_m;
  m.bearing_rad = z.bearing_rad;
  m.uav_position_ne_m = uav;
  return m;
}

double nees(const TargetTracker& t, const sim::TargetState<double>& truth) {
  const Eigen::Vector4d e = truth - t.state();
  return e.dot(t.covariance().ldlt().solve(e));
}

// A UAV orbiting (0, 0) at radius 300 m and 25 m/s.
Eigen::Vector2d orbit_uav(double t) {
  const double w = 25.0 / 300.0;
  return Eigen::Vector2d(300.0 * std::cos(w * t), 300.0 * std::sin(w * t));
}

TEST(TargetTracker, RejectsBadParameters) {
  TargetTrackerParams p;
  p.sigma_range_m = -1.0;
  EXPECT_THROW(TargetTracker{p}, std::invalid_argument);
  p = TargetTrackerParams{};
  p.accel_sigma_mps2 = std::nan("");
  try {
    TargetTracker t(p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("accel_sigma_mps2"), std::string::npos) << e.what();
  }
  p = TargetTrackerParams{};
  p.reject_inflation = 0.0;
  EXPECT_THROW(TargetTracker{p}, std::invalid_argument);
}

TEST(TargetTracker, FirstMeasurementInitializesFromRangeAndBearing) {
  TargetTracker t;
  EXPECT_FALSE(t.step(kDt, std::nullopt).predicted);
  EXPECT_FALSE(t.initialized());
  TargetMeasurement m;
  m.range_m = 500.0;
  m.bearing_rad = 30.0 * kDeg;
  m.uav_position_ne_m = Eigen::Vector2d(10.0, -20.0);
  const StepReport r = t.step(kDt, m);
  EXPECT_TRUE(t.initialized());
  EXPECT_NE(r.message.find("initialized"), std::string::npos);
  EXPECT_NEAR(t.state()(sim::kTargetNorth), 10.0 + 500.0 * std::cos(30.0 * kDeg), 1e-9);
  EXPECT_NEAR(t.state()(sim::kTargetEast), -20.0 + 500.0 * std::sin(30.0 * kDeg), 1e-9);
  EXPECT_EQ(t.state().tail<2>(), Eigen::Vector2d::Zero());
  // Along the line of sight sigma_R, across it sqrt(R^2 + sigma_R^2) sigma_theta.
  const Eigen::Matrix4d P = t.covariance();
  const Eigen::Vector2d along(std::cos(30.0 * kDeg), std::sin(30.0 * kDeg));
  const Eigen::Vector2d across(-along(1), along(0));
  EXPECT_NEAR(along.dot(P.topLeftCorner<2, 2>() * along), 1.0, 1e-9);
  EXPECT_NEAR(across.dot(P.topLeftCorner<2, 2>() * across),
              (500.0 * 500.0 + 1.0) * kDeg * kDeg, 1e-9);
  EXPECT_NEAR(P(2, 2), 400.0, 1e-9);
  EXPECT_NEAR(P(3, 3), 400.0, 1e-9);
  // Positive definite even at zero range.
  m.range_m = 0.0;
  const auto [x0, S0] = TargetTracker::initial_estimate(TargetTrackerParams{}, m);
  EXPECT_GT(S0.diagonal().minCoeff(), 0.0);
}

TEST(TargetTracker, RejectsBadInputsWithoutThrowing) {
  TargetTracker t;
  TargetMeasurement m;
  m.range_m = 200.0;
  m.bearing_rad = 1.0;
  t.step(kDt, m);
  const Eigen::Vector4d x = t.state();
  EXPECT_TRUE(t.step(-1.0, m).invalid_input);
  EXPECT_TRUE(t.step(std::nan(""), std::nullopt).invalid_input);
  EXPECT_EQ(t.state(), x);
  m.bearing_rad = std::nan("");
  const StepReport r = t.step(kDt, m);
  EXPECT_TRUE(r.recovered);
  EXPECT_TRUE(r.predicted);  // the measurement was rejected, the prediction done
  EXPECT_FALSE(r.updated);
  t.reset();
  EXPECT_FALSE(t.initialized());
  EXPECT_EQ(t.state(), Eigen::Vector4d::Zero());
  m.bearing_rad = 1.0;
  t.step(kDt, m);
  EXPECT_TRUE(t.initialized());
  EXPECT_NEAR(t.state()(sim::kTargetNorth), 200.0 * std::cos(1.0), 1e-9);
}

// The origin's covariance enters the measurement noise as J C J^T with J = d[R, theta]/d origin:
// checked against central differences of sim/target's range_bearing (the model the tracker uses).
TEST(TargetTracker, OriginCovarianceInflatesTheNoiseByItsProjectionOntoTheMeasurement) {
  const TargetTrackerParams p;
  const sim::TargetState<double> target(120.0, -340.0, 0.0, 0.0);
  const Eigen::Vector2d uav(15.0, 20.0);
  Eigen::Matrix2d C;
  C << 2.25, 0.4, 0.4, 1.1;
  Eigen::Matrix2d J;
  for (int j = 0; j < 2; ++j) {
    const Eigen::Vector2d h = 1e-4 * Eigen::Vector2d::Unit(j);
    const sim::RangeBearing<double> a = sim::range_bearing(target, sim::PositionNe<double>(uav + h));
    const sim::RangeBearing<double> b = sim::range_bearing(target, sim::PositionNe<double>(uav - h));
    J(0, j) = (a(sim::kRange) - b(sim::kRange)) / 2e-4;
    J(1, j) = sim::wrap_angle(a(sim::kBearing) - b(sim::kBearing)) / 2e-4;
  }
  const sim::RangeBearing<double> z = sim::range_bearing(target, sim::PositionNe<double>(uav));
  const Eigen::Matrix2d L = TargetTracker::measurement_sqrt_noise(p, z(sim::kRange), z(sim::kBearing), C);
  Eigen::Matrix2d want = J * C * J.transpose();
  want(0, 0) += p.sigma_range_m * p.sigma_range_m;
  want(1, 1) += p.sigma_bearing_rad * p.sigma_bearing_rad;
  const Eigen::Matrix2d got = L * L.transpose();
  EXPECT_NEAR(got(0, 0), want(0, 0), 1e-8);
  EXPECT_NEAR(got(1, 0), want(1, 0), 1e-10);
  EXPECT_NEAR(got(1, 1), want(1, 1), 1e-12);
  EXPECT_EQ(L(0, 1), 0.0);  // lower triangular
  // No origin covariance: the configured noise alone.
  const Eigen::Matrix2d L0 = TargetTracker::measurement_sqrt_noise(p, z(sim::kRange), z(sim::kBearing), Eigen::Matrix2d::Zero());
  EXPECT_DOUBLE_EQ(L0(0, 0), p.sigma_range_m);
  EXPECT_DOUBLE_EQ(L0(1, 1), p.sigma_bearing_rad);
}

// How the measurements' origin is given to the tracker in the maneuvering runs.
enum class Origin {
  kExact,      // the UAV's true position (no origin covariance)
  kGpsStates,  // a GPS fix (4 Hz, sigma 1.5 m per axis, white per fix) extrapolated with a
               // velocity of error 0.1 m/s per axis, its covariances given; origin_states on
  kGpsWhite,   // the same fixes, origin_states off (the fix's error taken as white)
};

struct ManeuveringRuns {
  std::vector<double> nees_sum;  // per step, summed over the runs
  double nis_total = 0.0, nis_dof = 0.0;
  double lo = 0.0, hi = 0.0;     // 95 % bounds of the per-step mean NEES
  int inside = 0;
  double mean = 0.0;
};

// Truth moving by the tracker's own model (white acceleration, sigma_a per axis, constant over
// each 0.1 s step; TargetTrajectory commands set position and velocity at every step), initial
// velocity drawn from the tracker's prior, measured from a UAV orbiting at 300 m: 50 runs x 60 s.
// (void with an out parameter: ASSERT_* returns from it.)
void run_maneuvering(Origin origin, ManeuveringRuns& out) {
  constexpr int kRuns = 50;
  constexpr int kSteps = 600;  // 60 s
  TargetTrackerParams params;  // defaults: sigma_a = 0.5 m/s^2, sigma_v0 = 20 m/s
  params.origin_states = origin != Origin::kGpsWhite;
  constexpr double kFixSigmaM = 1.5, kFixVelocitySigmaMps = 0.1, kFixPeriodS = 0.25;
  // Seeds kSeedBase + run (README, "Tests": how often 95 % bounds fail by chance).
  constexpr int kSeedBase = 100;
  out = ManeuveringRuns{};
  out.nees_sum.assign(kSteps, 0.0);
  for (int run = 0; run < kRuns; ++run) {
    sim::NoiseRng rng(kSeedBase + run);
    sim::NoiseRng gps(5000 + kSeedBase + run);
    sim::TargetParams tp;
    tp.initial_position_ne_m = Eigen::Vector2d(600.0, -200.0);
    tp.initial_velocity_ne_mps = params.initial_velocity_sigma_mps *
                                 Eigen::Vector2d(rng.normal(), rng.normal());
    sim::TargetTrajectory traj(tp);
    sim::RangeBearingSensor sensor(sim::RangeBearingSensorParams{}, kDt, 9000 + kSeedBase + run);
    TargetTracker tracker(params);
    sim::TargetState<double> truth = traj.state_at(0.0);
    Eigen::Vector2d fix_position = Eigen::Vector2d::Zero(), fix_velocity = Eigen::Vector2d::Zero();
    double fix_time = -1.0;
    std::int64_t fix_id = 0;
    int k_measured = -1;
    for (int k = 0; k < kSteps; ++k) {
      const double t = k * kDt;
      truth = traj.state_at(t);
      const Eigen::Vector2d uav = orbit_uav(t);
      auto m = to_measurement(sensor.step(t, truth, uav), uav);
      ASSERT_TRUE(m.has_value()) << "run " << run;
      if (origin != Origin::kExact) {
        if (fix_time < 0.0 || t >= fix_time + kFixPeriodS - 1e-9) {  // a new fix
          const Eigen::Vector2d v_true = (orbit_uav(t + 1e-3) - orbit_uav(t - 1e-3)) / 2e-3;
          fix_position = uav + kFixSigmaM * Eigen::Vector2d(gps.normal(), gps.normal());
          fix_velocity = v_true + kFixVelocitySigmaMps * Eigen::Vector2d(gps.normal(), gps.normal());
          fix_time = t;
          ++fix_id;
        }
        const double tau = t - fix_time;
        m->uav_position_ne_m = fix_position + tau * fix_velocity;
        m->origin_fix_covariance_m2 = kFixSigmaM * kFixSigmaM * Eigen::Matrix2d::Identity();
        // The velocity's error over tau, and the orbit's 2.1 m/s^2 the extrapolation misses.
        const double sv = kFixVelocitySigmaMps * tau, sa = 0.5 * 2.1 * tau * tau;
        m->origin_white_covariance_m2 = (sv * sv + sa * sa) * Eigen::Matrix2d::Identity();
        m->origin_fix_id = fix_id;
      }
      const StepReport r = tracker.step(kDt, m);
      ASSERT_FALSE(r.recovered) << r.message;
      if (r.updated) {
        out.nis_total += r.nis;
        out.nis_dof += r.innovation_dim;
      }
      if (k_measured < 0) k_measured = k;
      out.nees_sum[static_cast<std::size_t>(k)] += nees(tracker, truth);
      // The next step's truth: a constant acceleration over the step.
      const Eigen::Vector2d a = params.accel_sigma_mps2 * Eigen::Vector2d(rng.normal(), rng.normal());
      sim::TargetCommand c;
      c.time_s = (k + 1) * kDt;  // exactly the next step's t (t + kDt may differ by an ulp)
      c.set_position = true;
      c.position_ne_m = truth.head<2>() + kDt * truth.tail<2>() + 0.5 * kDt * kDt * a;
      c.set_velocity = true;
      c.velocity_ne_mps = truth.tail<2>() + kDt * a;
      ASSERT_TRUE(traj.command(c));
    }
    EXPECT_EQ(tracker.origin_estimated(), origin == Origin::kGpsStates);
    EXPECT_EQ(k_measured, 0);
  }
  out.lo = test::chi_square_quantile(0.025, 4.0 * kRuns) / kRuns;
  out.hi = test::chi_square_quantile(0.975, 4.0 * kRuns) / kRuns;
  for (int k = 0; k < kSteps; ++k) {
    const double avg = out.nees_sum[static_cast<std::size_t>(k)] / kRuns;
    out.mean += avg / kSteps;
    if (avg >= out.lo && avg <= out.hi) ++out.inside;
  }
}

// The maneuvering runs with the exact origin: the NEES must be chi-square(4).
TEST(TargetTracker, NeesIsConsistentOverFiftySeedsWithAManeuveringTarget) {
  ManeuveringRuns r;
  run_maneuvering(Origin::kExact, r);
  ASSERT_FALSE(r.nees_sum.empty());
  const auto steps = static_cast<double>(r.nees_sum.size());
  EXPECT_GE(r.inside, 0.85 * steps);
  EXPECT_GT(r.mean, r.lo);
  EXPECT_LT(r.mean, r.hi);
  const double nis_lo = test::chi_square_quantile(0.025, r.nis_dof);
  const double nis_hi = test::chi_square_quantile(0.975, r.nis_dof);
  EXPECT_GT(r.nis_total, nis_lo);
  EXPECT_LT(r.nis_total, nis_hi);
  std::printf("maneuvering target, 50 seeds x 60 s: mean NEES %.3f (per-step 95%% bounds [%.3f, "
              "%.3f], %d/%.0f steps inside); NIS per row %.4f (bounds [%.4f, %.4f])\n",
              r.mean, r.lo, r.hi, r.inside, steps, r.nis_total / r.nis_dof, nis_lo / r.nis_dof,
              nis_hi / r.nis_dof);
}

// The same runs measured from the payload's navigation: 4 Hz GPS fixes with 1.5 m of white error
// per fix, extrapolated between fixes. With the fix's error estimated (origin_states, the
// default) the NEES stays chi-square(4); taken as white measurement noise instead, the three
// measurements of one fix count as independent and the tracker is over-confident.
TEST(TargetTracker, NeesStaysConsistentWhenTheOriginIsANoisyGpsFix) {
  ManeuveringRuns states, white;
  run_maneuvering(Origin::kGpsStates, states);
  run_maneuvering(Origin::kGpsWhite, white);
  ASSERT_FALSE(states.nees_sum.empty());
  const auto steps = static_cast<double>(states.nees_sum.size());
  std::printf("GPS origin, 50 seeds x 60 s: mean NEES %.3f with the fix's error estimated (%d/%.0f "
              "steps inside [%.3f, %.3f]), %.3f with it taken as white (%d/%.0f inside)\n",
              states.mean, states.inside, steps, states.lo, states.hi, white.mean, white.inside, steps);
  EXPECT_GE(states.inside, 0.85 * steps);
  EXPECT_GT(states.mean, states.lo);
  EXPECT_LT(states.mean, states.hi);
  EXPECT_GT(white.mean, states.hi);  // over-confident
}

// The paper's geometry: a 15 m/s constant-velocity target, the UAV (25 m/s) flying nearly
// opposite to it, passing it at 80 m; 60 s at 10 Hz. The truth has no acceleration while the
// tracker allows sigma_a = 0.5 m/s^2, so its covariance is conservative: NEES below the upper
// bound. The position error RMS after convergence (t >= 10 s) is reported and must not be worse
// than the paper's sigma ~ 10 m.
TEST(TargetTracker, TracksTheConstantVelocityPursuitTargetWithinThePapersError) {
  constexpr int kRuns = 50;
  constexpr int kSteps = 600;
  double sq_error = 0.0;
  int count = 0;
  double nees_total = 0.0;
  double max_error = 0.0;
  for (int run = 0; run < kRuns; ++run) {
    sim::TargetParams tp;
    tp.initial_position_ne_m = Eigen::Vector2d(1200.0, 80.0);
    tp.initial_velocity_ne_mps = Eigen::Vector2d(-15.0 * std::cos(0.1), 15.0 * std::sin(0.1));
    const sim::TargetTrajectory traj(tp);
    sim::RangeBearingSensor sensor(sim::RangeBearingSensorParams{}, kDt, 77 + run);
    TargetTracker tracker;
    for (int k = 0; k < kSteps; ++k) {
      const double t = k * kDt;
      const sim::TargetState<double> truth = traj.state_at(t);
      const Eigen::Vector2d uav(25.0 * t, 0.0);
      const StepReport r = tracker.step(kDt, to_measurement(sensor.step(t, truth, uav), uav));
      ASSERT_FALSE(r.recovered) << r.message;
      if (t >= 10.0) {
        const double e2 = (truth.head<2>() - tracker.state().head<2>()).squaredNorm();
        sq_error += e2;
        max_error = std::max(max_error, std::sqrt(e2));
        nees_total += nees(tracker, truth);
        ++count;
      }
    }
  }
  const double rms = std::sqrt(sq_error / count);
  const double mean_nees = nees_total / count;
  std::printf("constant-velocity pursuit, %d seeds: position error RMS %.3f m (max %.2f m) for "
              "t >= 10 s; mean NEES %.3f (conservative: sigma_a = 0.5 m/s^2 vs none)\n",
              kRuns, rms, max_error, mean_nees);
  EXPECT_LT(rms, 10.0);
  EXPECT_LT(mean_nees, test::chi_square_quantile(0.975, 4.0 * kRuns) / kRuns);
}

// A target crossing due south of the UAV: the bearing passes +-pi. The same run rotated by
// 180 deg (target crossing due north, bearings through 0) must give the rotated estimate.
TEST(TargetTracker, BearingWrapAroundDueSouthMatchesTheRotatedRun) {
  auto run = [](double sign, std::vector<Eigen::Vector4d>& estimates,
                std::vector<sim::TargetState<double>>& truths, std::vector<double>& bearings) {
    sim::TargetParams tp;
    tp.initial_position_ne_m = sign * Eigen::Vector2d(-250.0, -300.0);
    tp.initial_velocity_ne_mps = sign * Eigen::Vector2d(0.0, 15.0);
    const sim::TargetTrajectory traj(tp);
    sim::RangeBearingSensor sensor(sim::RangeBearingSensorParams{}, kDt, 4242);
    TargetTracker tracker;
    for (int k = 0; k < 400; ++k) {  // 40 s: crosses due south at t = 20 s
      const double t = k * kDt;
      const sim::TargetState<double> truth = traj.state_at(t);
      const Eigen::Vector2d uav = sign * Eigen::Vector2d(0.0, 2.0 * t);  // slow, eastward
      const sim::RangeBearingMeasurement z = sensor.step(t, truth, uav);
      const StepReport r = tracker.step(kDt, to_measurement(z, uav));
      ASSERT_FALSE(r.recovered) << r.message;
      estimates.push_back(tracker.state());
      truths.push_back(truth);
      bearings.push_back(z.bearing_rad);
    }
  };
  std::vector<Eigen::Vector4d> south, north;
  std::vector<sim::TargetState<double>> truth_s, truth_n;
  std::vector<double> bearing_s, bearing_n;
  run(1.0, south, truth_s, bearing_s);
  run(-1.0, north, truth_n, bearing_n);
  // The southern run's bearings did cross +-pi (both signs near pi).
  int near_plus_pi = 0;
  int near_minus_pi = 0;
  for (double b : bearing_s) {
    if (b > 170.0 * kDeg) ++near_plus_pi;
    if (b < -170.0 * kDeg) ++near_minus_pi;
  }
  EXPECT_GT(near_plus_pi, 20);
  EXPECT_GT(near_minus_pi, 20);
  double max_diff = 0.0;
  double max_error = 0.0;
  for (std::size_t k = 0; k < south.size(); ++k) {
    max_diff = std::max(max_diff, (south[k] + north[k]).cwiseAbs().maxCoeff());
    if (k >= 100) max_error = std::max(max_error, (south[k].head<2>() - truth_s[k].head<2>()).norm());
  }
  std::printf("due-south crossing: max |south + rotated north| %.3g, max position error %.3f m "
              "(t >= 10 s)\n", max_diff, max_error);
  EXPECT_LT(max_diff, 1e-6);
  EXPECT_LT(max_error, 10.0);
}

}  // namespace
}  // namespace ocp::spf
