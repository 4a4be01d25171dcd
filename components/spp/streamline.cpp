// The flow field of eqs. (27)-(29) as log singularities, and the RK4 integration of eq. (30).
#include "streamline.hpp"

#include <algorithm>
#include <cmath>

namespace ocp::spp {

void FlowField::push(Complex p, Complex m) {
  px_.push_back(p.real());
  py_.push_back(p.imag());
  mr_.push_back(m.real());
  mi_.push_back(m.imag());
}

void FlowField::build(const Vec2& goal_ne_m, double strength_c, double circulation_ratio,
                      std::span<const FieldCircle> circles, const ImageOptions& images) {
  px_.clear();
  py_.clear();
  mr_.clear();
  mi_.clear();
  members_.clear();
  groups_.clear();
  goal_ = goal_ne_m;
  const Complex g = to_complex(goal_ne_m);
  const Complex k(strength_c, 0.0);
  push(g, k);  // the sink of eq. (27)
  levels_built_ = 0;
  const std::size_t n = circles.size();
  centre_sum_.assign(n, Complex(0.0, 0.0));
  auto inside = [&](Complex s, std::size_t i) {
    return std::abs(s - to_complex(circles[i].center_ne_m)) <= circles[i].radius_m;
  };
  auto usable = [&](std::size_t i) { return circles[i].radius_m > 0.0 && !inside(g, i); };
  // Level 1: eq. (27) for each circle, the sink's image pair (a sink conj(C) at the inverse point
  // b*, a source at the centre), plus the circle's vortex (also at the centre). One group.
  for (std::size_t j = 0; j < n; ++j) {
    if (!usable(j)) continue;
    const FieldCircle& c = circles[j];
    const Complex b = to_complex(c.center_ne_m);
    const double a2 = c.radius_m * c.radius_m;
    const Complex bstar = b + a2 / std::conj(g - b);
    const Complex vortex(0.0, circulation_ratio * 2.0 * c.radius_m * strength_c / std::abs(b - g));
    const Complex centre = -std::conj(k) + vortex;
    push(bstar, std::conj(k));
    centre_sum_[j] += centre;
    groups_.push_back({static_cast<int>(j), 1.0, members_.size(), members_.size() + 2});
    members_.push_back({bstar, std::conj(k)});
    members_.push_back({b, centre});
    levels_built_ = 1;
  }
  // Levels >= 2: reflect every group circle j owns at the last level in every other circle i (the
  // circle theorem applied to those singularities, which lie outside circle i), so the flow the
  // other circles' images push through circle i is cancelled, to the next order. A group's
  // members nearly cancel each other (an inverse point and its centre form a weak dipole), so a
  // group is reflected whole or not at all: a partial reflection would be a strong dipole.
  for (int level = 2; level <= images.levels && !groups_.empty(); ++level) {
    next_members_.clear();
    next_groups_.clear();
    for (std::size_t i = 0; i < n; ++i) {
      if (!usable(i)) continue;
      const Complex b = to_complex(circles[i].center_ne_m);
      const double a2 = circles[i].radius_m * circles[i].radius_m;
      for (const Group& grp : groups_) {
        if (grp.owner == static_cast<int>(i)) continue;
        const double d2 = std::norm(to_complex(circles[static_cast<std::size_t>(grp.owner)].center_ne_m) - b);
        const double w = grp.weight * a2 / d2;
        if (w < images.prune_weight) continue;
        bool any_inside = false;
        for (std::size_t m = grp.begin; m < grp.end; ++m) any_inside = any_inside || inside(members_[m].p, i);
        if (any_inside) continue;  // overlapping circles: not reflectable in circle i
        Group ng{static_cast<int>(i), w, next_members_.size(), 0};
        Complex centre(0.0, 0.0);
        for (std::size_t m = grp.begin; m < grp.end; ++m) {
          const Complex sstar = b + a2 / std::conj(members_[m].p - b);
          const Complex ms = std::conj(members_[m].m);
          push(sstar, ms);
          next_members_.push_back({sstar, ms});
          centre -= ms;
        }
        next_members_.push_back({b, centre});
        centre_sum_[i] += centre;
        ng.end = next_members_.size();
        next_groups_.push_back(ng);
      }
    }
    if (next_groups_.empty()) break;
    levels_built_ = level;
    members_.swap(next_members_);
    groups_.swap(next_groups_);
  }
  // One merged singularity per centre for the evaluation (the same field, fewer terms).
  for (std::size_t j = 0; j < n; ++j) {
    if (centre_sum_[j] != Complex(0.0, 0.0)) push(to_complex(circles[j].center_ne_m), centre_sum_[j]);
  }
}

Complex FlowField::complex_velocity(Complex z) const {
  // d omega / dz = -sum m / (z - p) = -sum m conj(z - p) / |z - p|^2
  const double zx = z.real();
  const double zy = z.imag();
  double re = 0.0;
  double im = 0.0;
  const std::size_t n = px_.size();
  const double* px = px_.data();
  const double* py = py_.data();
  const double* mr = mr_.data();
  const double* mi = mi_.data();
  for (std::size_t j = 0; j < n; ++j) {
    const double dx = zx - px[j];
    const double dy = zy - py[j];
    const double inv = 1.0 / (dx * dx + dy * dy);
    // m * conj(d) = (mr + i mi)(dx - i dy) = (mr dx + mi dy) + i (mi dx - mr dy)
    re -= (mr[j] * dx + mi[j] * dy) * inv;
    im -= (mi[j] * dx - mr[j] * dy) * inv;
  }
  return {re, im};
}

Vec2 FlowField::velocity(const Vec2& p) const {
  const Complex w = complex_velocity(to_complex(p));
  return {w.real(), -w.imag()};  // u - i v = d omega / dz
}

Complex FlowField::potential(Complex z) const {
  Complex w(0.0, 0.0);
  for (std::size_t j = 0; j < px_.size(); ++j) {
    w -= Complex(mr_[j], mi_[j]) * std::log(z - Complex(px_[j], py_[j]));
  }
  return w;
}

double FlowField::stream_function(const Vec2& p) const { return potential(to_complex(p)).imag(); }

std::vector<LogSingularity> FlowField::singularities() const {
  std::vector<LogSingularity> out;
  out.reserve(px_.size());
  for (std::size_t j = 0; j < px_.size(); ++j) {
    out.push_back({Complex(px_[j], py_[j]), Complex(mr_[j], mi_[j])});
  }
  return out;
}

void MovingField::reset(const Vec2& goal_ne_m, double strength_c, double circulation_ratio,
                        std::span<const MovingCircle> circles, const ImageOptions& images,
                        double time_quantum_s) {
  goal_ = goal_ne_m;
  strength_c_ = strength_c;
  circulation_ratio_ = circulation_ratio;
  images_ = images;
  quantum_ = time_quantum_s > 0.0 ? time_quantum_s : 0.0;
  circles_.assign(circles.begin(), circles.end());
  snapshot_.resize(circles_.size());
  moving_ = std::any_of(circles_.begin(), circles_.end(), [](const MovingCircle& c) {
    return c.velocity_ne_mps.squaredNorm() > 0.0;
  });
  built_ = false;
  rebuilds_ = 0;
  std::fill(valid_.begin(), valid_.end(), 0);  // the buffers are kept for reuse
  have_key0_ = false;
}

void MovingField::build_at(double t_s, FlowField& f) {
  for (std::size_t j = 0; j < circles_.size(); ++j) {
    snapshot_[j].center_ne_m = circles_[j].center_at(t_s);
    snapshot_[j].radius_m = circles_[j].radius_m;
  }
  f.build(goal_, strength_c_, circulation_ratio_, snapshot_, images_);
  ++rebuilds_;
}

const FlowField& MovingField::at(double t_s) {
  if (built_ && (!moving_ || t_s == built_t_)) return field_;
  if (!moving_ || quantum_ == 0.0) {
    build_at(t_s, field_);
    built_ = true;
    built_t_ = t_s;
    return field_;
  }
  constexpr long long kMaxCached = 8192;  // quanta per cycle (e.g. 27 min at 0.2 s)
  const long long key = std::llround(t_s / quantum_);
  if (!have_key0_) {
    key0_ = key;
    have_key0_ = true;
  }
  const long long idx = key - key0_;
  if (idx < 0 || idx >= kMaxCached) {
    build_at(static_cast<double>(key) * quantum_, field_);
    built_ = false;  // not cached: the next call rebuilds
    return field_;
  }
  const std::size_t i = static_cast<std::size_t>(idx);
  if (i >= cache_.size()) {
    cache_.resize(i + 1);
    valid_.resize(i + 1, 0);
  }
  if (!valid_[i]) {
    build_at(static_cast<double>(key) * quantum_, cache_[i]);
    valid_[i] = 1;
  }
  return cache_[i];
}

const char* to_string(StreamlineEnd end) {
  switch (end) {
    case StreamlineEnd::kReachedSink: return "reached the sink";
    case StreamlineEnd::kMaxLength: return "did not reach the sink within the maximum length";
    case StreamlineEnd::kStagnation: return "stagnated (zero or reversing stream velocity)";
    case StreamlineEnd::kNotFinite: return "non-finite stream velocity";
    case StreamlineEnd::kAborted: return "stopped by the step check";
  }
  return "?";
}

bool stream_direction(const FlowField& field, const Vec2& p, Vec2& dir) {
  const Complex w = field.complex_velocity(to_complex(p));
  const double u = w.real();
  const double v = -w.imag();
  const double n = std::sqrt(u * u + v * v);
  if (!std::isfinite(n) || !(n > 0.0)) return false;
  dir = Vec2(u / n, v / n);
  return true;
}

void integrate_streamline(MovingField& field, const Vec2& start, double t0_s, double speed_mps,
                          const StreamlineOptions& options, Streamline& out) {
  integrate_streamline(
      field, start, t0_s, speed_mps, options,
      [](const Vec2&, double, const Vec2&, double) { return true; }, out);
}

void resample_streamline(const Streamline& line, double first_m, double step_m,
                         std::vector<Vec2>& points, std::vector<double>& t_s) {
  const std::size_t n = line.points.size();
  if (n < 2) return;
  const double total = line.s_m.back();
  std::size_t i = 0;  // current node interval [i, i + 1]
  for (double s = first_m; s < total - 1e-9 * (1.0 + total); s += step_m) {
    while (i + 2 < n && line.s_m[i + 1] < s) ++i;
    const double s0 = line.s_m[i];
    const double ds = line.s_m[i + 1] - s0;
    const double u = ds > 0.0 ? (s - s0) / ds : 0.0;
    // Cubic Hermite basis on [0, 1]; the tangents are unit directions times the interval length
    // (arc-length parametrization).
    const double u2 = u * u;
    const double u3 = u2 * u;
    const double h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
    const double h10 = u3 - 2.0 * u2 + u;
    const double h01 = -2.0 * u3 + 3.0 * u2;
    const double h11 = u3 - u2;
    const bool last_to_sink = line.end == StreamlineEnd::kReachedSink && i + 2 == n;
    if (last_to_sink) {
      // The capture segment is a chord to the sink: linear.
      points.push_back(line.points[i] + u * (line.points[i + 1] - line.points[i]));
    } else {
      points.push_back(h00 * line.points[i] + h10 * ds * line.directions[i] +
                       h01 * line.points[i + 1] + h11 * ds * line.directions[i + 1]);
    }
    t_s.push_back(line.t0_s + s / line.speed_mps);
  }
  points.push_back(line.points.back());
  t_s.push_back(line.t_at(n - 1));
}

namespace detail {

bool direction_at(MovingField& field, const Vec2& p, double t, Vec2& d, StreamlineEnd& end) {
  const Complex w = field.at(t).complex_velocity(to_complex(p));
  const double u = w.real();
  const double v = -w.imag();
  const double n = std::sqrt(u * u + v * v);
  if (!std::isfinite(n)) {
    end = StreamlineEnd::kNotFinite;
    return false;
  }
  if (!(n > 0.0)) {
    end = StreamlineEnd::kStagnation;
    return false;
  }
  d = Vec2(u / n, v / n);
  return true;
}

bool rk4_step(MovingField& field, const Vec2& p, const Vec2& k1, double t_s, double h_m,
              double speed_mps, Vec2& out, double& turn_cos, StreamlineEnd& end) {
  const double dt = h_m / speed_mps;
  Vec2 k2, k3, k4;
  if (!direction_at(field, p + 0.5 * h_m * k1, t_s + 0.5 * dt, k2, end)) return false;
  if (!direction_at(field, p + 0.5 * h_m * k2, t_s + 0.5 * dt, k3, end)) return false;
  if (!direction_at(field, p + h_m * k3, t_s + dt, k4, end)) return false;
  // How far the direction turns across the step: cos of the angle between k1 and k4.
  turn_cos = k1.dot(k4);
  out = p + (h_m / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  return true;
}

double point_segment_distance(const Vec2& q, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double l2 = ab.squaredNorm();
  double u = 0.0;
  if (l2 > 0.0) u = std::clamp((q - a).dot(ab) / l2, 0.0, 1.0);
  return (a + u * ab - q).norm();
}

}  // namespace detail
}  // namespace ocp::spp
