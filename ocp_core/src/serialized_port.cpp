#include <ocp/serialized_port.hpp>

#include <ocp/type_registry.hpp>

#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace ocp {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::SerializedPayload_t;

// Encapsulation: byte 1 is 1 for little-endian CDR, 0 for big-endian (byte 0 is 0 for plain CDR).
constexpr std::size_t kEncapsulation = 4;
constexpr std::size_t kHeaderEnd = kEncapsulation + 24;  // int64, uint64, uint32 (+ padding)

template <class T>
T load(const std::uint8_t* p, bool little) {
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (!little) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

bool encapsulation_ok(const std::vector<std::uint8_t>& cdr, bool* little) {
  if (cdr.size() < kEncapsulation + 20 || cdr[0] != 0 || cdr[1] > 1) return false;
  *little = cdr[1] == 1;
  return true;
}

dds::TopicDataType* make_type(const std::string& type_name) {
  const TypeInfo* ti = TypeRegistry::instance().find(type_name);
  if (ti == nullptr) throw std::invalid_argument("no registered type " + type_name);
  return ti->make_type_support();
}

}  // namespace

bool read_header(const std::vector<std::uint8_t>& cdr, TimeNs* stamp_ns, std::uint64_t* seq,
                 std::uint32_t* source_id) {
  bool little = true;
  if (!encapsulation_ok(cdr, &little)) return false;
  const std::uint8_t* p = cdr.data() + kEncapsulation;
  if (stamp_ns) *stamp_ns = load<std::int64_t>(p, little);
  if (seq) *seq = load<std::uint64_t>(p + 8, little);
  if (source_id) *source_id = load<std::uint32_t>(p + 16, little);
  return true;
}

bool write_stamp(std::vector<std::uint8_t>& cdr, TimeNs stamp_ns) {
  bool little = true;
  if (!encapsulation_ok(cdr, &little)) return false;
  std::uint8_t b[8];
  std::memcpy(b, &stamp_ns, 8);
  if (!little) std::reverse(b, b + 8);
  std::memcpy(cdr.data() + kEncapsulation, b, 8);
  return true;
}

