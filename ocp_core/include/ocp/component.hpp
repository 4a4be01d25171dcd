// The component API: what a component author includes.
//
// A component is a class derived from ocp::Component whose constructor declares its whole I/O
// surface on the ComponentContext: input and output ports, periodic and message-triggered
// tasks, parameters and health counters. It owns no threads, timers or DDS entities; the
// container and its executor decide how tasks run (one process or many, lockstep or real
// time). See docs/architecture.md.
//
//   class Gain final : public ocp::Component {
//    public:
//     explicit Gain(ocp::ComponentContext& ctx)
//         : in_(ctx.input<ocp::msg::Signal>("in")),
//           out_(ctx.output<ocp::msg::Signal>("out")),
//           k_(ctx.param<double>("k", {.default_value = 1.0})) {
//       ctx.periodic("step", this, &Gain::step);
//     }
//    private:
//     void step(const ocp::Tick& tick);
//     ocp::Input<ocp::msg::Signal> in_;
//     ocp::Output<ocp::msg::Signal> out_;
//     double k_;
//   };
//   OCP_REGISTER_COMPONENT("ocp.demo.Gain", Gain, "multiplies a signal by k");
#pragma once

#include <ocp/config_node.hpp>
#include <ocp/error.hpp>
#include <ocp/params.hpp>
#include <ocp/port.hpp>
#include <ocp/serialized_port.hpp>
#include <ocp/time.hpp>
#include <ocp/type_support.hpp>

#include <spdlog/logger.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace ocp {

class Component {
 public:
  virtual ~Component() = default;
  /// Called once after every port matched, before the first tick.
  virtual void start() {}
  /// Called once after the last tick, before the container shuts down.
  virtual void stop() {}
};

struct PeriodicOptions {
  /// Rate used when the descriptor does not set one; 0: the descriptor must set it.
  double default_rate_hz = 0.0;
  std::string description;
};

/// A named health counter (failed factorizations, fallbacks, recoveries...).
class Counter {
 public:
  Counter() = default;
  explicit Counter(std::int64_t* value) : value_(value) {}
  void increment(std::int64_t by = 1) { *value_ += by; }
  void set(std::int64_t v) { *value_ = v; }
  std::int64_t value() const { return *value_; }

 private:
  std::int64_t* value_ = nullptr;
};

namespace detail {

enum class TaskKind { kPeriodic, kMessage };

struct TaskDecl {
  std::string name;
  TaskKind kind = TaskKind::kPeriodic;
  double default_rate_hz = 0.0;
  std::string description;
  InputPortBase* trigger = nullptr;           // message-triggered tasks
  std::function<void(const Tick&)> fn;
  // Set by the loader from the descriptor:
  double rate_hz = 0.0;
  std::uint64_t divisor = 0;                  // runs when tick % divisor == 0
  TimeNs period_ns = 0;
  TaskStats stats;
};

/// Everything the container keeps about one component instance.
struct ComponentSlot {
  std::string name;
  std::string type;
  std::string process = "main";
  ConfigNode params;                          // the descriptor's params map (may be null)
  SourceLoc params_loc;                       // where params: is, or the component's entry
  std::uint64_t seed = 0;
  PortClock clock;
  std::vector<std::unique_ptr<InputPortBase>> inputs;
  std::vector<std::unique_ptr<OutputPortBase>> outputs;
  std::vector<std::unique_ptr<TaskDecl>> tasks;
  std::vector<ParamInfo> param_schema;
  std::vector<std::string> params_used;       // dotted keys asked for
  std::map<std::string, std::int64_t> counters;
  std::shared_ptr<spdlog::logger> logger;
  Diagnostics* diagnostics = nullptr;         // configuration problems go here
  std::string anomaly;                        // last run-time anomaly, for health
  bool degraded = false;
  bool failed = false;
  std::function<void(const std::string&)> request_stop;
  std::map<std::string, double> configured_rates;  // tasks: {name: {rate_hz}} of the descriptor
  // Start/stop through the deployment's control topic: the executor calls poll_control before
  // the slot's tasks (under the slot's lock in real time) and skips them while paused.
  std::function<void()> poll_control;
  bool paused = false;
  std::string output_dir;                     // RunOptions::output_dir, set by the container
  // ctx.serialized_inputs(): the topic globs; the loader creates the matching ports (in
  // `inputs`, listed in `serialized_inputs` too) once every component has declared its own.
  std::vector<std::string> input_globs;
  SerializedInputOptions glob_options;
  bool wants_globs = false;
  std::vector<SerializedInputPort*> serialized_inputs;
  std::string dynamic_outputs;                // ctx.dynamic_outputs(): for `ocp describe`
  // The deployment, for components that document a run (the recorder): set by the loader.
  std::string deployment_name;
  std::vector<std::string> deployment_instances;  // every component instance, in every process
  std::string deployment_yaml;                // the descriptor after extends: and --set
  std::uint64_t deployment_seed = 0;
};

/// Stable 32-bit FNV-1a hash, used for source ids and seeds.
std::uint32_t fnv1a32(const std::string& s);

/// Looks up a dotted key ("wind.mean_mps") in a params map; nullptr if absent.
const ConfigNode* find_param(const ConfigNode& params, const std::string& dotted);

/// Converts one parameter value, validating it against its spec; throws ConfigError.
template <class T>
T convert_param(const ConfigNode& node, const std::string& key, const ParamSpec<T>& spec);

template <class T>
ParamInfo describe_param(const std::string& key, const ParamSpec<T>& spec);

}  // namespace detail

