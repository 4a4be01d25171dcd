// Recording and replay through the `ocp` executable, in real processes: the
// descriptor's record: section, `ocp record` attached to a running deployment, the replayer
// standing in for the simulator, `ocp replay`, and regression tests by `ocp compare` against a
// golden recording in tests/data/recordings. Each test uses its own DDS domain.
#include <ocp/mcap.hpp>
#include <ocp/mcap_compare.hpp>
#include <ocp/serialized_port.hpp>

#include "exe_util.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using ocp::test::run;
using ocp::test::slurp;
using ocp::test::start;
using ocp::test::wait_exit;

namespace fs = std::filesystem;

const std::string kSrc = OCP_SOURCE_DIR;
const std::string kGolden = kSrc + "/tests/data/recordings/tracker_run.mcap";

std::string tmp(const std::string& name) { return ocp::test::scratch("ocp_rec_", name); }

std::string write(const std::string& name, const std::string& text) {
  const std::string p = tmp(name);
  std::ofstream(p) << text;
  return p;
}


// The simulator mission of ground_and_target, every topic recorded.
std::string record_all_descriptor() {
  return write("record_all.yaml", "extends: " + kSrc + "/tests/data/ground_and_target.yaml\n"
                                  "record: {topics: [\"*\"], exclude: [/ocp/health], file: all.mcap, compression: zstd}\n");
}

TEST(Recording, LockstepRecordingIsTheSameFileInFourProcessesAndInOne) {
  const std::string file = record_all_descriptor();
  const std::string multi = tmp("multi"), single = tmp("single");
  ASSERT_EQ(run({"launch", file, "--domain", "32", "--out", multi, "-q"}, tmp("multi.out")), 0) << slurp(tmp("multi.out"));
  ASSERT_EQ(run({"launch", file, "--domain", "32", "--out", single, "--single-process", "-q"}, tmp("single.out")), 0)
      << slurp(tmp("single.out"));
  const std::string a = multi + "/all.mcap", b = single + "/all.mcap";
  // Byte for byte: chunk boundaries follow logical time and sizes only.
  const std::string bytes_a = slurp(a), bytes_b = slurp(b);
  EXPECT_GT(bytes_a.size(), 100000u);
  EXPECT_TRUE(bytes_a == bytes_b) << "the files differ (" << bytes_a.size() << " and " << bytes_b.size() << " bytes)";
  const ocp::CompareResult cmp = ocp::compare_recordings(a, b);
  EXPECT_TRUE(cmp.equal) << cmp.report();

  ocp::McapReader r(a);
  EXPECT_TRUE(r.verify().empty());
  // Every topic of the deployment with a writer: the simulator's, the autopilot's, the target's,
  // the tracker's, the ground station's; not the framework's health (excluded: its task
  // timings differ from run to run).
  for (const char* t : {"/sim/state", "/sim/sensors", "/ap/surfaces", "/target/measurement", "/tracker/target",
                        "/ground/commands", "/ground/obstacles"})
    EXPECT_NE(r.find_channel(t), nullptr) << t;
  EXPECT_EQ(r.find_channel("/ocp/health"), nullptr);
  for (const auto& [id, ch] : r.channels()) {
    EXPECT_EQ(ch.message_encoding, "cdr");
    const auto& s = r.schemas().at(ch.schema_id);
    EXPECT_EQ(s.encoding, "omgidl");
    EXPECT_EQ(s.name, ch.metadata.at("ocp.type"));
    EXPECT_NE(s.data.find("struct Header"), std::string::npos) << s.name;  // self-contained IDL
  }
  // The states of ticks 0 .. 4509 (the run ended by the timeline after tick 4510, whose samples
  // no task sees, docs/recording.md), log time = the header's stamp = logical time of the tick
  // that published it.
  std::uint64_t states = 0;
  bool stamps_ok = true;
  r.read({.topics = {"/sim/state"}}, [&](const ocp::McapMessageView& m) {
    std::vector<std::uint8_t> bytes(m.data, m.data + m.size);
    ocp::TimeNs stamp = -1;
    stamps_ok = stamps_ok && ocp::read_header(bytes, &stamp, nullptr, nullptr) &&
                static_cast<std::uint64_t>(stamp) == m.log_time_ns && m.log_time_ns == states * 10'000'000ull;
    ++states;
  });
  EXPECT_EQ(states, 4510u);
  EXPECT_TRUE(stamps_ok);
  // Metadata: the descriptor as run (after extends:), the seed, the framework version.
  const auto meta = r.metadata();
  ASSERT_EQ(meta.size(), 1u);
  EXPECT_EQ(meta[0].name, "ocp.deployment");
  EXPECT_EQ(meta[0].metadata.at("deployment"), "ground_and_target");
  EXPECT_EQ(meta[0].metadata.at("seed"), "1");
  EXPECT_FALSE(meta[0].metadata.at("framework_version").empty());
  const std::string& descriptor = meta[0].metadata.at("descriptor");
  EXPECT_NE(descriptor.find("ocp.aircraft_sim.Aircraft"), std::string::npos);  // from the extended base
  EXPECT_NE(descriptor.find("popup_obstacle"), std::string::npos);
  EXPECT_EQ(descriptor.find("extends"), std::string::npos);
}

