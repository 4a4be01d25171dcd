// Measurement noise for the simulated sensors: a deterministic random stream per sensor, white
// Gaussian noise with constant and random-walk bias, and a bounded-noise mode whose every sample
// lies inside a stated ellipsoid (what the SR-ESMF's guarantees assume, paper eqs. 11-20).
//
//  - NoiseRng: std::mt19937_64 (its output sequence is fixed by the C++ standard) with our own
//    uniform conversion and Box-Muller normals, so a seed gives the same numbers with any
//    standard library (std::normal_distribution's algorithm is implementation-defined).
//  - stream_seed(seed, stream): one independent stream per sensor (and per purpose), so
//    enabling, disabling or re-tuning one sensor never changes another sensor's noise.
//  - NoiseParams<N>: the noise model of one N-axis measurement.
//  - NoiseGenerator<N>: draws noise + bias for one sample and advances the random-walk bias.
//  - total_error_bound(): the ellipsoid {e : e^T E^-1 e <= 1} holding every bounded-mode error
//    (noise + constant bias), for configuring a set-membership estimator.
//
// Gaussian mode, per axis i and sample k (sample period dt_k of the sensor):
//     e_k,i = b_k,i + sigma_i n_k,i,        b_k+1,i = b_k,i + rw_i sqrt(dt_k) m_k,i
// with n, m independent standard normals and b_0 = bias.
//
// Bounded mode: e_k = b + L z_k, z_k uniform in the unit ball of R^N, L L^T = E_w (Cholesky),
// b constant. The ball's radius is 1 - 1e-9 (kBoundedRadius), so that rounding in e = b + L z and
// in a user's own test e^T E^-1 e <= 1 cannot put a sample outside the stated ellipsoid. E_w defaults to (N + 2) diag(sigma^2), which gives the bounded noise the same
// covariance as the Gaussian one (the covariance of the uniform distribution on the ellipsoid
// {L z : |z| <= 1} is E_w / (N + 2)). The bias is included in the stated bound by the
// least-volume Minkowski-sum ellipsoid of the noise ellipsoid and the bias (total_error_bound()).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <numbers>

namespace ocp::sim {


/// Radius of the ball bounded-mode noise is drawn in (margin against rounding, see above).
inline constexpr double kBoundedRadius = 1.0 - 1e-9;

/// SplitMix64 finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// The seed of stream `stream` of a simulation seeded with `seed`. Streams of the same seed are
/// decorrelated by the mixer (nearby seeds and nearby stream numbers give unrelated seeds).
constexpr std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t stream) {
  return splitmix64(seed ^ splitmix64(stream));
}

/// The simulator's noise streams, one per sensor (NoiseGenerator uses stream_seed(seed, 2 id) for
/// the white noise and 2 id + 1 for the bias random walk). New sensors take new numbers; existing
/// numbers never change (they would change every recorded run's noise).
enum class SensorStream : std::uint64_t {
  kGyro = 1,
  kAccel = 2,
  kAirData = 3,
  kBaro = 4,
  kGpsPosition = 5,
  kGpsVelocity = 6,
  kAttitude = 7,
  kTargetRangeBearing = 16,  // sim/target
};

/// Deterministic uniform and normal numbers from std::mt19937_64.
class NoiseRng {
 public:
  explicit NoiseRng(std::uint64_t seed) : engine_(seed) {}

  /// Uniform on [0, 1): the top 53 bits of one engine output.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

  /// Uniform on (0, 1] (safe for log).
  double uniform_positive() { return static_cast<double>((engine_() >> 11) + 1) * 0x1.0p-53; }

