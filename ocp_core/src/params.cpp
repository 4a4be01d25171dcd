// Parameter conversion and validation against ParamSpec.
#include <ocp/component.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace ocp::detail {

std::uint32_t fnv1a32(const std::string& s) {
  std::uint32_t h = 2166136261u;
  for (unsigned char c : s) {
    h ^= c;
    h *= 16777619u;
  }
  return h;
}

namespace {

// Segments [i, n) of a dotted name under `n`: the keys of a map may join any number of
// segments with dots; the nested form (one segment per key) is tried first, so an override
// written nested (`--set`, `extends:`) wins over a dotted key written whole.
const ConfigNode* find_segments(const ConfigNode& n, const std::vector<std::string>& segs,
                                std::size_t i) {
  if (!n.is_map()) return nullptr;
  std::string key;
  for (std::size_t j = i; j < segs.size(); ++j) {
    key += (j > i ? "." : "") + segs[j];
    const ConfigNode* child = n.find(key);
    if (child == nullptr) continue;
    if (j + 1 == segs.size()) return child;
    if (const ConfigNode* found = find_segments(*child, segs, j + 1)) return found;
  }
  return nullptr;
}

}  // namespace

const ConfigNode* find_param(const ConfigNode& params, const std::string& dotted) {
  std::vector<std::string> segs;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted.find('.', start);
    segs.push_back(dotted.substr(start, dot == std::string::npos ? dot : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return find_segments(params, segs, 0);
}

namespace {

std::string fmt_number(double v) {
  std::ostringstream o;
  o.precision(12);
  o << v;
  return o.str();
}

std::string range_text(const std::optional<double>& lo, const std::optional<double>& hi) {
  if (lo && hi) return "in [" + fmt_number(*lo) + ", " + fmt_number(*hi) + "]";
  if (lo) return ">= " + fmt_number(*lo);
  if (hi) return "<= " + fmt_number(*hi);
  return "";
}

bool parse_double(const ConfigNode& n, double& out) {
  if (!n.is_scalar() || n.quoted() || n.text().empty()) return false;
  const std::string& t = n.text();
  if (t == ".inf" || t == "+.inf") {
    out = INFINITY;
    return true;
  }
  if (t == "-.inf") {
    out = -INFINITY;
    return true;
  }
  // Decimal only: strtod also reads hex floats (0x1p3), which integers are not given as.
  if (t.find_first_of("xX") != std::string::npos) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtod(t.c_str(), &end);
  return errno == 0 && end == t.c_str() + t.size() && std::isfinite(out);
}

bool parse_int(const ConfigNode& n, std::int64_t& out) {
  if (!n.is_scalar() || n.quoted() || n.text().empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtoll(n.text().c_str(), &end, 10);
  return errno == 0 && end == n.text().c_str() + n.text().size();
}

[[noreturn]] void fail(const ConfigNode& n, const std::string& key, const std::string& expected) {
  throw ConfigError(Diagnostic{n.loc(), key, expected, n.describe()});
}

double number(const ConfigNode& n, const std::string& key, const std::optional<double>& lo,
              const std::optional<double>& hi, bool allow_infinite) {
  double v = 0;
  if (!parse_double(n, v)) fail(n, key, "a number");
  if (!allow_infinite && !std::isfinite(v)) fail(n, key, "a finite number");
  if ((lo && v < *lo) || (hi && v > *hi)) fail(n, key, "a number " + range_text(lo, hi));
  return v;
}

std::string str(const ConfigNode& n, const std::string& key, const std::vector<std::string>& choices) {
  if (!n.is_scalar()) fail(n, key, "a string");
  if (!choices.empty()) {
    bool ok = false;
    std::string list;
    for (const auto& c : choices) {
      ok = ok || c == n.text();
      list += (list.empty() ? "" : ", ") + c;
    }
    if (!ok) fail(n, key, "one of: " + list);
  }
  return n.text();
}

void check_size(const ConfigNode& n, const std::string& key, const std::optional<std::size_t>& size) {
  if (!n.is_sequence()) fail(n, key, size ? "a list of " + std::to_string(*size) : "a list");
  if (size && n.items().size() != *size) fail(n, key, "a list of " + std::to_string(*size));
}

}  // namespace

template <>
bool convert_param<bool>(const ConfigNode& n, const std::string& key, const ParamSpec<bool>&) {
  if (n.is_scalar() && !n.quoted()) {
    if (n.text() == "true" || n.text() == "True") return true;
    if (n.text() == "false" || n.text() == "False") return false;
  }
  fail(n, key, "true or false");
}

template <>
std::int64_t convert_param<std::int64_t>(const ConfigNode& n, const std::string& key,
                                         const ParamSpec<std::int64_t>& spec) {
  std::int64_t v = 0;
  if (!parse_int(n, v)) fail(n, key, "an integer");
  const double d = static_cast<double>(v);
  if ((spec.min && d < *spec.min) || (spec.max && d > *spec.max))
    fail(n, key, "an integer " + range_text(spec.min, spec.max));
  return v;
}

template <>
double convert_param<double>(const ConfigNode& n, const std::string& key,
                             const ParamSpec<double>& spec) {
  return number(n, key, spec.min, spec.max, spec.allow_infinite);
}

template <>
std::string convert_param<std::string>(const ConfigNode& n, const std::string& key,
                                       const ParamSpec<std::string>& spec) {
  return str(n, key, spec.choices);
}

template <>
std::vector<double> convert_param<std::vector<double>>(const ConfigNode& n, const std::string& key,
                                                       const ParamSpec<std::vector<double>>& spec) {
  check_size(n, key, spec.size);
  std::vector<double> out;
  for (std::size_t i = 0; i < n.items().size(); ++i)
    out.push_back(number(n.items()[i], key + "[" + std::to_string(i) + "]", spec.min, spec.max, spec.allow_infinite));
  return out;
}

template <>
std::vector<std::string> convert_param<std::vector<std::string>>(
    const ConfigNode& n, const std::string& key, const ParamSpec<std::vector<std::string>>& spec) {
  check_size(n, key, spec.size);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n.items().size(); ++i)
    out.push_back(str(n.items()[i], key + "[" + std::to_string(i) + "]", spec.choices));
  return out;
}

namespace {
std::string default_text(bool v) { return v ? "true" : "false"; }
std::string default_text(std::int64_t v) { return std::to_string(v); }
std::string default_text(double v) { return fmt_number(v); }
std::string default_text(const std::string& v) { return "\"" + v + "\""; }
std::string default_text(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + fmt_number(v[i]);
  return s + "]";
}
std::string default_text(const std::vector<std::string>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s + "]";
}
}  // namespace

template <class T>
ParamInfo describe_param(const std::string& key, const ParamSpec<T>& spec) {
  ParamInfo info;
  info.key = key;
  info.type = ParamTypeName<T>::kName;
  info.unit = spec.unit;
  info.required = !spec.default_value.has_value();
  if (spec.default_value) info.default_text = default_text(*spec.default_value);
  if (!spec.default_text.empty()) info.default_text = spec.default_text;
  info.min = spec.min;
  info.max = spec.max;
  info.size = spec.size;
  info.choices = spec.choices;
  info.description = spec.description;
  return info;
}

template ParamInfo describe_param<bool>(const std::string&, const ParamSpec<bool>&);
template ParamInfo describe_param<std::int64_t>(const std::string&, const ParamSpec<std::int64_t>&);
template ParamInfo describe_param<double>(const std::string&, const ParamSpec<double>&);
template ParamInfo describe_param<std::string>(const std::string&, const ParamSpec<std::string>&);
template ParamInfo describe_param<std::vector<double>>(const std::string&,
                                                       const ParamSpec<std::vector<double>>&);
template ParamInfo describe_param<std::vector<std::string>>(
    const std::string&, const ParamSpec<std::vector<std::string>>&);

}  // namespace ocp::detail
