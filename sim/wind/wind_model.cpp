#include "sim/wind/wind_model.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <numbers>

namespace ocp::sim {
namespace {

constexpr double kSqrt3 = 1.7320508075688772;
constexpr double kDryden1000Ft = 1000.0;  // top of the MIL-F-8785C low-altitude model [ft]

[[noreturn]] void fail(const std::string& field, double value, const char* expected) {
  std::ostringstream os;
  os << "wind parameter '" << field << "' = " << value << ": expected " << expected;
  throw std::invalid_argument(os.str());
}

void require_finite(const std::string& field, double v) {
  if (!std::isfinite(v)) fail(field, v, "a finite number");
}
void require_non_negative(const std::string& field, double v) {
  if (!(std::isfinite(v) && v >= 0.0)) fail(field, v, "a finite value >= 0");
}
void require_positive(const std::string& field, double v) {
  if (!(std::isfinite(v) && v > 0.0)) fail(field, v, "a finite value > 0");
}

// P(3, x) = 1 - e^-x (1 + x + x^2 / 2), the regularised lower incomplete gamma function. For
// small x the closed form cancels (it is x^3 / 6 + ...), so sum the series e^-x sum_{k>=3} x^k/k!.
double regularized_gamma_3(double x) {
  if (x >= 1.0) return 1.0 - std::exp(-x) * (1.0 + x + 0.5 * x * x);
  double term = x * x * x / 6.0;
  double sum = 0.0;
  for (int k = 4; k < 40 && term > 1e-18 * sum; ++k) {
    sum += term;
    term *= x / k;
  }
  return std::exp(-x) * sum;
}

}  // namespace

double w20_mps(TurbulenceSeverity severity) {
  switch (severity) {
    case TurbulenceSeverity::kLight:
      return 15.0 * kKnotMps;
    case TurbulenceSeverity::kModerate:
      return 30.0 * kKnotMps;
    case TurbulenceSeverity::kSevere:
      return 45.0 * kKnotMps;
  }
  return 0.0;
}

void validate_wind_params(const WindParams& p) {
  require_non_negative("steady_speed_mps", p.steady_speed_mps);
  require_finite("steady_from_deg", p.steady_from_deg);
  for (int i = 0; i < 3; ++i) {
    require_finite("steady_ned_mps[" + std::to_string(i) + "]", p.steady_ned_mps(i));
  }
  for (std::size_t g = 0; g < p.gusts.size(); ++g) {
    const DiscreteGust& gust = p.gusts[g];
    const std::string prefix = "gusts[" + std::to_string(g) + "].";
    require_finite(prefix + "start_s", gust.start_s);
    require_non_negative(prefix + "duration_s", gust.duration_s);
    require_non_negative(prefix + "length_m", gust.length_m);
    for (int i = 0; i < 3; ++i) {
      require_finite(prefix + "amplitude_ned_mps[" + std::to_string(i) + "]",
                     gust.amplitude_ned_mps(i));
    }
    if ((gust.duration_s > 0.0) == (gust.length_m > 0.0)) {
      fail(prefix + (gust.duration_s > 0.0 ? "length_m" : "duration_s"),
           gust.duration_s > 0.0 ? gust.length_m : gust.duration_s,
           "exactly one of duration_s and length_m > 0 (the gust's extent in time or distance)");
    }
  }
  require_non_negative("turbulence_w20_mps", p.turbulence_w20_mps);
  require_positive("turbulence_min_altitude_m", p.turbulence_min_altitude_m);
  require_positive("turbulence_min_airspeed_mps", p.turbulence_min_airspeed_mps);
  if (p.turbulence_axes != TurbulenceAxes::kFlightPath &&
      p.turbulence_axes != TurbulenceAxes::kMeanWind) {
    fail("turbulence_axes", static_cast<double>(p.turbulence_axes), "kFlightPath or kMeanWind");
  }
}

Eigen::Vector3d steady_wind_ned(const WindParams& p) {
  // The wind blows FROM steady_from_deg, so it moves towards the opposite direction.
  const double from_rad = p.steady_from_deg * (std::numbers::pi / 180.0);
  return Eigen::Vector3d(-p.steady_speed_mps * std::cos(from_rad),
                         -p.steady_speed_mps * std::sin(from_rad), 0.0) +
         p.steady_ned_mps;
}

double gust_shape(double fraction, bool hold_after_peak) {
  if (!(fraction > 0.0)) return 0.0;  // also NaN
  if (hold_after_peak && fraction >= 0.5) return 1.0;
  if (fraction >= 1.0) return 0.0;
  return 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * fraction));
}

