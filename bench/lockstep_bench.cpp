// Lockstep ticks per second of a 10-component deployment in one process (real Fast DDS
// writers and readers, intra-process delivery, the tick-end delivery check), excluding
// participant creation and matching.
//   Demo rates: bench/ten_components.yaml as written (10/50/100 Hz at a 100 Hz tick).
//   All at tick rate: every periodic task at 100 Hz, so every component runs every tick.
#include <ocp/container.hpp>
#include <ocp/deployment.hpp>

#include <benchmark/benchmark.h>

#include <stdexcept>

namespace {

const std::string kFile = std::string(OCP_SOURCE_DIR) + "/bench/ten_components.yaml";

void run(benchmark::State& state, const std::vector<std::string>& sets, int domain) {
  for (auto _ : state) {
    state.PauseTiming();
    ocp::Diagnostics d;
    auto tree = ocp::load_descriptor_tree(kFile, sets, d);
    auto cfg = ocp::parse_deployment(tree, kFile, d);
    cfg.domain = domain;
    auto assembly = d.empty() ? ocp::Assembly::build(cfg, d) : nullptr;
    if (!assembly) throw std::runtime_error(d.str());
    ocp::RunOptions opts;
    opts.run_id = "bench";
    ocp::Container c(*assembly, opts);
    c.connect();
    state.ResumeTiming();
    const ocp::RunSummary s = c.run_lockstep();
    state.SetIterationTime(s.wall_s);
    state.counters["ticks_per_s"] = static_cast<double>(s.ticks) / s.wall_s;
    state.counters["us_per_tick"] = s.wall_s * 1e6 / static_cast<double>(s.ticks);
  }
}

void LockstepDemoRates(benchmark::State& state) { run(state, {"stop.after_s=200"}, 62); }

void LockstepAllAtTickRate(benchmark::State& state) {
  std::vector<std::string> sets = {"stop.after_s=200"};
  for (const char* c : {"sp1", "sp2", "sp3", "pi1", "pi2", "pi3"})
    sets.push_back(std::string(c) + ".tasks.step.rate_hz=100");
  run(state, sets, 63);
}

BENCHMARK(LockstepDemoRates)->UseManualTime()->Iterations(5)->Unit(benchmark::kMillisecond);
BENCHMARK(LockstepAllAtTickRate)->UseManualTime()->Iterations(5)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
