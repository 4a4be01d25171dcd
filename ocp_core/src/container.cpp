#include <ocp/container.hpp>

#include <ocp/dds.hpp>
#include <ocp/detail/dds_backends.hpp>
#include <ocp/detail/lockstep.hpp>
#include <ocp/type_registry.hpp>

#include <ocp/msg/clock_traits.hpp>
#include <ocp/msg/health_traits.hpp>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <pthread.h>
#include <sched.h>
#include <time.h>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <thread>

namespace ocp {

namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

namespace {

constexpr const char* kHealthTopic = "/ocp/health";
constexpr const char* kTickTopic = "/ocp/clock/tick";
constexpr const char* kAckTopic = "/ocp/clock/ack";

/// Every published sample as one line: topic, then the CDR bytes in hex (header included). The
/// payload is what Fast DDS puts on the wire, so two traces are equal iff the data were.
class TraceSink {
 public:
  explicit TraceSink(const std::string& path) : f_(std::fopen(path.c_str(), "w")) {
    if (f_ == nullptr) throw std::runtime_error("cannot write the trace file " + path);
  }
  ~TraceSink() {
    if (f_) std::fclose(f_);
  }
  TraceSink(const TraceSink&) = delete;
  TraceSink& operator=(const TraceSink&) = delete;
  void write(const std::string& topic, dds::TopicDataType* type, const void* sample) {
    eprosima::fastrtps::rtps::SerializedPayload_t payload(
        type->getSerializedSizeProvider(const_cast<void*>(sample))());
    if (!type->serialize(const_cast<void*>(sample), &payload)) return;
    std::fprintf(f_, "%s", topic.c_str());
    std::fputc(' ', f_);
    static const char* hex = "0123456789abcdef";
    for (std::uint32_t i = 0; i < payload.length; ++i) {
      std::fputc(hex[payload.data[i] >> 4], f_);
      std::fputc(hex[payload.data[i] & 15], f_);
    }
    std::fputc('\n', f_);
  }

 private:
  FILE* f_;
};

struct TopicState;

/// The trace tap of one writer: its topic's name and type support.
class TraceTap final : public detail::WriteTap {
 public:
  TraceTap(TraceSink* sink, std::string topic, dds::TopicDataType* type)
      : sink_(sink), topic_(std::move(topic)), type_(type) {}
  void on_write(const void* sample) override { sink_->write(topic_, type_, sample); }

 private:
  TraceSink* sink_;
  std::string topic_;
  dds::TopicDataType* type_;
};

struct TopicState {
  dds::Topic* topic = nullptr;
  dds::TopicDataType* type = nullptr;  // owned by the TypeSupport registered on the participant
  std::atomic<std::uint64_t> written{0};  // samples written by this process's writers
};

std::string ns_text(TimeNs ns) {
  char buf[32];
  if (ns < 10'000) {
    std::snprintf(buf, sizeof buf, "%" PRId64 " ns", ns);
  } else if (ns < 10'000'000) {
    std::snprintf(buf, sizeof buf, "%.1f us", static_cast<double>(ns) * 1e-3);
  } else {
    std::snprintf(buf, sizeof buf, "%.1f ms", static_cast<double>(ns) * 1e-6);
  }
  return buf;
}

}  // namespace

struct Container::Impl {
  Assembly& assembly;
  RunOptions opts;
  std::unique_ptr<TraceSink> trace;
  std::vector<std::unique_ptr<TraceTap>> taps;
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  std::map<std::string, TopicState> topics;
  std::vector<dds::DataWriter*> writers;
  std::vector<dds::DataReader*> readers;
  struct Expect {
    std::string who;      // "component.port"
    std::string topic;
    bool is_writer;
    dds::DataWriter* w = nullptr;
    dds::DataReader* r = nullptr;
    int peers = 0;        // matched endpoints expected
  };
  std::vector<Expect> expects;
  // Readers checked at the end of each tick: (port, its topic's state).
  std::vector<std::pair<detail::InputPortBase*, TopicState*>> delivery;
  std::vector<std::pair<detail::InputPortBase*, TopicState*>> local_delivery;  // same-process topics
  // The framework's health output, one sample per component at health.rate_hz.
  detail::PortClock health_clock;
  std::unique_ptr<detail::OutputPort<msg::Health>> health_port;
  std::string stop_request;
  // Topics that cross processes and that this process writes: their counts go into each ack.
  struct RemoteTopic {
    std::uint32_t id;
    const std::atomic<std::uint64_t>* written;
  };
  std::vector<RemoteTopic> remote_written;
  // Distributed lockstep: the master's ticks in, this process's acknowledgements out.
  dds::DataReader* tick_reader = nullptr;
  dds::DataWriter* ack_writer = nullptr;
  std::unique_ptr<dds::WaitSet> reader_waitset;  // wakes on data on any reader
  detail::PortClock clock_port_clock;
  std::unique_ptr<detail::OutputPort<msg::ClockAck>> ack_port;
  std::atomic<std::uint64_t> ack_written{0};

