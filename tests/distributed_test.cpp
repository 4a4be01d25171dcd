// Multi-process runs of `ocp launch`, with real processes: placement invariance, a killed
// container, a port that cannot match. Each test uses its own DDS domain.
#include "exe_util.hpp"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using ocp::test::run;
using ocp::test::topics_of;
using ocp::test::slurp;
using ocp::test::start;
using ocp::test::wait_exit;
using ocp::test::wait_for_text;

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kDemo = std::string(OCP_SOURCE_DIR) + "/deployments/demo_feedback.yaml";

std::string tmp(const std::string& name) { return ocp::test::scratch("ocp_dist_", name); }


std::set<std::string> segments() {
  std::set<std::string> s;
  for (const auto& e : fs::directory_iterator("/dev/shm")) s.insert(e.path().string());
  return s;
}

std::set<std::string> mapped() {
  std::set<std::string> s;
  for (const auto& p : fs::directory_iterator("/proc")) {
    const std::string n = p.path().filename().string();
    if (n.empty() || !isdigit(static_cast<unsigned char>(n[0]))) continue;
    std::ifstream maps(p.path() / "maps");
    for (std::string l; std::getline(maps, l);) {
      const auto pos = l.find("/dev/shm/");
      if (pos != std::string::npos) s.insert(l.substr(pos, l.find(' ', pos) - pos));
    }
  }
  return s;
}

TEST(Distributed, ThreeProcessesGiveBitIdenticalTopicsToOneProcess) {
  const std::string single = tmp("single.trace");
  const std::string multi = tmp("multi.trace");
  ASSERT_EQ(run({"launch", kDemo, "--domain", "44", "--stop-after", "5", "--single-process",
                 "--trace", single, "-q"}, tmp("single.out")), 0)
      << slurp(tmp("single.out"));
  ASSERT_EQ(run({"launch", kDemo, "--domain", "44", "--stop-after", "5", "--trace", multi, "-q"},
                tmp("multi.out")), 0)
      << slurp(tmp("multi.out"));
  const auto a = topics_of({single});
  const auto b = topics_of({multi + ".reference", multi + ".control", multi + ".plant"});
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a.at("/demo/measurement").size(), 500u);
  EXPECT_EQ(a.at("/demo/command").size(), 250u);
  EXPECT_EQ(a.at("/demo/setpoint").size(), 50u);
  EXPECT_EQ(a, b);
  // The three processes really ran: one trace file each, with its own topic.
  EXPECT_EQ(topics_of({multi + ".plant"}).count("/demo/measurement"), 1u);
  EXPECT_EQ(topics_of({multi + ".plant"}).size(), 1u);
}

// The simulator, flight computer, target and ground station (start and stop of a component,
// failure injection, pop-up obstacle, target move, end of mission by timeline) in three
// processes and in one.
TEST(Distributed, SimulatorMissionInThreeProcessesIsBitIdenticalToOneProcess) {
  const std::string file = std::string(OCP_SOURCE_DIR) + "/tests/data/ground_and_target.yaml";
  const std::string single = tmp("mission_single.trace");
  const std::string multi = tmp("mission_multi.trace");
  ASSERT_EQ(run({"launch", file, "--domain", "21", "--single-process", "--trace", single, "-q"},
                tmp("mission_single.out")), 0)
      << slurp(tmp("mission_single.out"));
  ASSERT_EQ(run({"launch", file, "--domain", "21", "--trace", multi, "-q"}, tmp("mission_multi.out")), 0)
      << slurp(tmp("mission_multi.out"));
  const auto a = topics_of({single});
  const auto b = topics_of({multi + ".aircraft", multi + ".avionics", multi + ".ground"});
  EXPECT_EQ(a.at("/sim/state").size(), 4511u);  // ended by the timeline at 45.1 s
  EXPECT_EQ(a.at("/ground/commands").size(), 6u);
  EXPECT_EQ(a.at("/target/measurement").size(), 350u);  // started and stopped by the timeline
  EXPECT_EQ(a, b);
}

