// Soak (a benchmark, not CI; docs/performance.md "Soak"): 25 source -> sink pairs, 50
// components, every topic at 1 kHz, in real time, in one process, for OCP_SOAK_S seconds
// (default 600). A sink takes every sample of its reliable topic (queue policy): a gap in the
// sequence numbers is a lost sample. Its latency is its release's time minus the sample's stamp
// (both the run's clock): one period when the sample was there by the next release. Every
// OCP_SOAK_WINDOW_S (default 60) the program prints the window's samples, losses, latency
// p50 / p99 / max and the process's resident memory, and at the end the totals; exit status 1
// when a sample was lost.
//   build/bench/soak                     (OCP_SOAK_S=60 for a short run)
#include <ocp/container.hpp>
#include <ocp/deployment.hpp>
#include <ocp/msg/signal_traits.hpp>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace {

/// Latency histogram of the whole process, 10 us bins to 100 ms, per window and in total.
class Stats {
 public:
  static Stats& instance() {
    static Stats s;
    return s;
  }
  void add(std::int64_t latency_ns, std::uint64_t lost) {
    const std::size_t b = static_cast<std::size_t>(std::clamp<std::int64_t>(latency_ns / 10'000, 0, kBins - 1));
    std::lock_guard<std::mutex> l(m_);
    ++window_[b];
    ++total_[b];
    window_max_ = std::max(window_max_, latency_ns);
    total_max_ = std::max(total_max_, latency_ns);
    window_lost_ += lost;
    total_lost_ += lost;
  }
  struct Summary {
    std::uint64_t samples = 0, lost = 0;
    double p50_ms = 0, p99_ms = 0, max_ms = 0;
  };
  Summary window(bool reset) {
    std::lock_guard<std::mutex> l(m_);
    Summary s = summarize(window_, window_lost_, window_max_);
    if (reset) {
      window_.fill(0);
      window_lost_ = 0;
      window_max_ = 0;
    }
    return s;
  }
  Summary total() {
    std::lock_guard<std::mutex> l(m_);
    return summarize(total_, total_lost_, total_max_);
  }

 private:
  static constexpr std::int64_t kBins = 10'000;
  static Summary summarize(const std::array<std::uint64_t, kBins>& h, std::uint64_t lost, std::int64_t max_ns) {
    Summary s;
    for (const auto n : h) s.samples += n;
    s.lost = lost;
    s.max_ms = static_cast<double>(max_ns) * 1e-6;
    const auto q = [&](double f) {
      const auto rank = static_cast<std::uint64_t>(std::max(1.0, f * static_cast<double>(s.samples)));
      std::uint64_t seen = 0;
      for (std::int64_t b = 0; b < kBins; ++b)
        if ((seen += h[static_cast<std::size_t>(b)]) >= rank) return static_cast<double>(b) * 0.01;
      return static_cast<double>(kBins) * 0.01;
    };
    if (s.samples > 0) s.p50_ms = q(0.5), s.p99_ms = q(0.99);
    return s;
  }
  std::mutex m_;
  std::array<std::uint64_t, kBins> window_{}, total_{};
  std::int64_t window_max_ = 0, total_max_ = 0;
  std::uint64_t window_lost_ = 0, total_lost_ = 0;
};

class SoakSource final : public ocp::Component {
 public:
  explicit SoakSource(ocp::ComponentContext& ctx) : out_(ctx.output<ocp::msg::Signal>("out", {.description = "a counter"})) {
    ctx.periodic("step", this, &SoakSource::step, {.default_rate_hz = 1000.0});
  }

 private:
  void step(const ocp::Tick&) {
    ocp::msg::Signal s;
    s.size(1);
    s.value()[0] = static_cast<double>(n_++);
    out_.publish(s);
  }
  ocp::Output<ocp::msg::Signal> out_;
  std::uint64_t n_ = 0;
};

class SoakSink final : public ocp::Component {
 public:
  explicit SoakSink(ocp::ComponentContext& ctx)
      : in_(ctx.input<ocp::msg::Signal>("in", {.policy = ocp::InputPolicy::kQueue, .depth = 1024, .description = "the source's counter"})),
        received_(ctx.counter("received")), lost_(ctx.counter("lost")) {
    ctx.periodic("step", this, &SoakSink::step, {.default_rate_hz = 1000.0});
  }

 private:
  void step(const ocp::Tick& tick) {
    for (const ocp::msg::Signal& s : in_.take()) {
      const std::uint64_t seq = s.header().seq();
      const std::uint64_t gap = have_ && seq > next_ ? seq - next_ : 0;
      next_ = seq + 1;
      have_ = true;
      received_.increment();
      lost_.increment(static_cast<std::int64_t>(gap));
      Stats::instance().add(tick.time_ns - s.header().stamp_ns(), gap);
    }
  }
  ocp::Input<ocp::msg::Signal> in_;
  ocp::Counter received_, lost_;
  std::uint64_t next_ = 0;
  bool have_ = false;
};

double resident_mb() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  f >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

double env_seconds(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::atof(v) : fallback;
}

}  // namespace

OCP_REGISTER_COMPONENT("ocp.bench.SoakSource", SoakSource, "soak: a counter at 1 kHz");
OCP_REGISTER_COMPONENT("ocp.bench.SoakSink", SoakSink, "soak: takes every sample, counts gaps and latency");

int main() {
  const double run_s = env_seconds("OCP_SOAK_S", 600.0), window_s = env_seconds("OCP_SOAK_WINDOW_S", 60.0);
  constexpr int kPairs = 25;
  std::string yaml = "deployment: soak\ndomain: 71\nclock: {mode: realtime, tick_hz: 1000, speed: 1}\nstop: {after_s: " +
                     std::to_string(run_s) + "}\ncomponents:\n";
  for (int i = 0; i < kPairs; ++i) {
    const std::string t = "/soak/" + std::to_string(i);
    yaml += "  src" + std::to_string(i) + ": {type: ocp.bench.SoakSource, ports: {out: " + t + "}}\n";
    yaml += "  sink" + std::to_string(i) + ": {type: ocp.bench.SoakSink, ports: {in: " + t + "}}\n";
  }
  const std::string file = (std::filesystem::temp_directory_path() / ("ocp_soak_" + std::to_string(getpid()) + ".yaml")).string();
  std::ofstream(file) << yaml;
  ocp::Diagnostics d;
  auto tree = ocp::load_descriptor_tree(file, {}, d);
  auto cfg = ocp::parse_deployment(tree, file, d);
  auto assembly = d.empty() ? ocp::Assembly::build(cfg, d) : nullptr;
  std::remove(file.c_str());
  if (!assembly) {
    std::fprintf(stderr, "%s", d.str().c_str());
    return 2;
  }
  ocp::RunOptions opts;
  opts.run_id = "soak";
  ocp::Container c(*assembly, opts);
  c.connect();
  std::printf("soak: %d components, %d topics at 1 kHz, real time, %.0f s; windows of %.0f s\n", 2 * kPairs, kPairs, run_s, window_s);
  std::printf("%8s %10s %6s %8s %8s %8s %10s\n", "t (s)", "samples", "lost", "p50 ms", "p99 ms", "max ms", "RSS MB");
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  std::thread monitor([&] {
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 1;; ++k) {
      std::unique_lock<std::mutex> l(m);
      if (cv.wait_until(l, t0 + std::chrono::duration<double>(k * window_s), [&] { return done; })) return;
      const Stats::Summary s = Stats::instance().window(true);
      std::printf("%8.0f %10llu %6llu %8.2f %8.2f %8.2f %10.1f\n", k * window_s, static_cast<unsigned long long>(s.samples),
                  static_cast<unsigned long long>(s.lost), s.p50_ms, s.p99_ms, s.max_ms, resident_mb());
      std::fflush(stdout);
    }
  });
  const ocp::RunSummary r = c.run_realtime();
  {
    std::lock_guard<std::mutex> l(m);
    done = true;
  }
  cv.notify_all();
  monitor.join();
  const Stats::Summary t = Stats::instance().total();
  std::printf("total: %llu samples in %.1f s, %llu lost, latency p50 %.2f ms, p99 %.2f ms, max %.2f ms; RSS %.1f MB; %s\n",
              static_cast<unsigned long long>(t.samples), r.wall_s, static_cast<unsigned long long>(t.lost), t.p50_ms, t.p99_ms,
              t.max_ms, resident_mb(), r.stop_reason.c_str());
  std::printf("%s", c.health_table().c_str());
  return t.lost == 0 && t.samples > 0 ? 0 : 1;
}
