#include <ocp/introspect.hpp>

#include <ocp/dds.hpp>
#include <ocp/security.hpp>
#include <ocp/idl_cdr.hpp>
#include <ocp/mcap.hpp>
#include <ocp/serialized_port.hpp>
#include <ocp/type_registry.hpp>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <fnmatch.h>

#include <chrono>
#include <cinttypes>
#include <algorithm>
#include <cstdio>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <thread>

namespace ocp {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using Clock = std::chrono::steady_clock;

namespace {

std::string prefix_key(const rtps::GuidPrefix_t& p) {
  std::string s;
  char b[4];
  for (auto c : p.value) {
    std::snprintf(b, sizeof b, "%02x", c);
    s += b;
  }
  return s;
}

/// Collects what discovery reports: participants by name, endpoints by topic.
class Discovery final : public dds::DomainParticipantListener {
 public:
  struct TopicSeen {
    std::string type;
    std::multiset<std::string> writers;  // participant prefixes
    std::multiset<std::string> readers;
  };

  void on_participant_discovery(dds::DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> l(m_);
    names_[prefix_key(info.info.m_guid.guidPrefix)] = info.info.m_participantName.to_string();
  }
  void on_publisher_discovery(dds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    std::lock_guard<std::mutex> l(m_);
    auto& t = topics_[info.info.topicName().to_string()];
    t.type = info.info.typeName().to_string();
    t.writers.insert(prefix_key(info.info.guid().guidPrefix));
  }
  void on_subscriber_discovery(dds::DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) override {
    if (info.status != rtps::ReaderDiscoveryInfo::DISCOVERED_READER) return;
    std::lock_guard<std::mutex> l(m_);
    auto& t = topics_[info.info.topicName().to_string()];
    t.type = info.info.typeName().to_string();
    t.readers.insert(prefix_key(info.info.guid().guidPrefix));
  }

  std::map<std::string, TopicSeen> topics() {
    std::lock_guard<std::mutex> l(m_);
    return topics_;
  }
  std::string name_of(const std::string& prefix) {
    std::lock_guard<std::mutex> l(m_);
    auto it = names_.find(prefix);
    return it == names_.end() ? prefix.substr(0, 8) : it->second;
  }

 private:
  std::mutex m_;
  std::map<std::string, std::string> names_;
  std::map<std::string, TopicSeen> topics_;
};

struct Session {
  Discovery listener;
  dds::DomainParticipant* participant = nullptr;
  dds::Subscriber* subscriber = nullptr;

  Session(int domain, const std::string& security_dir) {
    DdsOptions o;
    if (!security_dir.empty()) apply_observer_security(security_dir, o);
    o.participant_name = "ocp-introspect";
    // An id of its own: two participants on one id share its shared-memory discovery port,
    // and attaching a tool must never disturb a run. Fast DDS's automatic choice collided with
    // the ids the launcher assigns (0..N, from the bottom); 16..31 is above them and still in
    // the range every participant probes (DdsOptions::max_participants).
    std::random_device rd;
    o.participant_id = 16 + static_cast<std::int32_t>(rd() % 16);
    participant = dds::DomainParticipantFactory::get_instance()->create_participant(
        domain, participant_qos(o), &listener, dds::StatusMask::none());
    if (participant == nullptr) throw std::runtime_error("cannot create a participant");
    dds::SubscriberQos sq = dds::SUBSCRIBER_QOS_DEFAULT;
    sq.partition().push_back("*");  // every run's partition
    subscriber = participant->create_subscriber(sq);
  }
  ~Session() {
    participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }

