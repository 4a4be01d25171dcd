// Descriptor loading: locations survive parsing, extends: and --set; parameters are checked
// against their specs.
#include "test_util.hpp"

#include <ocp/component.hpp>
#include <ocp/config_node.hpp>
#include <ocp/deployment.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

namespace ocp::test {
namespace {

TEST(ConfigNode, RemembersLineAndColumnOfKeysAndValues) {
  const ConfigNode n = parse_yaml_text("a: 1\nb:\n  c: [x, y]\n", "f.yaml");
  const auto* b = n.find_entry("b");
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->key_loc.str(), "f.yaml:2:1");
  const ConfigNode* c = b->value.find("c");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->loc().str(), "f.yaml:3:6");
  EXPECT_EQ(c->items()[1].loc().str(), "f.yaml:3:10");
}

TEST(ConfigNode, SyntaxErrorNamesTheLocation) {
  try {
    parse_yaml_text("a: [1, 2\nb: 3\n", "bad.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.diagnostic().loc.file->c_str(), std::string("bad.yaml"));
    EXPECT_GT(e.diagnostic().loc.line, 0);
  }
}

TEST(ConfigNode, DuplicateKeysAreErrors) {
  EXPECT_THROW(parse_yaml_text("a: 1\na: 2\n", "d.yaml"), ConfigError);
}

TEST(ConfigNode, MergeMergesMapsReplacesTheRestAndNullDeletes) {
  ConfigNode base = parse_yaml_text("a: {x: 1, y: 2}\nl: [1, 2]\nz: 5\n", "base.yaml");
  const ConfigNode over = parse_yaml_text("a: {y: 3}\nl: [9]\nz: ~\n", "over.yaml");
  base.merge(over);
  EXPECT_EQ(base.find("a")->find("x")->text(), "1");
  EXPECT_EQ(base.find("a")->find("y")->text(), "3");
  EXPECT_EQ(base.find("a")->find("y")->loc().file->c_str(), std::string("over.yaml"));
  EXPECT_EQ(base.find("l")->items().size(), 1u);
  EXPECT_EQ(base.find("z"), nullptr);
}

TEST(Descriptor, ExtendsAndSetOverrideKeepTheirOwnLocations) {
  write_file("base.yaml", R"(deployment: base
clock: {tick_hz: 100}
components:
  plant: {type: ocp.demo.FirstOrderPlant, params: {gain: 1.0}, ports: {command: /c, measurement: /m}}
)");
  const std::string child = write_file("child.yaml", R"(extends: base.yaml
deployment: child
components:
  plant: {params: {pole_radps: 3.0}}
)");
  Diagnostics d;
  const ConfigNode tree = load_descriptor_tree(child, {"plant.params.gain=2.5", "clock.tick_hz=200"}, d);
  ASSERT_TRUE(d.empty()) << d.str();
  const DeploymentConfig cfg = parse_deployment(tree, child, d);
  ASSERT_TRUE(d.empty()) << d.str();
  EXPECT_EQ(cfg.name, "child");
  EXPECT_EQ(cfg.clock.tick_hz, 200.0);
  ASSERT_EQ(cfg.components.size(), 1u);
  const ConfigNode& p = cfg.components[0].params;
  EXPECT_EQ(p.find("gain")->text(), "2.5");
  EXPECT_EQ(p.find("gain")->loc().str(), "--set plant.params.gain=2.5");
  EXPECT_EQ(p.find("pole_radps")->loc().str(), child + ":4:32");
  EXPECT_EQ(cfg.components[0].type, "ocp.demo.FirstOrderPlant");
}

TEST(Descriptor, ExtendsCycleIsAnError) {
  write_file("cyc_a.yaml", "extends: cyc_b.yaml\ndeployment: a\n");
  const std::string b = write_file("cyc_b.yaml", "extends: cyc_a.yaml\ndeployment: b\n");
  Diagnostics d;
  load_descriptor_tree(b, {}, d);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d.str().find("a chain of descriptors without cycles"), std::string::npos) << d.str();
}

