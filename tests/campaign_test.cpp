// `ocp campaign` (docs/evaluation.md) through the executable, as a user runs it: a campaign of
// pop-up runs in parallel judged by the evaluator's summaries, an impossible criterion that
// fails naming the run and the value, a killed campaign that resumes without running finished
// runs again, and bad campaign files that are located errors with nothing started.
#include "exe_util.hpp"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

namespace ocp::test {
namespace {

namespace fs = std::filesystem;

std::string tmp(const std::string& name) { return scratch("ocp_campaign_", name); }

const std::string kPopup = std::string(OCP_SOURCE_DIR) + "/deployments/popup_avoidance.yaml";

/// A campaign file of `seeds` pop-up runs cut to 25 s (the obstacle appears at 20 s).
std::string campaign_file(const std::string& name, int seeds, const std::string& criteria, int domain) {
  const std::string path = tmp(name + ".yaml");
  std::ofstream(path) << "campaign: " << name << "\n"
                      << "deployment: " << kPopup << "\n"
                      << "set: [stop.after_s=25]\n"
                      << "domain: " << domain << "\n"
                      << "matrix:\n  seeds: {from: 1, count: " << seeds << "}\n"
                      << "  variants:\n    - {name: calm, set: [components.sim.params.wind.turbulence=none]}\n"
                      << "    - {name: light, set: []}\n"
                      << "criteria:\n" << criteria;
  return path;
}

int count_lines_with(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(Campaign, EightRunsInParallelPassWithATableOfEveryCriterion) {
  const std::string file = campaign_file("eight", 4, "  - popup.min_clearance_m > 0\n  - popup.boxes_holding == popup.boxes\n"
                                                     "  - popup.obstacle_seen == 1\n", 210);
  const std::string out = tmp("eight.out");
  ASSERT_EQ(run({"campaign", file, "-j", "2", "--out", tmp("eight")}, out), 0) << slurp(out);
  const std::string o = slurp(out);
  EXPECT_NE(o.find("8 runs (2 variants x 4 seeds)"), std::string::npos) << o;
  EXPECT_NE(o.find("8 of 8 runs pass every criterion"), std::string::npos) << o;
  const std::string csv = slurp(tmp("eight") + "/results.csv");
  EXPECT_EQ(count_lines_with(csv, "\n"), 9) << csv;  // header + 8 runs
  EXPECT_EQ(count_lines_with(csv, ",pass,pass\n"), 8) << csv;  // the last criterion and the run
  EXPECT_NE(csv.find("calm_seed3,calm,3,0,"), std::string::npos) << csv;
  EXPECT_NE(slurp(tmp("eight") + "/results.md").find("| light_seed4 | 0 |"), std::string::npos);
  // Each run's evaluator summary is where the table's values come from.
  const std::string summary = slurp(tmp("eight") + "/runs/light_seed2/popup.summary.yaml");
  EXPECT_NE(summary.find("min_clearance_m: "), std::string::npos) << summary;
  EXPECT_NE(summary.find("obstacle_seen: 1\n"), std::string::npos) << summary;
}

TEST(Campaign, AnImpossibleCriterionFailsNamingTheRunAndTheValue) {
  const std::string file = campaign_file("impossible", 1, "  - popup.min_clearance_m > 1000\n  - popup.sets > 0\n", 212);
  const std::string out = tmp("impossible.out");
  ASSERT_EQ(run({"campaign", file, "-j", "2", "--out", tmp("impossible")}, out), 1) << slurp(out);
  const std::string o = slurp(out);
  EXPECT_NE(o.find("FAIL calm_seed1: popup.min_clearance_m > 1000: popup.min_clearance_m = "), std::string::npos) << o;
  EXPECT_NE(o.find("FAIL light_seed1: popup.min_clearance_m > 1000: popup.min_clearance_m = "), std::string::npos) << o;
  EXPECT_EQ(o.find("popup.sets > 0:"), std::string::npos) << o;  // that one held
  EXPECT_NE(o.find("0 of 2 runs pass every criterion"), std::string::npos) << o;
}

TEST(Campaign, AKilledCampaignResumesWithoutRunningFinishedRunsAgain) {
  const std::string file = campaign_file("resumed", 3, "  - popup.obstacle_seen == 1\n", 214);
  const std::string dir = tmp("resumed"), out = tmp("resumed.out");
  const pid_t pid = start({"campaign", file, "-j", "1", "--out", dir}, out);
  // Kill it (SIGKILL: no clean-up of its own) once two runs have finished.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  const auto finished = [&] {
    int n = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir + "/runs", ec)) n += fs::exists(e.path() / "status");
    return n;
  };
  while (finished() < 2 && std::chrono::steady_clock::now() < deadline && waitpid(pid, nullptr, WNOHANG) == 0)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_GE(finished(), 2) << slurp(out);
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  EXPECT_EQ(wait_exit(pid), 128 + SIGKILL);
  const int before = finished();
  ASSERT_LT(before, 6);
  std::map<std::string, fs::file_time_type> stamps;
  for (const auto& e : fs::directory_iterator(dir + "/runs"))
    if (fs::exists(e.path() / "status")) stamps[e.path().filename().string()] = fs::last_write_time(e.path() / "status");
  // The run that was going died with the campaign (its children get a parent-death signal):
  // gone soon, and interrupted, not run to its end.
  bool outlived = true;
  for (int i = 0; i < 200 && outlived; ++i) {  // ([s]: the pattern does not match the shell that runs pgrep)
    outlived = std::system("pgrep -f 'ocp_campaign_.*/resumed/run[s]/' >/dev/null") == 0;
    if (outlived) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_FALSE(outlived) << "a run outlived the campaign";
  int interrupted = 0;
  for (const auto& e : fs::directory_iterator(dir + "/runs")) {
    if (fs::exists(e.path() / "status")) continue;
    const std::string o = slurp((e.path() / "output.txt").string());
    EXPECT_EQ(o.find("stop.after_s reached"), std::string::npos) << e.path() << " ran to its end:\n" << o;
    ++interrupted;
  }
  EXPECT_LE(interrupted, 1);  // none if it was killed between two runs
  const std::string out2 = tmp("resumed2.out");
  ASSERT_EQ(run({"campaign", file, "-j", "2", "--out", dir}, out2), 0) << slurp(out2);
  const std::string o = slurp(out2);
  EXPECT_NE(o.find(std::to_string(before) + " finished before, " + std::to_string(6 - before) + " to run"), std::string::npos) << o;
  EXPECT_NE(o.find("6 of 6 runs pass every criterion"), std::string::npos) << o;
  for (const auto& [run_id, t] : stamps)
    EXPECT_EQ(fs::last_write_time(dir + "/runs/" + run_id + "/status"), t) << run_id << " was run again";
}

// Bad campaign files: a located error each, exit 2, no run started (no output directory).
TEST(Campaign, BadFilesAreLocatedErrorsAndNothingStarts) {
  struct Case {
    std::string name, text, expect;
  };
  const std::string head = "campaign: bad\ndeployment: " + kPopup + "\n";
  const std::vector<Case> cases = {
      {"unknown_key", head + "seeds: [1]\n",
       "unknown_key.yaml:3:1: error: seeds: expected one of the keys campaign, description, deployment, set, single_process, domain, matrix, criteria, found the unknown key 'seeds'"},
      {"criterion", head + "criteria: [popup.min_clearance_m >> 0]\n",
       "criterion.yaml:3:12: error: criteria: expected <instance>.<measure> <op> <number or instance.measure>, op one of > >= < <= == !=, found 'popup.min_clearance_m >> 0'"},
      {"no_instance", head + "criteria: [\"nobody.min_clearance_m > 0\"]\n",
       "no_instance.yaml:3:12: error: criteria: expected a measure of an instance of the deployment (variant default), found 'nobody.min_clearance_m': no instance nobody"},
      {"seed", head + "matrix: {seeds: [1, -2]}\n",
       "seed.yaml:3:21: error: matrix.seeds: expected a list of seeds (integers >= 0) or {from: S, count: N}, found '-2'"},
      {"no_deployment", "campaign: bad\ndeployment: nowhere.yaml\n",
       "no_deployment.yaml:2:13: error: deployment: expected an existing deployment file, found '"},
      {"bad_set", head + "matrix: {variants: [{name: v, set: [components.sim.params.wind.speed_mps=fast]}]}\n",
       "error: variant v: components.sim.params.wind.speed_mps"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string file = tmp(c.name + ".yaml");
    std::ofstream(file) << c.text;
    const std::string out = tmp(c.name + ".out");
    EXPECT_EQ(run({"campaign", file, "--out", tmp(c.name + "_dir")}, out), 2) << slurp(out);
    const std::string o = slurp(out);
    EXPECT_NE(o.find(c.expect), std::string::npos) << o;
    EXPECT_NE(o.find("nothing was started"), std::string::npos) << o;
    EXPECT_FALSE(fs::exists(tmp(c.name + "_dir"))) << "a run started";
  }
}

}  // namespace
}  // namespace ocp::test
