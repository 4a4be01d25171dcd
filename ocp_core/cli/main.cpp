// The `ocp` command line: launch, validate, security init, list, describe, topics, echo, record,
// replay, compare.
#include "campaign.hpp"

#include <ocp/container.hpp>
#include <ocp/deployment.hpp>
#include <ocp/introspect.hpp>
#include <ocp/launcher.hpp>
#include <ocp/mcap.hpp>
#include <ocp/mcap_compare.hpp>
#include <ocp/security.hpp>
#include <ocp/type_registry.hpp>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cinttypes>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>

namespace {

std::atomic<bool> g_interrupted{false};

void on_signal(int) { g_interrupted = true; }

constexpr int kExitConfig = 2;

struct LoadArgs {
  std::string file;
  std::vector<std::string> sets;
  int domain = -1;
};

void add_load_args(CLI::App* cmd, LoadArgs& a) {
  cmd->add_option("file", a.file, "deployment descriptor (YAML)")->required();
  cmd->add_option("--set", a.sets,
                  "override a value: comp.params.key=value, or a top-level path like "
                  "clock.tick_hz=200 (repeatable)");
  cmd->add_option("--domain", a.domain, "DDS domain id (overrides domain:)")
      ->check(CLI::Range(0, 232));
}

/// Loads and validates; prints every problem and returns nullptr on any.
std::unique_ptr<ocp::Assembly> load(const LoadArgs& a, ocp::DeploymentConfig* out_cfg = nullptr,
                                    bool check_security_files = true) {
  ocp::Diagnostics diags;
  ocp::ConfigNode tree = ocp::load_descriptor_tree(a.file, a.sets, diags);
  std::unique_ptr<ocp::Assembly> assembly;
  if (diags.empty()) {
    ocp::DeploymentConfig cfg = ocp::parse_deployment(tree, a.file, diags);
    if (a.domain >= 0) cfg.domain = a.domain;
    if (diags.empty()) assembly = ocp::Assembly::build(cfg, diags);
    if (assembly && check_security_files) ocp::check_security(*assembly, diags);
    if (out_cfg) *out_cfg = cfg;
  }
  if (!diags.empty()) {
    std::fputs(diags.str().c_str(), stderr);
    std::fprintf(stderr, "%zu error%s in %s; nothing was started\n", diags.size(),
                 diags.size() == 1 ? "" : "s", a.file.c_str());
    return nullptr;
  }
  // Legal but suspicious: an input that will never receive anything in this deployment.
  for (const auto& [name, t] : assembly->topics()) {
    if (t.writers.empty() && name != "/ocp/health") {
      std::string who;
      for (const auto& [c, p] : t.readers) who += (who.empty() ? "" : ", ") + c + "." + p;
      std::fprintf(stderr, "%s: warning: nothing in this deployment writes %s (read by %s)\n",
                   a.file.c_str(), name.c_str(), who.c_str());
    }
  }
  return assembly;
}

/// `ocp security init`: the CA, identities, governance and permissions of a deployment.
int cmd_security_init(const LoadArgs& a, ocp::SecurityInitOptions so) {
  ocp::DeploymentConfig cfg;
  auto assembly = load(a, &cfg, false);
  if (!assembly) return kExitConfig;
  if (so.dir.empty()) {
    if (!cfg.security.enabled) {
      std::fprintf(stderr, "%s: error: security: expected a section `security: {dir: DIR}` (or --out DIR), found none\n",
                   a.file.c_str());
      return kExitConfig;
    }
    so.dir = cfg.security.dir;
  }
  try {
    std::fputs(ocp::security_init(*assembly, so).c_str(), stdout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: security init: %s\n", a.file.c_str(), e.what());
    return 1;
  }
  std::printf("%s: security files in %s\n", a.file.c_str(), so.dir.c_str());
  if (!cfg.security.enabled)
    std::printf("add to the descriptor:\nsecurity: {dir: %s}\n", so.dir.c_str());
  return 0;
}

int cmd_validate(const LoadArgs& a, bool print) {
  auto assembly = load(a);
  if (!assembly) return kExitConfig;
  const auto& cfg = assembly->config();
  if (print) std::fputs(cfg.tree.to_yaml().c_str(), stdout);
  std::printf("%s: deployment %s is valid: %zu components, %zu topics, tick %g Hz\n",
              a.file.c_str(), cfg.name.c_str(), assembly->instances().size(),
              assembly->topics().size(), cfg.clock.tick_hz);
  return 0;
}

std::string self_exe() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "ocp";
  buf[n] = 0;
  return buf;
}

/// Runs the components placed in one process as a follower of the launcher's clock.
int cmd_container(const LoadArgs& a, const std::string& process, const std::string& run_id,
                  int participant_id, const std::string& trace, const std::string& out,
                  double match_timeout, bool quiet) {
  ocp::DeploymentConfig cfg;
  {
    // Validate the whole deployment, keep only this process's components.
    auto all = load(a, &cfg);
    if (!all) return kExitConfig;
  }
  const bool known = std::any_of(cfg.processes.begin(), cfg.processes.end(),
                                 [&](const auto& p) { return p.first == process; });
  if (!known) {
    std::fprintf(stderr, "%s: error: --process %s: expected a process of processes:, found none by that name\n",
                 a.file.c_str(), process.c_str());
    return kExitConfig;
  }
  ocp::Diagnostics diags;
  auto assembly = ocp::Assembly::build(cfg, diags, process);
  if (!assembly) {
    std::fputs(diags.str().c_str(), stderr);
    return kExitConfig;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  ocp::RunOptions opts;
  opts.process = process;
  opts.run_id = run_id;
  opts.participant_id = participant_id;
  opts.trace_path = trace;
  opts.output_dir = out;
  opts.distributed = true;
  opts.match_timeout_s = match_timeout > 0 ? match_timeout : cfg.dds.match_timeout_s;
  opts.interrupted = &g_interrupted;
  ocp::Container container(*assembly, opts);
  ocp::RunSummary sum;
  try {
    container.connect();
    sum = container.run_follower();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  if (!quiet) std::fputs(container.health_table().c_str(), stdout);
  for (const auto& w : sum.warnings) std::printf("health warning: %s\n", w.c_str());
  std::fflush(stdout);
  return sum.failed ? 1 : 0;
}

/// --foxglove PORT: an ocp.io.Foxglove instance `foxglove` added by --set, placed in the first
/// process when the descriptor has processes:. False (with the reason printed) when the
/// descriptor already has a component of that name.
bool add_foxglove(LoadArgs& a, int port) {
  ocp::Diagnostics d;
  const ocp::ConfigNode tree = ocp::load_descriptor_tree(a.file, a.sets, d);
  const ocp::DeploymentConfig cfg = d.empty() ? ocp::parse_deployment(tree, a.file, d) : ocp::DeploymentConfig{};
  if (!d.empty()) return true;  // the load proper reports it
  for (const auto& c : cfg.components)
    if (c.name == "foxglove") {
      std::fprintf(stderr, "--foxglove: the deployment already has a component named foxglove; add ocp.io.Foxglove under "
                           "another name with --set instead\n");
      return false;
    }
  a.sets.push_back("components.foxglove={type: ocp.io.Foxglove, params: {port: " + std::to_string(port) + "}}");
  if (!cfg.processes.empty()) {
    std::string list;
    for (const auto& n : cfg.processes.front().second) list += n + ", ";
    a.sets.push_back("processes." + cfg.processes.front().first + "=[" + list + "foxglove]");
  }
  return true;
}

int cmd_launch(const LoadArgs& a, const std::string& trace, const std::string& out,
               double stop_after, bool quiet, bool single_process, double match_timeout) {
  if (!out.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec) {
      std::fprintf(stderr, "error: --out %s: cannot create the directory: %s\n", out.c_str(),
                   ec.message().c_str());
      return kExitConfig;
    }
  }
  auto assembly = load(a);
  if (!assembly) return kExitConfig;
  const auto& cfg = assembly->config();
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (!cfg.processes.empty() && !single_process) {
    ocp::LaunchOptions lo;
    lo.exe = self_exe();
    lo.file = a.file;
    lo.sets = a.sets;
    lo.domain = a.domain;
    lo.trace_path = trace;
    lo.output_dir = out;
    lo.stop_after_s = stop_after;
    lo.quiet = quiet;
    lo.progress = isatty(STDERR_FILENO) && !quiet;
    lo.match_timeout_s = match_timeout > 0 ? match_timeout : cfg.dds.match_timeout_s;
    lo.interrupted = &g_interrupted;
    return ocp::launch_distributed(cfg, lo);
  }

  ocp::RunOptions opts;
  opts.trace_path = trace;
  opts.output_dir = out;
  opts.stop_after_s = stop_after;
  opts.interrupted = &g_interrupted;
  opts.match_timeout_s = match_timeout > 0 ? match_timeout : cfg.dds.match_timeout_s;
  std::random_device rd;
  opts.run_id = "ocp-" + std::to_string(rd());
  const double stop_s = stop_after > 0 ? stop_after : cfg.stop.after_s;
  const bool tty = isatty(STDERR_FILENO) && !quiet;
  if (tty) {
    opts.progress = [&](std::uint64_t k, ocp::TimeNs t) {
      std::fprintf(stderr, "\r%s: t = %.1f s%s%.1f s, tick %" PRIu64 "   ", cfg.name.c_str(),
                   ocp::to_seconds(t), stop_s > 0 ? " / " : "", stop_s, k);
      std::fflush(stderr);
    };
  }
  if (!quiet) {
    if (cfg.clock.mode == ocp::ClockConfig::Mode::kRealtime)
      std::fprintf(stderr, "%s: %zu components in one process, real time x%g, domain %d\n",
                   cfg.name.c_str(), assembly->instances().size(),
                   cfg.clock.speed > 0 ? cfg.clock.speed : 1.0, cfg.domain);
    else
      std::fprintf(stderr, "%s: %zu components in one process, lockstep at %g Hz, domain %d\n",
                   cfg.name.c_str(), assembly->instances().size(), cfg.clock.tick_hz, cfg.domain);
  }
  ocp::Container container(*assembly, opts);
  ocp::RunSummary sum;
  try {
    container.connect();
    sum = cfg.clock.mode == ocp::ClockConfig::Mode::kRealtime ? container.run_realtime()
                                                             : container.run_lockstep();
  } catch (const std::exception& e) {
    if (tty) std::fputc('\n', stderr);
    std::fprintf(stderr, "%s: error: %s\n", cfg.name.c_str(), e.what());
    return g_interrupted ? 130 : 1;
  }
  if (tty) std::fputc('\n', stderr);
  const double logical_s = ocp::to_seconds(sum.logical_ns);
  std::printf("%s: %" PRIu64 " ticks, %.3f s logical in %.3f s wall (%.1fx real time); %s\n",
              cfg.name.c_str(), sum.ticks, logical_s, sum.wall_s,
              sum.wall_s > 0 ? logical_s / sum.wall_s : 0.0, sum.stop_reason.c_str());
  if (sum.threads > 1 && sum.shared_ticks > 0)  // a run with no tick worth sharing reads as before
    std::printf("lockstep threads: %d; %" PRIu64 " of %" PRIu64 " ticks shared among them\n", sum.threads,
                sum.shared_ticks, sum.ticks);
  if (!quiet) std::fputs(container.health_table().c_str(), stdout);
  if (sum.warnings.empty()) {
    std::printf("health: no warnings\n");
  } else {
    std::printf("health warnings:\n");
    for (const auto& w : sum.warnings) std::printf("  %s\n", w.c_str());
  }
  if (sum.failed) return 1;
  return sum.stop_reason == "interrupted" ? 130 : 0;
}

int cmd_list() {
  for (const auto& t : ocp::ComponentRegistry::instance().types()) {
    std::printf("%-32s %s\n", t.c_str(), ocp::ComponentRegistry::instance().find(t)->summary.c_str());
  }
  return 0;
}

std::string range_of(const ocp::ParamInfo& p) {
  char buf[96] = "";
  if (p.min && p.max) std::snprintf(buf, sizeof buf, "[%g, %g]", *p.min, *p.max);
  else if (p.min) std::snprintf(buf, sizeof buf, ">= %g", *p.min);
  else if (p.max) std::snprintf(buf, sizeof buf, "<= %g", *p.max);
  std::string s = buf;
  if (p.size) s += (s.empty() ? "" : ", ") + std::string("size ") + std::to_string(*p.size);
  if (!p.choices.empty()) {
    s += s.empty() ? "one of " : ", one of ";
    for (std::size_t i = 0; i < p.choices.size(); ++i) s += (i ? "|" : "") + p.choices[i];
  }
  return s;
}

int cmd_describe(const std::string& type) {
  const auto* info = ocp::ComponentRegistry::instance().find(type);
  if (info == nullptr) {
    std::string known;
    for (const auto& t : ocp::ComponentRegistry::instance().types()) known += " " + t;
    std::fprintf(stderr, "ocp describe: unknown component type '%s'; known types:%s\n",
                 type.c_str(), known.c_str());
    return kExitConfig;
  }
  ocp::Diagnostics diags;
  ocp::Instance inst = ocp::describe_instance(type, diags);
  const auto& slot = *inst.slot;
  std::printf("%s: %s\n", type.c_str(), info->summary.c_str());
  std::printf("ports:\n");
  for (const auto& p : slot.inputs) {
    const auto& i = p->info();
    std::printf("  in   %-16s %-28s %s%s%s\n", i.name.c_str(), i.type_name.c_str(),
                i.policy == ocp::InputPolicy::kQueue ? "queue" : "latest",
                std::isinf(i.max_age_s) ? "" : (", max age " + std::to_string(i.max_age_s) + " s").c_str(),
                i.required ? "" : ", optional");
    if (!i.description.empty()) std::printf("       %s\n", i.description.c_str());
  }
  if (slot.wants_globs) {
    std::string globs;
    for (const auto& g : slot.input_globs) globs += (globs.empty() ? "" : ", ") + g;
    std::printf("  in   every topic matching %s (any type, serialized; set by parameters)\n", globs.c_str());
  }
  if (!slot.dynamic_outputs.empty()) std::printf("  out  %s\n", slot.dynamic_outputs.c_str());
  for (const auto& p : slot.outputs) {
    const auto& i = p->info();
    std::printf("  out  %-16s %-28s%s\n", i.name.c_str(), i.type_name.c_str(),
                i.required ? "" : " optional");
    if (!i.description.empty()) std::printf("       %s\n", i.description.c_str());
  }
  std::printf("tasks:\n");
  for (const auto& t : slot.tasks) {
    if (t->kind == ocp::detail::TaskKind::kPeriodic) {
      if (t->default_rate_hz > 0) std::printf("  %-16s periodic, default %g Hz\n", t->name.c_str(), t->default_rate_hz);
      else std::printf("  %-16s periodic, rate set by the descriptor\n", t->name.c_str());
    } else {
      std::printf("  %-16s on message from '%s'\n", t->name.c_str(), t->trigger->info().name.c_str());
    }
  }
  std::printf("parameters:\n");
  if (slot.param_schema.empty()) std::printf("  (none)\n");
  for (const auto& p : slot.param_schema) {
    std::printf("  %-20s %-9s %-8s %-18s %s\n", p.key.c_str(), p.type.c_str(),
                p.unit.empty() ? "-" : p.unit.c_str(),
                p.required ? "(required)" : ("= " + p.default_text).c_str(), range_of(p).c_str());
    if (!p.description.empty()) std::printf("  %20s %s\n", "", p.description.c_str());
  }
  return 0;
}

/// `ocp replay FILE`: a one-component deployment (ocp.recorder.Replayer) run in this process.
struct ReplayArgs {
  std::string file;
  std::vector<std::string> topics{"*"};
  std::vector<std::string> remap;  // from=to
  double start_s = 0.0, end_s = -1.0;
  double speed = 1.0;
  double delay_s = 0.0;
  bool lockstep = false;
  int domain = 0;
  bool quiet = false;
};

std::string yaml_quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

int cmd_replay(const ReplayArgs& r) {
  double end_log_s = 0.0;
  try {
    ocp::McapReader reader(r.file);
    end_log_s = static_cast<double>(reader.statistics().message_end_time) * 1e-9;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ocp replay: %s\n", e.what());
    return kExitConfig;
  }
  const double until = r.end_s >= 0 ? std::min(r.end_s, end_log_s) : end_log_s;
  std::string y = "deployment: replay\ndescription: ocp replay " + r.file + "\n";
  y += "domain: " + std::to_string(r.domain) + "\n";
  if (r.lockstep) y += "clock: {mode: lockstep, tick_hz: 100, speed: max}\n";
  else y += "clock: {mode: realtime, tick_hz: 100, speed: " + std::to_string(r.speed) + "}\n";
  // Lockstep replays at the recorded logical times; real time from the window's first message.
  // --delay is wall-clock seconds in real time: logical run time advances `speed` times faster.
  const double delay_logical = r.lockstep ? r.delay_s : r.delay_s * r.speed;
  const double run_s = r.lockstep ? until + delay_logical + 0.02 : (until - r.start_s) + delay_logical + 0.1;
  y += "stop: {after_s: " + std::to_string(std::max(run_s, 0.05)) + "}\n";
  y += "components:\n  replay:\n    type: ocp.recorder.Replayer\n    tasks: {replay: {rate_hz: 100}}\n    params:\n";
  y += "      file: " + yaml_quoted(std::filesystem::absolute(r.file).string()) + "\n";
  y += "      topics: [";
  for (std::size_t i = 0; i < r.topics.size(); ++i) y += (i ? ", " : "") + yaml_quoted(r.topics[i]);
  y += "]\n      start_s: " + std::to_string(r.start_s) + "\n";
  if (r.end_s >= 0) y += "      end_s: " + std::to_string(r.end_s) + "\n";
  y += std::string("      align: ") + (r.lockstep ? "log_time" : "first_message") + "\n";
  y += "      time_shift_s: " + std::to_string(r.lockstep ? -delay_logical : delay_logical) + "\n";
  if (!r.remap.empty()) {
    y += "      remap:\n";
    for (const auto& m : r.remap) {
      const auto eq = m.find('=');
      if (eq == std::string::npos) {
        std::fprintf(stderr, "ocp replay: --remap %s: expected from=to\n", m.c_str());
        return kExitConfig;
      }
      y += "        - {from: " + yaml_quoted(m.substr(0, eq)) + ", to: " + yaml_quoted(m.substr(eq + 1)) + "}\n";
    }
  }
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("ocp_replay_" + std::to_string(::getpid()) + ".yaml")).string();
  std::ofstream(path) << y;
  struct RemoveAtEnd {
    std::string path;
    ~RemoveAtEnd() {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  } const remove_at_end{path};
  LoadArgs a;
  a.file = path;
  return cmd_launch(a, "", "", 0.0, r.quiet, true, 0.0);
}

int cmd_campaign(const std::string& file, const ocp::campaign::Options& opts_in) {
  ocp::Diagnostics d;
  const ocp::campaign::Campaign c = ocp::campaign::load(file, d);
  if (!d.empty()) {
    std::fputs(d.str().c_str(), stderr);
    std::fprintf(stderr, "%zu error%s in %s; nothing was started\n", d.size(), d.size() == 1 ? "" : "s", file.c_str());
    return kExitConfig;
  }
  ocp::campaign::Options opts = opts_in;
  std::error_code ec;
  opts.ocp_exe = std::filesystem::read_symlink("/proc/self/exe", ec).string();
  if (ec) {
    std::fprintf(stderr, "ocp campaign: cannot find the ocp executable: %s\n", ec.message().c_str());
    return 1;
  }
  return ocp::campaign::run(c, opts);
}

int cmd_compare(const std::string& a, const std::string& b, const std::string& tolerances) {
  try {
    const ocp::CompareTolerances t = tolerances.empty() ? ocp::CompareTolerances{} : ocp::CompareTolerances::load(tolerances);
    const ocp::CompareResult r = ocp::compare_recordings(a, b, t);
    std::fputs(r.report().c_str(), stdout);
    return r.equal ? 0 : 1;
  } catch (const ocp::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.diagnostic().str().c_str());
    return kExitConfig;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ocp compare: %s\n", e.what());
    return kExitConfig;
  }
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_pattern("[%n] %^%l%$: %v");
  CLI::App app{"ocp: run and inspect OCP-style component deployments"};
  app.require_subcommand(1);

  LoadArgs launch_args;
  std::string trace;
  double stop_after = 0;
  bool quiet = false;
  double match_timeout = 0.0;  // 0: the descriptor's dds.match_timeout_s
  auto* launch = app.add_subcommand(
      "launch", "run a deployment: one process per entry of processes: (or all in this one)");
  add_load_args(launch, launch_args);
  launch->add_option("--match-timeout", match_timeout,
                     "seconds to wait for every port to match before failing the start")
      ->check(CLI::Range(1e-3, 1e6));
  launch->add_option("--trace", trace, "write every published sample (CDR, hex) to this file");
  std::string out;
  launch->add_option("--out", out, "directory for the components' artefacts (reports, tables)");
  launch->add_option("--stop-after", stop_after, "stop after this many logical seconds")
      ->check(CLI::Range(1e-9, 1e9));
  launch->add_flag("-q,--quiet", quiet, "print only the one-line summary and warnings");
  bool single = false;
  launch->add_flag("--single-process", single,
                   "run every component in this process, whatever processes: says");
  int foxglove_port = -1;
  launch->add_option("--foxglove", foxglove_port,
                     "serve every topic live to Foxglove on ws://127.0.0.1:PORT (0: any free port, logged); "
                     "adds an ocp.io.Foxglove instance named foxglove (to the first process, with processes:)")
      ->check(CLI::Range(0, 65535));

  LoadArgs container_args;
  std::string process, run_id;
  auto* container = app.add_subcommand(
      "container", "run the components placed in one process (started by ocp launch)");
  add_load_args(container, container_args);
  container->add_option("--process", process, "process name from processes:")->required();
  container->add_option("--run-id", run_id, "DDS partition of the run")->required();
  int participant_id = -1;
  container->add_option("--participant-id", participant_id,
                        "DDS participant id (well-known ports), given by the launcher")
      ->check(CLI::Range(-1, 119));
  container->add_option("--trace", trace, "write every published sample (CDR, hex) to this file");
  container->add_option("--out", out, "directory for the components' artefacts");
  container->add_option("--match-timeout", match_timeout, "seconds to wait for every port to match")
      ->check(CLI::PositiveNumber);
  container->add_flag("-q,--quiet", quiet, "no health table at the end");

  LoadArgs validate_args;
  bool print = false;
  auto* validate = app.add_subcommand("validate", "check a descriptor without starting anything");
  add_load_args(validate, validate_args);
  validate->add_flag("-p,--print", print, "print the descriptor after extends: and --set");

  auto* list = app.add_subcommand("list", "list the registered component types");
  std::string type;
  auto* describe = app.add_subcommand("describe", "print a component type's ports, tasks and parameters");
  describe->add_option("type", type, "component type, e.g. ocp.demo.PiController")->required();

  LoadArgs security_args;
  ocp::SecurityInitOptions security_opts;
  auto* security = app.add_subcommand("security", "DDS Security for a deployment");
  security->require_subcommand(1);
  auto* security_init = security->add_subcommand(
      "init", "make the CA, identities, governance and permissions (from the wiring) into security.dir");
  add_load_args(security_init, security_args);
  security_init->add_option("--out", security_opts.dir, "output directory (default: the descriptor's security.dir)");
  security_init->add_option("--days", security_opts.valid_days, "validity of certificates and permissions")
      ->check(CLI::Range(1, 36500));
  security_init->add_flag("--new-ca", security_opts.new_ca,
                          "make a new certificate authority even if the directory holds one");

  int idomain = 0;
  std::string tool_security;
  double discover_s = 2.0, sample_s = 1.0;
  auto* topics = app.add_subcommand("topics", "list the topics of running deployments: types, writers, readers, rates");
  topics->add_option("--domain", idomain, "DDS domain id")->check(CLI::Range(0, 232));
  topics->add_option("--discover", discover_s, "seconds to listen to discovery")->check(CLI::PositiveNumber);
  topics->add_option("--sample", sample_s, "seconds to count samples for the rates")->check(CLI::PositiveNumber);
  const char* kToolSecurity = "join a secured deployment as its observer: the directory of `ocp security init`";
  topics->add_option("--security", tool_security, kToolSecurity);
  std::string echo_topic_name;
  int echo_count = 0;
  double echo_timeout = 5.0;
  auto* echo = app.add_subcommand("echo", "print the samples of a topic of a running deployment as YAML");
  echo->add_option("topic", echo_topic_name, "topic, e.g. /demo/measurement")->required();
  echo->add_option("--domain", idomain, "DDS domain id")->check(CLI::Range(0, 232));
  echo->add_option("-n,--count", echo_count, "stop after this many samples (0: until Ctrl-C)");
  echo->add_option("--timeout", echo_timeout, "seconds to wait for a writer")->check(CLI::PositiveNumber);
  echo->add_option("--security", tool_security, kToolSecurity);

  ocp::RecordOptions rec;
  auto* record = app.add_subcommand("record", "record topics of a running deployment into an MCAP file");
  record->add_option("topics", rec.topic_globs, "topic globs (default: every topic)");
  record->add_option("-o,--output", rec.path, "the MCAP file");
  record->add_option("--domain", idomain, "DDS domain id")->check(CLI::Range(0, 232));
  record->add_option("--duration", rec.duration_s, "seconds to record (0: until Ctrl-C or idle)")->check(CLI::NonNegativeNumber);
  record->add_option("--idle", rec.idle_s, "stop after this many seconds without a sample")->check(CLI::NonNegativeNumber);
  record->add_option("--discover", rec.discover_s, "seconds to listen to discovery first")->check(CLI::PositiveNumber);
  record->add_flag("--zstd", rec.zstd, "zstd chunk compression");
  record->add_option("--security", rec.security_dir, kToolSecurity);

  ReplayArgs rep;
  auto* replay = app.add_subcommand("replay", "publish the topics of an MCAP recording");
  replay->add_option("file", rep.file, "the MCAP file")->required();
  replay->add_option("--topics", rep.topics, "recorded topics to publish (globs)");
  replay->add_option("--remap", rep.remap, "publish a recorded topic under another name: from=to (repeatable)");
  replay->add_option("--start", rep.start_s, "window start, log time [s]")->check(CLI::NonNegativeNumber);
  replay->add_option("--end", rep.end_s, "window end, log time [s]")->check(CLI::NonNegativeNumber);
  replay->add_option("--speed", rep.speed, "real-time factor")->check(CLI::PositiveNumber);
  replay->add_flag("--lockstep", rep.lockstep, "publish in logical time, as fast as possible");
  replay->add_option("--delay", rep.delay_s, "seconds before the first message (time for subscribers to match)")
      ->check(CLI::NonNegativeNumber);
  replay->add_option("--domain", rep.domain, "DDS domain id")->check(CLI::Range(0, 232));
  replay->add_flag("-q,--quiet", rep.quiet, "print only the summary");

  std::string cmp_a, cmp_b, cmp_tol;
  auto* compare = app.add_subcommand("compare", "compare two recordings field by field (exit 0 equal, 1 diverging)");
  compare->add_option("a", cmp_a, "recording A")->required();
  compare->add_option("b", cmp_b, "recording B")->required();
  compare->add_option("-t,--tolerances", cmp_tol, "YAML file of per-topic, per-field tolerances");

  std::string campaign_file;
  ocp::campaign::Options campaign_opts;
  auto* campaign = app.add_subcommand("campaign", "run a campaign: a matrix of runs judged by criteria over the evaluators' summaries");
  campaign->add_option("file", campaign_file, "campaign file (YAML, docs/evaluation.md)")->required();
  campaign->add_option("-j,--jobs", campaign_opts.jobs, "runs at a time (default: the processors this process may use)")
      ->check(CLI::Range(1, 256));
  campaign->add_option("--out", campaign_opts.out, "output directory (default: <campaign>.campaign here)");
  campaign->add_flag("--rerun", campaign_opts.rerun, "run finished runs again (default: they are kept)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitConfig;
  }
  if (*launch) {
    if (foxglove_port >= 0 && !add_foxglove(launch_args, foxglove_port)) return kExitConfig;
    return cmd_launch(launch_args, trace, out, stop_after, quiet, single, match_timeout);
  }
  if (*container)
    return cmd_container(container_args, process, run_id, participant_id, trace, out, match_timeout, quiet);
  if (*validate) return cmd_validate(validate_args, print);
  if (*campaign) return cmd_campaign(campaign_file, campaign_opts);
  if (*security_init) return cmd_security_init(security_args, security_opts);
  if (*list) return cmd_list();
  if (*topics) return ocp::print_topics(idomain, discover_s, sample_s, tool_security);
  if (*echo) {
    std::signal(SIGINT, on_signal);
    return ocp::echo_topic(idomain, echo_topic_name, echo_count, echo_timeout, &g_interrupted, tool_security);
  }
  if (*describe) return cmd_describe(type);
  if (*record) {
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    return ocp::record_topics(idomain, rec, &g_interrupted);
  }
  if (*replay) return cmd_replay(rep);
  if (*compare) return cmd_compare(cmp_a, cmp_b, cmp_tol);
  return 0;
}
