// Chi-square quantiles for the consistency tests (NEES, NIS), computed, not tabulated: the
// regularized lower incomplete gamma function P(k/2, x/2) by its power series
// (x < a + 1) or its continued fraction (modified Lentz), and the quantile by bisection on the
// CDF. Checked against tabulated values in ChiSquare.QuantilesMatchTables (sr_spf_test.cpp).
#pragma once

#include <cmath>
#include <limits>

namespace ocp::spf::test {

/// P(a, x) = gamma(a, x) / Gamma(a), the regularized lower incomplete gamma function.
inline double regularized_gamma_p(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double log_prefix = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1.0) {
    // Series: P = x^a e^-x / Gamma(a + 1) * sum_n x^n / ((a + 1) ... (a + n)).
    double term = 1.0 / a;
    double sum = term;
    for (int n = 1; n < 100000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-17) break;
    }
    return sum * std::exp(log_prefix);
  }
  // Continued fraction for Q = 1 - P (Lentz's method).
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a;
  double c = 1.0 / kTiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-16) break;
  }
  return 1.0 - std::exp(log_prefix) * h;
}

/// CDF of the chi-square distribution with k degrees of freedom.
inline double chi_square_cdf(double x, double k) { return regularized_gamma_p(0.5 * k, 0.5 * x); }

/// The p-quantile of chi-square(k), by bisection (relative accuracy ~1e-12).
inline double chi_square_quantile(double p, double k) {
  double lo = 0.0;
  double hi = k + 10.0 * std::sqrt(2.0 * k) + 50.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (chi_square_cdf(mid, k) < p) {
      lo = mid;
    } else {
      hi = mid;
    }
    if (hi - lo < 1e-13 * hi) break;
  }
  return 0.5 * (lo + hi);
}

/// Wilson-Hilferty approximation, an independent cross-check for large k.
inline double chi_square_quantile_wilson_hilferty(double z, double k) {
  const double c = 2.0 / (9.0 * k);
  const double t = 1.0 - c + z * std::sqrt(c);
  return k * t * t * t;
}

}  // namespace ocp::spf::test
