// ocp.recorder.Replayer and ocp.recorder.Recorder through the component harness: a recorded
// file's topics published in logical time, windows and remapping, the recorder's file.
#include <ocp/mcap.hpp>
#include <ocp/msg/target_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/testing/harness.hpp>

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

namespace ocp::io {
namespace {

using testing::Harness;

const std::string kGolden = std::string(OCP_SOURCE_DIR) + "/tests/data/recordings/tracker_run.mcap";

TEST(ReplayerComponent, PublishesEachRecordedMessageAtItsLogTime) {
  // The target starts at t = 5 s in the recorded mission: its measurements from then on.
  Harness h("ocp.recorder.Replayer", "params: {file: " + kGolden + ", topics: [/target/*]}");
  h.run_for(6.0);
  const auto m = h.published<msg::TargetMeasurement>("/target/measurement");
  ASSERT_GE(m.size(), 5u);
  EXPECT_LE(m.size(), 11u);
  for (std::size_t i = 1; i < m.size(); ++i) EXPECT_GT(m[i].header().stamp_ns(), m[i - 1].header().stamp_ns());
  EXPECT_GE(m.front().header().stamp_ns(), 5'000'000'000);
  EXPECT_EQ(h.counter("published"), static_cast<std::int64_t>(m.size()));
}

TEST(ReplayerComponent, AWindowAndARemapSelectAndRenameTopics) {
  Harness h("ocp.recorder.Replayer",
            "params: {file: " + kGolden + ", topics: [/sim/sensors], start_s: 0.5, "
            "remap: [{from: /sim/sensors, to: /replay/sensors}]}");
  h.run_for(1.0);
  const auto s = h.published<msg::SensorReport>("/replay/sensors");
  ASSERT_FALSE(s.empty());
  EXPECT_GE(s.front().header().stamp_ns(), 500'000'000);
}

TEST(ReplayerComponent, AMissingFileIsAConfigurationError) {
  const auto d = Harness::diagnose("ocp.recorder.Replayer", "params: {file: /nonexistent/x.mcap}");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].key, "components.dut.params.file");
  EXPECT_EQ(d[0].expected, "a readable MCAP file");
}

TEST(RecorderComponent, WritesAFileThatStandardReadersVerifyWithTheDescriptor) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("ocp_recorder_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  {
    Harness h("ocp.recorder.Recorder", "params: {file: run.mcap, compression: zstd}", {.output_dir = dir.string()});
    h.run_for(0.5);
    h.stop();
  }
  const McapReader r((dir / "run.mcap").string());
  EXPECT_TRUE(r.verify().empty());
  EXPECT_EQ(r.profile(), "ocp");
  bool found = false;
  for (const auto& m : r.metadata())
    if (m.name == "ocp.deployment") found = m.metadata.at("deployment") == "harness";
  EXPECT_TRUE(found);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ocp::io
