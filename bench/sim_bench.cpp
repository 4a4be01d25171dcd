// The SeaScan simulator alone (components/aircraft_sim core: model + wind + actuators + sensors),
// one core, at 100 Hz: simulated seconds per wall-clock second. Target: >= 2000x.
#include "components/aircraft_sim/aircraft_sim.hpp"

#include <benchmark/benchmark.h>

namespace {

using namespace ocp::sim;

void Simulator100Hz(benchmark::State& state) {
  AircraftSimParams p;
  p.dt_s = 0.01;
  const bool turbulent = state.range(0) != 0;
  if (turbulent) {
    p.wind.steady_speed_mps = 12.0;
    p.wind.steady_from_deg = 250.0;
    p.wind.turbulence_w20_mps = w20_mps(TurbulenceSeverity::kLight);
  }
  AircraftSimulator sim(p, 42);
  auto u = sim.trim_input();
  double t = 0.0;
  std::int64_t steps = 0;
  for (auto _ : state) {
    // A gentle aileron doublet keeps the state moving (not a fixed point).
    u(ocp::aircraft::kAileron) = sim.trim_input()(ocp::aircraft::kAileron) + ((steps / 200) % 2 ? 0.01 : -0.01);
    const StepResult r = sim.step(t, u);
    benchmark::DoNotOptimize(r);
    t += p.dt_s;
    ++steps;
  }
  state.counters["realtime_factor"] =
      benchmark::Counter(static_cast<double>(steps) * p.dt_s, benchmark::Counter::kIsRate);
  state.SetLabel(turbulent ? "12 m/s wind + light Dryden turbulence, all sensors" : "calm air, all sensors");
}
BENCHMARK(Simulator100Hz)->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
