// Oracle tests of the flow field (eqs. 27-29) and of its integration (eq. 30): the field against
// the paper's closed-form potential, the circle as a streamline, psi conserved along integrated
// streamlines (and the integrator's order), every streamline from outside reaching the sink.
#include "streamline.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>
#include <numbers>

namespace ocp::spp {
namespace {


/// Eq. (27) as printed, with the sink moved from the origin to g: omega(z) = -C ln(z - g)
/// - C ln(a^2 / (z - b) + conj(b - g)), principal branches.
Complex paper_potential(Complex z, Complex g, Complex b, double a, double c) {
  return -c * std::log(z - g) - c * std::log(a * a / (z - b) + std::conj(b - g));
}

/// psi along a polyline, unwrapped: every singularity's arg is continued from point to point
/// (the increments arg((z_{k+1} - p) / (z_k - p)) are small), so no branch cut is crossed.
std::vector<double> unwrapped_psi(const FlowField& f, const std::vector<Vec2>& pts) {
  const std::vector<LogSingularity> sing = f.singularities();
  std::vector<double> psi(pts.size(), 0.0);
  for (const LogSingularity& s : sing) {
    // psi = Im(-m ln(z - p)) = -(Im m ln|z - p| + Re m arg(z - p))
    double arg = std::arg(to_complex(pts[0]) - s.position);
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const Complex d = to_complex(pts[k]) - s.position;
      if (k > 0) arg += std::arg(d / (to_complex(pts[k - 1]) - s.position));
      psi[k] -= s.strength.imag() * std::log(std::abs(d)) + s.strength.real() * arg;
    }
  }
  return psi;
}

/// The same as a distance: |psi_k - psi_0| / |grad psi| = |psi_k - psi_0| / |v(p_k)|, the
/// normal offset from the streamline through the start [m] (psi alone weighs the last metres
/// before the sink, where |v| = C / r grows without bound, far more than the rest).
double max_offset_m(const FlowField& f, const std::vector<Vec2>& pts) {
  const std::vector<double> psi = unwrapped_psi(f, pts);
  double m = 0.0;
  for (std::size_t k = 0; k < pts.size(); ++k) m = std::max(m, std::fabs(psi[k] - psi[0]) / f.velocity(pts[k]).norm());
  return m;
}

MovingField static_field(const Vec2& goal, double c, double gamma, std::vector<FieldCircle> circles,
                         int levels = 3) {  // 3: tighter than the planner's 2
  std::vector<MovingCircle> mc;
  for (const FieldCircle& f : circles) {
    MovingCircle m;
    m.center_ne_m = f.center_ne_m;
    m.radius_m = f.radius_m;
    mc.push_back(m);
  }
  ImageOptions images;
  images.levels = levels;
  MovingField field;
  field.reset(goal, c, gamma, mc, images);
  return field;
}

TEST(FlowField, SingularityFormEqualsThePapersEq27UpToConstants) {
  const Complex g(300.0, -200.0);
  const Complex b(100.0, 50.0);
  const double a = 40.0;
  const double c = 1.7;
  const FieldCircle circle{to_vec2(b), a};
  FlowField f;
  f.build(to_vec2(g), c, 0.0, std::span<const FieldCircle>(&circle, 1));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-600.0, 600.0);
  const Complex z0(-250.0, 310.0);
  const Complex d0 = f.potential(z0) - paper_potential(z0, g, b, a, c);
  int n = 0;
  while (n < 500) {
    const Complex z(u(rng), u(rng));
    if (std::abs(z - b) <= a * 1.01) continue;
    const Complex d = f.potential(z) - paper_potential(z, g, b, a, c);
    EXPECT_NEAR(d.real(), d0.real(), 1e-9);  // ln|.| has no branch
    // Im: equal modulo 2 pi C (the principal branches of the lns differ by whole turns).
    EXPECT_NEAR(std::remainder(d.imag() - d0.imag(), 2.0 * std::numbers::pi * c), 0.0, 1e-9);
    ++n;
  }
}

