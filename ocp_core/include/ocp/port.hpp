// Typed ports. A component declares them in its constructor (ctx.input<T>, ctx.output<T>);
// the descriptor binds each to a topic; the container creates one DataReader / DataWriter per
// bound port. Components never see DDS: they read Input<T> and publish on Output<T>.
//
// Reading semantics (the same in every clock mode): a task running at time t sees only
// samples stamped strictly before t. In lockstep this is the logical-execution-time rule:
// a sample produced at tick k is visible from tick k+1 on, whatever the execution order and
// wherever the producer runs.
#pragma once

#include <ocp/error.hpp>
#include <ocp/time.hpp>
#include <ocp/type_support.hpp>
#include <ocp/detail/task_stats.hpp>

#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace ocp {

enum class InputPolicy {
  kLatest,  ///< keep only the newest sample: state-like data
  kQueue,   ///< keep every sample until the task takes it: events, commands
};

struct InputOptions {
  InputPolicy policy = InputPolicy::kLatest;
  /// A sample older than this is stale (fresh() is false, health counts it). Infinity: never.
  double max_age_s = std::numeric_limits<double>::infinity();
  /// Queue policy: samples kept at most; the oldest is dropped (and counted) beyond it.
  std::size_t depth = 64;
  /// A required input must be bound to a topic in the descriptor.
  bool required = true;
  std::string description;
};

struct OutputOptions {
  /// An optional output may be left unbound; publishing on it then does nothing.
  bool required = true;
  std::string description;
};

namespace detail {

/// Ordering key of a sample: (stamp, source, seq). Samples from several writers on one topic
/// sort the same way in every run and every placement.
struct SampleKey {
  TimeNs stamp_ns = 0;
  std::uint32_t source_id = 0;
  std::uint64_t seq = 0;
  bool operator<(const SampleKey& o) const {
    if (stamp_ns != o.stamp_ns) return stamp_ns < o.stamp_ns;
    if (source_id != o.source_id) return source_id < o.source_id;
    return seq < o.seq;
  }
};

/// Implemented by the container: takes the next sample from the port's DataReader.
class ReaderBackend {
 public:
  virtual ~ReaderBackend() = default;
  /// Samples waiting in the reader.
  virtual std::size_t available() = 0;
  /// Deserializes the next sample into `sample`; false when none is left.
  virtual bool take(void* sample) = 0;
};

/// Implemented by the container: writes a sample on the port's DataWriter.
class WriterBackend {
 public:
  virtual ~WriterBackend() = default;
  virtual bool write(const void* sample) = 0;
};

struct PortInfo {
  std::string name;
  std::string type_name;   ///< IDL type, "ocp::msg::SensorReport"
  bool is_input = true;
  bool required = true;
  InputPolicy policy = InputPolicy::kLatest;
  double max_age_s = std::numeric_limits<double>::infinity();
  std::size_t depth = 64;
  std::string description;
  std::string topic;       ///< bound topic; "" while unbound
  bool require_peer = false;  ///< descriptor `required: true`: the start waits for a peer
};

/// State shared by a component's ports and the executor that runs its tasks.
struct PortClock {
  TimeNs now_ns = 0;                 ///< cutoff for reads and stamp for writes
  TaskStats* current_task = nullptr; ///< the task running now, for stale-input accounting
};

class InputPortBase {
 public:
  InputPortBase(PortInfo info, PortClock* clock) : info_(std::move(info)), clock_(clock) {}
  virtual ~InputPortBase() = default;
  const PortInfo& info() const { return info_; }
  PortInfo& info() { return info_; }

  /// Moves every sample the reader has into the port's buffer; returns how many.
  virtual std::size_t drain() = 0;
  /// Moves up to `n` samples, without asking the reader how many wait first: for a caller that
  /// knows how many to expect (the lockstep executor does), one reader call per sample.
  virtual std::size_t drain_up_to(std::size_t n) = 0;
  /// Number of samples stamped before now that no task has been triggered by yet.
  virtual std::size_t unseen() const = 0;
  /// Marks everything stamped before now as seen (after a message-triggered task ran).
  virtual void mark_seen() = 0;

  void bind(std::unique_ptr<ReaderBackend> backend) { backend_ = std::move(backend); }
  bool bound() const { return backend_ != nullptr; }
  std::uint64_t received() const { return received_; }
  std::uint64_t dropped() const { return dropped_; }
  /// Samples refused because they were stamped more than kMaxFutureNs after the reader's now:
  /// no writer of the run stamps so far ahead (stamps are the writers' logical or release
  /// times), so such a sample comes from a wrong clock or a participant outside the run.
  std::uint64_t future_rejected() const { return future_rejected_; }
  static constexpr TimeNs kMaxFutureNs = 10'000'000'000;  // 10 s