DrydenScales dryden_low_altitude_scales(double altitude_m, double w20, double min_altitude_m) {
  // MIL-F-8785C / MIL-HDBK-1797 low-altitude model, in feet.
  const double h_ft = std::clamp(altitude_m / kFootM, min_altitude_m / kFootM, kDryden1000Ft);
  const double base = 0.177 + 0.000823 * h_ft;
  DrydenScales s{};
  s.length_u_m = h_ft / std::pow(base, 1.2) * kFootM;
  s.length_v_m = s.length_u_m;
  s.length_w_m = h_ft * kFootM;
  s.sigma_w_mps = 0.1 * w20;
  s.sigma_u_mps = s.sigma_w_mps / std::pow(base, 0.4);
  s.sigma_v_mps = s.sigma_u_mps;
  return s;
}

DrydenFirstOrderStep dryden_first_order_step(double time_constant_s, double dt_s) {
  // ds/dt = -s / T + sqrt(2 / T) n has variance 1 and correlation e^(-tau / T) (the Dryden
  // longitudinal spectrum); over dt exactly s' = e^(-dt/T) s + sqrt(1 - e^(-2 dt/T)) n.
  const double r = dt_s / time_constant_s;
  return DrydenFirstOrderStep{std::exp(-r), std::sqrt(-std::expm1(-2.0 * r))};
}

DrydenSecondOrderStep dryden_second_order_step(double time_constant_s, double dt_s) {
  // Continuous model in s = (z, T zdot), omega = 1 / T, unit output variance:
  //   ds/dt = omega [0 1; -1 -2] s + [0; sqrt(omega)] n,   y = s_1 + sqrt(3) s_2.
  // Transition (critically damped, double pole at -omega), with r = omega dt, a = e^-r:
  //   phi = a [1 + r, r; -r, 1 - r].
  // Step covariance Q = integral_0^dt e^(A tau) B B^T e^(A^T tau) d tau; with x = 2 r and the
  // regularised incomplete gamma functions P(n + 1, x) the integrals reduce to
  //   Q11 = P(3, x) / 4,  Q12 = e^-x x^2 / 8,  Q22 = e^-x x / 2 + P(3, x) / 4,
  // (P(1,x) - P(2,x) = e^-x x and P(2,x) - P(3,x) = e^-x x^2 / 2 exactly), which are free of
  // cancellation for small dt / T, unlike P_inf - phi P_inf phi^T. Q -> I/4 = P_inf as dt -> inf.
  const double r = dt_s / time_constant_s;
  const double a = std::exp(-r);
  DrydenSecondOrderStep out;
  out.phi << a * (1.0 + r), a * r, -a * r, a * (1.0 - r);
  const double x = 2.0 * r;
  const double ex = std::exp(-x);
  const double p3 = regularized_gamma_3(x);
  const double q11 = 0.25 * p3;
  const double q12 = 0.125 * ex * x * x;
  const double q22 = 0.5 * ex * x + 0.25 * p3;
  // Lower Cholesky factor of the 2 x 2 covariance.
  const double l11 = std::sqrt(q11);
  const double l21 = l11 > 0.0 ? q12 / l11 : 0.0;
  const double l22 = std::sqrt(std::max(q22 - l21 * l21, 0.0));
  out.gain << l11, 0.0, l21, l22;
  return out;
}

double GaussianSource::next_within(double limit) {
  for (;;) {
    const double n = next();
    if (std::abs(n) <= limit) return n;
  }
}