TEST(FlowField, VelocityIsEq29TheDerivativesOfThePapersStreamFunction) {
  // u = d psi / d z_y, v = -d psi / d z_x, psi = Im of eq. (27), by central differences.
  const Complex g(0.0, 0.0);
  const Complex b(220.0, 35.0);
  const double a = 60.0;
  const FieldCircle circle{to_vec2(b), a};
  FlowField f;
  f.build(to_vec2(g), 1.0, 0.0, std::span<const FieldCircle>(&circle, 1));
  auto psi = [&](double x, double y) { return paper_potential(Complex(x, y), g, b, a, 1.0).imag(); };
  const double e = 1e-4;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-500.0, 500.0);
  int n = 0;
  while (n < 300) {
    const double x = u(rng);
    const double y = u(rng);
    if (std::abs(Complex(x, y) - b) < 1.05 * a || std::abs(Complex(x, y) - g) < 5.0) continue;
    // Differences wrapped by 2 pi C: a branch cut may lie between the two points.
    const double dy = std::remainder(psi(x, y + e) - psi(x, y - e), 2.0 * std::numbers::pi) / (2.0 * e);
    const double dx = std::remainder(psi(x + e, y) - psi(x - e, y), 2.0 * std::numbers::pi) / (2.0 * e);
    const Vec2 v = f.velocity(Vec2(x, y));
    const double scale = v.norm();
    EXPECT_NEAR(v(0), dy, 1e-6 * scale + 1e-12);
    EXPECT_NEAR(v(1), -dx, 1e-6 * scale + 1e-12);
    ++n;
  }
}

TEST(FlowField, NormalVelocityOnASingleCircleIsZero) {
  // The circle theorem's defining property, with and without circulation, for several geometries;
  // |v . n| relative to the largest speed on the circle.
  const std::vector<Vec2> goals = {Vec2(0, 0), Vec2(500, -300), Vec2(-80, 20)};
  const std::vector<FieldCircle> circles = {{Vec2(200, 0), 30}, {Vec2(150, 120), 90},
                                            {Vec2(-80, 90), 65}};
  for (const Vec2& g : goals) {
    for (const FieldCircle& c : circles) {
      for (double gamma : {0.0, 0.3, -0.65, 0.95}) {
        FlowField f;
        f.build(g, 1.0, gamma, std::span<const FieldCircle>(&c, 1));
        double vn = 0.0;
        double vmax = 0.0;
        for (int i = 0; i < 3600; ++i) {
          const double th = 2.0 * std::numbers::pi * i / 3600.0;
          const Vec2 n(std::cos(th), std::sin(th));
          const Vec2 v = f.velocity(c.center_ne_m + c.radius_m * n);
          vn = std::max(vn, std::fabs(v.dot(n)));
          vmax = std::max(vmax, v.norm());
        }
        EXPECT_LE(vn, 1e-9 * vmax) << "goal " << g.transpose() << " circle "
                                   << c.center_ne_m.transpose() << " gamma " << gamma;
        // Without the image (the sink alone) the same check fails by far: the test has teeth.
        if (gamma == 0.0) {
          FlowField sink_only;
          sink_only.build(g, 1.0, 0.0, {});
          double vn0 = 0.0;
          for (int i = 0; i < 360; ++i) {
            const double th = 2.0 * std::numbers::pi * i / 360.0;
            const Vec2 n(std::cos(th), std::sin(th));
            vn0 = std::max(vn0, std::fabs(sink_only.velocity(c.center_ne_m + c.radius_m * n).dot(n)));
          }
          EXPECT_GT(vn0, 1e-3 * vmax);
        }
      }
    }
  }
}

TEST(FlowField, StrengthCScalesTheFieldButNotTheStreamlines) {
  // Eq. (27) is linear in C: omega(C) = C omega(1); the unit direction, hence every streamline,
  // is the same for any C > 0 (why the planner varies the circulation, not C).
  const FieldCircle c{Vec2(200, 10), 40};
  MovingField f1 = static_field(Vec2(600, 0), 1.0, 0.3, {c});
  MovingField f7 = static_field(Vec2(600, 0), 7.0, 0.3, {c});
  EXPECT_NEAR((f7.at(0).velocity(Vec2(50, 20)) - 7.0 * f1.at(0).velocity(Vec2(50, 20))).norm(), 0.0,
              1e-15);
  Streamline s1, s7;
  StreamlineOptions so;
  integrate_streamline(f1, Vec2(0, 3), 0.0, 25.0, so, s1);
  integrate_streamline(f7, Vec2(0, 3), 0.0, 25.0, so, s7);
  ASSERT_EQ(s1.points.size(), s7.points.size());
  for (std::size_t k = 0; k < s1.points.size(); ++k) {
    EXPECT_NEAR((s1.points[k] - s7.points[k]).norm(), 0.0, 1e-9);
  }
}

