// Components used only by the framework's own tests: they make the executor's semantics
// observable on topics (what a task saw, when, in which order).
#include <ocp/component.hpp>
#include <ocp/msg/health_traits.hpp>
#include <ocp/msg/signal_traits.hpp>

#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ocp::test {

/// Publishes [tick index, time] on `out`.
class Ramp final : public Component {
 public:
  explicit Ramp(ComponentContext& ctx) : out_(ctx.output<msg::Signal>("out")) {
    ctx.periodic("step", this, &Ramp::step);
  }

 private:
  void step(const Tick& t) {
    msg::Signal s;
    s.size(2);
    s.value()[0] = static_cast<double>(t.index);
    s.value()[1] = t.time_s();
    out_.publish(s);
  }
  Output<msg::Signal> out_;
};

/// Message-triggered: takes every queued sample and publishes [count, sum of value[0],
/// tick index, source id of the first, source id of the last].
class Collect final : public Component {
 public:
  explicit Collect(ComponentContext& ctx)
      : in_(ctx.input<msg::Signal>("in", {.policy = InputPolicy::kQueue})),
        out_(ctx.output<msg::Signal>("out")) {
    ctx.on_message("collect", in_, this, &Collect::collect);
  }

 private:
  void collect(const Tick& t) {
    const auto samples = in_.take();
    msg::Signal s;
    s.size(5);
    double sum = 0;
    for (const auto& m : samples) sum += m.value()[0];
    s.value()[0] = static_cast<double>(samples.size());
    s.value()[1] = sum;
    s.value()[2] = static_cast<double>(t.index);
    s.value()[3] = samples.empty() ? -1 : samples.front().header().source_id();
    s.value()[4] = samples.empty() ? -1 : samples.back().header().source_id();
    out_.publish(s);
  }
  Input<msg::Signal> in_;
  Output<msg::Signal> out_;
};

/// Publishes [1 if its input is fresh else 0, age of the input].
class Watch final : public Component {
 public:
  explicit Watch(ComponentContext& ctx)
      : in_(ctx.input<msg::Signal>("in", {.max_age_s = ctx.param<double>("max_age_s", {.unit = "s", .default_value = 1.0})})),
        out_(ctx.output<msg::Signal>("out")) {
    ctx.periodic("step", this, &Watch::step);
  }

 private:
  void step(const Tick&) {
    msg::Signal s;
    s.size(2);
    s.value()[0] = in_.fresh() ? 1.0 : 0.0;
    s.value()[1] = in_.age_s();
    out_.publish(s);
  }
  Input<msg::Signal> in_;
  Output<msg::Signal> out_;
};

/// Publishes its tick index; throws from its task at tick `throw_at`.
class Thrower final : public Component {
 public:
  explicit Thrower(ComponentContext& ctx)
      : out_(ctx.output<msg::Signal>("out")),
        throw_at_(ctx.param<std::int64_t>("throw_at", {.default_value = 5, .min = 0.0})) {
    ctx.periodic("step", this, &Thrower::step);
  }

 private:
  void step(const Tick& t) {
    if (static_cast<std::int64_t>(t.index) == throw_at_) throw std::runtime_error("deliberate");
    msg::Signal s;
    s.size(1);
    s.value()[0] = static_cast<double>(t.index);
    out_.publish(s);
  }
  Output<msg::Signal> out_;
  std::int64_t throw_at_;
};

/// Reads the framework's health topic; publishes [samples so far, count of the last sample's
/// first task].
class HealthMonitor final : public Component {
 public:
  explicit HealthMonitor(ComponentContext& ctx)
      : health_(ctx.input<msg::Health>("health", {.policy = InputPolicy::kQueue, .depth = 1024})),
        out_(ctx.output<msg::Signal>("out")) {
    ctx.periodic("step", this, &HealthMonitor::step);
  }

 private:
  void step(const Tick&) {
    for (const auto& h : health_.take()) {
      ++seen_;
      if (!h.tasks().empty()) last_count_ = static_cast<double>(h.tasks()[0].count());
    }
    msg::Signal s;
    s.size(2);
    s.value()[0] = static_cast<double>(seen_);
    s.value()[1] = last_count_;
    out_.publish(s);
  }
  Input<msg::Health> health_;
  Output<msg::Signal> out_;
  std::uint64_t seen_ = 0;
  double last_count_ = -1;
};

/// Type-erased: every sample of the topics matching `topics` (globs), written at each step to
/// <out>/<instance>.tap.txt as "stamp topic hex" lines, in the order take() gives them.
class Tap final : public Component {
 public:
  explicit Tap(ComponentContext& ctx)
      : ctx_(ctx),
        in_(ctx.serialized_inputs(ctx.param<std::vector<std::string>>("topics", {.default_value = std::vector<std::string>{"*"}}))) {
    ctx.periodic("step", this, &Tap::step);
  }
  void start() override { file_.open(ctx_.output_path("tap.txt")); }

 private:
  void step(const Tick&) {
    for (const SerializedSample& s : in_.take()) {
      file_ << s.stamp_ns << ' ' << s.topic << ' ';
      static const char* kHex = "0123456789abcdef";
      for (std::uint8_t b : s.cdr) file_ << kHex[b >> 4] << kHex[b & 15];
      file_ << '\n';
    }
  }
  ComponentContext ctx_;
  SerializedInputs in_;
  std::ofstream file_;
};

/// Re-publishes, on `to`, every sample of `from` it receives, as serialized bytes through a
/// serialized output of type ocp::msg::Signal (a replayer's path, in one component).
class Relay final : public Component {
 public:
  explicit Relay(ComponentContext& ctx)
      : in_(ctx.serialized_inputs({ctx.param<std::string>("from")})),
        out_(ctx.serialized_output(ctx.param<std::string>("to"), "ocp::msg::Signal")) {
    ctx.periodic("step", this, &Relay::step);
  }

 private:
  void step(const Tick&) {
    for (SerializedSample& s : in_.take()) out_.publish(std::move(s.cdr));
  }
  SerializedInputs in_;
  SerializedOutput out_;
};

}  // namespace ocp::test

OCP_REGISTER_COMPONENT("test.Ramp", ocp::test::Ramp, "test: publishes its tick index");
OCP_REGISTER_COMPONENT("test.Collect", ocp::test::Collect, "test: message-triggered queue reader");
OCP_REGISTER_COMPONENT("test.Watch", ocp::test::Watch, "test: reports input freshness");
OCP_REGISTER_COMPONENT("test.Thrower", ocp::test::Thrower, "test: a task that throws");
OCP_REGISTER_COMPONENT("test.Tap", ocp::test::Tap, "test: records topics by glob, serialized");
OCP_REGISTER_COMPONENT("test.Relay", ocp::test::Relay, "test: serialized input to serialized output");
OCP_REGISTER_COMPONENT("test.HealthMonitor", ocp::test::HealthMonitor, "test: reads /ocp/health");
