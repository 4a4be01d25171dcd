// `ocp campaign` (campaign.hpp): loading and checking a campaign file, running its matrix as
// `ocp launch` processes, judging and tabulating the results.
#include "campaign.hpp"

#include <ocp/config_node.hpp>
#include <ocp/deployment.hpp>

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;

namespace ocp::campaign {

namespace {

using Clock = std::chrono::steady_clock;

bool is_name(const std::string& s) {
  if (s.empty() || !(std::islower(static_cast<unsigned char>(s[0])) != 0)) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::islower(static_cast<unsigned char>(c)) != 0 || std::isdigit(static_cast<unsigned char>(c)) != 0 || c == '_';
  });
}

/// A measure's name: a letter, then letters, digits and underscores (C_l_delta_a_two_sigma).
bool is_measure_name(const std::string& s) {
  if (s.empty() || std::isalpha(static_cast<unsigned char>(s[0])) == 0) return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; });
}

/// instance.measure: a lower_snake_case instance name and a measure's name.
bool is_measure(const std::string& s) {
  const auto dot = s.find('.');
  return dot != std::string::npos && is_name(s.substr(0, dot)) && is_measure_name(s.substr(dot + 1));
}

bool to_number(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*v);
}

bool to_integer(const ConfigNode& n, long long* v) {
  if (!n.is_scalar() || n.text().empty()) return false;
  char* end = nullptr;
  errno = 0;
  *v = std::strtoll(n.text().c_str(), &end, 10);
  return errno == 0 && end == n.text().c_str() + n.text().size();
}

void check_keys(const ConfigNode& n, const std::string& where, const std::vector<std::string>& keys, Diagnostics& d) {
  for (const auto& e : n.entries()) {
    if (std::find(keys.begin(), keys.end(), e.key) != keys.end()) continue;
    std::string expected = "one of the keys";
    for (std::size_t i = 0; i < keys.size(); ++i) expected += (i ? ", " : " ") + keys[i];
    d.add(e.key_loc, where.empty() ? e.key : where + "." + e.key, expected, "the unknown key '" + e.key + "'");
  }
}

std::vector<std::string> string_list(const ConfigNode* n, const std::string& key, Diagnostics& d) {
  std::vector<std::string> out;
  if (n == nullptr || n->is_null()) return out;
  if (!n->is_sequence()) {
    d.add(n->loc(), key, "a list of path=value overrides", n->describe());
    return out;
  }
  for (const auto& item : n->items()) {
    if (!item.is_scalar() || item.text().find('=') == std::string::npos || item.text().front() == '=')
      d.add(item.loc(), key, "path=value (as --set takes it)", item.describe());
    else out.push_back(item.text());
  }
  return out;
}

Criterion parse_criterion(const ConfigNode& n, Diagnostics& d) {
  Criterion c;
  c.loc = n.loc();
  constexpr const char* kExpected = "<instance>.<measure> <op> <number or instance.measure>, op one of > >= < <= == !=";
  if (!n.is_scalar()) {
    d.add(n.loc(), "criteria", kExpected, n.describe());
    return c;
  }
  c.text = n.text();
  std::istringstream in(c.text);
  std::string lhs, op, rhs, extra;
  in >> lhs >> op >> rhs;
  const bool more = static_cast<bool>(in >> extra);
  static const std::set<std::string> kOps = {">", ">=", "<", "<=", "==", "!="};
  if (more || !is_measure(lhs) || kOps.count(op) == 0 || rhs.empty() ||
      !(is_measure(rhs) || to_number(rhs, &c.rhs_value))) {
    d.add(n.loc(), "criteria", kExpected, n.describe());
    return c;
  }
  c.lhs = lhs;
  c.op = op;
  if (is_measure(rhs)) c.rhs_measure = rhs;
  return c;
}

bool compare(double a, const std::string& op, double b) {
  if (op == ">") return a > b;
  if (op == ">=") return a >= b;
  if (op == "<") return a < b;
  if (op == "<=") return a <= b;
  if (op == "==") return a == b;
  return a != b;
}

