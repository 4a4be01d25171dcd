// Across processes: port-to-port latency next to raw Fast DDS (same 1 KB sample, same profile,
// same reliable QoS, data sharing as Fast DDS chooses for a plain type), lockstep ticks per
// second of the 3-process demo, and real-time rates and jitter of the demo.
//
// Latency: a ping-pong with a forked echo process; one-way latency = round trip / 2.
// Each also with DDS Security (`ocp security init`, the protection kind as an argument): the
// overhead of authentication, access control and AES-GCM-GMAC.
#include <ocp/container.hpp>
#include <ocp/dds.hpp>
#include <ocp/deployment.hpp>
#include <ocp/detail/dds_backends.hpp>
#include <ocp/msg/bench_traits.hpp>
#include <ocp/port.hpp>

#include <benchmark/benchmark.h>

#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace {

namespace dds = eprosima::fastdds::dds;
using ocp::msg::BenchSample;
using Clock = std::chrono::steady_clock;

struct Endpoint {
  dds::DomainParticipant* participant = nullptr;
  dds::DataWriter* writer = nullptr;
  dds::DataReader* reader = nullptr;
  dds::WaitSet waitset;

  Endpoint(int domain, const std::string& out_topic, const std::string& in_topic,
           const std::string& security_dir = "", const std::string& identity = "") {
    ocp::DdsOptions o;
    if (!security_dir.empty()) {
      const std::string d = security_dir + "/" + identity;
      o.security.ca = security_dir + "/ca.pem";
      o.security.governance = security_dir + "/governance.p7s";
      o.security.certificate = d + "/cert.pem";
      o.security.private_key = d + "/key.pem";
      o.security.permissions = d + "/permissions.p7s";
    }
    participant = dds::DomainParticipantFactory::get_instance()->create_participant(domain, ocp::participant_qos(o));
    dds::TypeSupport ts(new ocp::TypeSupport<BenchSample>::PubSubType());
    ts.register_type(participant, ocp::TypeSupport<BenchSample>::kName);
    auto* to = participant->create_topic(out_topic, ocp::TypeSupport<BenchSample>::kName, dds::TOPIC_QOS_DEFAULT);
    auto* ti = participant->create_topic(in_topic, ocp::TypeSupport<BenchSample>::kName, dds::TOPIC_QOS_DEFAULT);
    writer = participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT)->create_datawriter(to, ocp::writer_qos(16, true));
    reader = participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT)->create_datareader(ti, ocp::reader_qos(64, true));
    reader->get_statuscondition().set_enabled_statuses(dds::StatusMask::data_available());
    waitset.attach_condition(reader->get_statuscondition());
  }
  ~Endpoint() {
    participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }
  void wait_matched() {
    for (int i = 0; i < 5000; ++i) {
      dds::PublicationMatchedStatus w;
      dds::SubscriptionMatchedStatus r;
      writer->get_publication_matched_status(w);
      reader->get_subscription_matched_status(r);
      if (w.current_count > 0 && r.current_count > 0) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    throw std::runtime_error("not matched");
  }
  void wait_data() {
    dds::ConditionSeq active;
    waitset.wait(active, eprosima::fastrtps::Duration_t(1, 0));
  }
};

/// A descriptor secured with the protection kind ("" : none, no files), its security files
/// made by `ocp security init`; `body` is the rest of the descriptor.
struct Secured {
  std::string descriptor;
  std::string dir;
  void remove() const {
    std::error_code ec;
    if (!dir.empty()) std::filesystem::remove_all(dir, ec);
    if (!descriptor.empty()) std::filesystem::remove(descriptor, ec);
  }
};
Secured security_files(const std::string& name, const std::string& protection, const std::string& body) {
  if (protection.empty()) return {};
  const std::string base = (std::filesystem::temp_directory_path() /
                            ("ocp_bench_security_" + std::to_string(getpid()) + "_" + name + "_" + protection))
                               .string();
  Secured s{base + ".yaml", base};
  std::ofstream(s.descriptor) << body << "\nsecurity: {dir: " << s.dir << ", protection: " << protection << "}\n";
  const std::string cmd = std::string(OCP_EXE) + " security init " + s.descriptor + " > /dev/null";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("ocp security init failed: " + cmd);
  return s;
}