struct DriftCase {
  Vec2 goal;
  std::vector<FieldCircle> circles;
  double gamma;
};

std::vector<DriftCase> drift_cases() {
  return {
      {Vec2(600, 0), {{Vec2(200, 0), 40}}, 0.0},
      {Vec2(600, 0), {{Vec2(200, 0), 40}}, 0.65},
      {Vec2(-300, 500), {{Vec2(-100, 200), 70}}, -0.3},
      // several circles, iterated images: psi is still the field's own stream function
      {Vec2(900, 100), {{Vec2(250, 40), 50}, {Vec2(450, -80), 35}, {Vec2(600, 150), 60}}, 0.3},
  };
}

struct Offsets {
  std::vector<double> per_line;  // max normal offset of each streamline [m], sorted
  int reached = 0;
  int total = 0;
  long nodes = 0;  // the integration's nodes over every streamline
  double median() const { return per_line[per_line.size() / 2]; }
  double max() const { return per_line.back(); }
};

/// Normal offsets (psi drift / |v|) of 96 streamlines started across the drift cases. halvings
/// = 0: fixed-step RK4 (no adaptivity, no shrinking steps near the sink), and only the part of
/// each streamline farther than away_m from the sink is measured.
Offsets psi_offsets(double h, StreamlineMethod method, int halvings, double away_m, double max_step_m = 0.0) {
  Offsets o;
  for (const DriftCase& dc : drift_cases()) {
    MovingField field = static_field(dc.goal, 1.0, dc.gamma, dc.circles);
    StreamlineOptions so;
    so.step_m = h;
    so.method = method;
    so.max_halvings = halvings;
    so.max_length_m = 6000.0;
    so.max_step_m = max_step_m;
    Streamline line;
    for (int i = 0; i < 24; ++i) {
      const Vec2 start(-150.0 + 7.3 * i, -260.0 + 23.1 * i);
      integrate_streamline(field, start, 0.0, 25.0, so, line);
      ++o.total;
      o.nodes += static_cast<long>(line.points.size());
      if (line.end != StreamlineEnd::kReachedSink) continue;
      ++o.reached;
      // Up to the node before the sink (psi is singular at the sink itself).
      std::vector<Vec2> pts;
      for (std::size_t k = 0; k + 1 < line.points.size(); ++k) {
        if ((line.points[k] - dc.goal).norm() <= away_m) break;
        pts.push_back(line.points[k]);
      }
      o.per_line.push_back(max_offset_m(field.at(0.0), pts));
    }
  }
  std::sort(o.per_line.begin(), o.per_line.end());
  return o;
}

TEST(Streamline, Rk4IsFourthOrderPsiIsConservedToItsError) {
  // The oracle for the integrator: psi is exactly constant along the true streamline, so the
  // normal offset (psi_k - psi_0) / |v(p_k)| is the integration error. Fixed-step RK4 (no
  // adaptivity) must show its order: halving h divides the offset by 2^4 = 16 (measured 16.4
  // for the median, 12-18 for the worst streamline); > 12 and > 8 leave room for rounding.
  const Offsets a = psi_offsets(5.0, StreamlineMethod::kRk4, 0, 100.0);
  const Offsets b = psi_offsets(2.5, StreamlineMethod::kRk4, 0, 100.0);
  std::printf("fixed-step RK4 normal offset: h = 5 m median %.2e max %.2e m; h = 2.5 m median %.2e "
              "max %.2e m (ratios %.1f, %.1f)\n",
              a.median(), a.max(), b.median(), b.max(), a.median() / b.median(), a.max() / b.max());
  EXPECT_GT(a.median() / b.median(), 12.0);
  EXPECT_GT(a.max() / b.max(), 8.0);
}