  Impl(Assembly& a, RunOptions o) : assembly(a), opts(std::move(o)) {}

  ~Impl() {
    if (participant != nullptr) {
      participant->delete_contained_entities();
      dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    }
  }

  /// True if every endpoint of the topic is one of this container's ports.
  bool topic_is_local(const std::string& name) const {
    if (name == kHealthTopic) return false;  // every process writes it
    const auto& ti = assembly.topics().at(name);
    std::size_t local = 0;
    for (const auto& inst : assembly.instances()) {
      for (const auto& p : inst.slot->inputs) local += p->info().topic == name;
      for (const auto& p : inst.slot->outputs) local += p->info().topic == name;
    }
    return local == ti.readers.size() + ti.writers.size();
  }

  TopicState& topic_state(const std::string& name, const std::string& type_name) {
    auto it = topics.find(name);
    if (it != topics.end()) return it->second;
    const TypeInfo* ti = TypeRegistry::instance().find(type_name);
    if (ti == nullptr) throw std::runtime_error("type " + type_name + " is not linked into this program");
    dds::TypeSupport ts(ti->make_type_support());
    if (participant->find_type(type_name).empty()) {
      if (ts.register_type(participant, type_name) != ReturnCode_t::RETCODE_OK)
        throw std::runtime_error("cannot register type " + type_name);
    }
    TopicState& st = topics[name];
    st.type = participant->find_type(type_name).get();
    st.topic = participant->create_topic(name, type_name, dds::TOPIC_QOS_DEFAULT);
    if (st.topic == nullptr) throw std::runtime_error("cannot create topic " + name);
    return st;
  }

  void connect() {
    const auto& cfg = assembly.config();
    if (!opts.trace_path.empty()) trace = std::make_unique<TraceSink>(opts.trace_path);
    for (auto& inst : assembly.instances()) inst.slot->output_dir = opts.output_dir;
    DdsOptions dopts;
    dopts.participant_name = cfg.name + "/" + opts.process;
    dopts.participant_id = opts.participant_id;
    apply_dds_config(cfg.dds, dopts);
    participant = dds::DomainParticipantFactory::get_instance()->create_participant(
        cfg.domain, participant_qos(dopts));
    if (participant == nullptr)
      throw std::runtime_error("cannot create a DomainParticipant on domain " +
                               std::to_string(cfg.domain));
    log_entity_created("participant " + dopts.participant_name + " domain " +
                       std::to_string(cfg.domain));
    dds::PublisherQos pq = dds::PUBLISHER_QOS_DEFAULT;
    dds::SubscriberQos sq = dds::SUBSCRIBER_QOS_DEFAULT;
    const std::string partition = opts.run_id.empty() ? "ocp" : opts.run_id;
    pq.partition().push_back(partition.c_str());
    sq.partition().push_back(partition.c_str());
    publisher = participant->create_publisher(pq);
    subscriber = participant->create_subscriber(sq);
    if (publisher == nullptr || subscriber == nullptr)
      throw std::runtime_error("cannot create the publisher or subscriber");

    const auto& topic_infos = assembly.topics();
    for (auto& inst : assembly.instances()) {
      auto& slot = *inst.slot;
      for (auto& out : slot.outputs) {
        const auto& info = out->info();
        if (info.topic.empty()) continue;
        TopicState& ts = topic_state(info.topic, info.type_name);
        dds::DataWriter* w =
            publisher->create_datawriter(ts.topic, writer_qos(16, !topic_is_local(info.topic)));
        if (w == nullptr) throw std::runtime_error("cannot create a writer for " + info.topic);
        writers.push_back(w);
        detail::WriteTap* tap = nullptr;
        if (trace) {
          taps.push_back(std::make_unique<TraceTap>(trace.get(), info.topic, ts.type));
          tap = taps.back().get();
        }
        out->bind(std::make_unique<detail::DdsWriterBackend>(w, &ts.written, tap));
        if (!topic_is_local(info.topic)) add_remote_written(info.topic, &ts.written);
        const auto& ti = topic_infos.at(info.topic);
        expects.push_back({slot.name + "." + info.name, info.topic, true, w, nullptr,
                           std::max<int>(static_cast<int>(ti.readers.size()), info.require_peer)});
      }
      for (auto& in : slot.inputs) {
        const auto& info = in->info();
        if (info.topic.empty()) continue;
        TopicState& ts = topic_state(info.topic, info.type_name);
        const std::int32_t depth = info.policy == InputPolicy::kQueue
                                       ? static_cast<std::int32_t>(std::max<std::size_t>(info.depth, 64))
                                       : 64;
        dds::DataReader* r =
            subscriber->create_datareader(ts.topic, reader_qos(depth, !topic_is_local(info.topic)));
        if (r == nullptr) throw std::runtime_error("cannot create a reader for " + info.topic);
        readers.push_back(r);
        in->bind(std::make_unique<detail::DdsReaderBackend>(r));
        const auto& ti = topic_infos.at(info.topic);
        const int writers_expected =
            info.topic == kHealthTopic ? process_count() : static_cast<int>(ti.writers.size());
        expects.push_back({slot.name + "." + info.name, info.topic, false, nullptr, r,
                           std::max<int>(writers_expected, info.require_peer)});
        delivery.emplace_back(in.get(), &ts);
        if (topic_is_local(info.topic)) local_delivery.emplace_back(in.get(), &ts);
      }
    }
    // Health: one framework-owned writer per process.
    {
      TopicState& ts = topic_state(kHealthTopic, TypeSupport<msg::Health>::kName);
      // Health is for monitors in other processes (ocp topics, a ground station): reliable.
      dds::DataWriter* w = publisher->create_datawriter(ts.topic, writer_qos(64, true));
      if (w == nullptr) throw std::runtime_error("cannot create the health writer");
      writers.push_back(w);
      detail::PortInfo hi{"health", TypeSupport<msg::Health>::kName, false, false,
                          InputPolicy::kLatest, 0.0, 0, "framework health", kHealthTopic};
      health_port = std::make_unique<detail::OutputPort<msg::Health>>(
          hi, &health_clock, detail::fnv1a32(opts.process + "/health"));
      // Health is not traced: its execution times differ from run to run by design.
      health_port->bind(std::make_unique<detail::DdsWriterBackend>(w, &ts.written, nullptr));
      add_remote_written(kHealthTopic, &ts.written);
    }
    if (opts.distributed) {
      TopicState& tt = topic_state(kTickTopic, TypeSupport<msg::ClockTick>::kName);
      // Clock topics are best effort: a reliable reader costs ~15 us per sample here (Fast DDS
      // 2.9), twice per tick. The protocol repairs a loss itself: the master re-sends a tick
      // that is not acknowledged within 20 ms, and a container acknowledges a tick again when it
      // receives it again.
      tick_reader = subscriber->create_datareader(tt.topic, reader_qos(64, false));
      TopicState& at = topic_state(kAckTopic, TypeSupport<msg::ClockAck>::kName);
      ack_writer = publisher->create_datawriter(at.topic, writer_qos(64, false));
      if (tick_reader == nullptr || ack_writer == nullptr)
        throw std::runtime_error("cannot create the clock reader or writer");
      readers.push_back(tick_reader);
      writers.push_back(ack_writer);
      expects.push_back({"clock", kTickTopic, false, nullptr, tick_reader, 1});
      expects.push_back({"clock", kAckTopic, true, ack_writer, nullptr, 1});
      reader_waitset = std::make_unique<dds::WaitSet>();
      for (dds::DataReader* r : readers) {
        r->get_statuscondition().set_enabled_statuses(dds::StatusMask::data_available());
        reader_waitset->attach_condition(r->get_statuscondition());
      }
      detail::PortInfo ai{"ack", TypeSupport<msg::ClockAck>::kName, false, false,
                          InputPolicy::kLatest, 0.0, 0, "tick acknowledgements", kAckTopic};
      ack_port = std::make_unique<detail::OutputPort<msg::ClockAck>>(
          ai, &clock_port_clock, detail::fnv1a32(opts.process + "/ack"));
      ack_port->bind(std::make_unique<detail::DdsWriterBackend>(ack_writer, &ack_written, nullptr));
    }
    wait_matched();
  }

