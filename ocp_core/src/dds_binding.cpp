// The container's DDS binding: one participant per process, a topic per bound name, a writer
// per output port and a reader per input port (matching checked before the run starts), the
// framework's health and clock endpoints, the end-of-tick delivery check and the trace tap.
#include "container_impl.hpp"

#include <ocp/dds.hpp>
#include <ocp/security.hpp>
#include <ocp/detail/dds_backends.hpp>
#include <ocp/type_registry.hpp>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <algorithm>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace ocp {

namespace {

constexpr const char* kHealthTopic = "/ocp/health";
constexpr const char* kTickTopic = "/ocp/clock/tick";
constexpr const char* kAckTopic = "/ocp/clock/ack";

}  // namespace

/// Every published sample as one line: topic, then the CDR bytes in hex (header included). The
/// payload is what Fast DDS puts on the wire, so two traces are equal iff the data were.
/// Each writer belongs to a lane, its component's place in the descriptor. While deferred (a
/// lockstep tick shared among threads) lines wait in their lane, one thread per lane, and are
/// written lane by lane when the tick ends, as one thread would have written them.
class Container::Impl::TraceSink {
 public:
  TraceSink(const std::string& path, std::size_t lanes)
      : f_(std::fopen(path.c_str(), "w")), pending_(lanes) {
    if (f_ == nullptr) throw std::runtime_error("cannot write the trace file " + path);
  }
  ~TraceSink() {
    if (f_) std::fclose(f_);
  }
  TraceSink(const TraceSink&) = delete;
  TraceSink& operator=(const TraceSink&) = delete;
  /// One line per sample, written whole under a lock: in real time the rate groups' threads
  /// publish concurrently, and interleaved writes would cut lines.
  void write(std::size_t lane, const std::string& topic, dds::TopicDataType* type, const void* sample) {
    eprosima::fastrtps::rtps::SerializedPayload_t payload(
        type->getSerializedSizeProvider(const_cast<void*>(sample))());
    if (!type->serialize(const_cast<void*>(sample), &payload)) return;
    static const char* hex = "0123456789abcdef";
    std::string& line = deferred_ ? pending_[lane] : line_;
    if (!deferred_) line.clear();
    line.reserve(line.size() + topic.size() + 2 + 2 * static_cast<std::size_t>(payload.length));
    line += topic;
    line += ' ';
    for (std::uint32_t i = 0; i < payload.length; ++i) {
      line += hex[payload.data[i] >> 4];
      line += hex[payload.data[i] & 15];
    }
    line += '\n';
    if (deferred_) return;
    const std::lock_guard<std::mutex> lock(mutex_);
    std::fwrite(line.data(), 1, line.size(), f_);
  }
  /// Called between ticks only (no task running). Ending a deferral writes the lanes in order.
  void defer(bool on) {
    deferred_ = on;
    if (on) return;
    for (auto& p : pending_) {
      std::fwrite(p.data(), 1, p.size(), f_);
      p.clear();
    }
  }

 private:
  FILE* f_;
  std::mutex mutex_;
  bool deferred_ = false;
  std::vector<std::string> pending_;  // per lane
  static thread_local std::string line_;
};

thread_local std::string Container::Impl::TraceSink::line_;

/// The trace tap of one writer: its lane, its topic's name and type support.
class Container::Impl::TraceTap final : public detail::WriteTap {
 public:
  TraceTap(TraceSink* sink, std::size_t lane, std::string topic, dds::TopicDataType* type)
      : sink_(sink), lane_(lane), topic_(std::move(topic)), type_(type) {}
  void on_write(const void* sample) override { sink_->write(lane_, topic_, type_, sample); }

 private:
  TraceSink* sink_;
  std::size_t lane_;
  std::string topic_;
  dds::TopicDataType* type_;
};

Container::Impl::Impl(Assembly& a, RunOptions o) : assembly(a), opts(std::move(o)) {}

Container::Impl::~Impl() {
  if (participant != nullptr) {
    participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }
}