std::string format_value(double v) {
  if (std::isnan(v)) return "nan";
  char buf[32];
  if (v == std::floor(v) && std::abs(v) < 1e15) std::snprintf(buf, sizeof buf, "%.0f", v);
  else std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

struct Run {
  std::string id;
  const Variant* variant = nullptr;
  long long seed = 0;
  fs::path dir;
  bool finished = false;
  int exit_status = -1;
  double wall_s = 0.0;
  std::map<std::string, double> measures;  // instance.measure
};

/// The summaries the run's evaluators wrote: <instance>.summary.yaml, "name: value" lines.
void read_measures(Run& r) {
  r.measures.clear();
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(r.dir, ec)) {
    const std::string f = e.path().filename().string();
    const std::string suffix = ".summary.yaml";
    if (f.size() <= suffix.size() || f.compare(f.size() - suffix.size(), suffix.size(), suffix) != 0) continue;
    const std::string instance = f.substr(0, f.size() - suffix.size());
    std::ifstream in(e.path());
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      const auto colon = line.find(": ");
      if (colon == std::string::npos) continue;
      const std::string value = line.substr(colon + 2);
      double v = std::nan("");
      if (value != ".nan" && !to_number(value, &v)) {
        if (value == ".inf") v = INFINITY;
        else if (value == "-.inf") v = -INFINITY;
        else continue;
      }
      r.measures[instance + "." + line.substr(0, colon)] = v;
    }
  }
}

void read_status(Run& r) {
  std::ifstream in(r.dir / "status");
  std::string key;
  r.finished = false;
  int exit_status = -1;
  double wall = 0.0;
  bool have_exit = false;
  while (in >> key) {
    if (key == "exit:") have_exit = static_cast<bool>(in >> exit_status);
    else if (key == "wall_s:") in >> wall;
  }
  if (!have_exit) return;
  r.finished = true;
  r.exit_status = exit_status;
  r.wall_s = wall;
  read_measures(r);
}

struct Verdict {
  bool pass = true;
  std::vector<double> values;      // each criterion's left-hand value
  std::vector<bool> held;
  std::vector<std::string> why;    // per failed criterion
};

Verdict judge(const Campaign& c, const Run& r) {
  Verdict v;
  if (r.exit_status != 0) {
    v.pass = false;
    v.why.push_back("the run's exit status is " + std::to_string(r.exit_status) + " (" + (r.dir / "output.txt").string() + ")");
  }
  for (const Criterion& k : c.criteria) {
    const auto it = r.measures.find(k.lhs);
    const double a = it != r.measures.end() ? it->second : std::nan("");
    double b = k.rhs_value;
    bool known = it != r.measures.end();
    if (!k.rhs_measure.empty()) {
      const auto jt = r.measures.find(k.rhs_measure);
      known = known && jt != r.measures.end();
      b = jt != r.measures.end() ? jt->second : std::nan("");
    }
    const bool held = known && compare(a, k.op, b);
    v.values.push_back(a);
    v.held.push_back(held);
    if (!held) {
      v.pass = false;
      v.why.push_back(k.text + ": " + (it == r.measures.end() ? std::string("not measured (no such measure in the run's summaries)")
                                                             : k.lhs + " = " + format_value(a) +
                                                                   (k.rhs_measure.empty() ? "" : ", " + k.rhs_measure + " = " + format_value(b))));
    }
  }
  return v;
}

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

int processors() {
  cpu_set_t cpus;
  CPU_ZERO(&cpus);
  if (sched_getaffinity(0, sizeof cpus, &cpus) == 0) return std::max(1, CPU_COUNT(&cpus));
  return std::max(1u, std::thread::hardware_concurrency());
}