double GaussianSource::next() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // Two uniforms in (0, 1) from the top 53 bits (never 0, so the log is finite), then the
  // Box-Muller transform.
  constexpr double kTwoPowMinus53 = 1.0 / 9007199254740992.0;
  const double u1 = (static_cast<double>(engine_() >> 11) + 0.5) * kTwoPowMinus53;
  const double u2 = (static_cast<double>(engine_() >> 11) + 0.5) * kTwoPowMinus53;
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * std::numbers::pi * u2;
  spare_ = radius * std::sin(angle);
  has_spare_ = true;
  return radius * std::cos(angle);
}

WindModel::WindModel(const WindParams& params, std::uint64_t seed)
    : params_(params), noise_(seed) {
  validate_wind_params(params_);
  steady_ned_mps_ = steady_wind_ned(params_);
  gust_distance_m_.assign(params_.gusts.size(), 0.0);
  // Stationary start: u ~ N(0, 1), v and w states ~ N(0, I/4). Draw order u, v1, v2, w1, w2
  // (the same order every step uses).
  u_state_ = draw();
  v_state_(0) = 0.5 * draw();
  v_state_(1) = 0.5 * draw();
  w_state_(0) = 0.5 * draw();
  w_state_(1) = 0.5 * draw();
}

double WindModel::draw() {
  return params_.turbulence_bounded ? noise_.next_within(kBoundedSigmas) : noise_.next();
}

double WindModel::bounded_output(double y) const {
  return params_.turbulence_bounded ? std::clamp(y, -kBoundedSigmas, kBoundedSigmas) : y;
}

Eigen::Vector3d WindModel::gusts_at(double t_s) const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < params_.gusts.size(); ++i) {
    const DiscreteGust& g = params_.gusts[i];
    const double fraction = g.length_m > 0.0
                                ? (t_s > g.start_s ? gust_distance_m_[i] / g.length_m : 0.0)
                                : (t_s - g.start_s) / g.duration_s;
    sum += gust_shape(fraction, g.hold_after_peak) * g.amplitude_ned_mps;
  }
  return sum;
}

Eigen::Vector3d WindModel::unit_outputs() const {
  return Eigen::Vector3d(bounded_output(u_state_), bounded_output(v_state_(0) + kSqrt3 * v_state_(1)),
                         bounded_output(w_state_(0) + kSqrt3 * w_state_(1)));
}

Eigen::Vector3d WindModel::to_ned(const Eigen::Vector3d& unit, double altitude_m, double heading_rad) const {
  const DrydenScales s = dryden_low_altitude_scales(altitude_m, params_.turbulence_w20_mps,
                                                    params_.turbulence_min_altitude_m);
  const double ug = s.sigma_u_mps * unit(0);
  const double vg = s.sigma_v_mps * unit(1);
  const double wg = s.sigma_w_mps * unit(2);
  double axis_rad = heading_rad;
  if (params_.turbulence_axes == TurbulenceAxes::kMeanWind) {
    const double horizontal = std::hypot(steady_ned_mps_(0), steady_ned_mps_(1));
    if (horizontal >= 0.01) axis_rad = std::atan2(steady_ned_mps_(1), steady_ned_mps_(0));
  }
  const double c = std::cos(axis_rad);
  const double sn = std::sin(axis_rad);
  // u_g along the axis, v_g to its right (horizontal), w_g down.
  return Eigen::Vector3d(c * ug - sn * vg, sn * ug + c * vg, wg);
}

Eigen::Vector3d WindModel::turbulence_ned(double altitude_m, double heading_rad) const {
  return to_ned(unit_outputs(), altitude_m, heading_rad);
}

