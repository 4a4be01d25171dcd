// The streamline flow field of the Streamline Path Planner (SPP) and its integration into paths:
// the paper's section "Streamline Path Planning" (DOI 10.2514/1.29719), eqs.
// (26)-(30). Middleware-free: std and Eigen only.
//
// Plane and complex coordinate: z = z_x + i z_y with z_x = north, z_y = east [m] (the planner
// works in the horizontal plane at constant altitude). Headings are from north, positive east,
// so a unit velocity (cos chi, sin chi) has heading chi = arg(u + i v).
//
//   (26)  omega(z) = phi(z) + i psi(z)
//   (27)  omega(z) = -C ln(z - g) - C ln(a^2 / (z - b) + conj(b - g))     sink of strength C at
//         the goal g, circle |z - b| = a by the Milne-Thomson circle theorem (the paper's form
//         with the goal at the origin). Written as log singularities:
//             -C ln(z - g) - C ln(z - b*) + C ln(z - b) + const,  b* = b + a^2 / conj(g - b)
//         (b*: the inverse point of g in the circle; a sink at b*, a source at b).
//   (28)  psi = Im omega (the paper's printed eq. 28 has typos: b_y for b in the denominators and
//         norms; this is the imaginary part of eq. 27, summed over singularities)
//   (29)  u_str = d psi / d z_y, v_str = -d psi / d z_x, i.e. u - i v = d omega / dz
//   (30)  x_{k+1} = x_k + dt V (u, v) / |(u, v)|: the unit stream direction scaled to the UAV's
//         speed V (the printed eq. 30 lacks the squares in the norm). This file integrates the
//         same ODE dx/ds = (u, v)/|(u, v)| in arc length s = V t with classical RK4 (eq. 30 is its
//         forward-Euler step, kept as StreamlineMethod::kEuler), halving the step where the
//         direction turns quickly; resample_streamline() puts the result on the uniform time
//         grid x_pla,k (cubic Hermite on the nodes' positions and exact tangents).
//
// Beyond eq. (27) (the extensions the paper cites, refs. 2 and 22):
//   - several circles: each circle's images of the sink are superposed (ImageOptions::levels =
//     1); that is not exact (circle j's images push flow through circle i), so the images of the
//     other circles' singularities are reflected again (levels >= 2, the method of images
//     iterated; README.md, "Leak", for what each level buys);
//   - circulation: a point vortex at each circle's centre keeps the circle a streamline (its
//     velocity is tangential on the circle) and moves the stagnation points, so the flow goes
//     round one side or the other, closer or wider. With eq. (27) alone C only scales omega and
//     every streamline is the same for any C > 0 (streamline_test checks it); the circulation
//     ratio is the planner's "strength" knob instead (FlowField::build, circulation_ratio);
//   - moving circles: MovingField rebuilds the images from the circles' positions at time t,
//     so that the path point at time t sees the obstacle where it is at time t (quasi-steady).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <complex>
#include <cstdint>
#include <span>
#include <vector>

namespace ocp::spp {

using Vec2 = Eigen::Vector2d;          // (north, east) [m] or [m/s]
using Complex = std::complex<double>;  // z = north + i east

inline Complex to_complex(const Vec2& p) { return {p(0), p(1)}; }
inline Vec2 to_vec2(Complex z) { return {z.real(), z.imag()}; }

/// One term -m ln(z - p) of the complex potential omega: Re m > 0 a sink, Re m < 0 a source,
/// Im m a point vortex (Im m > 0: clockwise seen from above, i.e. from north towards east).
struct LogSingularity {
  Complex position;
  Complex strength;  // m
};

/// A circle the flow goes around (the field's radius: the planner inflates the obstacle first).
struct FieldCircle {
  Vec2 center_ne_m = Vec2::Zero();
  double radius_m = 0.0;
};

struct ImageOptions {
  /// 1: each circle's images of the sink only (eq. 27 superposed). L >= 2: the groups of
  /// singularities a circle owns at level L-1 are reflected in every other circle (the image of
  /// -m ln(z - s) in |z - b| = a is -conj(m) ln(z - s*) + conj(m) ln(z - b),
  /// s* = b + a^2 / conj(s - b)).
  int levels = 2;
  /// A reflection at level >= 2 is skipped when its weight, the product of (a_i / |b_j - b_i|)^2
  /// along its chain of reflections (circle j owning what is reflected in circle i: how much a
  /// dipole shrinks per reflection), is below this. Decided per (owner, circle): a circle's
  /// group of singularities is reflected whole (partial groups would be unbalanced).
  double prune_weight = 1e-3;
};

/// The complex potential of one snapshot: a sink of strength C at the goal, a vortex at each
/// circle's centre, and their circle-theorem images (eqs. 27-29). Stored as a flat list of log
/// singularities (struct of arrays, for the evaluation loop). Build once, evaluate many times;
/// the buffers are reused by the next build().
class FlowField {
 public:
  /// goal: the sink g. strength_c: C of eq. (27), > 0. circulation_ratio: gamma; circle j gets a
  /// vortex of strength i gamma 2 a_j C / |b_j - g|, whose speed on the circle, 2 gamma C / |b_j - g|,
  /// is about the sink flow's peak speed there times gamma: |gamma| < 1 keeps the stagnation points
  /// on the circle (no closed streamlines around it); 0 is eq. (27). Circles must not contain the
  /// goal (such a circle is skipped: its images would lie in the flow). With overlapping circles
  /// a group with a member inside circle i is not reflected in circle i (the circle theorem
  /// needs the reflected singularities outside the circle); the planner merges such circles.
  void build(const Vec2& goal_ne_m, double strength_c, double circulation_ratio,
             std::span<const FieldCircle> circles, const ImageOptions& images = {});

