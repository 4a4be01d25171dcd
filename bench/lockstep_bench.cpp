// Lockstep ticks per second of a 10-component deployment in one process (real Fast DDS
// writers and readers, intra-process delivery, the tick-end delivery check), excluding
// participant creation and matching.
//   Demo rates: bench/ten_components.yaml as written (10/50/100 Hz at a 100 Hz tick).
//   All at tick rate: every periodic task at 100 Hz, so every component runs every tick.
//   Mission / MissionRecorded*: tests/data/ground_and_target.yaml (simulator, autopilot, target,
//   tracker, ground station; 45.1 s) without and with a recorder of every topic (ocp.recorder.Recorder,
//   docs/recording.md), uncompressed and zstd: the recorder's cost on a lockstep run.
//   Popup/threads: deployments/popup_avoidance.yaml (75 s: simulator, flight computer, ground
//   station, SR-ESMF, SPP, NMPC) with clock.threads = 1 and 2: the mission's real-time factor.
//   Mission/threads: the light mission of above, the same two ways.
#include <ocp/container.hpp>
#include <ocp/deployment.hpp>

#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <stdexcept>
#include <string>

namespace {

const std::string kFile = std::string(OCP_SOURCE_DIR) + "/bench/ten_components.yaml";

const std::string kMission = std::string(OCP_SOURCE_DIR) + "/tests/data/ground_and_target.yaml";
const std::string kPopup = std::string(OCP_SOURCE_DIR) + "/deployments/popup_avoidance.yaml";

std::string recording() {
  return (std::filesystem::temp_directory_path() / ("ocp_lockstep_bench_" + std::to_string(::getpid()) + ".mcap")).string();
}

void run(benchmark::State& state, const std::vector<std::string>& sets, int domain,
         const std::string& file = kFile) {
  for (auto _ : state) {
    state.PauseTiming();
    ocp::Diagnostics d;
    auto tree = ocp::load_descriptor_tree(file, sets, d);
    auto cfg = ocp::parse_deployment(tree, file, d);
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
    state.counters["real_time_factor"] = ocp::to_seconds(s.logical_ns) / s.wall_s;
    state.counters["shared_ticks"] = static_cast<double>(s.shared_ticks);
  }
}

void LockstepDemoRates(benchmark::State& state) { run(state, {"stop.after_s=200", "clock.threads=1"}, 62); }

void LockstepAllAtTickRate(benchmark::State& state) {
  std::vector<std::string> sets = {"stop.after_s=200", "clock.threads=1"};
  for (const char* c : {"sp1", "sp2", "sp3", "pi1", "pi2", "pi3"})
    sets.push_back(std::string(c) + ".tasks.step.rate_hz=100");
  run(state, sets, 63);
}

std::string threads(const benchmark::State& state) { return "clock.threads=" + std::to_string(state.range(0)); }

void Mission(benchmark::State& state) { run(state, {threads(state)}, 64, kMission); }
void MissionRecorded(benchmark::State& state) {
  run(state, {"clock.threads=1", "record={topics: [\"*\"], exclude: [/ocp/health], file: " + recording() + "}"}, 65, kMission);
  std::filesystem::remove(recording());
}
void MissionRecordedZstd(benchmark::State& state) {
  run(state, {"clock.threads=1", "record={topics: [\"*\"], exclude: [/ocp/health], file: " + recording() + ", compression: zstd}"},
      66, kMission);
  std::filesystem::remove(recording());
}
void Popup(benchmark::State& state) { run(state, {threads(state)}, 67, kPopup); }

BENCHMARK(Popup)->ArgName("threads")->Arg(1)->Arg(2)->UseManualTime()->Iterations(3)->Unit(benchmark::kMillisecond);
BENCHMARK(Mission)->ArgName("threads")->Arg(1)->Arg(2)->UseManualTime()->Iterations(5)->Unit(benchmark::kMillisecond);
BENCHMARK(MissionRecorded)->UseManualTime()->Iterations(5)->Unit(benchmark::kMillisecond);
BENCHMARK(MissionRecordedZstd)->UseManualTime()->Iterations(5)->Unit(benchmark::kMillisecond);
BENCHMARK(LockstepDemoRates)->UseManualTime()->Iterations(5)->Unit(benchmark::kMillisecond);
BENCHMARK(LockstepAllAtTickRate)->UseManualTime()->Iterations(5)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