void WindModel::advance_filters(double dt_s, double altitude_m, double airspeed_mps) {
  // Forming filters over dt with the time constants L / V of this altitude and airspeed.
  const DrydenScales scales = dryden_low_altitude_scales(altitude_m, params_.turbulence_w20_mps,
                                                         params_.turbulence_min_altitude_m);
  const double v_mps = std::max(airspeed_mps, params_.turbulence_min_airspeed_mps);
  const DrydenFirstOrderStep su = dryden_first_order_step(scales.length_u_m / v_mps, dt_s);
  const DrydenSecondOrderStep sv = dryden_second_order_step(scales.length_v_m / v_mps, dt_s);
  const DrydenSecondOrderStep sw = dryden_second_order_step(scales.length_w_m / v_mps, dt_s);
  const double nu = draw();
  const Eigen::Vector2d nv(draw(), draw());
  const Eigen::Vector2d nw(draw(), draw());
  u_state_ = su.phi * u_state_ + su.gain * nu;
  v_state_ = (sv.phi * v_state_ + sv.gain * nv).eval();
  w_state_ = (sw.phi * w_state_ + sw.gain * nw).eval();
  if (params_.turbulence_bounded) {
    u_state_ = std::clamp(u_state_, -kBoundedSigmas, kBoundedSigmas);
    v_state_ = v_state_.cwiseMax(-0.5 * kBoundedSigmas).cwiseMin(0.5 * kBoundedSigmas);
    w_state_ = w_state_.cwiseMax(-0.5 * kBoundedSigmas).cwiseMin(0.5 * kBoundedSigmas);
  }
}

Eigen::Vector3d WindModel::bounded_unit_outputs(double t_s, double altitude_m, double airspeed_mps) {
  const double period = params_.turbulence_bounded_period_s;
  if (!grid_started_) {
    grid_started_ = true;
    grid_t0_s_ = std::floor(t_s / period) * period;
    grid_y0_ = unit_outputs();
    advance_filters(period, altitude_m, airspeed_mps);
    grid_y1_ = unit_outputs();
  }
  // A jump back restarts the grid there (the filters keep their states).
  if (t_s < grid_t0_s_) {
    grid_t0_s_ = std::floor(t_s / period) * period;
  }
  while (t_s >= grid_t0_s_ + period * (1.0 - 1e-9)) {
    grid_t0_s_ += period;
    grid_y0_ = grid_y1_;
    advance_filters(period, altitude_m, airspeed_mps);
    grid_y1_ = unit_outputs();
  }
  const double f = std::clamp((t_s - grid_t0_s_) / period, 0.0, 1.0);
  return grid_y0_ + f * (grid_y1_ - grid_y0_);
}

WindSample WindModel::step(double t_s, double dt_s, double airspeed_mps, double altitude_m,
                           double heading_rad) {
  WindSample out;
  if (!(std::isfinite(t_s) && std::isfinite(dt_s) && dt_s > 0.0 &&
        std::isfinite(airspeed_mps) && std::isfinite(altitude_m) &&
        std::isfinite(heading_rad))) {
    ++invalid_input_count_;
    out.w_ned_mps = chained_ ? w_end_ned_mps_ : steady_ned_mps_;
    out.turbulence_ned_mps = chained_ ? turbulence_end_ned_mps_ : Eigen::Vector3d::Zero();
    out.status = WindStatus::kInvalidInput;
    return out;
  }

  // w(t): the previous step's end value when the calls chain, so the wind is continuous.
  const bool chains = chained_ && std::abs(t_s - t_end_s_) <= 1e-9 * (1.0 + std::abs(t_s));
  if (chains) {
    out.w_ned_mps = w_end_ned_mps_;
    out.turbulence_ned_mps = turbulence_end_ned_mps_;
  } else {
    out.turbulence_ned_mps =
        params_.turbulence_bounded
            ? to_ned(bounded_unit_outputs(t_s, altitude_m, airspeed_mps), altitude_m, heading_rad)
            : turbulence_ned(altitude_m, heading_rad);
    out.w_ned_mps = steady_ned_mps_ + gusts_at(t_s) + out.turbulence_ned_mps;
  }

  // Advance to t + dt. Gusts given in metres progress with the distance flown through the air.
  const double t_end = t_s + dt_s;
  const double speed = std::max(airspeed_mps, 0.0);
  for (std::size_t i = 0; i < params_.gusts.size(); ++i) {
    const double start = params_.gusts[i].start_s;
    if (t_end > start) gust_distance_m_[i] += speed * (t_end - std::max(t_s, start));
  }

  if (params_.turbulence_bounded) {
    turbulence_end_ned_mps_ =
        to_ned(bounded_unit_outputs(t_end, altitude_m, airspeed_mps), altitude_m, heading_rad);
  } else {
    advance_filters(dt_s, altitude_m, airspeed_mps);
    turbulence_end_ned_mps_ = turbulence_ned(altitude_m, heading_rad);
  }
  w_end_ned_mps_ = steady_ned_mps_ + gusts_at(t_end) + turbulence_end_ned_mps_;
  t_end_s_ = t_end;
  chained_ = true;

  out.wdot_ned_mps2 = (w_end_ned_mps_ - out.w_ned_mps) / dt_s;
  return out;
}

