// parse_deployment: the descriptor's tree into a DeploymentConfig, one function per top-level
// section, in the order the sections are read. Every problem goes into the Diagnostics with
// where its text is; a section with problems is parsed as far as it goes.
#include "deployment_internal.hpp"
#include "text_checks.hpp"

#include <ocp/deployment.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>

namespace ocp {

namespace deployment_internal {

const std::vector<std::string> kTopKeys = {"deployment", "description", "extends", "domain",
                                           "seed",       "clock",       "stop",    "health",
                                           "dds",        "processes",   "components",
                                           "control_topic", "record", "supervision",
                                           "security"};

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

}  // namespace deployment_internal

using deployment_internal::join;
using deployment_internal::kTopKeys;

namespace {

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
    return detail::convert_param<double>(n, key, ParamSpec<double>{.allow_infinite = true});
  } catch (const ConfigError& e) {
    d.add(e.diagnostic());
    return std::nullopt;
  }
}

std::optional<double> get_positive(const ConfigNode& n, const std::string& key, Diagnostics& d,
                                   bool allow_infinite = false) {
  auto v = get_number(n, key, d);
  if (v && !(*v > 0 && (allow_infinite || std::isfinite(*v)))) {
    d.add(n.loc(), key, "a positive number", n.describe());
    return std::nullopt;
  }
  return v;
}

/// A positive number of at most `max` (e.g. a rate or a duration the executor can count).
std::optional<double> get_positive_at_most(const ConfigNode& n, const std::string& key, double max, const char* expected,
                                           Diagnostics& d) {
  auto v = get_positive(n, key, d);
  if (v && *v > max) {
    d.add(n.loc(), key, expected, n.describe());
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

bool valid_name(const std::string& s) { return detail::is_lower_snake(s); }

bool valid_topic(const std::string& s) { return detail::is_topic_name(s); }

/// /ocp/... is the framework's (its clock: /ocp/clock/tick, /ocp/clock/ack); of it, components
/// may bind /ocp/health only.
bool reserved_topic(const std::string& s) { return s.rfind("/ocp/", 0) == 0 && s != "/ocp/health"; }

/// deployment (the name), description, domain, seed.
void parse_identity(const ConfigNode& tree, DeploymentConfig& cfg, Diagnostics& d) {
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
}

/// clock: {mode, tick_hz, speed, threads}.
void parse_clock(const ConfigNode& tree, DeploymentConfig& cfg, Diagnostics& d) {
  if (const auto* n = tree.find("clock"); n && expect_map(*n, "clock", d)) {
    check_keys(*n, "clock", {"mode", "tick_hz", "speed", "threads"}, d);
    if (const auto* th = n->find("threads")) {
      constexpr const char* kExpected = "auto or a whole number from 1 to 64";
      if (th->is_scalar() && th->text() == "auto") {
        cfg.clock.threads = 0;
      } else {
        std::optional<double> v;
        try {
          if (th->is_scalar()) v = detail::convert_param<double>(*th, "clock.threads", ParamSpec<double>{});
        } catch (const ConfigError&) {
        }
        if (v && *v >= 1 && *v <= 64 && std::floor(*v) == *v) cfg.clock.threads = static_cast<int>(*v);
        else d.add(th->loc(), "clock.threads", kExpected, th->describe());
      }
    }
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
      if (auto v = get_positive_at_most(*t, "clock.tick_hz", 1e6, "a positive number up to 1e6 (Hz)", d)) cfg.clock.tick_hz = *v;
    }
    if (const auto* s = n->find("speed")) {
      if (s->is_scalar() && s->text() == "max") {
        cfg.clock.speed = 0;
        if (cfg.clock.mode == ClockConfig::Mode::kRealtime)
          d.add(s->loc(), "clock.speed", "a positive real-time factor (realtime mode paces the wall clock)",
                s->describe());
      } else {
        auto v = get_number(*s, "clock.speed", d);
        if (v && *v > 0 && std::isfinite(*v)) {
          cfg.clock.speed = *v;
        } else if (v) {
          d.add(s->loc(), "clock.speed", "max or a positive real-time factor", s->describe());
        }
      }
    }
  }
}

/// stop: {after_s}.
void parse_stop(const ConfigNode& tree, DeploymentConfig& cfg, Diagnostics& d) {
  if (const auto* n = tree.find("stop"); n && expect_map(*n, "stop", d)) {
    check_keys(*n, "stop", {"after_s"}, d);
    if (const auto* a = n->find("after_s")) {
      // 1e9 s: a run of about 32 years, far below the tick counter's range at any tick rate.
      if (auto v = get_positive_at_most(*a, "stop.after_s", 1e9, "a positive number up to 1e9 (s)", d)) cfg.stop.after_s = *v;
    }
  }
}

/// health: {rate_hz}.
void parse_health(const ConfigNode& tree, DeploymentConfig& cfg, Diagnostics& d) {
  if (const auto* n = tree.find("health"); n && expect_map(*n, "health", d)) {
    check_keys(*n, "health", {"rate_hz"}, d);
    if (const auto* r = n->find("rate_hz")) {
      if (auto v = get_positive(*r, "health.rate_hz", d)) cfg.health_rate_hz = *v;
    }
  }
}

/// dds: {transport, interfaces, initial_peers, discovery_server, match_timeout_s}.
void parse_dds(const ConfigNode& tree, DeploymentConfig& cfg, Diagnostics& d) {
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
        if (!detail::is_ipv4(cfg.dds.discovery_server, true))
          d.add(v->loc(), "dds.discovery_server", "an IPv4 address with an optional port (10.0.0.2:11811)", v->describe());
      }
      if (const auto* v = n->find("match_timeout_s"))
        cfg.dds.match_timeout_s = detail::convert_param<double>(*v, "dds.match_timeout_s", {.min = 0.001, .max = 3600.0});
    } catch (const ConfigError& e) {
      d.add(e.diagnostic());
    }
    for (const char* key : {"interfaces", "initial_peers"}) {
      const ConfigNode* v = n->find(key);
      if (v == nullptr || !v->is_sequence()) continue;
      for (const auto& item : v->items())
        if (!detail::is_ipv4(item.text(), true))
          d.add(item.loc(), std::string("dds.") + key, "an IPv4 address (127.0.0.1)", item.describe());
    }
  }
}

