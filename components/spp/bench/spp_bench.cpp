// Google Benchmark of the SPP (README.md, "Benchmarks"):
//   BM_PlanOneObstacle     one planning cycle, default options (100 path options), the paper's
//                          experiment 4 geometry: a 30 m obstacle 200 m ahead, goal 600 m
//                          (target: <= 2 ms in Release; the paper: 100 options at 30 Hz on a
//                          2 GHz Pentium IV, i.e. 33 ms)
//   BM_PlanFiveObstacles   the same with five obstacles around the route
//   BM_PlanVsObstacles/N   N = 1, 2, 5, 10 obstacles from one seeded generator: the cost's growth
//   BM_PlanMovingObstacles five obstacles, three of them moving (field snapshots per 0.2 s)
//   BM_PlanPursuit         Goal::target (eq. 36), the time to go refined twice
//   BM_FieldVelocity/N     one evaluation of eq. (29) with N obstacles at the default 2 image
//                          levels (the inner loop; counter: singularities)
//   BM_Streamline          one streamline round the experiment 4 obstacle (eq. 30, RK4, 10 m)
#include "planner.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

using ocp::spp::FieldCircle;
using ocp::spp::FlowField;
using ocp::spp::Goal;
using ocp::spp::MovingCircle;
using ocp::spp::MovingField;
using ocp::spp::Obstacle;
using ocp::spp::PlanResult;
using ocp::spp::Planner;
using ocp::spp::Streamline;
using ocp::spp::StreamlineOptions;
using ocp::spp::UavState;
using ocp::spp::Vec2;

UavState uav() {
  UavState u;
  u.position_ne_m = Vec2(0, 0);
  u.heading_rad = 0.0;
  u.speed_mps = 25.0;
  return u;
}

Obstacle make(std::uint32_t id, const Vec2& c, double r, const Vec2& v = Vec2::Zero()) {
  Obstacle o;
  o.id = id;
  o.center_ne_m = c;
  o.radius_m = r;
  o.velocity_ne_mps = v;
  return o;
}

/// N obstacles scattered around the route from (0, 0) to (1000, 0), none on the start or goal.
std::vector<Obstacle> scattered(int n, bool moving = false) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Obstacle> obs;
  while (static_cast<int>(obs.size()) < n) {
    const Vec2 c(150.0 + 700.0 * u(rng), 300.0 * (u(rng) - 0.5));
    const double r = 15.0 + 25.0 * u(rng);
    bool ok = c.norm() > r + 60.0 && (c - Vec2(1000, 0)).norm() > r + 60.0;
    for (const Obstacle& o : obs) ok = ok && (o.center_ne_m - c).norm() > o.radius_m + r + 20.0;
    if (!ok) continue;
    Vec2 v = Vec2::Zero();
    if (moving && obs.size() % 2 == 0) v = Vec2(0.0, 10.0 * (u(rng) - 0.5));
    obs.push_back(make(static_cast<std::uint32_t>(obs.size()), c, r, v));
  }
  return obs;
}

void run(benchmark::State& state, const std::vector<Obstacle>& obs, const Vec2& goal) {
  Planner planner;
  int ok = 0;
  double options = 0.0;
  double accepted = 0.0;
  for (auto _ : state) {
    PlanResult r = planner.plan(uav(), Goal::point(goal), obs, 0.0);
    ok += r.ok() ? 1 : 0;
    options = static_cast<double>(r.options.size());
    accepted = r.accepted;
    benchmark::DoNotOptimize(r);
  }
  state.counters["options"] = options;
  state.counters["accepted"] = accepted;
  state.counters["ok_fraction"] = static_cast<double>(ok) / static_cast<double>(state.iterations());
}

void BM_PlanOneObstacle(benchmark::State& state) {
  run(state, {make(1, Vec2(200, 0), 30.0)}, Vec2(600, 0));
}
BENCHMARK(BM_PlanOneObstacle)->Unit(benchmark::kMillisecond);

void BM_PlanFiveObstacles(benchmark::State& state) {
  run(state,
      {make(1, Vec2(200, 0), 30.0), make(2, Vec2(320, 110), 25.0), make(3, Vec2(380, -90), 35.0),
       make(4, Vec2(500, 40), 20.0), make(5, Vec2(250, -160), 30.0)},
      Vec2(600, 0));
}
BENCHMARK(BM_PlanFiveObstacles)->Unit(benchmark::kMillisecond);

void BM_PlanVsObstacles(benchmark::State& state) {
  run(state, scattered(static_cast<int>(state.range(0))), Vec2(1000, 0));
}
BENCHMARK(BM_PlanVsObstacles)->Arg(1)->Arg(2)->Arg(5)->Arg(10)->Unit(benchmark::kMillisecond);

void BM_PlanMovingObstacles(benchmark::State& state) { run(state, scattered(5, true), Vec2(1000, 0)); }
BENCHMARK(BM_PlanMovingObstacles)->Unit(benchmark::kMillisecond);

void BM_PlanPursuit(benchmark::State& state) {
  // Goal::target: a 15 m/s target 800 m away, nearly opposite; default options (eq. 36's circle,
  // two refinements of the time to go: up to three planning rounds per cycle).
  Planner planner;
  UavState u = uav();
  u.heading_rad = 3.0;
  int ok = 0;
  for (auto _ : state) {
    PlanResult r = planner.plan(u, Goal::target(Vec2(-300, 500), Vec2(15, 0), 0.0), {}, 0.0);
    ok += r.ok() ? 1 : 0;
    benchmark::DoNotOptimize(r);
  }
  state.counters["ok_fraction"] = static_cast<double>(ok) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_PlanPursuit)->Unit(benchmark::kMillisecond);

void BM_FieldVelocity(benchmark::State& state) {
  std::vector<FieldCircle> circles;
  for (const Obstacle& o : scattered(static_cast<int>(state.range(0)))) {
    circles.push_back({o.center_ne_m, 1.15 * (o.radius_m + 5.0)});
  }
  FlowField f;
  f.build(Vec2(1000, 0), 1.0, 0.3, circles);
  Vec2 p(10.0, 3.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.velocity(p));
    p(0) += 1e-9;
  }
  state.counters["singularities"] = static_cast<double>(f.size());
}
BENCHMARK(BM_FieldVelocity)->Arg(1)->Arg(2)->Arg(5)->Arg(10);

void BM_Streamline(benchmark::State& state) {
  MovingCircle c;
  c.center_ne_m = Vec2(200, 0);
  c.radius_m = 40.25;
  MovingField field;
  field.reset(Vec2(600, 0), 1.0, 0.3, std::span<const MovingCircle>(&c, 1), {});
  Streamline line;
  const StreamlineOptions so;
  for (auto _ : state) {
    integrate_streamline(field, Vec2(0, 0), 0.0, 25.0, so, line);
    benchmark::DoNotOptimize(line.points.data());
  }
  state.counters["nodes"] = static_cast<double>(line.points.size());
}
BENCHMARK(BM_Streamline)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
