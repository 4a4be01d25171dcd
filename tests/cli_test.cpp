// The `ocp` command line, run as a user runs it: bad descriptors are rejected with the exact
// error, exit status 2 and nothing started; describe prints every registered type.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Result {
  int status = -1;
  std::string output;  // stdout and stderr
};

Result run(const std::string& args, const std::string& cwd = ".", const std::string& env = "") {
  const std::string cmd = "cd '" + cwd + "' && " + env + " '" + OCP_EXE + "' " + args + " 2>&1";
  Result r;
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

bool has_line(const std::string& output, const std::string& line) {
  const auto ls = lines(output);
  return std::find(ls.begin(), ls.end(), line) != ls.end();
}

const fs::path kBadDir = fs::path(OCP_SOURCE_DIR) / "tests/data/bad_descriptors";

std::vector<fs::path> bad_descriptors() {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kBadDir))
    if (e.path().extension() == ".yaml" && e.path().filename().string()[0] != '_') files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(BadDescriptors, ThereAreAtLeastTwenty) { EXPECT_GE(bad_descriptors().size(), 20u); }

// Each file says what it must produce in lines "# expect: <line>" ({file} is its name).
TEST(BadDescriptors, EachIsRejectedWithItsExactErrorExitStatus2AndNothingStarted) {
  const std::string entity_log = (fs::temp_directory_path() / ("ocp_entities_" + std::to_string(getpid()))).string();
  for (const fs::path& f : bad_descriptors()) {
    SCOPED_TRACE(f.filename().string());
    std::vector<std::string> expected;
    std::string extra_args;
    std::ifstream in(f);
    for (std::string l; std::getline(in, l);) {
      if (l.rfind("# expect: ", 0) == 0) {
        std::string e = l.substr(10);
        for (std::size_t p; (p = e.find("{file}")) != std::string::npos;) e.replace(p, 6, f.filename().string());
        expected.push_back(e);
      } else if (l.rfind("# args: ", 0) == 0) {
        extra_args = l.substr(8);
      }
    }
    ASSERT_FALSE(expected.empty()) << "no '# expect:' line";
    for (const std::string cmd : {"validate", "launch"}) {
      fs::remove(entity_log);
      const Result r = run(cmd + " " + f.filename().string() + " " + extra_args +
                            (std::string(cmd) == "launch" ? " --domain 41" : ""),
                        kBadDir.string(), "OCP_ENTITY_LOG='" + entity_log + "'");
      EXPECT_EQ(r.status, 2) << cmd << ":\n" << r.output;
      for (const auto& e : expected) EXPECT_TRUE(has_line(r.output, e)) << cmd << ": missing\n  " << e << "\nin:\n" << r.output;
      EXPECT_NE(r.output.find("nothing was started"), std::string::npos) << r.output;
      EXPECT_FALSE(fs::exists(entity_log)) << cmd << " created a DDS participant";
    }
  }
  fs::remove(entity_log);
}

// Every shipped descriptor passes the check, with no warning.
TEST(Deployments, EveryShippedDescriptorValidates) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(OCP_SOURCE_DIR) / "deployments")) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    const Result r = run("validate " + e.path().string());
    EXPECT_EQ(r.status, 0) << e.path() << "\n" << r.output;
    EXPECT_EQ(r.output.find("warning"), std::string::npos) << e.path() << "\n" << r.output;
  }
  EXPECT_GE(n, 15);
}