 protected:
  PortInfo info_;
  PortClock* clock_;
  std::unique_ptr<ReaderBackend> backend_;
  std::uint64_t received_ = 0;
  std::uint64_t dropped_ = 0;
  std::uint64_t future_rejected_ = 0;
};

template <class T>
class InputPort final : public InputPortBase {
 public:
  using InputPortBase::InputPortBase;

  struct EntryT {
    SampleKey key;
    T value;
  };

  std::size_t drain() override {
    // Take exactly what waits: a take that finds nothing costs a reliable reader several
    // system calls in Fast DDS 2.9 (docs/performance.md).
    return backend_ ? drain_up_to(backend_->available()) : 0;
  }

  std::size_t drain_up_to(std::size_t max) override {
    if (!backend_) return 0;
    std::size_t n = 0;
    for (std::size_t waiting = max; waiting > 0; --waiting) {
      // Deserialize straight into a recycled entry: no copy of the sample, no allocation once
      // the pool is warm.
      std::unique_ptr<EntryT> e = spare();
      if (!backend_->take(&e->value)) {
        pool_.push_back(std::move(e));
        break;
      }
      const auto& h = e->value.header();
      e->key = SampleKey{h.stamp_ns(), h.source_id(), h.seq()};
      ++n;  // taken from the reader (the lockstep executor counts these)
      if (e->key.stamp_ns > clock_->now_ns + kMaxFutureNs) {
        recycle(std::move(e));
        ++future_rejected_;
        continue;
      }
      insert(std::move(e));
    }
    received_ += n;
    trim();
    return n;
  }

  std::size_t unseen() const override {
    std::size_t n = 0;
    for (const auto& e : buffer_) {
      if (!(e->key.stamp_ns < clock_->now_ns)) break;
      if (!any_seen_ || seen_ < e->key) ++n;
    }
    return n;
  }

  void mark_seen() override {
    for (const auto& e : buffer_) {
      if (!(e->key.stamp_ns < clock_->now_ns)) break;
      seen_ = e->key;
      any_seen_ = true;
    }
  }

  /// The newest sample stamped before now, or nullptr.
  const EntryT* latest() const {
    const EntryT* best = nullptr;
    for (const auto& e : buffer_) {
      if (!(e->key.stamp_ns < clock_->now_ns)) break;
      best = e.get();
    }
    return best;
  }

  /// Removes and returns every sample stamped before now, oldest first.
  std::vector<T> take() {
    std::vector<T> out;
    while (!buffer_.empty() && buffer_.front()->key.stamp_ns < clock_->now_ns) {
      out.push_back(std::move(buffer_.front()->value));
      recycle(std::move(buffer_.front()));
      buffer_.pop_front();
    }
    return out;
  }

  void count_stale() {
    if (clock_->current_task != nullptr) ++clock_->current_task->stale_inputs;
  }
  TimeNs now_ns() const { return clock_->now_ns; }

 private:
  std::unique_ptr<EntryT> spare() {
    if (pool_.empty()) return std::make_unique<EntryT>();
    auto e = std::move(pool_.back());
    pool_.pop_back();
    return e;
  }
  void recycle(std::unique_ptr<EntryT> e) {
    if (pool_.size() < 8) pool_.push_back(std::move(e));
  }

  // Samples usually arrive in key order; a late one is moved back to its place.
  void insert(std::unique_ptr<EntryT> e) {
    auto it = buffer_.end();
    while (it != buffer_.begin() && e->key < (*std::prev(it))->key) --it;
    buffer_.insert(it, std::move(e));
  }