TEST(Streamline, PsiIsConstantAlongEveryIntegratedStreamlineAtThePlannersStep) {
  // The planner's setting (10 m steps, halved where the direction turns more than 0.2 rad,
  // shorter near the sink), over the whole streamline up to the sink. Measured: median ~8e-5 m,
  // worst ~5e-3 m (a streamline grazing a stagnation point, where the unit direction field's
  // derivatives are large); bounds 1e-3 m and 2e-2 m: centimetres over a kilometre, far below
  // the 5 m safety margin, which the guard checks anyway.
  const Offsets o = psi_offsets(10.0, StreamlineMethod::kRk4, 8, 0.0);
  std::printf("planner setting (h = 10 m adaptive) normal offset: median %.2e m, max %.2e m; "
              "%d/%d reached the sink\n",
              o.median(), o.max(), o.reached, o.total);
  EXPECT_EQ(o.reached, o.total);
  EXPECT_LT(o.median(), 1e-3);
  EXPECT_LT(o.max(), 2e-2);
}

TEST(Streamline, LongStepsWhereTheStreamlineRunsStraightKeepPsiWithinCentimetres) {
  // integration_max_step_m: steps double up to 40 m where a step turns less than an eighth of
  // max_turn_rad. Measured: median 1.3e-3 m, max 3.0e-2 m (against 7.7e-5 and 5.0e-3 at a fixed
  // 10 m) on 61 % of the nodes: centimetres over kilometres, far below a safety margin, which the
  // guard checks on every chord anyway.
  const Offsets fine = psi_offsets(10.0, StreamlineMethod::kRk4, 8, 0.0);
  const Offsets coarse = psi_offsets(10.0, StreamlineMethod::kRk4, 8, 0.0, 40.0);
  std::printf("steps up to 40 m: normal offset median %.2e m, max %.2e m; %ld nodes against %ld\n",
              coarse.median(), coarse.max(), coarse.nodes, fine.nodes);
  EXPECT_EQ(coarse.reached, coarse.total);
  EXPECT_LT(coarse.median(), 3e-3);
  EXPECT_LT(coarse.max(), 6e-2);
  EXPECT_LT(coarse.nodes, fine.nodes * 7 / 10);
}

TEST(Streamline, Eq30EulerRecursionConvergesAtFirstOrder) {
  // Eq. (30) as printed (forward Euler on the unit direction): the offset halves with the step
  // (first order); RK4 at the same fixed step is orders of magnitude better.
  const Offsets e2 = psi_offsets(2.0, StreamlineMethod::kEuler, 0, 100.0);
  const Offsets e1 = psi_offsets(1.0, StreamlineMethod::kEuler, 0, 100.0);
  const Offsets r2 = psi_offsets(2.0, StreamlineMethod::kRk4, 0, 100.0);
  std::printf("eq. 30 Euler normal offset (median): h = 2 m %.2e m, 1 m %.2e m (ratio %.2f); RK4 "
              "at 2 m %.2e m\n",
              e2.median(), e1.median(), e2.median() / e1.median(), r2.median());
  EXPECT_GT(e2.median() / e1.median(), 1.6);
  EXPECT_LT(e2.median() / e1.median(), 2.5);
  EXPECT_LT(r2.median(), 1e-3 * e2.median());
}

TEST(Streamline, EveryStreamlineFromOutsideReachesTheSinkSingleCircle) {
  // 12 random geometries x 5 circulations x 60 starts on a ring around them. Starts on the
  // dividing streamline (the line goal-centre-start for gamma = 0) run into the stagnation
  // point: a set of measure zero, avoided by the random starts (none is closer than 1e-6 rad).
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int total = 0;
  int reached = 0;
  int inside = 0;
  for (int geo = 0; geo < 12; ++geo) {
    const Vec2 goal(1000.0 * (u(rng) - 0.5), 1000.0 * (u(rng) - 0.5));
    const double a = 20.0 + 80.0 * u(rng);
    Vec2 b;
    do {
      b = Vec2(1000.0 * (u(rng) - 0.5), 1000.0 * (u(rng) - 0.5));
    } while ((b - goal).norm() < a + 20.0);
    for (double gamma : {0.0, -0.3, 0.3, -0.65, 0.65}) {
      MovingField field = static_field(goal, 1.0, gamma, {{b, a}});
      StreamlineOptions so;
      so.max_length_m = 20000.0;
      Streamline line;
      for (int i = 0; i < 60; ++i) {
        const double th = 2.0 * std::numbers::pi * u(rng);
        const double r = 1.05 * a + 700.0 * u(rng);
        const Vec2 start = b + r * Vec2(std::cos(th), std::sin(th));
        if ((start - goal).norm() < 10.0) continue;
        integrate_streamline(field, start, 0.0, 25.0, so, line);
        ++total;
        reached += line.end == StreamlineEnd::kReachedSink ? 1 : 0;
        for (const Vec2& p : line.points) {
          if ((p - b).norm() < a * (1.0 - 1e-6)) {
            ++inside;
            break;
          }
        }
      }
    }
  }
  EXPECT_EQ(reached, total);
  EXPECT_EQ(inside, 0);
}

