// The Foxglove live view (ocp.io.Foxglove) with an independent client: a running pursuit
// mission (lockstep paced at 4x real time) serves its topics; @foxglove/ws-protocol's client
// (tests/mcap_js/foxglove_client.mjs, on the `ws` package) connects, lists the channels with
// their OMG IDL schemas, subscribes to three topics and decodes 20 messages of each with
// @foxglove/omgidl-serialization. The values must be the mission's: the UAV at its altitude,
// stamps increasing, the frame's log time equal to the sample's stamp.
#include "exe_util.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace ocp::test {
namespace {

std::string tmp(const std::string& name) { return scratch("ocp_foxglove_", name); }

TEST(Foxglove, AFoxgloveClientListsDecodesAndFollowsTheRunningMission) {
  const std::string js = std::string(OCP_SOURCE_DIR) + "/tests/mcap_js";
  const char* req = std::getenv("OCP_REQUIRE_INDEPENDENT_CHECKS");
  if (std::system("command -v node >/dev/null 2>&1") != 0 || !std::ifstream(js + "/node_modules/@foxglove/ws-protocol/package.json")) {
    if (req != nullptr && std::string(req) == "1") FAIL() << "node or @foxglove/ws-protocol missing (scripts/mcap_js_setup.sh)";
    GTEST_SKIP() << "node or @foxglove/ws-protocol missing: run scripts/mcap_js_setup.sh";
  }
  const std::string out = tmp("launch.out");
  const pid_t launcher = start({"launch", std::string(OCP_SOURCE_DIR) + "/deployments/target_pursuit.yaml", "--single-process",
                                "--domain", "63", "-q", "--set", "clock.speed=4", "--set", "stop.after_s=30", "--set",
                                "components.live={type: ocp.io.Foxglove, params: {port: 0, exclude: [/ocp/health]}}",
                                "--set", "processes.avionics=[autopilot, pursuit, live]"},
                               out);
  ASSERT_TRUE(wait_for_text(out, "serves ")) << slurp(out);
  const std::string text = slurp(out);
  const auto at = text.find("foxglove: ws://127.0.0.1:");
  ASSERT_NE(at, std::string::npos) << text;
  const int port = std::atoi(text.c_str() + at + std::string("foxglove: ws://127.0.0.1:").size());
  ASSERT_GT(port, 0);
  const std::string client_out = tmp("client.out");
  const std::string cmd = "node '" + js + "/foxglove_client.mjs' ws://127.0.0.1:" + std::to_string(port) +
                          " 20 /sim/state /target/truth /tracker/target > '" + client_out + "' 2>&1";
  const int client_status = std::system(cmd.c_str());
  const std::string c = slurp(client_out);
  EXPECT_EQ(client_status, 0) << c;
  EXPECT_EQ(wait_exit(launcher), 0) << slurp(out);

  // The channels: every topic but health, with its type's name and schema.
  EXPECT_NE(c.find("\"topic\":\"/sim/state\",\"encoding\":\"cdr\",\"schemaName\":\"ocp::msg::VehicleState\",\"schemaEncoding\":\"omgidl\""),
            std::string::npos) << c;
  EXPECT_NE(c.find("\"topic\":\"/spp/path\""), std::string::npos) << c;
  EXPECT_EQ(c.find("\"topic\":\"/ocp/health\""), std::string::npos) << c;
  // The messages.
  std::map<std::string, int> n;
  std::map<std::string, long long> last_stamp;
  std::istringstream lines(c);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("{\"topic\":", 0) != 0) continue;
    const auto topic = line.substr(10, line.find('"', 10) - 10);
    const auto field = [&](const std::string& key) {
      const auto p = line.find("\"" + key + "\":");
      return p == std::string::npos ? std::nan("") : std::atof(line.c_str() + p + key.size() + 3);
    };
    const auto quoted = [&](const std::string& key) {
      const auto p = line.find("\"" + key + "\":\"");
      return p == std::string::npos ? -1LL : std::atoll(line.c_str() + p + key.size() + 4);
    };
    const long long stamp = quoted("stamp_ns");
    EXPECT_EQ(quoted("timestamp"), stamp) << line;  // the frame's log time is the sample's stamp
    EXPECT_GT(stamp, last_stamp[topic]) << line;
    last_stamp[topic] = stamp;
    if (topic == "/sim/state") {
      EXPECT_GT(field("h_m"), 50.0) << line;   // the mission flies at 100 m
      EXPECT_LT(field("h_m"), 200.0) << line;
      EXPECT_GT(field("airspeed_mps"), 15.0) << line;
    }
    ++n[topic];
  }
  EXPECT_EQ(n["/sim/state"], 20) << c;
  EXPECT_EQ(n["/target/truth"], 20) << c;
  EXPECT_EQ(n["/tracker/target"], 20) << c;
  EXPECT_NE(c.find("{\"done\":true}"), std::string::npos) << c;
}

}  // namespace
}  // namespace ocp::test
