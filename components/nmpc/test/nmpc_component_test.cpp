// ocp.ctl.Nmpc through the component harness: a command, the predicted trajectory and the
// status from a state and a path; a flagged fallback (never a non-finite command) for a NaN
// state; configurations that define no problem rejected by key.
#include "components/aircraft_io/aircraft_io.hpp"
#include "sim/aircraft/trim.hpp"

#include <ocp/msg/control_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/testing/harness.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace ocp::nmpc {
namespace {

using namespace ocp::aircraft;
using testing::Harness;

msg::VehicleState level_state() {
  TrimRequest req;
  req.altitude_m = 100.0;
  StateVector<double> x = trim(AircraftParams{}, req).state;
  x(kH) = 100.0;
  return aircraft_io::to_vehicle_state(x);
}

msg::Path north_path() {
  msg::Path p;
  p.dt_s(0.5);
  for (int i = 0; i <= 60; ++i) {
    msg::PathPoint q;
    q.t_s(0.5 * i);
    q.position_m({12.5 * i, 0.0, 100.0});
    q.speed_mps(25.0);
    p.points().push_back(q);
  }
  return p;
}

TEST(NmpcComponent, AStateAndAPathGiveACommandAPredictionAndAStatus) {
  Harness h("ocp.ctl.Nmpc", "tasks: {control: {rate_hz: 20}}\nparams: {altitude_m: 100}");
  h.send("state", level_state());
  h.send("path", north_path());
  h.run_for(0.1);
  const auto status = h.published<msg::NmpcStatus>("status");
  ASSERT_FALSE(status.empty());
  EXPECT_TRUE(status.back().flags() & msg::kNmpcFeasible);
  EXPECT_TRUE(status.back().flags() & msg::kNmpcNoSet);
  EXPECT_EQ(status.back().fallback(), msg::kNmpcFallbackNone);
  const auto c = h.last<msg::ControlSurfaces>("command");
  EXPECT_TRUE(std::isfinite(c.thrust_n()) && std::isfinite(c.aileron_rad()));
  EXPECT_EQ(h.last<msg::Path>("predicted").points().size(), 21u);
  EXPECT_EQ(h.counter("fallback_cycles"), 0);
}

TEST(NmpcComponent, ANonFiniteStateGivesAFlaggedFallbackNeverANonFiniteCommand) {
  Harness h("ocp.ctl.Nmpc", "tasks: {control: {rate_hz: 20}}");
  msg::VehicleState s = level_state();
  s.airspeed_mps(std::nan(""));
  h.send("state", s);
  h.run_for(0.1);
  const auto status = h.last<msg::NmpcStatus>("status");
  EXPECT_EQ(status.result(), msg::kNmpcInvalidInput);
  EXPECT_TRUE(status.flags() & msg::kNmpcFallback);
  EXPECT_EQ(status.fallback(), msg::kNmpcFallbackWingsLevel);
  const auto c = h.last<msg::ControlSurfaces>("command");
  EXPECT_TRUE(std::isfinite(c.thrust_n()) && std::isfinite(c.elevator_rad()) && std::isfinite(c.aileron_rad()) &&
              std::isfinite(c.rudder_rad()));
  EXPECT_GT(h.counter("fallback_cycles"), 0);
  EXPECT_TRUE(h.degraded());
}

TEST(NmpcComponent, ConfigurationsThatDefineNoProblemAreLocatedErrors) {
  auto rejected = [](const std::string& entry, const std::string& key) {
    const auto d = Harness::diagnose("ocp.ctl.Nmpc", entry);
    bool found = false;
    for (const auto& x : d) found = found || x.str().find(key) != std::string::npos;
    EXPECT_TRUE(found) << entry << " -> " << (d.empty() ? std::string("accepted") : d.front().str());
  };
  rejected("params: {alpha: 1.0}", "alpha");
  rejected("params: {horizon: 0}", "horizon");
  rejected("params: {move_blocks: [1, 2]}", "move_blocks");
  rejected("params: {step_s: 0.43}", "step_s");                      // not a multiple of 0.05 s
  rejected("params: {alpha_min_rad: 0.3, alpha_max_rad: 0.1}", "alpha_min_rad");
  rejected("params: {output: torque}", "output");
  EXPECT_TRUE(Harness::diagnose("ocp.ctl.Nmpc", "params: {step_s: 0.2, horizon: 10, move_blocks: [1, 1, 2, 2, 4]}").empty());
}

}  // namespace
}  // namespace ocp::nmpc
