#include "components/sr_spf/two_step.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>

namespace ocp::spf {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// A parameter whose row of V has more than this norm in the numerical null space is not
// identifiable (V is orthonormal: rows have norm <= 1; an uninvolved parameter has ~1e-16).
constexpr double kNullSpaceInvolvement = 1e-6;

// The explanatory variables of eq. (35) at one sample.
enum Regressor : int { kOne, kRegAlpha, kRegBeta, kPHat, kQHat, kRHat, kDe, kDa, kDr, kDf, kNumRegressors };

using RegressorRow = std::array<double, kNumRegressors>;

RegressorRow regressors(const TwoStepSample& s, const aircraft::AircraftParams& p) {
  using namespace aircraft;
  const double half_over_v = 0.5 / s.x(kV);
  RegressorRow r;
  r[kOne] = 1.0;
  r[kRegAlpha] = s.x(kAlpha);
  r[kRegBeta] = s.x(kBeta);
  r[kPHat] = s.x(kP) * p.wing_span_m * half_over_v;
  r[kQHat] = s.x(kQ) * p.mean_chord_m * half_over_v;
  r[kRHat] = s.x(kR) * p.wing_span_m * half_over_v;
  r[kDe] = s.u(kElevator);
  r[kDa] = s.u(kAileron);
  r[kDr] = s.u(kRudder);
  r[kDf] = s.u(kFlap);
  return r;
}

struct Term {
  const char* key;
  Regressor regressor;
};

// One equation of eq. (35): the estimated terms (Table 2 order), the intercept's key, and the
// known part subtracted from the coefficient (without the constant, which fit_intercepts frees).
struct Equation {
  CoefficientIndex coefficient;
  std::vector<Term> terms;
  const char* intercept_key;
  std::function<double(const aircraft::AircraftParams&)> known_constant;
  std::function<double(const TwoStepSample&, const RegressorRow&, const aircraft::AircraftParams&)>
      known_terms;
};

const std::vector<Equation>& equations() {
  using P = aircraft::AircraftParams;
  using S = TwoStepSample;
  using R = RegressorRow;
  static const std::vector<Equation> eqs{
      {kCoeffDrag,
       {{"C_D_alpha", kRegAlpha}, {"C_D_delta_e", kDe}},
       "C_D_0",
       [](const P& p) { return p.aero.c_drag_0; },
       [](const S& s, const R& r, const P& p) {
         const double cl = s.coefficients[kCoeffLift];
         return p.aero.c_drag_delta_f * r[kDf] + p.aero.c_drag_k * (cl * cl);
       }},
      {kCoeffSide,
       {{"C_Y_beta", kRegBeta}, {"C_Y_r", kRHat}, {"C_Y_p", kPHat}, {"C_Y_delta_r", kDr}},
       "C_Y_0",
       [](const P&) { return 0.0; },
       [](const S&, const R&, const P&) { return 0.0; }},
      {kCoeffLift,
       {{"C_L_alpha", kRegAlpha}, {"C_L_q", kQHat}, {"C_L_delta_f", kDf}},
       "C_L_0",
       [](const P& p) { return p.aero.c_lift_0; },
       [](const S&, const R& r, const P& p) { return p.aero.c_lift_delta_e * r[kDe]; }},
      {kCoeffRoll,
       {{"C_l_beta", kRegBeta},
        {"C_l_r", kRHat},
        {"C_l_p", kPHat},
        {"C_l_delta_r", kDr},
        {"C_l_delta_a", kDa}},
       "C_l_0",
       [](const P&) { return 0.0; },
       [](const S&, const R&, const P&) { return 0.0; }},
      {kCoeffPitch,
       {{"C_m_alpha", kRegAlpha}, {"C_m_q", kQHat}, {"C_m_delta_e", kDe}},
       "C_m_0",
       [](const P& p) { return p.aero.c_pitch_0; },
       [](const S&, const R& r, const P& p) { return p.aero.c_pitch_delta_f * r[kDf]; }},
      {kCoeffYaw,
       {{"C_n_beta", kRegBeta},
        {"C_n_r", kRHat},
        {"C_n_p", kPHat},
        {"C_n_delta_r", kDr},
        {"C_n_delta_a", kDa}},
       "C_n_0",
       [](const P&) { return 0.0; },
       [](const S&, const R&, const P&) { return 0.0; }},
  };
  return eqs;
}

bool sample_valid(const TwoStepSample& s) {
  if (!s.x.allFinite() || !s.u.allFinite()) return false;
  for (double c : s.coefficients) {
    if (!std::isfinite(c)) return false;
  }
  if (s.u_moments && !s.u_moments->allFinite()) return false;
  if (s.x_moments && (!s.x_moments->allFinite() || (*s.x_moments)(aircraft::kV) <= 0.0)) {
    return false;
  }
  return s.x(aircraft::kV) > 0.0;
}

bool is_moment_equation(CoefficientIndex c) {
  return c == kCoeffRoll || c == kCoeffPitch || c == kCoeffYaw;
}

struct EquationResult {
  Eigen::VectorXd value;
  Eigen::VectorXd std_error;
  std::vector<bool> identifiable;
  int rank = 0;
  double residual_rms = kNaN;
  double residual_autocorrelation = kNaN;
};

// Least squares y ~ A beta by SVD of A with unit-norm columns (so that the rank tolerance does
// not depend on the regressors' units). The minimum-norm solution's entries that lie outside
// the null space are the estimable ones; their covariance is s^2 (A^T A)^+.
EquationResult solve(const Eigen::MatrixXd& a, const Eigen::VectorXd& y, double rank_tolerance,
                     bool autocorrelation_correction) {
  const Eigen::Index n = a.rows();
  const Eigen::Index m = a.cols();
  Eigen::VectorXd scale(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    const double norm = a.col(j).norm();
    scale(j) = norm > 0.0 ? norm : 1.0;
  }
  const Eigen::MatrixXd as = a * scale.cwiseInverse().asDiagonal();
  // Full V: with fewer samples than unknowns the null space has more columns than a thin V.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(as, Eigen::ComputeThinU | Eigen::ComputeFullV);
  const Eigen::VectorXd& sv = svd.singularValues();
  int rank = 0;
  for (Eigen::Index k = 0; k < sv.size(); ++k) {
    if (sv(0) > 0.0 && sv(k) > rank_tolerance * sv(0)) ++rank;
  }
  const Eigen::MatrixXd& u = svd.matrixU();
  const Eigen::MatrixXd& v = svd.matrixV();

  EquationResult out;
  out.rank = rank;
  Eigen::VectorXd beta_scaled = Eigen::VectorXd::Zero(m);
  for (int k = 0; k < rank; ++k) beta_scaled += v.col(k) * (u.col(k).dot(y) / sv(k));
  out.value = beta_scaled.cwiseQuotient(scale);

  const Eigen::VectorXd residual = y - a * out.value;
  const double rss = residual.squaredNorm();
  out.residual_rms = n > 0 ? std::sqrt(rss / static_cast<double>(n)) : kNaN;
  const Eigen::Index dof = n - rank;
  double sigma2 = dof > 0 ? rss / static_cast<double>(dof) : kNaN;
  if (n > 1 && rss > 0.0) {
    const double lag1 = residual.head(n - 1).dot(residual.tail(n - 1));
    out.residual_autocorrelation = lag1 / rss;
  }
  if (autocorrelation_correction && std::isfinite(out.residual_autocorrelation)) {
    const double rho = std::clamp(out.residual_autocorrelation, 0.0, 0.95);
    sigma2 *= (1.0 + rho) / (1.0 - rho);
  }

  out.std_error.resize(m);
  out.identifiable.assign(static_cast<std::size_t>(m), true);
  for (Eigen::Index j = 0; j < m; ++j) {
    const double involvement = v.row(j).tail(m - rank).norm();
    if (rank < m && involvement > kNullSpaceInvolvement) {
      out.identifiable[static_cast<std::size_t>(j)] = false;
      out.value(j) = kNaN;
      out.std_error(j) = kInf;
      continue;
    }
    double var_scaled = 0.0;
    for (int k = 0; k < rank; ++k) {
      const double t = v(j, k) / sv(k);
      var_scaled += t * t;
    }
    out.std_error(j) = std::sqrt(sigma2 * var_scaled) / scale(j);
  }
  return out;
}

}  // namespace