  void add_remote_written(const std::string& topic, const std::atomic<std::uint64_t>* written) {
    const std::uint32_t id = detail::fnv1a32(topic);
    for (const auto& r : remote_written)
      if (r.id == id) return;  // several writers of one topic share its count
    remote_written.push_back({id, written});
  }

  int process_count() const {
    return opts.distributed ? std::max<int>(1, static_cast<int>(assembly.config().processes.size())) : 1;
  }

  void wait_matched() {
    const auto deadline = Clock::now() + std::chrono::duration<double>(opts.match_timeout_s);
    while (true) {
      std::vector<std::string> missing;
      for (const Expect& e : expects) {
        int have = 0;
        if (e.is_writer) {
          dds::PublicationMatchedStatus s;
          e.w->get_publication_matched_status(s);
          have = s.current_count;
        } else {
          dds::SubscriptionMatchedStatus s;
          e.r->get_subscription_matched_status(s);
          have = s.current_count;
        }
        if (have < e.peers)
          missing.push_back(e.who + " on " + e.topic + " (" + std::to_string(have) + " of " +
                            std::to_string(e.peers) + (e.is_writer ? " readers" : " writers") +
                            ")");
      }
      if (missing.empty()) return;
      if (Clock::now() > deadline) {
        char secs[32];
        std::snprintf(secs, sizeof secs, "%g", opts.match_timeout_s);
        std::string msg = std::string("ports not matched after ") + secs + " s in process " +
                          opts.process + ":";
        for (const auto& m : missing) msg += "\n  " + m;
        throw std::runtime_error(msg);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }

  /// The end of a tick: every sample written during it is in its readers' buffers.
  void deliver(std::uint64_t tick) {
    const auto deadline = Clock::now() + std::chrono::duration<double>(opts.delivery_timeout_s);
    auto& readers_to_check = opts.distributed ? local_delivery : delivery;
    for (int spin = 0;; ++spin) {
      bool all = true;
      for (auto& [port, ts] : readers_to_check) {
        port->drain();
        if (port->received() < ts->written) all = false;
      }
      if (all) return;
      if (Clock::now() > deadline) {
        std::string msg = "tick " + std::to_string(tick) + ": samples not delivered within " +
                          std::to_string(opts.delivery_timeout_s) + " s:";
        for (auto& [port, ts] : delivery)
          if (port->received() < ts->written)
            msg += "\n  " + port->info().name + " on " + port->info().topic + ": " +
                   std::to_string(port->received()) + " of " + std::to_string(ts->written);
        throw std::runtime_error(msg);
      }
      if (spin > 64) std::this_thread::sleep_for(std::chrono::microseconds(20));
      else std::this_thread::yield();
    }
  }

  void publish_health(TimeNs now) {
    health_clock.now_ns = now;
    for (auto& inst : assembly.instances()) {
      const auto& slot = *inst.slot;
      msg::Health h;
      h.component_name(slot.name);
      h.process_name(opts.process);
      h.status(slot.failed ? msg::kHealthFailed : (slot.degraded ? msg::kHealthDegraded : msg::kHealthOk));
      for (const auto& t : slot.tasks) {
        if (h.tasks().size() >= 16) break;
        msg::TaskHealth th;
        th.name(t->name);
        th.rate_hz(t->rate_hz);
        th.measured_rate_hz(t->stats.measured_rate_hz());
        th.jitter_p99_ns(t->stats.jitter_percentile(0.99));
        th.jitter_max_ns(t->stats.jitter_max_ns);
        th.count(t->stats.count);
        th.exec_p50_ns(t->stats.percentile(0.5));
        th.exec_p99_ns(t->stats.percentile(0.99));
        th.exec_max_ns(t->stats.exec_max_ns);
        th.overruns(t->stats.overruns);
        th.stale_inputs(t->stats.stale_inputs);
        h.tasks().push_back(th);
      }
      for (const auto& [name, value] : slot.counters) {
        if (h.counter_names().size() >= 16) break;
        h.counter_names().push_back(name);
        h.counter_values().push_back(value);
      }
      h.message(slot.anomaly.substr(0, 160));
      health_port->publish(h);
    }
  }

  void start_components() {
    for (auto& inst : assembly.instances()) {
      inst.slot->request_stop = [this](const std::string& why) {
        if (stop_request.empty()) stop_request = why;
      };
      try {
        inst.component->start();
      } catch (const std::exception& e) {
        inst.slot->failed = true;
        inst.slot->anomaly = std::string("start() threw: ") + e.what();
        inst.slot->logger->error("{}", inst.slot->anomaly);
      }
    }
  }

  /// Runs every task due at tick k, then health when due. Returns the number of tasks run.
  std::uint32_t run_tick(std::uint64_t k, TimeNs t, std::uint64_t health_div) {
    std::uint32_t ran = 0;
    for (auto& inst : assembly.instances()) ran += detail::run_due_tasks(*inst.slot, k, t);
    if (k % health_div == 0) publish_health(t);
    return ran;
  }

  /// Before tick k: every reader here holds every sample written on its topic up to tick k-1,
  /// wherever the writer runs (the tick message carries the totals).
  void wait_for_previous_tick(const msg::ClockTick& tick) {
    std::map<std::uint32_t, std::uint64_t> total;
    for (const auto& c : tick.written()) total[c.topic_id()] = c.count();
    const auto deadline = Clock::now() + std::chrono::duration<double>(opts.delivery_timeout_s);
    while (true) {
      bool all = true;
      for (auto& [port, ts] : delivery) {
        auto it = total.find(detail::fnv1a32(port->info().topic));
        const std::uint64_t expected = it != total.end() ? it->second : ts->written.load();
        // Only where something is missing, and only as many as are missing: no probing call.
        if (port->received() < expected) port->drain_up_to(expected - port->received());
        if (port->received() < expected) all = false;
      }
      if (all) return;
      if (Clock::now() > deadline) {
        std::string msg = "tick " + std::to_string(tick.tick()) +
                          ": the samples of the previous tick did not all arrive within " +
                          std::to_string(opts.delivery_timeout_s) + " s:";
        for (const auto& [port, ts] : delivery)
          msg += "\n  " + port->info().name + " on " + port->info().topic + ": received " +
                 std::to_string(port->received());
        throw std::runtime_error(msg);
      }
      dds::ConditionSeq active;
      reader_waitset->wait(active, eprosima::fastrtps::Duration_t(0, 1'000'000));
    }
  }

  std::uint64_t health_divisor() const {
    const auto& cfg = assembly.config();
    return std::max<std::uint64_t>(
        1, static_cast<std::uint64_t>(std::llround(cfg.clock.tick_hz / cfg.health_rate_hz)));
  }

  RunSummary run_lockstep() {
    RunSummary sum;
    const auto& cfg = assembly.config();
    const auto period = static_cast<TimeNs>(assembly.tick_period_ns());
    const double stop_s = opts.stop_after_s > 0 ? opts.stop_after_s : cfg.stop.after_s;
    const std::uint64_t last_tick =
        stop_s > 0 ? static_cast<std::uint64_t>(std::ceil(stop_s * cfg.clock.tick_hz - 1e-9))
                   : UINT64_MAX;
    const std::uint64_t health_div = health_divisor();
    start_components();

    const auto wall0 = Clock::now();
    auto next_progress = wall0;
    std::uint64_t k = 0;
    for (; k < last_tick; ++k) {
      const TimeNs t = static_cast<TimeNs>(k) * period;
      if (cfg.clock.speed > 0) {
        std::this_thread::sleep_until(
            wall0 + std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(t) / cfg.clock.speed)));
      }
      run_tick(k, t, health_div);
      deliver(k);
      if (opts.progress && (k & 255) == 0 && Clock::now() >= next_progress) {
        opts.progress(k, t);
        next_progress = Clock::now() + std::chrono::milliseconds(200);
      }
      if (!stop_request.empty()) {
        sum.stop_reason = "stop requested by " + stop_request;
        ++k;
        break;
      }
      if (opts.interrupted && opts.interrupted->load()) {
        sum.stop_reason = "interrupted";
        ++k;
        break;
      }
    }
    if (sum.stop_reason.empty()) sum.stop_reason = "stop.after_s reached";
    finish(sum, k, period, wall0);
    return sum;
  }

