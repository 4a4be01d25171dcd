// SeaScan mass, geometry, environment, thrust and aerodynamic parameters: the "truth" the
// aircraft model (aircraft_model.hpp) flies with, and the starting point of every estimator's
// model.
//
// Sources (see README.md for the full table with reasons):
//  - mass properties and geometry: Table 1 of the paper (Ixx, Iyy, Izz, Ixz, span, area); the mass
//    is a chosen launch mass inside Table 1's 11.0-15.4 kg range;
//  - aerodynamics: the linear derivative expansion of eq. (35) with the 22 derivatives of Table 2
//    ("two step" column) as the default truth; the terms the paper does not list (C_L0, C_D0, C_m0,
//    control derivatives eq. (35) omits, the thrust model) are chosen so that the aircraft trims in
//    level flight at 25 m/s with a plausible angle of attack, elevon and thrust.
//
// The struct is a template over the parameter scalar P so that an estimator can differentiate the
// model with respect to the aerodynamic derivatives (P = the AutoDiff scalar it also uses for the
// state). Loading from a key -> value map, validation and the parameter table exist for
// P = double only; convert with cast<P>().
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace ocp::aircraft {

/// Non-dimensional aerodynamic coefficients of eq. (35), expanded about zero (the "nominal"
/// of eq. (35) is taken as alpha = beta = 0, zero rates and zero deflections, so every derivative
/// multiplies the absolute value of its variable). Rates are non-dimensionalised as
/// p_hat = p b / (2 V), q_hat = q c / (2 V), r_hat = r b / (2 V). Units: 1/rad unless noted.
template <typename P>
struct AeroCoefficientsT {
  // Drag, C_D(V, alpha, delta_e) of eq. (35), plus a flap term and an optional drag polar.
  P c_drag_0{0.028};          // chosen: L/D of about 12 at the 25 m/s trim
  P c_drag_alpha{0.157};      // Table 2
  P c_drag_delta_e{0.168};    // Table 2
  P c_drag_delta_f{0.10};     // chosen: flap profile drag, valid for delta_f >= 0
  P c_drag_k{0.0};            // chosen: induced-drag factor k of C_D += k C_L^2 (off by default)
  // Side force, C_Y(beta, r, p, delta_r).
  P c_side_beta{-0.300};      // Table 2
  P c_side_p{-0.084};         // Table 2
  P c_side_r{0.110};          // Table 2 (printed C_{v_r})
  P c_side_delta_r{-0.148};   // Table 2
  // Lift, C_L(V, alpha, q, delta_f), plus the elevon lift eq. (35) omits.
  P c_lift_0{0.15};           // chosen: zero-lift angle of attack -1.7 deg (reflexed section)
  P c_lift_alpha{4.95};       // Table 2
  P c_lift_q{0.692};          // Table 2
  P c_lift_delta_e{-0.45};    // chosen: -C_m_delta_e * c / l_e with elevon arm l_e = 0.55 m
  P c_lift_delta_f{0.270};    // Table 2
  // Rolling moment, C_l(beta, r, p, delta_r, delta_a).
  P c_roll_beta{-0.121};      // Table 2
  P c_roll_p{-0.601};         // Table 2
  P c_roll_r{0.083};          // Table 2
  P c_roll_delta_a{0.411};    // Table 2
  P c_roll_delta_r{-0.010};   // Table 2 (printed C_{l delta_nu})
  // Pitching moment, C_m(V, alpha, q, delta_e), plus the flap moment eq. (35) omits.
  P c_pitch_0{0.06};          // chosen: reflex; trims 25 m/s with about half a degree of elevon
  P c_pitch_alpha{-1.01};     // Table 2
  P c_pitch_q{-4.58};         // Table 2
  P c_pitch_delta_e{1.05};    // Table 2 (printed C_{m delta_a}); > 0: positive delta_e pitches up
  P c_pitch_delta_f{-0.23};   // chosen: -C_L_delta_f * l_f / c with flap arm l_f = 0.20 m
  // Yawing moment, C_n(beta, r, p, delta_r, delta_a).
  P c_yaw_beta{0.034};        // Table 2
  P c_yaw_p{-0.039};          // Table 2
  P c_yaw_r{-0.018};          // Table 2
  P c_yaw_delta_a{-0.013};    // Table 2
  P c_yaw_delta_r{0.026};     // Table 2 (printed C_{n delta})
};

/// Everything the equations of motion need. Defaults are the project's SeaScan truth.
template <typename P>
struct AircraftParamsT {
  // Mass properties, body axes (x forward, y right, z down), about the centre of gravity.
  P mass_kg{13.2};        // chosen: 11.0 kg empty (Table 1) + 2.2 kg fuel (half of the 4.3 kg)
  P ixx_kgm2{3.7560};     // Table 1
  P iyy_kgm2{1.3447};     // Table 1
  P izz_kgm2{4.6774};     // Table 1
  P ixz_kgm2{0.0225};     // Table 1; product of inertia integral of x z dm (sign as Ixz > 0)
  // Reference geometry.
  P wing_span_m{3.04};    // Table 1
  P wing_area_m2{0.72};   // Table 1
  P mean_chord_m{0.72 / 3.04};  // chosen: mean geometric chord S / b (the paper gives no MAC)
  // Environment: ISA troposphere, density scaled from the sea-level value (see air_density()).
  P gravity_mps2{9.80665};               // standard gravity
  P air_density_sea_level_kgpm3{1.225};  // ISA sea level
  // Thrust model: the input T of eq. (33) is the propeller thrust in newtons, acting along a
  // body-fixed thrust line through the point (0, 0, thrust_offset_z_m), tilted nose-up from the
  // body x axis by thrust_incidence_rad. thrust_max_n is not used by the equations of motion
  // (limits belong to the actuator model); trim reports whether its solution respects it.
  P thrust_max_n{30.0};          // chosen: 2.5 m/s climb at 15.4 kg and 25 m/s (Table 1) + margin
  P thrust_incidence_rad{0.0};   // chosen: pusher propeller on the fuselage axis
  P thrust_offset_z_m{0.0};      // chosen: pusher propeller on the fuselage axis
  AeroCoefficientsT<P> aero;

  /// The same parameters in another scalar type (e.g. an AutoDiff scalar whose derivative
  /// directions are some of the aerodynamic derivatives).
  template <typename Q>
  AircraftParamsT<Q> cast() const;

  /// Every parameter by its key (for_each_param), for a parameter reader such as a component's
  /// (the descriptor's `aircraft.<key>`); P = double.
  template <class V>
  void visit(V& v);
};

using AeroCoefficients = AeroCoefficientsT<double>;
using AircraftParams = AircraftParamsT<double>;

/// Calls fn(key, unit, source, member) for every parameter, in a fixed order. The keys are the
/// names a parameter file uses; the aerodynamic keys follow the paper (C_L_alpha is lift, C_l_beta
/// is roll: keys are case-sensitive).
template <typename Params, typename Fn>
void for_each_param(Params& p, Fn&& fn) {
  fn("mass_kg", "kg", "chosen: 11.0 kg empty + 2.2 kg fuel (Table 1 range 11.0-15.4)", p.mass_kg);
  fn("Ixx_kgm2", "kg m^2", "Table 1", p.ixx_kgm2);
  fn("Iyy_kgm2", "kg m^2", "Table 1", p.iyy_kgm2);
  fn("Izz_kgm2", "kg m^2", "Table 1", p.izz_kgm2);
  fn("Ixz_kgm2", "kg m^2", "Table 1", p.ixz_kgm2);
  fn("wing_span_m", "m", "Table 1", p.wing_span_m);
  fn("wing_area_m2", "m^2", "Table 1", p.wing_area_m2);
  fn("mean_chord_m", "m", "chosen: mean geometric chord S/b", p.mean_chord_m);
  fn("gravity_mps2", "m/s^2", "standard gravity", p.gravity_mps2);
  fn("air_density_sea_level_kgpm3", "kg/m^3", "ISA sea level", p.air_density_sea_level_kgpm3);
  fn("thrust_max_n", "N", "chosen: Table 1 climb rate at max weight + margin", p.thrust_max_n);
  fn("thrust_incidence_rad", "rad", "chosen: thrust line on the body x axis",
     p.thrust_incidence_rad);
  fn("thrust_offset_z_m", "m", "chosen: thrust line through the CG", p.thrust_offset_z_m);
  auto& a = p.aero;
  fn("C_D_0", "-", "chosen: L/D about 12 at 25 m/s trim", a.c_drag_0);
  fn("C_D_alpha", "1/rad", "Table 2", a.c_drag_alpha);
  fn("C_D_delta_e", "1/rad", "Table 2", a.c_drag_delta_e);
  fn("C_D_delta_f", "1/rad", "chosen: flap profile drag", a.c_drag_delta_f);
  fn("C_D_k", "-", "chosen: induced drag factor, 0 (Table 2's C_D_alpha holds it near trim)",
     a.c_drag_k);
  fn("C_Y_beta", "1/rad", "Table 2", a.c_side_beta);
  fn("C_Y_p", "1/rad", "Table 2", a.c_side_p);
  fn("C_Y_r", "1/rad", "Table 2 (printed C_{v_r})", a.c_side_r);
  fn("C_Y_delta_r", "1/rad", "Table 2", a.c_side_delta_r);
  fn("C_L_0", "-", "chosen: zero-lift alpha -1.7 deg", a.c_lift_0);
  fn("C_L_alpha", "1/rad", "Table 2", a.c_lift_alpha);
  fn("C_L_q", "1/rad", "Table 2", a.c_lift_q);
  fn("C_L_delta_e", "1/rad", "chosen: elevon lift, -C_m_delta_e c / 0.55 m", a.c_lift_delta_e);
  fn("C_L_delta_f", "1/rad", "Table 2", a.c_lift_delta_f);
  fn("C_l_beta", "1/rad", "Table 2", a.c_roll_beta);
  fn("C_l_p", "1/rad", "Table 2", a.c_roll_p);
  fn("C_l_r", "1/rad", "Table 2", a.c_roll_r);
  fn("C_l_delta_a", "1/rad", "Table 2", a.c_roll_delta_a);
  fn("C_l_delta_r", "1/rad", "Table 2 (printed C_{l delta_nu})", a.c_roll_delta_r);
  fn("C_m_0", "-", "chosen: reflex, small trim elevon at 25 m/s", a.c_pitch_0);
  fn("C_m_alpha", "1/rad", "Table 2", a.c_pitch_alpha);
  fn("C_m_q", "1/rad", "Table 2", a.c_pitch_q);
  fn("C_m_delta_e", "1/rad", "Table 2 (printed C_{m delta_a})", a.c_pitch_delta_e);
  fn("C_m_delta_f", "1/rad", "chosen: flap moment, -C_L_delta_f 0.20 m / c", a.c_pitch_delta_f);
  fn("C_n_beta", "1/rad", "Table 2", a.c_yaw_beta);
  fn("C_n_p", "1/rad", "Table 2", a.c_yaw_p);
  fn("C_n_r", "1/rad", "Table 2", a.c_yaw_r);
  fn("C_n_delta_a", "1/rad", "Table 2", a.c_yaw_delta_a);
  fn("C_n_delta_r", "1/rad", "Table 2 (printed C_{n delta})", a.c_yaw_delta_r);
}

template <typename P>
template <class V>
void AircraftParamsT<P>::visit(V& v) {
  for_each_param(*this, [&](const char* key, const char* unit, const char* source, P& member) {
    v(key, member, {.unit = unit, .description = source});
  });
}

template <typename P>
template <typename Q>
AircraftParamsT<Q> AircraftParamsT<P>::cast() const {
  AircraftParamsT<Q> out;
  // Walk both structs in the same (fixed) order; the keys of the two walks are identical.
  std::vector<const P*> values;
  for_each_param(*this, [&](const char*, const char*, const char*, const P& v) {
    values.push_back(&v);
  });
  std::size_t i = 0;
  for_each_param(out, [&](const char*, const char*, const char*, Q& v) {
    v = Q(*values[i++]);
  });
  return out;
}

/// One row of the parameter table (what `ocp describe` and README.md print).
struct ParamInfo {
  std::string key;
  std::string unit;
  std::string source;
  double default_value;
};

/// The parameter table in for_each_param order, with the project defaults.
std::vector<ParamInfo> aircraft_param_info();

/// Parameters as key -> value (every key, in for_each_param's spelling).
std::map<std::string, double> to_map(const AircraftParams& params);

/// Starts from `base` (the project defaults unless given) and overrides every key present in
/// `values`. Throws std::invalid_argument naming the key when a key is unknown (with the closest
/// known key as a suggestion) or when the result fails validate_aircraft_params().
AircraftParams aircraft_params_from_map(const std::map<std::string, double>& values,
                                        const AircraftParams& base = AircraftParams{});

/// Throws std::invalid_argument naming the offending key and value when a value is not finite
/// or not physical (non-positive mass, inertia or geometry, an inertia matrix that is not
/// positive definite, negative density or gravity).
void validate_aircraft_params(const AircraftParams& params);

}  // namespace ocp::aircraft
