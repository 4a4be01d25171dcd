// Structured parameters: whole parameter structs read with their visit(), and tables (lists of
// maps) read row by row. Included by component.hpp; a component uses it through
// ComponentContext::params.
//
// A core's options struct lists its fields once, with their specs; the defaults are the
// members' initializers (written once, in the core):
//
//   struct TrackerOptions {
//     double accel_sigma_mps2 = 0.5;
//     double sigma_bearing_rad = 1.0 * kDeg;
//     std::vector<Gust> gusts;                      // a table: Gust has a visit() of its own
//     template <class V>
//     void visit(V& v) {
//       v("accel_sigma_mps2", accel_sigma_mps2, {.unit = "m/s^2", .min = 0.0});
//       v("sigma_bearing_deg", sigma_bearing_rad, {.unit = "deg", .min = 1e-6, .scale = kDeg});
//       v("gusts", gusts, {.description = "1-cosine gusts"});
//     }
//     // Optional: relations between fields, reported at the field's location.
//     template <class E>
//     void check(E& error) const {
//       if (accel_sigma_mps2 > 100.0) error("accel_sigma_mps2", "<= 100", "more");
//     }
//   };
//
//   ctx.params("target", options);   // keys target.accel_sigma_mps2, target.sigma_bearing_deg
//
// Field types: bool, integers, floating point, std::string (with choices), enums (choices name
// the values 0, 1, ...), std::vector<double>, std::vector<std::string>, std::array<double, N>,
// fixed-size Eigen column vectors of double (without including Eigen here), std::optional of a
// scalar (unset unless the descriptor sets it; a preset's override, say), nested structs with
// a visit() (keys "outer.inner"; with the name "" its fields sit at the outer level), and
// std::vector<Row> of structs with a visit() (a table; rows
// may not nest further). Every field is validated like ctx.param (type, range, size, choices,
// file:line:column in the error), keys nobody asked for are reported as unknown, and
// `ocp describe` lists every field (a table's row fields as "table[].field").
//
// TableRow reads a table by hand, for the rare table whose rows a struct cannot describe:
//
//   const ConfigNode* t = ctx.param_table("timeline", "events, in time order");
//   for (TableRow row : table_rows(ctx, t, "timeline")) {
//     const double at = row.get<double>("at_s", {.unit = "s", .min = 0.0});
//     row.finish();  // unknown keys
//   }
#pragma once