/// security: {dir, protection}. `dir` is relative to the file that names it.
void parse_security(const ConfigNode& tree, DeploymentConfig& cfg, Diagnostics& d) {
  const auto* n = tree.find("security");
  if (n == nullptr || !expect_map(*n, "security", d)) return;
  check_keys(*n, "security", {"dir", "protection"}, d);
  cfg.security.enabled = true;
  cfg.security.loc = n->loc();
  try {
    const auto* v = n->find("dir");
    if (v == nullptr) {
      d.add(n->loc(), "security.dir", "the directory `ocp security init` writes (certificates and permissions)",
            "nothing");
    } else {
      cfg.security.dir_loc = v->loc();
      const std::string dir = detail::convert_param<std::string>(*v, "security.dir", {});
      std::filesystem::path p(dir);
      if (p.is_relative() && v->loc().file)
        p = std::filesystem::path(*v->loc().file).parent_path() / p;
      cfg.security.dir = p.lexically_normal().string();
      if (dir.empty()) d.add(v->loc(), "security.dir", "a directory name", "an empty string");
    }
    if (const auto* p = n->find("protection"))
      cfg.security.protection = detail::convert_param<std::string>(
          *p, "security.protection", ParamSpec<std::string>{.choices = {"encrypt", "sign", "none"}});
  } catch (const ConfigError& e) {
    d.add(e.diagnostic());
  }
}

/// control_topic: the ground commands' topic.
void parse_control_topic(const ConfigNode& tree, DeploymentConfig& cfg, Diagnostics& d) {
  if (const auto* n = tree.find("control_topic")) {
    if (!n->is_scalar() || !valid_topic(n->text()) || reserved_topic(n->text()))
      d.add(n->loc(), "control_topic", "a topic name like /ground/commands", n->describe());
    else
      cfg.control_topic = n->text();
    cfg.control_loc = n->loc();
  }
}

/// components.<name>.tasks: {<task>: {rate_hz}}.
void parse_tasks(const ConfigEntry& e, const std::string& path, ComponentConfig& c,
                 Diagnostics& d) {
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
}

/// components.<name>.ports: {<port>: topic or {topic, max_age_s, required}}.
void parse_ports(const ConfigEntry& e, const std::string& path, ComponentConfig& c,
                 Diagnostics& d) {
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
          if (auto v = get_positive(*a, ppath + ".max_age_s", d, true)) b.max_age_s = *v;  // .inf: never stale
        }
      } else {
        d.add(pe.value.loc(), ppath, "a topic name or {topic: ..., max_age_s: ...}",
              pe.value.describe());
      }
      if (topic != nullptr) {
        if (!topic->is_scalar() || !valid_topic(topic->text())) {
          d.add(topic->loc(), ppath, "a topic name like /vehicle/sensors", topic->describe());
        } else if (reserved_topic(topic->text())) {
          d.add(topic->loc(), ppath, "a topic outside /ocp/ (the framework's; of it only /ocp/health may be bound)",
                topic->describe());
        } else {
          b.topic = topic->text();
        }
      }
      c.ports.push_back(b);
    }
  }
}

