// MAVLink codec benchmarks (Google Benchmark): encoding and parsing one HIL_SENSOR frame (the
// HIL link's most frequent message, 65 bytes of payload), unsigned and signed; one 50 Hz cycle
// of the link's two cores against each other. Results: docs/performance.md, "MAVLink codec".
#include "bridge.hpp"
#include "mavlink.hpp"
#include "vehicle_link.hpp"

#include <benchmark/benchmark.h>

#include <vector>

namespace {

using namespace ocp::mavlink;

Message sensor() {
  Message m(*find("HIL_SENSOR"));
  m.set_uint("time_usec", 123456789);
  m.set("xacc", 0.1), m.set("yacc", -0.2), m.set("zacc", -9.8);
  m.set("xgyro", 0.01), m.set("ygyro", 0.02), m.set("zgyro", -0.03);
  m.set("abs_pressure", 1001.3), m.set("pressure_alt", 100.2), m.set("temperature", 15.0);
  m.set_uint("fields_updated", 0x1fff);
  return m;
}

SigningKey key() {
  SigningKey k;
  k.secret.fill(7);
  return k;
}

void BM_Encode(benchmark::State& state) {
  const Message m = sensor();
  const SigningKey k = key();
  const bool sign = state.range(0) != 0;
  std::uint64_t ts = 1;
  for (auto _ : state) benchmark::DoNotOptimize(encode(m, {}, sign ? &k : nullptr, ++ts));
}
BENCHMARK(BM_Encode)->Arg(0)->Arg(1);

// Parsing a stream of 1000 frames (a fresh parser each time: the replay window), per frame.
void BM_Parse(benchmark::State& state) {
  const Message m = sensor();
  const SigningKey k = key();
  const bool sign = state.range(0) != 0;
  std::vector<std::uint8_t> stream;
  for (std::uint64_t ts = 1; ts <= 1000; ++ts) {
    const auto f = encode(m, {}, sign ? &k : nullptr, ts);
    stream.insert(stream.end(), f.begin(), f.end());
  }
  for (auto _ : state) {
    Parser p(sign ? std::optional<SigningKey>(k) : std::nullopt);
    const auto frames = p.feed(stream);
    if (frames.size() != 1000 || p.counts().skipped_bytes != 0) state.SkipWithError("not every frame parsed cleanly");
    benchmark::DoNotOptimize(frames.data());
  }
  state.SetItemsProcessed(state.iterations() * 1000);
}
BENCHMARK(BM_Parse)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// One 50 Hz cycle of the link in the external mode, both sides' cores (what each component's `io`
// task does besides its ports and socket): the vehicle side's telemetry and heartbeats encoded,
// parsed by the payload side and given to the bridge, the bridge's setpoint encoded, parsed by
// the vehicle side and given to its link.
void BM_LinkCycle(benchmark::State& state) {
  Bridge bridge{BridgeParams{}};
  VehicleLink link{VehicleLinkParams{}};
  Parser at_payload, at_vehicle;
  VehicleReport r;
  r.down = -100.0, r.v_north = 25.0;
  double t = 0.0;
  std::size_t frames = 0;
  const auto cycle = [&] {
    for (const auto& d : link.step(t, r))
      for (const Frame& f : at_payload.feed(d)) bridge.receive(f, t), ++frames;
    bridge.set_target(2000.0, 0.0, 120.0, t);
    for (const auto& d : bridge.frames_due(t))
      for (const Frame& f : at_vehicle.feed(d)) link.receive(f, t), ++frames;
    t += 0.02;
    r.north += 0.5;
  };
  for (int i = 0; i < 200; ++i) cycle();  // 4 s: the external mode is in
  if (link.mode() != VehicleLink::Mode::kExternal) state.SkipWithError("not in the external mode");
  frames = 0;
  for (auto _ : state) cycle();
  state.counters["frames_per_cycle"] = static_cast<double>(frames) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_LinkCycle)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
