#include <ocp/testing/harness.hpp>

#include <ocp/detail/lockstep.hpp>
#include <ocp/type_registry.hpp>

#include <fastdds/dds/topic/TopicDataType.hpp>

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <cstring>
#include <deque>

namespace ocp::testing {
namespace {

using eprosima::fastdds::dds::TopicDataType;
using eprosima::fastrtps::rtps::SerializedPayload_t;

std::unique_ptr<TopicDataType> type_support(const std::string& type_name) {
  const TypeInfo* info = TypeRegistry::instance().find(type_name);
  OCP_DEMAND(info != nullptr, "harness: type " + type_name + " is not linked into this program");
  return std::unique_ptr<TopicDataType>(info->make_type_support());
}

class MemoryReader final : public detail::ReaderBackend {
 public:
  explicit MemoryReader(const std::string& type_name) : type_(type_support(type_name)) {}
  std::size_t available() override { return queue_.size(); }
  bool take(void* sample) override {
    if (queue_.empty()) return false;
    const std::vector<std::uint8_t>& bytes = queue_.front();
    SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
    std::memcpy(payload.data, bytes.data(), bytes.size());
    payload.length = static_cast<std::uint32_t>(bytes.size());
    const bool ok = type_->deserialize(&payload, sample);
    queue_.pop_front();
    return ok;
  }
  void push(std::vector<std::uint8_t> bytes) { queue_.push_back(std::move(bytes)); }

 private:
  std::unique_ptr<TopicDataType> type_;
  std::deque<std::vector<std::uint8_t>> queue_;
};

class MemoryWriter final : public detail::WriterBackend {
 public:
  explicit MemoryWriter(const std::string& type_name) : type_(type_support(type_name)) {}
  bool write(const void* sample) override {
    void* s = const_cast<void*>(sample);
    SerializedPayload_t payload(type_->getSerializedSizeProvider(s)());
    if (!type_->serialize(s, &payload)) return false;
    samples_.emplace_back(payload.data, payload.data + payload.length);
    return true;
  }
  std::vector<std::vector<std::uint8_t>>& samples() { return samples_; }

