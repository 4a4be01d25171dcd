// One SR-SPF step of the 34-state aircraft filter (target: <= 150 us): the real
// estimation model (aero_model.hpp: RK4 of the SeaScan model with the derivatives from the
// state) and a full 16-row sensor update, at a trimmed flight condition.
#include "aero_model.hpp"
#include "sr_spf.hpp"

#include "sim/aircraft/trim.hpp"

#include <benchmark/benchmark.h>

namespace {

using namespace ocp::spf;

void BM_AeroFilterStep(benchmark::State& state) {
  const bool update = state.range(0) != 0;
  AeroModelConfig cfg;
  cfg.dt_s = 0.05;
  const AeroModel model(cfg);
  const auto trim = ocp::aircraft::trim(cfg.known, {});
  Vec x0(kAeroNumStates);
  x0.head<kNumAircraftStates>() = trim.state;
  x0(ocp::aircraft::kH) = 100.0;
  x0.tail<kNumDerivatives>() = table2_defaults();
  SrSpfOptions opts;
  opts.additive_process_noise = state.range(1) != 0;
  SrSpf filter(kAeroNumStates, kAeroNumStates, kNumMeasurementRows, opts);
  filter.reset(x0, aero_initial_sqrt_covariance(default_initial_state_sigma(), derivative_sigma(table2_defaults())));
  const Mat sqrt_Q = aero_process_noise_sqrt(model);
  const Mat sqrt_R = measurement_noise_sqrt(default_measurement_noise_sigma());
  const Vec u = trim.input;
  const std::uint32_t mask = 31;  // every sensor
  const Vec y = model.h(x0, u, Vec::Zero(kNumMeasurementRows), mask);
  const ProcessFn f = [&](const Vec& x, const Vec& w) { return model.f(x, u, w); };
  const MeasurementFn h = [&](const Vec& x, const Vec& v) { return model.h(x, u, v, mask); };
  for (auto _ : state) {
    const StepReport r = filter.step(f, sqrt_Q, update ? &h : nullptr, update ? &y : nullptr, sqrt_R);
    benchmark::DoNotOptimize(r);
    if (r.recovered) state.SkipWithError(r.message.c_str());
  }
  state.SetLabel(update ? "predict + 16-row update (n_a = 84, 169 sigma points)" : "prediction only");
}
BENCHMARK(BM_AeroFilterStep)->Args({1, 1})->Args({1, 0})->Args({0, 1})->ArgNames({"update", "additive_w"})->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