/// One entry of components: {type, enabled, tasks, params, ports}; nothing if it is no map.
std::optional<ComponentConfig> parse_component(const ConfigEntry& e, Diagnostics& d) {
  const std::string path = "components." + e.key;
  ComponentConfig c;
  c.name = e.key;
  c.loc = e.key_loc;
  if (!valid_name(e.key))
    d.add(e.key_loc, path, "a lower_snake_case instance name", "'" + e.key + "'");
  if (!expect_map(e.value, path, d)) return std::nullopt;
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
  parse_tasks(e, path, c, d);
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
  parse_ports(e, path, c, d);
  return c;
}

/// components: the component instances.
void parse_components(const ConfigNode& tree, DeploymentConfig& cfg, Diagnostics& d) {
  const ConfigNode* comps = tree.find("components");
  if (comps == nullptr) {
    d.add(tree.loc(), "components", "a map of component instances", "nothing");
  } else if (expect_map(*comps, "components", d)) {
    if (comps->entries().empty())
      d.add(comps->loc(), "components", "at least one component", "an empty map");
    for (const auto& e : comps->entries()) {
      if (auto c = parse_component(e, d)) cfg.components.push_back(std::move(*c));
    }
  }
}

/// supervision: {optional: [process, ...]}: real time only, each a process of processes:.
void parse_supervision(const ConfigNode& tree, DeploymentConfig& cfg, Diagnostics& d) {
  const auto* n = tree.find("supervision");
  if (n == nullptr || !expect_map(*n, "supervision", d)) return;
  check_keys(*n, "supervision", {"optional", "stall_report_s", "stall_fail_s"}, d);
  if (const auto* v = n->find("stall_report_s"))
    if (auto x = get_positive_at_most(*v, "supervision.stall_report_s", 3600.0, "a positive number up to 3600 (s)", d)) cfg.stall_report_s = *x;
  if (const auto* v = n->find("stall_fail_s"))
    if (auto x = get_positive_at_most(*v, "supervision.stall_fail_s", 86400.0, "a positive number up to 86400 (s)", d)) cfg.stall_fail_s = *x;
  if (cfg.stall_fail_s < cfg.stall_report_s)
    d.add(n->loc(), "supervision.stall_fail_s", "at least stall_report_s (" + std::to_string(cfg.stall_report_s) + ")",
          std::to_string(cfg.stall_fail_s));
  const auto* o = n->find("optional");
  if (o == nullptr) return;
  if (!o->is_sequence()) {
    d.add(o->loc(), "supervision.optional", "a list of process names", o->describe());
    return;
  }
  for (const auto& item : o->items()) {
    const bool known = std::any_of(cfg.processes.begin(), cfg.processes.end(),
                                   [&](const auto& p) { return item.is_scalar() && p.first == item.text(); });
    if (!known) {
      d.add(item.loc(), "supervision.optional", "the name of a process of processes:", item.describe());
    } else if (cfg.clock.mode != ClockConfig::Mode::kRealtime) {
      d.add(item.loc(), "supervision.optional",
            "clock.mode: realtime (in lockstep every tick needs every process)", "clock.mode: lockstep");
    } else if (std::find(cfg.optional_processes.begin(), cfg.optional_processes.end(), item.text()) != cfg.optional_processes.end()) {
      d.add(item.loc(), "supervision.optional", "each process once", item.describe());
    } else {
      cfg.optional_processes.push_back(item.text());
    }
  }
}

/// processes: {<process>: [component, ...]}, each component in exactly one.
void parse_processes(const ConfigNode& tree, DeploymentConfig& cfg, Diagnostics& d) {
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
}

// record: {topics, file, compression, ...}: an ocp.recorder.Recorder instance named "recorder",
// in its own process ("recorder", or record.process) when the deployment has processes.
void parse_record(const ConfigNode& tree, DeploymentConfig& cfg, Diagnostics& d) {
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
}

}  // namespace

DeploymentConfig parse_deployment(const ConfigNode& tree, const std::string& file, Diagnostics& d) {
  DeploymentConfig cfg;
  cfg.file = file;
  cfg.tree = tree;
  if (!tree.is_map()) return cfg;
  check_keys(tree, "", kTopKeys, d);
  parse_identity(tree, cfg, d);
  parse_clock(tree, cfg, d);
  parse_stop(tree, cfg, d);
  parse_health(tree, cfg, d);
  parse_dds(tree, cfg, d);
  parse_security(tree, cfg, d);
  parse_control_topic(tree, cfg, d);
  parse_components(tree, cfg, d);
  parse_processes(tree, cfg, d);
  parse_supervision(tree, cfg, d);
  parse_record(tree, cfg, d);
  return cfg;
}

}  // namespace ocp
