// Tests of the hyper-dual number type on its own: exact derivatives of the elementary functions,
// Hessians of a composite function against finite differences, and enclosure over intervals.
#include "sim/aircraft/hyper_dual.hpp"
#include "sim/aircraft/interval.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

namespace ocp::aircraft {
namespace {

using Hd = HyperDual<double>;

// Value, first and second derivative through a hyper-dual seeded in both directions.
struct Derivs {
  double f0, f1, f2;
};
Derivs through(const std::function<Hd(const Hd&)>& g, double x) {
  const Hd y = g(Hd::variable(x, true, true));
  EXPECT_EQ(y.eps1(), y.eps2());
  return {y.value(), y.eps1(), y.eps12()};
}

TEST(HyperDual, ElementaryFunctionsHaveExactFirstAndSecondDerivatives) {
  struct Case {
    std::string name;
    std::function<Hd(const Hd&)> g;
    std::function<double(double)> d1, d2;
  };
  const std::vector<Case> cases = {
      {"sin", [](const Hd& x) { return sin(x); }, [](double x) { return std::cos(x); },
       [](double x) { return -std::sin(x); }},
      {"cos", [](const Hd& x) { return cos(x); }, [](double x) { return -std::sin(x); },
       [](double x) { return -std::cos(x); }},
      {"tan", [](const Hd& x) { return tan(x); },
       [](double x) { return 1.0 / (std::cos(x) * std::cos(x)); },
       [](double x) { return 2.0 * std::tan(x) / (std::cos(x) * std::cos(x)); }},
      {"exp", [](const Hd& x) { return exp(x); }, [](double x) { return std::exp(x); },
       [](double x) { return std::exp(x); }},
      {"log", [](const Hd& x) { return log(x); }, [](double x) { return 1.0 / x; },
       [](double x) { return -1.0 / (x * x); }},
      {"sqrt", [](const Hd& x) { return sqrt(x); }, [](double x) { return 0.5 / std::sqrt(x); },
       [](double x) { return -0.25 / (x * std::sqrt(x)); }},
      {"atan", [](const Hd& x) { return atan(x); }, [](double x) { return 1.0 / (1.0 + x * x); },
       [](double x) { return -2.0 * x / ((1.0 + x * x) * (1.0 + x * x)); }},
      {"1/x", [](const Hd& x) { return 1.0 / x; }, [](double x) { return -1.0 / (x * x); },
       [](double x) { return 2.0 / (x * x * x); }},
      {"x^3", [](const Hd& x) { return pow(x, 3); }, [](double x) { return 3.0 * x * x; },
       [](double x) { return 6.0 * x; }},
      {"x^-2", [](const Hd& x) { return pow(x, -2); }, [](double x) { return -2.0 / (x * x * x); },
       [](double x) { return 6.0 / (x * x * x * x); }},
      {"x*x", [](const Hd& x) { return x * x; }, [](double x) { return 2.0 * x; },
       [](double) { return 2.0; }},
  };
  for (const Case& c : cases) {
    for (double x : {0.3, 0.9, 1.4, 2.5}) {
      const Derivs d = through(c.g, x);
      EXPECT_NEAR(d.f1, c.d1(x), 1e-13 * (1.0 + std::abs(c.d1(x)))) << c.name << " at " << x;
      EXPECT_NEAR(d.f2, c.d2(x), 1e-13 * (1.0 + std::abs(c.d2(x)))) << c.name << " at " << x;
    }
  }
}

TEST(HyperDual, MixedProductSeedsGiveTheCrossDerivative) {
  // d2(x y)/dx dy = 1, d2(x y)/dx^2 = 0: the e1e2 part needs the a1 b2 + a2 b1 term.
  const Hd x = Hd::variable(3.0, true, false);
  const Hd y = Hd::variable(-2.0, false, true);
  const Hd xy = x * y;
  EXPECT_DOUBLE_EQ(xy.value(), -6.0);
  EXPECT_DOUBLE_EQ(xy.eps1(), -2.0);
  EXPECT_DOUBLE_EQ(xy.eps2(), 3.0);
  EXPECT_DOUBLE_EQ(xy.eps12(), 1.0);
  const Hd xx = Hd::variable(3.0, true, false) * Hd::variable(3.0, true, false);
  EXPECT_DOUBLE_EQ(xx.eps12(), 0.0);
  // Constants mix on either side without changing the derivative parts' structure.
  const Hd z = (2.0 * x + 1) / 4.0 - 0.5 * x + 3 - x / 2;  // = 3.25 - x/2
  EXPECT_DOUBLE_EQ(z.value(), 1.75);
  EXPECT_DOUBLE_EQ(z.eps1(), -0.5);
  EXPECT_DOUBLE_EQ(z.eps12(), 0.0);
}

// A composite of every supported operation.
template <typename S>
Eigen::Matrix<S, 2, 1> composite(const Eigen::Matrix<S, 3, 1>& v) {
  using std::atan;
  using std::cos;
  using std::exp;
  using std::log;
  using std::pow;
  using std::sin;
  using std::sqrt;
  using std::tan;
  const S& x = v(0);
  const S& y = v(1);
  const S& z = v(2);
  Eigen::Matrix<S, 2, 1> out;
  out(0) = sin(x) * exp(y) / (1.0 + x * x) + log(y) * sqrt(x) + tan(0.3 * x * y) + atan(x - z);
  out(1) = pow(x, 3) * z - cos(y * z) / x + exp(-0.5 * (x * x + z * z)) * 2.0;
  return out;
}

TEST(HyperDual, HessianOfACompositeMatchesFiniteDifferences) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> pos(0.4, 1.8);
  for (int n = 0; n < 20; ++n) {
    const Eigen::Vector3d v(pos(rng), pos(rng), pos(rng) - 0.9);
    const auto d = hyper_dual_derivatives(
        [](const Eigen::Matrix<Hd, 3, 1>& w) { return composite(w); }, v);
    const Eigen::Vector2d f0 = composite(v);
    EXPECT_NEAR(d.value(0), f0(0), 1e-14);
    EXPECT_NEAR(d.value(1), f0(1), 1e-14);
    const double h = 1e-4;
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d vp = v, vm = v;
      vp(i) += h;
      vm(i) -= h;
      const Eigen::Vector2d first = (composite(vp) - composite(vm)) / (2.0 * h);
      for (int k = 0; k < 2; ++k) {
        EXPECT_NEAR(d.jacobian(k, i), first(k), 1e-7 * (1.0 + std::abs(first(k))));
      }
      for (int j = 0; j < 3; ++j) {
        Eigen::Vector3d pp = v, pm = v, mp = v, mm = v;
        pp(i) += h; pp(j) += h;
        pm(i) += h; pm(j) -= h;
        mp(i) -= h; mp(j) += h;
        mm(i) -= h; mm(j) -= h;
        const Eigen::Vector2d second =
            (composite(pp) - composite(pm) - composite(mp) + composite(mm)) / (4.0 * h * h);
        for (int k = 0; k < 2; ++k) {
          EXPECT_NEAR(d.hessian[k](i, j), second(k), 1e-6 * (1.0 + std::abs(second(k))))
              << "k " << k << " i " << i << " j " << j;
          EXPECT_EQ(d.hessian[k](i, j), d.hessian[k](j, i));
        }
      }
    }
  }
}