/// The ping-pong's two participants as a deployment's processes, for their permissions: process
/// ping writes /bench/ping and reads /bench/pong, process pong the reverse (the demo's
/// components stand in; permissions name topics, not types).
const char* kPingPongWiring =
    "deployment: bench_pingpong\n"
    "processes: {ping: [setpoint, controller], pong: [plant]}\n"
    "components:\n"
    "  setpoint: {type: ocp.demo.SetPoint, tasks: {step: {rate_hz: 10}}, ports: {setpoint: /bench/setpoint}}\n"
    "  controller:\n"
    "    type: ocp.demo.PiController\n"
    "    tasks: {step: {rate_hz: 50}}\n"
    "    ports: {setpoint: /bench/setpoint, measurement: /bench/pong, command: /bench/ping}\n"
    "  plant: {type: ocp.demo.FirstOrderPlant, tasks: {step: {rate_hz: 100}}, ports: {command: /bench/ping, measurement: /bench/pong}}\n";

/// The echo side: raw (take + write) or through ocp ports (drain + publish).
void echo_main(int domain, bool ports, const std::string& security_dir) {
  Endpoint e(domain, "/bench/pong", "/bench/ping", security_dir, "pong");
  e.wait_matched();
  ocp::detail::PortClock clock;
  std::atomic<std::uint64_t> written{0};
  ocp::detail::OutputPort<BenchSample> out({"out", ocp::TypeSupport<BenchSample>::kName, false}, &clock, 2);
  ocp::detail::InputPort<BenchSample> in({"in", ocp::TypeSupport<BenchSample>::kName, true}, &clock);
  out.bind(std::make_unique<ocp::detail::DdsWriterBackend>(e.writer, &written, nullptr));
  in.bind(std::make_unique<ocp::detail::DdsReaderBackend>(e.reader));
  BenchSample s;
  dds::SampleInfo info;
  while (true) {
    bool got = false;
    if (ports) {
      // Everything received is visible (far enough from the largest time that the port's
      // check against samples stamped in the future cannot overflow).
      clock.now_ns = INT64_MAX / 2;
      if (in.drain_up_to(1) > 0) {
        s = in.latest()->value;
        got = true;
        // Reply with the ping's stamp, as a lockstep task at the same tick would.
        clock.now_ns = s.header().stamp_ns();
      }
    } else {
      got = e.reader->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK && info.valid_data;
    }
    if (!got) {
      e.wait_data();
      continue;
    }
    if (s.header().seq() == UINT64_MAX) break;
    if (ports) {
      const auto seq = s.header().seq();
      out.publish(s);
      (void)seq;
    } else {
      e.writer->write(&s);
    }
  }
}

const char* protection_of(std::int64_t arg) {
  return arg == 0 ? "" : arg == 1 ? "none" : arg == 2 ? "sign" : "encrypt";
}

