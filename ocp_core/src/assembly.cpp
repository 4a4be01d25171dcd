// Assembly::build: one instance per component of the descriptor, constructed from its
// parameters, its ports bound to topics (every binding to a topic agreeing on its type), its
// control input added, its tasks' rates checked against the tick; then the serialized inputs
// that components asked for by topic glob. Also describe_instance, for `ocp describe`.
#include "deployment_internal.hpp"

#include <ocp/deployment.hpp>
#include <ocp/msg/ground_traits.hpp>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fnmatch.h>
#include <limits>
#include <map>
#include <set>

namespace ocp {

using deployment_internal::join;

namespace {

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

/// "did you mean X" for a mistyped component type: the nearest registered type(s).
std::string closest_types(const std::string& type) {
  const auto types = ComponentRegistry::instance().types();
  std::size_t best = std::numeric_limits<std::size_t>::max();
  std::vector<std::string> near;
  for (const auto& t : types) {
    const std::size_t d = edit_distance(type, t);
    if (d < best) {
      best = d;
      near = {t};
    } else if (d == best) {
      near.push_back(t);
    }
  }
  if (near.empty()) return "none is registered";
  return "closest: " + join(near);
}

/// Declares the framework's control input on a slot and the function the executor calls before
/// the slot's tasks: start and stop commands stamped before now, addressed to this instance.
void add_control_port(detail::ComponentSlot& slot, const std::string& topic) {
  detail::PortInfo info{"_control", TypeSupport<msg::GroundCommand>::kName, true, false,
                        InputPolicy::kQueue, std::numeric_limits<double>::infinity(), 64,
                        "start/stop commands (control_topic)", topic};
  auto port = std::make_unique<detail::InputPort<msg::GroundCommand>>(std::move(info), &slot.clock);
  auto* raw = port.get();
  slot.inputs.push_back(std::move(port));
  detail::ComponentSlot* s = &slot;
  slot.poll_control = [s, raw]() {
    for (const auto& c : raw->take()) {
      if (c.target().to_string() != s->name) continue;
      const double t = to_seconds(s->clock.now_ns);
      if (c.command() == msg::kCmdStopComponent && !s->paused) {
        s->paused = true;
        s->anomaly = "stopped by ground command " + std::to_string(c.command_id()) + " at t=" +
                     std::to_string(t) + " s";
        s->logger->info("{}", s->anomaly);
      } else if (c.command() == msg::kCmdStartComponent && s->paused) {
        s->paused = false;
        s->anomaly = "started by ground command " + std::to_string(c.command_id()) + " at t=" +
                     std::to_string(t) + " s";
        s->logger->info("{}", s->anomaly);
      }
    }
  };
}

std::shared_ptr<spdlog::logger> component_logger(const std::string& name) {
  if (auto l = spdlog::get(name)) return l;
  auto sinks = spdlog::default_logger()->sinks();
  auto l = std::make_shared<spdlog::logger>(name, sinks.begin(), sinks.end());
  l->set_level(spdlog::default_logger()->level());
  return l;
}

/// Leaf keys of the params tree that no ctx.param() call asked for.
void unused_params(const ConfigNode& n, const std::string& prefix, const SourceLoc& at,
                   const std::set<std::string>& used, const std::string& comp,
                   const std::vector<std::string>& known, Diagnostics& d) {
  if (!prefix.empty() && used.count(prefix)) return;
  if (n.is_map()) {
    for (const auto& e : n.entries()) {
      unused_params(e.value, prefix.empty() ? e.key : prefix + "." + e.key, e.key_loc, used,
                    comp, known, d);
    }
    return;
  }
  d.add(at, "components." + comp + ".params." + prefix,
        known.empty() ? "no parameters (this type has none)"
                      : "one of the parameters " + join(known),
        "the unknown parameter '" + prefix + "'");
}

std::uint64_t mix_seed(std::uint64_t seed, const std::string& name) {
  // splitmix64 of the deployment seed and the instance name's hash.
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + detail::fnv1a32(name);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Topic -> (type, where it was first bound): every binding to a topic must agree on the type.
struct FirstBinding {
  std::string type;
  std::string who;
  SourceLoc loc;
};
// Components that asked for serialized inputs by topic glob: resolved after the loop, when
// every component has declared its ports. `slot` is null for a component of another process
// (its readers still count for the writers here).
struct GlobRequest {
  std::string component;
  std::string process;
  std::vector<std::string> globs;
  SerializedInputOptions options;
  detail::ComponentSlot* slot;
};

/// The steps of Assembly::build, and what they share: the assembly's topics as they are found,
/// the type each topic was first bound with, the glob requests to resolve at the end.
struct AssemblyBuilder {
  AssemblyBuilder(const DeploymentConfig& config, Diagnostics& diags,
                  const std::string& assembled_process,
                  std::map<std::string, TopicInfo>& topics_out, std::uint64_t tick_period);
  std::string process_of(const std::string& comp) const;
  bool build_instance(const ComponentConfig& c, Instance& inst);
  bool construct(const ComponentConfig& c, Instance& inst);
  void bind_ports(const ComponentConfig& c, detail::ComponentSlot& slot);
  void bind_control_topic(const ComponentConfig& c, detail::ComponentSlot& slot);
  void check_required_ports(const ComponentConfig& c, const detail::ComponentSlot& slot);
  void set_task_rates(const ComponentConfig& c, detail::ComponentSlot& slot);
  void resolve_globs();

  const DeploymentConfig& cfg;
  Diagnostics& d;
  const std::string& process;                // the process being assembled; empty: all
  std::map<std::string, TopicInfo>& topics;  // the assembly's
  const std::uint64_t tick_period_ns;
  std::map<std::string, FirstBinding> topic_types;
  std::vector<GlobRequest> glob_requests;
  const std::string descriptor_yaml;
};

AssemblyBuilder::AssemblyBuilder(const DeploymentConfig& config, Diagnostics& diags,
                                 const std::string& assembled_process,
                                 std::map<std::string, TopicInfo>& topics_out,
                                 std::uint64_t tick_period)
    : cfg(config),
      d(diags),
      process(assembled_process),
      topics(topics_out),
      tick_period_ns(tick_period),
      descriptor_yaml(cfg.tree.to_yaml()) {
  // The framework writes health on /ocp/health; components may read it (monitors, ground).
  topic_types.emplace("/ocp/health", FirstBinding{"ocp::msg::Health", "the framework", SourceLoc{}});
}

std::string AssemblyBuilder::process_of(const std::string& comp) const {
  for (const auto& [p, names] : cfg.processes)
    if (std::find(names.begin(), names.end(), comp) != names.end()) return p;
  return "main";
}

/// One component's instance: constructed, its ports bound, its control input added, its tasks'
/// rates checked. False if it could not be constructed.
bool AssemblyBuilder::build_instance(const ComponentConfig& c, Instance& inst) {
  if (!construct(c, inst)) return false;
  auto& slot = *inst.slot;
  bind_ports(c, slot);
  if (slot.wants_globs) {
    glob_requests.push_back(GlobRequest{c.name, slot.process, slot.input_globs, slot.glob_options,
                                        process.empty() || slot.process == process ? &slot : nullptr});
  }
  bind_control_topic(c, slot);
  slot.paused = !c.enabled;
  check_required_ports(c, slot);
  set_task_rates(c, slot);
  return true;
}

/// The component's slot and the component, made by its type's factory from the parameters;
/// parameters it did not ask for are errors. False if the type is unknown or the factory threw.
bool AssemblyBuilder::construct(const ComponentConfig& c, Instance& inst) {
  const std::string path = "components." + c.name;
  const ComponentTypeInfo* info = ComponentRegistry::instance().find(c.type);
  if (info == nullptr) {
    if (!c.type.empty())
      d.add(c.type_loc, path + ".type",
            "a registered component type (" + closest_types(c.type) + "; `ocp list` shows all)",
            "'" + c.type + "'");
    return false;
  }
  inst.slot = std::make_unique<detail::ComponentSlot>();
  auto& slot = *inst.slot;
  slot.name = c.name;
  slot.type = c.type;
  slot.process = process_of(c.name);
  slot.params = c.params.is_map() ? c.params : ConfigNode::map(c.params_loc);
  slot.params_loc = c.params_loc;
  slot.seed = mix_seed(cfg.seed, c.name);
  slot.deployment_name = cfg.name;
  for (const ComponentConfig& other : cfg.components) slot.deployment_instances.push_back(other.name);
  slot.deployment_yaml = descriptor_yaml;
  slot.deployment_seed = cfg.seed;
  slot.logger = component_logger(c.name);
  slot.diagnostics = &d;
  for (const TaskConfig& t : c.tasks)
    if (t.rate_hz > 0.0) slot.configured_rates[t.name] = t.rate_hz;
  try {
    ComponentContext ctx(slot);
    inst.component = info->factory(ctx);
  } catch (const ConfigError& e) {
    d.add(e.diagnostic());
    return false;
  } catch (const std::exception& e) {
    d.add(c.params_loc, path, "a configuration the component accepts",
          std::string("an error from its constructor: ") + e.what());
    return false;
  }

  // Parameters nobody asked for.
  std::set<std::string> used(slot.params_used.begin(), slot.params_used.end());
  std::vector<std::string> known(slot.params_used.begin(), slot.params_used.end());
  if (c.params.is_map()) unused_params(c.params, "", c.params_loc, used, c.name, known, d);
  return true;
}

/// The ports the component bound itself, then the descriptor's bindings: every binding names a
/// declared port, and every binding to a topic agrees on its type.
void AssemblyBuilder::bind_ports(const ComponentConfig& c, detail::ComponentSlot& slot) {
  const std::string path = "components." + c.name;
  // Ports bound by the component itself (a replayer's serialized outputs), before the
  // descriptor's bindings.
  std::vector<detail::PortInfo*> self_bound;
  for (auto& p : slot.inputs)
    if (!p->info().topic.empty()) self_bound.push_back(&p->info());
  for (auto& p : slot.outputs)
    if (!p->info().topic.empty()) self_bound.push_back(&p->info());

  // Registers a port's topic: every binding to a topic must agree on the type.
  auto register_topic = [&](detail::PortInfo* info_p, const std::string& topic,
                            const SourceLoc& loc, const std::string& key) {
    auto [it, inserted] = topic_types.emplace(
        topic, FirstBinding{info_p->type_name, c.name + "." + info_p->name, loc});
    if (!inserted && it->second.type != info_p->type_name) {
      d.add(loc, key,
            "type " + it->second.type + " on " + topic + " (as bound by " + it->second.who +
                (it->second.loc.known() ? " at " + it->second.loc.str() : std::string()) + ")",
            "port type " + info_p->type_name);
      return;
    }
    TopicInfo& t = topics[topic];
    t.name = topic;
    t.type_name = info_p->type_name;
    (info_p->is_input ? t.readers : t.writers).emplace_back(c.name, info_p->name);
    if (std::find(t.processes.begin(), t.processes.end(), slot.process) == t.processes.end()) {
      t.processes.push_back(slot.process);
      std::sort(t.processes.begin(), t.processes.end());
    }
  };
  for (detail::PortInfo* info_p : self_bound)
    register_topic(info_p, info_p->topic, c.loc, path + ".ports");

  // Ports: every binding names a declared port; every required port is bound.
  std::vector<std::string> port_names;
  for (const auto& p : slot.inputs) port_names.push_back(p->info().name);
  for (const auto& p : slot.outputs) port_names.push_back(p->info().name);
  for (const PortBinding& b : c.ports) {
    detail::PortInfo* info_p = nullptr;
    for (auto& p : slot.inputs)
      if (p->info().name == b.port) info_p = &p->info();
    for (auto& p : slot.outputs)
      if (p->info().name == b.port) info_p = &p->info();
    if (info_p == nullptr) {
      d.add(b.loc, path + ".ports." + b.port,
            port_names.empty() ? "no ports (" + c.type + " has none)"
                               : "a port of " + c.type + " (" + join(port_names) + ")",
            "the unknown port '" + b.port + "'");
      continue;
    }
    if (b.topic.empty()) continue;
    info_p->topic = b.topic;
    info_p->require_peer = b.required;
    if (b.max_age_s) {
      if (info_p->is_input) {
        info_p->max_age_s = *b.max_age_s;
      } else {
        d.add(b.loc, path + ".ports." + b.port, "max_age_s on input ports only",
              "max_age_s on the output '" + b.port + "'");
      }
    }
    register_topic(info_p, b.topic, b.loc, path + ".ports." + b.port);
  }
}

void AssemblyBuilder::bind_control_topic(const ComponentConfig& c, detail::ComponentSlot& slot) {
  const std::string path = "components." + c.name;
  // The deployment's control topic: a framework-owned queue input per component, read by the
  // executor before the component's tasks (docs/architecture.md, "Starting and stopping").
  if (!cfg.control_topic.empty()) {
    add_control_port(slot, cfg.control_topic);
    auto [it, inserted] = topic_types.emplace(
        cfg.control_topic, FirstBinding{TypeSupport<msg::GroundCommand>::kName, "control_topic", cfg.control_loc});
    if (!inserted && it->second.type != TypeSupport<msg::GroundCommand>::kName) {
      d.add(cfg.control_loc, "control_topic",
            "a topic of type " + std::string(TypeSupport<msg::GroundCommand>::kName),
            cfg.control_topic + " of type " + it->second.type + " (as bound by " + it->second.who + ")");
    } else {
      TopicInfo& t = topics[cfg.control_topic];
      t.name = cfg.control_topic;
      t.type_name = TypeSupport<msg::GroundCommand>::kName;
      t.readers.emplace_back(c.name, "_control");
      if (std::find(t.processes.begin(), t.processes.end(), slot.process) == t.processes.end()) {
        t.processes.push_back(slot.process);
        std::sort(t.processes.begin(), t.processes.end());
      }
    }
  } else if (!c.enabled) {
    d.add(c.enabled_loc, path + ".enabled",
          "a control_topic in the deployment (how else would the component be started?)",
          "enabled: false without one");
  }
}

/// Every required port is bound.
void AssemblyBuilder::check_required_ports(const ComponentConfig& c,
                                           const detail::ComponentSlot& slot) {
  const std::string path = "components." + c.name;
  for (const auto& p : slot.inputs) {
    if (p->info().required && p->info().topic.empty())
      d.add(c.loc, path + ".ports." + p->info().name,
            "a topic for the required input '" + p->info().name + "' (" + p->info().type_name +
                ")",
            "no binding");
  }
  for (const auto& p : slot.outputs) {
    if (p->info().required && p->info().topic.empty())
      d.add(c.loc, path + ".ports." + p->info().name,
            "a topic for the output '" + p->info().name + "' (" + p->info().type_name + ")",
            "no binding");
  }
}

void AssemblyBuilder::set_task_rates(const ComponentConfig& c, detail::ComponentSlot& slot) {
  const std::string path = "components." + c.name;
  // Tasks: rates from the descriptor (or the declared default), dividing the tick rate.
  std::vector<std::string> task_names;
  for (const auto& t : slot.tasks) task_names.push_back(t->name);
  for (const TaskConfig& tc : c.tasks) {
    auto it = std::find_if(slot.tasks.begin(), slot.tasks.end(),
                           [&](const auto& t) { return t->name == tc.name; });
    if (it == slot.tasks.end()) {
      d.add(tc.loc, path + ".tasks." + tc.name,
            task_names.empty() ? "no tasks (" + c.type + " has none)"
                               : "a task of " + c.type + " (" + join(task_names) + ")",
            "the unknown task '" + tc.name + "'");
      continue;
    }
    if ((*it)->kind == detail::TaskKind::kMessage) {
      d.add(tc.loc, path + ".tasks." + tc.name,
            "no rate (the task runs when its input '" + (*it)->trigger->info().name +
                "' receives a sample)",
            "rate_hz " + fmt(tc.rate_hz));
      continue;
    }
    (*it)->rate_hz = tc.rate_hz;
  }
  for (auto& t : slot.tasks) {
    if (t->kind != detail::TaskKind::kPeriodic) continue;
    if (t->rate_hz == 0) t->rate_hz = t->default_rate_hz;
    const std::string tpath = path + ".tasks." + t->name + ".rate_hz";
    SourceLoc where = c.loc;
    for (const TaskConfig& tc : c.tasks)
      if (tc.name == t->name) where = tc.loc;
    if (t->rate_hz <= 0) {
      d.add(where, tpath, "a rate for the periodic task '" + t->name + "'", "none");
      continue;
    }
    const double div = cfg.clock.tick_hz / t->rate_hz;
    const double rounded = std::round(div);
    if (rounded < 1 || std::abs(div - rounded) > 1e-9 * div) {
      d.add(where, tpath,
            "a rate that divides clock.tick_hz " + fmt(cfg.clock.tick_hz) +
                " (tick_hz / n for a whole n >= 1)",
            fmt(t->rate_hz));
      continue;
    }
    t->divisor = static_cast<std::uint64_t>(rounded);
    t->period_ns = static_cast<TimeNs>(t->divisor * tick_period_ns);
  }
}

/// The serialized inputs asked for by topic glob, now that every component has declared its
/// ports: one per matching topic that another component writes.
void AssemblyBuilder::resolve_globs() {
  for (const GlobRequest& g : glob_requests) {
    // The framework's health topic, written by every process, is there to be matched too.
    const bool wants_health = std::any_of(g.globs.begin(), g.globs.end(), [](const std::string& pat) {
      return fnmatch(pat.c_str(), "/ocp/health", 0) == 0;
    });
    if (wants_health && topics.find("/ocp/health") == topics.end()) {
      TopicInfo& h = topics["/ocp/health"];
      h.name = "/ocp/health";
      h.type_name = "ocp::msg::Health";
    }
    for (auto& [name, t] : topics) {
      auto any_glob = [&](const std::vector<std::string>& globs) {
        return std::any_of(globs.begin(), globs.end(), [&](const std::string& pat) {
          return fnmatch(pat.c_str(), name.c_str(), 0) == 0;
        });
      };
      const bool matched = any_glob(g.globs) && !any_glob(g.options.exclude);
      const bool other_writer = name == "/ocp/health" ||
                                std::any_of(t.writers.begin(), t.writers.end(),
                                            [&](const auto& w) { return w.first != g.component; });
      if (!matched || !other_writer) continue;
      t.readers.emplace_back(g.component, name);
      if (std::find(t.processes.begin(), t.processes.end(), g.process) == t.processes.end()) {
        t.processes.push_back(g.process);
        std::sort(t.processes.begin(), t.processes.end());
      }
      if (g.slot == nullptr) continue;
      detail::PortInfo info{name, t.type_name, true, false, InputPolicy::kQueue,
                            std::numeric_limits<double>::infinity(), g.options.depth,
                            g.options.description, name};
      auto port = std::make_unique<detail::SerializedInputPort>(std::move(info), &g.slot->clock);
      g.slot->serialized_inputs.push_back(port.get());
      g.slot->inputs.push_back(std::move(port));
    }
  }
}

}  // namespace

Instance describe_instance(const std::string& type, Diagnostics& diags) {
  Instance inst;
  const ComponentTypeInfo* info = ComponentRegistry::instance().find(type);
  if (info == nullptr) return inst;
  inst.slot = std::make_unique<detail::ComponentSlot>();
  inst.slot->name = "describe";
  inst.slot->type = type;
  inst.slot->logger = component_logger("describe");
  inst.slot->diagnostics = &diags;
  inst.slot->params = ConfigNode::map(SourceLoc{});
  ComponentContext ctx(*inst.slot);
  inst.component = info->factory(ctx);
  return inst;
}

std::unique_ptr<Assembly> Assembly::build(const DeploymentConfig& cfg, Diagnostics& d,
                                          const std::string& process) {
  auto a = std::unique_ptr<Assembly>(new Assembly());
  a->cfg_ = cfg;
  const double ticks = 1e9 / cfg.clock.tick_hz;
  a->tick_period_ns_ = static_cast<std::uint64_t>(std::llround(ticks));
  if (std::abs(ticks - static_cast<double>(a->tick_period_ns_)) > 1e-6 * ticks) {
    d.add(SourceLoc{}, "clock.tick_hz", "a rate whose period is a whole number of ns",
          fmt(cfg.clock.tick_hz));
  }
  AssemblyBuilder b(cfg, d, process, a->topics_, a->tick_period_ns_);
  for (const ComponentConfig& c : cfg.components) {
    Instance inst;
    if (!b.build_instance(c, inst)) continue;
    if (process.empty() || inst.slot->process == process) a->instances_.push_back(std::move(inst));
  }
  b.resolve_globs();
  const double hdiv = cfg.clock.tick_hz / cfg.health_rate_hz;
  if (std::round(hdiv) < 1 || std::abs(hdiv - std::round(hdiv)) > 1e-9 * hdiv) {
    const ConfigNode* h = cfg.tree.is_map() ? cfg.tree.find("health") : nullptr;
    const ConfigNode* r = h && h->is_map() ? h->find("rate_hz") : nullptr;
    d.add(r ? r->loc() : SourceLoc{}, "health.rate_hz",
          "a rate that divides clock.tick_hz " + fmt(cfg.clock.tick_hz), fmt(cfg.health_rate_hz));
  }
  if (!d.empty()) return nullptr;
  return a;
}

}  // namespace ocp