namespace {

// Bound on the change of a forming filter's unit output y = c s over one grid period under
// the saturations: s' = sat(phi s + gain n), |n_j| <= 3, |s_j| <= s_max_j, sat 1-Lipschitz per
// component and the output clip 1-Lipschitz, so |y' - y| <= sum_i |c_i| (sum_j |phi - I|_ij
// s_max_j + 3 sum_j |gain_ij|). Linear interpolation between the grid points changes y over any
// interval up to the period by at most that much.
double first_order_period_change(double time_constant_s, double period_s) {
  const DrydenFirstOrderStep f = dryden_first_order_step(time_constant_s, period_s);
  return std::abs(f.phi - 1.0) * 3.0 + 3.0 * std::abs(f.gain);
}

double second_order_period_change(double time_constant_s, double period_s) {
  const DrydenSecondOrderStep f = dryden_second_order_step(time_constant_s, period_s);
  const Eigen::Matrix2d a = f.phi - Eigen::Matrix2d::Identity();
  const double c[2] = {1.0, kSqrt3};
  double out = 0.0;
  for (int i = 0; i < 2; ++i)
    out += c[i] * (std::abs(a(i, 0)) * 1.5 + std::abs(a(i, 1)) * 1.5 +
                   3.0 * (std::abs(f.gain(i, 0)) + std::abs(f.gain(i, 1))));
  return std::min(out, 6.0);  // the output clip: |y| <= 3
}

}  // namespace

TurbulenceEnvelope bounded_turbulence_envelope(double w20, double min_altitude_m,
                                               double max_altitude_m, double min_airspeed_mps,
                                               double max_airspeed_mps, double period_s,
                                               double max_turn_rate_radps,
                                               double altitude_clamp_m, double margin) {
  TurbulenceEnvelope e;
  e.period_s = period_s;
  if (!(w20 > 0.0)) return e;
  constexpr int kGrid = 24;
  for (int i = 0; i <= kGrid; ++i) {
    const double h = min_altitude_m + (max_altitude_m - min_altitude_m) * i / kGrid;
    const DrydenScales s = dryden_low_altitude_scales(h, w20, altitude_clamp_m);
    const double magnitude = 3.0 * std::sqrt(s.sigma_u_mps * s.sigma_u_mps +
                                             s.sigma_v_mps * s.sigma_v_mps +
                                             s.sigma_w_mps * s.sigma_w_mps);
    e.magnitude_mps = std::max(e.magnitude_mps, magnitude);
    for (int j = 0; j <= kGrid; ++j) {
      const double v = min_airspeed_mps + (max_airspeed_mps - min_airspeed_mps) * j / kGrid;
      const double du = s.sigma_u_mps * first_order_period_change(s.length_u_m / v, period_s);
      const double dv = s.sigma_v_mps * second_order_period_change(s.length_v_m / v, period_s);
      const double dw = s.sigma_w_mps * second_order_period_change(s.length_w_m / v, period_s);
      // The components' change, then the axes' rotation with the heading over the period.
      const double change = std::sqrt(du * du + dv * dv + dw * dw) +
                            max_turn_rate_radps * period_s * magnitude;
      e.period_change_mps = std::max(e.period_change_mps, change);
    }
  }
  e.magnitude_mps *= margin;
  e.period_change_mps *= margin;
  return e;
}

}  // namespace ocp::sim
