// Descriptor loading and validation. Every check runs before anything starts; every problem is
// reported with the file:line:column of the text that causes it.
#include <ocp/deployment.hpp>
#include <ocp/msg/ground_traits.hpp>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fnmatch.h>
#include <limits>
#include <regex>
#include <set>

namespace ocp {

namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kTopKeys = {"deployment", "description", "extends", "domain",
                                           "seed",       "clock",       "stop",    "health",
                                           "dds",        "processes",   "components",
                                           "control_topic", "record"};

std::string join(const std::vector<std::string>& v, const std::string& sep = ", ") {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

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

/// Reports keys of `map` not in `allowed`.
void check_keys(const ConfigNode& map, const std::string& path,
                const std::vector<std::string>& allowed, Diagnostics& d) {
  for (const auto& e : map.entries()) {
    if (std::find(allowed.begin(), allowed.end(), e.key) == allowed.end()) {
      d.add(e.key_loc, path.empty() ? e.key : path + "." + e.key,
            "one of the keys " + join(allowed), "the unknown key '" + e.key + "'");
    }
  }
}

bool expect_map(const ConfigNode& n, const std::string& key, Diagnostics& d) {
  if (n.is_map()) return true;
  d.add(n.loc(), key, "a map", n.describe());
  return false;
}

std::optional<double> get_number(const ConfigNode& n, const std::string& key, Diagnostics& d) {
  try {
    return detail::convert_param<double>(n, key, ParamSpec<double>{});
  } catch (const ConfigError& e) {
    d.add(e.diagnostic());
    return std::nullopt;
  }
}

std::optional<double> get_positive(const ConfigNode& n, const std::string& key, Diagnostics& d) {
  auto v = get_number(n, key, d);
  if (v && !(*v > 0)) {
    d.add(n.loc(), key, "a positive number", n.describe());
    return std::nullopt;
  }
  return v;
}

std::optional<std::string> get_string(const ConfigNode& n, const std::string& key, Diagnostics& d) {
  if (!n.is_scalar() || n.text().empty()) {
    d.add(n.loc(), key, "a string", n.describe());
    return std::nullopt;
  }
  return n.text();
}

bool valid_name(const std::string& s) {
  static const std::regex re("[a-z][a-z0-9_]*");
  return std::regex_match(s, re);
}

bool valid_topic(const std::string& s) {
  static const std::regex re("(/[A-Za-z0-9_]+)+");
  return std::regex_match(s, re);
}

ConfigNode load_tree(const fs::path& path, const std::string& shown, std::vector<std::string>& chain,
                     Diagnostics& d) {
  const std::string canon = fs::weakly_canonical(path).string();
  if (std::find(chain.begin(), chain.end(), canon) != chain.end()) {
    d.add(SourceLoc{std::make_shared<const std::string>(shown), 0, 0}, "extends",
          "a chain of descriptors without cycles", "a cycle through " + shown);
    return ConfigNode();
  }
  ConfigNode tree;
  try {
    tree = parse_yaml_file(shown);
  } catch (const ConfigError& e) {
    d.add(e.diagnostic());
    return ConfigNode();
  }
  if (!tree.is_map()) {
    d.add(tree.loc(), "", "a descriptor (a map with the key 'deployment')", tree.describe());
    return ConfigNode();
  }
  const ConfigNode::Entry* ext = tree.find_entry("extends");
  if (ext == nullptr) return tree;
  if (!ext->value.is_scalar()) {
    d.add(ext->value.loc(), "extends", "the path of a base descriptor", ext->value.describe());
    return tree;
  }
  const fs::path base_path = path.parent_path() / ext->value.text();
  std::string base_shown = base_path.lexically_normal().string();
  if (!fs::exists(base_path)) {
    d.add(ext->value.loc(), "extends", "the path of a base descriptor (relative to this file)",
          "'" + ext->value.text() + "', which does not exist");
    return tree;
  }
  chain.push_back(canon);
  ConfigNode base = load_tree(base_path, base_shown, chain, d);
  chain.pop_back();
  if (!base.is_map()) return tree;
  ConfigNode own = tree;
  own.erase("extends");
  base.merge(own);
  return base;
}

}  // namespace

ConfigNode load_descriptor_tree(const std::string& path, const std::vector<std::string>& sets,
                                Diagnostics& d) {
  std::vector<std::string> chain;
  ConfigNode tree = load_tree(fs::path(path), path, chain, d);
  if (!tree.is_map()) return tree;
  for (const std::string& s : sets) {
    const std::string origin = "--set " + s;
    const SourceLoc loc{std::make_shared<const std::string>(origin), 0, 0};
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) {
      d.add(loc, "", "--set path=value", "no '=' or no path");
      continue;
    }
    std::string dotted = s.substr(0, eq);
    const std::string value = s.substr(eq + 1);
    const std::string first = dotted.substr(0, dotted.find('.'));
    if (std::find(kTopKeys.begin(), kTopKeys.end(), first) == kTopKeys.end())
      dotted = "components." + dotted;
    ConfigNode v;
    try {
      v = parse_yaml_text(value, origin);
    } catch (const ConfigError& e) {
      d.add(e.diagnostic());
      continue;
    }
    // Build {a: {b: {c: value}}} and merge it, so that maps are merged, not replaced.
    std::vector<std::string> parts;
    for (std::size_t start = 0;;) {
      const auto dot = dotted.find('.', start);
      parts.push_back(dotted.substr(start, dot == std::string::npos ? dot : dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    v.relocate(loc);
    ConfigNode nested = v;
    for (auto it = parts.rbegin(); it != parts.rend(); ++it) {
      ConfigNode m = ConfigNode::map(loc);
      m.set(*it, loc, nested);
      nested = m;
    }
    tree.merge(nested);
  }
  return tree;
}

DeploymentConfig parse_deployment(const ConfigNode& tree, const std::string& file, Diagnostics& d) {
  DeploymentConfig cfg;
  cfg.file = file;
  cfg.tree = tree;
  if (!tree.is_map()) return cfg;
  check_keys(tree, "", kTopKeys, d);

  if (const auto* n = tree.find("deployment")) {
    if (auto s = get_string(*n, "deployment", d)) {
      if (!valid_name(*s))
        d.add(n->loc(), "deployment", "a lower_snake_case name", n->describe());
      cfg.name = *s;
    }
  } else {
    d.add(tree.loc(), "deployment", "the deployment's name (key 'deployment')", "nothing");
  }
  if (const auto* n = tree.find("description")) cfg.description = n->text();
  if (const auto* n = tree.find("domain")) {
    try {
      cfg.domain = static_cast<int>(detail::convert_param<std::int64_t>(
          *n, "domain", ParamSpec<std::int64_t>{.min = 0.0, .max = 232.0}));
    } catch (const ConfigError& e) {
      d.add(e.diagnostic());
    }
  }
  if (const auto* n = tree.find("seed")) {
    try {
      cfg.seed = static_cast<std::uint64_t>(
          detail::convert_param<std::int64_t>(*n, "seed", ParamSpec<std::int64_t>{.min = 0.0}));
    } catch (const ConfigError& e) {
      d.add(e.diagnostic());
    }
  }
  if (const auto* n = tree.find("clock"); n && expect_map(*n, "clock", d)) {
    check_keys(*n, "clock", {"mode", "tick_hz", "speed"}, d);
    if (const auto* m = n->find("mode")) {
      if (m->is_scalar() && m->text() == "lockstep") {
        cfg.clock.mode = ClockConfig::Mode::kLockstep;
      } else if (m->is_scalar() && m->text() == "realtime") {
        cfg.clock.mode = ClockConfig::Mode::kRealtime;
      } else {
        d.add(m->loc(), "clock.mode", "lockstep or realtime", m->describe());
      }
    }
    if (const auto* t = n->find("tick_hz")) {
      if (auto v = get_positive(*t, "clock.tick_hz", d)) cfg.clock.tick_hz = *v;
    }
    if (const auto* s = n->find("speed")) {
      if (s->is_scalar() && s->text() == "max") {
        cfg.clock.speed = 0;
        if (cfg.clock.mode == ClockConfig::Mode::kRealtime)
          d.add(s->loc(), "clock.speed", "a positive real-time factor (realtime mode paces the wall clock)",
                s->describe());
      } else {
        auto v = get_number(*s, "clock.speed", d);
        if (v && *v > 0) {
          cfg.clock.speed = *v;
        } else if (v) {
          d.add(s->loc(), "clock.speed", "max or a positive real-time factor", s->describe());
        }
      }
    }
  }
  if (const auto* n = tree.find("stop"); n && expect_map(*n, "stop", d)) {
    check_keys(*n, "stop", {"after_s"}, d);
    if (const auto* a = n->find("after_s")) {
      if (auto v = get_positive(*a, "stop.after_s", d)) cfg.stop.after_s = *v;
    }
  }
  if (const auto* n = tree.find("health"); n && expect_map(*n, "health", d)) {
    check_keys(*n, "health", {"rate_hz"}, d);
    if (const auto* r = n->find("rate_hz")) {
      if (auto v = get_positive(*r, "health.rate_hz", d)) cfg.health_rate_hz = *v;
    }
  }

  if (const auto* n = tree.find("dds"); n && expect_map(*n, "dds", d)) {
    check_keys(*n, "dds", {"transport", "interfaces", "initial_peers", "discovery_server", "match_timeout_s"}, d);
    try {
      if (const auto* v = n->find("transport"))
        cfg.dds.transport = detail::convert_param<std::string>(
            *v, "dds.transport", ParamSpec<std::string>{.choices = {"shm", "udp", "both"}});
      if (const auto* v = n->find("interfaces"))
        cfg.dds.interfaces = detail::convert_param<std::vector<std::string>>(*v, "dds.interfaces", {});
      if (const auto* v = n->find("initial_peers"))
        cfg.dds.initial_peers = detail::convert_param<std::vector<std::string>>(*v, "dds.initial_peers", {});
      if (const auto* v = n->find("discovery_server")) {
        cfg.dds.discovery_server = detail::convert_param<std::string>(*v, "dds.discovery_server", {});
        static const std::regex re("[0-9]+\\.[0-9]+\\.[0-9]+\\.[0-9]+(:[0-9]+)?");
        if (!std::regex_match(cfg.dds.discovery_server, re))
          d.add(v->loc(), "dds.discovery_server", "an IPv4 address with an optional port (10.0.0.2:11811)", v->describe());
      }
      if (const auto* v = n->find("match_timeout_s"))
        cfg.dds.match_timeout_s = detail::convert_param<double>(*v, "dds.match_timeout_s", {.min = 0.001});
    } catch (const ConfigError& e) {
      d.add(e.diagnostic());
    }
    static const std::regex addr("[0-9]+\\.[0-9]+\\.[0-9]+\\.[0-9]+(:[0-9]+)?");
    for (const char* key : {"interfaces", "initial_peers"}) {
      const ConfigNode* v = n->find(key);
      if (v == nullptr || !v->is_sequence()) continue;
      for (const auto& item : v->items())
        if (!std::regex_match(item.text(), addr))
          d.add(item.loc(), std::string("dds.") + key, "an IPv4 address (127.0.0.1)", item.describe());
    }
  }

  if (const auto* n = tree.find("control_topic")) {
    if (!n->is_scalar() || !valid_topic(n->text()))
      d.add(n->loc(), "control_topic", "a topic name like /ground/commands", n->describe());
    else
      cfg.control_topic = n->text();
    cfg.control_loc = n->loc();
  }

  const ConfigNode* comps = tree.find("components");
  if (comps == nullptr) {
    d.add(tree.loc(), "components", "a map of component instances", "nothing");
  } else if (expect_map(*comps, "components", d)) {
    if (comps->entries().empty())
      d.add(comps->loc(), "components", "at least one component", "an empty map");
    for (const auto& e : comps->entries()) {
      const std::string path = "components." + e.key;
      ComponentConfig c;
      c.name = e.key;
      c.loc = e.key_loc;
      if (!valid_name(e.key))
        d.add(e.key_loc, path, "a lower_snake_case instance name", "'" + e.key + "'");
      if (!expect_map(e.value, path, d)) continue;
      check_keys(e.value, path, {"type", "enabled", "tasks", "params", "ports"}, d);
      if (const auto* en = e.value.find("enabled")) {
        try {
          c.enabled = detail::convert_param<bool>(*en, path + ".enabled", {});
        } catch (const ConfigError& err) {
          d.add(err.diagnostic());
        }
        c.enabled_loc = en->loc();
      }
      if (const auto* t = e.value.find("type")) {
        if (auto s = get_string(*t, path + ".type", d)) c.type = *s;
        c.type_loc = t->loc();
      } else {
        d.add(e.key_loc, path + ".type", "the component type (key 'type')", "nothing");
      }
      if (const auto* ts = e.value.find("tasks"); ts && expect_map(*ts, path + ".tasks", d)) {
        for (const auto& te : ts->entries()) {
          const std::string tpath = path + ".tasks." + te.key;
          TaskConfig tc;
          tc.name = te.key;
          tc.loc = te.key_loc;
          if (expect_map(te.value, tpath, d)) {
            check_keys(te.value, tpath, {"rate_hz"}, d);
            if (const auto* r = te.value.find("rate_hz")) {
              if (auto v = get_positive(*r, tpath + ".rate_hz", d)) tc.rate_hz = *v;
              tc.loc = r->loc();
            }
          }
          c.tasks.push_back(tc);
        }
      }
      if (const auto* p = e.value.find("params")) {
        if (p->is_map() || p->is_null()) {
          c.params = *p;
          c.params_loc = p->loc();
        } else {
          d.add(p->loc(), path + ".params", "a map", p->describe());
        }
      } else {
        c.params_loc = e.key_loc;
      }
      if (const auto* ps = e.value.find("ports"); ps && expect_map(*ps, path + ".ports", d)) {
        for (const auto& pe : ps->entries()) {
          const std::string ppath = path + ".ports." + pe.key;
          PortBinding b;
          b.port = pe.key;
          b.loc = pe.value.loc();
          const ConfigNode* topic = nullptr;
          if (pe.value.is_scalar()) {
            topic = &pe.value;
          } else if (pe.value.is_map()) {
            check_keys(pe.value, ppath, {"topic", "max_age_s", "required"}, d);
            if (const auto* rq = pe.value.find("required")) {
              try {
                b.required = detail::convert_param<bool>(*rq, ppath + ".required", {});
              } catch (const ConfigError& e) {
                d.add(e.diagnostic());
              }
            }
            topic = pe.value.find("topic");
            if (topic == nullptr) d.add(pe.value.loc(), ppath + ".topic", "a topic", "nothing");
            if (const auto* a = pe.value.find("max_age_s")) {
              if (auto v = get_positive(*a, ppath + ".max_age_s", d)) b.max_age_s = *v;
            }
          } else {
            d.add(pe.value.loc(), ppath, "a topic name or {topic: ..., max_age_s: ...}",
                  pe.value.describe());
          }
          if (topic != nullptr) {
            if (!topic->is_scalar() || !valid_topic(topic->text())) {
              d.add(topic->loc(), ppath, "a topic name like /vehicle/sensors", topic->describe());
            } else {
              b.topic = topic->text();
            }
          }
          c.ports.push_back(b);
        }
      }
      cfg.components.push_back(std::move(c));
    }
  }

  if (const auto* n = tree.find("processes"); n && expect_map(*n, "processes", d)) {
    std::map<std::string, std::string> placed;  // component -> process
    std::map<std::string, SourceLoc> placed_at;
    for (const auto& pe : n->entries()) {
      if (!valid_name(pe.key))
        d.add(pe.key_loc, "processes." + pe.key, "a lower_snake_case process name",
              "'" + pe.key + "'");
      std::vector<std::string> names;
      if (!pe.value.is_sequence()) {
        d.add(pe.value.loc(), "processes." + pe.key, "a list of component names",
              pe.value.describe());
        continue;
      }
      for (const auto& item : pe.value.items()) {
        const std::string& cname = item.text();
        const bool known = std::any_of(cfg.components.begin(), cfg.components.end(),
                                       [&](const ComponentConfig& c) { return c.name == cname; });
        if (!known) {
          d.add(item.loc(), "processes." + pe.key, "the name of a component of this deployment",
                item.describe());
          continue;
        }
        if (auto it = placed.find(cname); it != placed.end()) {
          d.add(item.loc(), "processes." + pe.key,
                "each component in exactly one process",
                "'" + cname + "' placed in '" + it->second + "' too (at " +
                    placed_at[cname].str() + ")");
          continue;
        }
        placed[cname] = pe.key;
        placed_at[cname] = item.loc();
        names.push_back(cname);
      }
      cfg.processes.emplace_back(pe.key, names);
    }
    for (const auto& c : cfg.components) {
      if (placed.count(c.name) == 0)
        d.add(c.loc, "processes", "each component in exactly one process",
              "'" + c.name + "' in none");
    }
  }

  // record: {topics, file, compression, ...}: an ocp.recorder.Recorder instance named "recorder",
  // in its own process ("recorder", or record.process) when the deployment has processes.
  if (const auto* n = tree.find("record"); n && expect_map(*n, "record", d)) {
    check_keys(*n, "record", {"topics", "exclude", "file", "compression", "zstd_level", "chunk_size_kib",
                              "chunk_span_s", "sync", "rate_hz", "process"}, d);
    ComponentConfig c;
    c.name = "recorder";
    c.type = "ocp.recorder.Recorder";
    c.loc = n->loc();
    c.type_loc = n->loc();
    c.params_loc = n->loc();
    c.params = ConfigNode::map(n->loc());
    if (n->find("topics") == nullptr) d.add(n->loc(), "record.topics", "a list of topic globs", "nothing");
    for (const auto& e : n->entries())
      if (e.key != "rate_hz" && e.key != "process") c.params.set(e.key, e.key_loc, e.value);
    if (!n->find("file")) {
      c.params.set("file", n->loc(), ConfigNode::scalar(cfg.name + ".mcap", n->loc(), true));
    }
    TaskConfig tc;
    tc.name = "record";
    tc.loc = n->loc();
    if (const auto* r = n->find("rate_hz")) {
      if (auto v = get_positive(*r, "record.rate_hz", d)) tc.rate_hz = *v;
      tc.loc = r->loc();
    }
    c.tasks.push_back(tc);
    const bool clash = std::any_of(cfg.components.begin(), cfg.components.end(),
                                   [](const ComponentConfig& x) { return x.name == "recorder"; });
    if (clash) {
      d.add(n->loc(), "record", "no component named 'recorder' (record: adds one by that name)",
            "a component 'recorder' in components:");
    } else {
      std::string process = "recorder";
      if (const auto* pn = n->find("process")) {
        if (auto v = get_string(*pn, "record.process", d)) process = *v;
      }
      if (!cfg.processes.empty()) {
        auto it = std::find_if(cfg.processes.begin(), cfg.processes.end(),
                               [&](const auto& p) { return p.first == process; });
        if (it == cfg.processes.end()) cfg.processes.emplace_back(process, std::vector<std::string>{});
        it = std::find_if(cfg.processes.begin(), cfg.processes.end(),
                          [&](const auto& p) { return p.first == process; });
        it->second.push_back(c.name);
      }
      cfg.components.push_back(std::move(c));
    }
  }
  return cfg;
}

namespace {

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

  auto process_of = [&](const std::string& comp) -> std::string {
    for (const auto& [p, names] : cfg.processes)
      if (std::find(names.begin(), names.end(), comp) != names.end()) return p;
    return "main";
  };

  // Topic -> (type, where it was first bound): every binding to a topic must agree on the type.
  struct FirstBinding {
    std::string type;
    std::string who;
    SourceLoc loc;
  };
  std::map<std::string, FirstBinding> topic_types;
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
  std::vector<GlobRequest> glob_requests;
  const std::string descriptor_yaml = cfg.tree.to_yaml();
  // The framework writes health on /ocp/health; components may read it (monitors, ground).
  topic_types.emplace("/ocp/health", FirstBinding{"ocp::msg::Health", "the framework", SourceLoc{}});

  for (const ComponentConfig& c : cfg.components) {
    const std::string path = "components." + c.name;
    const ComponentTypeInfo* info = ComponentRegistry::instance().find(c.type);
    if (info == nullptr) {
      if (!c.type.empty())
        d.add(c.type_loc, path + ".type",
              "a registered component type (" + closest_types(c.type) + "; `ocp list` shows all)",
              "'" + c.type + "'");
      continue;
    }
    Instance inst;
    inst.slot = std::make_unique<detail::ComponentSlot>();
    auto& slot = *inst.slot;
    slot.name = c.name;
    slot.type = c.type;
    slot.process = process_of(c.name);
    slot.params = c.params.is_map() ? c.params : ConfigNode::map(c.params_loc);
    slot.params_loc = c.params_loc;
    slot.seed = mix_seed(cfg.seed, c.name);
    slot.deployment_name = cfg.name;
    slot.deployment_yaml = descriptor_yaml;
    slot.deployment_seed = cfg.seed;
    slot.logger = component_logger(c.name);
    slot.diagnostics = &d;
    for (const TaskConfig& t : c.tasks)
      if (t.rate_hz > 0.0) slot.configured_rates[t.name] = t.rate_hz;
    const std::size_t errors_before = d.size();
    try {
      ComponentContext ctx(slot);
      inst.component = info->factory(ctx);
    } catch (const ConfigError& e) {
      d.add(e.diagnostic());
      continue;
    } catch (const std::exception& e) {
      d.add(c.params_loc, path, "a configuration the component accepts",
            std::string("an error from its constructor: ") + e.what());
      continue;
    }
    (void)errors_before;

    // Parameters nobody asked for.
    std::set<std::string> used(slot.params_used.begin(), slot.params_used.end());
    std::vector<std::string> known(slot.params_used.begin(), slot.params_used.end());
    if (c.params.is_map()) unused_params(c.params, "", c.params_loc, used, c.name, known, d);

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
      TopicInfo& t = a->topics_[topic];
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
    if (slot.wants_globs) {
      glob_requests.push_back(GlobRequest{c.name, slot.process, slot.input_globs, slot.glob_options,
                                          process.empty() || slot.process == process ? &slot : nullptr});
    }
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
        TopicInfo& t = a->topics_[cfg.control_topic];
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
    slot.paused = !c.enabled;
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
      t->period_ns = static_cast<TimeNs>(t->divisor * a->tick_period_ns_);
    }

    if (process.empty() || slot.process == process) a->instances_.push_back(std::move(inst));
  }
  for (const GlobRequest& g : glob_requests) {
    // The framework's health topic, written by every process, is there to be matched too.
    const bool wants_health = std::any_of(g.globs.begin(), g.globs.end(), [](const std::string& pat) {
      return fnmatch(pat.c_str(), "/ocp/health", 0) == 0;
    });
    if (wants_health && a->topics_.find("/ocp/health") == a->topics_.end()) {
      TopicInfo& h = a->topics_["/ocp/health"];
      h.name = "/ocp/health";
      h.type_name = "ocp::msg::Health";
    }
    for (auto& [name, t] : a->topics_) {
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