pid_t start_run(const Campaign& c, const Options& o, const Run& r, int domain) {
  std::vector<std::string> args = {o.ocp_exe, "launch", c.deployment, "--out", r.dir.string(), "-q",
                                   "--domain", std::to_string(domain), "--set", "seed=" + std::to_string(r.seed)};
  if (c.single_process) args.push_back("--single-process");
  for (const auto& s : c.sets) args.insert(args.end(), {"--set", s});
  for (const auto& s : r.variant->sets) args.insert(args.end(), {"--set", s});
  {
    std::ofstream cmd(r.dir / "command.txt");
    for (const auto& a : args) cmd << a << (&a == &args.back() ? "\n" : " ");
  }
  const std::string output = (r.dir / "output.txt").string();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  // The child: dies with the campaign (a killed campaign leaves no run behind), output to a file.
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  const int fd = ::open(output.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    dup2(fd, 1);
    dup2(fd, 2);
    close(fd);
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  execv(argv[0], argv.data());
  std::perror("exec");
  _exit(127);
}

void write_results(const Campaign& c, const std::vector<Run>& runs, const fs::path& out, std::string* markdown) {
  std::ofstream csv(out / "results.csv");
  csv << "run,variant,seed,exit_status,wall_s";
  for (const auto& k : c.criteria) csv << ",\"" << k.lhs << "\",\"" << k.text << "\"";
  csv << ",pass\n";
  std::string md = "| run | exit | wall [s] |";
  std::string rule = "|---|---|---|";
  for (const auto& k : c.criteria) {
    md += " `" + k.text + "` |";
    rule += "---|";
  }
  md += " pass |\n" + rule + "---|\n";
  for (const Run& r : runs) {
    if (!r.finished) continue;
    const Verdict v = judge(c, r);
    char wall[32];
    std::snprintf(wall, sizeof wall, "%.2f", r.wall_s);
    csv << r.id << "," << r.variant->name << "," << r.seed << "," << r.exit_status << "," << wall;
    md += "| " + r.id + " | " + std::to_string(r.exit_status) + " | " + wall + " |";
    for (std::size_t i = 0; i < c.criteria.size(); ++i) {
      csv << "," << format_value(v.values[i]) << "," << (v.held[i] ? "pass" : "fail");
      md += " " + format_value(v.values[i]) + (v.held[i] ? " pass" : " **fail**") + " |";
    }
    csv << "," << (v.pass ? "pass" : "fail") << "\n";
    md += v.pass ? " pass |\n" : " **fail** |\n";
  }
  std::ofstream(out / "results.md") << "# Campaign " << c.name << "\n\n" << md;
  *markdown = md;
}

}  // namespace

