// Type-erased ports: samples as the serialized CDR bytes Fast DDS puts on the wire (the
// 4-byte encapsulation header, then the payload), for components that handle any type: the
// recorder (inputs matched by topic globs) and the replayer (outputs of recorded types).
//
// The same reading semantics as typed ports (port.hpp): a task running at time t sees the
// samples stamped strictly before t, in (stamp, source, seq) order, so a recording made in a
// lockstep run is the same bytes whatever the process placement.
//
// Every message type carries ocp::msg::Header first (header.idl): int64 stamp_ns, uint64 seq,
// uint32 source_id, which in plain CDR sit at payload offsets 0, 8 and 16. These ports read and
// write those fields in the bytes; a type without the header cannot be carried.
#pragma once

#include <ocp/port.hpp>

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

namespace eprosima::fastdds::dds {
class TopicDataType;
}

namespace ocp {

struct SerializedSample {
  std::string topic;
  std::string type_name;           ///< "ocp::msg::SensorReport"
  TimeNs stamp_ns = 0;             ///< the header's, logical time in lockstep runs
  std::uint64_t seq = 0;
  std::uint32_t source_id = 0;
  std::vector<std::uint8_t> cdr;   ///< encapsulation + payload, as on the wire
};

/// The header fields of serialized bytes; false when the bytes are too short or not CDR.
bool read_header(const std::vector<std::uint8_t>& cdr, TimeNs* stamp_ns, std::uint64_t* seq,
                 std::uint32_t* source_id);
/// Overwrites the header's stamp in serialized bytes (same checks).
bool write_stamp(std::vector<std::uint8_t>& cdr, TimeNs stamp_ns);

struct SerializedInputOptions {
  /// Topic globs left out even when a glob of serialized_inputs() matches them.
  std::vector<std::string> exclude;
  /// Samples kept per topic until taken; the oldest beyond it are dropped (and counted).
  std::size_t depth = 4096;
  std::string description;
};

namespace detail {

/// One topic's type-erased input: the container drains it like any input port.
class SerializedInputPort final : public InputPortBase {
 public:
  SerializedInputPort(PortInfo info, PortClock* clock);
  ~SerializedInputPort() override;
  std::size_t drain() override;
  std::size_t drain_up_to(std::size_t n) override;
  std::size_t unseen() const override;
  void mark_seen() override;
  /// Appends every sample stamped before now to `out`, oldest first, and forgets them.
  void take(std::vector<SerializedSample>& out);
  /// Stamp of the oldest sample stamped before now, or false.
  bool front_stamp(TimeNs* stamp) const;
  /// The oldest sample stamped before now is moved to out.
  bool take_one(SerializedSample& out);

 private:
  struct Entry {
    SampleKey key;
    std::vector<std::uint8_t> cdr;
  };
  eprosima::fastdds::dds::TopicDataType* type_ = nullptr;  // owned here
  void* sample_ = nullptr;                                  // type_->createData()
  std::deque<Entry> buffer_;
  SampleKey seen_{};
  bool any_seen_ = false;
};

/// A type-erased output: publishes serialized bytes of its type (deserialized into a sample of
/// the type, the header stamp set to now; seq and source id kept as given).
class SerializedOutputPort final : public OutputPortBase {
 public:
  SerializedOutputPort(PortInfo info, PortClock* clock, std::uint32_t source_id);
  ~SerializedOutputPort() override;
  bool publish(std::vector<std::uint8_t> cdr);

 private:
  eprosima::fastdds::dds::TopicDataType* type_ = nullptr;
  void* sample_ = nullptr;
};

}  // namespace detail

/// The inputs a component asked for by topic globs: filled by the loader once every component
/// of the deployment has declared its ports (so a glob sees every topic, whichever process
/// writes it). Valid from start() on.
class SerializedInputs {
 public:
  SerializedInputs() = default;
  explicit SerializedInputs(std::vector<detail::SerializedInputPort*>* ports) : ports_(ports) {}
  /// The matched topics, sorted by name.
  std::vector<std::string> topics() const;
  std::string type_of(const std::string& topic) const;
  /// Every sample stamped before now, of every matched topic, in (stamp, topic, source, seq)
  /// order.
  std::vector<SerializedSample> take();
  std::uint64_t dropped() const;

 private:
  std::vector<detail::SerializedInputPort*>* ports_ = nullptr;
};

class SerializedOutput {
 public:
  SerializedOutput() = default;
  explicit SerializedOutput(detail::SerializedOutputPort* port) : port_(port) {}
  /// False when the bytes do not deserialize as the port's type (nothing is written then).
  bool publish(std::vector<std::uint8_t> cdr) { return port_->publish(std::move(cdr)); }
  bool bound() const { return port_->bound(); }
  const std::string& topic() const { return port_->info().topic; }
  std::uint64_t published() const { return port_->published(); }

 private:
  detail::SerializedOutputPort* port_ = nullptr;
};

}  // namespace ocp