// Names of 30k or 40k characters, in the file or through --set: a located error, exit 2, the
// value cut in the message (std::regex's recursion used to overflow the stack here).
TEST(BadDescriptors, AHugeNameIsALocatedErrorNotACrash) {
  const fs::path dir = fs::temp_directory_path() / ("ocp_huge_" + std::to_string(getpid()));
  fs::create_directories(dir);
  {
    std::ofstream out(dir / "huge.yaml");
    out << "deployment: " << std::string(30000, 'a') << "\ncomponents:\n"
        << "  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /" << std::string(30000, 'm') << "}}\n";
  }
  const Result r = run("validate huge.yaml", dir.string());
  EXPECT_EQ(r.status, 2) << r.output.substr(0, 400);
  EXPECT_TRUE(has_line(r.output, "huge.yaml:1:13: error: deployment: expected a lower_snake_case name, found '" +
                                     std::string(60, 'a') + "...' (30000 characters)"))
      << r.output.substr(0, 600);
  EXPECT_LT(r.output.size(), 2000u);
  const Result s = run("validate " + (fs::path(OCP_SOURCE_DIR) / "deployments/demo_feedback.yaml").string() +
                       " --set deployment=" + std::string(40000, 'b'));
  EXPECT_EQ(s.status, 2) << s.output.substr(0, 400);
  EXPECT_NE(s.output.find("(40000 characters)"), std::string::npos) << s.output.substr(0, 400);
  fs::remove_all(dir);
}

// Unbounded reads: a FIFO as the descriptor (blocked forever) or as the file it extends (a
// device there was read until memory ran out) are located errors, as is a NUL byte (it cut the
// error line); 40k keys in one map are checked for
// duplicates in linear time (the run ends with the unknown key's error, not after minutes).
TEST(BadDescriptors, FifosDevicesAndHugeMapsEndWithAnError) {
  const fs::path dir = fs::temp_directory_path() / ("ocp_reads_" + std::to_string(getpid()));
  fs::create_directories(dir);
  ASSERT_EQ(mkfifo((dir / "fifo.yaml").c_str(), 0600), 0);
  const Result fifo = run("validate fifo.yaml", dir.string());
  EXPECT_EQ(fifo.status, 2);
  EXPECT_TRUE(has_line(fifo.output, "fifo.yaml: error: expected a regular file, found a device, FIFO or socket")) << fifo.output;
  // extends: a file that is not a regular file (a FIFO here; a device such as a zero source
  // takes the same path).
  ASSERT_EQ(mkfifo((dir / "base_fifo.yaml").c_str(), 0600), 0);
  {
    std::ofstream out(dir / "zero.yaml");
    out << "extends: base_fifo.yaml\n";
  }
  const Result zero = run("validate zero.yaml", dir.string());
  EXPECT_EQ(zero.status, 2);
  EXPECT_NE(zero.output.find("error: expected a regular file, found a device, FIFO or socket"), std::string::npos) << zero.output;
  {
    std::ofstream out(dir / "keys.yaml");
    out << "deployment: many_keys\ncomponents:\n  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}\n"
        << "extra:\n";
    for (int i = 0; i < 40000; ++i) out << "  k" << i << ": " << i << "\n";
    out << "  k17: again\n";
  }
  {
    std::ofstream out(dir / "nul.yaml", std::ios::binary);
    out << "deployment: ab" << '\0' << "cd\ncomponents: {}\n";
  }
  const Result nul = run("validate nul.yaml", dir.string());
  EXPECT_EQ(nul.status, 2);
  EXPECT_TRUE(has_line(nul.output, "nul.yaml:1:15: error: expected text without NUL bytes, found a NUL byte")) << nul.output;
  const Result keys = run("validate keys.yaml", dir.string());
  EXPECT_EQ(keys.status, 2);
  EXPECT_TRUE(has_line(keys.output, "keys.yaml:40005:3: error: k17: expected each key once in a map, found a duplicate key"))
      << keys.output.substr(0, 400);
  fs::remove_all(dir);
}

TEST(Cli, DescribePrintsPortsTasksAndParametersOfEveryRegisteredType) {
  const Result list = run("list");
  ASSERT_EQ(list.status, 0) << list.output;
  const auto types = lines(list.output);
  ASSERT_GE(types.size(), 3u);
  for (const auto& l : types) {
    const std::string type = l.substr(0, l.find(' '));
    const Result d = run("describe " + type);
    EXPECT_EQ(d.status, 0) << type << "\n" << d.output;
    EXPECT_NE(d.output.find("ports:\n"), std::string::npos) << type;
    EXPECT_NE(d.output.find("tasks:\n"), std::string::npos) << type;
    EXPECT_NE(d.output.find("parameters:\n"), std::string::npos) << type;
    EXPECT_TRUE(d.output.find("\n  in   ") != std::string::npos ||
                d.output.find("\n  out  ") != std::string::npos)
        << type << " shows no port:\n" << d.output;
  }
}