/// What a component's constructor gets: ports, tasks, parameters, counters. The object passed
/// to the constructor is a temporary; a component that logs, reports anomalies or requests a
/// stop at run time keeps a copy (cheap: it refers to the container's slot, which lives as long
/// as the component).
class ComponentContext {
 public:
  explicit ComponentContext(detail::ComponentSlot& slot) : slot_(slot) {}

  const std::string& name() const { return slot_.name; }
  const std::string& type() const { return slot_.type; }
  /// Seed for this instance's random numbers: derived from the descriptor's seed and the
  /// instance name, so a run is reproducible and instances differ.
  std::uint64_t seed() const { return slot_.seed; }
  /// The deployment's name, its descriptor as run (after `extends:` and `--set`, as YAML) and
  /// its seed: what a recording stores to say how it was made.
  const std::string& deployment_name() const { return slot_.deployment_name; }
  /// The names of every component instance of the deployment, whatever its process (a component
  /// that addresses others by name checks them with it).
  const std::vector<std::string>& deployment_instances() const { return slot_.deployment_instances; }
  const std::string& deployment_yaml() const { return slot_.deployment_yaml; }
  std::uint64_t deployment_seed() const { return slot_.deployment_seed; }
  /// The framework's version (the CMake project version).
  static const char* framework_version();
  spdlog::logger& log() { return *slot_.logger; }

  template <class T>
  Input<T> input(const std::string& port, InputOptions opts = {}) {
    detail::PortInfo info{port, TypeSupport<T>::kName, true, opts.required, opts.policy,
                          opts.max_age_s, opts.depth, opts.description, ""};
    auto p = std::make_unique<detail::InputPort<T>>(std::move(info), &slot_.clock);
    auto* raw = p.get();
    check_port_name(port);
    slot_.inputs.push_back(std::move(p));
    return Input<T>(raw);
  }

  template <class T>
  Output<T> output(const std::string& port, OutputOptions opts = {}) {
    detail::PortInfo info{port, TypeSupport<T>::kName, false, opts.required,
                          InputPolicy::kLatest, 0.0, 0, opts.description, ""};
    auto p = std::make_unique<detail::OutputPort<T>>(std::move(info), &slot_.clock,
                                                     detail::fnv1a32(slot_.name + "/" + port));
    auto* raw = p.get();
    check_port_name(port);
    slot_.outputs.push_back(std::move(p));
    return Output<T>(raw);
  }