const std::vector<std::string>& coefficient_names() {
  static const std::vector<std::string> names{"C_D", "C_Y", "C_L", "C_l", "C_m", "C_n"};
  return names;
}

CoefficientArray coefficients_at(const aircraft::AircraftParams& params,
                                 const aircraft::StateVector<double>& x,
                                 const aircraft::InputVector<double>& u) {
  const aircraft::AeroCoefficientValues<double> c = aircraft::aero_coefficients(x, u, params);
  return {c.c_drag, c.c_side, c.c_lift, c.c_roll, c.c_pitch, c.c_yaw};
}

CoeffModel::CoeffModel(const AeroModelConfig& config) : config_(config) {
  validate_aero_model_config(config_);
}

Vec CoeffModel::f(const Vec& x, const Vec& u, const Vec& w) const {
  detail::demand_size(x, kStateDim, "coeff_f", "x");
  detail::demand_size(u, kNumInputs, "coeff_f", "u");
  detail::demand_size(w, kProcessNoiseDim, "coeff_f", "w");
  return step<double>(x, u) + w;
}

Vec CoeffModel::h(const Vec& x, const Vec& u, const Vec& v, std::uint32_t mask) const {
  detail::demand_size(x, kStateDim, "coeff_h", "x");
  detail::demand_size(u, kNumInputs, "coeff_h", "u");
  detail::demand_size(v, kMeasurementNoiseDim, "coeff_h", "v");
  const MeasurementVector y = measure_all<double>(x, u) + v;
  return select_rows(y, mask);
}