// The golden recording's target measurements and sensor reports (the GPS fixes the tracker
// measures from) replayed into the tracker: its output is the
// recorded one, bit for bit (the replayer keeps the logical times, seq and source ids).
TEST(Recording, ReplayedMeasurementsReproduceTheTrackerBitForBit) {
  const std::string out = tmp("replay");
  ASSERT_EQ(run({"launch", kSrc + "/tests/data/replay_tracker.yaml", "--domain", "33", "--out", out, "-q"},
                tmp("replay.out")), 0)
      << slurp(tmp("replay.out"));
  const std::string got = out + "/replay_tracker.mcap";
  // Within the tolerances file (1e-9), with `ocp compare` as a user runs it...
  ASSERT_EQ(run({"compare", kGolden, got, "-t", kSrc + "/tests/data/replay_tracker_tolerances.yaml"}, tmp("cmp.out")), 0)
      << slurp(tmp("cmp.out"));
  EXPECT_NE(slurp(tmp("cmp.out")).find("recordings agree: 1 topics, 399 messages compared"), std::string::npos)
      << slurp(tmp("cmp.out"));
  // ... and exactly: no tolerance at all on the tracker's output.
  ocp::CompareTolerances exact;
  exact.ignore_topics = {"/target/measurement", "/sim/sensors"};
  const ocp::CompareResult cmp = ocp::compare_recordings(kGolden, got, exact);
  EXPECT_TRUE(cmp.equal) << cmp.report();
  EXPECT_EQ(cmp.topics.at("/tracker/target").max_abs_difference, 0.0);
}

// A recording with a corrupt chunk: the replay publishes what comes before it, then fails, and
// the run's exit status says so (it used to end "degraded" with status 0).
TEST(Recording, ACorruptChunkFailsTheReplayAndTheRunsExitStatus) {
  const std::string bad = tmp("corrupt.mcap");
  std::filesystem::copy_file(kGolden, bad, std::filesystem::copy_options::overwrite_existing);
  std::uint64_t at = 0;
  {
    const ocp::McapReader r(kGolden);
    ASSERT_GE(r.chunk_indexes().size(), 3u);
    const ocp::McapChunkIndex& c = r.chunk_indexes()[r.chunk_indexes().size() / 2];
    at = c.chunk_start_offset + c.chunk_length / 2;  // inside the chunk's records
  }
  {
    std::fstream f(bad, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(at));
    const char b = static_cast<char>(f.get());
    f.seekp(static_cast<std::streamoff>(at));
    f.put(static_cast<char>(b ^ 0x5a));
  }
  const std::string out = tmp("corrupt_out");
  const int status = run({"launch", kSrc + "/tests/data/replay_tracker.yaml", "--domain", "33", "--out", out,
                          "--set", "components.replay.params.file=" + bad},
                         tmp("corrupt.out"));
  const std::string text = slurp(tmp("corrupt.out"));
  EXPECT_EQ(status, 1) << text;
  EXPECT_NE(text.find("cannot be read past log time"), std::string::npos) << text;
  // What came before the corrupt chunk was replayed (the tracker ran on it).
  const ocp::McapReader got(out + "/replay_tracker.mcap");
  EXPECT_GT(got.statistics().message_count, 10u);
}

