#include <ocp/error.hpp>

#include <cstdio>
#include <cstdlib>

namespace ocp {

std::string SourceLoc::str() const {
  if (!file) return "<unknown>";
  if (line <= 0) return *file;
  return *file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

std::string Diagnostic::str() const {
  std::string s = loc.str() + ": error: ";
  if (!key.empty()) s += key + ": ";
  s += "expected " + expected + ", found " + found;
  return s;
}

ConfigError::ConfigError(Diagnostic d) : std::runtime_error(d.str()), diagnostic_(std::move(d)) {}

std::string Diagnostics::str() const {
  std::string s;
  for (const auto& d : items_) s += d.str() + "\n";
  return s;
}

void demand_failed(const char* condition, const char* file, int line, const std::string& message) {
  std::fprintf(stderr, "%s:%d: OCP_DEMAND(%s) failed: %s\n", file, line, condition,
               message.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace ocp
