// The three tiers of errors (docs/style.md):
//  1. configuration errors: ConfigError, thrown at load time, with where the value came from;
//  2. broken invariants in hot paths: OCP_DEMAND, always on, aborts with file:line;
//  3. run-time anomalies: never thrown; components count them and report them in health.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace ocp {

/// Where a value of a descriptor came from: file, 1-based line and column. A value set on the
/// command line has the file "--set" and line 0.
struct SourceLoc {
  std::shared_ptr<const std::string> file;
  int line = 0;
  int column = 0;

  std::string str() const;  ///< "file:line:column", or "file" when line is 0
  bool known() const { return file != nullptr; }
};

/// One configuration problem: the dotted key, what was expected and what was found.
struct Diagnostic {
  SourceLoc loc;
  std::string key;
  std::string expected;
  std::string found;

  /// "file:line:col: error: key: expected E, found F"
  std::string str() const;
};

/// A configuration error, thrown while a descriptor is loaded or a component is configured.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(Diagnostic d);
  const Diagnostic& diagnostic() const { return diagnostic_; }

 private:
  Diagnostic diagnostic_;
};

/// Collects every problem of a descriptor so the user sees them all at once.
class Diagnostics {
 public:
  void add(Diagnostic d) { items_.push_back(std::move(d)); }
  void add(const SourceLoc& loc, std::string key, std::string expected, std::string found) {
    items_.push_back(Diagnostic{loc, std::move(key), std::move(expected), std::move(found)});
  }
  bool empty() const { return items_.empty(); }
  std::size_t size() const { return items_.size(); }
  const std::vector<Diagnostic>& items() const { return items_; }
  std::string str() const;  ///< one line per diagnostic

 private:
  std::vector<Diagnostic> items_;
};

[[noreturn]] void demand_failed(const char* condition, const char* file, int line,
                                const std::string& message);

}  // namespace ocp

/// An invariant that must hold; checked in every build type. For broken invariants only, never
/// for bad input or run-time anomalies (those are reported, not fatal).
#define OCP_DEMAND(condition, message)                                   \
  do {                                                                   \
    if (!(condition)) {                                                  \
      ::ocp::demand_failed(#condition, __FILE__, __LINE__, (message));   \
    }                                                                    \
  } while (false)