template <class T>
std::string conversion_error(const std::string& yaml, const ParamSpec<T>& spec) {
  const ConfigNode n = parse_yaml_text(yaml, "p.yaml");
  try {
    detail::convert_param<T>(n, "k", spec);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Params, ValuesAreCheckedAgainstTheirSpec) {
  EXPECT_EQ(conversion_error<double>("abc", {}), "p.yaml:1:1: error: k: expected a number, found 'abc'");
  EXPECT_EQ(conversion_error<double>("12", {.min = 0.0, .max = 10.0}),
            "p.yaml:1:1: error: k: expected a number in [0, 10], found '12'");
  EXPECT_EQ(conversion_error<double>("\"5\"", {}), "p.yaml:1:1: error: k: expected a number, found '5'");
  EXPECT_EQ(conversion_error<std::int64_t>("2.5", {}), "p.yaml:1:1: error: k: expected an integer, found '2.5'");
  EXPECT_EQ(conversion_error<bool>("yes", {}), "p.yaml:1:1: error: k: expected true or false, found 'yes'");
  EXPECT_EQ(conversion_error<std::vector<double>>("[1, 2]", {.size = 3}),
            "p.yaml:1:1: error: k: expected a list of 3, found a list of 2");
  EXPECT_EQ(conversion_error<std::vector<double>>("[1, x, 2]", {}),
            "p.yaml:1:5: error: k[1]: expected a number, found 'x'");
  EXPECT_EQ(conversion_error<std::string>("c", {.choices = {"a", "b"}}),
            "p.yaml:1:1: error: k: expected one of: a, b, found 'c'");
  EXPECT_EQ(conversion_error<double>("3.5", {.min = 0.0}), "");
}

TEST(Params, DottedKeysReachIntoNestedMaps) {
  const ConfigNode n = parse_yaml_text("wind: {mean_mps: [0, 5, 0]}\n", "w.yaml");
  const ConfigNode* v = detail::find_param(n, "wind.mean_mps");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(detail::convert_param<std::vector<double>>(*v, "wind.mean_mps", {}),
            (std::vector<double>{0, 5, 0}));
  EXPECT_EQ(detail::find_param(n, "wind.gust"), nullptr);
  // A dotted key written whole inside a map (a flow map: {target.origin_states: false}) is the
  // same parameter as the nested form.
  const ConfigNode m = parse_yaml_text("{model: target, target.origin_states: false, a: {b.c: 4}}\n", "m.yaml");
  const ConfigNode* w = detail::find_param(m, "target.origin_states");
  ASSERT_NE(w, nullptr);
  EXPECT_FALSE(detail::convert_param<bool>(*w, "target.origin_states", {}));
  const ConfigNode* bc = detail::find_param(m, "a.b.c");
  ASSERT_NE(bc, nullptr);
  EXPECT_EQ(detail::convert_param<double>(*bc, "a.b.c", {}), 4.0);
  EXPECT_EQ(detail::find_param(m, "target.origin"), nullptr);
  // Mixed forms, and the nested form (what --set and extends: write) before the whole key.
  const ConfigNode x = parse_yaml_text("{a.b: {c: 4}, t.o: false, t: {o: true}}\n", "x.yaml");
  ASSERT_NE(detail::find_param(x, "a.b.c"), nullptr);
  EXPECT_EQ(detail::convert_param<double>(*detail::find_param(x, "a.b.c"), "a.b.c", {}), 4.0);
  ASSERT_NE(detail::find_param(x, "t.o"), nullptr);
  EXPECT_TRUE(detail::convert_param<bool>(*detail::find_param(x, "t.o"), "t.o", {}));
}

TEST(Describe, EachSrSpfTypeListsOnlyItsOwnParameters) {
  const auto keys = [](const std::string& type) {
    Diagnostics d;
    const Instance inst = describe_instance(type, d);
    EXPECT_NE(inst.component, nullptr) << type;
    std::set<std::string> out;
    for (const ParamInfo& p : inst.slot->param_schema) {
      EXPECT_TRUE(out.insert(p.key).second) << type << " describes " << p.key << " twice";
    }
    return out;
  };
  const auto aero = keys("ocp.sr_spf.AircraftAero"), two_step = keys("ocp.sr_spf.TwoStep"),
             tracker = keys("ocp.sr_spf.TargetTracker");
  for (const char* k : {"sigma_f", "known.C_L_q", "prior.C_L_q", "process.derivative_floor", "input_delay_s"})
    EXPECT_EQ(aero.count(k), 1u) << k;
  for (const char* k : {"process.coefficient_per_sqrt_s", "accel_sigma_mps2", "model"}) EXPECT_EQ(aero.count(k), 0u) << k;
  for (const char* k : {"sigma_f", "known.C_L_q", "process.coefficient_per_sqrt_s", "input_delay_s"})
    EXPECT_EQ(two_step.count(k), 1u) << k;
  for (const char* k : {"prior.C_L_q", "prior_sigma_fraction", "process.derivative_floor", "origin"})
    EXPECT_EQ(two_step.count(k), 0u) << k;
  for (const char* k : {"sigma_f", "sigma_range_m", "sigma_bearing_deg", "origin", "target_id"})
    EXPECT_EQ(tracker.count(k), 1u) << k;
  for (const char* k : {"known.C_L_q", "prior.C_L_q", "input_delay_s", "rk4_substeps"})
    EXPECT_EQ(tracker.count(k), 0u) << k;
}

TEST(Describe, EveryRegisteredTypeDeclaresPortsAndDescribesItsParameters) {
  for (const auto& type : ComponentRegistry::instance().types()) {
    Diagnostics d;
    Instance inst = describe_instance(type, d);
    ASSERT_NE(inst.component, nullptr) << type;
    EXPECT_FALSE(inst.slot->inputs.empty() && inst.slot->outputs.empty() && !inst.slot->wants_globs &&
                 inst.slot->dynamic_outputs.empty())
        << type << " has no ports";
    EXPECT_FALSE(inst.slot->tasks.empty()) << type << " has no tasks";
    for (const auto& p : inst.slot->param_schema) EXPECT_FALSE(p.type.empty()) << type << "." << p.key;
  }
}

}  // namespace
}  // namespace ocp::test