  void send_ack(std::uint64_t tick, std::uint32_t ran) {
    msg::ClockAck a;
    a.tick(tick);
    a.process_id(detail::fnv1a32(opts.process));
    a.tasks_run(ran);
    a.stop_requested(!stop_request.empty());
    bool failed = false;
    for (const auto& inst : assembly.instances()) failed = failed || inst.slot->failed;
    a.failed(failed);
    for (const auto& r : remote_written) {
      msg::TopicCount c;
      c.topic_id(r.id);
      c.count(r.written->load());
      a.written().push_back(c);
    }
    ack_port->publish(a);
  }

  RunSummary run_follower() {
    RunSummary sum;
    const auto period = static_cast<TimeNs>(assembly.tick_period_ns());
    const std::uint64_t health_div = health_divisor();
    start_components();
    // "Ready" goes out again every 50 ms until the first tick arrives: a sample written before
    // the master's reader has matched this writer (from the reader's side) is never delivered
    // to it (a volatile reader starts at the writer's first heartbeat), and this process cannot
    // see the reader's side of the match.
    send_ack(msg::kTickReady, 0);
    auto last_ready = Clock::now();
    bool ticking = false;

    dds::WaitSet waitset;
    waitset.attach_condition(tick_reader->get_statuscondition());
    tick_reader->get_statuscondition().set_enabled_statuses(dds::StatusMask::data_available());
    const auto wall0 = Clock::now();
    std::uint64_t ticks = 0;
    auto last_tick_wall = Clock::now();
    std::uint32_t last_ran = 0;
    while (true) {
      msg::ClockTick tick;
      dds::SampleInfo info;
      if (tick_reader->take_next_sample(&tick, &info) != ReturnCode_t::RETCODE_OK) {
        if (!ticking && Clock::now() - last_ready > std::chrono::milliseconds(50)) {
          send_ack(msg::kTickReady, 0);
          last_ready = Clock::now();
        }
        if (opts.interrupted && opts.interrupted->load()) {
          sum.stop_reason = "interrupted";
          break;
        }
        if (Clock::now() - last_tick_wall > std::chrono::duration<double>(opts.tick_timeout_s))
          throw std::runtime_error("no tick from the clock master for " +
                                   std::to_string(opts.tick_timeout_s) + " s");
        dds::ConditionSeq active;
        waitset.wait(active, eprosima::fastrtps::Duration_t(0, ticking ? 50'000'000 : 10'000'000));
        continue;
      }
      if (!info.valid_data) continue;
      ticking = true;
      last_tick_wall = Clock::now();
      if (tick.stop()) {
        sum.stop_reason = "the master ended the run";
        break;
      }
      if (assembly.config().clock.mode == ClockConfig::Mode::kRealtime) {
        // Real time across processes: the master's first tick names the shared epoch; the
        // next one it sends ends the run.
        const TimeNs reached = run_realtime_from(tick.time_ns(), [&](TimeNs) {
          msg::ClockTick t2;
          dds::SampleInfo i2;
          while (tick_reader->take_next_sample(&t2, &i2) == ReturnCode_t::RETCODE_OK) {
            if (i2.valid_data && t2.stop()) {
              sum.stop_reason = "the master ended the run";
              return true;
            }
          }
          if (opts.interrupted && opts.interrupted->load()) {
            sum.stop_reason = "interrupted";
            return true;
          }
          return false;
        }, sum);
        ticks = static_cast<std::uint64_t>(reached / period);
        break;
      }
      const std::uint64_t k = tick.tick();
      if (k < ticks) {
        // A tick already run: the master did not get its acknowledgement; send it again (the
        // counts are unchanged, nothing ran since).
        if (k + 1 == ticks) send_ack(k, last_ran);
        continue;
      }
      const TimeNs t = static_cast<TimeNs>(k) * period;
      OCP_DEMAND(tick.time_ns() == t, "master and container disagree on the tick period");
      OCP_DEMAND(k == ticks, "the master skipped a tick");
      wait_for_previous_tick(tick);  // every sample of tick k-1, from every process, is here
      clock_port_clock.now_ns = t;
      const std::uint32_t ran = run_tick(k, t, health_div);
      deliver(k);                 // local writers to local readers
      send_ack(k, ran);
      last_ran = ran;
      ticks = k + 1;
    }
    finish(sum, ticks, period, wall0);
    return sum;
  }