Vec coeff_f(const CoeffModel& model, const Vec& x, const Vec& u, const Vec& w) {
  return model.f(x, u, w);
}

Vec coeff_h(const CoeffModel& model, const Vec& x, const Vec& u, const Vec& v,
            std::uint32_t mask) {
  return model.h(x, u, v, mask);
}

Eigen::Matrix<double, kCoeffNumStates, 1> coeff_process_noise_sigma(const CoeffProcessNoise& n,
                                                                     double dt_s) {
  Eigen::Matrix<double, kCoeffNumStates, 1> s;
  // The aircraft part is the 34-state model's (its derivative part is dropped).
  s.head<kNumAircraftStates>() =
      aero_process_noise_sigma(n.aircraft, Derivatives::Zero(), dt_s).head<kNumAircraftStates>();
  for (int i = 0; i < kNumCoefficients; ++i) s(coefficient_state(i)) = n.rate_per_s[i] * dt_s;
  return s;
}

Eigen::MatrixXd coeff_process_noise_sqrt(const CoeffModel& model, const CoeffProcessNoise& levels) {
  const Vec s = coeff_process_noise_sigma(levels, model.config().dt_s);
  return s.asDiagonal();
}

CoefficientArray default_coefficient_sigma() { return {0.02, 0.02, 0.2, 0.01, 0.02, 0.005}; }

Eigen::MatrixXd coeff_initial_sqrt_covariance(const AircraftStateSigma& state_sigma,
                                              const CoefficientArray& coefficient_sigma) {
  Vec d(kCoeffNumStates);
  d.head<kNumAircraftStates>() = state_sigma;
  for (int i = 0; i < kNumCoefficients; ++i) d(coefficient_state(i)) = coefficient_sigma[i];
  return d.asDiagonal();
}

TwoStepSample two_step_sample(const Vec& x18, const Vec& u) {
  detail::demand_size(x18, kCoeffNumStates, "two_step_sample", "x");
  detail::demand_size(u, kNumInputs, "two_step_sample", "u");
  TwoStepSample s;
  s.x = x18.head<kNumAircraftStates>();
  s.u = u;
  for (int i = 0; i < kNumCoefficients; ++i) s.coefficients[i] = x18(coefficient_state(i));
  return s;
}

TwoStepSample two_step_sample(const Vec& x18, const Vec& x18_previous, const Vec& u) {
  detail::demand_size(x18_previous, kCoeffNumStates, "two_step_sample", "x_previous");
  TwoStepSample s = two_step_sample(x18, u);
  s.x_moments = (0.5 * (x18.head<kNumAircraftStates>() + x18_previous.head<kNumAircraftStates>()))
                    .eval();
  return s;
}

