// The pop-up obstacle missions (deployments/popup_avoidance*.yaml; the paper, DOI 10.2514/1.29719,
// "Pop-Up Obstacle Avoidance Using NMPC + SR-ESMF + SPP"), in this process (lockstep, real Fast
// DDS): NMPC + SR-ESMF + SPP round a 30 m cylinder placed 200 m ahead of the UAV.
//
// Per run, from the trace: the true aircraft's and the whole SR-ESMF position set's clearance
// from the obstacle cylinder (radius + half span) at every simulated step / set, the set's
// containment of the truth, the peak aileron command against its limit, the time from the
// pop-up until the track is recovered (within 5 m of the original line, course over ground
// within 10 deg, for 5 s), and the NMPC's status: every plan that says feasible meets eq. (25).
//
// Seeds: OCP_POPUP_SEEDS (default 2; the 20: OCP_POPUP_SEEDS=20), from
// OCP_POPUP_FIRST_SEED (default 1).
#include "../ocp_core/test/test_util.hpp"

#include "sim/aircraft/aircraft_model.hpp"

#include <ocp/msg/control_traits.hpp>
#include <ocp/msg/estimation_traits.hpp>
#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <vector>

namespace ocp::test {
namespace {

using namespace ocp::aircraft;
using Vec = Eigen::VectorXd;
constexpr double kHalfSpan = 1.52;  // Table 1: 3.04 m span
constexpr double kDeg = std::numbers::pi / 180.0;

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::atoi(v) : fallback;
}

struct PopupRun {
  bool obstacle_seen = false;
  double obstacle_n = 0.0, obstacle_e = 0.0, obstacle_r = 0.0, popup_s = 0.0;
  double track_heading = 0.0;                    // the original track: north through x = y = 0
  double min_clearance_m = 1e300;                // truth: distance to the axis - radius - half span
  double min_set_clearance_m = 1e300;            // the ESMF position set at each GPS fix (the NMPC's): its nearest point, the same
  double min_any_set_clearance_m = 1e300;        // every set's ellipse, between fixes too
  double min_box_clearance_m = 1e300;            // every set's position box (the whole of it), from the pop-up on
  int boxes = 0, boxes_holding = 0;              // sets with a position box; those whose box holds the true north, east
  double max_box_half_width_m = 0.0, median_box_half_width_m = 0.0;
  std::vector<double> box_half_widths;
  int sets = 0, sets_holding = 0, sets_flagged = 0, unflagged = 0, unflagged_holding = 0;
  double peak_aileron_rad = 0.0;
  double recovery_s = -1.0;                      // from the pop-up
  double max_offset_m = 0.0;                     // largest distance from the original track
  int statuses = 0, feasible = 0, fallback = 0, contraction_violated = 0, budget = 0;
  double max_solve_ms = 0.0, median_solve_ms = 0.0;
  std::vector<Eigen::Vector2d> track;            // the truth's positions at 10 Hz
  double c_l_delta_a_at_popup = std::nan("");    // the SR-SPF's estimate, when it runs (Table 2: 0.411)
};

double aileron_limit_rad() { return 0.35; }

PopupRun popup_run(const RunResult& r) {
  PopupRun run;
  std::vector<std::pair<double, Vec>> truth;
  std::vector<double> solve_ms;
  for (const auto& l : r.trace) {
    if (l.topic == "/ground/commands") {
      const auto c = decode<msg::GroundCommand>(l);
      if (c.command() == msg::kCmdPopupObstacle) {
        run.obstacle_seen = true;
        run.obstacle_n = c.args()[0], run.obstacle_e = c.args()[1], run.obstacle_r = c.args()[2];
        run.popup_s = to_seconds(c.header().stamp_ns());
      }
    } else if (l.topic == "/sim/state") {
      const auto s = decode<msg::VehicleState>(l);
      Vec x(12);
      x(kV) = s.airspeed_mps(), x(kAlpha) = s.alpha_rad(), x(kQ) = s.q_radps(), x(kTheta) = s.theta_rad();
      x(kP) = s.p_radps(), x(kPhi) = s.phi_rad(), x(kR) = s.r_radps(), x(kPsi) = s.psi_rad();
      x(kBeta) = s.beta_rad(), x(kX) = s.x_m(), x(kY) = s.y_m(), x(kH) = s.h_m();
      truth.emplace_back(to_seconds(s.header().stamp_ns()), x);
    } else if (l.topic == "/ap/surfaces") {  // what the plant is commanded (the NMPC's, passed through, or the flight computer's)
      const auto c = decode<msg::ControlSurfaces>(l);
      if (run.obstacle_seen && to_seconds(c.header().stamp_ns()) >= run.popup_s)
        run.peak_aileron_rad = std::max(run.peak_aileron_rad, std::abs(c.aileron_rad()));
    } else if (l.topic == "/spf/estimate") {
      const auto e = decode<msg::StateEstimate>(l);
      if (!run.obstacle_seen && e.mean().size() >= 34) run.c_l_delta_a_at_popup = e.mean()[12 + 13];
    } else if (l.topic == "/nmpc/status") {
      const auto s = decode<msg::NmpcStatus>(l);
      ++run.statuses;
      const bool feasible = (s.flags() & msg::kNmpcFeasible) != 0;
      run.feasible += feasible;
      run.fallback += (s.flags() & msg::kNmpcFallback) != 0;
      run.budget += (s.flags() & msg::kNmpcBudget) != 0;
      if (feasible && (s.flags() & msg::kNmpcContractionMet) == 0) ++run.contraction_violated;
      solve_ms.push_back(1e3 * s.solve_time_s());
    }
  }
  // The ESMF sets: each against the truth at its state time, and its position ellipse's
  // nearest point to the obstacle axis.
  std::set<std::int64_t> fixes;  // report times with a GPS fix
  for (const auto& l : r.trace)
    if (l.topic == "/sim/sensors") {
      const auto m = decode<msg::SensorReport>(l);
      if ((m.valid_mask() & msg::kSensorGps) != 0) fixes.insert(m.header().stamp_ns());
    }
  std::size_t ti = 0;
  for (const auto& l : r.trace) {
    if (l.topic != "/esmf/set") continue;
    const auto m = decode<msg::EllipsoidalSet>(l);
    ++run.sets;
    if (m.status() != 0) {
      ++run.sets_flagged;
      if (m.status() & msg::kSetInvalid) continue;
    }
    const double t = to_seconds(m.state_time_ns());
    while (ti + 1 < truth.size() && truth[ti].first < t - 1e-9) ++ti;
    if (ti >= truth.size() || std::abs(truth[ti].first - t) > 1e-6) continue;
    Vec c(12);
    for (int i = 0; i < 12; ++i) c(i) = m.center()[static_cast<std::size_t>(i)];
    Eigen::MatrixXd L = Eigen::MatrixXd::Zero(12, 12);
    std::size_t k = 0;
    for (int i = 0; i < 12; ++i)
      for (int j = 0; j <= i; ++j) L(i, j) = m.sqrt_shape()[k++];
    Vec e = truth[ti].second - c;
    e(kPsi) = std::remainder(e(kPsi), 2.0 * std::numbers::pi);
    const double level = L.triangularView<Eigen::Lower>().solve(e).squaredNorm();
    run.sets_holding += level <= 1.0 + 1e-9;
    const Eigen::Vector2d bc(m.position_box_center_m()[0], m.position_box_center_m()[1]);
    const Eigen::Vector2d bh(m.position_box_half_width_m()[0], m.position_box_half_width_m()[1]);
    if (bc.allFinite() && bh.allFinite()) {
      ++run.boxes;
      const Eigen::Vector2d p(truth[ti].second(kX), truth[ti].second(kY));
      run.boxes_holding += ((p - bc).cwiseAbs().array() <= bh.array()).all();
      run.max_box_half_width_m = std::max(run.max_box_half_width_m, bh.maxCoeff());
      run.box_half_widths.push_back(bh.maxCoeff());
      if (run.obstacle_seen && t >= run.popup_s) {
        // The box's point nearest the obstacle axis.
        const Eigen::Vector2d axis(run.obstacle_n, run.obstacle_e);
        const Eigen::Vector2d nearest = axis.cwiseMax(bc - bh).cwiseMin(bc + bh);
        run.min_box_clearance_m = std::min(run.min_box_clearance_m, (axis - nearest).norm() - run.obstacle_r - kHalfSpan);
      }
    }
    if (m.status() == 0) {
      ++run.unflagged;
      run.unflagged_holding += level <= 1.0 + 1e-9;
    }
    if (run.obstacle_seen && t >= run.popup_s) {
      Eigen::Vector2d d(run.obstacle_n - c(kX), run.obstacle_e - c(kY));
      const double dist = d.norm();
      d /= dist;
      const double support = (L.row(kX) * d.x() + L.row(kY) * d.y()).norm();
      const double clearance = dist - support - run.obstacle_r - kHalfSpan;
      run.min_any_set_clearance_m = std::min(run.min_any_set_clearance_m, clearance);
      if (fixes.count(m.state_time_ns())) run.min_set_clearance_m = std::min(run.min_set_clearance_m, clearance);
    }
  }
  std::sort(run.box_half_widths.begin(), run.box_half_widths.end());
  if (!run.box_half_widths.empty()) run.median_box_half_width_m = run.box_half_widths[run.box_half_widths.size() / 2];
  std::sort(solve_ms.begin(), solve_ms.end());
  if (!solve_ms.empty()) {
    run.median_solve_ms = solve_ms[solve_ms.size() / 2];
    run.max_solve_ms = solve_ms.back();
  }
  // Truth: clearance at every simulated step after the pop-up, offset from the track, recovery.
  double good_since = -1.0;
  bool passed = false;
  std::vector<std::pair<double, Eigen::Vector2d>> course_from;
  for (const auto& [t, x] : truth) {
    if (std::fmod(t + 1e-9, 0.1) < 0.01) run.track.emplace_back(x(kX), x(kY));
    if (!run.obstacle_seen || t < run.popup_s) continue;
    run.min_clearance_m = std::min(run.min_clearance_m, std::hypot(x(kX) - run.obstacle_n, x(kY) - run.obstacle_e) - run.obstacle_r - kHalfSpan);
    const double offset = std::abs(x(kY));
    run.max_offset_m = std::max(run.max_offset_m, offset);
    passed = passed || x(kX) > run.obstacle_n;
    // The course over ground (in wind the heading crabs), from the position 0.1 s before.
    if (course_from.empty() || t - course_from.back().first >= 0.1 - 1e-9) course_from.emplace_back(t, Eigen::Vector2d(x(kX), x(kY)));
    double course = 0.0;
    if (course_from.size() >= 2) {
      const Eigen::Vector2d d = course_from.back().second - course_from[course_from.size() - 2].second;
      course = std::atan2(d.y(), d.x());
    }
    const bool on_track = passed && offset < 5.0 && std::abs(course) < 10.0 * kDeg;
    if (!on_track) {
      good_since = -1.0;
    } else if (good_since < 0.0) {
      good_since = t;
    } else if (t - good_since >= 5.0 && run.recovery_s < 0.0) {
      run.recovery_s = good_since - run.popup_s;
    }
  }
  return run;
}

// The evaluator ocp.eval.Popup's summary (<out>/popup.summary.yaml) against popup_run above,
// an independent computation from the trace. The evaluator sees what was delivered before the
// run's last tick, so the trace is cut there.
void expect_evaluator_equals_trace(const RunResult& r, const std::string& out_dir) {
  const PopupRun p = popup_run(without_last_tick(r, 10'000'000));  // 100 Hz
  const auto m = read_summary(out_dir + "/popup.summary.yaml");
  ASSERT_FALSE(m.empty()) << out_dir;
  const auto same = [&](const char* name, double expected) {
    ASSERT_EQ(m.count(name), 1u) << name;
    if (std::isnan(expected)) EXPECT_TRUE(std::isnan(m.at(name))) << name;
    else EXPECT_NEAR(m.at(name), expected, 1e-9 * std::max(1.0, std::abs(expected))) << name;
  };
  same("obstacle_seen", p.obstacle_seen ? 1.0 : 0.0);
  same("popup_s", p.popup_s);
  same("min_clearance_m", p.min_clearance_m);
  same("min_box_clearance_m", p.min_box_clearance_m);
  same("min_ellipse_clearance_m", p.min_any_set_clearance_m);
  same("max_offset_m", p.max_offset_m);
  same("recovery_s", p.recovery_s < 0.0 ? std::nan("") : p.recovery_s);
  same("peak_aileron_rad", p.peak_aileron_rad);
  same("peak_aileron_of_limit", p.peak_aileron_rad / aileron_limit_rad());
  same("sets", p.sets);
  same("sets_holding", p.sets_holding);
  same("sets_flagged", p.sets_flagged);
  same("unflagged", p.unflagged);
  same("unflagged_holding", p.unflagged_holding);
  same("boxes", p.boxes);
  same("boxes_holding", p.boxes_holding);
  same("max_box_half_width_m", p.max_box_half_width_m);
  same("nmpc_status", p.statuses);
  same("nmpc_feasible", p.feasible);
  same("nmpc_fallbacks", p.fallback);
  same("nmpc_budget_hits", p.budget);
  same("nmpc_contraction_violations", p.contraction_violated);
}

void print(const char* name, int seed, const PopupRun& p) {
  std::printf("%s seed %d: clearance %.2f m (position box %.2f m, box holding %d/%d, half-width median %.2f m, largest %.2f m; ellipse at the fixes %.2f m, any ellipse %.2f m), "
              "sets holding %d/%d (flagged %d), peak aileron %.3f rad (%.0f %% of limit), "
              "max offset %.1f m, recovered %.1f s after the pop-up; NMPC %d solves, %d feasible, %d fallback, %d budget, "
              "solve median %.2f ms max %.2f ms\n",
              name, seed, p.min_clearance_m, p.min_box_clearance_m, p.boxes_holding, p.boxes, p.median_box_half_width_m, p.max_box_half_width_m,
              p.min_set_clearance_m, p.min_any_set_clearance_m, p.sets_holding, p.sets, p.sets_flagged, p.peak_aileron_rad,
              100.0 * p.peak_aileron_rad / aileron_limit_rad(), p.max_offset_m, p.recovery_s, p.statuses, p.feasible, p.fallback,
              p.budget, p.median_solve_ms, p.max_solve_ms);
}

TEST(PopupAvoidance, EverySeedClearsTheObstacleWithTheWholeSetAndRecoversTheTrack) {
  const char* mission = std::getenv("OCP_POPUP_MISSION");  // exploring: another descriptor
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/" + (mission != nullptr ? mission : "popup_avoidance") + ".yaml";
  const int n = env_int("OCP_POPUP_SEEDS", 2), first = env_int("OCP_POPUP_FIRST_SEED", 1);
  double worst = 1e300, worst_set = 1e300, worst_recovery = 0.0, peak = 0.0;
  int avoided = 0;
  for (int seed = first; seed < first + n; ++seed) {
    std::vector<std::string> sets{"seed=" + std::to_string(seed)};
    if (const char* extra = std::getenv("OCP_POPUP_SET")) sets.push_back(extra);  // exploring
    const std::string out = temp_path("popup_out_" + std::to_string(seed));
    std::filesystem::create_directories(out);
    const RunResult r = run_deployment(file, 31, sets, "popup.txt", out);
    const PopupRun p = popup_run(r);
    print("popup_avoidance", seed, p);
    expect_evaluator_equals_trace(r, out);
    ASSERT_TRUE(p.obstacle_seen);
    EXPECT_GT(p.min_clearance_m, 0.0) << "seed " << seed;
    EXPECT_GT(p.boxes, 0) << "seed " << seed;
    EXPECT_EQ(p.boxes_holding, p.boxes) << "seed " << seed;
    EXPECT_GT(p.min_box_clearance_m, 0.0) << "seed " << seed << ": the whole position set";
    EXPECT_EQ(p.unflagged_holding, p.unflagged) << "seed " << seed;
    EXPECT_EQ(p.contraction_violated, 0) << "seed " << seed;
    EXPECT_GE(p.recovery_s, 0.0) << "seed " << seed << ": the track is not recovered";
    avoided += p.min_clearance_m > 0.0 && p.min_box_clearance_m > 0.0;
    worst = std::min(worst, p.min_clearance_m);
    worst_set = std::min(worst_set, p.min_box_clearance_m);
    worst_recovery = std::max(worst_recovery, p.recovery_s);
    peak = std::max(peak, p.peak_aileron_rad);
  }
  std::printf("[ popup ] %d/%d avoided (aircraft and the whole position set); least clearance %.2f m, of the set %.2f m; peak aileron %.3f rad "
              "(%.0f %% of the limit); longest recovery %.1f s\n",
              avoided, n, worst, worst_set, peak, 100.0 * peak / aileron_limit_rad(), worst_recovery);
}

// clock.threads: the components due at a tick shared among 2 or 3 threads publish exactly what
// one thread publishes, over the pop-up and the avoidance (NMPC, SR-ESMF and SPP due at the
// same ticks). The NMPC status's solve time is wall time and left out of the comparison.
TEST(PopupAvoidance, SharingTicksAmongThreadsChangesNoOutput) {
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/popup_avoidance.yaml";
  const auto outputs = [&](int threads) {
    const RunResult r = run_deployment(file, 43, {"stop.after_s=35", "clock.threads=" + std::to_string(threads)},
                                       "threads" + std::to_string(threads) + ".txt");
    EXPECT_EQ(r.summary.threads, threads);
    if (threads > 1) EXPECT_GT(r.summary.shared_ticks, 300u) << threads << " threads";
    else EXPECT_EQ(r.summary.shared_ticks, 0u);
    auto topics = by_topic(r.trace);
    auto& order = topics["(the trace's order of topics)"];  // held per component, written in descriptor order
    for (const auto& l : r.trace) order.emplace_back(l.topic.begin(), l.topic.end());
    for (auto& cdr : topics["/nmpc/status"]) {
      msg::NmpcStatus st = decode<msg::NmpcStatus>(TraceLine{"/nmpc/status", cdr});
      char fields[256];
      std::snprintf(fields, sizeof fields, "%u %u %u %a %a %a %u %u %a %a", st.result(), st.flags(), st.fallback(),
                    st.cost(), st.max_violation(), st.contraction_ratio(), st.evaluations(), st.active_constraints(),
                    st.min_clearance_m(), st.obstacle_margin_m());
      cdr.assign(fields, fields + std::strlen(fields));
    }
    return topics;
  };
  const auto one = outputs(1);
  ASSERT_GT(one.count("/nmpc/status"), 0u);
  ASSERT_GT(one.at("/nmpc/status").size(), 600u);
  ASSERT_GT(one.count("/esmf/set"), 0u);
  for (const int threads : {2, 3}) {
    const auto many = outputs(threads);
    ASSERT_EQ(many.size(), one.size()) << threads << " threads";
    for (const auto& [topic, samples] : one) {
      ASSERT_EQ(many.count(topic), 1u) << topic;
      EXPECT_TRUE(many.at(topic) == samples) << topic << " differs with " << threads << " threads";
    }
  }
}

// The way-point variant (deployments/popup_avoidance_waypoints.yaml, experiment 5): the NMPC's
// positions as way points to the flight computer in a 12 m/s wind with gusts to 20 m/s, the
// approach (north) at five headings to the wind: the simulator's wind and the wind the SR-ESMF
// and the NMPC are told, set together from one angle. Seeds per heading: OCP_POPUP_HEADING_SEEDS
// (default 1; the 4: OCP_POPUP_HEADING_SEEDS=4).
TEST(PopupAvoidance, WayPointsThroughTheFlightComputerAvoidAtFiveHeadingsToTheWind) {
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/popup_avoidance_waypoints.yaml";
  const int n = env_int("OCP_POPUP_HEADING_SEEDS", 1), first = env_int("OCP_POPUP_FIRST_SEED", 1);
  int runs = 0, avoided = 0, set_avoided = 0;
  double worst = 1e300, worst_set = 1e300, worst_recovery = 0.0;
  std::vector<double> headings{240.0, 0.0, 90.0, 180.0, 300.0};
  if (const char* only = std::getenv("OCP_POPUP_HEADINGS")) {  // exploring: e.g. "180,90"
    headings.clear();
    for (std::string rest = only; !rest.empty();) {
      const std::size_t comma = rest.find(',');
      headings.push_back(std::stod(rest.substr(0, comma)));
      rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
    }
  }
  for (const double from_deg : headings) {
    const double to = (from_deg + 180.0) * kDeg;  // the wind blows towards
    char wind[96];
    std::snprintf(wind, sizeof wind, "[%.12g, %.12g, 0]", 12.0 * std::cos(to), 12.0 * std::sin(to));
    for (int seed = first; seed < first + n; ++seed) {
      std::vector<std::string> sets{"seed=" + std::to_string(seed), "components.sim.params.wind.from_deg=" + std::to_string(from_deg),
                                    std::string("components.esmf.params.wind_ned_mps=") + wind,
                                    std::string("components.nmpc.params.wind_ned_mps=") + wind};
      if (const char* extra = std::getenv("OCP_POPUP_SET")) sets.push_back(extra);  // exploring
      const std::string out = temp_path("popup_waypoints_out");
      std::filesystem::create_directories(out);
      const RunResult r = run_deployment(file, 33, sets, "popup_waypoints.txt", out);
      const PopupRun p = popup_run(r);
      expect_evaluator_equals_trace(r, out);
      char name[64];
      std::snprintf(name, sizeof name, "way points, wind from %.0f deg,", from_deg);
      print(name, seed, p);
      ASSERT_TRUE(p.obstacle_seen);
      ++runs;
      EXPECT_GT(p.min_clearance_m, 0.0) << "wind from " << from_deg << " seed " << seed;
      EXPECT_EQ(p.unflagged_holding, p.unflagged) << "wind from " << from_deg << " seed " << seed;
      EXPECT_GT(p.boxes, 0) << "wind from " << from_deg << " seed " << seed;
      EXPECT_EQ(p.boxes_holding, p.boxes) << "wind from " << from_deg << " seed " << seed;
      EXPECT_GT(p.min_box_clearance_m, 0.0) << "wind from " << from_deg << " seed " << seed << ": the whole position set";
      avoided += p.min_clearance_m > 0.0;
      set_avoided += p.min_box_clearance_m > 0.0;
      worst = std::min(worst, p.min_clearance_m);
      worst_set = std::min(worst_set, p.min_box_clearance_m);
      worst_recovery = std::max(worst_recovery, p.recovery_s < 0.0 ? 1e9 : p.recovery_s);
    }
  }
  std::printf("[ popup way points ] %d/%d avoided by the aircraft (least clearance %.2f m), %d/%d by the whole position set "
              "(least %.2f m); longest recovery %.1f s\n",
              avoided, runs, worst, set_avoided, runs, worst_set, worst_recovery);
}

// The failure variant (deployments/popup_avoidance_failure.yaml): a true 50 % aileron loss 60 s
// before the pop-up; the NMPC's model takes the SR-SPF's C_l_delta_a and C_n_delta_a. Each seed
// flies twice, adapted and not, and the difference of the two trajectories after the pop-up is
// reported. Seeds: OCP_POPUP_FAILURE_SEEDS (default 1).
TEST(PopupAvoidance, AfterAnAileronFailureTheAdaptedNmpcAvoidsTheObstacle) {
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/popup_avoidance_failure.yaml";
  const int n = env_int("OCP_POPUP_FAILURE_SEEDS", 1), first = env_int("OCP_POPUP_FIRST_SEED", 1);
  int avoided = 0;
  for (int seed = first; seed < first + n; ++seed) {
    std::vector<std::string> sets{"seed=" + std::to_string(seed)};
    if (const char* extra = std::getenv("OCP_POPUP_SET")) sets.push_back(extra);  // exploring
    const RunResult ra = run_deployment(file, 32, sets, "popup_failure.txt");
    const PopupRun a = popup_run(ra);
    sets.push_back("components.nmpc.params.adapt_derivatives=[]");
    const RunResult rb = run_deployment(file, 32, sets, "popup_failure_fixed.txt");
    const PopupRun b = popup_run(rb);
    print("failure, adapted", seed, a);
    print("failure, not adapted", seed, b);
    ASSERT_TRUE(a.obstacle_seen && b.obstacle_seen);
    const std::int64_t adaptations = ra.counters.count("nmpc") && ra.counters.at("nmpc").count("adaptations") ? ra.counters.at("nmpc").at("adaptations") : -1;
    EXPECT_GT(adaptations, 0) << "seed " << seed << ": the model never took the SR-SPF's estimate";
    EXPECT_GT(a.min_clearance_m, 0.0) << "seed " << seed;
    EXPECT_GT(a.boxes, 0) << "seed " << seed;
    EXPECT_EQ(a.boxes_holding, a.boxes) << "seed " << seed;
    EXPECT_GT(a.min_box_clearance_m, 0.0) << "seed " << seed << ": the whole position set";
    EXPECT_EQ(a.unflagged_holding, a.unflagged) << "seed " << seed;
    EXPECT_EQ(a.contraction_violated, 0) << "seed " << seed;
    avoided += a.min_clearance_m > 0.0 && a.min_box_clearance_m > 0.0;
    // The trajectories' difference after the pop-up (the truth at 10 Hz, same times).
    double worst = 0.0, sum = 0.0;
    int count = 0;
    const std::size_t from = static_cast<std::size_t>(std::max(0.0, 10.0 * a.popup_s));
    for (std::size_t i = from; i < std::min(a.track.size(), b.track.size()); ++i) {
      const double d = (a.track[i] - b.track[i]).norm();
      worst = std::max(worst, d);
      sum += d;
      ++count;
    }
    EXPECT_NEAR(a.c_l_delta_a_at_popup, 0.5 * 0.411, 0.1 * 0.5 * 0.411) << "seed " << seed << ": the SR-SPF's C_l_delta_a at the pop-up";
    std::printf("[ popup failure ] seed %d: C_l_delta_a at the pop-up %.4f (failed truth 0.2055); %lld adaptations; adapted vs not after the pop-up: largest difference %.1f m, "
                "mean %.1f m; largest offset %.1f vs %.1f m; peak aileron %.3f vs %.3f rad\n",
                seed, a.c_l_delta_a_at_popup, static_cast<long long>(adaptations), worst, count > 0 ? sum / count : 0.0, a.max_offset_m, b.max_offset_m,
                a.peak_aileron_rad, b.peak_aileron_rad);
  }
  std::printf("[ popup failure ] %d/%d avoided with the adapted model (aircraft and set)\n", avoided, n);
}

}  // namespace
}  // namespace ocp::test