// A deliberately changed parameter (the tracker's process noise, 0.5 -> 0.6 m/s^2) fails the
// comparison, and the report names the first divergence: topic, time, message, field, values.
TEST(Recording, AChangedParameterFailsTheComparisonWithAReadableFirstDivergence) {
  const std::string out = tmp("replay_changed");
  ASSERT_EQ(run({"launch", kSrc + "/tests/data/replay_tracker.yaml", "--domain", "34", "--out", out, "-q",
                 "--set", "components.tracker.params.accel_sigma_mps2=0.6"},
                tmp("replay_changed.out")), 0)
      << slurp(tmp("replay_changed.out"));
  EXPECT_EQ(run({"compare", kGolden, out + "/replay_tracker.mcap", "-t",
                 kSrc + "/tests/data/replay_tracker_tolerances.yaml"}, tmp("cmp_changed.out")), 1);
  const std::string report = slurp(tmp("cmp_changed.out"));
  // The first estimate (t = 5.2 s: the track initialized from the measurement of 5.1 s and
  // predicted to its publication time) is the first one the process noise touches.
  EXPECT_NE(report.find("first divergence: topic /tracker/target at t = 5.200 s (message 0), field sqrt_covariance[0]: A "),
            std::string::npos) << report;
  EXPECT_NE(report.find("tolerance abs 1e-09"), std::string::npos) << report;
}

// The replayer stands in for the simulator and the autopilot: their recorded sensor report and
// surface commands drive the SR-SPF, whose estimates equal those of the original run.
TEST(Recording, ReplayReplacesTheSimulatorForTheEstimator) {
  const std::string base = kSrc + "/deployments/aero_estimation.yaml";
  const std::string rec = write("aero_record.yaml",
      "extends: " + base + "\nstop: {after_s: 20}\n"
      "record: {topics: [/sim/sensors, /ap/surfaces, /spf/estimate], file: aero.mcap, compression: zstd}\n");
  const std::string out1 = tmp("aero1");
  ASSERT_EQ(run({"launch", rec, "--domain", "35", "--out", out1, "-q"}, tmp("aero1.out")), 0) << slurp(tmp("aero1.out"));
  // The same deployment with the simulator, the autopilot and the two-step filter taken out
  // and the replayer put in: the estimator keeps its parameters (guesses, process noise).
  const std::string rep = write("aero_replay.yaml",
      "extends: " + base + "\ndeployment: aero_replay\nstop: {after_s: 20}\nprocesses: null\n"
      "components:\n  sim: null\n  autopilot: null\n  two_step: null\n"
      "  replay:\n    type: ocp.recorder.Replayer\n    tasks: {replay: {rate_hz: 100}}\n"
      "    params: {file: " + out1 + "/aero.mcap, topics: [/sim/sensors, /ap/surfaces]}\n"
      "record: {topics: [/spf/estimate], file: aero.mcap}\n");
  ASSERT_EQ(run({"launch", rep, "--domain", "35", "--out", tmp("aero2"), "-q"}, tmp("aero2.out")), 0)
      << slurp(tmp("aero2.out"));
  ocp::CompareTolerances t;
  t.ignore_topics = {"/sim/sensors", "/ap/surfaces"};
  const ocp::CompareResult cmp = ocp::compare_recordings(out1 + "/aero.mcap", tmp("aero2") + "/aero.mcap", t);
  EXPECT_TRUE(cmp.equal) << cmp.report();
  ASSERT_TRUE(cmp.topics.count("/spf/estimate"));
  EXPECT_GE(cmp.topics.at("/spf/estimate").compared, 390u);  // 20 s at 20 Hz
}

