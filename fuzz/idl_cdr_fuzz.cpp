// libFuzzer target: the IDL-text CDR decoder behind `ocp echo` (ocp_core/src/idl_cdr.cpp). An
// input whose first byte is odd is IDL text for Schema::parse; otherwise that byte picks one of
// the project's message structs (idl/*.idl, read at start from OCP_FUZZ_IDL_DIR) and the rest is
// a serialized payload to decode and print. Either succeeds or throws std::runtime_error; never
// a crash, a hang or an unbounded allocation. Built and run by scripts/fuzz.sh.
#include <ocp/idl_cdr.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace {

std::vector<std::pair<const ocp::idl::Schema*, std::string>> g_structs;
std::vector<ocp::idl::Schema> g_schemas;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* dir = std::getenv("OCP_FUZZ_IDL_DIR");
  if (dir == nullptr) return 0;
  // Each file with its includes pasted in front (header.idl is the only one they use).
  const std::string header = slurp(std::filesystem::path(dir) / "header.idl");
  g_schemas.reserve(64);
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".idl") continue;
    std::string text;
    std::istringstream in(slurp(e.path()));
    for (std::string line; std::getline(in, line);)
      if (line.rfind("#include", 0) != 0) text += line + "\n";
    if (e.path().filename() != "header.idl") text = header + "\n" + text;
    g_schemas.push_back(ocp::idl::Schema::parse(text));
  }
  for (const auto& s : g_schemas)
    for (const auto& [name, st] : s.structs()) g_structs.emplace_back(&s, name);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  try {
    if ((data[0] & 1) != 0 || g_structs.empty()) {
      const ocp::idl::Schema s = ocp::idl::Schema::parse(std::string(reinterpret_cast<const char*>(data + 1), size - 1));
      (void)s.structs().size();
    } else {
      const auto& [schema, name] = g_structs[(data[0] >> 1) % g_structs.size()];
      const ocp::idl::Value v = ocp::idl::decode(*schema, name, data + 1, size - 1);
      (void)ocp::idl::to_yaml(v);
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
