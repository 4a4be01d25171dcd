// Typed component parameters with a schema: type, unit, default, range, description.
//
// A component asks for each parameter in its constructor:
//
//   gain_ = ctx.param<double>("gain", {.unit = "1/s", .default_value = 2.0, .min = 0.0,
//                                      .description = "proportional gain"});
//
// The loader validates the descriptor's value against the spec (type, range, size, choices)
// and reports a bad one with file:line:column; keys the component never asked for are
// reported as unknown. `ocp describe TYPE` prints the same specs.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ocp {

template <class T>
struct ParamSpec {
  std::string unit;                        ///< SI unit, "" for dimensionless
  std::optional<T> default_value;          ///< no default: the descriptor must set it
  std::optional<double> min;               ///< numbers: inclusive bounds; lists: per element
  std::optional<double> max;
  std::string description;
  std::optional<std::size_t> size;         ///< lists: required number of elements
  std::vector<std::string> choices;        ///< strings: the allowed values
  std::string default_text;                ///< what `ocp describe` shows instead of the default
  bool allow_infinite = false;             ///< numbers: .inf / -.inf accepted (e.g. "no limit")
};

/// What a parameter struct's visit() says about one field (ComponentContext::params): the same
/// as ParamSpec without the default, which is the member's value before reading. In the same
/// order as ParamSpec, so a core writes
///
///   template <class V>
///   void visit(V& v) {
///     v("accel_sigma_mps2", accel_sigma_mps2, {.unit = "m/s^2", .min = 0.0,
///                                              .description = "white acceleration, 1 sigma"});
///     v("sigma_bearing_deg", sigma_bearing_rad, {.unit = "deg", .min = 1e-6, .scale = kDeg});
///   }
///
/// without including the framework (the visitor's type brings FieldSpec along).
struct FieldSpec {
  std::string unit;                        ///< SI unit, "" for dimensionless
  std::optional<double> min;               ///< in the descriptor's unit (before scale)
  std::optional<double> max;
  std::string description;
  std::optional<std::size_t> size;         ///< std::vector fields: required number of elements
  /// String fields: the allowed values. Enum fields: the names of the values 0, 1, 2, ...
  std::vector<std::string> choices;
  bool required = false;                   ///< no default: the descriptor must set it
  /// member = scale * descriptor value (a field in rad the descriptor gives in degrees); the
  /// default shown is member / scale. A value the descriptor does not set is left as it is.
  double scale = 1.0;
  /// Numbers are finite unless this says otherwise (.inf / -.inf then mean "no limit").
  bool allow_infinite = false;
};

/// What `ocp describe` prints about one parameter.
struct ParamInfo {
  std::string key;
  std::string type;        ///< "bool", "int", "double", "string", "double[]", "string[]", "table"
  std::string unit;
  std::string default_text;  ///< "" when required
  bool required = false;
  std::optional<double> min;
  std::optional<double> max;
  std::optional<std::size_t> size;
  std::vector<std::string> choices;
  std::string description;
};

/// The parameter types a component may ask for.
template <class T>
struct ParamTypeName;
template <> struct ParamTypeName<bool> { static constexpr const char* kName = "bool"; };
template <> struct ParamTypeName<std::int64_t> { static constexpr const char* kName = "int"; };
template <> struct ParamTypeName<double> { static constexpr const char* kName = "double"; };
template <> struct ParamTypeName<std::string> { static constexpr const char* kName = "string"; };
template <> struct ParamTypeName<std::vector<double>> { static constexpr const char* kName = "double[]"; };
template <> struct ParamTypeName<std::vector<std::string>> { static constexpr const char* kName = "string[]"; };

}  // namespace ocp
