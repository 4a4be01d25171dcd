// Google Benchmark of the SR-SPF (README.md, "Benchmarks"):
//   BM_TargetTrackerStep   one target-tracker step, prediction and range/bearing update; arg 0:
//                          an exact origin (n = 4, n_w = 2, n_v = 2: 17 sigma points), 1: a GPS
//                          origin with its covariances, a new fix every 0.25 s (n = 6, the
//                          origin's correction estimated: 21 sigma points; the redraw included)
//   BM_SrSpfStep34         one generic step with n = 34, n_w = 34, n_v = 16 (n_a = 84, 169 sigma
//                          points) and cheap synthetic models f = x + 0.01 sin(x) + w,
//                          h = 16 rows of x + 0.01 x^2 + v: the filter's own cost (the real
//                          aircraft model is stepped by aero_bench.cpp); arg 1:
//                          with the 16-row update, 0: prediction only. Labels give sigma_f.
//   BM_SyntheticModels34   the synthetic f and h calls of one updating step alone (137 f: the
//                          2 n_v points that perturb only v reuse point 0's f; 169 h), to
//                          subtract: step - models = the filter's own cost.
//   BM_Triangularize       orth{} alone (Householder QR of the transposed deviations): 168 x 34
//                          (A8) and 168 x 16 (S_yy).
#include "sr_spf.hpp"
#include "target_tracker.hpp"

#include "sim/sensors/noise.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <optional>

namespace {

using ocp::spf::Mat;
using ocp::spf::Vec;

constexpr int kN = 34;
constexpr int kNw = 34;
constexpr int kNv = 16;

Vec synthetic_f(const Vec& x, const Vec& w) { return x + 0.01 * x.array().sin().matrix() + w; }

Vec synthetic_h(const Vec& x, const Vec& v) {
  return x.head(kNv) + 0.01 * x.head(kNv).cwiseAbs2() + v;
}

void BM_TargetTrackerStep(benchmark::State& state) {
  const bool gps_origin = state.range(0) != 0;
  ocp::spf::TargetTracker tracker;
  ocp::sim::NoiseRng rng(1);
  double t = 0.0;
  Eigen::Vector2d target(500.0, 200.0);
  const Eigen::Vector2d v(-10.0, 11.0);
  auto measure = [&](double time) {
    const Eigen::Vector2d uav(300.0 * std::cos(0.08 * time), 300.0 * std::sin(0.08 * time));
    const Eigen::Vector2d d = target + v * time - uav;
    ocp::spf::TargetMeasurement m;
    m.range_m = d.norm() + rng.normal();
    m.bearing_rad = std::atan2(d(1), d(0)) + 0.017 * rng.normal();
    m.uav_position_ne_m = uav;
    if (gps_origin) {
      m.origin_fix_covariance_m2 = 2.25 * Eigen::Matrix2d::Identity();
      m.origin_white_covariance_m2 = 1e-3 * Eigen::Matrix2d::Identity();
      m.origin_fix_id = static_cast<std::int64_t>(std::floor(time / 0.25));
    }
    return m;
  };
  tracker.step(0.1, measure(t));
  for (int k = 0; k < 100; ++k) tracker.step(0.1, measure(t += 0.1));  // converge first
  int failed = 0;
  for (auto _ : state) {
    const std::optional<ocp::spf::TargetMeasurement> m = measure(t += 0.1);
    const ocp::spf::StepReport r = tracker.step(0.1, m);
    failed += r.recovered ? 1 : 0;
    benchmark::DoNotOptimize(tracker.filter().x().data());
  }
  state.counters["recovered_steps"] = failed;
}
BENCHMARK(BM_TargetTrackerStep)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_SrSpfStep34(benchmark::State& state) {
  const bool with_update = state.range(0) != 0;
  ocp::spf::SrSpfOptions options;
  options.sigma_f = state.range(1) == 0 ? std::sqrt(3.0) : std::sqrt(84.0);
  ocp::spf::SrSpf filter(kN, kNw, kNv, options);
  filter.reset(Vec::Constant(kN, 0.1), 0.1 * Mat::Identity(kN, kN));
  const Mat sQ = 0.01 * Mat::Identity(kNw, kNw);
  const Mat sR = 0.05 * Mat::Identity(kNv, kNv);
  const ocp::spf::ProcessFn f = synthetic_f;
  const ocp::spf::MeasurementFn h = synthetic_h;
  ocp::sim::NoiseRng rng(3);
  Vec xt = Vec::Constant(kN, 0.1);
  Vec y(kNv);
  int failed = 0;
  for (auto _ : state) {
    state.PauseTiming();
    Vec w(kNw), v(kNv);
    for (int i = 0; i < kNw; ++i) w(i) = 0.01 * rng.normal();
    for (int i = 0; i < kNv; ++i) v(i) = 0.05 * rng.normal();
    xt = synthetic_f(xt, w);
    y = synthetic_h(xt, v);
    state.ResumeTiming();
    const ocp::spf::StepReport r =
        with_update ? filter.step(f, sQ, &h, &y, sR) : filter.step(f, sQ, nullptr, nullptr, sR);
    failed += r.recovered ? 1 : 0;
    benchmark::DoNotOptimize(filter.x().data());
  }
  state.counters["recovered_steps"] = failed;
  state.SetLabel(state.range(1) == 0 ? "sigma_f=sqrt(3), W0c<0" : "sigma_f=sqrt(n_a), W0c=2");
}
BENCHMARK(BM_SrSpfStep34)
    ->ArgsProduct({{1, 0}, {0, 1}})
    ->ArgNames({"update", "sf"})
    ->Unit(benchmark::kMicrosecond);

void BM_SyntheticModels34(benchmark::State& state) {
  const ocp::spf::ProcessFn f = synthetic_f;
  const ocp::spf::MeasurementFn h = synthetic_h;
  const Vec x = Vec::Constant(kN, 0.1);
  const Vec w = Vec::Constant(kNw, 0.01);
  const Vec v = Vec::Constant(kNv, 0.01);
  for (auto _ : state) {
    for (int i = 0; i < 169; ++i) {
      Vec a = i < 137 ? f(x, w) : x;
      benchmark::DoNotOptimize(a.data());
      Vec b = h(a, v);
      benchmark::DoNotOptimize(b.data());
    }
  }
}
BENCHMARK(BM_SyntheticModels34)->Unit(benchmark::kMicrosecond);

void BM_Triangularize(benchmark::State& state) {
  const int cols = static_cast<int>(state.range(0));
  ocp::sim::NoiseRng rng(5);
  const Mat At = Mat::NullaryExpr(168, cols, [&] { return rng.normal(); });
  Eigen::HouseholderQR<Mat> qr(168, cols);
  Mat L;
  for (auto _ : state) {
    ocp::spf::triangularize(At, qr, L);
    benchmark::DoNotOptimize(L.data());
  }
}
BENCHMARK(BM_Triangularize)->Arg(34)->Arg(16)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