TwoStepFit fit_derivatives(const std::vector<TwoStepSample>& samples,
                           const aircraft::AircraftParams& known, const TwoStepOptions& options) {
  TwoStepFit fit;
  fit.samples = static_cast<int>(samples.size());
  fit.residual_rms.fill(kNaN);
  fit.residual_autocorrelation.fill(kNaN);
  std::ostringstream problems;

  if (samples.empty()) {
    fit.message = "no samples";
    return fit;
  }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!sample_valid(samples[i])) {
      problems << "sample " << i << ": a non-finite value or V <= 0";
      fit.message = problems.str();
      return fit;
    }
  }
  if (!(options.rank_tolerance > 0.0 && options.rank_tolerance < 1.0)) {
    problems << "TwoStepOptions.rank_tolerance = " << options.rank_tolerance
             << ": expected a value in (0, 1)";
    fit.message = problems.str();
    return fit;
  }

  // Regressors at x (force equations) and at x_moments where given (moment equations).
  std::vector<RegressorRow> rows;
  std::vector<RegressorRow> moment_rows;
  rows.reserve(samples.size());
  moment_rows.reserve(samples.size());
  for (const TwoStepSample& s : samples) {
    rows.push_back(regressors(s, known));
    if (s.x_moments || s.u_moments) {
      TwoStepSample at_moments = s;
      if (s.x_moments) at_moments.x = *s.x_moments;
      if (s.u_moments) at_moments.u = *s.u_moments;
      moment_rows.push_back(regressors(at_moments, known));
    } else {
      moment_rows.push_back(rows.back());
    }
  }

  const Eigen::Index n = static_cast<Eigen::Index>(samples.size());
  std::vector<std::string> unidentified_intercepts;
  std::ostringstream dof_problems;
  for (const Equation& eq : equations()) {
    const int e = eq.coefficient;
    const int m = static_cast<int>(eq.terms.size()) + (options.fit_intercepts ? 1 : 0);
    fit.unknowns[e] = m;
    Eigen::MatrixXd a(n, m);
    Eigen::VectorXd y(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const TwoStepSample& s = samples[static_cast<std::size_t>(i)];
      const RegressorRow& r = is_moment_equation(eq.coefficient)
                                  ? moment_rows[static_cast<std::size_t>(i)]
                                  : rows[static_cast<std::size_t>(i)];
      for (std::size_t j = 0; j < eq.terms.size(); ++j) {
        a(i, static_cast<Eigen::Index>(j)) = r[eq.terms[j].regressor];
      }
      double known_part = eq.known_terms(s, r, known);
      if (options.fit_intercepts) {
        a(i, m - 1) = 1.0;
      } else {
        known_part += eq.known_constant(known);
      }
      y(i) = s.coefficients[e] - known_part;
    }
    const EquationResult res =
        solve(a, y, options.rank_tolerance, options.autocorrelation_correction);
    fit.rank[e] = res.rank;
    fit.residual_rms[e] = res.residual_rms;
    fit.residual_autocorrelation[e] = res.residual_autocorrelation;
    if (n - res.rank <= 0) {
      dof_problems << (dof_problems.tellp() > 0 ? "; " : "") << coefficient_names()[e] << ": "
                   << n << " samples for rank " << res.rank << ", no residual to estimate errors";
    }
    for (int j = 0; j < m; ++j) {
      const bool intercept = options.fit_intercepts && j == m - 1;
      const std::string key = intercept ? eq.intercept_key : eq.terms[j].key;
      fit.value[key] = res.value(j);
      fit.std_error[key] = res.std_error(j);
      if (!res.identifiable[static_cast<std::size_t>(j)] && intercept) {
        unidentified_intercepts.push_back(key);
      }
    }
  }
  for (const std::string& key : table2_keys()) {
    if (!std::isfinite(fit.value[key])) fit.unidentifiable.push_back(key);
  }
  fit.unidentifiable.insert(fit.unidentifiable.end(), unidentified_intercepts.begin(),
                            unidentified_intercepts.end());

  if (!fit.unidentifiable.empty()) {
    problems << "unidentifiable (regressor not excited, or collinear with others):";
    for (const std::string& key : fit.unidentifiable) problems << ' ' << key;
  }
  if (dof_problems.tellp() > 0) {
    problems << (problems.tellp() > 0 ? "; " : "") << dof_problems.str();
  }
  fit.ok = problems.tellp() == 0;
  if (fit.ok) {
    std::ostringstream msg;
    msg << "fitted " << fit.value.size() << " terms from " << n << " samples";
    fit.message = msg.str();
  } else {
    fit.message = problems.str();
  }
  return fit;
}

aircraft::AircraftParams apply_fit(const TwoStepFit& fit, const aircraft::AircraftParams& base) {
  const std::map<std::string, double> base_map = aircraft::to_map(base);
  std::map<std::string, double> updates;
  for (const auto& [key, value] : fit.value) {
    if (std::isfinite(value) && base_map.count(key) != 0) updates[key] = value;
  }
  return aircraft::aircraft_params_from_map(updates, base);
}

}  // namespace ocp::spf