// The SR-ESMF (interval bounds, QR, one-dimensional searches) on the way-point flight: its
// sets are the same bytes in three processes and in one.
TEST(Distributed, SrEsmfMissionInThreeProcessesIsBitIdenticalToOneProcess) {
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/esmf_waypoint_flight.yaml";
  const std::string single = tmp("esmf_single.trace");
  const std::string multi = tmp("esmf_multi.trace");
  ASSERT_EQ(run({"launch", file, "--domain", "53", "--stop-after", "20", "--single-process", "--trace", single, "-q"},
                tmp("esmf_single.out")), 0)
      << slurp(tmp("esmf_single.out"));
  ASSERT_EQ(run({"launch", file, "--domain", "53", "--stop-after", "20", "--trace", multi, "-q"}, tmp("esmf_multi.out")), 0)
      << slurp(tmp("esmf_multi.out"));
  const auto a = topics_of({single});
  const auto b = topics_of({multi + ".aircraft", multi + ".avionics", multi + ".payload"});
  ASSERT_EQ(a.count("/esmf/set"), 1u);
  EXPECT_EQ(a.at("/esmf/set").size(), 399u);  // 20 Hz from the first full report at 0 s
  EXPECT_EQ(topics_of({multi + ".payload"}).count("/esmf/set"), 1u);
  EXPECT_EQ(a, b);
}