  dds::DataReader* reader(const std::string& topic, const std::string& type_name) {
    const TypeInfo* ti = TypeRegistry::instance().find(type_name);
    if (ti == nullptr) return nullptr;
    if (participant->find_type(type_name).empty()) {
      dds::TypeSupport ts(ti->make_type_support());
      ts.register_type(participant, type_name);
    }
    dds::Topic* t = participant->create_topic(topic, type_name, dds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) return nullptr;
    // Best effort: matches writers of either kind (topics inside one process are best effort),
    // and a monitor must not slow a run down with acknowledgements.
    return subscriber->create_datareader(t, reader_qos(256, false));
  }
};

std::string process_list(Discovery& d, const std::multiset<std::string>& prefixes) {
  std::map<std::string, int> n;
  for (const auto& p : prefixes) n[d.name_of(p)]++;
  std::string s;
  for (const auto& [name, k] : n) s += (s.empty() ? "" : ", ") + name + (k > 1 ? " x" + std::to_string(k) : "");
  return s.empty() ? "-" : s;
}

}  // namespace

int print_topics(int domain, double discover_s, double sample_s, const std::string& security_dir) {
  Session s(domain, security_dir);
  // Listen for discover_s, and on (up to three times as long) until something shows up.
  std::this_thread::sleep_for(std::chrono::duration<double>(discover_s));
  for (int i = 0; i < 200 && s.listener.topics().empty(); ++i)
    std::this_thread::sleep_for(std::chrono::duration<double>(discover_s / 100));
  const auto topics = s.listener.topics();
  if (topics.empty()) {
    std::fprintf(stderr, "ocp topics: nothing found on domain %d within %g s\n", domain, discover_s);
    return 1;
  }
  // Measure rates: one reader per topic of a known type, counting for sample_s.
  std::map<std::string, dds::DataReader*> readers;
  for (const auto& [name, t] : topics)
    if (!t.writers.empty())
      if (auto* r = s.reader(name, t.type)) readers[name] = r;
  std::map<std::string, std::uint64_t> counts;
  const auto end = Clock::now() + std::chrono::duration<double>(sample_s);
  std::map<std::string, void*> buffers;
  for (auto& [name, r] : readers) buffers[name] = r->type()->createData();
  while (Clock::now() < end) {
    for (auto& [name, r] : readers) {
      dds::SampleInfo info;
      while (r->take_next_sample(buffers[name], &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data) ++counts[name];
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  for (auto& [name, r] : readers) r->type()->deleteData(buffers[name]);
  std::printf("%-28s %-24s %9s  %-30s %s\n", "topic", "type", "rate", "writers", "readers");
  for (const auto& [name, t] : topics) {
    char rate[32] = "-";
    if (readers.count(name)) std::snprintf(rate, sizeof rate, "%.1f Hz", static_cast<double>(counts[name]) / sample_s);
    std::printf("%-28s %-24s %9s  %-30s %s\n", name.c_str(), t.type.c_str(), rate,
                process_list(s.listener, t.writers).c_str(),
                process_list(s.listener, t.readers).c_str());
  }
  return 0;
}

int echo_topic(int domain, const std::string& topic, int count, double timeout_s,
               const std::atomic<bool>* interrupted, const std::string& security_dir) {
  Session s(domain, security_dir);
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  std::string type;
  while (type.empty()) {
    const auto topics = s.listener.topics();
    if (auto it = topics.find(topic); it != topics.end() && !it->second.writers.empty()) type = it->second.type;
    if (!type.empty()) break;
    if (Clock::now() > deadline || (interrupted && interrupted->load())) {
      std::fprintf(stderr, "ocp echo: no writer of %s on domain %d within %g s\n", topic.c_str(), domain, timeout_s);
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const TypeInfo* ti = TypeRegistry::instance().find(type);
  if (ti == nullptr) {
    std::fprintf(stderr, "ocp echo: %s has type %s, which this program does not know\n", topic.c_str(), type.c_str());
    return 1;
  }
  const idl::Schema schema = idl::Schema::parse(ti->idl_text);
  dds::DataReader* r = s.reader(topic, type);
  if (r == nullptr) return 1;
  dds::TopicDataType* ts = r->type().get();
  void* sample = ts->createData();
  int printed = 0;
  auto last_sample = Clock::now();
  while (count == 0 || printed < count) {
    if (interrupted && interrupted->load()) break;
    dds::SampleInfo info;
    if (r->take_next_sample(sample, &info) != ReturnCode_t::RETCODE_OK) {
      // Give up once no writer is left and nothing came for the timeout.
      dds::SubscriptionMatchedStatus st;
      r->get_subscription_matched_status(st);
      if (st.current_count == 0 &&
          Clock::now() - last_sample > std::chrono::duration<double>(timeout_s)) {
        std::fprintf(stderr, "ocp echo: %s has no writer any more\n", topic.c_str());
        ts->deleteData(sample);
        return printed > 0 ? 0 : 1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    last_sample = Clock::now();
    if (!info.valid_data) continue;
    rtps::SerializedPayload_t payload(ts->getSerializedSizeProvider(sample)());
    if (!ts->serialize(sample, &payload)) continue;
    const idl::Value v = idl::decode(schema, type, payload.data, payload.length);
    std::printf("---\n%s", idl::to_yaml(v).c_str());
    std::fflush(stdout);
    ++printed;
  }
  ts->deleteData(sample);
  return 0;
}

int record_topics(int domain, const RecordOptions& opts, const std::atomic<bool>* interrupted) {
  Session s(domain, opts.security_dir);
  std::this_thread::sleep_for(std::chrono::duration<double>(opts.discover_s));
  struct Recorded {
    dds::DataReader* reader;
    dds::TopicDataType* type;
    void* sample;
    std::uint16_t channel;
  };
  std::vector<Recorded> rec;
  McapWriterOptions wo;
  wo.compression = opts.zstd ? McapCompression::kZstd : McapCompression::kNone;
  wo.profile = "ocp";
  McapWriter w(opts.path, wo);
  std::map<std::string, std::uint16_t> schemas;
  for (const auto& [topic, seen] : s.listener.topics()) {
    if (seen.writers.empty()) continue;
    const bool wanted = std::any_of(opts.topic_globs.begin(), opts.topic_globs.end(), [&](const std::string& g) {
      return fnmatch(g.c_str(), topic.c_str(), 0) == 0;
    });
    if (!wanted) continue;
    const TypeInfo* ti = TypeRegistry::instance().find(seen.type);
    if (ti == nullptr) {
      std::fprintf(stderr, "ocp record: skipping %s: type %s is not linked into this program\n", topic.c_str(), seen.type.c_str());
      continue;
    }
    dds::DataReader* r = s.reader(topic, seen.type);
    if (r == nullptr) continue;
    auto sc = schemas.find(seen.type);
    if (sc == schemas.end()) sc = schemas.emplace(seen.type, w.add_schema(seen.type, "omgidl", ti->idl_text)).first;
    dds::TopicDataType* ts = r->type().get();
    rec.push_back(Recorded{r, ts, ts->createData(), w.add_channel(topic, "cdr", sc->second, {{"ocp.type", seen.type}})});
  }
  if (rec.empty()) {
    std::fprintf(stderr, "ocp record: no topic matching the globs has a writer on domain %d\n", domain);
    w.close();
    return 1;
  }
  std::fprintf(stderr, "ocp record: recording %zu topics to %s\n", rec.size(), opts.path.c_str());
  const auto t0 = Clock::now();
  auto last = t0;
  bool any = false;
  std::uint64_t n = 0;
  for (;;) {
    if (interrupted && interrupted->load()) break;
    const auto now = Clock::now();
    if (opts.duration_s > 0 && now - t0 > std::chrono::duration<double>(opts.duration_s)) break;
    if (any && opts.idle_s > 0 && now - last > std::chrono::duration<double>(opts.idle_s)) break;
    bool got = false;
    for (Recorded& x : rec) {
      dds::SampleInfo info;
      while (x.reader->take_next_sample(x.sample, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        rtps::SerializedPayload_t payload(x.type->getSerializedSizeProvider(x.sample)());
        if (!x.type->serialize(x.sample, &payload)) continue;
        std::vector<std::uint8_t> bytes(payload.data, payload.data + payload.length);
        TimeNs stamp = 0;
        read_header(bytes, &stamp, nullptr, nullptr);
        const auto t = static_cast<std::uint64_t>(stamp < 0 ? 0 : stamp);
        w.write(x.channel, t, t, bytes.data(), bytes.size());
        ++n;
        got = true;
      }
    }
    if (got) {
      any = true;
      last = Clock::now();
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  for (Recorded& x : rec) x.type->deleteData(x.sample);
  w.close();
  std::fprintf(stderr, "ocp record: %" PRIu64 " messages to %s\n", n, opts.path.c_str());
  return 0;
}

}  // namespace ocp