  // ------------------------------------------------------------------------------------------
  // Real time: one thread per rate group with absolute-time periodic wake-ups, one thread for
  // message-triggered tasks, one for health. A component's tasks never run concurrently (one
  // mutex per component), so components need no locking of their own.

  /// Absolute-time sleep until `release` (CLOCK_MONOTONIC), in steps of at most 50 ms so a stop
  /// is seen promptly whatever the period. False if stopped first.
  static bool sleep_until(TimeNs release, const std::atomic<bool>& stop) {
    while (!stop.load()) {
      const TimeNs now = monotonic_ns();
      if (now >= release) return true;
      const TimeNs until = std::min<TimeNs>(release, now + 50'000'000);
      timespec ts{static_cast<time_t>(until / kNsPerS), static_cast<long>(until % kNsPerS)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      if (until == release && monotonic_ns() >= release) return !stop.load();
    }
    return false;
  }

  static TimeNs monotonic_ns() {
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<TimeNs>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
  }

  /// Runs until `should_stop` says so. `epoch_ns` (CLOCK_MONOTONIC) is logical time 0; all
  /// processes of a run share it. Returns the logical time reached.
  TimeNs run_realtime_from(TimeNs epoch_ns, const std::function<bool(TimeNs)>& should_stop,
                           RunSummary& sum) {
    const auto& cfg = assembly.config();
    const double speed = cfg.clock.speed > 0 ? cfg.clock.speed : 1.0;
    auto wall_of = [&](TimeNs logical) {
      return epoch_ns + static_cast<TimeNs>(static_cast<double>(logical) / speed);
    };
    auto logical_now = [&] {
      return static_cast<TimeNs>(static_cast<double>(monotonic_ns() - epoch_ns) * speed);
    };
    std::vector<std::unique_ptr<std::mutex>> locks;
    for (std::size_t i = 0; i < assembly.instances().size(); ++i)
      locks.push_back(std::make_unique<std::mutex>());

    // Rate groups, fastest first (rate-monotonic priorities).
    std::map<std::uint64_t, std::vector<std::pair<std::size_t, detail::TaskDecl*>>> groups;
    std::vector<std::pair<std::size_t, detail::TaskDecl*>> message_tasks;
    for (std::size_t i = 0; i < assembly.instances().size(); ++i) {
      for (auto& t : assembly.instances()[i].slot->tasks) {
        if (t->kind == detail::TaskKind::kPeriodic) groups[t->divisor].emplace_back(i, t.get());
        else message_tasks.emplace_back(i, t.get());
      }
    }
    std::atomic<bool> stop{false};
    std::atomic<int> fifo_ok{0};
    std::atomic<int> fifo_failed{0};
    std::string fifo_error;
    std::mutex fifo_error_lock;

    // `t` is the release's logical time (what outputs are stamped with); the measured rate uses
    // the time the task really started.
    auto run_task = [&](std::size_t i, detail::TaskDecl& task, TimeNs t, TimeNs late) {
      std::lock_guard<std::mutex> lock(*locks[i]);
      auto& slot = *assembly.instances()[i].slot;
      if (slot.failed) return;
      slot.clock.now_ns = t;
      for (auto& in : slot.inputs) in->drain();
      if (slot.poll_control) slot.poll_control();
      if (slot.paused) {
        if (task.kind == detail::TaskKind::kMessage) task.trigger->mark_seen();
        return;
      }
      if (task.kind == detail::TaskKind::kMessage && task.trigger->unseen() == 0) return;
      slot.clock.current_task = &task.stats;
      const auto t0 = Clock::now();
      try {
        task.fn(Tick{static_cast<std::uint64_t>(task.period_ns > 0 ? t / task.period_ns : 0), t,
                     task.period_ns});
      } catch (const std::exception& e) {
        slot.failed = true;
        slot.anomaly = "task " + task.name + " threw at t=" + std::to_string(to_seconds(t)) +
                       " s: " + e.what();
        slot.logger->error("{}", slot.anomaly);
      }
      const TimeNs exec =
          std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
      task.stats.record(exec, static_cast<TimeNs>(static_cast<double>(task.period_ns) / speed));
      if (task.kind == detail::TaskKind::kPeriodic) task.stats.record_jitter(late);
      task.stats.mark_run(static_cast<TimeNs>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                  t0.time_since_epoch()).count()));
      slot.clock.current_task = nullptr;
      if (task.kind == detail::TaskKind::kMessage) task.trigger->mark_seen();
    };

