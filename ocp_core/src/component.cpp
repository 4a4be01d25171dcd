#include <ocp/component.hpp>

#include "text_checks.hpp"

#include <filesystem>

#include <algorithm>

namespace ocp {

namespace {
bool valid_identifier(const std::string& s) { return detail::is_lower_snake(s); }
}  // namespace

void ComponentContext::check_port_name(const std::string& port) {
  OCP_DEMAND(valid_identifier(port), "port name '" + port + "' of " + slot_.type +
                                         " must be lower_snake_case");
  int n = 0;
  for (const auto& p : slot_.inputs) n += p->info().name == port;
  for (const auto& p : slot_.outputs) n += p->info().name == port;
  OCP_DEMAND(n == 0, "port '" + port + "' of " + slot_.type + " is declared twice");
}

const char* ComponentContext::framework_version() { return OCP_VERSION; }

std::string ComponentContext::path_param(const std::string& key, const ParamSpec<std::string>& spec) {
  std::string value = param<std::string>(key, spec);
  const ConfigNode* node = detail::find_param(slot_.params, key);
  if (value.empty() || node == nullptr || !node->loc().known()) return value;
  const std::filesystem::path p(value);
  const std::string& file = *node->loc().file;
  if (p.is_absolute() || file == "--set" || node->loc().line == 0) return value;
  return (std::filesystem::path(file).parent_path() / p).lexically_normal().string();
}

SerializedInputs ComponentContext::serialized_inputs(std::vector<std::string> topic_globs,
                                                    SerializedInputOptions opts) {
  OCP_DEMAND(!slot_.wants_globs, "serialized_inputs() called twice by " + slot_.type);
  slot_.wants_globs = true;
  slot_.input_globs = std::move(topic_globs);
  slot_.glob_options = std::move(opts);
  return SerializedInputs(&slot_.serialized_inputs);
}

SerializedOutput ComponentContext::serialized_output(const std::string& topic,
                                                     const std::string& type_name,
                                                     OutputOptions opts) {
  for (const auto& p : slot_.outputs)
    OCP_DEMAND(p->info().topic != topic, "two outputs of " + slot_.type + " on " + topic);
  detail::PortInfo info{topic, type_name, false, opts.required, InputPolicy::kLatest, 0.0, 0,
                        opts.description, topic};
  auto p = std::make_unique<detail::SerializedOutputPort>(
      std::move(info), &slot_.clock, detail::fnv1a32(slot_.name + "/" + topic));
  auto* raw = p.get();
  slot_.outputs.push_back(std::move(p));
  return SerializedOutput(raw);
}

void ComponentContext::periodic(const std::string& task, std::function<void(const Tick&)> fn,
                                PeriodicOptions opts) {
  OCP_DEMAND(valid_identifier(task), "task name '" + task + "' must be lower_snake_case");
  for (const auto& t : slot_.tasks)
    OCP_DEMAND(t->name != task, "task '" + task + "' of " + slot_.type + " is declared twice");
  auto t = std::make_unique<detail::TaskDecl>();
  t->name = task;
  t->kind = detail::TaskKind::kPeriodic;
  t->default_rate_hz = opts.default_rate_hz;
  t->description = std::move(opts.description);
  t->fn = std::move(fn);
  slot_.tasks.push_back(std::move(t));
}

void ComponentContext::add_message_task(const std::string& task, detail::InputPortBase* trigger,
                                        std::function<void(const Tick&)> fn,
                                        std::string description) {
  OCP_DEMAND(valid_identifier(task), "task name '" + task + "' must be lower_snake_case");
  OCP_DEMAND(trigger != nullptr, "task '" + task + "': trigger input is not declared");
  auto t = std::make_unique<detail::TaskDecl>();
  t->name = task;
  t->kind = detail::TaskKind::kMessage;
  t->trigger = trigger;
  t->description = std::move(description);
  t->fn = std::move(fn);
  slot_.tasks.push_back(std::move(t));
}

const ConfigNode* ComponentContext::param_table(const std::string& key, std::string description) {
  ParamInfo info;
  info.key = key;
  info.type = "table";
  info.description = std::move(description);
  info.default_text = "[]";
  slot_.param_schema.push_back(std::move(info));
  slot_.params_used.push_back(key);
  return detail::find_param(slot_.params, key);
}

Counter ComponentContext::counter(const std::string& name) {
  return Counter(&slot_.counters[name]);  // std::map nodes are stable
}

void ComponentContext::report_anomaly(const std::string& message) {
  slot_.degraded = true;
  slot_.anomaly = message;
  slot_.logger->warn("{}", message);
}

void ComponentContext::request_stop(const std::string& reason) {
  if (slot_.request_stop) slot_.request_stop(slot_.name + ": " + reason);
}

void ComponentContext::config_error(const std::string& key, const std::string& expected,
                                    const std::string& found, const SourceLoc* where) {
  slot_.diagnostics->add(where ? *where : slot_.params_loc,
                         "components." + slot_.name + ".params" + (key.empty() ? "" : "." + key),
                         expected, found);
}

ComponentRegistry& ComponentRegistry::instance() {
  static ComponentRegistry r;
  return r;
}

void ComponentRegistry::add(ComponentTypeInfo info) {
  OCP_DEMAND(types_.count(info.type) == 0, "component type registered twice: " + info.type);
  types_.emplace(info.type, std::move(info));
}

const ComponentTypeInfo* ComponentRegistry::find(const std::string& type) const {
  auto it = types_.find(type);
  return it == types_.end() ? nullptr : &it->second;
}

std::vector<std::string> ComponentRegistry::types() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : types_) out.push_back(k);
  return out;
}

namespace detail {
namespace {
TimeNs window_percentile(const std::array<TimeNs, TaskStats::kWindow>& window, std::uint64_t count,
                         double q) {
  const std::size_t n = std::min<std::size_t>(count, TaskStats::kWindow);
  if (n == 0) return 0;
  std::array<TimeNs, TaskStats::kWindow> tmp;
  std::copy(window.begin(), window.begin() + n, tmp.begin());
  const std::size_t k = std::min(n - 1, static_cast<std::size_t>(q * static_cast<double>(n - 1) + 0.5));
  std::nth_element(tmp.begin(), tmp.begin() + k, tmp.begin() + n);
  return tmp[k];
}
}  // namespace

TimeNs TaskStats::percentile(double q) const { return window_percentile(window, count, q); }
TimeNs TaskStats::jitter_percentile(double q) const {
  return window_percentile(jitter_window, jitter_count, q);
}
}  // namespace detail

}  // namespace ocp