#include <ocp/component.hpp>
#include <ocp/config_node.hpp>

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace ocp {

class TableRow {
 public:
  /// `path` names the row in messages, e.g. "timeline[2]".
  TableRow(ComponentContext& ctx, const ConfigNode& row, std::string path)
      : ctx_(&ctx), row_(&row), path_(std::move(path)) {
    if (!row.is_map()) {
      ctx.config_error(path_, "a map", row.describe(), &row.loc());
      ok_ = false;
    }
  }

  bool has(const std::string& key) const {
    return ok_ && row_->find(key) != nullptr && !row_->find(key)->is_null();
  }

  /// The field's value; a missing field takes the spec's default (required without one).
  template <class T>
  T get(const std::string& key, const ParamSpec<T>& spec = {}) {
    asked_.push_back(key);
    if (!ok_) return spec.default_value.value_or(T{});
    const ConfigNode* n = row_->find(key);
    if (n == nullptr || n->is_null()) {
      if (spec.default_value) return *spec.default_value;
      ctx_->config_error(path_ + "." + key,
                         std::string("a value of type ") + ParamTypeName<T>::kName +
                             " (required field)",
                         "nothing", &row_->loc());
      ok_ = false;
      return T{};
    }
    try {
      return detail::convert_param<T>(*n, path_ + "." + key, spec);
    } catch (const ConfigError& e) {
      const Diagnostic& d = e.diagnostic();
      ctx_->config_error(path_ + "." + key, d.expected, d.found, &d.loc);
      ok_ = false;
      return spec.default_value.value_or(T{});
    }
  }

  /// Reports the row's keys nobody asked for. Returns true when the row had no error.
  bool finish() {
    if (!ok_) return false;
    for (const auto& e : row_->entries()) {
      if (std::find(asked_.begin(), asked_.end(), e.key) != asked_.end()) continue;
      std::string allowed;
      for (std::size_t i = 0; i < asked_.size(); ++i) allowed += (i ? ", " : "") + asked_[i];
      ctx_->config_error(path_ + "." + e.key, "one of the keys " + allowed,
                         "the unknown key '" + e.key + "'", &e.key_loc);
      ok_ = false;
    }
    return ok_;
  }

  /// Reports a problem with this row found by the component (a value valid on its own but not
  /// with the others, say).
  void error(const std::string& key, const std::string& expected, const std::string& found) {
    const ConfigNode* n = ok_ ? row_->find(key) : nullptr;
    ctx_->config_error(path_ + "." + key, expected, found, n ? &n->loc() : &row_->loc());
    ok_ = false;
  }

  const SourceLoc& loc() const { return row_->loc(); }
  bool ok() const { return ok_; }

 private:
  ComponentContext* ctx_;
  const ConfigNode* row_;
  std::string path_;
  std::vector<std::string> asked_;
  bool ok_ = true;
};

/// The rows of a table parameter (empty when it is absent; a non-list is reported).
inline std::vector<TableRow> table_rows(ComponentContext& ctx, const ConfigNode* table,
                                        const std::string& key) {
  std::vector<TableRow> rows;
  if (table == nullptr || table->is_null()) return rows;
  if (!table->is_sequence()) {
    ctx.config_error(key, "a list of maps", table->describe(), &table->loc());
    return rows;
  }
  for (std::size_t i = 0; i < table->items().size(); ++i)
    rows.emplace_back(ctx, table->items()[i], key + "[" + std::to_string(i) + "]");
  return rows;
}

namespace detail {

/// Stand-ins that say what a visit() / check() must accept.
struct VisitProbe {
  template <class T>
  void operator()(const std::string&, T&, const FieldSpec& = {}) {}
};
struct CheckProbe {
  void operator()(const std::string&, const std::string&, const std::string&) {}
};

/// Eigen's matrices have a visit() of their own (coefficient visitors): not parameter structs.
template <class T>
concept EigenLike = requires {
  typename T::Scalar;
  T::RowsAtCompileTime;
};

template <class S>
concept VisitableParams =
    std::is_class_v<S> && !EigenLike<S> && requires(S& s, VisitProbe& v) { s.visit(v); };
template <class S>
concept CheckedParams = requires(const S& s, CheckProbe& e) { s.check(e); };

template <class T>
struct IsDoubleArray : std::false_type {};
template <std::size_t N>
struct IsDoubleArray<std::array<double, N>> : std::true_type {};

/// A fixed-size Eigen column vector of double, recognised by its traits.
template <class T>
concept FixedDoubleVector = requires {
  typename T::Scalar;
  T::RowsAtCompileTime;
  T::ColsAtCompileTime;
} && std::is_same_v<typename T::Scalar, double> && (T::ColsAtCompileTime == 1) &&
                            (T::RowsAtCompileTime > 0);

template <class T>
struct IsOptional : std::false_type {};
template <class U>
struct IsOptional<std::optional<U>> : std::true_type {};

template <class T>
struct IsTable : std::false_type {};
template <class R>
  requires VisitableParams<R>
struct IsTable<std::vector<R>> : std::true_type {
  using Row = R;
};

template <class>
inline constexpr bool kUnsupportedField = false;

/// Reads fields from a source: the component's params (ContextSource), a table row (RowSource)
/// or nothing at all, for the schema of a table's rows (SchemaSource).
template <class Source>
class FieldReader {
 public:
  FieldReader(Source& source, std::string prefix) : src_(source), prefix_(std::move(prefix)) {}

  template <class T>
  void operator()(const std::string& name, T& member, const FieldSpec& spec = {}) {
    if constexpr (VisitableParams<T>) {
      if (name.empty()) {  // a struct whose fields sit at this level (no key of its own)
        member.visit(*this);
        return;
      }
    }
    const std::string key = prefix_ + name;
    if constexpr (std::is_same_v<T, bool>) {
      member = src_.template get<bool>(key, make_spec<bool>(spec, member));
    } else if constexpr (std::is_enum_v<T>) {
      OCP_DEMAND(!spec.choices.empty(), "enum parameter '" + key + "' needs choices");
      const auto index = static_cast<std::size_t>(member);
      OCP_DEMAND(index < spec.choices.size(), "enum parameter '" + key + "': default out of choices");
      ParamSpec<std::string> s = make_spec<std::string>(spec, spec.choices[index]);
      const std::string chosen = src_.template get<std::string>(key, s);
      const auto it = std::find(spec.choices.begin(), spec.choices.end(), chosen);
      if (it != spec.choices.end()) member = static_cast<T>(it - spec.choices.begin());
    } else if constexpr (std::is_integral_v<T>) {
      ParamSpec<std::int64_t> s = make_spec<std::int64_t>(spec, static_cast<std::int64_t>(member));
      const double lo = static_cast<double>(std::numeric_limits<T>::lowest());
      const double hi = static_cast<double>(std::numeric_limits<T>::max());
      s.min = std::max(s.min.value_or(lo), lo);
      s.max = std::min(s.max.value_or(hi), hi);
      member = static_cast<T>(src_.template get<std::int64_t>(key, s));
    } else if constexpr (std::is_floating_point_v<T>) {
      const double shown = static_cast<double>(member) / spec.scale;
      const double v = src_.template get<double>(key, make_spec<double>(spec, shown));
      if (src_.has(key)) member = static_cast<T>(spec.scale == 1.0 ? v : spec.scale * v);
    } else if constexpr (std::is_same_v<T, std::string>) {
      member = src_.template get<std::string>(key, make_spec<std::string>(spec, member));
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      read_doubles(key, member, spec, spec.size);
    } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
      member = src_.template get<std::vector<std::string>>(
          key, make_spec<std::vector<std::string>>(spec, member));
    } else if constexpr (IsDoubleArray<T>::value) {
      std::vector<double> v(member.begin(), member.end());
      read_doubles(key, v, spec, member.size());
      if (v.size() == member.size()) std::copy(v.begin(), v.end(), member.begin());
    } else if constexpr (FixedDoubleVector<T>) {
      const auto n = static_cast<std::size_t>(T::RowsAtCompileTime);
      std::vector<double> v(member.data(), member.data() + n);
      read_doubles(key, v, spec, n);
      if (v.size() == n) std::copy(v.begin(), v.end(), member.data());
    } else if constexpr (IsOptional<T>::value) {
      // Unset unless the descriptor sets it.
      using U = typename T::value_type;
      static_assert(std::is_arithmetic_v<U> || std::is_same_v<U, std::string>,
                    "optional parameter fields hold a scalar");
      using P = std::conditional_t<std::is_same_v<U, bool>, bool,
                                   std::conditional_t<std::is_integral_v<U>, std::int64_t,
                                                      std::conditional_t<std::is_floating_point_v<U>, double, std::string>>>;
      FieldSpec f = spec;
      f.required = false;
      ParamSpec<P> s = make_spec<P>(f, P{});
      s.default_text = "unset";
      const P v = src_.template get<P>(key, s);
      if (src_.has(key)) {
        if constexpr (std::is_floating_point_v<U>) member = static_cast<U>(spec.scale * v);
        else member = static_cast<U>(v);
      }
    } else if constexpr (IsTable<T>::value) {
      src_.table(key, member, spec);
    } else if constexpr (VisitableParams<T>) {
      src_.nested(key, member);
    } else {
      static_assert(kUnsupportedField<T>, "a parameter field of a type ocp::params cannot read");
    }
  }

 private:
  template <class P, class D>
  static ParamSpec<P> make_spec(const FieldSpec& f, const D& default_value) {
    ParamSpec<P> s;
    s.unit = f.unit;
    if (!f.required) s.default_value = P(default_value);
    s.min = f.min;
    s.max = f.max;
    s.description = f.description;
    s.size = f.size;
    s.choices = f.choices;
    s.allow_infinite = f.allow_infinite;
    return s;
  }

  void read_doubles(const std::string& key, std::vector<double>& member, const FieldSpec& spec,
                    std::optional<std::size_t> size) {
    std::vector<double> shown = member;
    for (double& x : shown) x /= spec.scale;
    FieldSpec f = spec;
    f.size = size;
    const auto v = src_.template get<std::vector<double>>(key, make_spec<std::vector<double>>(f, shown));
    if (!src_.has(key)) return;
    member = v;
    if (spec.scale != 1.0)
      for (double& x : member) x *= spec.scale;
  }

  Source& src_;
  std::string prefix_;
};

/// Rows of a table as schema only (`ocp describe`): "table[].field".
class SchemaSource {
 public:
  explicit SchemaSource(ComponentContext& ctx) : ctx_(ctx) {}
  template <class T>
  T get(const std::string& key, const ParamSpec<T>& spec) {
    ctx_.declare_param_info(describe_param(key, spec));
    return spec.default_value.value_or(T{});
  }
  bool has(const std::string&) const { return false; }
  template <class T>
  void nested(const std::string& key, T&) {
    OCP_DEMAND(false, "table rows may not nest structs (" + key + ")");
  }
  template <class T>
  void table(const std::string& key, T&, const FieldSpec&) {
    OCP_DEMAND(false, "table rows may not hold tables (" + key + ")");
  }

 private:
  ComponentContext& ctx_;
};

class RowSource {
 public:
  explicit RowSource(TableRow& row) : row_(row) {}
  template <class T>
  T get(const std::string& key, const ParamSpec<T>& spec) {
    return row_.get<T>(key, spec);
  }
  bool has(const std::string& key) const { return row_.has(key); }
  template <class T>
  void nested(const std::string& key, T&) {
    OCP_DEMAND(false, "table rows may not nest structs (" + key + ")");
  }
  template <class T>
  void table(const std::string& key, T&, const FieldSpec&) {
    OCP_DEMAND(false, "table rows may not hold tables (" + key + ")");
  }

 private:
  TableRow& row_;
};

class ContextSource {
 public:
  explicit ContextSource(ComponentContext& ctx) : ctx_(ctx) {}
  template <class T>
  T get(const std::string& key, const ParamSpec<T>& spec) {
    return ctx_.param<T>(key, spec);
  }
  bool has(const std::string& key) const { return ctx_.has_param(key); }

  template <class S>
  void nested(const std::string& key, S& s) {
    read(key + ".", s);
  }

  template <class S>
  void read(const std::string& prefix, S& s) {
    FieldReader<ContextSource> reader(*this, prefix);
    s.visit(reader);
    if constexpr (CheckedParams<S>) {
      auto report = [&](const std::string& field, const std::string& expected,
                        const std::string& found) {
        // An empty field names the struct itself.
        const std::string key = field.empty() && !prefix.empty()
                                    ? prefix.substr(0, prefix.size() - 1)
                                    : prefix + field;
        ctx_.config_error(key, expected, found, ctx_.param_loc(key));
      };
      s.check(report);
    }
  }

  template <class R>
  void table(const std::string& key, std::vector<R>& rows, const FieldSpec& spec) {
    const ConfigNode* t = ctx_.param_table(key, spec.description);
    {
      R defaults{};
      SchemaSource schema(ctx_);
      FieldReader<SchemaSource> reader(schema, key + "[].");
      defaults.visit(reader);
    }
    if (t == nullptr || t->is_null()) return;  // absent: the member's rows stay
    rows.clear();
    for (TableRow& row : table_rows(ctx_, t, key)) {
      R r{};
      RowSource source(row);
      FieldReader<RowSource> reader(source, "");
      r.visit(reader);
      if (!row.finish()) continue;
      if constexpr (CheckedParams<R>) {
        auto report = [&](const std::string& field, const std::string& expected,
                          const std::string& found) { row.error(field, expected, found); };
        r.check(report);
        if (!row.ok()) continue;
      }
      rows.push_back(std::move(r));
    }
  }

 private:
  ComponentContext& ctx_;
};

}  // namespace detail

template <class S>
void ComponentContext::params(const std::string& prefix, S& s) {
  static_assert(detail::VisitableParams<S>, "ctx.params needs a struct with a visit() member");
  detail::ContextSource source(*this);
  source.read(prefix.empty() ? std::string() : prefix + ".", s);
}

}  // namespace ocp
