// Tests of the NMPC core (nmpc.hpp, aircraft_nmpc_model.hpp): the finite-horizon LQ solution as
// the oracle of an unconstrained linear problem, exact gradients against central differences
// on the aircraft problem, anytime feasibility under a budget, the flagged infeasible case, a
// second NLopt algorithm as the reference of the converged cost, and the options' validation.
#include "aircraft_nmpc_model.hpp"
#include "nmpc.hpp"
#include "aircraft_problem.hpp"

#include "sim/aircraft/trim.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <limits>

namespace ocp::nmpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Reference zero_reference(int nx, int nu, int N) {
  Reference r;
  r.x.assign(static_cast<std::size_t>(N) + 1, Vec::Zero(nx));
  r.u.assign(static_cast<std::size_t>(N), Vec::Zero(nu));
  return r;
}

TEST(Nmpc, UnconstrainedLinearQuadraticEqualsTheFiniteHorizonLqSolution) {
  // A lightly damped oscillator and an integrator, two inputs.
  Mat A(3, 3), B(3, 2);
  A << 1.0, 0.1, 0.0, -0.2, 0.95, 0.0, 0.0, 0.0, 1.0;
  B << 0.0, 0.0, 0.1, 0.02, 0.0, 0.1;
  const LinearModel model(A, B);
  NmpcOptions o;
  o.horizon = 15;
  o.q = Vec::Constant(3, 1.0);
  o.r = Vec::Constant(2, 0.1);
  o.q_final = Vec::Constant(3, 5.0);
  o.u_min = Vec::Constant(2, -kInf);
  o.u_max = Vec::Constant(2, kInf);
  o.contraction = false;
  o.max_time_s = 5.0;
  o.max_evaluations = 5000;
  o.xtol_rel = 1e-15;
  o.ftol_rel = 1e-16;
  NmpcSolver solver(model, o);
  Vec x0(3);
  x0 << 1.0, -0.5, 2.0;
  const Plan plan = solver.solve(x0, zero_reference(3, 2, o.horizon), {});
  ASSERT_TRUE(plan.feasible) << to_string(plan.status) << " " << plan.message;
  // The oracle: backward Riccati recursion, u_k = -K_k x_k.
  const Mat Q = o.q.asDiagonal(), R = o.r.asDiagonal();
  std::vector<Mat> K(static_cast<std::size_t>(o.horizon));
  Mat P = o.q_final.asDiagonal();
  for (int k = o.horizon - 1; k >= 0; --k) {
    K[static_cast<std::size_t>(k)] = (R + B.transpose() * P * B).ldlt().solve(B.transpose() * P * A);
    P = Q + A.transpose() * P * (A - B * K[static_cast<std::size_t>(k)]);
  }
  Vec x = x0;
  double worst = 0.0;
  for (int k = 0; k < o.horizon; ++k) {
    const Vec u = -K[static_cast<std::size_t>(k)] * x;
    worst = std::max(worst, (u - plan.u[static_cast<std::size_t>(k)]).cwiseAbs().maxCoeff());
    x = A * x + B * u;
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_NEAR(plan.cost, x0.dot(P * x0), 1e-8 * x0.dot(P * x0));  // the optimal cost x0^T P_0 x0
}

// The aircraft problem: straight and level at 25 m/s, 100 m, heading north; the reference is
// the trim trajectory from the start; an obstacle to the right of the track.
struct AircraftCase {
  aircraft::TrimResult trim;
  AircraftNmpcModel model;
  NmpcOptions options;
  Reference ref;
  Vec x0;
};

AircraftCase aircraft_case(int N = 20, double step_s = 0.25) {
  aircraft::TrimRequest req;
  req.airspeed_mps = 25.0;
  req.altitude_m = 100.0;
  const aircraft::AircraftParams params;
  const aircraft::TrimResult t = aircraft::trim(params, req);
  AircraftCase c{t, AircraftNmpcModel(params, step_s, 5), NmpcOptions{}, Reference{}, Vec()};
  Vec x = t.state;
  x(aircraft::kH) = 100.0;
  c.x0 = x;
  c.ref.x.push_back(x);
  for (int k = 0; k < N; ++k) {
    x = c.model.step(x, t.input);
    c.ref.x.push_back(x);
    c.ref.u.push_back(t.input);
  }
  c.options = test::aircraft_options(N);
  return c;
}

void expect_exact_gradients(const NmpcOptions& options, const AircraftCase& c) {
  NmpcSolver solver(c.model, options);
  const std::vector<Obstacle> obstacles{{150.0, 30.0, 25.0}};
  Vec x0 = c.x0;
  x0(aircraft::kY) += 8.0;  // off the reference: the contraction row is active-ish
  solver.set_problem(x0, c.ref, obstacles, c.trim.input);
  std::vector<Vec> u(static_cast<std::size_t>(options.horizon), c.trim.input);
  for (int k = 0; k < options.horizon; ++k) {
    Vec& uk = u[static_cast<std::size_t>(k)];
    uk(aircraft::kAileron) += 0.05 * std::sin(0.7 * k);
    uk(aircraft::kElevator) += 0.02 * std::cos(0.3 * k);
    uk(aircraft::kThrust) += 1.0;
  }
  const Vec z = solver.decision(u);
  const int nz = solver.decision_size();
  ASSERT_EQ(z.size(), nz);
  Vec g;
  const double J = solver.cost(z, &g);
  Mat Jc;
  const Vec c0 = solver.constraints(z, &Jc);
  ASSERT_EQ(c0.size(), solver.num_constraints());
  double worst_g = 0.0, worst_c = 0.0;
  for (int i = 0; i < nz; ++i) {
    const double h = 1e-6 * std::max(1.0, std::abs(z(i)));
    Vec zp = z, zm = z;
    zp(i) += h;
    zm(i) -= h;
    const double fd = (solver.cost(zp, nullptr) - solver.cost(zm, nullptr)) / (2 * h);
    worst_g = std::max(worst_g, std::abs(fd - g(i)) / std::max(1.0, std::abs(g(i))));
    const Vec fdc = (solver.constraints(zp, nullptr) - solver.constraints(zm, nullptr)) / (2 * h);
    worst_c = std::max(worst_c, ((fdc - Jc.col(i)).cwiseAbs().array() / Jc.col(i).cwiseAbs().array().max(1.0)).maxCoeff());
  }
  EXPECT_TRUE(std::isfinite(J));
  EXPECT_LT(worst_g, 1e-5);
  EXPECT_LT(worst_c, 1e-5);
}

TEST(Nmpc, AircraftGradientsAreExactAgainstCentralDifferences) {
  AircraftCase c = aircraft_case(10);
  // One block per step: the flap (u_min = u_max) is fixed, so 4 free inputs per step.
  expect_exact_gradients(c.options, c);
  NmpcOptions blocked = c.options;
  blocked.move_blocks = {1, 2, 3, 4};
  expect_exact_gradients(blocked, c);
  // The 14-direction Jacobians the controller uses (the flap declared fixed).
  c.model.set_fixed_inputs({aircraft::kFlap});
  expect_exact_gradients(c.options, c);
  expect_exact_gradients(blocked, c);
}

TEST(AircraftNmpcModel, ReducedJacobiansEqualTheFullOnes) {
  // Without north, east and a fixed input among the AD directions: the same A (north and east
  // columns the unit columns) and the same B on the free inputs, to rounding.
  AircraftNmpcModel model(aircraft::AircraftParams{}, 0.4, 2, Eigen::Vector3d(3.0, -6.0, 0.5));
  aircraft::TrimRequest req;
  req.airspeed_mps = 27.0;
  req.altitude_m = 120.0;
  const aircraft::TrimResult t = aircraft::trim(aircraft::AircraftParams{}, req);
  Vec x = t.state;
  x(aircraft::kPhi) = 0.4, x(aircraft::kP) = 0.2, x(aircraft::kBeta) = 0.03, x(aircraft::kX) = 812.0, x(aircraft::kY) = -77.0;
  Vec u = t.input;
  u(aircraft::kAileron) = 0.1, u(aircraft::kRudder) = -0.05;
  for (const int fixed : {static_cast<int>(aircraft::kFlap), static_cast<int>(aircraft::kThrust)}) {
    model.set_fixed_inputs({fixed});
    const Linearization full = model.linearize_full(x, u);
    const Linearization reduced = model.linearize(x, u);
    EXPECT_EQ((reduced.x_next - full.x_next).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_LT((reduced.A - full.A).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + full.A.cwiseAbs().maxCoeff()));
    for (int j = 0; j < aircraft::kNumInputs; ++j) {
      if (j == fixed) {
        EXPECT_TRUE(reduced.B.col(j).isZero(0.0));
      } else {
        EXPECT_LT((reduced.B.col(j) - full.B.col(j)).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + full.B.cwiseAbs().maxCoeff())) << j;
      }
    }
  }
  model.set_fixed_inputs({});  // nothing fixed: all 17 directions
  const Linearization all = model.linearize(x, u);
  EXPECT_EQ((all.B - model.linearize_full(x, u).B).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Nmpc, MoveBlocksHoldTheInputsAndFixedInputsStayAtTheirValue) {
  AircraftCase c = aircraft_case();
  NmpcOptions o = c.options;
  o.move_blocks = {1, 1, 2, 4, 4, 8};
  o.max_time_s = 5.0;
  o.max_evaluations = 2000;
  NmpcSolver solver(c.model, o);
  EXPECT_EQ(solver.decision_size(), 6 * 4);
  const std::vector<Obstacle> obstacles{{90.0, 12.0, 30.0}};
  const Plan p = solver.solve(c.x0, c.ref, obstacles, c.trim.input);
  ASSERT_TRUE(p.feasible) << to_string(p.status) << " " << p.max_violation;
  int k = 0;
  for (const int len : o.move_blocks) {
    for (int i = 1; i < len; ++i) EXPECT_EQ(p.u[static_cast<std::size_t>(k + i)], p.u[static_cast<std::size_t>(k)]);
    k += len;
  }
  for (const Vec& u : p.u) EXPECT_EQ(u(aircraft::kFlap), 0.0);
  double closest = kInf;
  for (const Vec& x : p.x) closest = std::min(closest, std::hypot(x(aircraft::kX) - 90.0, x(aircraft::kY) - 12.0));
  EXPECT_GE(closest, 30.0 - 1e-3);
}

TEST(Nmpc, EveryPlanCutOffByTheBudgetIsFeasible) {
  AircraftCase c = aircraft_case();
  const std::vector<Obstacle> obstacles{{90.0, 12.0, 30.0}};  // across the reference track
  for (const int evaluations : {1, 2, 3, 5, 8, 13, 21, 34}) {
    NmpcOptions o = c.options;
    o.max_evaluations = evaluations;
    o.max_time_s = 10.0;
    NmpcSolver solver(c.model, o);
    const Plan p = solver.solve(c.x0, c.ref, obstacles, c.trim.input);
    // The reference runs through the obstacle: the start is infeasible; whenever a plan says
    // feasible, an independent check agrees.
    if (p.feasible) {
      solver.set_problem(c.x0, c.ref, obstacles, c.trim.input);
      const Vec g = solver.constraints(solver.decision(p.u), nullptr);
      EXPECT_LE(g.maxCoeff(), o.feasibility_tol) << evaluations;
      EXPECT_TRUE(p.contraction_met) << evaluations;
      for (int k = 0; k < o.horizon; ++k) {
        EXPECT_TRUE(((p.u[static_cast<std::size_t>(k)] - o.u_min).array() >= -1e-12).all());
        EXPECT_TRUE(((o.u_max - p.u[static_cast<std::size_t>(k)]).array() >= -1e-12).all());
      }
    } else {
      EXPECT_EQ(p.status, Status::kNoFeasiblePlan) << evaluations;
    }
    EXPECT_LE(p.evaluations, evaluations + 2) << evaluations;  // the cap, and NLopt's answer rechecked
  }
  // With a real budget the solver finds a feasible plan around the obstacle.
  NmpcOptions o = c.options;
  o.max_time_s = 5.0;
  o.max_evaluations = 2000;
  NmpcSolver solver(c.model, o);
  const Plan p = solver.solve(c.x0, c.ref, obstacles, c.trim.input);
  ASSERT_TRUE(p.feasible) << to_string(p.status) << " violation " << p.max_violation << " " << p.message;
  double closest = kInf;
  for (const Vec& x : p.x) closest = std::min(closest, std::hypot(x(aircraft::kX) - 90.0, x(aircraft::kY) - 12.0));
  EXPECT_GE(closest, 30.0 - 1e-3);
  // The next cycle, one step on: the shifted plan is a feasible start (the certified fallback),
  // so every budget, however small, ends with a feasible plan no worse than it.
  Reference next;
  next.x.assign(c.ref.x.begin() + 1, c.ref.x.end());
  next.x.push_back(c.model.step(c.ref.x.back(), c.trim.input));
  next.u.assign(c.ref.u.begin() + 1, c.ref.u.end());
  next.u.push_back(c.trim.input);
  const std::vector<Vec> warm = NmpcSolver::shifted(p);
  NmpcOptions first = c.options;
  first.max_evaluations = 1;
  NmpcSolver only_warm(c.model, first);
  const Plan fallback = only_warm.solve(p.x[1], next, obstacles, p.u[0], warm);
  ASSERT_TRUE(fallback.feasible) << "the shifted plan: violation " << fallback.max_violation;
  int statuses[5] = {};
  for (const int evaluations : {1, 2, 3, 5, 8, 13, 21, 34, 55}) {
    NmpcOptions ob = c.options;
    ob.max_evaluations = evaluations;
    NmpcSolver s(c.model, ob);
    const Plan q = s.solve(p.x[1], next, obstacles, p.u[0], warm);
    EXPECT_TRUE(q.feasible) << evaluations;
    EXPECT_LE(q.cost, fallback.cost + 1e-12) << evaluations;
    ++statuses[static_cast<int>(q.status)];
  }
  EXPECT_GT(statuses[static_cast<int>(Status::kBudgetHit)], 0);
}

TEST(Nmpc, AnInfeasibleProblemIsFlaggedWithTheLeastViolatingPlan) {
  AircraftCase c = aircraft_case();
  // An obstacle around the UAV's first predicted position: no input avoids it.
  const std::vector<Obstacle> obstacles{{c.ref.x[1](aircraft::kX), 0.0, 40.0}};
  NmpcOptions o = c.options;
  o.max_time_s = 2.0;
  NmpcSolver solver(c.model, o);
  const Plan p = solver.solve(c.x0, c.ref, obstacles, c.trim.input);
  EXPECT_FALSE(p.feasible);
  EXPECT_EQ(p.status, Status::kNoFeasiblePlan);
  EXPECT_GT(p.max_violation, o.feasibility_tol);
  ASSERT_EQ(p.u.size(), static_cast<std::size_t>(o.horizon));
  for (const Vec& u : p.u) EXPECT_TRUE(u.allFinite());
  // Bad inputs: nothing solved, flagged.
  Vec bad = c.x0;
  bad(0) = std::nan("");
  const Plan q = solver.solve(bad, c.ref, {}, c.trim.input);
  EXPECT_EQ(q.status, Status::kInvalidInput);
  EXPECT_FALSE(q.feasible);
}

TEST(Nmpc, TheConvergedCostIsWithinOnePercentOfASecondAlgorithmsLongSolve) {
  AircraftCase c = aircraft_case(12);
  const std::vector<Obstacle> obstacles{{55.0, 10.0, 15.0}};  // across the track, inside the horizon
  NmpcOptions o = c.options;
  o.max_time_s = 10.0;
  o.max_evaluations = 3000;
  NmpcSolver slsqp(c.model, o);
  const Plan a = slsqp.solve(c.x0, c.ref, obstacles, c.trim.input);
  o.algorithm = Algorithm::kCcsaq;
  o.max_time_s = 60.0;
  o.max_evaluations = 20000;
  NmpcSolver ccsaq(c.model, o);
  const Plan b = ccsaq.solve(c.x0, c.ref, obstacles, c.trim.input, a.u);  // from SLSQP's answer, then on
  const Plan b_cold = ccsaq.solve(c.x0, c.ref, obstacles, c.trim.input);
  ASSERT_TRUE(a.feasible && b.feasible && b_cold.feasible);
  std::printf("SLSQP cost %.6g (%d evaluations, %.1f ms), CCSAQ %.6g warm, %.6g cold (%d evaluations)\n", a.cost, a.evaluations,
              1e3 * a.solve_s, b.cost, b_cold.cost, b_cold.evaluations);
  const double reference = std::min({a.cost, b.cost, b_cold.cost});
  EXPECT_LE(a.cost, 1.01 * reference);
}

TEST(Nmpc, OptionsThatDefineNoProblemAreRejectedByName) {
  const AircraftCase c = aircraft_case();
  auto rejects = [&](auto change, const std::string& field) {
    NmpcOptions o = c.options;
    change(o);
    try {
      NmpcSolver s(c.model, o);
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  rejects([](NmpcOptions& o) { o.alpha = 1.0; }, "alpha");
  rejects([](NmpcOptions& o) { o.alpha = -0.1; }, "alpha");
  rejects([](NmpcOptions& o) { o.horizon = 0; }, "horizon");
  rejects([](NmpcOptions& o) { o.u_min(1) = 0.5; }, "u_min/u_max");
  rejects([](NmpcOptions& o) { o.q.resize(3); }, "q");
  rejects([](NmpcOptions& o) { o.state_bounds.push_back({aircraft::kV, 30.0, 20.0}); }, "state_bounds");
  rejects([](NmpcOptions& o) { o.du_max(0) = 0.0; }, "du_max");
  rejects([](NmpcOptions& o) { o.move_blocks = {5, 5, 5}; }, "move_blocks");
  rejects([](NmpcOptions& o) { o.move_blocks = {20, 0}; }, "move_blocks");
  rejects([](NmpcOptions& o) { o.u_min = o.u_max; }, "u_min/u_max");
  EXPECT_THROW(AircraftNmpcModel(aircraft::AircraftParams{}, 0.0, 1), std::invalid_argument);
}

}  // namespace
}  // namespace ocp::nmpc
