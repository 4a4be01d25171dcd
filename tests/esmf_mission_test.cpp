// The SR-ESMF component on the way-point flight (deployments/esmf_waypoint_flight.yaml), in this
// process (lockstep, real Fast DDS): the SR-ESMF's guarantee through the component, with the
// simulator's bounded-noise sensors at their default sigmas.
//
// Seeds: OCP_ESMF_MISSION_SEEDS (default 6; the 50: OCP_ESMF_MISSION_SEEDS=50).
#include "../ocp_core/test/test_util.hpp"

#include "components/sr_esmf/ellipsoid.hpp"
#include "sim/aircraft/aircraft_model.hpp"

#include <array>
#include <ocp/msg/estimation_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <string>
#include <vector>

namespace ocp::test {
namespace {

const std::string kMission = std::string(OCP_SOURCE_DIR) + "/deployments/esmf_waypoint_flight.yaml";
const std::string kGusty = std::string(OCP_SOURCE_DIR) + "/deployments/esmf_gusty_flight.yaml";
constexpr double kDeg = 180.0 / std::numbers::pi;

using namespace ocp::aircraft;  // StateIndex: the state order of kModelAircraft (eq. 32)

using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

Vec12 truth_of(const msg::VehicleState& s) {
  Vec12 x;
  x(kV) = s.airspeed_mps(), x(kAlpha) = s.alpha_rad(), x(kQ) = s.q_radps(), x(kTheta) = s.theta_rad();
  x(kP) = s.p_radps(), x(kPhi) = s.phi_rad(), x(kR) = s.r_radps(), x(kPsi) = s.psi_rad();
  x(kBeta) = s.beta_rad(), x(kX) = s.x_m(), x(kY) = s.y_m(), x(kH) = s.h_m();
  return x;
}

struct MissionStats {
  int sets = 0;
  int checks = 0;
  int inside = 0;
  int invalid = 0;
  int disjoint = 0;
  double worst = 0.0;  // largest (x - c)^T Sigma^-1 (x - c)
  double first_disjoint_s = -1.0, last_disjoint_s = -1.0;
  int checks_after_35 = 0, inside_after_35 = 0;
  int suspect = 0;                      // sets flagged kSetSuspect
  double first_suspect_s = -1.0, last_suspect_s = -1.0;
  Eigen::Vector3d position_axes = Eigen::Vector3d::Zero();
  Eigen::Vector3d attitude_axes = Eigen::Vector3d::Zero();
  Vec12 mean_axes = Vec12::Zero();      // each state's projected semi-axis, mean over the sets
  Vec12 min_axes = Vec12::Constant(1e300);
  int unflagged = 0, unflagged_inside = 0;
  double worst_unflagged = 0.0;
  double worst_reestablish_s = 0.0;     // from a breakdown to the next re-established set
  int breakdowns_not_reestablished = 0;
  std::map<std::string, std::int64_t> counters;  // the filter's health counters, last report
};

std::int64_t counter(const MissionStats& st, const std::string& name) {
  const auto it = st.counters.find(name);
  return it == st.counters.end() ? -1 : it->second;
}

MissionStats fly(int seed, int domain, const std::vector<std::string>& extra = {},
                 const std::string& mission = kMission) {
  std::vector<std::string> sets{"seed=" + std::to_string(seed)};
  sets.insert(sets.end(), extra.begin(), extra.end());
  const RunResult r = run_deployment(mission, domain, sets, "esmf_" + std::to_string(seed) + ".txt");
  std::map<std::int64_t, Vec12> truth;
  std::vector<msg::EllipsoidalSet> out;
  MissionStats st;
  st.counters = r.counters.count("esmf") ? r.counters.at("esmf") : std::map<std::string, std::int64_t>{};
  for (const auto& l : r.trace) {
    if (l.topic == "/sim/state") {
      const auto s = decode<msg::VehicleState>(l);
      truth[s.header().stamp_ns()] = truth_of(s);
    } else if (l.topic == "/esmf/set") {
      out.push_back(decode<msg::EllipsoidalSet>(l));
    }
  }
  int averaged = 0;
  double pending_breakdown_s = -1.0;
  for (const auto& m : out) {
    const double t = to_seconds(m.state_time_ns());
    if ((m.status() & msg::kSetReestablished) && pending_breakdown_s >= 0.0) {
      st.worst_reestablish_s = std::max(st.worst_reestablish_s, t - pending_breakdown_s);
      pending_breakdown_s = -1.0;
    }
    if ((m.status() & msg::kSetDisjoint) && pending_breakdown_s < 0.0) pending_breakdown_s = t;
    ++st.sets;
    if (m.status() & msg::kSetInvalid) {
      ++st.invalid;
      continue;
    }
    if (m.status() & msg::kSetSuspect) {
      ++st.suspect;
      if (st.first_suspect_s < 0.0) st.first_suspect_s = to_seconds(m.state_time_ns());
      st.last_suspect_s = to_seconds(m.state_time_ns());
    }
    if (m.status() & msg::kSetDisjoint) {
      ++st.disjoint;
      if (st.first_disjoint_s < 0.0) st.first_disjoint_s = to_seconds(m.state_time_ns());
      st.last_disjoint_s = to_seconds(m.state_time_ns());
    }
    EXPECT_EQ(m.dim(), 12);
    EXPECT_EQ(m.model(), msg::kModelAircraft);
    Vec12 c;
    for (int i = 0; i < 12; ++i) c(i) = m.center()[static_cast<std::size_t>(i)];
    Mat12 L = Mat12::Zero();
    std::size_t k = 0;
    for (int i = 0; i < 12; ++i)
      for (int j = 0; j <= i; ++j) L(i, j) = m.sqrt_shape()[k++];
    const auto it = truth.find(m.state_time_ns());
    if (it == truth.end()) continue;
    Vec12 e = it->second - c;
    // The heading is an angle: the set holds psi up to whole turns.
    e(kPsi) -= 2.0 * std::numbers::pi * std::round(e(kPsi) / (2.0 * std::numbers::pi));
    const double q = L.triangularView<Eigen::Lower>().solve(e).squaredNorm();
    ++st.checks;
    if (q <= 1.0 + 1e-9) ++st.inside;
    if (to_seconds(m.state_time_ns()) >= 35.0 && !(m.status() & msg::kSetSuspect)) {
      ++st.checks_after_35;
      if (q <= 1.0 + 1e-9) ++st.inside_after_35;
    }
    st.worst = std::max(st.worst, q);
    if (!(m.status() & (msg::kSetSuspect | msg::kSetDisjoint))) {
      ++st.unflagged;
      if (q <= 1.0 + 1e-9) ++st.unflagged_inside;
      st.worst_unflagged = std::max(st.worst_unflagged, q);
    }
    for (int i = 0; i < 12; ++i) {
      const double axis = L.row(i).norm();
      st.mean_axes(i) += axis;
      st.min_axes(i) = std::min(st.min_axes(i), axis);
    }
    if (to_seconds(m.state_time_ns()) >= 5.0) {
      const esmf::Ellipsoid<12> set{c, L};
      st.position_axes += esmf::projected_semi_axes(set, {kX, kY, kH}).head<3>();
      st.attitude_axes += esmf::projected_semi_axes(set, {kTheta, kPhi, kPsi}).head<3>();
      ++averaged;
    }
  }
  if (averaged > 0) {
    st.position_axes /= averaged;
    st.attitude_axes /= averaged;
  }
  if (st.checks > 0) st.mean_axes /= st.checks;
  if (pending_breakdown_s >= 0.0 && pending_breakdown_s < 179.5) ++st.breakdowns_not_reestablished;
  return st;
}

int env_seeds() {
  const char* v = std::getenv("OCP_ESMF_MISSION_SEEDS");
  return v != nullptr ? std::max(1, std::atoi(v)) : 6;
}

TEST(EsmfMission, TrueStateInsideTheSetAtEveryStepOfTheWaypointFlight) {
  const int seeds = env_seeds();
  int checks = 0, inside = 0, invalid = 0, disjoint = 0;
  double worst = 0.0;
  Eigen::Vector3d pos = Eigen::Vector3d::Zero(), att = Eigen::Vector3d::Zero();
  for (int seed = 1; seed <= seeds; ++seed) {
    const MissionStats st = fly(seed, 51);
    std::printf("seed %2d: %d sets, inside %d/%d (largest level %.3f), invalid %d, disjoint %d; position %.1f %.1f %.1f m, attitude %.2f %.2f %.2f deg\n",
                seed, st.sets, st.inside, st.checks, st.worst, st.invalid, st.disjoint, st.position_axes(0),
                st.position_axes(1), st.position_axes(2), st.attitude_axes(0) * kDeg, st.attitude_axes(1) * kDeg,
                st.attitude_axes(2) * kDeg);
    // 20 Hz for 180 s: one set per report after the first full one.
    EXPECT_GT(st.checks, 3500) << "seed " << seed;
    EXPECT_EQ(counter(st, "failed_steps"), 0) << "seed " << seed;
    EXPECT_EQ(counter(st, "steps_without_input"), 0) << "seed " << seed;
    EXPECT_EQ(counter(st, "inexact_inputs"), 0) << "seed " << seed;  // every step with the plant's own inputs
    EXPECT_EQ(counter(st, "misaligned_gps_fixes"), 0) << "seed " << seed;
    EXPECT_EQ(st.checks, st.sets - st.invalid) << "seed " << seed;  // every set compared with the truth
    EXPECT_EQ(st.suspect, 0) << "seed " << seed;
    checks += st.checks;
    inside += st.inside;
    invalid += st.invalid;
    disjoint += st.disjoint;
    worst = std::max(worst, st.worst);
    pos += st.position_axes / seeds;
    att += st.attitude_axes / seeds;
  }
  std::printf("[ esmf mission ] %d seeds x 180 s: inside %d/%d (largest level %.3f), invalid %d, disjoint %d; mean semi-axes position %.1f %.1f %.1f m, attitude %.2f %.2f %.2f deg\n",
              seeds, inside, checks, worst, invalid, disjoint, pos(0), pos(1), pos(2), att(0) * kDeg, att(1) * kDeg,
              att(2) * kDeg);
  EXPECT_EQ(inside, checks);
  EXPECT_EQ(invalid, 0);
  // Not a useless set (docs/results.md): each axis within about 1.4x (position, psi) to 3x of
  // the measured 28.9 28.8 6.8 m and 4.42 2.29 2.28 deg.
  EXPECT_LT(pos(0), 40.0);
  EXPECT_LT(pos(1), 40.0);
  EXPECT_LT(pos(2), 20.0);
  EXPECT_LT(att(0) * kDeg, 6.0);
  EXPECT_LT(att(1) * kDeg, 6.0);
  EXPECT_LT(att(2) * kDeg, 6.0);
}

TEST(EsmfMission, ASensorFaultOutsideTheBoundsIsFlaggedInHealthAndTheFilterRecovers) {
  // From 20 to 25 s the GPS position reads 60 m north of the truth (its bound: +-3.4 m); the
  // filter is not told. The delta check fires, the sets are flagged, health counts it; after the
  // fault the sets hold the truth again.
  const MissionStats st = fly(3, 52, {"components.sim.params.sensor_faults=[{sensor: gps_position, at_s: 20, until_s: 25, offset: [60, 0, 0]}]",
                                      "stop.after_s=60"});
  std::printf("GPS fault 20-25 s: %d sets, disjoint %d (first %.2f s, last %.2f s), invalid %d; inside after 35 s %d/%d; health disjoint_updates %lld\n",
              st.sets, st.disjoint, st.first_disjoint_s, st.last_disjoint_s, st.invalid, st.inside_after_35, st.checks_after_35,
              static_cast<long long>(counter(st, "disjoint_updates")));
  EXPECT_GT(st.disjoint, 0);
  EXPECT_GE(st.first_disjoint_s, 20.0);
  EXPECT_LT(st.first_disjoint_s, 20.5);
  EXPECT_GT(counter(st, "disjoint_updates"), 0);
  EXPECT_EQ(counter(st, "failed_steps"), 0);
  // In between the sets follow the faulty fixes: flagged kSetSuspect from the first fired delta
  // check until suspect_for_s (10 s) after the last.
  EXPECT_EQ(st.first_suspect_s, st.first_disjoint_s);
  EXPECT_NEAR(st.last_suspect_s, st.last_disjoint_s + 10.0, 0.051);
  // Recovered: unflagged and inside at every step from then on.
  EXPECT_GT(st.checks_after_35, 400);
  EXPECT_EQ(st.inside_after_35, st.checks_after_35);
}

TEST(EsmfMission, NonFiniteReadingsAreLeftOutAndTheGuaranteeHolds) {
  // From 10 to 15 s the GPS reports NaN: those updates go without it, health counts them, and
  // every set still holds the truth (leaving a measurement out never breaks the guarantee).
  const MissionStats st = fly(4, 54, {"components.sim.params.sensor_faults=[{sensor: gps_position, at_s: 10, until_s: 15, kind: nan}]",
                                      "stop.after_s=30"});
  std::printf("GPS NaN 10-15 s: %d sets, inside %d/%d, invalid %d; health nonfinite_readings %lld, failed_steps %lld\n",
              st.sets, st.inside, st.checks, st.invalid, static_cast<long long>(counter(st, "nonfinite_readings")),
              static_cast<long long>(counter(st, "failed_steps")));
  EXPECT_EQ(counter(st, "nonfinite_readings"), 20);  // 4 Hz for 5 s
  EXPECT_EQ(counter(st, "failed_steps"), 0);
  EXPECT_EQ(st.invalid, 0);
  EXPECT_GT(st.checks, 550);
  EXPECT_EQ(st.inside, st.checks);
}

int env_condition_seeds() {
  const char* v = std::getenv("OCP_ESMF_CONDITION_SEEDS");
  return v != nullptr ? std::max(1, std::atoi(v)) : 2;
}

struct Condition {
  const char* name;
  std::string mission;
  std::vector<std::string> sets;
  // The mean semi-axes measured over 2 seeds (docs/results.md), in the printed units: V m/s;
  // alpha, beta deg; p q r deg/s; phi theta psi deg; x y h m. Each is bounded at 3x.
  std::array<double, 12> measured_axes;
};

// The conditions of experiment 5 and their parts, each with the turbulence in the simulator's
// bounded mode and the filter's wind cover for it: every unflagged set holds the truth.
// OCP_ESMF_CONDITION_SEEDS seeds each (default 2; the full set: 50).
TEST(EsmfConditions, EveryUnflaggedSetHoldsTheTruthInWindGustsAndBoundedTurbulence) {
  const std::vector<std::string> calm_gusty = {"components.sim.params.wind.turbulence=none",
                                               "components.esmf.params.wind_cover.turbulence=none"};
  const auto turbulence = [](const char* severity) {
    return std::vector<std::string>{std::string("components.sim.params.wind.turbulence=") + severity,
                                    "components.sim.params.wind.turbulence_bounded=true",
                                    std::string("components.esmf.params.wind_cover.turbulence=") + severity,
                                    "components.esmf.params.sequential_blocks=false"};
  };
  const std::vector<Condition> conditions = {
      {"calm", kMission, {}, {1.49, 1.57, 1.79, 2.35, 2.46, 1.97, 2.29, 2.28, 4.42, 28.6, 28.6, 6.8}},
      {"wind 12 m/s, gusts to 20 m/s", kGusty, calm_gusty, {2.28, 3.98, 3.94, 2.52, 2.53, 2.36, 3.70, 3.70, 7.32, 37.5, 37.4, 9.6}},
      {"light bounded turbulence", kMission, turbulence("light"), {2.91, 4.97, 4.97, 2.86, 2.86, 2.84, 4.26, 4.34, 8.33, 46.2, 46.2, 10.9}},
      {"moderate bounded turbulence", kMission, turbulence("moderate"), {3.07, 5.17, 5.16, 2.96, 2.97, 2.95, 4.49, 4.66, 8.60, 50.1, 50.0, 11.5}},
      {"all three (experiment 5)", kGusty, {}, {2.95, 5.00, 5.00, 2.88, 2.88, 2.85, 4.29, 4.37, 8.39, 49.5, 49.5, 11.2}},
  };
  const int seeds = env_condition_seeds();
  int domain = 60;
  for (const Condition& c : conditions) {
    int sets = 0, unflagged = 0, inside = 0, flagged = 0, invalid = 0;
    std::int64_t failed = 0;
    double worst = 0.0;
    Vec12 axes = Vec12::Zero();
    for (int seed = 1; seed <= seeds; ++seed) {
      const MissionStats st = fly(100 + seed, domain++ % 10 + 60, c.sets, c.mission);
      sets += st.checks;
      unflagged += st.unflagged;
      inside += st.unflagged_inside;
      flagged += st.checks - st.unflagged;
      worst = std::max(worst, st.worst_unflagged);
      axes += st.mean_axes / seeds;
      invalid += st.invalid;
      failed += counter(st, "failed_steps");
      // A step can fail (a set too large for the model's interval bounds, at low airspeed in
      // moderate turbulence): its set is flagged invalid and the filter restarts; rare.
      EXPECT_LE(st.invalid, 40) << c.name << " seed " << seed;
      EXPECT_GT(st.checks, 3500) << c.name << " seed " << seed;
    }
    std::printf("[ esmf conditions ] %-30s %d seeds: unflagged inside %d/%d (largest level %.3f), flagged %.2f %%, invalid %d (failed steps %lld); "
                "mean semi-axes V %.2f m/s, alpha %.2f, beta %.2f deg, p q r %.2f %.2f %.2f deg/s, phi theta psi %.2f %.2f %.2f deg, x y h %.1f %.1f %.1f m\n",
                c.name, seeds, inside, unflagged, worst, 100.0 * flagged / std::max(1, sets), invalid,
                static_cast<long long>(failed), axes(kV), axes(kAlpha) * kDeg,
                axes(kBeta) * kDeg, axes(kP) * kDeg, axes(kQ) * kDeg, axes(kR) * kDeg, axes(kPhi) * kDeg,
                axes(kTheta) * kDeg, axes(kPsi) * kDeg, axes(kX), axes(kY), axes(kH));
    EXPECT_EQ(inside, unflagged) << c.name;
    EXPECT_GT(unflagged, 0) << c.name;
    const std::array<double, 12> shown{axes(kV), axes(kAlpha) * kDeg, axes(kBeta) * kDeg, axes(kP) * kDeg,
                                       axes(kQ) * kDeg, axes(kR) * kDeg, axes(kPhi) * kDeg, axes(kTheta) * kDeg,
                                       axes(kPsi) * kDeg, axes(kX), axes(kY), axes(kH)};
    static const char* kAxis[12] = {"V", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi", "x", "y", "h"};
    for (std::size_t i = 0; i < 12; ++i) EXPECT_LT(shown[i], 3.0 * c.measured_axes[i]) << c.name << ": " << kAxis[i];
    EXPECT_LT(static_cast<double>(flagged) / std::max(1, sets), 0.01) << c.name;  // measured 0 %
  }
}

// Gaussian turbulence breaks the bounded-disturbance assumption on purpose (no wind cover): the
// breakdowns are flagged, each set re-established from the sensors within 0.3 s (the next report
// with a GPS fix of its time: 4 Hz), and no set collapses onto a wrong state.
TEST(EsmfConditions, UnboundedTurbulenceIsFlaggedReestablishedAndNeverCollapses) {
  for (int seed = 1; seed <= 2; ++seed) {
    const MissionStats st = fly(200 + seed, 70 + seed, {"components.sim.params.wind.turbulence=moderate"});
    std::printf("[ esmf gaussian ] seed %d: inside %d/%d, unflagged inside %d/%d, breakdowns %lld + %lld near misses, re-established %lld, worst %.2f s; "
                "smallest semi-axes V %.3f m/s, alpha %.3f deg, x %.2f m, h %.2f m\n",
                seed, st.inside, st.checks, st.unflagged_inside, st.unflagged,
                static_cast<long long>(counter(st, "disjoint_updates")), static_cast<long long>(counter(st, "near_misses")),
                static_cast<long long>(counter(st, "reestablished")), st.worst_reestablish_s, st.min_axes(kV),
                st.min_axes(kAlpha) * kDeg, st.min_axes(kX), st.min_axes(kH));
    EXPECT_GT(counter(st, "disjoint_updates") + counter(st, "near_misses"), 0) << "seed " << seed;  // it does break
    EXPECT_GT(counter(st, "reestablished"), 0) << "seed " << seed;
    EXPECT_EQ(st.unflagged_inside, st.unflagged) << "seed " << seed;
    EXPECT_LE(st.worst_reestablish_s, 0.3 + 1e-9) << "seed " << seed;
    EXPECT_EQ(st.breakdowns_not_reestablished, 0) << "seed " << seed;
    // Never collapsed: the smallest sets stay of the sensors' order (the collapsed ones were
    // 1e-3 m/s and a few cm).
    EXPECT_GT(st.min_axes(kV), 0.1) << "seed " << seed;
    EXPECT_GT(st.min_axes(kX), 1.0) << "seed " << seed;
    EXPECT_GT(st.min_axes(kH), 0.5) << "seed " << seed;
  }
}

}  // namespace
}  // namespace ocp::test
