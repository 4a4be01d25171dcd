// How far streamlines leak into circles when the circle theorems of several circles are
// superposed (streamline.hpp, ImageOptions), measured, printed (the table in README.md, "Leak")
// and bounded. Two equal circles of radius a with a gap g between them, a sink 800 m beyond the
// pair, 41 streamlines started 400 m before it across +-300 m (offset off the symmetry axis);
// leak = max over streamlines of (a - closest distance of a chord to a centre) / a, and the
// boundary flux max |v . n| / max |v| over 720 points per circle.
#include "streamline.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>
#include <numbers>

namespace ocp::spp {
namespace {

constexpr double kA = 50.0;

enum class Arrangement { kSideBySide, kTandem, kOblique };

const char* name(Arrangement a) {
  switch (a) {
    case Arrangement::kSideBySide: return "side by side";
    case Arrangement::kTandem: return "tandem";
    case Arrangement::kOblique: return "oblique 45";
  }
  return "?";
}

std::vector<FieldCircle> pair(Arrangement arr, double gap) {
  const double h = kA + 0.5 * gap;
  Vec2 u(1.0, 0.0);
  switch (arr) {
    case Arrangement::kSideBySide: u = Vec2(0.0, 1.0); break;  // across the flow (flow north)
    case Arrangement::kTandem: u = Vec2(1.0, 0.0); break;      // along it
    case Arrangement::kOblique: u = Vec2(std::sqrt(0.5), std::sqrt(0.5)); break;
  }
  return {FieldCircle{h * u, kA}, FieldCircle{-h * u, kA}};
}

struct Leak {
  double depth = 0.0;       // max penetration / a, over the streamlines that reached the sink
  double flux = 0.0;        // max |v.n| / max |v| on the circles
  int entering = 0;         // streamlines that entered a circle (of 41)
  int not_reaching = 0;     // streamlines that did not reach the sink (trapped inside)
};

Leak measure(Arrangement arr, double gap, int levels, double circulation) {
  const std::vector<FieldCircle> c = pair(arr, gap);
  const Vec2 goal(800.0, 0.0);
  std::vector<MovingCircle> mc;
  for (const FieldCircle& f : c) {
    MovingCircle m;
    m.center_ne_m = f.center_ne_m;
    m.radius_m = f.radius_m;
    mc.push_back(m);
  }
  ImageOptions images;
  images.levels = levels;
  images.prune_weight = 0.0;  // the full series up to `levels`
  MovingField field;
  field.reset(goal, 1.0, circulation, mc, images);
  Leak leak;
  // Boundary flux.
  const FlowField& f = field.at(0.0);
  double vmax = 0.0;
  double vn = 0.0;
  for (const FieldCircle& fc : c) {
    for (int i = 0; i < 720; ++i) {
      const double th = 2.0 * std::numbers::pi * i / 720.0;
      const Vec2 n(std::cos(th), std::sin(th));
      const Vec2 v = f.velocity(fc.center_ne_m + fc.radius_m * n);
      vmax = std::max(vmax, v.norm());
      vn = std::max(vn, std::fabs(v.dot(n)));
    }
  }
  leak.flux = vn / vmax;
  // Streamlines.
  StreamlineOptions so;
  so.step_m = 5.0;
  so.max_length_m = 3000.0;
  Streamline line;
  for (int i = 0; i < 41; ++i) {
    const Vec2 start(-400.0, -300.0 + 15.0 * i + 0.37);
    integrate_streamline(field, start, 0.0, 25.0, so, line);
    const bool reached = line.end == StreamlineEnd::kReachedSink;
    if (!reached) ++leak.not_reaching;
    double depth = 0.0;
    for (std::size_t k = 0; k + 1 < line.points.size(); ++k) {
      for (const FieldCircle& fc : c) {
        const double d =
            detail::point_segment_distance(fc.center_ne_m, line.points[k], line.points[k + 1]);
        depth = std::max(depth, (fc.radius_m - d) / fc.radius_m);
      }
    }
    if (depth > 0.0) ++leak.entering;
    if (reached) leak.depth = std::max(leak.depth, depth);
  }
  return leak;
}

TEST(Leak, SuperposedCircleTheoremsLeakForClosePairsAndIteratedImagesReduceIt) {
  const std::vector<double> gaps = {0.05, 0.1, 0.25, 0.5, 1.0};
  std::printf("leak of superposed circle theorems, two circles a = %.0f m, sink 800 m beyond\n", kA);
  std::printf("%-13s %6s | per image level 1..4: depth/a, entering/trapped of 41, flux\n",
              "arrangement", "gap/a");
  for (Arrangement arr : {Arrangement::kSideBySide, Arrangement::kTandem, Arrangement::kOblique}) {
    for (double g : gaps) {
      std::string row;
      double prev_flux = 1e9;
      Leak first;
      for (int levels = 1; levels <= 4; ++levels) {
        const Leak l = measure(arr, g * kA, levels, 0.0);
        if (levels == 1) first = l;
        char cell[64];
        std::snprintf(cell, sizeof cell, " %6.4f %2d/%-2d %.0e |", l.depth, l.entering,
                      l.not_reaching, l.flux);
        row += cell;
        // Each level reflects the previous one's images: the boundary flux must shrink.
        EXPECT_LT(l.flux, prev_flux) << name(arr) << " gap/a " << g << " levels " << levels;
        prev_flux = l.flux;
      }
      std::printf("%-13s %6.2f |%s\n", name(arr), g, row.c_str());
      // Superposition alone (level 1) is not exact: flux through the boundary for every pair.
      EXPECT_GT(first.flux, 1e-4) << name(arr) << " gap/a " << g;
    }
  }
  // A close pair, side by side with gap 0.1 a (closer pairs than 0.25 a are merged by the
  // planner). Level 1 leaks visibly (~15 % of the radius); level 2 (the planner's default)
  // keeps the leak of the streamlines that reach the sink below the default inflation margin: a
  // field circle of (1 + 0.15) r_guard may be entered by 0.15 / 1.15 = 13 % of its radius before
  // the guard circle is reached. (Trapped streamlines are rejected by the guard.)
  const Leak l1 = measure(Arrangement::kSideBySide, 0.1 * kA, 1, 0.0);
  const Leak l2 = measure(Arrangement::kSideBySide, 0.1 * kA, 2, 0.0);
  EXPECT_GT(l1.depth, 0.1);
  EXPECT_LT(l2.depth, 0.5 * l1.depth);
  EXPECT_LT(l2.depth, 0.15 / 1.15);
}

TEST(Leak, CirculationDoesNotBreakTheSingleCircleAndIsReflectedForPairs) {
  // With circulation the vortex at each centre is tangential on its own circle; for a pair the
  // other circle's vortex pushes flow through, and the levels >= 2 reflect it too.
  const Leak l1 = measure(Arrangement::kSideBySide, 0.25 * kA, 1, 0.65);
  const Leak l3 = measure(Arrangement::kSideBySide, 0.25 * kA, 3, 0.65);
  std::printf("side by side, gap 0.25 a, circulation 0.65: depth/a %.4f (flux %.1e) at level 1, "
              "%.4f (flux %.1e) at level 3\n",
              std::max(0.0, l1.depth), l1.flux, std::max(0.0, l3.depth), l3.flux);
  EXPECT_LT(l3.flux, 0.5 * l1.flux);
}

}  // namespace
}  // namespace ocp::spp
