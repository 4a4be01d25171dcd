// Wind field for the simulator: the w_k of the paper's eq. (34), plus its rate for the
// aircraft model's changing-wind form dynamics(x, u, w, wdot, params).
//
//   w(t) = steady + sum of discrete gusts (1-cosine) + Dryden turbulence      [NED, m/s]
//
//  - steady wind: speed and meteorological direction (where the wind blows FROM), plus NED
//    components; both are summed.
//  - discrete gusts: the "1-cosine" discrete gust of MIL-F-8785C section 3.7, as a full
//    bump (up to the amplitude at mid-extent and back to zero) or, with hold_after_peak, the
//    standard's ramp that builds up over d_m and stays; extent in time or in distance flown.
//  - turbulence: the Dryden form of MIL-F-8785C section 3.7 (equations in README.md) with its
//    low-altitude scale lengths and intensities (h < 1000 ft; also MIL-HDBK-1797),
//    forming filters discretised exactly for each step, driven by seeded white noise.
//
// One call of WindModel::step(t, dt, ...) covers the simulator step [t, t + dt]. It returns
// w(t) and wdot = (w(t + dt) - w(t)) / dt, so the linear interpolation w(t) + wdot tau that
// ocp::aircraft::rk4_step applies over the step ends exactly (to rounding) at w(t + dt), and the
// next call returns that same w(t + dt) as its w: the wind the aircraft sees is continuous and
// piecewise linear in time. Airspeed, altitude and heading are held over the step.
//
// Middleware-free: std and Eigen only. Configuration errors throw std::invalid_argument naming
// the field; step() never throws (a bad input is a status and a counter).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <vector>

namespace ocp::sim {

inline constexpr double kFootM = 0.3048;            // international foot
inline constexpr double kKnotMps = 1852.0 / 3600.0;  // international knot

/// MIL-F-8785C low-altitude turbulence: wind speed at 20 ft for the low-altitude intensities.
enum class TurbulenceSeverity { kLight, kModerate, kSevere };
/// W20 of a severity: light 15 kt, moderate 30 kt, severe 45 kt [m/s].
double w20_mps(TurbulenceSeverity severity);

/// One discrete gust, MIL-F-8785C section 3.7 ("1-cosine"). With g = the fraction of its
/// extent covered, the gust adds amplitude_ned_mps * (1 - cos(2 pi g)) / 2 for 0 <= g <= 1 and
/// nothing outside (peak at g = 1/2: the standard's gust length d_m is half the extent). With
/// hold_after_peak it is the standard's ramp: it builds up over the first half and then stays
/// at the amplitude for good. The extent is given either in time or in distance flown through
/// the air (exactly one of duration_s, length_m is > 0).
struct DiscreteGust {
  double start_s = 0.0;     // simulation time at which the gust begins [s]
  double duration_s = 0.0;  // extent in time [s] (g = (t - start_s) / duration_s), or 0
  double length_m = 0.0;    // extent in air distance [m] = 2 d_m (g = distance flown since
                            // start_s at the airspeed given to step() / length_m), or 0
  Eigen::Vector3d amplitude_ned_mps = Eigen::Vector3d::Zero();  // peak added wind, NED [m/s]
  bool hold_after_peak = false;

  /// A table row of a parameter reader (`wind.gusts` of the simulator component).
  template <class V>
  void visit(V& v) {
    v("start_s", start_s, {.unit = "s", .min = 0.0, .required = true});
    v("duration_s", duration_s, {.unit = "s", .min = 0.0});
    v("length_m", length_m, {.unit = "m", .min = 0.0});
    v("amplitude_ned_mps", amplitude_ned_mps, {.unit = "m/s", .required = true});
    v("hold", hold_after_peak, {.description = "hold the peak after it"});
  }
  template <class E>
  void check(E& error) const {
    if ((duration_s > 0.0) == (length_m > 0.0))
      error("duration_s", "exactly one of duration_s, length_m > 0", "both or neither");
  }
};

/// Axes the Dryden components (u_g, v_g, w_g) are generated in before rotation to NED.
enum class TurbulenceAxes {
  kFlightPath,  // u_g along the horizontal direction heading_rad given to step(), v_g 90 deg to
                // its right, w_g down (the direction the aircraft samples the frozen field in)
  kMeanWind,    // u_g along the horizontal steady wind (where it blows to), as MIL-HDBK-1797
                // does at low altitude; falls back to kFlightPath when that wind is below
                // 0.01 m/s
};

struct WindParams {
  // Steady wind = speed/direction part + NED components (both default to zero).
  double steady_speed_mps = 0.0;
  double steady_from_deg = 0.0;   // direction the wind blows FROM, clockwise from true north
                                  // (270 = a westerly, blowing towards the east)
  Eigen::Vector3d steady_ned_mps = Eigen::Vector3d::Zero();  // added as is [m/s]