  /// d omega / dz = -sum m / (z - p) (u - i v, eq. 29).
  Complex complex_velocity(Complex z) const;
  /// (u_str, v_str) of eq. (29) at (north, east).
  Vec2 velocity(const Vec2& p) const;
  /// omega of eqs. (26)-(27), principal branch of every ln, up to an additive constant.
  Complex potential(Complex z) const;
  /// psi = Im omega, eq. (28) (principal branches: jumps by multiples of 2 pi Re m across the
  /// branch cut of each ln; compare values along a path modulo those, see streamline_test).
  double stream_function(const Vec2& p) const;

  std::vector<LogSingularity> singularities() const;
  std::size_t size() const { return px_.size(); }
  int levels_built() const { return levels_built_; }
  const Vec2& goal() const { return goal_; }

 private:
  void push(Complex p, Complex m);

  std::vector<double> px_, py_, mr_, mi_;  // positions and strengths (struct of arrays)
  Vec2 goal_ = Vec2::Zero();
  int levels_built_ = 0;
  // Scratch of build(): the groups of singularities the circles own at the last level (a group:
  // the reflection of one group of the level before, its inverse points and its centre).
  struct Member {
    Complex p;
    Complex m;
  };
  struct Group {
    int owner;
    double weight;
    std::size_t begin, end;  // into the members
  };
  std::vector<Member> members_, next_members_;
  std::vector<Group> groups_, next_groups_;
  std::vector<Complex> centre_sum_;
};

/// A circle that moves at constant velocity: centre at t is centre_ne_m + velocity (t - t_ref_s).
struct MovingCircle {
  Vec2 center_ne_m = Vec2::Zero();
  Vec2 velocity_ne_mps = Vec2::Zero();
  double radius_m = 0.0;
  double t_ref_s = 0.0;
  Vec2 center_at(double t_s) const { return center_ne_m + velocity_ne_mps * (t_s - t_ref_s); }
};

/// The field as a function of time: static circles give one FlowField; with a moving circle the
/// snapshot follows t (quasi-steady: the path point at time t is steered around the circles
/// where they are at t). time_quantum_s = 0: rebuilt for every new t (exact); q > 0: the
/// snapshot of round(t / q) q is used and cached (the circles' positions are then off by at
/// most |v| q / 2 in the field; many options share the snapshots of one planning cycle).
class MovingField {
 public:
  void reset(const Vec2& goal_ne_m, double strength_c, double circulation_ratio,
             std::span<const MovingCircle> circles, const ImageOptions& images,
             double time_quantum_s = 0.0);
  /// The snapshot at t.
  const FlowField& at(double t_s);
  bool moving() const { return moving_; }
  const Vec2& goal() const { return goal_; }
  std::size_t rebuilds() const { return rebuilds_; }

 private:
  void build_at(double t_s, FlowField& f);