TEST(Streamline, EveryStreamlineFromOutsideReachesTheSinkSeparatedCircles) {
  // Several circles at least one radius apart, three image levels.
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int total = 0;
  int reached = 0;
  for (int geo = 0; geo < 8; ++geo) {
    const Vec2 goal(0.0, 0.0);
    std::vector<FieldCircle> circles;
    for (int tries = 0; circles.size() < 4 && tries < 1000; ++tries) {
      const FieldCircle c{Vec2(1200.0 * (u(rng) - 0.5), 1200.0 * (u(rng) - 0.5)), 20.0 + 60.0 * u(rng)};
      bool ok = (c.center_ne_m - goal).norm() > c.radius_m + 30.0;
      for (const FieldCircle& o : circles) {
        ok = ok && (c.center_ne_m - o.center_ne_m).norm() > 2.0 * (c.radius_m + o.radius_m);
      }
      if (ok) circles.push_back(c);
    }
    MovingField field = static_field(goal, 1.0, 0.0, circles);
    StreamlineOptions so;
    so.max_length_m = 20000.0;
    Streamline line;
    for (int i = 0; i < 40; ++i) {
      const double th = 2.0 * std::numbers::pi * u(rng);
      const Vec2 start = 900.0 * Vec2(std::cos(th), std::sin(th));
      bool outside = true;
      for (const FieldCircle& c : circles) outside = outside && (start - c.center_ne_m).norm() > c.radius_m * 1.05;
      if (!outside) continue;
      integrate_streamline(field, start, 0.0, 25.0, so, line);
      ++total;
      reached += line.end == StreamlineEnd::kReachedSink ? 1 : 0;
    }
  }
  EXPECT_EQ(reached, total);
}

TEST(Streamline, ResampledPointsLieOnTheStreamlineAtUniformTimes) {
  MovingField field = static_field(Vec2(600, 0), 1.0, 0.3, {{Vec2(200, 0), 40}});
  Streamline line;
  StreamlineOptions so;
  integrate_streamline(field, Vec2(0, 5), 10.0, 25.0, so, line);
  ASSERT_EQ(line.end, StreamlineEnd::kReachedSink);
  std::vector<Vec2> pts{line.points.front()};
  std::vector<double> t{line.t0_s};
  resample_streamline(line, 2.5, 2.5, pts, t);
  for (std::size_t k = 1; k + 1 < t.size(); ++k) EXPECT_NEAR(t[k] - t[k - 1], 0.1, 1e-9);
  EXPECT_NEAR(t.back(), line.t_at(line.points.size() - 1), 1e-12);
  EXPECT_EQ(pts.back(), line.points.back());
  // On the streamline: the samples' offset from it (before the capture chord, a straight
  // segment within capture_radius_m of the sink) within the Hermite error, O(h^4) like RK4's:
  // ~H^4 kappa^3 / 384 ~ 4e-4 m for H = 10 m and kappa = 1/40 m; and the spacing is the arc
  // length step (chords slightly shorter).
  std::vector<Vec2> inner;
  for (const Vec2& p : pts) {
    if ((p - Vec2(600, 0)).norm() > so.capture_radius_m + so.step_m) inner.push_back(p);
  }
  EXPECT_LT(max_offset_m(field.at(0.0), inner), 2e-3);
  for (std::size_t k = 1; k + 1 < pts.size(); ++k) {
    EXPECT_NEAR((pts[k] - pts[k - 1]).norm(), 2.5, 0.01);
  }
}

