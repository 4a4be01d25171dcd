// The container's side of a port: a Fast DDS DataWriter or DataReader behind the port's
// backend interface. Framework-internal; public only so benchmarks can time a port against
// the raw DataWriter / DataReader it wraps.
#pragma once

#include <ocp/port.hpp>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <atomic>
#include <cstdint>

namespace ocp::detail {

/// Sees every sample a writer backend writes (the trace / recorder tap).
class WriteTap {
 public:
  virtual ~WriteTap() = default;
  virtual void on_write(const void* sample) = 0;
};

class DdsWriterBackend final : public WriterBackend {
 public:
  /// `written` counts successful writes (the tick-end delivery check compares it with what
  /// readers received); `tap` may be null.
  DdsWriterBackend(eprosima::fastdds::dds::DataWriter* w, std::atomic<std::uint64_t>* written,
                   WriteTap* tap)
      : writer_(w), written_(written), tap_(tap) {}
  bool write(const void* sample) override {
    if (tap_ != nullptr) tap_->on_write(sample);
    const bool ok = writer_->write(const_cast<void*>(sample));
    if (ok && written_ != nullptr) written_->fetch_add(1, std::memory_order_relaxed);
    return ok;
  }

 private:
  eprosima::fastdds::dds::DataWriter* writer_;
  std::atomic<std::uint64_t>* written_;  // atomic: real-time rate groups write concurrently
  WriteTap* tap_;
};

class DdsReaderBackend final : public ReaderBackend {
 public:
  explicit DdsReaderBackend(eprosima::fastdds::dds::DataReader* r) : reader_(r) {}
  std::size_t available() override { return reader_->get_unread_count(); }
  bool take(void* sample) override {
    eprosima::fastdds::dds::SampleInfo info;
    while (reader_->take_next_sample(sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) return true;
    }
    return false;
  }

 private:
  eprosima::fastdds::dds::DataReader* reader_;

};

}  // namespace ocp::detail
