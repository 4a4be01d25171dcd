// NMPC benchmarks (Google Benchmark): one solve of the aircraft problem for N = 10, 20, 40,
// cold (from the reference inputs) and warm (from the previous cycle's plan shifted), and the
// cost of one evaluation (rollout with the Jacobians, cost gradient, constraint Jacobian).
// Results: docs/performance.md and components/nmpc/README.md.
#include "aircraft_nmpc_model.hpp"
#include "nmpc.hpp"
#include "test/aircraft_problem.hpp"

#include "sim/aircraft/trim.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <vector>

namespace {

using namespace ocp;
using namespace ocp::nmpc;

constexpr double kStepS = 0.25;

struct Problem {
  aircraft::TrimResult trim;
  AircraftNmpcModel model;
  NmpcOptions options;
  Reference ref, next;
  Vec x0;
  std::vector<Obstacle> obstacles;
};

// Straight and level at 25 m/s, 100 m; an obstacle of 30 m radius across the track at 60 % of
// the horizon's length.
Problem make_problem(int N, int substeps, double step_s = kStepS) {
  aircraft::TrimRequest req;
  req.altitude_m = 100.0;
  const aircraft::AircraftParams params;
  const aircraft::TrimResult t = aircraft::trim(params, req);
  Problem p{t, AircraftNmpcModel(params, step_s, substeps), NmpcOptions{}, {}, {}, Vec(), {}};
  Vec x = t.state;
  x(aircraft::kH) = 100.0;
  p.x0 = x;
  for (int k = 0; k <= N + 1; ++k) {
    p.ref.x.push_back(x);
    if (k < N) p.ref.u.push_back(t.input);
    x = p.model.step(x, t.input);
  }
  p.next.x.assign(p.ref.x.begin() + 1, p.ref.x.end());
  p.ref.x.pop_back();
  p.next.u = p.ref.u;
  p.options = test::aircraft_options(N);
  // What NmpcController does: the inputs with u_min = u_max (the flap) left out of the AD.
  std::vector<int> fixed;
  for (int j = 0; j < aircraft::kNumInputs; ++j)
    if (p.options.u_min(j) == p.options.u_max(j)) fixed.push_back(j);
  p.model.set_fixed_inputs(fixed);
  NmpcOptions& o = p.options;
  o.max_time_s = 10.0;
  o.max_evaluations = 5000;
  p.obstacles = {{0.6 * N * step_s * 25.0, 10.0, 30.0}};
  return p;
}

// Solve statistics over a benchmark's plans: median, p99 and max solve time, evaluations and
// the feasible share per solve.
struct SolveStats {
  std::vector<double> times;
  int evaluations = 0, feasible = 0;
  void add(const Plan& q) {
    times.push_back(q.solve_s);
    evaluations += q.evaluations;
    feasible += q.feasible;
  }
  void report(benchmark::State& state) {
    std::sort(times.begin(), times.end());
    const double n = static_cast<double>(times.size());
    state.counters["median_ms"] = 1e3 * times[times.size() / 2];
    state.counters["p99_ms"] = 1e3 * times[std::min(times.size() - 1, static_cast<std::size_t>(0.99 * n))];
    state.counters["max_ms"] = 1e3 * times.back();
    state.counters["evaluations"] = evaluations / n;
    state.counters["feasible"] = feasible / n;
  }
};

void BM_Evaluation(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0)), substeps = static_cast<int>(state.range(1));
  Problem p = make_problem(N, substeps);
  NmpcSolver solver(p.model, p.options);
  solver.set_problem(p.x0, p.ref, p.obstacles, p.trim.input);
  Vec z = solver.decision(std::vector<Vec>(static_cast<std::size_t>(N), p.trim.input));
  Vec g;
  Mat J;
  double bump = 0.0;
  for (auto _ : state) {
    z(1) = p.trim.input(2) + (bump += 1e-9);  // a new point: no cached rollout
    benchmark::DoNotOptimize(solver.cost(z, &g));
    benchmark::DoNotOptimize(solver.constraints(z, &J));
  }
}
BENCHMARK(BM_Evaluation)->Args({10, 5})->Args({20, 5})->Args({40, 5})->Args({20, 2})->Unit(benchmark::kMicrosecond);