  Vec2 goal_ = Vec2::Zero();
  double strength_c_ = 1.0;
  double circulation_ratio_ = 0.0;
  ImageOptions images_;
  double quantum_ = 0.0;
  std::vector<MovingCircle> circles_;
  std::vector<FieldCircle> snapshot_;
  FlowField field_;
  bool moving_ = false;
  bool built_ = false;
  double built_t_ = 0.0;
  std::size_t rebuilds_ = 0;
  // The quantized snapshots: cache_[k - key0_] is the snapshot of time k q (valid_ says which).
  std::vector<FlowField> cache_;
  std::vector<char> valid_;
  long long key0_ = 0;
  bool have_key0_ = false;
};

enum class StreamlineMethod : std::uint8_t {
  kRk4,   // classical Runge-Kutta on dx/ds = unit stream direction, adaptive step (default)
  kEuler  // eq. (30) as printed: x_{k+1} = x_k + h (u, v)/|(u, v)|, fixed step
};

struct StreamlineOptions {
  double step_m = 10.0;          // integration step in arc length (the largest; halved where
                                 // the direction turns quickly)
  double capture_radius_m = 5.0; // the path ends when a step passes this close to the sink
  double max_length_m = 5000.0;  // gives up beyond this (StreamlineEnd::kMaxLength)
  double max_turn_rad = 0.2;     // an RK4 step is halved while its direction turns more than this
  double max_step_m = 0.0;       // > step_m: where a step turns less than max_turn_rad / 8, the
                                 // next may double, up to this (far from obstacles the flow is
                                 // nearly straight); <= step_m: never above step_m
  int max_halvings = 8;          // smallest step: step_m / 2^8
  StreamlineMethod method = StreamlineMethod::kRk4;
};

enum class StreamlineEnd : std::uint8_t {
  kReachedSink,  // a step passed within capture_radius_m of the sink; last point = the sink
  kMaxLength,    // max_length_m integrated without reaching the sink
  kStagnation,   // the velocity vanished, or the direction reversed within one finest step
  kNotFinite,    // a non-finite velocity (on a singularity)
  kAborted       // the caller's step check returned false
};

const char* to_string(StreamlineEnd end);

/// A streamline as the nodes of its integration: points[k] at arc length s_m[k] from the start
/// (time t0 + s / V), with the unit stream direction there (the exact tangent of the streamline,
/// for Hermite interpolation). When it reached the sink the last node is the sink itself, its
/// direction the last chord's.
struct Streamline {
  std::vector<Vec2> points;
  std::vector<Vec2> directions;
  std::vector<double> s_m;
  double t0_s = 0.0;
  double speed_mps = 1.0;
  StreamlineEnd end = StreamlineEnd::kMaxLength;
  double length_m = 0.0;
  int halvings = 0;         // steps halved (the adaptivity's cost)