Campaign load(const std::string& path, Diagnostics& d) {
  Campaign c;
  c.file = path;
  ConfigNode root;
  try {
    root = parse_yaml_file(path);
  } catch (const ConfigError& e) {
    d.add(e.diagnostic());
    return c;
  }
  if (!root.is_map()) {
    d.add(root.loc(), "campaign", "a map with the keys campaign, deployment, matrix, criteria", root.describe());
    return c;
  }
  check_keys(root, "", {"campaign", "description", "deployment", "set", "single_process", "domain", "matrix", "criteria"}, d);
  if (const auto* n = root.find("campaign"); n == nullptr) {
    d.add(root.loc(), "campaign", "the campaign's name (lower_snake_case)", "nothing");
  } else if (!n->is_scalar() || !is_name(n->text())) {
    d.add(n->loc(), "campaign", "a lower_snake_case name", n->describe());
  } else {
    c.name = n->text();
  }
  if (const auto* n = root.find("deployment"); n == nullptr) {
    d.add(root.loc(), "deployment", "the deployment file the runs launch", "nothing");
  } else if (!n->is_scalar() || n->text().empty()) {
    d.add(n->loc(), "deployment", "a file name (relative to the campaign file)", n->describe());
  } else {
    fs::path p = n->text();
    if (p.is_relative()) p = fs::path(path).parent_path() / p;
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) d.add(n->loc(), "deployment", "an existing deployment file", "'" + p.string() + "', which does not exist");
    else c.deployment = fs::absolute(p).lexically_normal().string();
  }
  c.sets = string_list(root.find("set"), "set", d);
  if (const auto* n = root.find("single_process")) {
    if (n->is_scalar() && (n->text() == "true" || n->text() == "false")) c.single_process = n->text() == "true";
    else d.add(n->loc(), "single_process", "true or false", n->describe());
  }
  if (const auto* n = root.find("domain")) {
    long long v = 0;
    if (to_integer(*n, &v) && v >= 0 && v <= 232) c.domain = static_cast<int>(v);
    else d.add(n->loc(), "domain", "a DDS domain from 0 to 232 (the runs take the domains from it on, one per parallel run)", n->describe());
  }
  const ConfigNode* matrix = root.find("matrix");
  if (matrix != nullptr && !matrix->is_map()) {
    d.add(matrix->loc(), "matrix", "a map with seeds and variants", matrix->describe());
    matrix = nullptr;
  }
  if (matrix != nullptr) check_keys(*matrix, "matrix", {"seeds", "variants"}, d);
  if (const auto* s = matrix != nullptr ? matrix->find("seeds") : nullptr) {
    constexpr const char* kExpected = "a list of seeds (integers >= 0) or {from: S, count: N}";
    if (s->is_sequence()) {
      for (const auto& item : s->items()) {
        long long v = 0;
        if (to_integer(item, &v) && v >= 0) c.seeds.push_back(v);
        else d.add(item.loc(), "matrix.seeds", kExpected, item.describe());
      }
    } else if (s->is_map()) {
      check_keys(*s, "matrix.seeds", {"from", "count"}, d);
      long long from = 1, count = 0;
      const auto* f = s->find("from");
      const auto* n = s->find("count");
      if (f != nullptr && !(to_integer(*f, &from) && from >= 0)) d.add(f->loc(), "matrix.seeds.from", "an integer >= 0", f->describe());
      if (n == nullptr) d.add(s->loc(), "matrix.seeds.count", "the number of seeds", "nothing");
      else if (!(to_integer(*n, &count) && count >= 1 && count <= 100000)) d.add(n->loc(), "matrix.seeds.count", "an integer from 1 to 100000", n->describe());
      for (long long i = 0; i < count; ++i) c.seeds.push_back(from + i);
    } else {
      d.add(s->loc(), "matrix.seeds", kExpected, s->describe());
    }
  }
  if (c.seeds.empty()) c.seeds.push_back(1);
  if (const auto* v = matrix != nullptr ? matrix->find("variants") : nullptr) {
    if (!v->is_sequence()) {
      d.add(v->loc(), "matrix.variants", "a list of {name, set}", v->describe());
    } else {
      std::set<std::string> names;
      for (const auto& item : v->items()) {
        if (!item.is_map()) {
          d.add(item.loc(), "matrix.variants", "{name: a_name, set: [path=value, ...]}", item.describe());
          continue;
        }
        check_keys(item, "matrix.variants[]", {"name", "set"}, d);
        Variant var;
        const auto* n = item.find("name");
        if (n == nullptr || !n->is_scalar() || !is_name(n->text()))
          d.add(n != nullptr ? n->loc() : item.loc(), "matrix.variants[].name", "a lower_snake_case name", n != nullptr ? n->describe() : "nothing");
        else if (!names.insert(n->text()).second) d.add(n->loc(), "matrix.variants[].name", "a name no other variant has", "'" + n->text() + "' again");
        else var.name = n->text();
        var.sets = string_list(item.find("set"), "matrix.variants[].set", d);
        c.variants.push_back(std::move(var));
      }
    }
  }
  if (c.variants.empty()) c.variants.push_back({"default", {}});
  if (const auto* k = root.find("criteria")) {
    if (!k->is_sequence()) d.add(k->loc(), "criteria", "a list of criteria", k->describe());
    else for (const auto& item : k->items()) c.criteria.push_back(parse_criterion(item, d));
  }
  if (!d.empty() || c.deployment.empty()) return c;
  // Each variant must make a valid deployment whose instances the criteria name: checked now,
  // as `ocp validate` would, so that nothing starts on a campaign that cannot pass.
  for (const Variant& var : c.variants) {
    std::vector<std::string> sets = c.sets;
    sets.insert(sets.end(), var.sets.begin(), var.sets.end());
    sets.push_back("seed=" + std::to_string(c.seeds.front()));
    Diagnostics dd;
    const ConfigNode tree = load_descriptor_tree(c.deployment, sets, dd);
    const DeploymentConfig cfg = dd.empty() ? parse_deployment(tree, c.deployment, dd) : DeploymentConfig{};
    if (dd.empty()) (void)Assembly::build(cfg, dd);
    for (const auto& item : dd.items()) {
      Diagnostic di = item;
      di.key = "variant " + var.name + ": " + di.key;
      d.add(di);
    }
    if (!dd.empty()) continue;
    for (const Criterion& k : c.criteria)
      for (const std::string& m : {k.lhs, k.rhs_measure}) {
        if (m.empty()) continue;
        const std::string instance = m.substr(0, m.find('.'));
        const bool found = std::any_of(cfg.components.begin(), cfg.components.end(),
                                       [&](const ComponentConfig& cc) { return cc.name == instance; });
        if (!found) d.add(k.loc, "criteria", "a measure of an instance of the deployment (variant " + var.name + ")",
                          "'" + m + "': no instance " + instance);
      }
  }
  return c;
}