  std::vector<DiscreteGust> gusts;

  // Dryden turbulence (MIL-F-8785C low altitude). W20 = 0 switches it off.
  double turbulence_w20_mps = 0.0;           // wind speed at 20 ft [m/s]; see w20_mps()
  double turbulence_min_altitude_m = 3.048;  // altitude clamp (10 ft): L_w = h must stay > 0
  double turbulence_min_airspeed_mps = 1.0;  // airspeed clamp for the time constants L / V
  TurbulenceAxes turbulence_axes = TurbulenceAxes::kFlightPath;
  // Bounded mode (for set-membership filters, as the sensors have one): the forming filters are
  // advanced on a grid of turbulence_bounded_period_s (their exact discretisation over it),
  // driven by white noise truncated to |n| <= 3 per component, their unit-variance states
  // saturated at three stationary standard deviations (u: 3; v, w: 1.5 each) and their outputs
  // at 3; between grid points the turbulence is linear in time. So every component is within
  // 3 sigma and the turbulence changes by a bounded amount over any interval up to the period
  // (bounded_turbulence_envelope()). The spectrum is Dryden's but for the rare saturations and
  // above 1 / period (wavelengths under V period, 1.25 m at 25 m/s and 0.05 s).
  bool turbulence_bounded = false;
  double turbulence_bounded_period_s = 0.05;
};

/// Throws std::invalid_argument naming the field (e.g. "gusts[1].duration_s") and its value when
/// a value is not finite or out of range: speeds, W20 and extents >= 0, the clamps > 0, each
/// gust with exactly one of duration_s, length_m > 0.
void validate_wind_params(const WindParams& params);

/// The steady part in NED [m/s]: speed * (-cos(from), -sin(from), 0) + steady_ned_mps.
Eigen::Vector3d steady_wind_ned(const WindParams& params);

/// Shape of a discrete gust at fraction g of its extent: (1 - cos 2 pi g) / 2 on [0, 1], 0
/// outside (with hold: 1 for g >= 1/2).
double gust_shape(double fraction, bool hold_after_peak);

/// Low-altitude scale lengths and intensities, MIL-F-8785C section 3.7 (MIL-HDBK-1797), with
/// h in feet clamped to [min_altitude, 1000 ft]:
///   L_u = L_v = h / (0.177 + 0.000823 h)^1.2,  L_w = h,
///   sigma_w = 0.1 W20,  sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4.
/// Above 1000 ft the 1000 ft values are held (the medium/high-altitude model, which would blend
/// towards L = 1750 ft and the exceedance-probability intensities by 2000 ft, is not modelled).
struct DrydenScales {
  double length_u_m;
  double length_v_m;
  double length_w_m;
  double sigma_u_mps;
  double sigma_v_mps;
  double sigma_w_mps;
};
DrydenScales dryden_low_altitude_scales(double altitude_m, double w20_mps,
                                        double min_altitude_m);

/// Exact discretisation over dt of the unit-variance longitudinal forming filter
/// (time constant T = L_u / V): s_{k+1} = phi s_k + gain n_k, n_k ~ N(0, 1).
struct DrydenFirstOrderStep {
  double phi;
  double gain;
};
DrydenFirstOrderStep dryden_first_order_step(double time_constant_s, double dt_s);

/// Exact discretisation over dt of the unit-variance lateral/vertical forming filter
/// (1 + sqrt(3) T s) / (1 + T s)^2, T = L / V, in the states s = (z, T dz/dt) with z the output of
/// 1 / (1 + T s)^2: s_{k+1} = phi s_k + gain n_k, n_k ~ N(0, I2), gain lower triangular with
/// gain gain^T = the exact step covariance; output y = s_1 + sqrt(3) s_2 (unit variance). The
/// stationary covariance of s is I/4 for every T, so T may change between steps.
struct DrydenSecondOrderStep {
  Eigen::Matrix2d phi;
  Eigen::Matrix2d gain;
};
DrydenSecondOrderStep dryden_second_order_step(double time_constant_s, double dt_s);

/// What the bounded turbulence mode guarantees over a flight envelope: the turbulence vector's
/// magnitude and how much it can change over any interval up to the grid period, whatever the
/// altitude and airspeed in the envelope and whatever the heading does at up to
/// max_turn_rate_radps (the flight-path axes rotate with it). Derived from the saturations and
/// each forming filter's transition and gain over the period (worst case over a grid of the
/// envelope, times `margin` for the slow drift of the intensities with altitude).
struct TurbulenceEnvelope {
  double magnitude_mps = 0.0;        ///< |turbulence| <= this [m/s]
  double period_change_mps = 0.0;    ///< |turbulence(t + tau) - turbulence(t)| <= this, tau <= period
  double period_s = 0.0;
};
TurbulenceEnvelope bounded_turbulence_envelope(double w20_mps, double min_altitude_m,
                                               double max_altitude_m, double min_airspeed_mps,
                                               double max_airspeed_mps, double period_s = 0.05,
                                               double max_turn_rate_radps = 0.6,
                                               double altitude_clamp_m = 3.048, double margin = 1.1);

/// White noise for the forming filters: std::mt19937_64 (fully specified by the standard) and
/// Box-Muller written out here, so a seed gives the same sequence with any standard library
/// (given the same libm log/sin/cos, which glibc computes to within an ulp).
class GaussianSource {
 public:
  explicit GaussianSource(std::uint64_t seed) : engine_(seed) {}
  double next();
  /// A draw of the normal distribution truncated to [-limit, limit] (redrawn beyond it).
  double next_within(double limit);

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

enum class WindStatus {
  kOk,
  kInvalidInput,  // non-finite input or dt <= 0: w is the last value, wdot = 0, nothing advanced
};

struct WindSample {
  Eigen::Vector3d w_ned_mps = Eigen::Vector3d::Zero();         // wind at t, NED [m/s]
  Eigen::Vector3d wdot_ned_mps2 = Eigen::Vector3d::Zero();     // (w(t + dt) - w(t)) / dt [m/s^2]
  Eigen::Vector3d turbulence_ned_mps = Eigen::Vector3d::Zero();  // Dryden part of w_ned_mps
  WindStatus status = WindStatus::kOk;
};

/// The wind the aircraft flies through. Deterministic: the same params and seed and the same
/// sequence of step() arguments give bit-identical samples.
class WindModel {
 public:
  /// Validates params (throws std::invalid_argument) and draws the turbulence states from their
  /// stationary distribution (the process is stationary from the first step).
  WindModel(const WindParams& params, std::uint64_t seed);

