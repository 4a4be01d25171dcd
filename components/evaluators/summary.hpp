// An evaluator's summary file: its measures as a flat YAML map (name: value, NaN as .nan), one
// file per evaluator instance in the run's output directory (<instance>.summary.yaml), read back
// by `ocp campaign`. Middleware-free.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace ocp::eval {

/// The YAML text: a comment naming the evaluator and the run, then one line per measure.
/// Doubles are written with 17 significant digits, so reading gives the same value back.
std::string summary_yaml(const std::string& evaluator, const std::string& run,
                         const std::vector<std::pair<std::string, double>>& measures);

/// Writes summary_yaml to `path` (through a temporary file and a rename, so a reader never sees
/// half a file). Throws std::runtime_error if it cannot.
void write_summary(const std::string& path, const std::string& evaluator, const std::string& run,
                   const std::vector<std::pair<std::string, double>>& measures);

}  // namespace ocp::eval