/// True if every endpoint of the topic is one of this container's ports.
bool Container::Impl::topic_is_local(const std::string& name) const {
  if (name == kHealthTopic) return false;  // every process writes it
  const auto& ti = assembly.topics().at(name);
  std::size_t local = 0;
  for (const auto& inst : assembly.instances()) {
    for (const auto& p : inst.slot->inputs) local += p->info().topic == name;
    for (const auto& p : inst.slot->outputs) local += p->info().topic == name;
  }
  return local == ti.readers.size() + ti.writers.size();
}

Container::Impl::TopicState& Container::Impl::topic_state(const std::string& name,
                                                          const std::string& type_name) {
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

void Container::Impl::connect() {
  if (!opts.trace_path.empty())
    trace = std::make_unique<TraceSink>(opts.trace_path, assembly.instances().size());
  for (auto& inst : assembly.instances()) inst.slot->output_dir = opts.output_dir;
  create_participant();
  for (auto& inst : assembly.instances()) {
    bind_outputs(*inst.slot);
    bind_inputs(*inst.slot);
  }
  bind_health();
  if (opts.distributed) bind_clock();
  wait_matched();
}

/// The process's participant, and its publisher and subscriber in the run's partition.
void Container::Impl::create_participant() {
  const auto& cfg = assembly.config();
  DdsOptions dopts;
  dopts.participant_name = cfg.name + "/" + opts.process;
  dopts.participant_id = opts.participant_id;
  apply_dds_config(cfg.dds, dopts);
  apply_security(cfg, opts.distributed ? opts.process : kAllIdentity, dopts);
  if (dopts.security.enabled()) security_listener = std::make_unique<SecurityListener>();
  participant = dds::DomainParticipantFactory::get_instance()->create_participant(
      cfg.domain, participant_qos(dopts), security_listener.get(), dds::StatusMask::none());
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
}

/// A writer per bound output port of the slot, with its trace tap when tracing.
void Container::Impl::bind_outputs(detail::ComponentSlot& slot) {
  const auto& topic_infos = assembly.topics();
  const auto& instances = assembly.instances();
  const auto lane_of = [&](const detail::ComponentSlot& sl) {
    const auto it = std::find_if(instances.begin(), instances.end(),
                                 [&](const auto& inst) { return inst.slot.get() == &sl; });
    return static_cast<std::size_t>(it - instances.begin());
  };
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
      taps.push_back(std::make_unique<TraceTap>(trace.get(), lane_of(slot), info.topic, ts.type));
      tap = taps.back().get();
    }
    out->bind(std::make_unique<detail::DdsWriterBackend>(w, &ts.written, tap));
    if (!topic_is_local(info.topic)) add_remote_written(info.topic, &ts.written);
    const auto& ti = topic_infos.at(info.topic);
    expects.push_back({slot.name + "." + info.name, info.topic, true, w, nullptr,
                       std::max<int>(static_cast<int>(ti.readers.size()), info.require_peer)});
  }
}

/// A reader per bound input port of the slot, and its place in the delivery checks.
void Container::Impl::bind_inputs(detail::ComponentSlot& slot) {
  const auto& topic_infos = assembly.topics();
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

/// Health: one framework-owned writer per process.
void Container::Impl::bind_health() {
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

/// A multi-process run's clock: the master's ticks in, this process's acknowledgements out.
void Container::Impl::bind_clock() {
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

void Container::Impl::add_remote_written(const std::string& topic,
                                         const std::atomic<std::uint64_t>* written) {
  const std::uint32_t id = detail::fnv1a32(topic);
  for (const auto& r : remote_written)
    if (r.id == id) return;  // several writers of one topic share its count
  remote_written.push_back({id, written});
}

int Container::Impl::process_count() const {
  return opts.distributed ? std::max<int>(1, static_cast<int>(assembly.config().processes.size())) : 1;
}

void Container::Impl::wait_matched() {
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
    // SIGINT/SIGTERM while the ports match: the start ends (it waited until the match timeout).
    if (opts.interrupted != nullptr && opts.interrupted->load())
      throw std::runtime_error("interrupted while the ports matched, before the start");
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

/// A tick shared among threads holds its trace lines back, and writes them in descriptor order.
void Container::Impl::defer_trace(bool on) {
  if (trace) trace->defer(on);
}

/// The end of a tick: every sample written during it is in its readers' buffers.
void Container::Impl::deliver(std::uint64_t tick) {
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

}  // namespace ocp