  /// Type-erased inputs on every topic of the deployment that matches one of `topic_globs`
  /// (fnmatch patterns without FNM_PATHNAME: "*" matches every topic, "/sim/*" every topic
  /// under /sim) and has a writer other than this component. Which topics matched is known
  /// from start() on (the loader resolves the globs after every component declared its ports);
  /// at most one call per component. For recorders and monitors.
  SerializedInputs serialized_inputs(std::vector<std::string> topic_globs,
                                     SerializedInputOptions opts = {});

  /// A type-erased output of the registered IDL type `type_name`, bound to `topic` (no
  /// descriptor binding needed). For replayers. Throws std::invalid_argument for an unknown type.
  SerializedOutput serialized_output(const std::string& topic, const std::string& type_name,
                                     OutputOptions opts = {});

  /// Says, for `ocp describe`, which outputs a component declares from its parameters (a
  /// replayer's: one per recorded topic of its file).
  void dynamic_outputs(std::string description) { slot_.dynamic_outputs = std::move(description); }

  /// A task run at the rate the descriptor sets (tasks: {name: {rate_hz: R}}).
  void periodic(const std::string& task, std::function<void(const Tick&)> fn,
                PeriodicOptions opts = {});
  template <class C>
  void periodic(const std::string& task, C* self, void (C::*fn)(const Tick&),
                PeriodicOptions opts = {}) {
    periodic(task, [self, fn](const Tick& t) { (self->*fn)(t); }, std::move(opts));
  }

  /// The rate a periodic task will run at: the descriptor's `tasks: {task: {rate_hz}}`, or
  /// `default_rate_hz`. For a component that sizes something by its step at construction
  /// (a simulator's sensor schedule, a filter's discretization), so that a bad combination is
  /// a configuration error before anything starts.
  double task_rate_hz(const std::string& task, double default_rate_hz) const {
    const auto it = slot_.configured_rates.find(task);
    return it != slot_.configured_rates.end() ? it->second : default_rate_hz;
  }

  /// A task run whenever `trigger` has received samples not yet seen by it (in lockstep: at
  /// the first tick after they were produced; all of them at once).
  template <class T>
  void on_message(const std::string& task, const Input<T>& trigger,
                  std::function<void(const Tick&)> fn, std::string description = {}) {
    add_message_task(task, trigger.base(), std::move(fn), std::move(description));
  }
  template <class C, class T>
  void on_message(const std::string& task, const Input<T>& trigger, C* self,
                  void (C::*fn)(const Tick&), std::string description = {}) {
    on_message(task, trigger, [self, fn](const Tick& t) { (self->*fn)(t); },
               std::move(description));
  }

  /// Declares a parameter and returns its value (the descriptor's, or the default).
  /// A missing required value, a wrong type or an out-of-range value is reported with the
  /// descriptor location; the default is returned then so construction can go on.
  template <class T>
  T param(const std::string& key, const ParamSpec<T>& spec = {}) {
    slot_.param_schema.push_back(detail::describe_param(key, spec));
    slot_.params_used.push_back(key);
    const ConfigNode* node = detail::find_param(slot_.params, key);
    if (node == nullptr || node->is_null()) {
      if (spec.default_value) return *spec.default_value;
      slot_.diagnostics->add(slot_.params_loc, "components." + slot_.name + ".params." + key,
                             std::string("a value of type ") + ParamTypeName<T>::kName +
                                 " (required parameter)",
                             "nothing");
      return T{};
    }
    try {
      return detail::convert_param<T>(*node, "components." + slot_.name + ".params." + key, spec);
    } catch (const ConfigError& e) {
      slot_.diagnostics->add(e.diagnostic());
      return spec.default_value ? *spec.default_value : T{};
    }
  }

  /// Reads a whole parameter struct with its visit() (param_struct.hpp): keys "prefix.field"
  /// ("field" for an empty prefix), defaults from the members' values. Reports like param().
  template <class S>
  void params(const std::string& prefix, S& s);
  /// The same into a default-constructed S: `pi_(ctx.params<PiGains>())`.
  template <class S>
  S params(const std::string& prefix = {}) {
    S s{};
    params(prefix, s);
    return s;
  }