  double t_at(std::size_t k) const { return t0_s + s_m[k] / speed_mps; }
};

/// Unit stream direction at p on the field at time t; false when the velocity is zero or not
/// finite (then dir is untouched).
bool stream_direction(const FlowField& field, const Vec2& p, Vec2& dir);

/// Integrates the streamline through `start` at time t0_s at speed V (eq. 30's scaling: time =
/// arc length / V) on `field`. `check(a, ta, b, tb)` is called for every chord between nodes (a
/// at ta to b at tb) as it is produced; returning false stops the integration (kAborted) without
/// appending b, e.g. when the chord enters an obstacle. `out` is overwritten (buffers reused).
template <class Check>
void integrate_streamline(MovingField& field, const Vec2& start, double t0_s, double speed_mps,
                          const StreamlineOptions& options, Check&& check, Streamline& out);

/// The same without a check.
void integrate_streamline(MovingField& field, const Vec2& start, double t0_s, double speed_mps,
                          const StreamlineOptions& options, Streamline& out);

/// Samples a streamline every step_m of arc length starting at first_m (0 < first_m <= step_m;
/// the start itself is not repeated), by cubic Hermite interpolation between its nodes (positions
/// and unit tangents; error O(h^4) like RK4's), and always ends with its last node. Appends to
/// points and t_s.
void resample_streamline(const Streamline& line, double first_m, double step_m,
                         std::vector<Vec2>& points, std::vector<double>& t_s);

namespace detail {

/// One RK4 step of arc length h from p at time t with k1 given; returns the direction change
/// test's cosine (k1 . k4) in `turn_cos`; false on a stagnation/non-finite direction.
bool rk4_step(MovingField& field, const Vec2& p, const Vec2& k1, double t_s, double h_m,
              double speed_mps, Vec2& out, double& turn_cos, StreamlineEnd& end);

/// Unit direction at (p, t) on the moving field; false (with `end` set) when undefined.
bool direction_at(MovingField& field, const Vec2& p, double t_s, Vec2& d, StreamlineEnd& end);

/// Distance from q to the segment a-b.
double point_segment_distance(const Vec2& q, const Vec2& a, const Vec2& b);

}  // namespace detail

template <class Check>
void integrate_streamline(MovingField& field, const Vec2& start, double t0_s, double speed_mps,
                          const StreamlineOptions& options, Check&& check, Streamline& out) {
  out.points.clear();
  out.directions.clear();
  out.s_m.clear();
  out.t0_s = t0_s;
  out.speed_mps = speed_mps;
  out.length_m = 0.0;
  out.halvings = 0;
  const Vec2 goal = field.goal();
  auto finish_at_sink = [&](const Vec2& p, double s) {
    const double d = (goal - p).norm();
    if (d > 0.0) {
      if (!check(p, t0_s + s / speed_mps, goal, t0_s + (s + d) / speed_mps)) {
        out.end = StreamlineEnd::kAborted;
        return;
      }
      out.points.push_back(goal);
      out.directions.push_back((goal - p) / d);
      out.s_m.push_back(s + d);
    }
    out.length_m = s + d;
    out.end = StreamlineEnd::kReachedSink;
  };
  Vec2 p = start;
  double s = 0.0;
  Vec2 k1;
  StreamlineEnd end = StreamlineEnd::kReachedSink;
  if ((start - goal).norm() <= options.capture_radius_m) {
    out.points.push_back(start);
    out.directions.push_back((goal - start).normalized());
    out.s_m.push_back(0.0);
    finish_at_sink(start, 0.0);
    return;
  }
  if (!detail::direction_at(field, p, t0_s, k1, end)) {
    out.points.push_back(start);
    out.directions.push_back(Vec2::Zero());
    out.s_m.push_back(0.0);
    out.end = end;
    return;
  }
  out.points.push_back(start);
  out.directions.push_back(k1);
  out.s_m.push_back(0.0);
  const double cos_max = std::cos(options.max_turn_rad);
  const double cos_grow = std::cos(0.125 * options.max_turn_rad);
  const double h_max = std::max(options.step_m, options.max_step_m);
  double c_step = 1.0;  // the last accepted RK4 step's k1 . k4
  double h = options.step_m;
  const double h_min = options.step_m / static_cast<double>(1 << options.max_halvings);
  while (s < options.max_length_m) {
    const double t = t0_s + s / speed_mps;
    // Near the sink the step shrinks with the distance to it (at most a quarter), so that the
    // last step ends close to it instead of passing it at up to capture_radius_m: the chord to
    // the sink is then aligned with the streamline (no kink at the end of the path).
    const double hs = std::min(h, std::max(0.25 * (p - goal).norm(), h_min));
    Vec2 q;
    if (options.method == StreamlineMethod::kEuler) {
      q = p + options.step_m * k1;
      h = options.step_m;
    } else {
      double c = 1.0;
      if (!detail::rk4_step(field, p, k1, t, hs, speed_mps, q, c, end)) {
        out.end = end;
        return;
      }
      if (c < cos_max && hs > 1.5 * h_min) {  // turns too much: halve and retry
        h = 0.5 * hs;
        ++out.halvings;
        continue;
      }
      c_step = c;
      if (c < 0.0) {
        // Reversal within the finest step: a stagnation point (e.g. the rear one on a circle,
        // reached along the wall), where the unit direction has no limit.
        out.end = StreamlineEnd::kStagnation;
        return;
      }
    }
    const double step = options.method == StreamlineMethod::kEuler ? h : hs;
    // Captured when this step's chord passes within the capture radius: end at the sink (from q
    // when q itself is inside, else from p). Only tested when p is within reach.
    const double reach = options.capture_radius_m + step;
    if ((p - goal).squaredNorm() <= reach * reach &&
        detail::point_segment_distance(goal, p, q) <= options.capture_radius_m) {
      if ((q - goal).norm() <= options.capture_radius_m && (q - goal).norm() < (p - goal).norm()) {
        if (!check(p, t, q, t0_s + (s + step) / speed_mps)) {
          out.end = StreamlineEnd::kAborted;
          return;
        }
        out.points.push_back(q);
        out.directions.push_back(k1);
        out.s_m.push_back(s + step);
        finish_at_sink(q, s + step);
      } else {
        finish_at_sink(p, s);
      }
      return;
    }
    const double sq = s + step;
    if (!check(p, t, q, t0_s + sq / speed_mps)) {
      out.end = StreamlineEnd::kAborted;
      return;
    }
    Vec2 kq;
    if (!detail::direction_at(field, q, t0_s + sq / speed_mps, kq, end)) {
      out.end = end;
      return;
    }
    out.points.push_back(q);
    out.directions.push_back(kq);
    out.s_m.push_back(sq);
    p = q;
    k1 = kq;
    s = sq;
    out.length_m = s;
    if (c_step > cos_grow && hs >= h) {
      h = std::min(h_max, 2.0 * h);  // nearly straight: longer steps, up to max_step_m
    } else {
      h = std::min(options.step_m, 2.0 * std::max(h, hs));  // grow back after a halving
    }
  }
  out.end = StreamlineEnd::kMaxLength;
}

}  // namespace ocp::spp