TEST(Cli, DescribeShowsIdlTypesUnitsDefaultsAndRanges) {
  const Result d = run("describe ocp.demo.PiController");
  ASSERT_EQ(d.status, 0);
  EXPECT_NE(d.output.find("in   measurement      ocp::msg::Signal"), std::string::npos) << d.output;
  EXPECT_NE(d.output.find("out  command          ocp::msg::Signal"), std::string::npos) << d.output;
  EXPECT_NE(d.output.find("step             periodic, default 50 Hz"), std::string::npos) << d.output;
  EXPECT_NE(d.output.find("ki                   double    1/s      = 0                >= 0"), std::string::npos) << d.output;
}

TEST(Cli, DescribeOfAnUnknownTypeListsTheKnownOnes) {
  const Result d = run("describe ocp.nope");
  EXPECT_EQ(d.status, 2);
  EXPECT_NE(d.output.find("known types: "), std::string::npos) << d.output;
  EXPECT_NE(d.output.find("ocp.demo.PiController"), std::string::npos) << d.output;
}

TEST(Cli, LaunchRunsTheDemoAndPrintsASummary) {
  const Result r = run("launch deployments/demo_feedback.yaml --domain 42 --stop-after 2 --single-process", OCP_SOURCE_DIR);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("demo_feedback: 200 ticks, 2.000 s logical"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("controller.step"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("health warnings:\n  controller.step: 2 stale inputs"), std::string::npos) << r.output;
}

// --foxglove PORT adds the live view: in this process, and in the first of the descriptor's
// processes; a descriptor that already names a component foxglove is refused.
TEST(Cli, FoxgloveAddsTheLiveViewInOneProcessOrInTheFirstOfMany) {
  const Result one = run("launch deployments/demo_feedback.yaml --domain 42 --stop-after 1 --single-process --foxglove 0", OCP_SOURCE_DIR);
  ASSERT_EQ(one.status, 0) << one.output;
  EXPECT_NE(one.output.find("foxglove: ws://127.0.0.1:"), std::string::npos) << one.output;
  EXPECT_NE(one.output.find("serves 4 topics"), std::string::npos) << one.output;  // three and /ocp/health
  const Result many = run("launch deployments/demo_feedback.yaml --domain 42 --stop-after 1 --foxglove 0", OCP_SOURCE_DIR);
  ASSERT_EQ(many.status, 0) << many.output;
  EXPECT_NE(many.output.find("[reference] "), std::string::npos) << many.output;
  EXPECT_NE(many.output.find("foxglove: ws://127.0.0.1:"), std::string::npos) << many.output;
  const Result twice = run("launch deployments/demo_feedback.yaml --domain 42 --stop-after 1 --single-process --foxglove 0 "
                           "--set 'components.foxglove={type: ocp.demo.SetPoint}' --set 'processes.reference=[setpoint, foxglove]'", OCP_SOURCE_DIR);
  EXPECT_EQ(twice.status, 2) << twice.output;
  EXPECT_NE(twice.output.find("--foxglove: the deployment already has a component named foxglove"), std::string::npos) << twice.output;
}

TEST(Cli, SetOverridesAreValidatedLikeTheFile) {
  const Result r = run("validate deployments/demo_feedback.yaml --set controller.params.kp=-1", OCP_SOURCE_DIR);
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(has_line(r.output, "--set controller.params.kp=-1: error: components.controller.params.kp: "
                                 "expected a number >= 0, found '-1'"))
      << r.output;
}

TEST(Cli, ValidatePrintsTheMergedDescriptor) {
  const Result r = run("validate -p deployments/demo_feedback.yaml --set plant.params.gain=3", OCP_SOURCE_DIR);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("gain: 3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("deployment demo_feedback is valid: 3 components, 3 topics"), std::string::npos);
}

}  // namespace