namespace detail {

SerializedInputPort::SerializedInputPort(PortInfo info, PortClock* clock)
    : InputPortBase(std::move(info), clock), type_(make_type(info_.type_name)),
      sample_(type_->createData()) {}

SerializedInputPort::~SerializedInputPort() {
  if (type_ != nullptr) {
    type_->deleteData(sample_);
    delete type_;
  }
}

std::size_t SerializedInputPort::drain() {
  return backend_ ? drain_up_to(backend_->available()) : 0;
}

std::size_t SerializedInputPort::drain_up_to(std::size_t max) {
  if (!backend_) return 0;
  std::size_t n = 0;
  for (std::size_t waiting = max; waiting > 0; --waiting) {
    if (!backend_->take(sample_)) break;
    SerializedPayload_t payload(type_->getSerializedSizeProvider(sample_)());
    if (!type_->serialize(sample_, &payload)) {
      ++dropped_;
      continue;
    }
    Entry e;
    e.cdr.assign(payload.data, payload.data + payload.length);
    if (!read_header(e.cdr, &e.key.stamp_ns, &e.key.seq, &e.key.source_id)) {
      ++dropped_;
      continue;
    }
    if (e.key.stamp_ns > clock_->now_ns + kMaxFutureNs) {
      ++future_rejected_;
      ++n;
      continue;
    }
    auto it = buffer_.end();
    while (it != buffer_.begin() && e.key < std::prev(it)->key) --it;
    buffer_.insert(it, std::move(e));
    ++n;
  }
  received_ += n;
  while (buffer_.size() > info_.depth) {
    buffer_.pop_front();
    ++dropped_;
  }
  return n;
}

std::size_t SerializedInputPort::unseen() const {
  std::size_t n = 0;
  for (const auto& e : buffer_) {
    if (!(e.key.stamp_ns < clock_->now_ns)) break;
    if (!any_seen_ || seen_ < e.key) ++n;
  }
  return n;
}

void SerializedInputPort::mark_seen() {
  for (const auto& e : buffer_) {
    if (!(e.key.stamp_ns < clock_->now_ns)) break;
    seen_ = e.key;
    any_seen_ = true;
  }
}

bool SerializedInputPort::front_stamp(TimeNs* stamp) const {
  if (buffer_.empty() || !(buffer_.front().key.stamp_ns < clock_->now_ns)) return false;
  *stamp = buffer_.front().key.stamp_ns;
  return true;
}

bool SerializedInputPort::take_one(SerializedSample& out) {
  if (buffer_.empty() || !(buffer_.front().key.stamp_ns < clock_->now_ns)) return false;
  Entry& e = buffer_.front();
  out.topic = info_.topic;
  out.type_name = info_.type_name;
  out.stamp_ns = e.key.stamp_ns;
  out.seq = e.key.seq;
  out.source_id = e.key.source_id;
  out.cdr = std::move(e.cdr);
  buffer_.pop_front();
  return true;
}

void SerializedInputPort::take(std::vector<SerializedSample>& out) {
  SerializedSample s;
  while (take_one(s)) out.push_back(std::move(s));
}

SerializedOutputPort::SerializedOutputPort(PortInfo info, PortClock* clock, std::uint32_t source_id)
    : OutputPortBase(std::move(info), clock, source_id), type_(make_type(info_.type_name)),
      sample_(type_->createData()) {}

SerializedOutputPort::~SerializedOutputPort() {
  if (type_ != nullptr) {
    type_->deleteData(sample_);
    delete type_;
  }
}

bool SerializedOutputPort::publish(std::vector<std::uint8_t> cdr) {
  if (!write_stamp(cdr, clock_->now_ns)) {
    ++failed_;
    return false;
  }
  SerializedPayload_t payload(static_cast<std::uint32_t>(cdr.size()));
  std::memcpy(payload.data, cdr.data(), cdr.size());
  payload.length = static_cast<std::uint32_t>(cdr.size());
  if (!type_->deserialize(&payload, sample_)) {
    ++failed_;
    return false;
  }
  ++seq_;
  if (backend_ && !backend_->write(sample_)) {
    ++failed_;
    return false;
  }
  return true;
}

}  // namespace detail

std::vector<std::string> SerializedInputs::topics() const {
  std::vector<std::string> out;
  if (ports_ == nullptr) return out;
  for (const auto* p : *ports_) out.push_back(p->info().topic);
  std::sort(out.begin(), out.end());
  return out;
}

std::string SerializedInputs::type_of(const std::string& topic) const {
  if (ports_ != nullptr)
    for (const auto* p : *ports_)
      if (p->info().topic == topic) return p->info().type_name;
  return {};
}

std::vector<SerializedSample> SerializedInputs::take() {
  std::vector<SerializedSample> out;
  if (ports_ == nullptr) return out;
  // Ports are kept sorted by topic; merge them by stamp (ties: topic order, then each port's
  // own (source, seq) order), which is the same in every run.
  for (;;) {
    detail::SerializedInputPort* best = nullptr;
    TimeNs best_stamp = 0;
    for (auto* p : *ports_) {
      TimeNs s = 0;
      if (p->front_stamp(&s) && (best == nullptr || s < best_stamp)) {
        best = p;
        best_stamp = s;
      }
    }
    if (best == nullptr) break;
    SerializedSample s;
    best->take_one(s);
    out.push_back(std::move(s));
  }
  return out;
}

std::uint64_t SerializedInputs::dropped() const {
  std::uint64_t n = 0;
  if (ports_ != nullptr)
    for (const auto* p : *ports_) n += p->dropped();
  return n;
}

}  // namespace ocp
