// A component test harness: one component, built from its descriptor entry the way the loader
// builds it (parameters validated, unknown keys reported, task rates checked), run tick by
// tick with the lockstep executor's own per-component step, with in-memory inputs and outputs
// behind the ports' backend interfaces: no DDS participant, no process.
//
//   ocp::testing::Harness h("ocp.demo.PiController", "params: {kp: 2}\ntasks: {step: {rate_hz: 50}}");
//   msg::Signal s;
//   s.value(1.0);
//   h.send("setpoint", s);                        // stamped now: visible from the next tick on
//   h.run_for(0.1);                               // ticks at tick_hz
//   for (const msg::Signal& c : h.published<msg::Signal>("command")) ...
//   EXPECT_EQ(h.counter("saturations"), 0);
//
// Samples cross the harness as CDR bytes (the registered type support serializes them), as
// they cross DDS. The reading rule is the lockstep one: a task at tick k sees the samples
// stamped before t_k, and its outputs are stamped t_k. Every declared port is bound (inputs to
// "/in/<port>", outputs to "/out/<port>"), so optional outputs are published too.
#pragma once

#include <ocp/component.hpp>
#include <ocp/deployment.hpp>
#include <ocp/error.hpp>
#include <ocp/time.hpp>
#include <ocp/type_support.hpp>

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ocp::testing {

struct HarnessOptions {
  double tick_hz = 100.0;
  std::uint64_t seed = 1;
  std::string name = "dut";   ///< the instance name (seeds, logs, output file names)
  std::string output_dir;     ///< ctx.output_path's directory; "" for none
};

/// A configuration the loader rejected: every diagnostic, formatted as `ocp validate` prints.
class HarnessConfigError : public std::runtime_error {
 public:
  HarnessConfigError(const std::string& what, std::vector<Diagnostic> diagnostics)
      : std::runtime_error(what), diagnostics_(std::move(diagnostics)) {}
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

class Harness {
 public:
  /// `entry`: the component's descriptor entry without `type` (params, tasks, ports with
  /// max_age_s, enabled), as YAML. Throws HarnessConfigError when the loader rejects it.
  explicit Harness(const std::string& type, const std::string& entry = "",
                   HarnessOptions options = {});
  ~Harness();
  Harness(const Harness&) = delete;
  Harness& operator=(const Harness&) = delete;

  /// The diagnostics the loader reports for `entry` (empty when it is accepted).
  static std::vector<Diagnostic> diagnose(const std::string& type, const std::string& entry = "",
                                          HarnessOptions options = {});

  /// Queues a sample for an input port, its header stamped `stamp_ns` (default: the time of
  /// the last tick run, so it is visible from the next tick on; -1 before the first tick).
  template <class T>
  void send(const std::string& port, T sample, std::optional<TimeNs> stamp_ns = std::nullopt) {
    check_type(port, TypeSupport<T>::kName, true);
    auto& h = sample.header();
    h.stamp_ns(stamp_ns.value_or(sent_stamp()));
    h.seq(next_seq_++);
    h.source_id(0x5eedu);
    typename TypeSupport<T>::PubSubType type;
    eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
    OCP_DEMAND(type.serialize(&sample, &payload), "harness: cannot serialize for " + port);
    push(port, std::vector<std::uint8_t>(payload.data, payload.data + payload.length));
  }

  /// Runs the next tick (k = ticks(), t = k / tick_hz); the first also calls start().
  void tick();
  /// Runs ticks while their time is below `t_s` (logical seconds from 0).
  void run_until(double t_s);
  /// Runs `duration_s` of ticks from the current time.
  void run_for(double duration_s);
  /// Calls the component's stop() (once; the destructor does it otherwise).
  void stop();

  /// Every sample published on an output port so far, oldest first.
  template <class T>
  std::vector<T> published(const std::string& port) const {
    check_type(port, TypeSupport<T>::kName, false);
    std::vector<T> out;
    typename TypeSupport<T>::PubSubType type;
    for (const auto& bytes : written(port)) {
      eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
      std::copy(bytes.begin(), bytes.end(), payload.data);
      payload.length = static_cast<std::uint32_t>(bytes.size());
      T value;
      OCP_DEMAND(type.deserialize(&payload, &value), "harness: cannot deserialize from " + port);
      out.push_back(std::move(value));
    }
    return out;
  }
  /// The newest sample published on an output port (OCP_DEMAND: there is one).
  template <class T>
  T last(const std::string& port) const {
    const auto all = published<T>(port);
    OCP_DEMAND(!all.empty(), "harness: nothing published on " + port);
    return all.back();
  }
  /// The serialized samples of an output port (CDR, as on the wire).
  const std::vector<std::vector<std::uint8_t>>& written(const std::string& port) const;
  /// Forgets what the output ports published so far.
  void clear_outputs();

  std::uint64_t ticks() const { return k_; }
  /// The time of the last tick run (0 before the first).
  TimeNs now_ns() const;
  double tick_period_s() const;

  /// A health counter's value (0 when the component never declared it).
  std::int64_t counter(const std::string& name) const;
  const std::map<std::string, std::int64_t>& counters() const;
  /// Runs and stale inputs of a task, as health reports them.
  std::uint64_t runs(const std::string& task) const;
  std::uint64_t stale_inputs(const std::string& task) const;
  const std::string& anomaly() const;
  bool degraded() const;
  bool failed() const;
  /// What the component asked with ctx.request_stop ("" when nothing).
  const std::string& stop_request() const { return stop_request_; }

  Component& component();
  detail::ComponentSlot& slot();

 private:
  struct Ports;
  void check_type(const std::string& port, const std::string& type, bool input) const;
  void push(const std::string& port, std::vector<std::uint8_t> bytes);
  TimeNs sent_stamp() const { return k_ == 0 ? -1 : now_ns(); }

  std::unique_ptr<Assembly> assembly_;
  std::unique_ptr<Ports> ports_;
  std::uint64_t k_ = 0;
  std::uint64_t next_seq_ = 0;
  bool started_ = false;
  bool stopped_ = false;
  std::string stop_request_;
};

}  // namespace ocp::testing