  /// True when the descriptor sets the parameter (a non-null value).
  bool has_param(const std::string& key) const {
    const ConfigNode* n = detail::find_param(slot_.params, key);
    return n != nullptr && !n->is_null();
  }
  /// Where the descriptor sets the parameter, or nullptr.
  const SourceLoc* param_loc(const std::string& key) const {
    const ConfigNode* n = detail::find_param(slot_.params, key);
    return n != nullptr ? &n->loc() : nullptr;
  }
  /// Adds a line to what `ocp describe` prints without reading anything (a table's row fields).
  void declare_param_info(ParamInfo info) { slot_.param_schema.push_back(std::move(info)); }

  /// A file-name parameter: a relative path is taken relative to the directory of the
  /// descriptor file that sets it (so a descriptor can name its data files next to itself,
  /// whatever the working directory); set with --set, relative to the working directory.
  std::string path_param(const std::string& key, const ParamSpec<std::string>& spec = {});

  /// A structured parameter (a list of maps, say a failure schedule): the raw tree, for the
  /// component to read with the helpers in config_node.hpp. Keys inside it are not checked by
  /// the loader; the component reports its own errors with ConfigError.
  const ConfigNode* param_table(const std::string& key, std::string description = {});

  /// Where this component may write an artefact named `file` (a report, a table): the run's
  /// output directory (`ocp launch --out DIR`) / <instance>.<file>; "" when the run has none.
  /// Valid from start() on (the container sets the directory after construction).
  std::string output_path(const std::string& file) const {
    return slot_.output_dir.empty() ? std::string() : slot_.output_dir + "/" + slot_.name + "." + file;
  }

  /// The run's output directory (`ocp launch --out DIR`), "" when the run has none. From start() on.
  const std::string& output_dir() const { return slot_.output_dir; }

  /// A health counter shown on the health topic as name=value.
  Counter counter(const std::string& name);

  /// Reports a run-time anomaly: health turns "degraded" and carries the message.
  void report_anomaly(const std::string& message);

  /// Asks the executor to end the run after the current tick.
  void request_stop(const std::string& reason);

  /// Reports a configuration error found by the component itself (throws nothing).
  void config_error(const std::string& key, const std::string& expected,
                    const std::string& found, const SourceLoc* where = nullptr);

 private:
  void check_port_name(const std::string& port);
  void add_message_task(const std::string& task, detail::InputPortBase* trigger,
                        std::function<void(const Tick&)> fn, std::string description);
  detail::ComponentSlot& slot_;
};

// ---------------------------------------------------------------------------------------------
// Registry

struct ComponentTypeInfo {
  std::string type;
  std::string summary;
  std::function<std::unique_ptr<Component>(ComponentContext&)> factory;
};

class ComponentRegistry {
 public:
  static ComponentRegistry& instance();
  void add(ComponentTypeInfo info);
  const ComponentTypeInfo* find(const std::string& type) const;
  std::vector<std::string> types() const;

 private:
  std::map<std::string, ComponentTypeInfo> types_;
};

template <class C>
struct ComponentRegistrar {
  ComponentRegistrar(const char* type, const char* summary) {
    ComponentRegistry::instance().add(ComponentTypeInfo{
        type, summary,
        [](ComponentContext& ctx) -> std::unique_ptr<Component> {
          return std::make_unique<C>(ctx);
        }});
  }
};

}  // namespace ocp

#include <ocp/param_struct.hpp>

#define OCP_CONCAT_INNER(a, b) a##b
#define OCP_CONCAT(a, b) OCP_CONCAT_INNER(a, b)
/// Registers a component class under a type name ("ocp.estimation.SrSpf") with a one-line
/// summary. Put it in the component's .cpp file; link the library with ocp_link_whole().
#define OCP_REGISTER_COMPONENT(type_name, Class, summary)                        \
  namespace {                                                                    \
  const ::ocp::ComponentRegistrar<Class> OCP_CONCAT(ocp_registrar_, __LINE__){   \
      type_name, summary};                                                       \
  }
