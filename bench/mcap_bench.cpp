// MCAP writer throughput: 1 KB samples (ocp::msg::BenchSample, serialized by Fast DDS as the
// recorder receives them) written with McapWriter to a real file (page cache; the default sync
// policy, McapSync::kNone), without and with zstd chunk compression, default chunk size
// (256 KiB). Items/s = messages/s, bytes/s = payload bytes/s (the file's size is reported as a
// counter, to show the compression ratio).
//
// Two payloads: "telemetry" (the 1000 payload bytes are 125 doubles: 40 noisy measurements, 45
// values that change every 100 samples, 40 zeros; see samples()) and "random" (incompressible:
// zstd's worst case). The compression ratio depends on the data: file_per_payload shows it.
//
// Files go to $OCP_BENCH_DIR or the temporary directory, and are removed afterwards.
#include <ocp/mcap.hpp>
#include <ocp/msg/bench_traits.hpp>
#include <ocp/type_registry.hpp>

#include <benchmark/benchmark.h>

#include <fastdds/rtps/common/SerializedPayload.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <vector>

namespace {

using Bytes = std::vector<std::uint8_t>;

/// Distinct samples written in rotation: 1024 of them (1 MiB), so that no sample repeats within
/// a 256 KiB chunk, where zstd would find it whole and flatter itself.
constexpr std::size_t kRing = 1024;

std::vector<Bytes> samples(bool telemetry) {
  std::vector<Bytes> out;
  std::mt19937_64 rng(42);
  ocp::TypeSupport<ocp::msg::BenchSample>::PubSubType ts;
  for (std::size_t k = 0; k < kRing; ++k) {
    ocp::msg::BenchSample s;
    s.header().stamp_ns(static_cast<std::int64_t>(k) * 10'000'000LL);
    s.header().seq(k);
    s.header().source_id(0x1234abcd);
    auto& p = s.payload();
    if (telemetry) {
      // 125 doubles: 40 measured signals (smooth plus sensor noise: every mantissa bit changes),
      // 45 slowly updated values (estimates, set points: the same for 100 samples), 40 zeros
      // (unused array slots, invalid measurements).
      for (std::size_t i = 0; i < p.size() / 8; ++i) {
        const double t = static_cast<double>(i < 40 ? k : k / 100);
        double v = 0.0;
        if (i < 85) v = std::sin(0.01 * t + 0.1 * static_cast<double>(i)) * 100.0;
        if (i < 40) v += 1e-3 * std::normal_distribution<double>()(rng);
        std::memcpy(p.data() + 8 * i, &v, 8);
      }
    } else {
      for (auto& b : p) b = static_cast<std::uint8_t>(rng());
    }
    eprosima::fastrtps::rtps::SerializedPayload_t payload(ts.getSerializedSizeProvider(&s)());
    ts.serialize(&s, &payload);
    out.emplace_back(payload.data, payload.data + payload.length);
  }
  return out;
}

std::string bench_path() {
  const char* dir = std::getenv("OCP_BENCH_DIR");
  const std::filesystem::path d = dir != nullptr ? dir : std::filesystem::temp_directory_path();
  return (d / ("ocp_mcap_bench_" + std::to_string(::getpid()) + ".mcap")).string();
}

void BM_McapWrite(benchmark::State& state) {
  const bool zstd = state.range(0) != 0;
  const bool telemetry = state.range(1) != 0;
  const auto data = samples(telemetry);
  const std::string path = bench_path();
  ocp::McapWriterOptions opt;
  opt.compression = zstd ? ocp::McapCompression::kZstd : ocp::McapCompression::kNone;
  std::uint64_t bytes = 0;
  std::uintmax_t file_size = 0;
  {
    ocp::McapWriter w(path, opt);
    const char* name = ocp::TypeSupport<ocp::msg::BenchSample>::kName;
    const std::uint16_t schema = w.add_schema(name, "omgidl", ocp::TypeRegistry::instance().find(name)->idl_text);
    const std::uint16_t channel = w.add_channel("/bench/sample", "cdr", schema);
    std::uint64_t t = 0;
    std::size_t i = 0;
    for (auto _ : state) {
      const Bytes& b = data[i++ % kRing];
      w.write(channel, t, t, b.data(), b.size());
      t += 1'000'000;  // 1 kHz of log time: the size bound closes chunks, not the 1 s span
      bytes += b.size();
    }
    w.close();
    file_size = std::filesystem::file_size(path);
  }
  std::filesystem::remove(path);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
  state.counters["file_per_payload"] = bytes > 0 ? static_cast<double>(file_size) / static_cast<double>(bytes) : 0.0;
  state.SetLabel(std::string(zstd ? "zstd" : "none") + "/" + (telemetry ? "telemetry" : "random"));
}
BENCHMARK(BM_McapWrite)
    ->ArgNames({"zstd", "telemetry"})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({0, 0})
    ->Args({1, 0})
    ->MinTime(1.0);

/// Indexed read-back of what the writer wrote, for scale (McapReader::read of every message).
void BM_McapRead(benchmark::State& state) {
  const bool zstd = state.range(0) != 0;
  const auto data = samples(true);
  const std::string path = bench_path();
  ocp::McapWriterOptions opt;
  opt.compression = zstd ? ocp::McapCompression::kZstd : ocp::McapCompression::kNone;
  constexpr int kMessages = 20000;
  {
    ocp::McapWriter w(path, opt);
    const std::uint16_t channel = w.add_channel("/bench/sample", "cdr", 0);
    for (int i = 0; i < kMessages; ++i) {
      const Bytes& b = data[static_cast<std::size_t>(i) % kRing];
      w.write(channel, static_cast<std::uint64_t>(i) * 1'000'000, 0, b.data(), b.size());
    }
    w.close();
  }
  std::uint64_t bytes = 0;
  for (auto _ : state) {
    ocp::McapReader r(path);
    r.read([&](const ocp::McapMessageView& m) { bytes += m.size; });
  }
  std::filesystem::remove(path);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kMessages);
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
  state.SetLabel(zstd ? "zstd/telemetry" : "none/telemetry");
}
BENCHMARK(BM_McapRead)->ArgName("zstd")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

/// The CRC-32 every byte goes through twice on the way out (chunk CRC, data-section CRC).
void BM_Crc32(benchmark::State& state) {
  Bytes b(static_cast<std::size_t>(state.range(0)));
  std::mt19937 rng(1);
  for (auto& x : b) x = static_cast<std::uint8_t>(rng());
  std::uint32_t c = 0;
  for (auto _ : state) {
    c = ocp::mcap_crc32(c, b.data(), b.size());
    benchmark::DoNotOptimize(c);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0));
}
BENCHMARK(BM_Crc32)->Arg(1024)->Arg(256 * 1024);

}  // namespace

BENCHMARK_MAIN();