// An evaluator on a replay: the pursuit evaluator (ocp.eval.Pursuit) fed from a recording of the
// truth and the track, with the simulators, the tracker, the planner and the autopilot taken
// out, writes the measures the live run's evaluator wrote.
TEST(Recording, AnEvaluatorOnAReplayWritesTheMeasuresOfTheLiveRun) {
  const std::string base = kSrc + "/deployments/target_pursuit.yaml";
  const std::string topics = "[/sim/state, /target/truth, /tracker/target]";
  const std::string rec = write("pursuit_record.yaml", "extends: " + base + "\nstop: {after_s: 60}\n"
                                "record: {topics: " + topics + ", file: pursuit.mcap}\n");
  const std::string out1 = tmp("pursuit1");
  ASSERT_EQ(run({"launch", rec, "--domain", "56", "--out", out1, "-q", "--single-process"}, tmp("pursuit1.out")), 0)
      << slurp(tmp("pursuit1.out"));
  const std::string rep = write("pursuit_replay.yaml",
      "extends: " + base + "\ndeployment: pursuit_replay\nstop: {after_s: 60}\nprocesses: null\n"
      "components:\n  sim: null\n  target: null\n  tracker: null\n  spp: null\n  autopilot: null\n"
      "  replay:\n    type: ocp.recorder.Replayer\n    tasks: {replay: {rate_hz: 100}}\n"
      "    params: {file: " + out1 + "/pursuit.mcap, topics: " + topics + "}\n");
  const std::string out2 = tmp("pursuit2");
  ASSERT_EQ(run({"launch", rep, "--domain", "56", "--out", out2, "-q"}, tmp("pursuit2.out")), 0) << slurp(tmp("pursuit2.out"));
  const auto measures = [](const std::string& path) {  // the file without its first line (it names the deployment)
    const std::string text = slurp(path);
    return text.substr(std::min(text.size(), text.find('\n') + 1));
  };
  const std::string live = measures(out1 + "/pursuit.summary.yaml");
  EXPECT_NE(live.find("passes: 1\n"), std::string::npos) << live;  // the first rendezvous, about 40 s in
  EXPECT_NE(live.find("pass1_miss_m: "), std::string::npos) << live;
  EXPECT_EQ(measures(out2 + "/pursuit.summary.yaml"), live);
}