 private:
  std::unique_ptr<TopicDataType> type_;
  std::vector<std::vector<std::uint8_t>> samples_;
};

/// The ports a component declares with these parameters and rates (a scratch construction,
/// its diagnostics left to the real one).
std::vector<std::pair<std::string, bool>> declared_ports(const std::string& type,
                                                         const ConfigNode& entry,
                                                         const HarnessOptions& options) {
  std::vector<std::pair<std::string, bool>> ports;
  const ComponentTypeInfo* info = ComponentRegistry::instance().find(type);
  if (info == nullptr) return ports;
  detail::ComponentSlot slot;
  Diagnostics ignored;
  slot.name = options.name;
  slot.type = type;
  slot.logger = std::make_shared<spdlog::logger>(
      "harness", std::make_shared<spdlog::sinks::null_sink_mt>());
  slot.diagnostics = &ignored;
  const ConfigNode* params = entry.is_map() ? entry.find("params") : nullptr;
  slot.params = params != nullptr && params->is_map() ? *params : ConfigNode::map(SourceLoc{});
  if (const ConfigNode* tasks = entry.is_map() ? entry.find("tasks") : nullptr;
      tasks != nullptr && tasks->is_map()) {
    for (const auto& t : tasks->entries()) {
      const ConfigNode* rate = t.value.is_map() ? t.value.find("rate_hz") : nullptr;
      if (rate != nullptr && rate->is_scalar())
        slot.configured_rates[t.key] = std::strtod(rate->text().c_str(), nullptr);
    }
  }
  try {
    ComponentContext ctx(slot);
    const auto component = info->factory(ctx);
  } catch (const std::exception&) {
    return ports;  // the real construction reports it
  }
  for (const auto& p : slot.inputs)
    if (p->info().topic.empty()) ports.emplace_back(p->info().name, true);
  for (const auto& p : slot.outputs)
    if (p->info().topic.empty()) ports.emplace_back(p->info().name, false);
  return ports;
}

std::unique_ptr<Assembly> assemble(const std::string& type, const std::string& entry_text,
                                   const HarnessOptions& options, Diagnostics& diags) {
  ConfigNode entry = entry_text.empty() ? ConfigNode::map(SourceLoc{})
                                        : parse_yaml_text(entry_text, "harness");
  if (entry.is_null()) entry = ConfigNode::map(SourceLoc{});
  if (!entry.is_map()) {
    diags.add(entry.loc(), "components." + options.name, "a map (params, tasks, ports)",
              entry.describe());
    return nullptr;
  }
  char head[256];
  std::snprintf(head, sizeof head,
                "deployment: harness\nseed: %llu\nclock: {mode: lockstep, tick_hz: %.17g}\n"
                "components:\n  %s:\n    type: %s\n",
                static_cast<unsigned long long>(options.seed), options.tick_hz,
                options.name.c_str(), type.c_str());
  ConfigNode tree = parse_yaml_text(head, "harness");
  ConfigNode* comp = tree.find("components")->find(options.name);
  for (const auto& e : entry.entries())
    if (e.key != "type") comp->set(e.key, e.key_loc, e.value);
  if (comp->find("ports") == nullptr || !comp->find("ports")->is_map())
    comp->set("ports", SourceLoc{}, ConfigNode::map(SourceLoc{}));
  ConfigNode* ports = comp->find("ports");
  for (const auto& [port, is_input] : declared_ports(type, entry, options)) {
    const std::string topic = (is_input ? "/in/" : "/out/") + port;
    ConfigNode* given = ports->find(port);
    if (given == nullptr) {
      ports->set(port, SourceLoc{}, ConfigNode::scalar(topic, SourceLoc{}));
    } else if (given->is_map() && given->find("topic") == nullptr) {
      given->set("topic", SourceLoc{}, ConfigNode::scalar(topic, SourceLoc{}));
    }
  }
  const DeploymentConfig cfg = parse_deployment(tree, "harness", diags);
  if (!diags.empty()) return nullptr;
  return Assembly::build(cfg, diags);
}

}  // namespace

struct Harness::Ports {
  std::map<std::string, MemoryReader*> readers;  // owned by the ports
  std::map<std::string, MemoryWriter*> writers;
  std::map<std::string, std::string> input_types, output_types;
};

Harness::Harness(const std::string& type, const std::string& entry, HarnessOptions options)
    : ports_(std::make_unique<Ports>()) {
  Diagnostics diags;
  assembly_ = assemble(type, entry, options, diags);
  if (!assembly_ || assembly_->instances().size() != 1) {
    throw HarnessConfigError("harness: " + type + " rejected:\n" + diags.str(), diags.items());
  }
  detail::ComponentSlot& s = slot();
  s.output_dir = options.output_dir;
  s.request_stop = [this](const std::string& why) {
    if (stop_request_.empty()) stop_request_ = why;
  };
  for (auto& p : s.inputs) {
    const detail::PortInfo& info = p->info();
    if (info.topic.empty()) continue;
    auto reader = std::make_unique<MemoryReader>(info.type_name);
    ports_->readers[info.name] = reader.get();
    ports_->input_types[info.name] = info.type_name;
    p->bind(std::move(reader));
  }
  for (auto& p : s.outputs) {
    const detail::PortInfo& info = p->info();
    if (info.topic.empty()) continue;
    auto writer = std::make_unique<MemoryWriter>(info.type_name);
    ports_->writers[info.name] = writer.get();
    ports_->output_types[info.name] = info.type_name;
    p->bind(std::move(writer));
  }
}

Harness::~Harness() { stop(); }

std::vector<Diagnostic> Harness::diagnose(const std::string& type, const std::string& entry,
                                          HarnessOptions options) {
  Diagnostics diags;
  const auto a = assemble(type, entry, options, diags);
  return diags.items();
}

detail::ComponentSlot& Harness::slot() { return *assembly_->instances().front().slot; }
Component& Harness::component() { return *assembly_->instances().front().component; }

TimeNs Harness::now_ns() const {
  const auto period = static_cast<TimeNs>(assembly_->tick_period_ns());
  return k_ == 0 ? 0 : static_cast<TimeNs>(k_ - 1) * period;
}

double Harness::tick_period_s() const {
  return to_seconds(static_cast<TimeNs>(assembly_->tick_period_ns()));
}

void Harness::tick() {
  detail::ComponentSlot& s = slot();
  if (!started_) {
    started_ = true;
    try {
      component().start();
    } catch (const std::exception& e) {
      s.failed = true;
      s.anomaly = std::string("start() threw: ") + e.what();
    }
  }
  for (auto& p : s.inputs) p->drain();
  const TimeNs t = static_cast<TimeNs>(k_) * static_cast<TimeNs>(assembly_->tick_period_ns());
  detail::run_due_tasks(s, k_, t);
  ++k_;
}

void Harness::run_until(double t_s) {
  const auto period = static_cast<TimeNs>(assembly_->tick_period_ns());
  const TimeNs end = static_cast<TimeNs>(std::llround(t_s * 1e9));
  while (static_cast<TimeNs>(k_) * period < end) tick();
}

void Harness::run_for(double duration_s) {
  const auto period = static_cast<TimeNs>(assembly_->tick_period_ns());
  run_until(to_seconds(static_cast<TimeNs>(k_) * period) + duration_s);
}

void Harness::stop() {
  if (!started_ || stopped_) return;
  stopped_ = true;
  try {
    component().stop();
  } catch (const std::exception& e) {
    slot().failed = true;
    slot().anomaly = std::string("stop() threw: ") + e.what();
  }
}

const std::vector<std::vector<std::uint8_t>>& Harness::written(const std::string& port) const {
  const auto it = ports_->writers.find(port);
  OCP_DEMAND(it != ports_->writers.end(), "harness: no output port '" + port + "'");
  return it->second->samples();
}

void Harness::clear_outputs() {
  for (auto& [name, w] : ports_->writers) w->samples().clear();
}

void Harness::check_type(const std::string& port, const std::string& type, bool input) const {
  const auto& types = input ? ports_->input_types : ports_->output_types;
  const auto it = types.find(port);
  OCP_DEMAND(it != types.end(),
             std::string("harness: no ") + (input ? "input" : "output") + " port '" + port + "'");
  OCP_DEMAND(it->second == type, "harness: port '" + port + "' carries " + it->second +
                                     ", not " + type);
}

void Harness::push(const std::string& port, std::vector<std::uint8_t> bytes) {
  ports_->readers.at(port)->push(std::move(bytes));
}

std::int64_t Harness::counter(const std::string& name) const {
  const auto& c = assembly_->instances().front().slot->counters;
  const auto it = c.find(name);
  return it == c.end() ? 0 : it->second;
}

const std::map<std::string, std::int64_t>& Harness::counters() const {
  return assembly_->instances().front().slot->counters;
}

std::uint64_t Harness::runs(const std::string& task) const {
  for (const auto& t : assembly_->instances().front().slot->tasks)
    if (t->name == task) return t->stats.count;
  OCP_DEMAND(false, "harness: no task '" + task + "'");
  return 0;
}

std::uint64_t Harness::stale_inputs(const std::string& task) const {
  for (const auto& t : assembly_->instances().front().slot->tasks)
    if (t->name == task) return t->stats.stale_inputs;
  OCP_DEMAND(false, "harness: no task '" + task + "'");
  return 0;
}

const std::string& Harness::anomaly() const { return assembly_->instances().front().slot->anomaly; }
bool Harness::degraded() const { return assembly_->instances().front().slot->degraded; }
bool Harness::failed() const { return assembly_->instances().front().slot->failed; }

}  // namespace ocp::testing
