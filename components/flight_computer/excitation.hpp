// Excitation for system identification: doublets superposed on the flight computer's surface
// commands, so that an estimator of the aerodynamic derivatives (the SR-SPF's aero model) sees
// the short-period, roll and Dutch-roll responses, not only the slow turns of a pattern.
// Middleware-free, deterministic (a function of time only).
//
// A doublet of amplitude A and pulse width T on one channel: +A for T, then -A for T, then 0.
// Channels take turns: elevator at t0, aileron at t0 + spacing, rudder at t0 + 2 spacing, then
// the cycle repeats every 3 spacings. Zero amplitude on a channel skips it.
#pragma once

#include <array>
#include <cmath>
#include <numbers>

namespace ocp::fc {

struct ExcitationParams {
  double start_s = 10.0;          ///< first doublet
  double spacing_s = 10.0;        ///< between the starts of consecutive doublets (any channel)
  double pulse_s = 0.5;           ///< width of each half of a doublet
  double elevator_rad = 0.0;      ///< amplitudes; 0 = channel not excited
  double aileron_rad = 0.0;
  double rudder_rad = 0.0;
  bool enabled() const { return elevator_rad != 0.0 || aileron_rad != 0.0 || rudder_rad != 0.0; }

  template <class V>
  void visit(V& v) {
    constexpr double kDeg = std::numbers::pi / 180.0;
    v("start_s", start_s, {.unit = "s", .min = 0.0, .description = "first doublet (system identification)"});
    v("spacing_s", spacing_s, {.unit = "s", .min = 0.01, .description = "between doublets; channels take turns: elevator, aileron, rudder"});
    v("pulse_s", pulse_s, {.unit = "s", .min = 0.001, .description = "half-width of a doublet"});
    v("elevator_deg", elevator_rad, {.unit = "deg", .description = "doublet amplitude; 0: none", .scale = kDeg});
    v("aileron_deg", aileron_rad, {.unit = "deg", .scale = kDeg});
    v("rudder_deg", rudder_rad, {.unit = "deg", .scale = kDeg});
  }
};

/// The offsets [elevator, aileron, rudder] to add to the commands at time t.
inline std::array<double, 3> excitation_at(const ExcitationParams& p, double t_s) {
  std::array<double, 3> out{0.0, 0.0, 0.0};
  if (!p.enabled() || !(t_s >= p.start_s) || !(p.spacing_s > 0.0) || !(p.pulse_s > 0.0)) return out;
  const double since = t_s - p.start_s;
  const long slot = static_cast<long>(std::floor(since / p.spacing_s));
  const double in_slot = since - static_cast<double>(slot) * p.spacing_s;
  const int channel = static_cast<int>(slot % 3);
  const double amp[3] = {p.elevator_rad, p.aileron_rad, p.rudder_rad};
  if (in_slot < p.pulse_s) out[static_cast<std::size_t>(channel)] = amp[channel];
  else if (in_slot < 2.0 * p.pulse_s) out[static_cast<std::size_t>(channel)] = -amp[channel];
  return out;
}

}  // namespace ocp::fc