// align: first_message: the window's first selected message goes out at run time
// time_shift_s, the rest keep their spacing (log time L at run time L - L_first + shift).
TEST(Recording, AlignFirstMessageStartsTheSelectedTopicAtTheShift) {
  const std::string file = write("align.yaml",
      "deployment: align\nclock: {mode: lockstep, tick_hz: 100, speed: max}\nstop: {after_s: 5}\n"
      "components:\n  replay:\n    type: ocp.recorder.Replayer\n    tasks: {replay: {rate_hz: 100}}\n"
      "    params: {file: " + kGolden + ", topics: [/tracker/target], align: first_message, time_shift_s: 0.5,"
      " start_s: 20}\n"
      "record: {topics: [/tracker/target], file: align.mcap}\n");
  const std::string out = tmp("align");
  ASSERT_EQ(run({"launch", file, "--domain", "38", "--out", out, "-q"}, tmp("align.out")), 0) << slurp(tmp("align.out"));
  std::vector<std::uint64_t> got, want;
  ocp::McapReader(out + "/align.mcap").read({}, [&](const ocp::McapMessageView& m) { got.push_back(m.log_time_ns); });
  ocp::McapReader(kGolden).read({.topics = {"/tracker/target"}, .start_ns = 20'000'000'000ull},
                                [&](const ocp::McapMessageView& m) { want.push_back(m.log_time_ns); });
  ASSERT_GT(got.size(), 40u);
  ASSERT_GE(want.size(), got.size());
  for (std::size_t i = 0; i < got.size(); ++i)
    ASSERT_EQ(got[i], want[i] - want[0] + 500'000'000ull) << "message " << i;
}

// `ocp replay` in real time (x10) with `ocp record` attached: the replayed measurements arrive
// complete and unchanged but for their stamps (wall-clock now).
TEST(Recording, OcpReplayInRealTimeIsRecordedByOcpRecord) {
  const std::string got = tmp("live.mcap");
  // The recorder looks for writers for 1.5 s; the replay's first message goes out 3 s after
  // its start, once the recorder's readers have matched.
  const pid_t recorder = start({"record", "/target/*", "-o", got, "--domain", "36", "--discover", "1.5", "--idle", "2"},
                               tmp("record.out"));
  const int rc = run({"replay", kGolden, "--topics", "/target/measurement", "--speed", "10", "--delay", "3",
                      "--domain", "36", "-q"},
                     tmp("replay_live.out"));
  ASSERT_EQ(rc, 0) << slurp(tmp("replay_live.out"));
  ASSERT_EQ(wait_exit(recorder), 0) << slurp(tmp("record.out"));
  ocp::CompareTolerances t;
  t.ignore_topics = {"/tracker/*", "/sim/*"};
  t.topics.push_back({"/target/measurement", {{"log_time_ns", {0, 0, true}}, {"header.stamp_ns", {0, 0, true}}}});
  const ocp::CompareResult cmp = ocp::compare_recordings(kGolden, got, t);
  EXPECT_TRUE(cmp.equal) << cmp.report();
  EXPECT_EQ(cmp.topics.at("/target/measurement").compared, 350u);
}

// The recorder's own process killed with SIGKILL during a real-time run: the file it leaves
// has no summary, and recover() reads every complete chunk; the loss is bounded by the chunk
// flushing (flush_period_s = 1 s of run time here, well under the 256 KiB size bound).
TEST(Recording, ARecorderKilledWithSigkillLeavesItsCompleteChunksReadable) {
  const std::string out = tmp("killed");
  const std::string file = kSrc + "/deployments/demo_feedback.yaml";
  const pid_t launcher = start({"launch", file, "--domain", "37", "--out", out, "--stop-after", "60",
                                "--set", "clock.mode=realtime", "--set", "clock.speed=1",
                                "--set", "record={topics: [/demo/*], file: killed.mcap}"}, tmp("killed.out"));
  pid_t victim = -1;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline && victim < 0) {
    const std::string text = slurp(tmp("killed.out"));
    if (text.find("; starting") != std::string::npos) {  // every process ready
      const auto at = text.find("recorder (pid ");
      if (at != std::string::npos) victim = std::stoi(text.substr(at + 14));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (victim <= 0) kill(launcher, SIGTERM);
  ASSERT_GT(victim, 0) << slurp(tmp("killed.out"));
  std::this_thread::sleep_for(std::chrono::milliseconds(3500));  // about 3.5 s of recording
  ASSERT_EQ(kill(victim, SIGKILL), 0);
  const int status = wait_exit(launcher);  // the launcher stops the others
  EXPECT_NE(status, 0) << slurp(tmp("killed.out"));
  EXPECT_NE(slurp(tmp("killed.out")).find("process recorder was killed by signal 9"), std::string::npos)
      << slurp(tmp("killed.out"));

  const std::string path = out + "/killed.mcap";
  EXPECT_THROW(ocp::McapReader{path}, ocp::McapError);  // unfinished: no footer, no summary
  std::uint64_t first = UINT64_MAX, last = 0;
  const ocp::McapRecovery rec = ocp::McapReader::recover(path, [&](const ocp::McapMessageView& m) {
    first = std::min(first, m.log_time_ns);
    last = std::max(last, m.log_time_ns);
  });
  EXPECT_FALSE(rec.finished);
  EXPECT_EQ(rec.corrupt_chunks, 0u);
  EXPECT_GE(rec.chunks, 2u) << rec.stop_reason;
  EXPECT_EQ(rec.channels.size(), 3u);
  ASSERT_GT(rec.messages, 0u);
  // Real-time stamps: the recovered span covers the run up to at most ~1 s (the flush period)
  // plus one recorder period before the kill: here at least 1.5 s of the ~3.5 s recorded.
  const double span_s = static_cast<double>(last - first) * 1e-9;
  std::printf("recovered %llu messages in %llu chunks, %.2f s of the run; %llu bytes lost (%s)\n",
              static_cast<unsigned long long>(rec.messages), static_cast<unsigned long long>(rec.chunks), span_s,
              static_cast<unsigned long long>(rec.lost_bytes), rec.stop_reason.c_str());
  EXPECT_GT(span_s, 1.5);
  EXPECT_LT(rec.lost_bytes, 256u * 1024u);
}

}  // namespace
