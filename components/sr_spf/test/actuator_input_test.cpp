// The filter's actuator model (actuator_input.hpp) against a fine explicit integration of
// dy/dt = sat_R((c - y) / tau), the oracle: end point and integral over each piece.
#include "actuator_input.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace ocp::spf {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Midpoint (RK2) integration with n steps; the integral by the trapezoid rule on the same grid.
ActuatorPiece integrate(double y0, double c, double h, double tau, double rate_max, int n) {
  auto rate = [&](double y) {
    const double r = tau > 0.0 ? (c - y) / tau : (c - y) * 1e12;
    return std::clamp(r, -rate_max, rate_max);
  };
  const double dt = h / n;
  double y = y0, integral = 0.0;
  for (int i = 0; i < n; ++i) {
    double next = y + dt * rate(y + 0.5 * dt * rate(y));
    // A pure rate limit (tau = 0) must not overshoot c in a step.
    if (tau == 0.0 && (c - y) * (c - next) < 0.0) next = c;
    integral += 0.5 * dt * (y + next);
    y = next;
  }
  return {y, integral};
}

TEST(ActuatorInput, PureLagIsTheExactExponential) {
  const ActuatorPiece p = advance_actuator(0.0, 1.0, 0.05, 0.02, kInf);
  EXPECT_NEAR(p.end, 1.0 - std::exp(-2.5), 1e-15);
  EXPECT_NEAR(p.integral, 0.05 - 0.02 * (1.0 - std::exp(-2.5)), 1e-15);
}

TEST(ActuatorInput, NoLagNoLimitIsTheCommand) {
  const ActuatorPiece p = advance_actuator(0.3, -0.1, 0.05, 0.0, kInf);
  EXPECT_EQ(p.end, -0.1);
  EXPECT_NEAR(p.integral, -0.005, 1e-18);
}

TEST(ActuatorInput, ZeroLengthPieceKeepsTheState) {
  const ActuatorPiece p = advance_actuator(0.2, 1.0, 0.0, 0.02, 3.5);
  EXPECT_EQ(p.end, 0.2);
  EXPECT_EQ(p.integral, 0.0);
}

TEST(ActuatorInput, RateLimitedStepRampsThenLags) {
  // 0.3 rad step, 0.02 s lag, 3.5 rad/s: the lag alone would start at 15 rad/s, so the ramp
  // lasts (0.3 - 3.5 * 0.02) / 3.5 = 0.0657 s; a 0.05 s piece ends on the ramp.
  const ActuatorPiece on_ramp = advance_actuator(0.0, 0.3, 0.05, 0.02, 3.5);
  EXPECT_NEAR(on_ramp.end, 0.175, 1e-15);
  EXPECT_NEAR(on_ramp.integral, 3.5 * 0.05 * 0.05 / 2.0, 1e-15);
  const ActuatorPiece past = advance_actuator(0.0, 0.3, 0.1, 0.02, 3.5);
  const double ramp = (0.3 - 0.07) / 3.5;
  EXPECT_NEAR(past.end, 0.3 - 0.07 * std::exp(-(0.1 - ramp) / 0.02), 1e-15);
  EXPECT_LT(past.end, 0.3);
  EXPECT_GT(past.end, 0.175);
}

TEST(ActuatorInput, MatchesAFineIntegrationOnRandomPieces) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(-0.35, 0.35), len(0.0005, 0.2), lag(0.0, 0.3),
      rate(0.2, 20.0), pick(0.0, 1.0);
  int ramps = 0;
  for (int k = 0; k < 400; ++k) {
    const double y0 = pos(rng), c = pos(rng), h = len(rng);
    const double tau = pick(rng) < 0.15 ? 0.0 : lag(rng);
    const double r = pick(rng) < 0.15 ? kInf : rate(rng);
    if (tau == 0.0 && !std::isfinite(r)) continue;
    if (std::isfinite(r) && std::fabs(c - y0) > r * tau) ++ramps;
    const ActuatorPiece exact = advance_actuator(y0, c, h, tau, r);
    const ActuatorPiece fine = integrate(y0, c, h, tau, r, 20000);
    // The oracle's error: the kink where the ramp meets the lag, O(dt) in one step.
    const double tol = 1e-6 + 2.0 * (std::isfinite(r) ? r : 1.0) * h / 20000;
    EXPECT_NEAR(exact.end, fine.end, tol) << "y0 " << y0 << " c " << c << " h " << h << " tau " << tau << " R " << r;
    EXPECT_NEAR(exact.integral, fine.integral, tol * h) << "y0 " << y0 << " c " << c << " h " << h;
    // Never past the command, and monotone towards it.
    EXPECT_LE(std::fabs(c - exact.end), std::fabs(c - y0) + 1e-15);
  }
  EXPECT_GT(ramps, 100);  // the rate limit was exercised
}

TEST(ActuatorInput, SplittingAPieceChangesNothing) {
  // The component cuts pieces at command times and step ends: two halves equal one piece.
  for (const double r : {3.5, kInf}) {
    const ActuatorPiece whole = advance_actuator(-0.2, 0.3, 0.08, 0.02, r);
    const ActuatorPiece a = advance_actuator(-0.2, 0.3, 0.03, 0.02, r);
    const ActuatorPiece b = advance_actuator(a.end, 0.3, 0.05, 0.02, r);
    EXPECT_NEAR(whole.end, b.end, 1e-15);
    EXPECT_NEAR(whole.integral, a.integral + b.integral, 1e-15);
  }
}

}  // namespace
}  // namespace ocp::spf