TEST(HyperDual, OverIntervalsEveryPartEnclosesThePointValues) {
  using Hi = HyperDual<Interval>;
  Eigen::Matrix<Interval, 3, 1> box;
  box << Interval(0.9, 1.1), Interval(1.2, 1.3), Interval(-0.2, 0.1);
  const auto enclosure = hyper_dual_derivatives(
      [](const Eigen::Matrix<Hi, 3, 1>& w) { return composite(w); }, box);
  std::mt19937 rng(2);
  for (int n = 0; n < 1000; ++n) {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      v(i) = std::uniform_real_distribution<double>(box(i).lower(), box(i).upper())(rng);
    }
    const auto d = hyper_dual_derivatives(
        [](const Eigen::Matrix<Hd, 3, 1>& w) { return composite(w); }, v);
    for (int k = 0; k < 2; ++k) {
      ASSERT_TRUE(encloses(enclosure.value(k), d.value(k)));
      for (int i = 0; i < 3; ++i) {
        ASSERT_TRUE(encloses(enclosure.jacobian(k, i), d.jacobian(k, i)));
        for (int j = 0; j < 3; ++j) {
          ASSERT_TRUE(encloses(enclosure.hessian[k](i, j), d.hessian[k](i, j)))
              << "k " << k << " i " << i << " j " << j;
        }
      }
    }
  }
  // And the enclosure is informative: the box is small, so are the bounds.
  for (int k = 0; k < 2; ++k) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) EXPECT_LT(width(enclosure.hessian[k](i, j)), 10.0);
    }
  }
}

}  // namespace
}  // namespace ocp::aircraft