TEST(FlowField, PrunedLevelsReflectWholeGroupsAndKeepTheFluxFromGrowing) {
  // Regression: reflecting only part of a circle's group of images (an inverse point without
  // the centre it nearly cancels) makes a strong spurious dipole. With the default pruning, each
  // level must keep the worst local normal flux |v.n| / |v| (where |v| > 20 % of the circle's
  // peak) about as good as the level before, on random well-separated layouts with circulation.
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int layout = 0; layout < 20; ++layout) {
    std::vector<FieldCircle> circles;
    for (int tries = 0; circles.size() < 4 && tries < 1000; ++tries) {
      const FieldCircle c{Vec2(800.0 * u(rng), 800.0 * (u(rng) - 0.5)), 20.0 + 50.0 * u(rng)};
      bool ok = (c.center_ne_m - Vec2(1000, 0)).norm() > c.radius_m + 50.0;
      for (const FieldCircle& o : circles) {
        ok = ok && (c.center_ne_m - o.center_ne_m).norm() > 1.5 * (c.radius_m + o.radius_m);
      }
      if (ok) circles.push_back(c);
    }
    double prev = 1e9;
    for (int levels = 1; levels <= 4; ++levels) {
      ImageOptions im;
      im.levels = levels;
      FlowField f;
      f.build(Vec2(1000, 0), 1.0, 0.3, circles, im);
      double worst = 0.0;
      for (const FieldCircle& c : circles) {
        double vmax = 0.0;
        std::vector<std::pair<double, double>> vn;
        for (int i = 0; i < 360; ++i) {
          const double th = 2.0 * std::numbers::pi * i / 360.0;
          const Vec2 n(std::cos(th), std::sin(th));
          const Vec2 v = f.velocity(c.center_ne_m + c.radius_m * n);
          vmax = std::max(vmax, v.norm());
          vn.emplace_back(v.norm(), std::fabs(v.dot(n)) / v.norm());
        }
        for (const auto& [speed, ratio] : vn) {
          if (speed > 0.2 * vmax) worst = std::max(worst, ratio);
        }
      }
      // Truncating a series is not exactly monotone; the bug this guards against made a pruned
      // level 40 times worse than the one before.
      EXPECT_LE(worst, 1.5 * prev + 1e-12) << "layout " << layout << " levels " << levels;
      prev = worst;
    }
  }
}

TEST(MovingField, SnapshotAtTIsTheStaticFieldOfTheCirclesAtT) {
  MovingCircle m;
  m.center_ne_m = Vec2(200, 0);
  m.velocity_ne_mps = Vec2(-3, 4);
  m.radius_m = 40;
  m.t_ref_s = 2.0;
  MovingField field;
  field.reset(Vec2(600, 0), 1.0, 0.3, std::span<const MovingCircle>(&m, 1), ImageOptions{});
  EXPECT_TRUE(field.moving());
  const FieldCircle at7{m.center_at(7.0), 40};
  FlowField ref;
  ref.build(Vec2(600, 0), 1.0, 0.3, std::span<const FieldCircle>(&at7, 1));
  const Vec2 p(100, 60);
  EXPECT_NEAR((field.at(7.0).velocity(p) - ref.velocity(p)).norm(), 0.0, 1e-15);
  EXPECT_EQ(field.rebuilds(), 1u);
  field.at(7.0);
  EXPECT_EQ(field.rebuilds(), 1u);  // cached
  field.at(7.5);
  EXPECT_EQ(field.rebuilds(), 2u);
  // Quantized (the planner's moving_time_quantum_s): the snapshot of round(t / q) q, cached.
  field.reset(Vec2(600, 0), 1.0, 0.3, std::span<const MovingCircle>(&m, 1), ImageOptions{}, 0.2);
  const FieldCircle at72{m.center_at(7.2), 40};
  FlowField ref72;
  ref72.build(Vec2(600, 0), 1.0, 0.3, std::span<const FieldCircle>(&at72, 1));
  EXPECT_NEAR((field.at(7.23).velocity(p) - ref72.velocity(p)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((field.at(7.17).velocity(p) - ref72.velocity(p)).norm(), 0.0, 1e-15);
  field.at(7.0);
  field.at(7.21);
  EXPECT_EQ(field.rebuilds(), 2u);  // 7.2 and 7.0, each once
}

}  // namespace
}  // namespace ocp::spp
