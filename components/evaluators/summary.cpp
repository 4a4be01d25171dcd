// An evaluator's summary file (summary.hpp).
#include "summary.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace ocp::eval {

std::string summary_yaml(const std::string& evaluator, const std::string& run,
                         const std::vector<std::pair<std::string, double>>& measures) {
  std::string y = "# " + evaluator + " measures of " + run + "\n";
  for (const auto& [name, v] : measures) {
    char buf[64];
    if (std::isnan(v)) std::snprintf(buf, sizeof buf, ".nan");
    else if (std::isinf(v)) std::snprintf(buf, sizeof buf, v > 0 ? ".inf" : "-.inf");
    else if (v == std::floor(v) && std::abs(v) < 1e15) std::snprintf(buf, sizeof buf, "%.0f", v);
    else std::snprintf(buf, sizeof buf, "%.17g", v);
    y += name + ": " + buf + "\n";
  }
  return y;
}

void write_summary(const std::string& path, const std::string& evaluator, const std::string& run,
                   const std::vector<std::pair<std::string, double>>& measures) {
  const std::string tmp = path + ".part";
  {
    std::ofstream out(tmp);
    out << summary_yaml(evaluator, run, measures);
    if (!out) throw std::runtime_error("cannot write " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot write " + path + ": " + ec.message());
}

}  // namespace ocp::eval
