// libFuzzer target: the descriptor loader's YAML layer (ocp_core/src/config_node.cpp,
// parse_yaml_text over yaml-cpp) on arbitrary text: every input is a tree or a located
// ConfigError, never a crash, a hang or an allocation past the fuzzer's limit (aliases, nesting
// and sizes are bounded there). An accepted tree is emitted, merged with itself and described.
// Built and run by scripts/fuzz.sh (clang, -fsanitize=fuzzer,address,undefined).
#include <ocp/config_node.hpp>
#include <ocp/error.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    ocp::ConfigNode tree = ocp::parse_yaml_text(text, "fuzz.yaml");
    const std::string emitted = tree.to_yaml();
    (void)tree.describe();
    ocp::ConfigNode copy = tree;
    copy.merge(tree);
    if (tree.is_map()) (void)tree.find("components");
    (void)emitted;
  } catch (const ocp::ConfigError& e) {
    const ocp::Diagnostic& d = e.diagnostic();
    if (d.loc.line < 0 || d.loc.column < 0) std::abort();  // every error is located
  }
  return 0;
}