int run(const Campaign& c, const Options& o) {
  const fs::path out = o.out.empty() ? fs::path(c.name + ".campaign") : fs::path(o.out);
  fs::create_directories(out / "runs");
  std::vector<Run> runs;
  for (const Variant& v : c.variants)
    for (const long long seed : c.seeds) {
      Run r;
      r.variant = &v;
      r.seed = seed;
      r.id = v.name + "_seed" + std::to_string(seed);
      r.dir = out / "runs" / r.id;
      if (!o.rerun) read_status(r);
      runs.push_back(std::move(r));
    }
  std::vector<Run*> pending;
  for (Run& r : runs)
    if (!r.finished) pending.push_back(&r);
  const int jobs = std::min(std::max(1, o.jobs > 0 ? o.jobs : processors()), 233 - c.domain);
  const bool tty = isatty(STDOUT_FILENO) != 0;
  const std::size_t skipped = runs.size() - pending.size();
  std::printf("campaign %s: %zu runs (%zu variants x %zu seeds) of %s; %zu finished before, %zu to run, %d at a time\n",
              c.name.c_str(), runs.size(), c.variants.size(), c.seeds.size(), c.deployment.c_str(), skipped, pending.size(), jobs);
  std::fflush(stdout);

  struct Slot {
    pid_t pid = 0;
    Run* run = nullptr;
    Clock::time_point t0;
  };
  std::vector<Slot> slots(static_cast<std::size_t>(jobs));
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  const auto t_start = Clock::now();
  std::size_t next = 0, done = 0, failed = 0;
  double run_time_sum = 0.0;
  const auto progress = [&] {
    if (!tty) return;
    const std::size_t running = static_cast<std::size_t>(std::count_if(slots.begin(), slots.end(), [](const Slot& s) { return s.pid != 0; }));
    std::string eta = "-";
    if (done > 0) {
      const double per_run = run_time_sum / static_cast<double>(done);
      const double left = per_run * static_cast<double>(pending.size() - done) / jobs;
      char b[32];
      std::snprintf(b, sizeof b, "%d:%02d", static_cast<int>(left) / 60, static_cast<int>(left) % 60);
      eta = b;
    }
    const int width = 30;
    const int filled = pending.empty() ? width : static_cast<int>(width * done / pending.size());
    std::printf("\r[%s%s] %zu/%zu runs, %zu running, %zu failed, ETA %s   ", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done, pending.size(), running, failed, eta.c_str());
    std::fflush(stdout);
  };
  while (done < pending.size() && !g_stop) {
    for (std::size_t i = 0; i < slots.size(); ++i) {
      if (slots[i].pid != 0 || next >= pending.size()) continue;
      Run& r = *pending[next++];
      std::error_code ec;
      fs::remove_all(r.dir, ec);
      fs::create_directories(r.dir);
      slots[i] = {start_run(c, o, r, c.domain + static_cast<int>(i)), &r, Clock::now()};
    }
    progress();
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) continue;  // a signal: look at g_stop
    for (Slot& s : slots) {
      if (s.pid != pid) continue;
      Run& r = *s.run;
      r.wall_s = std::chrono::duration<double>(Clock::now() - s.t0).count();
      r.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      {
        std::ofstream st(r.dir / "status");
        st << "exit: " << r.exit_status << "\nwall_s: " << r.wall_s << "\n";
      }
      r.finished = true;
      read_measures(r);
      run_time_sum += r.wall_s;
      ++done;
      const bool pass = judge(c, r).pass;
      failed += !pass;
      if (!tty) {
        std::printf("[%zu/%zu] %s: exit %d, %.2f s, %s\n", done, pending.size(), r.id.c_str(), r.exit_status, r.wall_s, pass ? "pass" : "FAIL");
        std::fflush(stdout);
      }
      s = Slot{};
    }
  }
  if (g_stop) {
    for (Slot& s : slots)
      if (s.pid != 0) kill(s.pid, SIGINT);
    for (Slot& s : slots)
      if (s.pid != 0) waitpid(s.pid, nullptr, 0);
    if (tty) std::printf("\n");
    std::printf("campaign %s: interrupted; %zu of %zu runs finished; run the same command again to go on\n", c.name.c_str(),
                skipped + done, runs.size());
    return 130;
  }
  progress();
  if (tty) std::printf("\n");
  std::string md;
  write_results(c, runs, out, &md);
  std::fputs(md.c_str(), stdout);
  std::size_t passed = 0;
  for (const Run& r : runs) {
    const Verdict v = judge(c, r);
    passed += v.pass;
    for (const std::string& w : v.why) std::printf("FAIL %s: %s\n", r.id.c_str(), w.c_str());
  }
  std::printf("campaign %s: %zu of %zu runs pass every criterion; %.1f s; results in %s\n", c.name.c_str(), passed, runs.size(),
              std::chrono::duration<double>(Clock::now() - t_start).count(), (out / "results.md").string().c_str());
  return passed == runs.size() ? 0 : 1;
}

}  // namespace ocp::campaign
