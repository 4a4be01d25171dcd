// Reading a structured parameter (ComponentContext::param_table): a list of maps such as a
// mission timeline or a failure schedule. Each row is read field by field with the same
// validation and error format as ctx.param (file:line:column, key, expected, found); keys a row
// has but nobody asked for are reported as unknown, and a bad row never throws.
//
//   const ConfigNode* t = ctx.param_table("timeline", "events, in time order");
//   for (TableRow row : table_rows(ctx, t, "timeline")) {
//     const double at = row.get<double>("at_s", {.unit = "s", .min = 0.0});
//     const auto kind = row.get<std::string>("command", {.choices = {"popup_obstacle", ...}});
//     row.finish();  // unknown keys
//   }
#pragma once

#include <ocp/component.hpp>
#include <ocp/config_node.hpp>

#include <algorithm>
#include <string>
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

}  // namespace ocp