    std::vector<std::thread> threads;
    int priority = 10 + static_cast<int>(groups.size());
    for (auto& [divisor, tasks] : groups) {
      const TimeNs period = static_cast<TimeNs>(divisor * assembly.tick_period_ns());
      const int prio = priority--;
      threads.emplace_back([&, period, prio, tasks = tasks] {
        sched_param sp{};
        sp.sched_priority = prio;
        if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0) {
          ++fifo_ok;
        } else {
          ++fifo_failed;
          std::lock_guard<std::mutex> l(fifo_error_lock);
          fifo_error = std::strerror(errno == 0 ? EPERM : errno);
        }
        for (std::int64_t n = 0; !stop.load(); ++n) {
          const TimeNs t = n * period;
          const TimeNs release = wall_of(t);
          if (!sleep_until(release, stop)) break;
          const TimeNs late = monotonic_ns() - release;
          for (auto& [i, task] : tasks) run_task(i, *task, t, late);
          // Releases missed while this one ran are skipped (counted), not bunched.
          const TimeNs next = (n + 1) * period;
          const TimeNs now = logical_now();
          if (now > next) {
            const std::int64_t skip = (now - next) / period + 1;
            for (auto& [i, task] : tasks) task->stats.overruns += static_cast<std::uint64_t>(skip);
            n += skip;
          }
        }
      });
    }
    if (!message_tasks.empty()) {
      threads.emplace_back([&] {
        dds::WaitSet ws;
        for (dds::DataReader* r : readers) {
          if (r == tick_reader) continue;
          r->get_statuscondition().set_enabled_statuses(dds::StatusMask::data_available());
          ws.attach_condition(r->get_statuscondition());
        }
        while (!stop.load()) {
          dds::ConditionSeq active;
          ws.wait(active, eprosima::fastrtps::Duration_t(0, 20'000'000));
          const TimeNs now = logical_now();
          for (auto& [i, task] : message_tasks) run_task(i, *task, now, 0);
        }
      });
    }
    threads.emplace_back([&] {
      const TimeNs hp = static_cast<TimeNs>(1e9 / cfg.health_rate_hz);
      for (std::int64_t n = 0; !stop.load(); ++n) {
        const TimeNs release = wall_of(n * hp);
        if (!sleep_until(release, stop)) break;
        std::vector<std::unique_lock<std::mutex>> held;
        for (auto& l : locks) held.emplace_back(*l);
        publish_health(logical_now());
      }
    });