/// range(0): ocp ports (1) or raw Fast DDS (0); range(1): security off (0) or the protection
/// kind none (1, authentication and access control), sign (2), encrypt (3).
void CrossProcessLatency(benchmark::State& state) {
  const bool ports = state.range(0) != 0;
  const std::string protection = protection_of(state.range(1));
  const Secured secured = security_files("pingpong", protection, kPingPongWiring);
  const std::string& security_dir = secured.dir;
  const int domain = ports ? 65 : 64;
  // A fresh process (fork + exec): Fast DDS's singletons and threads do not survive a fork.
  const pid_t child = fork();
  if (child == 0) {
    const std::string d = std::to_string(domain);
    execl("/proc/self/exe", "distributed_bench", "--echo", d.c_str(), ports ? "1" : "0", security_dir.c_str(), nullptr);
    _exit(127);
  }
  std::vector<double> one_way_us;
  bool child_done = false;
  {
    Endpoint e(domain, "/bench/ping", "/bench/pong", security_dir, "ping");
    e.wait_matched();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the echo side matched too
    ocp::detail::PortClock clock;
    std::atomic<std::uint64_t> written{0};
    ocp::detail::OutputPort<BenchSample> out({"out", ocp::TypeSupport<BenchSample>::kName, false}, &clock, 1);
    ocp::detail::InputPort<BenchSample> in({"in", ocp::TypeSupport<BenchSample>::kName, true}, &clock);
    out.bind(std::make_unique<ocp::detail::DdsWriterBackend>(e.writer, &written, nullptr));
    in.bind(std::make_unique<ocp::detail::DdsReaderBackend>(e.reader));
    BenchSample s;
    dds::SampleInfo info;
    std::uint64_t seq = 0;
    for (auto _ : state) {
      const auto t0 = Clock::now();
      if (ports) {
        // Logical time moves forward as in a lockstep run: the ping is stamped k, the echo's
        // reply too, and it is visible at k + 1. (A constant time would leave every sample
        // invisible and the port's buffer growing.)
        clock.now_ns = static_cast<ocp::TimeNs>(seq++);
        out.publish(s);
        clock.now_ns += 1;
        // The lockstep executor knows how many samples to expect; so does this loop: one.
        while (in.drain_up_to(1) == 0) e.wait_data();
      } else {
        s.header().seq(seq++);
        e.writer->write(&s);
        BenchSample r;
        while (!(e.reader->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK && info.valid_data)) e.wait_data();
      }
      const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / 2;
      one_way_us.push_back(us);
      state.SetIterationTime(us * 1e-6);
    }
    s.header().seq(UINT64_MAX);
    e.writer->write(&s);
    // The echo process ends by itself on that sample (and so removes its shared-memory
    // segments); it is killed only if it does not within 5 s.
    for (int i = 0; i < 500; ++i) {
      if (waitpid(child, nullptr, WNOHANG) == child) {
        child_done = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  if (!child_done) {
    kill(child, SIGKILL);
    waitpid(child, nullptr, 0);
  }
  std::sort(one_way_us.begin(), one_way_us.end());
  if (!one_way_us.empty()) {
    state.counters["p50_us"] = one_way_us[one_way_us.size() / 2];
    state.counters["p99_us"] = one_way_us[one_way_us.size() * 99 / 100];
  }
  secured.remove();
  state.SetLabel(std::string(ports ? "ocp ports, reliable" : "raw Fast DDS, reliable") +
                 (protection.empty() ? "" : ", security " + protection));
}

/// `ocp launch` of the 3-process demo; ticks/s from its summary line. range(0): security as in
/// CrossProcessLatency's range(1).
void LockstepThreeProcesses(benchmark::State& state) {
  const std::string protection = protection_of(state.range(0));
  const std::string demo = std::string(OCP_SOURCE_DIR) + "/deployments/demo_feedback.yaml";
  const Secured secured = security_files("demo", protection, "extends: " + demo);
  state.SetLabel(protection.empty() ? "security off" : "security " + protection);
  for (auto _ : state) {
    const std::string cmd = std::string(OCP_EXE) + " launch " + (secured.descriptor.empty() ? demo : secured.descriptor) +
                            " --domain 66 --stop-after 50 -q 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    std::string out;
    char buf[4096];
    while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
    pclose(p);
    std::smatch m;
    if (!std::regex_search(out, m, std::regex("(\\d+) ticks, [0-9.]+ s logical in ([0-9.]+) s wall"))) {
      state.SkipWithError(("no summary: " + out).c_str());
      return;
    }
    const double ticks = std::stod(m[1]);
    const double wall = std::stod(m[2]);
    state.SetIterationTime(wall);
    state.counters["ticks_per_s"] = ticks / wall;
    state.counters["us_per_tick"] = wall * 1e6 / ticks;
  }
  secured.remove();
}

/// The demo in real time for 10 s, one process: measured rate of each task against its
/// configured rate, and the release jitter.
void RealtimeDemo(benchmark::State& state) {
  for (auto _ : state) {
    const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/demo_feedback.yaml";
    ocp::Diagnostics d;
    auto tree = ocp::load_descriptor_tree(file, {"clock.mode=realtime", "clock.speed=1", "stop.after_s=10"}, d);
    auto cfg = ocp::parse_deployment(tree, file, d);
    cfg.domain = 67;
    auto assembly = ocp::Assembly::build(cfg, d);
    if (!assembly) throw std::runtime_error(d.str());
    ocp::RunOptions opts;
    opts.run_id = "bench-rt";
    ocp::Container c(*assembly, opts);
    c.connect();
    const auto s = c.run_realtime();
    state.SetIterationTime(s.wall_s);
    for (const auto& r : c.task_reports()) {
      const std::string k = r.component + "." + r.task;
      state.counters[k + "_rate_err_pct"] = 100.0 * (r.measured_rate_hz - r.rate_hz) / r.rate_hz;
      state.counters[k + "_jitter_p50_us"] = static_cast<double>(r.jitter_p50_ns) * 1e-3;
      state.counters[k + "_jitter_p99_us"] = static_cast<double>(r.jitter_p99_ns) * 1e-3;
      state.counters[k + "_jitter_max_us"] = static_cast<double>(r.jitter_max_ns) * 1e-3;
      state.counters[k + "_overruns"] = static_cast<double>(r.overruns);
    }
  }
}

BENCHMARK(CrossProcessLatency)
    ->ArgsProduct({{0, 1}, {0, 1, 2, 3}})
    ->UseManualTime()
    ->Iterations(3000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(LockstepThreeProcesses)->DenseRange(0, 3)->UseManualTime()->Iterations(3)->Unit(benchmark::kMillisecond);
BENCHMARK(RealtimeDemo)->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  if (argc == 5 && std::string(argv[1]) == "--echo") {
    echo_main(std::atoi(argv[2]), std::string(argv[3]) == "1", argv[4]);
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