// One solve, cold or warm (arg 1: 1 = warm from the previous cycle's plan shifted).
void BM_Solve(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const bool warm = state.range(1) != 0;
  const int substeps = static_cast<int>(state.range(2));
  Problem p = make_problem(N, substeps);
  NmpcSolver solver(p.model, p.options);
  const Plan first = solver.solve(p.x0, p.ref, p.obstacles, p.trim.input);
  const std::vector<Vec> shifted = NmpcSolver::shifted(first);
  SolveStats stats;
  for (auto _ : state) {
    const Plan q = warm ? solver.solve(first.x[1], p.next, p.obstacles, first.u[0], shifted)
                        : solver.solve(p.x0, p.ref, p.obstacles, p.trim.input);
    stats.add(q);
  }
  stats.report(state);
}
BENCHMARK(BM_Solve)
    ->Args({10, 0, 5})->Args({10, 1, 5})
    ->Args({20, 0, 5})->Args({20, 1, 5})
    ->Args({40, 0, 5})->Args({40, 1, 5})
    ->Args({20, 1, 2})
    ->Unit(benchmark::kMillisecond);

// The pop-up missions' configuration (components/nmpc/README.md, "Horizon and step"): steps of
// 0.4 s, 2 RK4 sub-steps, the inputs in blocks (N = 20: 1 1 2 2 2 4 4 4), tolerances 1e-4, the
// 30 m obstacle at 60 % of the horizon. Args: N, 1 = warm (the next 20 Hz cycle, 0.05 s on,
// from the previous plan), the evaluation cap (0: none; the mission's is 30).
std::vector<int> mission_blocks(int N) {
  if (N == 10) return {1, 1, 2, 2, 4};
  if (N == 40) return {1, 1, 2, 2, 2, 4, 4, 8, 8, 8};
  return {1, 1, 2, 2, 2, 4, 4, 4};
}

void BM_SolveMission(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const bool warm = state.range(1) != 0;
  const int cap = static_cast<int>(state.range(2));
  Problem p = make_problem(N, 2, 0.4);
  p.options.move_blocks = mission_blocks(N);
  p.options.xtol_rel = 1e-4;
  p.options.ftol_rel = 1e-4;
  NmpcSolver first_solver(p.model, p.options);
  const Plan first = first_solver.solve(p.x0, p.ref, p.obstacles, p.trim.input);
  // The next 20 Hz cycle: everything 0.05 s on, the previous plan as the warm start (its held
  // inputs cover the new times), as the component does.
  const double dt = 0.05;
  const Vec x1 = p.model.advance(p.x0, first.u[0], dt);
  Reference next = p.ref;
  for (Vec& x : next.x) x = p.model.advance(x, p.trim.input, dt);
  if (cap > 0) p.options.max_evaluations = cap;
  NmpcSolver solver(p.model, p.options);
  SolveStats stats;
  for (auto _ : state) {
    const Plan q = warm ? solver.solve(x1, next, p.obstacles, first.u[0], first.u)
                        : solver.solve(p.x0, p.ref, p.obstacles, p.trim.input);
    stats.add(q);
  }
  stats.report(state);
}
BENCHMARK(BM_SolveMission)
    ->Args({10, 0, 0})->Args({10, 1, 0})
    ->Args({20, 0, 0})->Args({20, 1, 0})
    ->Args({40, 0, 0})->Args({40, 1, 0})
    ->Args({20, 1, 30})->Args({20, 1, 8})->Args({20, 1, 4})
    ->Unit(benchmark::kMillisecond);

// The time budget's cut-off: a cold N = 20 solve (which needs about 90 ms) with max_time_s of
// 2, 5 or 10 ms and no evaluation cap; overshoot_ms is the largest solve time beyond the budget.
void BM_BudgetCutOff(benchmark::State& state) {
  const double budget_s = 1e-3 * static_cast<double>(state.range(0));
  Problem p = make_problem(20, 2, 0.4);
  p.options.move_blocks = mission_blocks(20);
  p.options.max_time_s = budget_s;
  NmpcSolver solver(p.model, p.options);
  double overshoot = 0.0;
  int feasible = 0, runs = 0;
  for (auto _ : state) {
    const Plan q = solver.solve(p.x0, p.ref, p.obstacles, p.trim.input);
    overshoot = std::max(overshoot, q.solve_s - budget_s);
    feasible += q.feasible;
    ++runs;
  }
  state.counters["overshoot_ms"] = 1e3 * overshoot;
  state.counters["feasible"] = static_cast<double>(feasible) / runs;
}
BENCHMARK(BM_BudgetCutOff)->Arg(2)->Arg(5)->Arg(10)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