    // Say how the rate groups run, once they tried.
    while (fifo_ok + fifo_failed < static_cast<int>(groups.size()))
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    {
      std::string rates;
      for (const auto& [divisor, tasks] : groups) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%s%g Hz", rates.empty() ? "" : ", ",
                      assembly.config().clock.tick_hz / static_cast<double>(divisor));
        rates += buf;
      }
      if (fifo_failed == 0) {
        std::fprintf(stderr, "%s: real time: %zu rate groups (%s) on SCHED_FIFO, rate-monotonic priorities\n",
                     opts.process.c_str(), groups.size(), rates.c_str());
      } else {
        std::fprintf(stderr, "%s: real time: %zu rate groups (%s) on plain threads (SCHED_FIFO: %s)\n",
                     opts.process.c_str(), groups.size(), rates.c_str(), fifo_error.c_str());
      }
    }
    TimeNs reached = 0;
    while (true) {
      reached = logical_now();
      if (should_stop(reached)) break;
      if (!stop_request.empty()) {
        sum.stop_reason = "stop requested by " + stop_request;
        break;
      }
      if (opts.progress) opts.progress(0, reached);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    stop = true;
    for (auto& t : threads) t.join();
    return reached;
  }

  RunSummary run_realtime() {
    RunSummary sum;
    const auto& cfg = assembly.config();
    const double stop_s = opts.stop_after_s > 0 ? opts.stop_after_s : cfg.stop.after_s;
    start_components();
    const TimeNs epoch = monotonic_ns() + 20'000'000;
    const auto wall0 = Clock::now() + std::chrono::milliseconds(20);
    const TimeNs reached = run_realtime_from(epoch, [&](TimeNs now) {
      if (opts.interrupted && opts.interrupted->load()) {
        sum.stop_reason = "interrupted";
        return true;
      }
      if (stop_s > 0 && now >= static_cast<TimeNs>(stop_s * 1e9)) {
        sum.stop_reason = "stop.after_s reached";
        return true;
      }
      return false;
    }, sum);
    finish(sum, static_cast<std::uint64_t>(reached / static_cast<TimeNs>(assembly.tick_period_ns())),
           static_cast<TimeNs>(assembly.tick_period_ns()), wall0);
    return sum;
  }

  void finish(RunSummary& sum, std::uint64_t k, TimeNs period, Clock::time_point wall0) {
    sum.ticks = k;
    sum.logical_ns = static_cast<TimeNs>(k) * period;
    sum.wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
    for (auto& inst : assembly.instances()) {
      try {
        inst.component->stop();
      } catch (const std::exception& e) {
        inst.slot->logger->error("stop() threw: {}", e.what());
      }
      const auto& slot = *inst.slot;
      if (slot.failed) {
        sum.failed = true;
        sum.warnings.push_back(slot.name + ": FAILED: " + slot.anomaly);
      } else if (slot.degraded) {
        sum.warnings.push_back(slot.name + ": degraded: " + slot.anomaly);
      }
      for (const auto& task : slot.tasks) {
        if (task->stats.stale_inputs > 0)
          sum.warnings.push_back(slot.name + "." + task->name + ": " +
                                 std::to_string(task->stats.stale_inputs) + " stale inputs");
        if (task->kind == detail::TaskKind::kPeriodic && task->stats.count == 0)
          sum.warnings.push_back(slot.name + "." + task->name + ": never ran");
      }
      for (const auto& in : slot.inputs)
        if (in->dropped() > 0)
          sum.warnings.push_back(slot.name + "." + in->info().name + ": " +
                                 std::to_string(in->dropped()) + " samples dropped (queue full)");
    }
  }


  std::vector<TaskReport> task_reports() const {
    std::vector<TaskReport> out;
    for (const auto& inst : assembly.instances()) {
      for (const auto& t : inst.slot->tasks) {
        TaskReport r;
        r.component = inst.slot->name;
        r.task = t->name;
        r.rate_hz = t->kind == detail::TaskKind::kPeriodic ? t->rate_hz : 0.0;
        r.count = t->stats.count;
        r.measured_rate_hz = t->stats.measured_rate_hz();
        r.exec_p50_ns = t->stats.percentile(0.5);
        r.exec_p99_ns = t->stats.percentile(0.99);
        r.exec_max_ns = t->stats.exec_max_ns;
        r.jitter_p50_ns = t->stats.jitter_percentile(0.5);
        r.jitter_p99_ns = t->stats.jitter_percentile(0.99);
        r.jitter_max_ns = t->stats.jitter_max_ns;
        r.overruns = t->stats.overruns;
        r.stale_inputs = t->stats.stale_inputs;
        out.push_back(r);
      }
    }
    return out;
  }

  std::string health_table() const {
    std::string s;
    char line[256];
    std::snprintf(line, sizeof line, "  %-28s %8s %9s %10s %10s %10s %10s %8s %6s\n", "task", "rate",
                  "count", "p50", "p99", "max", "jitter99", "overrun", "stale");
    s += line;
    for (const auto& inst : assembly.instances()) {
      for (const auto& t : inst.slot->tasks) {
        const std::string rate = t->kind == detail::TaskKind::kPeriodic
                                     ? (std::to_string(static_cast<int>(std::lround(t->rate_hz))) + " Hz")
                                     : "on msg";
        std::snprintf(line, sizeof line, "  %-28s %8s %9" PRIu64 " %10s %10s %10s %10s %8" PRIu64 " %6" PRIu64 "\n",
                      (inst.slot->name + "." + t->name).c_str(), rate.c_str(), t->stats.count,
                      ns_text(t->stats.percentile(0.5)).c_str(),
                      ns_text(t->stats.percentile(0.99)).c_str(),
                      ns_text(t->stats.exec_max_ns).c_str(),
                      t->stats.jitter_count ? ns_text(t->stats.jitter_percentile(0.99)).c_str() : "-",
                      t->stats.overruns, t->stats.stale_inputs);
        s += line;
      }
      if (!inst.slot->counters.empty()) {
        std::string c = "  " + inst.slot->name + " counters:";
        for (const auto& [name, value] : inst.slot->counters) c += " " + name + "=" + std::to_string(value);
        s += c + "\n";
      }
    }
    return s;
  }

  std::map<std::string, std::map<std::string, std::int64_t>> counters() const {
    std::map<std::string, std::map<std::string, std::int64_t>> out;
    for (const auto& inst : assembly.instances()) out[inst.slot->name] = inst.slot->counters;
    return out;
  }
};

Container::Container(Assembly& assembly, RunOptions options)
    : impl_(std::make_unique<Impl>(assembly, std::move(options))) {}
Container::~Container() = default;
void Container::connect() { impl_->connect(); }
RunSummary Container::run_lockstep() { return impl_->run_lockstep(); }
RunSummary Container::run_follower() { return impl_->run_follower(); }
RunSummary Container::run_realtime() { return impl_->run_realtime(); }
std::string Container::health_table() const { return impl_->health_table(); }
std::map<std::string, std::map<std::string, std::int64_t>> Container::counters() const {
  return impl_->counters();
}
std::vector<TaskReport> Container::task_reports() const { return impl_->task_reports(); }

}  // namespace ocp