  /// Advances over [t_s, t_s + dt_s] with the airspeed (through the air, for L / V and for gusts
  /// given in metres), altitude (up, m) and heading (rad from north, for kFlightPath axes) held.
  /// Consecutive calls must chain: t of a call = t + dt of the previous one (within 1e-9 s);
  /// otherwise the call restarts the chain at t (w(t) recomputed; the turbulence keeps its state).
  /// Never throws.
  WindSample step(double t_s, double dt_s, double airspeed_mps, double altitude_m,
                  double heading_rad);

  const WindParams& params() const { return params_; }
  /// Calls that returned WindStatus::kInvalidInput.
  std::uint64_t invalid_input_count() const { return invalid_input_count_; }

 private:
  Eigen::Vector3d gusts_at(double t_s) const;
  Eigen::Vector3d turbulence_ned(double altitude_m, double heading_rad) const;
  Eigen::Vector3d to_ned(const Eigen::Vector3d& unit, double altitude_m, double heading_rad) const;
  double draw();                           // the forming filters' white noise (truncated when bounded)
  double bounded_output(double y) const;   // the output clip of the bounded mode
  // Bounded mode: the unit outputs at the grid points either side of t, advancing the filters
  // over the grid (with the time constants of this altitude and airspeed) as t reaches them.
  Eigen::Vector3d bounded_unit_outputs(double t_s, double altitude_m, double airspeed_mps);
  Eigen::Vector3d unit_outputs() const;    // of the current states
  void advance_filters(double dt_s, double altitude_m, double airspeed_mps);
  static constexpr double kBoundedSigmas = 3.0;
  bool grid_started_ = false;
  double grid_t0_s_ = 0.0;                 // the grid point at or before the current time
  Eigen::Vector3d grid_y0_ = Eigen::Vector3d::Zero(), grid_y1_ = Eigen::Vector3d::Zero();

  WindParams params_;
  Eigen::Vector3d steady_ned_mps_;
  GaussianSource noise_;
  // Unit-variance forming-filter states: u (first order), v and w (second order, (z, T dz/dt)).
  double u_state_ = 0.0;
  Eigen::Vector2d v_state_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d w_state_ = Eigen::Vector2d::Zero();
  std::vector<double> gust_distance_m_;  // distance flown since each gust started
  // The chain: w at the end of the previous step (returned as the next step's w).
  bool chained_ = false;
  double t_end_s_ = 0.0;
  Eigen::Vector3d w_end_ned_mps_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d turbulence_end_ned_mps_ = Eigen::Vector3d::Zero();
  std::uint64_t invalid_input_count_ = 0;
};

}  // namespace ocp::sim