  /// Standard normal by the Box-Muller transform; the second value of each pair is kept for the
  /// next call.
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double radius = std::sqrt(-2.0 * std::log(uniform_positive()));
    const double angle = 2.0 * std::numbers::pi * uniform();
    spare_ = radius * std::sin(angle);
    has_spare_ = true;
    return radius * std::cos(angle);
  }

  /// A point uniform in the unit ball of R^N: a normal direction scaled by u^(1/N).
  template <int N>
  Eigen::Matrix<double, N, 1> unit_ball() {
    Eigen::Matrix<double, N, 1> g;
    double norm2 = 0.0;
    do {  // a zero vector has no direction; probability 0, but never divide by it
      for (int i = 0; i < N; ++i) g(i) = normal();
      norm2 = g.squaredNorm();
    } while (norm2 == 0.0);
    const double radius = std::pow(uniform_positive(), 1.0 / N);
    return g * (radius / std::sqrt(norm2));
  }

  std::mt19937_64& engine() { return engine_; }

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// Noise model of one N-axis measurement. Units are the measurement's (rad/s for a gyro, m for a
/// position, ...); random-walk intensities are in unit/sqrt(s).
template <int N>
struct NoiseParams {
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;

  Vector sigma = Vector::Zero();             // white noise, 1 sigma per axis (>= 0)
  Vector bias = Vector::Zero();              // constant bias (initial bias in Gaussian mode)
  Vector bias_random_walk = Vector::Zero();  // bias random walk [unit/sqrt(s)]; Gaussian mode only
  bool bounded = false;                      // true: uniform in the ellipsoid `bound`, plus bias
  Matrix bound = Matrix::Zero();             // E_w of the noise ellipsoid {w : w^T E_w^-1 w <= 1};
                                             // all zero: (N + 2) diag(sigma^2)
};

/// White noise with the given sigma, no bias.
template <int N>
NoiseParams<N> white_noise(const Eigen::Matrix<double, N, 1>& sigma) {
  NoiseParams<N> p;
  p.sigma = sigma;
  return p;
}

/// The noise ellipsoid E_w that bounded mode samples from (the configured `bound`, or
/// (N + 2) diag(sigma^2) when `bound` is all zero). Does not validate.
template <int N>
Eigen::Matrix<double, N, N> noise_ellipsoid(const NoiseParams<N>& p) {
  if (!p.bound.isZero(0.0)) return p.bound;
  return (static_cast<double>(N + 2) * p.sigma.array().square()).matrix().asDiagonal();
}

/// The ellipsoid E holding every bounded-mode error e = b + w (w in the noise ellipsoid E_w, b
/// the constant bias). It is the Minkowski-sum bound of the ellipsoid and the bias segment
/// {s b : |s| <= 1} (which holds b),
///     E(c) = (1 + 1/c) E_w + (1 + c) b b^T,     c > 0,
/// which contains {b + w} for every c (Schweppe 1973; Maksarov and Norton 1996), with the c of
/// least volume: det E(c) = det(E_w) (1 + 1/c)^N (1 + c beta^2), beta^2 = b^T E_w^-1 b, is least at
///     c = ((N - 1) beta^2 + sqrt((N - 1)^2 beta^4 + 4 N beta^2)) / (2 beta^2).
/// This c does not depend on the measurement's units or axes (beta is whitened). Tight when
/// N = 1 (E = (sqrt(E_w) + |b|)^2); equals E_w when b = 0.
template <int N>
Eigen::Matrix<double, N, N> total_error_bound(const NoiseParams<N>& p) {
  const Eigen::Matrix<double, N, N> ew = noise_ellipsoid(p);
  if (p.bias.isZero(0.0)) return ew;
  const double beta2 = p.bias.dot(Eigen::LLT<Eigen::Matrix<double, N, N>>(ew).solve(p.bias));
  const double n = static_cast<double>(N);
  const double c = ((n - 1.0) * beta2 +
                    std::sqrt((n - 1.0) * (n - 1.0) * beta2 * beta2 + 4.0 * n * beta2)) /
                   (2.0 * beta2);
  return (1.0 + 1.0 / c) * ew + (1.0 + c) * (p.bias * p.bias.transpose());
}