  // Latest policy: reads only ever move forward in time, so everything older than the newest
  // sample visible now can never be read again; samples not yet visible all stay.
  // Queue policy: everything until taken, bounded by depth.
  void trim() {
    if (info_.policy == InputPolicy::kLatest) {
      std::size_t newest_visible = 0;
      for (std::size_t i = 0; i < buffer_.size(); ++i) {
        if (buffer_[i]->key.stamp_ns < clock_->now_ns) newest_visible = i;
      }
      for (std::size_t i = 0; i < newest_visible; ++i) {
        recycle(std::move(buffer_.front()));
        buffer_.pop_front();
      }
      // Samples stamped in the future (a writer whose clock runs ahead) wait, but not without
      // bound: past kMaxPending the oldest go, counted as dropped.
      while (buffer_.size() > kMaxPending) {
        recycle(std::move(buffer_.front()));
        buffer_.pop_front();
        ++dropped_;
      }
    } else {
      // Beyond depth, samples not visible yet (stamped in the future) go first, the furthest
      // first, then the oldest: a writer stamping ahead cannot push out the samples due now.
      while (buffer_.size() > info_.depth) {
        if (buffer_.back()->key.stamp_ns >= clock_->now_ns) {
          recycle(std::move(buffer_.back()));
          buffer_.pop_back();
        } else {
          recycle(std::move(buffer_.front()));
          buffer_.pop_front();
        }
        ++dropped_;
      }
    }
  }

  static constexpr std::size_t kMaxPending = 256;
  std::deque<std::unique_ptr<EntryT>> buffer_;
  std::vector<std::unique_ptr<EntryT>> pool_;
  SampleKey seen_{};
  bool any_seen_ = false;
};

class OutputPortBase {
 public:
  OutputPortBase(PortInfo info, PortClock* clock, std::uint32_t source_id)
      : info_(std::move(info)), clock_(clock), source_id_(source_id) {}
  virtual ~OutputPortBase() = default;
  const PortInfo& info() const { return info_; }
  PortInfo& info() { return info_; }
  void bind(std::unique_ptr<WriterBackend> backend) { backend_ = std::move(backend); }
  bool bound() const { return backend_ != nullptr; }
  std::uint64_t published() const { return seq_; }
  std::uint64_t failed_writes() const { return failed_; }

 protected:
  PortInfo info_;
  PortClock* clock_;
  std::uint32_t source_id_;
  std::unique_ptr<WriterBackend> backend_;
  std::uint64_t seq_ = 0;
  std::uint64_t failed_ = 0;
};

template <class T>
class OutputPort final : public OutputPortBase {
 public:
  using OutputPortBase::OutputPortBase;
  void publish(T& msg) {
    auto& h = msg.header();
    h.stamp_ns(clock_->now_ns);
    h.seq(seq_++);
    h.source_id(source_id_);
    if (backend_ && !backend_->write(&msg)) ++failed_;
  }
};

}  // namespace detail

/// A typed input port handle (cheap to copy; the port lives in the container).
template <class T>
class Input {
 public:
  Input() = default;
  explicit Input(detail::InputPort<T>* port) : port_(port) {}

  /// The newest sample stamped before now, or nullptr if none arrived yet.
  const T* latest() const {
    const auto* e = port_->latest();
    return e ? &e->value : nullptr;
  }
  /// True if a sample stamped before now exists and is no older than the port's max age.
  /// A false answer inside a task counts as a stale input in the task's health (hence not
  /// const: asking is a read); is_fresh() asks without counting.
  bool fresh() {
    const bool ok = is_fresh();
    if (!ok) port_->count_stale();
    return ok;
  }
  bool is_fresh() const {
    const auto* e = port_->latest();
    return e != nullptr && to_seconds(port_->now_ns() - e->key.stamp_ns) <= port_->info().max_age_s;
  }
  /// Age of the newest visible sample in seconds; infinity if none.
  double age_s() const {
    const auto* e = port_->latest();
    return e ? to_seconds(port_->now_ns() - e->key.stamp_ns)
             : std::numeric_limits<double>::infinity();
  }
  /// Queue policy: removes and returns every sample stamped before now, oldest first.
  std::vector<T> take() {
    OCP_DEMAND(port_->info().policy == InputPolicy::kQueue,
               "Input::take() needs the queue policy on port " + port_->info().name);
    return port_->take();
  }
  bool bound() const { return port_->bound(); }
  const std::string& name() const { return port_->info().name; }
  detail::InputPortBase* base() const { return port_; }

 private:
  detail::InputPort<T>* port_ = nullptr;
};

/// A typed output port handle.
template <class T>
class Output {
 public:
  Output() = default;
  explicit Output(detail::OutputPort<T>* port) : port_(port) {}
  /// Stamps the header (logical time, sequence, source) and writes the sample.
  void publish(T& msg) { port_->publish(msg); }
  bool bound() const { return port_->bound(); }
  const std::string& name() const { return port_->info().name; }
  std::uint64_t published() const { return port_->published(); }

 private:
  detail::OutputPort<T>* port_ = nullptr;
};

}  // namespace ocp
