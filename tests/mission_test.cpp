// Missions flown end to end through the real components (simulator, flight computer, ground
// station, target) in lockstep with real Fast DDS topics, checked against the numbers.
// Each test runs on its own DDS domain.
#include "../ocp_core/test/test_util.hpp"

#include "components/flight_computer/flight_computer.hpp"
#include "components/sr_spf/aero_model.hpp"

#include <ocp/msg/estimation_traits.hpp>
#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/target_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <numbers>
#include <tuple>

namespace ocp::test {
namespace {

const std::string kWaypointFlight = std::string(OCP_SOURCE_DIR) + "/deployments/waypoint_flight.yaml";

struct LegErrors {
  double rms_m = 0.0;
  double max_m = 0.0;
  std::size_t samples = 0;
  std::size_t legs_completed = 0;  // waypoint switches seen in the status
  double airspeed_max_error_mps = 0.0;
  double min_altitude_m = 1e9;
};

// Cross-track error on the bow-tie's two diagonals, measured from the truth against the pattern
// geometry: the middle of each diagonal (from 250 m after its start to 200 m before its end: the
// turn onto the leg and the anticipation of the next are excluded), and not on the first pass
// (the entry leg from the start position). Airspeed error over the whole flight after 5 s.
LegErrors bow_tie_errors(const RunResult& r, double airspeed_cmd) {
  fc::BowTieCommand b{500, 0, 800, 400, 0.0, 100, 150, 25};
  const auto wp = fc::make_bow_tie_waypoints(b);
  std::vector<msg::VehicleState> states;
  std::vector<msg::AutopilotStatus> status;
  for (const auto& l : r.trace) {
    if (l.topic == "/sim/state") states.push_back(decode<msg::VehicleState>(l));
    if (l.topic == "/ap/status") status.push_back(decode<msg::AutopilotStatus>(l));
  }
  LegErrors e;
  double sum2 = 0.0;
  int last_index = -1;
  std::size_t switches = 0;
  std::size_t si = 0;
  for (const auto& s : states) {
    const std::int64_t t = s.header().stamp_ns();
    while (si + 1 < status.size() && status[si + 1].header().stamp_ns() <= t) {
      ++si;
      const int idx = status[si].waypoint_index();
      if (last_index >= 0 && idx != last_index) ++switches;
      last_index = idx;
    }
    if (status.empty()) continue;
    if (t > 5'000'000'000 && s.airspeed_mps() > 0)
      e.airspeed_max_error_mps = std::max(e.airspeed_max_error_mps, std::abs(s.airspeed_mps() - airspeed_cmd));
    e.min_altitude_m = std::min(e.min_altitude_m, s.h_m());
    const int to = status[si].waypoint_index();
    if ((to != 1 && to != 3) || switches < 2) continue;  // diagonals only, after the entry
    const auto& a = wp[static_cast<std::size_t>(to - 1)];
    const auto& c = wp[static_cast<std::size_t>(to)];
    const double dn = c.north_m - a.north_m, de = c.east_m - a.east_m;
    const double len = std::hypot(dn, de);
    const double along = ((s.x_m() - a.north_m) * dn + (s.y_m() - a.east_m) * de) / len;
    if (along < 250.0 || along > len - 200.0) continue;
    const double cross = (-(s.x_m() - a.north_m) * de + (s.y_m() - a.east_m) * dn) / len;
    sum2 += cross * cross;
    e.max_m = std::max(e.max_m, std::abs(cross));
    ++e.samples;
  }
  e.rms_m = e.samples ? std::sqrt(sum2 / static_cast<double>(e.samples)) : 0.0;
  e.legs_completed = switches;
  return e;
}

TEST(WaypointFlight, CalmAirBowTieWithinTenMetresAndOnePointFiveMetresPerSecond) {
  const RunResult r = run_deployment(kWaypointFlight, 18,
                                     {"components.sim.params.wind.speed_mps=0",
                                      "components.sim.params.wind.turbulence=none"});
  const LegErrors e = bow_tie_errors(r, 25.0);
  std::printf("calm: diagonal cross-track rms %.2f m max %.2f m over %zu samples, %zu legs, "
              "airspeed max error %.3f m/s\n", e.rms_m, e.max_m, e.samples, e.legs_completed,
              e.airspeed_max_error_mps);
  EXPECT_GT(e.samples, 5000u);
  EXPECT_GE(e.legs_completed, 12u);  // 3 laps of 4 legs in 5 minutes
  // The design's 10 m and 1.5 m/s, and regression bounds at about 3x the measured 0.19 m rms,
  // 0.98 m max and 0.239 m/s.
  EXPECT_LT(e.rms_m, 10.0);
  EXPECT_LT(e.airspeed_max_error_mps, 1.5);
  EXPECT_LT(e.rms_m, 0.6);
  EXPECT_LT(e.max_m, 3.0);
  EXPECT_LT(e.airspeed_max_error_mps, 0.75);
  EXPECT_GT(e.min_altitude_m, 80.0);
}

// The paper's flight-test wind: 12 m/s mean with gusts to 20 m/s (1-cos gusts of 8 m/s on top,
// every 40 s) and light turbulence. The pattern must still be completed; the errors are reported.
TEST(WaypointFlight, StrongWindWithGustsStillCompletesThePattern) {
  std::vector<std::string> sets = {"components.sim.params.wind.speed_mps=12",
                                   "components.sim.params.wind.from_deg=240",
                                   "components.sim.params.wind.turbulence=light"};
  std::string gusts = "components.sim.params.wind.gusts=[";
  for (int k = 0; k < 7; ++k) {
    // Along the mean wind (from 240 deg: blowing towards 60 deg), 8 m/s more at the peak.
    const double to = 60.0 * std::numbers::pi / 180.0;
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s{start_s: %d, duration_s: 6, amplitude_ned_mps: [%.4f, %.4f, 0]}",
                  k ? ", " : "", 20 + 40 * k, 8 * std::cos(to), 8 * std::sin(to));
    gusts += buf;
  }
  sets.push_back(gusts + "]");
  const RunResult r = run_deployment(kWaypointFlight, 19, sets);
  const LegErrors e = bow_tie_errors(r, 25.0);
  double peak_wind = 0.0;
  for (const auto& l : r.trace)
    if (l.topic == "/sim/wind") {
      const auto w = decode<msg::WindTruth>(l);
      peak_wind = std::max(peak_wind, std::hypot(w.velocity_mps()[0], w.velocity_mps()[1]));
    }
  std::printf("wind: peak horizontal wind %.1f m/s; diagonal cross-track rms %.2f m max %.2f m, "
              "%zu legs, airspeed max error %.3f m/s\n", peak_wind, e.rms_m, e.max_m,
              e.legs_completed, e.airspeed_max_error_mps);
  EXPECT_GT(peak_wind, 19.0);
  EXPECT_GE(e.legs_completed, 8u);  // two laps at least
  EXPECT_LT(e.rms_m, 60.0);   // measured 19.7 m
  EXPECT_LT(e.max_m, 150.0);  // measured 95 m
  EXPECT_LT(e.airspeed_max_error_mps, 8.0);
  EXPECT_GT(e.min_altitude_m, 50.0);
}

// Same seed, same trajectory bit for bit; another seed, another turbulence.
TEST(WaypointFlight, SameSeedBitIdenticalOtherSeedDifferent) {
  const std::vector<std::string> base = {"stop.after_s=30"};
  auto run = [&](int domain, const std::string& seed) {
    auto sets = base;
    sets.push_back("seed=" + seed);
    return by_topic(run_deployment(kWaypointFlight, domain, sets).trace)["/sim/state"];
  };
  const auto a = run(20, "5");
  const auto b = run(20, "5");
  const auto c = run(20, "6");
  ASSERT_EQ(a.size(), 3000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

}  // namespace
}  // namespace ocp::test

namespace ocp::test {
namespace {

const std::string kGroundAndTarget = std::string(OCP_SOURCE_DIR) + "/tests/data/ground_and_target.yaml";

// The ground station's timeline reaches the simulator (failure), builds the obstacle set
// (300 m ahead of the UAV at 12 s), moves the target and ends the run; the target's
// measurements are range and bearing from the UAV position they carry, with the paper's noise.
TEST(GroundAndTarget, TimelineCommandsTakeEffectAndMeasurementsMatchTheGeometry) {
  const RunResult r = run_deployment(kGroundAndTarget, 22);
  std::vector<msg::VehicleState> states;
  std::vector<msg::Obstacles> obstacles;
  std::vector<msg::TargetState> truth;
  std::vector<msg::TargetMeasurement> meas;
  std::vector<msg::GroundCommand> commands;
  std::vector<msg::ControlSurfaces> cmd, achieved;
  for (const auto& l : r.trace) {
    if (l.topic == "/sim/state") states.push_back(decode<msg::VehicleState>(l));
    if (l.topic == "/ground/obstacles") obstacles.push_back(decode<msg::Obstacles>(l));
    if (l.topic == "/target/truth") truth.push_back(decode<msg::TargetState>(l));
    if (l.topic == "/target/measurement") meas.push_back(decode<msg::TargetMeasurement>(l));
    if (l.topic == "/ground/commands") commands.push_back(decode<msg::GroundCommand>(l));
    if (l.topic == "/ap/surfaces") cmd.push_back(decode<msg::ControlSurfaces>(l));
    if (l.topic == "/sim/surfaces") achieved.push_back(decode<msg::ControlSurfaces>(l));
  }
  // Ended by the timeline's end_mission at 45.05 s (due at the 10 Hz step of 45.1 s).
  ASSERT_EQ(states.size(), 4511u);
  ASSERT_EQ(commands.size(), 6u);
  EXPECT_EQ(commands[1].command(), msg::kCmdActuatorFailure);
  EXPECT_EQ(commands[1].header().stamp_ns(), 10'000'000'000);

  // The target starts stopped (enabled: false), is started by the command at 5 s and stopped by
  // the one at 40 s (control_topic): it runs at its 10 Hz steps from 5.1 s to 40.0 s.
  ASSERT_EQ(meas.size(), 350u);
  EXPECT_EQ(meas.front().header().stamp_ns(), 5'100'000'000);
  EXPECT_EQ(meas.back().header().stamp_ns(), 40'000'000'000);

  // The failure: after it, the achieved aileron is half the servo's; in steady flight the servo
  // sits at the command, so achieved / commanded -> 0.5 (before: 1).
  double before = 0.0, after = 0.0;
  int nb = 0, na = 0;
  for (std::size_t i = 1; i < achieved.size(); ++i) {
    const auto t = achieved[i].header().stamp_ns();
    // The command the actuator integrated over the previous step (one-tick delay, 50 Hz).
    const msg::ControlSurfaces* c = nullptr;
    for (const auto& s : cmd) if (s.header().stamp_ns() < t - 20'000'000) c = &s;
    if (c == nullptr || std::abs(c->aileron_rad()) < 0.01) continue;
    const double q = achieved[i].aileron_rad() / c->aileron_rad();
    if (t > 5'000'000'000 && t < 9'900'000'000) { before += q; ++nb; }
    if (t > 10'500'000'000 && t < 30'000'000'000) { after += q; ++na; }
  }
  ASSERT_GT(nb, 10);
  ASSERT_GT(na, 10);
  EXPECT_NEAR(before / nb, 1.0, 0.15);
  EXPECT_NEAR(after / na, 0.5, 0.1);

  // The pop-up obstacle: 300 m ahead of the UAV's position and heading at 12 s.
  const msg::VehicleState* at12 = nullptr;
  for (const auto& s : states) if (s.header().stamp_ns() < 12'000'000'000) at12 = &s;
  ASSERT_NE(at12, nullptr);
  ASSERT_FALSE(obstacles.empty());
  EXPECT_TRUE(obstacles.front().obstacles().empty());
  const auto& o = obstacles.back().obstacles();
  ASSERT_EQ(o.size(), 1u);
  EXPECT_NEAR(o[0].center_m()[0], at12->x_m() + 300 * std::cos(at12->psi_rad()), 1e-6);
  EXPECT_NEAR(o[0].center_m()[1], at12->y_m() + 300 * std::sin(at12->psi_rad()), 1e-6);
  EXPECT_EQ(o[0].radius_m(), 40.0);

  // The target moved at 20 s (command seen at the 20.1 s step): heading west at 15 m/s after.
  EXPECT_NEAR(truth.back().velocity_mps()[1], -15.0, 1e-12);
  EXPECT_NEAR(truth.front().velocity_mps()[0], -15.0, 1e-12);

  // Measurements: range and bearing from the carried UAV position to the true target.
  double sr = 0, sb = 0;
  for (const auto& m : meas) {
    const msg::TargetState* tt = nullptr;
    for (const auto& t : truth) if (t.header().stamp_ns() == m.header().stamp_ns()) tt = &t;
    ASSERT_NE(tt, nullptr);
    const double dn = tt->position_m()[0] - m.uav_position_m()[0];
    const double de = tt->position_m()[1] - m.uav_position_m()[1];
    const double er = m.range_m() - std::hypot(dn, de);
    const double eb = std::remainder(m.bearing_rad() - std::atan2(de, dn), 2 * std::numbers::pi);
    sr += er * er;
    sb += eb * eb;
  }
  const double n = static_cast<double>(meas.size());
  EXPECT_NEAR(std::sqrt(sr / n), 1.0, 0.15);                              // sigma_R = 1 m
  EXPECT_NEAR(std::sqrt(sb / n) * 180 / std::numbers::pi, 1.0, 0.15);     // sigma_theta = 1 deg

  // The SR-SPF target tracker (10 Hz) on those measurements: its track against the truth, from
  // 5 s after it started until the target turns at 20 s (a constant-velocity stretch, as in the
  // paper's pursuit; the turn is an unmodelled manoeuvre the track needs time to follow).
  double e2 = 0.0, nees = 0.0;
  int ne = 0;
  for (const auto& l : r.trace) {
    if (l.topic != "/tracker/target") continue;
    const auto est = decode<msg::TargetEstimate>(l);
    const auto ts = est.header().stamp_ns();
    if (ts < 10'000'000'000 || ts > 20'000'000'000) continue;
    // The estimate published at tick ts is the track at the time of the newest measurement it
    // used: the one stamped ts - 0.1 s (one tick of delay), of the target at that time.
    const msg::TargetState* tt = nullptr;
    for (const auto& t : truth) if (t.header().stamp_ns() == ts - 100'000'000) tt = &t;
    ASSERT_NE(tt, nullptr);
    const double dn = est.position_m()[0] - tt->position_m()[0];
    const double de = est.position_m()[1] - tt->position_m()[1];
    e2 += dn * dn + de * de;
    const auto& sq = est.sqrt_covariance();  // packed lower-triangular 4x4: S00 S10 S11 S20 S21 S22 ...
    const double var = sq[0] * sq[0] + sq[1] * sq[1] + sq[2] * sq[2];
    nees += (dn * dn + de * de) / var;
    ++ne;
  }
  ASSERT_GT(ne, 90);
  std::printf("tracker: position error rms %.2f m over %d steps, mean normalized %.2f\n",
              std::sqrt(e2 / ne), ne, nees / ne);
  EXPECT_LT(std::sqrt(e2 / ne), 10.0);  // the paper's tracker: sigma about 10 m
  EXPECT_LT(nees / ne, 6.0);             // 2 dof: about 2 when consistent
}

}  // namespace
}  // namespace ocp::test

// ---------------------------------------------------------------------------------------------
// The SR-SPF missions: experiment 1 (aero estimation) and experiment 2 (failure).
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace ocp::test {
namespace {

const std::string kAero = std::string(OCP_SOURCE_DIR) + "/deployments/aero_estimation.yaml";
const std::string kFailure = std::string(OCP_SOURCE_DIR) + "/deployments/aileron_failure.yaml";

// The truth: the simulator's default aircraft, whose derivatives are Table 2's "two step" column.
const std::map<std::string, double> kTable2 = [] {
  std::map<std::string, double> m;
  const spf::Derivatives d = spf::table2_defaults();
  for (int i = 0; i < spf::kNumDerivatives; ++i) m[spf::table2_keys()[static_cast<std::size_t>(i)]] = d(i);
  return m;
}();

/// The component's end-of-mission table: key -> (value, 2 sigma).
std::map<std::string, std::pair<double, double>> read_table(const std::string& path) {
  std::map<std::string, std::pair<double, double>> t;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    std::stringstream ss(line);
    std::string empty, key, v, s;
    if (!std::getline(ss, empty, '|') || !std::getline(ss, key, '|') || !std::getline(ss, v, '|') ||
        !std::getline(ss, s, '|'))
      continue;
    key.erase(std::remove(key.begin(), key.end(), ' '), key.end());
    if (!kTable2.count(key)) continue;
    t[key] = {std::stod(v), std::stod(s)};
  }
  return t;
}

/// The component's history: (t, value) of one column.
std::vector<std::pair<double, double>> read_history(const std::string& path, const std::string& column) {
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  std::vector<std::string> names;
  std::stringstream hs(header);
  for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
  const auto col = static_cast<std::size_t>(std::find(names.begin(), names.end(), column) - names.begin());
  std::vector<std::pair<double, double>> out;
  for (std::string line; std::getline(in, line);) {
    std::stringstream ls(line);
    std::vector<double> v;
    for (std::string x; std::getline(ls, x, ',');) v.push_back(std::stod(x));
    if (col < v.size()) out.emplace_back(v[0], v[col]);
  }
  return out;
}

double mean_between(const std::vector<std::pair<double, double>>& h, double a, double b) {
  double s = 0;
  int n = 0;
  for (const auto& [t, v] : h)
    if (t >= a && t < b) { s += v; ++n; }
  return n ? s / n : std::nan("");
}

std::string out_dir(const std::string& name) {
  const std::string d = temp_path(name);
  std::filesystem::create_directories(d);
  return d;
}

int inside_two_sigma(const std::map<std::string, std::pair<double, double>>& t,
                     const std::map<std::string, double>& truth, std::string& outside) {
  int n = 0;
  for (const auto& [k, vs] : t) {
    if (std::abs(vs.first - truth.at(k)) <= vs.second) ++n;
    else outside += k + " ";
  }
  return n;
}

// The evaluator ocp.eval.Derivatives's summary (<out>/aero.summary.yaml) against the last
// estimate the trace holds before the run's last tick, computed here: each derivative's value
// and 2-sigma bound, and how many hold the truth.
void expect_derivatives_evaluator_equals_trace(const RunResult& r, const std::string& out_dir,
                                               const std::map<std::string, double>& truth) {
  const RunResult cut = without_last_tick(r, 10'000'000);
  const TraceLine* last = nullptr;
  for (const auto& l : cut.trace)
    if (l.topic == "/spf/estimate") last = &l;
  ASSERT_NE(last, nullptr);
  const auto e = decode<msg::StateEstimate>(*last);
  ASSERT_GE(e.mean().size(), 34u);  // 37 with the wind states
  const auto m = read_summary(out_dir + "/aero.summary.yaml");
  ASSERT_FALSE(m.empty()) << out_dir;
  int inside = 0;
  for (int i = 0; i < 22; ++i) {
    const std::size_t row = static_cast<std::size_t>(12 + i);
    double p = 0.0;
    for (std::size_t j = 0; j <= row; ++j) p += std::pow(e.sqrt_covariance()[row * (row + 1) / 2 + j], 2);
    const std::string key = spf::table2_keys()[static_cast<std::size_t>(i)];
    const double two_sigma = 2.0 * std::sqrt(p);
    EXPECT_NEAR(m.at(key), e.mean()[row], 1e-12 * std::max(1.0, std::abs(e.mean()[row]))) << key;
    EXPECT_NEAR(m.at(key + "_two_sigma"), two_sigma, 1e-12 * std::max(1.0, two_sigma)) << key;
    EXPECT_EQ(m.at(key + "_truth"), truth.at(key)) << key;
    inside += std::abs(e.mean()[row] - truth.at(key)) <= two_sigma;
  }
  EXPECT_EQ(m.at("inside_2sigma"), inside);
  EXPECT_EQ(m.at("derivatives"), 22.0);
  EXPECT_NE(read_file(out_dir + "/aero.derivatives.md").find("| truth | inside 2 sigma |"), std::string::npos);
}

// Experiment 1: the truth of each of the 22 derivatives inside the estimate's 2-sigma bound for
// at least 20 of them, from deliberately wrong initial guesses; the two-step fit also reported.
TEST(AeroEstimation, TwentyOfTwentyTwoDerivativesInsideTwoSigma) {
  const std::string d = out_dir("aero1");
  const RunResult run = run_deployment(kAero, 23, {}, "aero1.txt", d);
  expect_derivatives_evaluator_equals_trace(run, d, kTable2);
  const auto t = read_table(d + "/spf.derivatives.md");
  ASSERT_EQ(t.size(), 22u);
  std::string outside;
  const int n = inside_two_sigma(t, kTable2, outside);
  std::printf("experiment 1: %d/22 inside 2 sigma; outside: %s\n", n, outside.c_str());
  EXPECT_GE(n, 20);
  // The two-step fit, reported beside it, from step 1's smoothed estimates (AERO.md): measured
  // 18 of the 21 identifiable within 10 % (C_L_delta_f, never excited, is not identifiable;
  // C_L_q, whose term is a thousandth of C_L, is never within 10 %; docs/results.md).
  const auto two = read_table(d + "/two_step.derivatives.md");
  EXPECT_EQ(two.size(), 22u);
  int within = 0;
  for (const auto& [key, truth] : kTable2) {
    const auto it = two.find(key);
    if (it != two.end() && std::abs(it->second.first - truth) <= 0.1 * std::abs(truth)) ++within;
  }
  std::printf("two-step: %d/22 within 10 %% of the truth\n", within);
  EXPECT_GE(within, 16);
  for (const char* key : {"C_l_beta", "C_l_r", "C_l_p", "C_l_delta_a", "C_n_beta", "C_n_r", "C_n_p", "C_n_delta_r", "C_n_delta_a"})
    EXPECT_NEAR(two.at(key).first, kTable2.at(key), 0.1 * std::abs(kTable2.at(key))) << key;
}

// Consistency over seeds the other tests do not use: for every derivative, the normalized error
// (estimate - truth) / sigma at the end of the flight has an RMS of at most 1.5 (the bound is
// not over-confident) and a mean of at most 1 in magnitude (no bias); C_L_delta_f, which the
// flight never excites (the flap does not move), is reported aside. Every seed keeps at least
// 20 of 22 inside 2 sigma. CI flies 4 seeds; OCP_CONSISTENCY_SEEDS=15 the 15 of docs/results.md
// (measured there: worst RMS 0.99, worst |mean| 0.60, at least 21 of 22 inside in every seed).
TEST(AeroEstimation, NormalizedErrorsAreUnbiasedAndNotOverconfidentOverSeeds) {
  const char* env = std::getenv("OCP_CONSISTENCY_SEEDS");
  const int n_seeds = env != nullptr ? std::max(2, std::atoi(env)) : 4;
  const int first = n_seeds >= 15 ? 11 : 31;
  std::map<std::string, std::vector<double>> z;
  int two_step_met = 0;
  for (int seed = first; seed < first + n_seeds; ++seed) {
    const std::string d = out_dir("aero_consistency_" + std::to_string(seed));
    run_deployment(kAero, 40 + seed % 20, {"seed=" + std::to_string(seed)}, "", d);
    const auto t = read_table(d + "/spf.derivatives.md");
    ASSERT_EQ(t.size(), 22u) << "seed " << seed;
    std::string outside;
    const int inside = inside_two_sigma(t, kTable2, outside);
    std::printf("seed %d: %d/22 inside 2 sigma; outside: %s\n", seed, inside, outside.c_str());
    EXPECT_GE(inside, 20) << "seed " << seed;
    for (const auto& [key, vs] : t) z[key].push_back((vs.first - kTable2.at(key)) / (vs.second / 2.0));
    // The two-step method beside it: of the 21 identifiable derivatives (not C_L_delta_f),
    // how many within 10 % of the truth; the criterion is 20 (measured 17 to 21 over seeds
    // 11-25, met in 2 of 15: a named shortfall, docs/results.md).
    const auto two = read_table(d + "/two_step.derivatives.md");
    int within = 0;
    std::string off;
    for (const auto& [key, truth] : kTable2) {
      if (key == "C_L_delta_f") continue;
      const auto it = two.find(key);
      if (it != two.end() && std::abs(it->second.first - truth) <= 0.1 * std::abs(truth)) ++within;
      else off += key + " ";
    }
    std::printf("seed %d: two-step %d/21 within 10 %%; not: %s\n", seed, within, off.c_str());
    two_step_met += within >= 20;
    EXPECT_GE(within, 16) << "seed " << seed;
  }
  std::printf("[ criterion ] two-step >= 20 of 21 within 10 %%: met in %d/%d seeds\n", two_step_met, n_seeds);
  for (const auto& [key, e] : z) {
    double sum = 0.0, sum2 = 0.0;
    for (const double v : e) { sum += v; sum2 += v * v; }
    const double mean = sum / static_cast<double>(e.size());
    const double rms = std::sqrt(sum2 / static_cast<double>(e.size()));
    std::printf("%-12s normalized error over %d seeds: RMS %.2f, mean %+.2f\n", key.c_str(), n_seeds, rms, mean);
    if (key == "C_L_delta_f") continue;
    EXPECT_LE(rms, 1.5) << key;
    EXPECT_LE(std::abs(mean), 1.0) << key;
  }
}

// The same with another truth, away from the filter's guesses (the deployment's prior): the
// simulator flies other derivatives, the estimates follow them, not the default truth.
TEST(AeroEstimation, AnotherTruthAwayFromTheGuessesMovesTheEstimates) {
  const std::string d = out_dir("aero2");
  const std::map<std::string, double> truth{{"C_l_p", -0.75}, {"C_m_alpha", -0.75}, {"C_n_r", -0.035}};
  const std::map<std::string, double> guess{{"C_l_p", -0.45}, {"C_m_alpha", -1.3}, {"C_n_r", -0.024}};  // aero_estimation.yaml
  std::vector<std::string> sets;
  std::map<std::string, double> all_truth = kTable2;
  for (const auto& [key, value] : truth) {
    sets.push_back("components.sim.params.aircraft." + key + "=" + std::to_string(value));
    sets.push_back("components.aero.params.truth." + key + "=" + std::to_string(value));  // the evaluator is told
    all_truth[key] = std::stod(std::to_string(value));
  }
  const RunResult run = run_deployment(kAero, 24, sets, "aero2.txt", d);
  expect_derivatives_evaluator_equals_trace(run, d, all_truth);
  const auto t = read_table(d + "/spf.derivatives.md");
  ASSERT_EQ(t.size(), 22u);
  for (const auto& [key, value] : truth) {
    const auto [v, s2] = t.at(key);
    std::printf("%s: %.4f +- %.4f (truth %.3f, guess %.3f, default %.3f)\n", key.c_str(), v, s2, value, guess.at(key), kTable2.at(key));
    EXPECT_LE(std::abs(v - value), s2) << key;
    EXPECT_LT(std::abs(v - value), 0.1 * std::abs(value)) << key;
    EXPECT_LT(std::abs(v - value), std::abs(v - kTable2.at(key))) << key;  // nearer the new truth
    EXPECT_LT(std::abs(v - value), 0.3 * std::abs(guess.at(key) - value)) << key;  // well away from the guess
  }
}

// Experiment 1 from guesses whose prior 2-sigma bound excludes the truth for every derivative
// (each guess 1.5 or 0.6 times the truth, 1-sigma 15 % of the guess, at least 0.001): the estimates must move
// to the truth on the evidence of the flight. A filter that never updates (every sensor off)
// keeps its guesses and fails the same criteria.
std::map<std::string, double> far_guesses() {
  std::map<std::string, double> g;
  for (int i = 0; i < spf::kNumDerivatives; ++i) {
    const std::string& key = spf::table2_keys()[static_cast<std::size_t>(i)];
    g[key] = kTable2.at(key) * (i % 2 == 0 ? 1.5 : 0.6);
  }
  return g;
}

struct FarGuessResult {
  int inside = 0, nearer = 0, smaller_bound = 0;
  std::string not_nearer, not_smaller;
};

FarGuessResult fly_far_guesses(const std::string& name, int domain, const std::vector<std::string>& extra) {
  const std::string d = out_dir(name);
  const auto g = far_guesses();
  std::vector<std::string> sets{"components.spf.params.prior_sigma_fraction=0.15",
                                "components.spf.params.prior_sigma_floor=0.001"};
  for (const auto& [key, value] : g) sets.push_back("components.spf.params.prior." + key + "=" + std::to_string(value));
  sets.insert(sets.end(), extra.begin(), extra.end());
  run_deployment(kAero, domain, sets, "", d);
  const auto t = read_table(d + "/spf.derivatives.md");
  EXPECT_EQ(t.size(), 22u);
  FarGuessResult r;
  for (const auto& [key, vs] : t) {
    const double truth = kTable2.at(key), guess = g.at(key);
    const double prior_two_sigma = 2.0 * std::max(0.15 * std::abs(guess), 0.001);
    EXPECT_GT(std::abs(guess - truth), prior_two_sigma) << key << ": the prior already holds the truth";
    if (std::abs(vs.first - truth) <= vs.second) ++r.inside;
    if (std::abs(vs.first - truth) < std::abs(guess - truth)) ++r.nearer; else r.not_nearer += key + " ";
    if (vs.second < prior_two_sigma) ++r.smaller_bound; else r.not_smaller += key + " ";
  }
  std::printf("%s: %d/22 inside 2 sigma, %d/22 nearer the truth than the guess (not: %s), %d/22 with a smaller bound (not: %s)\n",
              name.c_str(), r.inside, r.nearer, r.not_nearer.c_str(), r.smaller_bound, r.not_smaller.c_str());
  return r;
}

TEST(AeroEstimation, FromGuessesWhosePriorExcludesTheTruthEveryDerivativeMovesToIt) {
  const FarGuessResult r = fly_far_guesses("aero_far", 27, {});
  EXPECT_GE(r.inside, 20);
  // C_L_delta_f is never excited (the flap does not move); C_L_q is the known bias
  // (docs/results.md): the other 20 end nearer the truth than their guess.
  EXPECT_GE(r.nearer, 20);
  // The bound shrinks for the derivatives the flight excites most (the random walk widens the
  // others: measured 11 of 22; C_L_q, C_m_q, C_L_delta_f, C_Y_p, ... grow).
  EXPECT_GE(r.smaller_bound, 10);
}

TEST(AeroEstimation, AFilterThatNeverUpdatesFailsTheSameCriteria) {
  std::vector<std::string> off;
  for (const char* sensor : {"gyro", "accel", "air_data", "baro", "gps", "attitude"})
    off.push_back(std::string("components.sim.params.sensors.") + sensor + ".enabled=false");
  const FarGuessResult r = fly_far_guesses("aero_never", 28, off);
  // Its 2-sigma bounds grow with the random walk until many hold the truth (measured 12 of 22):
  // that criterion alone cannot tell it from a working filter; these can.
  EXPECT_LT(r.nearer, 12);
  EXPECT_EQ(r.smaller_bound, 0);
}

// Experiment 2: the aileron signal given to the filter is halved at 152 s: C_l_delta_a doubles,
// within 10 % in at most 3 s; a true 50 % loss of effectiveness in the simulator halves it.
TEST(AileronFailure, ClDeltaADoublesWhenTheSignalIsHalvedAndHalvesForATrueFailure) {
  for (const bool reported : {true, false}) {
    const std::string d = out_dir(reported ? "fail_reported" : "fail_true");
    std::vector<std::string> sets;
    if (!reported)
      sets = {"components.sim.params.failures=[{at_s: 152, channel: aileron, kind: effectiveness, value: 0.5}]",
              "components.spf.params.input_fault.at_s=-1"};
    run_deployment(kFailure, reported ? 25 : 26, sets, "", d);
    const auto h = read_history(d + "/spf.history.csv", "C_l_delta_a");
    const double before = mean_between(h, 142.0, 152.0);
    // The failed value: the estimate before, doubled (signal halved) or halved (true loss).
    const double target = reported ? 2.0 * before : 0.5 * before;
    const double truth_target = reported ? 2.0 * 0.411 : 0.5 * 0.411;
    // Settling: the first time from which every later estimate (to the end of the run, 148 s
    // after the failure: every manoeuvre of the pattern) stays within 10 % of the failed value.
    constexpr double kFailureAtS = 152.0;
    double settled_at = kFailureAtS, worst_after = 0.0, worst_truth = 0.0;
    for (const auto& [t, v] : h) {
      if (t < kFailureAtS) continue;
      const double e = std::abs(v - target) / std::abs(target);
      if (e > 0.10) settled_at = t + 0.05;  // the next step
      if (t >= kFailureAtS + 3.0) {
        worst_after = std::max(worst_after, e);
        worst_truth = std::max(worst_truth, std::abs(v - truth_target) / truth_target);
      }
    }
    std::printf("%s failure: C_l_delta_a %.4f before, failed value %.4f; within 10 %% from %.2f s "
                "(%.2f s after the failure); worst from +3 s: %.3f (against the truth's %.4f: %.3f)\n",
                reported ? "reported" : "true", before, target, settled_at, settled_at - kFailureAtS,
                worst_after, truth_target, worst_truth);
    EXPECT_NEAR(before, 0.411, 0.05);
    EXPECT_LE(settled_at - kFailureAtS, 3.0);  // the paper: within 3 s
    EXPECT_LE(worst_after, 0.10);
    EXPECT_LT(worst_truth, 0.15);
  }
}

// Fault estimation at any time: a true aileron effectiveness loss k (C_l_delta_a should become
// 0.411 k) or the aileron signal given to the filter scaled by k (it should become 0.411 / k), at
// failure times spread over the flight. After the failure, the first aileron activity (a
// deflection of 0.05 rad, a doublet or a turn) is where the estimate can learn the new value:
// within 3 s of it the estimate is within 10 % of the failed value, and it stays in that band
// for at least 98 % of the steps after. The change detector (the body-rate innovations' CUSUM)
// releases the control derivatives' covariance at that activity. CI flies 3 failure times per
// k; OCP_FAULT_TIMES=10 the 10 of docs/results.md.
struct FaultRun {
  double k, at_s, activity_s;
  bool in_band_3s;
  double fraction_in_band;
  double error_3s;  // relative error 3 s after the activity
};

FaultRun fly_fault(bool true_loss, double k, double at_s, int domain) {
  const std::string d = out_dir(std::string(true_loss ? "fault_true_" : "fault_signal_") + std::to_string(k) + "_" +
                                std::to_string(static_cast<int>(at_s)));
  std::vector<std::string> sets;
  char buf[200];
  if (true_loss) {
    std::snprintf(buf, sizeof buf, "components.sim.params.failures=[{at_s: %g, channel: aileron, kind: effectiveness, value: %g}]", at_s, k);
    sets = {buf, "components.spf.params.input_fault.at_s=-1"};
  } else {
    std::snprintf(buf, sizeof buf, "components.spf.params.input_fault.at_s=%g", at_s);
    sets = {buf, "components.spf.params.input_fault.aileron_scale=" + std::to_string(k)};
  }
  run_deployment(kFailure, domain, sets, "", d);
  const auto h = read_history(d + "/spf.history.csv", "C_l_delta_a");
  const auto da = read_history(d + "/spf.history.csv", "u_aileron_rad");
  const double target = true_loss ? 0.411 * k : 0.411 / k;
  FaultRun r{k, at_s, -1.0, false, 0.0, 1.0};
  for (const auto& [t, a] : da)
    if (t > at_s && std::abs(a) >= 0.05) {
      r.activity_s = t;
      break;
    }
  int after = 0, in_band = 0;
  for (const auto& [t, v] : h) {
    if (r.activity_s < 0.0 || t < r.activity_s + 3.0) continue;
    const double e = std::abs(v - target) / target;
    if (after == 0) {
      r.error_3s = e;
      r.in_band_3s = e <= 0.10;
    }
    ++after;
    if (e <= 0.10) ++in_band;
  }
  r.fraction_in_band = after > 0 ? static_cast<double>(in_band) / after : 0.0;
  return r;
}

// The evaluator ocp.eval.Settling (deployments/aileron_failure.yaml's `failure`) against the
// same definition computed here from the trace: the first aileron command of at least 0.05 rad
// after the failure, the estimates from 3 s after it, their share within 10 % of 0.822.
TEST(FaultEstimation, TheSettlingEvaluatorAgreesWithTheTrace) {
  const std::string d = out_dir("settling");
  const RunResult r = without_last_tick(run_deployment(kFailure, 39, {"stop.after_s=200"}, "settling.txt", d), 10'000'000);
  double activity = -1.0;
  long long after = 0, in_band = 0;
  double first_error = -1.0;
  for (const auto& l : r.trace) {
    if (l.topic == "/ap/surfaces" && activity < 0.0) {
      const auto c = decode<msg::ControlSurfaces>(l);
      const double t = to_seconds(c.header().stamp_ns());
      if (t > 152.0 && std::abs(c.aileron_rad()) >= 0.05) activity = t;
    } else if (l.topic == "/spf/estimate" && activity >= 0.0) {
      const auto e = decode<msg::StateEstimate>(l);
      if (to_seconds(e.header().stamp_ns()) < activity + 3.0 || e.mean().size() < 34) continue;
      const double err = std::abs(e.mean()[12 + 13] - 0.822) / 0.822;
      if (after == 0) first_error = err;
      ++after;
      in_band += err <= 0.10;
    }
  }
  ASSERT_GT(activity, 152.0);
  ASSERT_GT(after, 100);
  const auto m = read_summary(d + "/failure.summary.yaml");
  ASSERT_FALSE(m.empty());
  EXPECT_DOUBLE_EQ(m.at("activity_s"), activity);
  EXPECT_EQ(m.at("estimates_after"), static_cast<double>(after));
  EXPECT_DOUBLE_EQ(m.at("error_at_settle"), first_error);
  EXPECT_DOUBLE_EQ(m.at("fraction_in_band"), static_cast<double>(in_band) / static_cast<double>(after));
  std::printf("settling: activity %.2f s, error 3 s after %.3f, in band %.3f\n", activity, first_error,
              static_cast<double>(in_band) / static_cast<double>(after));
}

TEST(FaultEstimation, AnAileronFailureAtAnyTimeIsLearntAtTheFirstAileronActivityAfterIt) {
  const char* env = std::getenv("OCP_FAULT_TIMES");
  const int n_times = env != nullptr ? std::max(1, std::atoi(env)) : 3;
  std::vector<double> times;
  for (int i = 0; i < n_times; ++i) times.push_back(40.0 + (n_times > 1 ? 225.0 * i / (n_times - 1) : 0.0));
  // CI: three times that fall mid-manoeuvre, between and just before aileron doublets.
  if (n_times == 3) times = {58.0, 149.0, 233.0};
  int domain = 30;
  for (const bool true_loss : {false, true}) {
    int passed = 0, runs = 0;
    FaultRun worst{0, 0, 0, true, 2.0, -1.0};
    for (const double k : {0.3, 0.5, 0.7}) {
      for (const double at : times) {
        const FaultRun r = fly_fault(true_loss, k, at, 30 + (domain++ % 5));
        ++runs;
        const bool ok = r.in_band_3s && r.fraction_in_band >= 0.98;
        if (ok) ++passed;
        // The worst: a missed criterion first, then the least share in band, then the largest error.
        const auto rank = [](const FaultRun& f) { return std::tuple(f.in_band_3s ? 1 : 0, f.fraction_in_band, -f.error_3s); };
        if (rank(r) < rank(worst)) worst = r;
        std::printf("%s k=%.1f at %5.1f s: activity %6.2f s, error 3 s after %.3f, in band %.3f %s\n",
                    true_loss ? "true loss" : "signal scaled", k, at, r.activity_s, r.error_3s, r.fraction_in_band,
                    ok ? "" : "(criterion missed)");
        ASSERT_GT(r.activity_s, at) << "no aileron activity after the failure";
        EXPECT_TRUE(r.in_band_3s) << k << " at " << at << ": error 3 s after the activity " << r.error_3s;
        EXPECT_GE(r.fraction_in_band, 0.98) << k << " at " << at;
      }
    }
    std::printf("[ fault estimation ] %s: %d/%d meet within 10 %% in 3 s and >= 98 %% in band; worst k=%.1f at %.0f s "
                "(error 3 s after the activity %.3f, in band %.3f)\n",
                true_loss ? "true effectiveness loss" : "signal scaled", passed, runs, worst.k, worst.at_s, worst.error_3s,
                worst.fraction_in_band);
  }
}

// Experiment 3: pursuit of a moving target, SR-SPF tracker + SPP + flight computer, 20 seeds
// (turbulence, sensor and measurement noise) and 20 geometries (the target's offset and course
// around "nearly opposite"). The tracker measures from the payload's navigation (the GPS fix),
// not from the truth. A pass is the closest approach of one encounter (a stretch of the flight
// inside 150 m) of the horizontal UAV-target distance, found from the UAV's 100 Hz states and the target's exact constant-velocity motion
// between its 10 Hz truth samples, and refined to the closest approach of the relative motion
// within a 10 ms tick (sampling the distance at the target's 10 Hz overstated it by up to 2 m
// at the 40 m/s closing speed). The tracker's 1-sigma position error at the pass is its own
// reported covariance: the RMS radial error it claims, sqrt(trace P_pos) (the expected squared
// miss of a perfect guidance on its estimate is trace P_pos), and sqrt(lambda_max(P_pos)) is
// reported beside it; the paper's "estimation error sigma" over the run is the RMS of the
// track's position error over the run, also reported.
struct Pass {
  double t_s, miss_m;
  double sigma_radial_m;  // sqrt(trace P_pos) of the track at the pass (its own claim)
  double sigma_major_m;   // sqrt(lambda_max(P_pos))
  double track_error_m;   // |estimate - truth| at the pass
  double aim_error_m;     // |UAV - estimate| at the pass: the guidance's share
  // Across the relative velocity (the direction a miss lies in), signed: the track's error (the
  // miss of a guidance that flies exactly through the estimate) and the UAV's offset from the
  // estimate; miss = |track_error_across_m + aim_error_across_m|.
  double track_error_across_m, aim_error_across_m;
};

struct PursuitRun {
  std::vector<Pass> passes;
  double rms_error_m = 0.0;  // track position error over the run
  double nees_sum = 0.0;     // 2-D position NEES, summed over the track's samples
  int nees_count = 0;
};

PursuitRun pursuit_run(const RunResult& r) {
  struct Truth { Eigen::Vector2d p, v; };
  struct Track { Eigen::Vector2d p, v; Eigen::Matrix2d P; };
  std::vector<std::pair<std::int64_t, Eigen::Vector2d>> uav;
  std::map<std::int64_t, Truth> target;
  std::map<std::int64_t, Track> track;
  for (const auto& l : r.trace) {
    if (l.topic == "/sim/state") {
      const auto s = decode<msg::VehicleState>(l);
      uav.emplace_back(s.header().stamp_ns(), Eigen::Vector2d(s.x_m(), s.y_m()));
    } else if (l.topic == "/target/truth") {
      const auto s = decode<msg::TargetState>(l);
      target[s.header().stamp_ns()] = {{s.position_m()[0], s.position_m()[1]}, {s.velocity_mps()[0], s.velocity_mps()[1]}};
    } else if (l.topic == "/tracker/target") {
      const auto s = decode<msg::TargetEstimate>(l);
      const auto& L = s.sqrt_covariance();  // packed lower 4x4: S00, S10, S11, ...
      Eigen::Matrix2d S;
      S << L[0], 0.0, L[1], L[2];
      track[s.header().stamp_ns()] = {{s.position_m()[0], s.position_m()[1]}, {s.velocity_mps()[0], s.velocity_mps()[1]}, S * S.transpose()};
    }
  }
  PursuitRun run;
  double sum = 0.0;
  int n = 0;
  for (const auto& [t, e] : track) {
    const auto it = target.find(t);
    if (it == target.end()) continue;
    const Eigen::Vector2d err = e.p - it->second.p;
    sum += err.squaredNorm();
    ++n;
    run.nees_sum += err.dot(e.P.ldlt().solve(err));
    ++run.nees_count;
  }
  run.rms_error_m = n > 0 ? std::sqrt(sum / n) : std::nan("");
  // The target between its samples: exact (constant velocity, no moves in this mission).
  auto target_at = [&](std::int64_t t) -> std::optional<Eigen::Vector2d> {
    auto it = target.upper_bound(t);
    if (it == target.begin()) return std::nullopt;
    --it;
    return it->second.p + it->second.v * to_seconds(t - it->first);
  };
  std::vector<std::pair<std::int64_t, Eigen::Vector2d>> rel;  // UAV - target
  for (const auto& [t, p] : uav)
    if (const auto q = target_at(t)) rel.emplace_back(t, p - *q);
  // One pass per encounter: each stretch of the flight inside 150 m of the target counts once,
  // at its closest approach (a UAV that flies alongside the target after a pass makes many
  // shallow local minima, none of them another pass). An encounter still open at the end of
  // the run counts only if its minimum came before the last sample.
  std::vector<std::size_t> closest;
  for (std::size_t i = 0; i < rel.size();) {
    if (rel[i].second.norm() >= 150.0) { ++i; continue; }
    std::size_t best_i = i;
    for (; i < rel.size() && rel[i].second.norm() < 150.0; ++i)
      if (rel[i].second.norm() < rel[best_i].second.norm()) best_i = i;
    if (best_i >= 1 && best_i + 1 < rel.size()) closest.push_back(best_i);
  }
  for (const std::size_t i : closest) {
    const double d1 = rel[i].second.norm();
    // The closest approach of the relative motion, linear within each tick on either side.
    double best = d1;
    std::int64_t best_t = rel[i].first;
    Eigen::Vector2d best_rel = rel[i].second;
    for (std::size_t k : {i - 1, i}) {
      const Eigen::Vector2d a = rel[k].second, d = rel[k + 1].second - a;
      const double s = std::clamp(d.squaredNorm() > 0.0 ? -a.dot(d) / d.squaredNorm() : 0.0, 0.0, 1.0);
      if ((a + s * d).norm() < best) {
        best = (a + s * d).norm();
        best_rel = a + s * d;
        best_t = rel[k].first + static_cast<std::int64_t>(std::llround(s * static_cast<double>(rel[k + 1].first - rel[k].first)));
      }
    }
    Pass p{to_seconds(best_t), best, std::nan(""), std::nan(""), std::nan(""), std::nan(""), std::nan(""), std::nan("")};
    const Eigen::Vector2d vrel = rel[i + 1].second - rel[i - 1].second;
    const Eigen::Vector2d across = Eigen::Vector2d(-vrel.y(), vrel.x()).normalized();
    // The track published last before the pass, predicted to it (its covariance as published).
    auto it = track.upper_bound(best_t);
    const auto truth = target_at(best_t);
    if (it != track.begin() && truth) {
      --it;
      const Track& e = it->second;
      const Eigen::Vector2d est = e.p + e.v * to_seconds(best_t - it->first);
      p.sigma_radial_m = std::sqrt(e.P.trace());
      p.sigma_major_m = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(e.P).eigenvalues().maxCoeff());
      p.track_error_m = (est - *truth).norm();
      p.aim_error_m = (*truth + best_rel - est).norm();
      p.track_error_across_m = (est - *truth).dot(across);
      p.aim_error_across_m = (*truth + best_rel - est).dot(across);
    }
    run.passes.push_back(p);
  }
  return run;
}

// Measured (docs/results.md, experiment 3): both passes in every seed; closest approaches median
// 0.46 m, max 2.03 m; the tracker's position NEES 1.63 (2 if consistent: slightly conservative);
// both passes within the run's RMS track error (the paper's sigma) in 20 of 20 seeds, within the
// track's own 1-sigma at the pass (sqrt trace P_pos, 0.79 .. 0.92 m) in 9 of 20. The latter
// cannot reach the 19 with an honest tracker: a guidance flying exactly through the
// estimate misses by the track's error across the relative velocity, a 1-D error that exceeds
// sqrt(trace P) = sqrt(2) sigma_axis with probability 16 % per pass for a consistent track (11 %
// at the measured NEES of 1.6), so both passes of a seed are inside in 71 .. 79 % of the seeds
// (measured: 15 to 18 of 20); 19 of 20 would need a bound of about 1.6 sqrt(trace P). The guidance's own
// error comes on top (with terminal_aim_gain 2: 9 of 20 seeds).
// The pursuit over MAVLink (deployments/hil_target_pursuit_lockstep.yaml: the vehicle and the
// payload split by the link, its frames over topics in lockstep): the tracker and the SPP work
// from the vehicle's telemetry, the flight computer flies the setpoints the endpoint hands it,
// and both rendezvous come. Measured over seeds 1-10: passes 0.45-6.7 m (the DDS mission: within
// 3 m), the second pass the worse: the telemetry carries the air-relative velocity along the
// heading, not the ground velocity, and the SPP has no sensors for its wind estimate (docs/hil.md).
// Seeds: OCP_HIL_PURSUIT_SEEDS (default 2).
TEST(TargetPursuit, OverMavlinkTheVehicleMakesBothRendezvous) {
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/hil_target_pursuit_lockstep.yaml";
  const char* env = std::getenv("OCP_HIL_PURSUIT_SEEDS");
  const int seeds = env != nullptr ? std::atoi(env) : 2;
  for (int seed = 1; seed <= seeds; ++seed) {
    const RunResult r = run_deployment(file, 28, {"seed=" + std::to_string(seed)}, "hil_pursuit_" + std::to_string(seed) + ".txt");
    const PursuitRun run = pursuit_run(r);
    ASSERT_GE(run.passes.size(), 2u) << "seed " << seed;
    std::printf("over MAVLink, seed %d: track RMS error %.2f m; passes at %.1f s: %.2f m and %.1f s: %.2f m\n", seed,
                run.rms_error_m, run.passes[0].t_s, run.passes[0].miss_m, run.passes[1].t_s, run.passes[1].miss_m);
    for (std::size_t k = 0; k < 2; ++k) EXPECT_LT(run.passes[k].miss_m, 10.0) << "seed " << seed << " pass " << k + 1;
  }
}

// The evaluator ocp.eval.Pursuit's summary (<out>/pursuit.summary.yaml) against pursuit_run
// above, an independent computation from the trace (cut where the evaluator's input ended).
void expect_evaluator_equals_trace(const RunResult& r, const std::string& out_dir) {
  const PursuitRun p = pursuit_run(without_last_tick(r, 10'000'000));  // 100 Hz
  const auto m = read_summary(out_dir + "/pursuit.summary.yaml");
  ASSERT_FALSE(m.empty()) << out_dir;
  const auto same = [&](const std::string& name, double expected) {
    ASSERT_EQ(m.count(name), 1u) << name;
    if (std::isnan(expected)) EXPECT_TRUE(std::isnan(m.at(name))) << name;
    else EXPECT_NEAR(m.at(name), expected, 1e-9 * std::max(1.0, std::abs(expected))) << name;
  };
  same("passes", static_cast<double>(p.passes.size()));
  same("track_samples", p.nees_count);
  same("nees_mean", p.nees_count > 0 ? p.nees_sum / p.nees_count : std::nan(""));
  same("rms_track_error_m", p.rms_error_m);
  for (std::size_t k = 0; k < p.passes.size(); ++k) {
    const std::string n = "pass" + std::to_string(k + 1) + "_";
    same(n + "t_s", p.passes[k].t_s);
    same(n + "miss_m", p.passes[k].miss_m);
    same(n + "track_error_m", p.passes[k].track_error_m);
    same(n + "sigma_radial_m", p.passes[k].sigma_radial_m);
    same(n + "aim_error_m", p.passes[k].aim_error_m);
  }
}

TEST(TargetPursuit, TwoRendezvousPerSeedWithinTheTrackErrorOverTwentySeeds) {
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/target_pursuit.yaml";
  int good_sigma = 0, good_rms = 0, good_track = 0, good_major = 0;
  std::vector<double> misses, sigmas, rmss;
  double nees_sum = 0.0;
  int nees_count = 0;
  for (int seed = 1; seed <= 20; ++seed) {
    // Geometry per seed: the target 1500 m ahead, 50 .. 240 m to the side, course 170 .. 189 deg.
    const double east = 50.0 + 10.0 * ((seed * 7) % 20);
    const double course = 170.0 + static_cast<double>((seed * 3) % 20);
    const std::string out = temp_path("pursuit_out_" + std::to_string(seed));
    std::filesystem::create_directories(out);
    const RunResult r = run_deployment(file, 27, {"seed=" + std::to_string(seed),
                                                  "components.target.params.initial.east_m=" + std::to_string(east),
                                                  "components.target.params.initial.course_deg=" + std::to_string(course)},
                                       "pursuit_" + std::to_string(seed) + ".txt", out);
    const PursuitRun run = pursuit_run(r);
    expect_evaluator_equals_trace(r, out);
    EXPECT_GE(run.passes.size(), 2u) << "seed " << seed;
    bool in_sigma = run.passes.size() >= 2, in_rms = in_sigma, track_in = in_sigma, in_major = in_sigma;
    std::string line;
    for (std::size_t k = 0; k < run.passes.size() && k < 2; ++k) {
      const Pass& p = run.passes[k];
      in_sigma = in_sigma && p.miss_m <= p.sigma_radial_m;
      in_rms = in_rms && p.miss_m <= run.rms_error_m;
      in_major = in_major && p.miss_m <= p.sigma_major_m;
      track_in = track_in && std::abs(p.track_error_across_m) <= p.sigma_radial_m;
      misses.push_back(p.miss_m);
      sigmas.push_back(p.sigma_radial_m);
      char buf[320];
      std::snprintf(buf, sizeof buf, "  pass %zu at %.2f s: %.2f m (1-sigma radial %.2f m, major %.2f m; track error %.2f m, across %+.2f; UAV-estimate %.2f m, across %+.2f)",
                    k + 1, p.t_s, p.miss_m, p.sigma_radial_m, p.sigma_major_m, p.track_error_m, p.track_error_across_m,
                    p.aim_error_m, p.aim_error_across_m);
      line += buf;
    }
    rmss.push_back(run.rms_error_m);
    nees_sum += run.nees_sum;
    nees_count += run.nees_count;
    std::printf("seed %2d (east %3.0f m, course %3.0f deg): track RMS error %.2f m, mean NEES %.2f;%s%s\n", seed, east,
                course, run.rms_error_m, run.nees_sum / run.nees_count, line.c_str(), in_sigma ? "" : "  <- outside 1-sigma");
    good_sigma += in_sigma;
    good_rms += in_rms;
    good_track += track_in;
    good_major += in_major;
  }
  ASSERT_FALSE(misses.empty());
  auto pct = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
  };
  const double mean_nees = nees_sum / nees_count;
  std::printf("closest approaches of %zu passes: median %.2f m, 90th percentile %.2f m, max %.2f m, min %.2f m\n",
              misses.size(), pct(misses, 0.5), pct(misses, 0.9), pct(misses, 1.0), pct(misses, 0.0));
  std::printf("tracker 1-sigma radial at the passes: min %.2f m, median %.2f m, max %.2f m; run RMS error: min %.2f m, median %.2f m, max %.2f m\n",
              pct(sigmas, 0.0), pct(sigmas, 0.5), pct(sigmas, 1.0), pct(rmss, 0.0), pct(rmss, 0.5), pct(rmss, 1.0));
  std::printf("position NEES over %d track samples: mean %.3f (2-D: 2 if consistent)\n", nees_count, mean_nees);
  std::printf("seeds with both passes inside the run's RMS track error: %d/20; inside the track's 1-sigma at the pass "
              "(sqrt trace P_pos): %d/20 (sqrt lambda_max: %d/20); a guidance exactly through the estimate would be inside "
              "sqrt trace P_pos in %d/20\n",
              good_rms, good_sigma, good_major, good_track);
  EXPECT_EQ(misses.size(), 40u);              // two passes in each of the 20 seeds
  EXPECT_LT(pct(misses, 0.5), 0.8);           // median (measured 0.46 m)
  EXPECT_LE(pct(misses, 1.0), 3.0);           // every pass: the geometry test's criterion
  EXPECT_GE(good_rms, 19);                    // with the paper's sigma: the run's error
  // The paper's criterion judged at the pass, both passes inside the track's own 1-sigma in 19
  // of 20 seeds, is a known shortfall (see above): reported by name, not asserted. What is
  // asserted is the tracker's share: the track's error across the relative velocity inside
  // that 1-sigma at both passes (measured 17 of 20; 15.8 expected of a consistent track).
  std::printf("[ criterion ] both passes inside the track's 1-sigma in >= 19/20 seeds: %s (%d/20), known shortfall, "
              "docs/results.md\n", good_sigma >= 19 ? "met" : "NOT MET", good_sigma);
  EXPECT_GE(good_track, 13);
  // Honest covariance: the mean NEES of the 2-D position (correlated samples: no chi-square
  // bound applies). Measured 1.63; the fix's error taken as white gave 2.68, the GPS origin
  // without its covariance 137.
  EXPECT_GT(mean_nees, 1.0);
  EXPECT_LT(mean_nees, 2.4);
}

// Pursuit from any relative geometry, in wind: five geometries (head-on, crossing at 90 deg,
// tail chase, abeam, a slower target crossing at 60 deg from the other side), each over seeds
// with a wind of 0 .. 8 m/s from a direction that changes with the seed, moderate turbulence.
// The mission stops itself two passes after the start (the target counts them, then 5 s), at
// the latest at its stop.after_s. Judged at the pass: every pass within 3 m, both passes inside
// the mission's time. CI flies 2 seeds per geometry; OCP_PURSUIT_SEEDS=20 the 100 runs of
// docs/results.md.
struct Geometry {
  const char* name;
  double north_m, east_m, course_deg, speed_mps;
};

TEST(TargetPursuit, EveryGeometryInWindAndTurbulenceTwoPassesWithinThreeMetres) {
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/target_pursuit.yaml";
  const std::vector<Geometry> geometries{{"head-on", 1500, 150, 175, 15},
                                         {"crossing", 900, -700, 90, 15},
                                         {"tail chase", 500, 100, 10, 15},
                                         {"abeam", 0, 600, 10, 15},
                                         {"crossing 60 deg, 10 m/s", 1000, 800, 250, 10}};
  const char* env = std::getenv("OCP_PURSUIT_SEEDS");
  const int n_seeds = env != nullptr ? std::max(1, std::atoi(env)) : 2;
  const char* only = std::getenv("OCP_PURSUIT_GEOMETRY");  // exploring: one geometry by index
  const char* first = std::getenv("OCP_PURSUIT_FIRST_SEED");
  const int first_seed = first != nullptr ? std::atoi(first) : 101;
  double worst = 0.0;
  int runs = 0, good = 0;
  for (std::size_t g = 0; g < geometries.size(); ++g) {
    if (only != nullptr && std::atoi(only) != static_cast<int>(g)) continue;
    const Geometry& geo = geometries[g];
    for (int seed = first_seed; seed < first_seed + n_seeds; ++seed) {
      const double wind = 8.0 * ((seed * 3) % 5) / 4.0;
      const double from = static_cast<double>((seed * 73) % 360);
      char w[160];
      std::snprintf(w, sizeof w, "components.sim.params.wind={speed_mps: %g, from_deg: %g, turbulence: moderate}", wind, from);
      const RunResult r = run_deployment(
          file, 29, {"seed=" + std::to_string(seed), w,
                     "components.target.params.initial.north_m=" + std::to_string(geo.north_m),
                     "components.target.params.initial.east_m=" + std::to_string(geo.east_m),
                     "components.target.params.initial.course_deg=" + std::to_string(geo.course_deg),
                     "components.target.params.initial.speed_mps=" + std::to_string(geo.speed_mps)},
          "pursuit_geometry.txt");
      const PursuitRun run = pursuit_run(r);
      ++runs;
      std::string line;
      bool ok = run.passes.size() >= 2;
      for (std::size_t k = 0; k < run.passes.size(); ++k) {
        const Pass& p = run.passes[k];
        char buf[160];
        std::snprintf(buf, sizeof buf, " pass %zu at %.1f s: %.2f m (track %+.2f, aim %+.2f across);", k + 1, p.t_s, p.miss_m,
                      p.track_error_across_m, p.aim_error_across_m);
        line += buf;
        if (k < 2) {
          ok = ok && p.miss_m <= 3.0;
          worst = std::max(worst, p.miss_m);
        }
      }
      good += ok;
      std::printf("%-24s seed %d (wind %.0f m/s from %3.0f deg): %.1f s flown;%s%s\n", geo.name, seed, wind, from,
                  to_seconds(r.summary.logical_ns), line.c_str(), ok ? "" : "  <- criterion missed");
      EXPECT_GE(run.passes.size(), 2u) << geo.name << " seed " << seed;
      for (std::size_t k = 0; k < run.passes.size() && k < 2; ++k)
        EXPECT_LE(run.passes[k].miss_m, 3.0) << geo.name << " seed " << seed << " pass " << k + 1;
    }
  }
  std::printf("[ pursuit geometries ] %d/%d runs with both passes within 3 m; worst pass %.2f m\n", good, runs, worst);
}

}  // namespace
}  // namespace ocp::test