/// Throws std::invalid_argument naming `name.<field>`, the value and what was expected.
template <int N>
void validate_noise_params(const NoiseParams<N>& p, const std::string& name) {
  const auto fail = [&](const std::string& field, const std::string& value,
                        const std::string& expected) {
    throw std::invalid_argument(name + "." + field + " = " + value + ": expected " + expected);
  };
  const auto show = [](const auto& m) {
    std::ostringstream s;
    s.precision(17);
    const Eigen::IOFormat fmt(Eigen::FullPrecision, Eigen::DontAlignCols, ", ", "; ", "", "",
                              "[", "]");
    s << m.format(fmt);
    return s.str();
  };
  if (!p.sigma.allFinite() || (p.sigma.array() < 0.0).any()) {
    fail("sigma", show(p.sigma.transpose()), "finite values >= 0");
  }
  if (!p.bias.allFinite()) fail("bias", show(p.bias.transpose()), "finite values");
  if (!p.bias_random_walk.allFinite() || (p.bias_random_walk.array() < 0.0).any()) {
    fail("bias_random_walk", show(p.bias_random_walk.transpose()), "finite values >= 0");
  }
  if (!p.bounded) return;
  if (!p.bias_random_walk.isZero(0.0)) {
    fail("bias_random_walk", show(p.bias_random_walk.transpose()),
         "0 in bounded mode (the bias must be constant to lie inside a stated bound)");
  }
  if (p.bound.isZero(0.0)) {
    if ((p.sigma.array() <= 0.0).any()) {
      fail("sigma", show(p.sigma.transpose()),
           "values > 0 in bounded mode when no bound is given (the bound is (N+2) diag(sigma^2))");
    }
    return;
  }
  if (!p.bound.allFinite() || !p.bound.isApprox(p.bound.transpose(), 1e-12)) {
    fail("bound", show(p.bound), "a finite symmetric matrix");
  }
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(p.bound);
  if (llt.info() != Eigen::Success) fail("bound", show(p.bound), "a positive definite matrix");
}

/// Draws the error (noise + bias) of successive samples of one sensor.
template <int N>
class NoiseGenerator {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;

  /// `params` must have passed validate_noise_params(); `sample_period_s` scales the bias random
  /// walk. The white noise uses stream 2 `stream`, the random walk stream 2 `stream` + 1, so
  /// switching the random walk on does not change the white-noise sequence.
  NoiseGenerator(const NoiseParams<N>& params, double sample_period_s, std::uint64_t seed,
                 std::uint64_t stream)
      : params_(params),
        noise_rng_(stream_seed(seed, 2 * stream)),
        walk_rng_(stream_seed(seed, 2 * stream + 1)),
        walk_step_(params.bias_random_walk * std::sqrt(sample_period_s)),
        bias_(params.bias) {
    if (params_.bounded) {
      noise_factor_ = Eigen::LLT<Matrix>(noise_ellipsoid(params_)).matrixL();
      bound_ = total_error_bound(params_);
    }
  }

  /// The error of the next sample: bias + noise; then the bias takes its random-walk step.
  Vector draw() {
    Vector e;
    if (params_.bounded) {
      e = bias_ + noise_factor_ * (kBoundedRadius * noise_rng_.template unit_ball<N>());
    } else {
      for (int i = 0; i < N; ++i) e(i) = bias_(i) + params_.sigma(i) * noise_rng_.normal();
      if (!walk_step_.isZero(0.0)) {
        for (int i = 0; i < N; ++i) bias_(i) += walk_step_(i) * walk_rng_.normal();
      }
    }
    return e;
  }

  bool bounded() const { return params_.bounded; }
  /// The current bias (the one the next draw() adds).
  const Vector& bias() const { return bias_; }
  /// Bounded mode: E of {e : e^T E^-1 e <= 1} holding every draw(); zero in Gaussian mode.
  const Matrix& error_bound() const { return bound_; }

 private:
  NoiseParams<N> params_;
  NoiseRng noise_rng_;
  NoiseRng walk_rng_;
  Vector walk_step_;
  Vector bias_;
  Matrix noise_factor_ = Matrix::Zero();
  Matrix bound_ = Matrix::Zero();
};

}  // namespace ocp::sim