// The pop-up mission (SR-ESMF, SPP, NMPC on NLopt with its per-solve evaluation cap): every
// topic the same bytes in three processes and in one, through the pop-up at 20 s and 10 s of
// the avoidance. The NMPC's status is left out: its solve time is a wall-clock measurement, as
// the health topic's timings are; the rest of it is compared field by field. The evaluator's
// summary file (ocp.eval.Popup, in the avionics process) is the same text in both.
TEST(Distributed, PopupMissionInThreeProcessesIsBitIdenticalToOneProcess) {
  const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/popup_avoidance.yaml";
  const std::string single = tmp("popup_single.trace");
  const std::string multi = tmp("popup_multi.trace");
  ASSERT_EQ(run({"launch", file, "--domain", "57", "--stop-after", "30", "--single-process", "--trace", single, "-q",
                 "--out", tmp("popup_single_out")},
                tmp("popup_single.out")), 0)
      << slurp(tmp("popup_single.out"));
  ASSERT_EQ(run({"launch", file, "--domain", "57", "--stop-after", "30", "--trace", multi, "-q", "--out", tmp("popup_multi_out")},
                tmp("popup_multi.out")), 0)
      << slurp(tmp("popup_multi.out"));
  const std::string summary = slurp(tmp("popup_single_out") + "/popup.summary.yaml");
  EXPECT_NE(summary.find("\nobstacle_seen: 1\n"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\nmin_clearance_m: "), std::string::npos) << summary;
  EXPECT_EQ(slurp(tmp("popup_multi_out") + "/popup.summary.yaml"), summary);
  ASSERT_GT(topics_of({single}).count("/eval/popup"), 0u);
  auto a = topics_of({single});
  auto b = topics_of({multi + ".aircraft", multi + ".avionics", multi + ".payload"});
  ASSERT_EQ(a.count("/nmpc/command"), 1u);
  EXPECT_EQ(a.at("/nmpc/command").size(), 598u);  // 20 Hz from the first set, at 0.05 s
  ASSERT_EQ(a.count("/nmpc/status"), 1u);
  ASSERT_EQ(b.count("/nmpc/status"), 1u);
  ASSERT_EQ(a.at("/nmpc/status").size(), b.at("/nmpc/status").size());
  a.erase("/nmpc/status");
  b.erase("/nmpc/status");
  EXPECT_EQ(a, b);
}

// The pop-up variants: the failure mission (the SR-SPF beside the SR-ESMF, the NMPC started by
// the ground station, its model adapted) to 10 s after the pop-up, and the way-point mission
// (the NMPC's way points to the flight computer) to 10 s after it: every topic but the NMPC's
// status the same bytes in three processes and in one.
TEST(Distributed, PopupVariantsInThreeProcessesAreBitIdenticalToOneProcess) {
  for (const auto& [name, stop] : {std::pair{std::string("popup_avoidance_failure"), std::string("90")},
                                   std::pair{std::string("popup_avoidance_waypoints"), std::string("30")}}) {
    const std::string file = std::string(OCP_SOURCE_DIR) + "/deployments/" + name + ".yaml";
    const std::string single = tmp(name + "_single.trace");
    const std::string multi = tmp(name + "_multi.trace");
    ASSERT_EQ(run({"launch", file, "--domain", "58", "--stop-after", stop, "--single-process", "--trace", single, "-q"},
                  tmp(name + "_single.out")), 0)
        << slurp(tmp(name + "_single.out"));
    ASSERT_EQ(run({"launch", file, "--domain", "58", "--stop-after", stop, "--trace", multi, "-q"}, tmp(name + "_multi.out")), 0)
        << slurp(tmp(name + "_multi.out"));
    auto a = topics_of({single});
    auto b = topics_of({multi + ".aircraft", multi + ".avionics", multi + ".payload"});
    ASSERT_EQ(a.count("/nmpc/status"), 1u) << name;
    ASSERT_EQ(b.count("/nmpc/status"), 1u) << name;
    EXPECT_EQ(a.at("/nmpc/status").size(), b.at("/nmpc/status").size()) << name;
    a.erase("/nmpc/status");
    b.erase("/nmpc/status");
    EXPECT_GT(a.size(), 10u) << name;
    EXPECT_TRUE(a == b) << name << ": the placements' topics differ";
  }
}

// A container stopped (SIGSTOP) for 3 s in a paced lockstep run: the launcher names it within
// supervision.stall_report_s (2 s) of the stall, the run goes on after SIGCONT and ends well,
// and its topics are the bytes of a run that was never stopped.
TEST(Distributed, AStoppedContainerIsReportedByNameAndTheRunResumesUnchanged) {
  const std::string out = tmp("stall.out"), trace = tmp("stall.trace"), plain = tmp("stall_plain.trace");
  const pid_t launcher = start({"launch", kDemo, "--domain", "47", "--stop-after", "8", "--set", "clock.speed=1",
                                "--trace", trace}, out);
  pid_t victim = -1;
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (Clock::now() < deadline && victim < 0) {
    const std::string text = slurp(out);
    std::smatch m;
    if (text.find("; ticking") != std::string::npos && std::regex_search(text, m, std::regex("control \\(pid (\\d+)\\)")))
      victim = std::stoi(m[1]);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GT(victim, 0) << slurp(out);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ASSERT_EQ(kill(victim, SIGSTOP), 0);
  const auto stopped_at = Clock::now();
  double reported_s = -1.0;
  while (Clock::now() - stopped_at < std::chrono::seconds(3)) {
    if (slurp(out).find("not acknowledged for") != std::string::npos) {
      reported_s = std::chrono::duration<double>(Clock::now() - stopped_at).count();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_until(stopped_at + std::chrono::seconds(3));
  ASSERT_EQ(kill(victim, SIGCONT), 0);
  const int status = wait_exit(launcher);
  const std::string text = slurp(out);
  EXPECT_EQ(status, 0) << text;
  ASSERT_GE(reported_s, 0.0) << text;
  EXPECT_LE(reported_s, 2.0 + 0.3) << text;  // the bound, the launcher's 2 ms checks and this poll
  EXPECT_NE(text.find("by: control (stopped or hung?)"), std::string::npos) << text;
  EXPECT_NE(text.find("1 stalled tick(s) reported"), std::string::npos) << text;
  std::printf("stall reported %.3f s after SIGSTOP\n", reported_s);
  ASSERT_EQ(run({"launch", kDemo, "--domain", "47", "--stop-after", "8", "--trace", plain, "-q"}, tmp("stall_plain.out")), 0);
  EXPECT_EQ(topics_of({trace + ".reference", trace + ".control", trace + ".plant"}),
            topics_of({plain + ".reference", plain + ".control", plain + ".plant"}));
}

TEST(Distributed, AKilledContainerIsReportedWithinASecondAndNothingIsLeft) {
  const auto before = segments();
  const std::string out = tmp("kill.out");
  const pid_t launcher = start({"launch", kDemo, "--domain", "45", "--stop-after", "600",
                                "--set", "clock.speed=1"}, out);
  // Wait for the run to tick, then find the control container's pid in the start-up line.
  pid_t victim = -1;
  std::vector<pid_t> all;
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (Clock::now() < deadline) {
    const std::string text = slurp(out);
    if (text.find("; ticking") != std::string::npos) {
      std::smatch m;
      std::regex re("(\\w+) \\(pid (\\d+)\\)");
      for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it) {
        const pid_t p = std::stoi((*it)[2]);
        all.push_back(p);
        if ((*it)[1] == "control") victim = p;
      }
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GT(victim, 0) << slurp(out);
  ASSERT_EQ(all.size(), 3u);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(kill(victim, SIGKILL), 0);
  const auto killed_at = Clock::now();
  const std::string report = "process control was killed by signal 9 (SIGKILL)";
  double reported_s = -1;
  while (Clock::now() - killed_at < std::chrono::seconds(10)) {
    if (slurp(out).find(report) != std::string::npos) {
      reported_s = std::chrono::duration<double>(Clock::now() - killed_at).count();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const int status = wait_exit(launcher);
  const std::string text = slurp(out);
  EXPECT_NE(status, 0) << text;
  ASSERT_GE(reported_s, 0) << text;
  EXPECT_LE(reported_s, 1.0) << "the death was reported after " << reported_s << " s";
  std::printf("death reported %.3f s after the kill\n", reported_s);
  EXPECT_NE(text.find("stopped the other processes"), std::string::npos) << text;
  for (const pid_t p : all) EXPECT_NE(kill(p, 0), 0) << "process " << p << " is still there";
  // Every Fast DDS segment created during the run is gone, unless a live process (another test
  // running in parallel) maps it.
  // (A segment's lock file "X_el" is never mapped and semaphores "sem.X_mutex" go with X.)
  const auto now_mapped = mapped();
  auto segment_of = [](std::string f) {
    if (f.size() > 3 && f.compare(f.size() - 3, 3, "_el") == 0) f.erase(f.size() - 3);
    const auto slash = f.rfind('/');
    if (f.compare(slash + 1, 4, "sem.") == 0) {
      f.erase(slash + 1, 4);
      if (f.size() > 6 && f.compare(f.size() - 6, 6, "_mutex") == 0) f.erase(f.size() - 6);
    }
    return f;
  };
  std::vector<std::string> suspects;
  for (const auto& f : segments()) {
    if (before.count(f)) continue;
    if (!now_mapped.count(f) && !now_mapped.count(segment_of(f))) suspects.push_back(f);
  }
  // A process of a test running in parallel may be between unmapping and removing its own
  // segment: a real leftover is still there, unmapped, a moment later.
  if (!suspects.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto later_mapped = mapped();
  for (const auto& f : suspects)
    EXPECT_TRUE(!fs::exists(f) || later_mapped.count(f) || later_mapped.count(segment_of(f)))
        << "left behind: " << f;
}

TEST(Distributed, SigintEndsEveryProcessInOrder) {
  const auto before = segments();
  const std::string out = tmp("sigint.out");
  const pid_t launcher = start({"launch", kDemo, "--domain", "50", "--stop-after", "600",
                                "--set", "clock.speed=1"}, out);
  wait_for_text(out, "; ticking");
  ASSERT_NE(slurp(out).find("; ticking"), std::string::npos) << slurp(out);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(kill(launcher, SIGINT), 0);
  const int status = wait_exit(launcher);
  const std::string text = slurp(out);
  EXPECT_EQ(status, 130) << text;
  EXPECT_NE(text.find("across 3 processes; interrupted"), std::string::npos) << text;
  // Each container ended through the last tick (its health table and summary were printed).
  for (const char* p : {"[reference]   setpoint.step", "[control]   controller.step", "[plant]   plant.step"})
    EXPECT_NE(text.find(p), std::string::npos) << p << "\n" << text;
  EXPECT_EQ(text.find("killed by signal"), std::string::npos) << text;
  // A clean shutdown leaves nothing in /dev/shm that nobody uses.
  const auto now_mapped = mapped();
  for (const auto& f : segments()) {
    if (before.count(f) || f.find("_el") != std::string::npos || f.find("sem.") != std::string::npos) continue;
    EXPECT_TRUE(now_mapped.count(f)) << "left behind: " << f;
  }
}

// Real time across processes: SIGINT ends the run with 130 as in lockstep, and a ground
// end_mission (the ground process ends by itself) is a requested stop, status 0.
TEST(Distributed, RealTimeSigintGives130AndAnEndMissionGivesZero) {
  {
    const std::string out = tmp("rt_sigint.out");
    const pid_t launcher = start({"launch", kDemo, "--domain", "57", "--stop-after", "600", "--set", "clock.mode=realtime",
                                  "--set", "clock.speed=1"}, out);
    wait_for_text(out, "; starting");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    ASSERT_EQ(kill(launcher, SIGINT), 0);
    const int status = wait_exit(launcher);
    const std::string text = slurp(out);
    EXPECT_EQ(status, 130) << text;
    EXPECT_NE(text.find("across 3 processes; interrupted"), std::string::npos) << text;
  }
  {
    const std::string out = tmp("rt_end_mission.out");
    const std::string mission = std::string(OCP_SOURCE_DIR) + "/tests/data/ground_and_target.yaml";
    const pid_t launcher = start({"launch", mission, "--domain", "58", "-q", "--set", "clock.mode=realtime", "--set", "clock.speed=5",
                                  "--set", "components.ground.params.timeline=[{at_s: 2, command: end_mission}]"}, out);
    const int status = wait_exit(launcher);
    const std::string text = slurp(out);
    EXPECT_EQ(status, 0) << text;
    // The request comes with ground's heartbeat, or with its exit when that is first.
    EXPECT_NE(text.find("stop requested by a component"), std::string::npos) << text;
  }
}

// The containers inherit nothing of the launcher's but their stdout and stderr: no DDS socket,
// no shared-memory lock file.
TEST(Distributed, ContainersInheritNoSocketOrSharedMemoryFileOfTheLauncher) {
  const std::string out = tmp("inherit.out");
  const pid_t launcher = start({"launch", kDemo, "--domain", "59", "--stop-after", "600", "--set", "clock.mode=realtime",
                                "--set", "clock.speed=1"}, out);
  wait_for_text(out, "; starting");
  ASSERT_NE(slurp(out).find("; starting"), std::string::npos) << slurp(out);
  auto shared = [](pid_t pid) {  // the sockets and /dev/shm files a process holds
    std::set<std::string> held;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec)) {
      const std::string target = fs::read_symlink(e.path(), ec).string();
      if (target.rfind("socket:", 0) == 0 || target.find("/dev/shm/") != std::string::npos) held.insert(target);
    }
    return held;
  };
  const std::set<std::string> mine = shared(launcher);
  EXPECT_FALSE(mine.empty());
  int children = 0;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream st(e.path() / "stat");
    std::string comm, state;
    int pid = 0, ppid = 0;
    if (!(st >> pid >> comm >> state >> ppid) || ppid != launcher) continue;
    ++children;
    for (const std::string& h : shared(pid)) EXPECT_EQ(mine.count(h), 0u) << "process " << pid << " holds the launcher's " << h;
  }
  EXPECT_EQ(children, 3);
  ASSERT_EQ(kill(launcher, SIGINT), 0);
  EXPECT_EQ(wait_exit(launcher), 130) << slurp(out);
}

TEST(Distributed, APortThatCannotMatchFailsTheStartNamingIt) {
  const std::string out = tmp("unmatched.out");
  const int status = run({"launch", std::string(OCP_SOURCE_DIR) + "/tests/data/unmatched_required.yaml",
                          "--domain", "46", "--match-timeout", "1"}, out);
  const std::string text = slurp(out);
  EXPECT_NE(status, 0) << text;
  EXPECT_NE(text.find("[monitor] error: ports not matched after 1 s in process monitor:"), std::string::npos) << text;
  EXPECT_NE(text.find("[monitor]   stats.in on /external/sensor (0 of 1 writers)"), std::string::npos) << text;
  EXPECT_NE(text.find("process monitor exited with status 1"), std::string::npos) << text;
  EXPECT_EQ(text.find("ticking"), std::string::npos) << "the run must not start";
}

TEST(Distributed, APortThatCannotMatchFailsASingleProcessStartToo) {
  const std::string out = tmp("unmatched1.out");
  const int status = run({"launch", std::string(OCP_SOURCE_DIR) + "/tests/data/unmatched_required.yaml",
                          "--domain", "47", "--match-timeout", "1", "--single-process"}, out);
  const std::string text = slurp(out);
  EXPECT_EQ(status, 1) << text;
  EXPECT_NE(text.find("stats.in on /external/sensor (0 of 1 writers)"), std::string::npos) << text;
}

// SIGINT while the ports match in one process ends the start there, with 130 (it was ignored
// until the match timeout).
TEST(Distributed, SigintWhileThePortsMatchEndsTheStart) {
  const std::string out = tmp("unmatched_sigint.out");
  const pid_t launcher = start({"launch", std::string(OCP_SOURCE_DIR) + "/tests/data/unmatched_required.yaml", "--domain", "48",
                                "--match-timeout", "600", "--single-process"}, out);
  wait_for_text(out, "components in one process");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(kill(launcher, SIGINT), 0);
  const int status = wait_exit(launcher);  // a 600 s match timeout: only the interrupt ends it
  const std::string text = slurp(out);
  EXPECT_EQ(status, 130) << text;
  EXPECT_NE(text.find("interrupted while the ports matched, before the start"), std::string::npos) << text;
}

TEST(Distributed, TopicsAndEchoInspectARunningRealTimeDeployment) {
  const std::string out = tmp("rt.out");
  // 10 s of real time: `topics` listens 3 s and `echo` then needs its writer and two samples,
  // which on a loaded machine took longer than the 6 s this ran before.
  const pid_t launcher = start({"launch", kDemo, "--domain", "48", "--stop-after", "10", "--set",
                                "clock.mode=realtime", "--set", "clock.speed=1"}, out);
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  while (Clock::now() < deadline && slurp(out).find("starting") == std::string::npos)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_NE(slurp(out).find("starting"), std::string::npos) << slurp(out);

  const std::string topics = tmp("topics.out");
  ASSERT_EQ(run({"topics", "--domain", "48"}, topics), 0) << slurp(topics);
  const std::string t = slurp(topics);
  // topic, type, rate, writers, readers: one line per topic, processes by name.
  EXPECT_TRUE(std::regex_search(t, std::regex(
      "/demo/measurement +ocp::msg::Signal +[0-9.]+ Hz +demo_feedback/plant +demo_feedback/control")))
      << t;
  EXPECT_TRUE(std::regex_search(t, std::regex(
      "/demo/setpoint +ocp::msg::Signal +[0-9.]+ Hz +demo_feedback/reference +demo_feedback/control")))
      << t;
  EXPECT_NE(t.find("/ocp/health"), std::string::npos) << t;

  const std::string echo = tmp("echo.out");
  ASSERT_EQ(run({"echo", "/demo/measurement", "--domain", "48", "-n", "2"}, echo), 0) << slurp(echo);
  const std::string e = slurp(echo);
  EXPECT_NE(e.find("---\nheader:\n  stamp_ns: "), std::string::npos) << e;
  EXPECT_NE(e.find("\nsize: 1\nvalue: ["), std::string::npos) << e;
  EXPECT_NE(e.rfind("---\n"), e.find("---\n")) << "two samples expected:\n" << e;
  EXPECT_EQ(wait_exit(launcher), 0) << slurp(out);
  const std::string text = slurp(out);
  EXPECT_NE(text.find("real time: 1 rate groups (100 Hz)"), std::string::npos) << text;
  EXPECT_NE(text.find("stop.after_s reached"), std::string::npos) << text;
}

// Multi-host readiness on one host: the same deployment, discovering through a Fast DDS
// discovery server instead of the initial peers, set from the command line only.
TEST(Distributed, ProcessesDiscoverEachOtherThroughADiscoveryServer) {
  if (std::system("command -v fast-discovery-server >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "fast-discovery-server (package fastdds-tools) not installed";
  const std::string server_out = tmp("server.out");
  const pid_t server = fork();
  if (server == 0) {
    FILE* f = std::fopen(server_out.c_str(), "w");
    dup2(fileno(f), STDOUT_FILENO);
    dup2(fileno(f), STDERR_FILENO);
    execlp("fast-discovery-server", "fast-discovery-server", "-i", "0", "-l", "127.0.0.1", "-p", "11849",
           nullptr);
    _exit(127);
  }
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  while (Clock::now() < deadline && slurp(server_out).find("Server is running") == std::string::npos)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const std::string out = tmp("ds.out");
  const int status = run({"launch", kDemo, "--domain", "49", "--stop-after", "2", "-q", "--set",
                          "dds.discovery_server=127.0.0.1:11849"}, out);
  kill(server, SIGINT);  // the server's clean exit removes its shared-memory segments
  int st = 0;
  waitpid(server, &st, 0);
  EXPECT_EQ(status, 0) << slurp(out) << slurp(server_out);
  EXPECT_NE(slurp(out).find("200 ticks"), std::string::npos) << slurp(out);
  // Without the server, nothing is discovered: the start fails instead.
  const std::string out2 = tmp("ds2.out");
  const int status2 = run({"launch", kDemo, "--domain", "49", "--stop-after", "2", "-q", "--match-timeout",
                           "1", "--set", "dds.discovery_server=127.0.0.1:11849"}, out2);
  EXPECT_NE(status2, 0) << slurp(out2);
}

}  // namespace
