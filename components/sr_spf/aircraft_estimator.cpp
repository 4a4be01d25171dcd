#include "aircraft_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace ocp::spf {

aircraft::StateVector<double> initial_aircraft_state(const sim::SensorSample& s, double heading_rad) {
  using namespace ocp::aircraft;
  StateVector<double> x = StateVector<double>::Zero();
  x(kV) = std::isfinite(s.airspeed_mps) ? s.airspeed_mps : 25.0;
  x(kAlpha) = std::isfinite(s.alpha_rad) ? s.alpha_rad : 0.0;
  x(kBeta) = std::isfinite(s.beta_rad) ? s.beta_rad : 0.0;
  x(kTheta) = x(kAlpha);  // level flight: theta = alpha
  x(kP) = std::isfinite(s.gyro_radps(0)) ? s.gyro_radps(0) : 0.0;
  x(kQ) = std::isfinite(s.gyro_radps(1)) ? s.gyro_radps(1) : 0.0;
  x(kR) = std::isfinite(s.gyro_radps(2)) ? s.gyro_radps(2) : 0.0;
  x(kPsi) = heading_rad;
  if (s.gps_position_m.allFinite()) {
    x(kX) = s.gps_position_m(0);
    x(kY) = s.gps_position_m(1);
    x(kH) = s.gps_position_m(2);
  } else if (std::isfinite(s.baro_altitude_m)) {
    x(kH) = s.baro_altitude_m;
  }
  return x;
}

double initial_heading(const sim::SensorSample& s) {
  const Vec gv = s.gps_velocity_mps;
  return gv.allFinite() && std::hypot(gv(0), gv(1)) > 1.0 ? std::atan2(gv(1), gv(0)) : 0.0;
}

AircraftEstimator::AircraftEstimator(Model model, const AircraftFilterParams& p, double dt_s)
    : model_(model),
      filter_(model == Model::kAero ? kAeroNumStates : kCoeffNumStates,
              model == Model::kAero ? kAeroNumStates : kCoeffNumStates, kNumMeasurementRows,
              SrSpfOptions{.sigma_f = p.sigma_f, .additive_process_noise = true}),
      input_(p.input) {
  aircraft::validate_aircraft_params(p.known);
  cfg_.known = p.known;
  cfg_.dt_s = dt_s;
  cfg_.rk4_substeps = p.rk4_substeps;
  sqrt_R_ = measurement_noise_sqrt(with_wind_allowance(default_measurement_noise_sigma(), p.gps_wind_allowance_mps));
}

AircraftEstimator::AircraftEstimator(const AeroEstimatorParams& p, double dt_s)
    : AircraftEstimator(Model::kAero, p, dt_s) {
  prior_ = p.prior;
  wind_ = p.wind;
  cfg_.wind_ned_mps = Eigen::Vector3d(p.wind.ned_mps[0], p.wind.ned_mps[1], p.wind.ned_mps[2]);
  cfg_.wind_states = p.wind.estimate;
  aero_.emplace(cfg_);
  const int n = aero_->state_dim();
  if (n != kAeroNumStates) {
    filter_ = SrSpf(n, n, kNumMeasurementRows, SrSpfOptions{.sigma_f = p.sigma_f, .additive_process_noise = true});
    // The GPS rows see the estimated wind: no allowance for a wind the model lacks.
    sqrt_R_ = measurement_noise_sqrt(default_measurement_noise_sigma());
  }
  auto q = aero_process_noise_sigma(p.process, prior_, cfg_.dt_s);
  if (p.control_fraction_per_sqrt_s) {
    // The control derivatives' walk at its own intensity (the same form, another fraction).
    AeroProcessNoise control = p.process;
    control.derivative_fraction_per_sqrt_s = *p.control_fraction_per_sqrt_s;
    const auto qc = aero_process_noise_sigma(control, prior_, cfg_.dt_s);
    for (const int i : {kCDDeltaE, kCYDeltaR, kCLDeltaF, kClDeltaR, kClDeltaA, kCmDeltaE, kCnDeltaR, kCnDeltaA})
      q(derivative_state(i)) = qc(derivative_state(i));
  }
  Vec qn = Vec::Zero(n);
  qn.head<kAeroNumStates>() = q;
  if (n != kAeroNumStates) {
    const double root_dt = std::sqrt(cfg_.dt_s);
    qn.segment<2>(kWindState).setConstant(p.wind.walk_mps_per_sqrt_s[0] * root_dt);
    qn(kWindState + 2) = p.wind.walk_mps_per_sqrt_s[1] * root_dt;
  }
  sqrt_Q_ = qn.asDiagonal();
  detector_ = p.change_detector;
  derivative_sigma_ = derivative_sigma(prior_, p.prior_sigma_fraction, p.prior_sigma_floor);
}

AircraftEstimator::AircraftEstimator(const TwoStepEstimatorParams& p, double dt_s)
    : AircraftEstimator(Model::kTwoStep, p, dt_s) {
  coeffs_.emplace(cfg_);
  Eigen::Matrix<double, kCoeffNumStates, 1> q;
  const auto qa = aero_process_noise_sigma(p.process, table2_defaults(), cfg_.dt_s);
  q.head<kNumAircraftStates>() = qa.head<kNumAircraftStates>();
  q.tail<kNumCoefficients>().setConstant(p.coefficient_per_sqrt_s * std::sqrt(cfg_.dt_s));
  if (p.smoother_lag_s > 0.0)
    smoother_.emplace(std::max(1, static_cast<int>(std::lround(p.smoother_lag_s / cfg_.dt_s))), p.sigma_f);
  sqrt_Q_ = q.asDiagonal();
}

void AircraftEstimator::start(const sim::SensorSample& s) {
  const aircraft::StateVector<double> xa = initial_aircraft_state(s, initial_heading(s));
  const AircraftStateSigma sa = default_initial_state_sigma();
  if (aero_) {
    const int n = aero_->state_dim();
    Vec x0(n);
    x0.head<kNumAircraftStates>() = xa;
    x0.segment<kNumDerivatives>(kNumAircraftStates) = prior_;
    Mat S0 = Mat::Zero(n, n);
    S0.topLeftCorner<kAeroNumStates, kAeroNumStates>() = aero_initial_sqrt_covariance(sa, derivative_sigma_);
    if (n != kAeroNumStates) {
      x0.segment<kNumWindStates>(kWindState) = cfg_.wind_ned_mps;
      S0.bottomRightCorner<kNumWindStates, kNumWindStates>() =
          Eigen::Matrix3d::Identity() * std::max(wind_.initial_sigma_mps, 1e-6);
    }
    filter_.reset(x0, S0);
  } else {
    Vec x0(kCoeffNumStates);
    x0.head<kNumAircraftStates>() = xa;
    const auto c = coefficients_at(cfg_.known, xa, aircraft::InputVector<double>::Zero());
    for (int i = 0; i < kNumCoefficients; ++i) x0(kNumAircraftStates + i) = c[static_cast<std::size_t>(i)];
    Mat S0 = Mat::Zero(kCoeffNumStates, kCoeffNumStates);
    S0.topLeftCorner<kNumAircraftStates, kNumAircraftStates>() = sa.asDiagonal();
    for (int i = 0; i < kNumCoefficients; ++i) S0(kNumAircraftStates + i, kNumAircraftStates + i) = 0.05;
    filter_.reset(x0, S0);
  }
  started_ = true;
}

std::optional<AircraftStepResult> AircraftEstimator::step(std::int64_t stamp, const sim::SensorSample& s) {
  if (!started_) {
    start(s);
    last_stamp_ = stamp;
    return std::nullopt;
  }
  AircraftStepResult r;
  r.time_s = s.time_s;
  r.u = input_.held_input(last_stamp_, stamp);
  last_stamp_ = stamp;
  StepInput in{s.time_s, s.valid_mask, select_measurement(s, s.valid_mask), r.u, input_.pieces()};
  const bool detect = aero_ && detector_.enabled;
  if (detect && detector_.replay_s > 0.0) {
    recent_.push_back({filter_.x(), filter_.S(), in});
    while (!recent_.empty() && recent_.front().input.time_s < s.time_s - detector_.replay_s) recent_.pop_front();
  }
  r.report = filter_step(in);
  if (detect && r.report.updated) {
    double run_start_s = s.time_s;
    const int axes = detect_changes(r.report, in.mask, s.time_s, run_start_s);
    if (axes != 0 && !recent_.empty()) {
      // Back to the step where the run began, released there, and the steps since replayed.
      std::size_t from = 0;
      while (from + 1 < recent_.size() && recent_[from].input.time_s < run_start_s) ++from;
      filter_.reset(recent_[from].x, recent_[from].S);
      release(axes);
      for (std::size_t i = from; i < recent_.size(); ++i) r.report = filter_step(recent_[i].input);
      recent_.clear();
    } else if (axes != 0) {
      release(axes);
    }
  }
  last_nis_ = r.report.nis;
  last_innovation_dim_ = r.report.innovation_dim;
  last_recovered_ = r.report.recovered;
  return r;
}

StepReport AircraftEstimator::filter_step(const StepInput& in) {
  const std::uint32_t mask = in.mask;
  const Vec& uu = in.u;
  ProcessFn f;
  MeasurementFn h;
  // With the plant's input steps (plant_step_s): f integrates each step with its own input and
  // h sees the input the plant applies at the report's time (the last step's).
  const Eigen::MatrixXd& pieces = in.pieces;
  const Vec u_at_report = pieces.cols() > 0 ? Vec(pieces.col(pieces.cols() - 1)) : uu;
  if (aero_ && pieces.cols() > 0) {
    f = [&](const Vec& x, const Vec& w) { return aero_->f_pieces(x, pieces, w); };
    h = [&](const Vec& x, const Vec& v) { return aero_->h(x, u_at_report, v, mask); };
  } else if (aero_) {
    f = [&](const Vec& x, const Vec& w) { return aero_->f(x, uu, w); };
    h = [&](const Vec& x, const Vec& v) { return aero_->h(x, uu, v, mask); };
  } else {
    f = [&](const Vec& x, const Vec& w) { return coeffs_->f(x, uu, w); };
    h = [&](const Vec& x, const Vec& v) { return coeffs_->h(x, uu, v, mask); };
  }
  const bool measure = in.y.size() > 0 && in.y.allFinite();
  Vec x_previous;
  if (coeffs_) x_previous = filter_.x();  // the two-step sample's moment alignment
  if (smoother_) {
    if (smoother_->size() == 0) {
      take_smoothed(smoother_->push(filter_.x()));
      smoother_inputs_.push_back({});
    }
    const Vec zero_w = Vec::Zero(sqrt_Q_.cols());
    smoother_->predict(filter_.x(), filter_.S(), [&](const Vec& x) { return f(x, zero_w); }, sqrt_Q_);
  }
  const StepReport report = filter_.step(f, sqrt_Q_, measure ? &h : nullptr, measure ? &in.y : nullptr, sqrt_R_);
  // Forces paired with the state after the update, moments with the step's midpoint (AERO.md).
  if (coeffs_ && !report.recovered) {
    if (smoother_) {
      // smoother_inputs_ stays aligned with the window: one input per entry, taken with it.
      take_smoothed(smoother_->push(filter_.x()));
      smoother_inputs_.push_back({u_at_report, uu});
    } else {
      samples_.push_back(two_step_sample(filter_.x(), x_previous, uu));
    }
  }
  return report;
}

void AircraftEstimator::pair_smoothed(const Vec& x, const StepInputs& u, SmoothedEnd& end,
                                      std::vector<TwoStepSample>& out) {
  if (end.x.size() == x.size() && end.u.at_report.size() > 0 && u.average.size() > 0)
    out.push_back(smoothed_sample(end.x, end.u.at_report, x, u.average));
  end = {x, u};
}

void AircraftEstimator::take_smoothed(const std::vector<Vec>& estimates) {
  for (const Vec& x : estimates) {
    StepInputs u;
    if (!smoother_inputs_.empty()) {
      u = smoother_inputs_.front();
      smoother_inputs_.pop_front();
    }
    pair_smoothed(x, u, smoothed_end_, samples_);
  }
}

TwoStepSample smoothed_sample(const Vec& x, const Vec& u_at_x, const Vec& x_next, const Vec& u_over_step) {
  // The coefficient state at t_k is held over [t_k, t_k+1] by f and gives the accelerometer at
  // t_k in h: the smoothed value goes with the state and the applied input at t_k for the
  // forces, with the step's midpoint and average input for the moments (AERO.md, "Step 1's
  // smoother").
  TwoStepSample s = two_step_sample(x, u_at_x);
  s.x_moments = (0.5 * (x.head<kNumAircraftStates>() + x_next.head<kNumAircraftStates>())).eval();
  s.u_moments = aircraft::InputVector<double>(u_over_step);
  return s;
}

int AircraftEstimator::detect_changes(const StepReport& report, std::uint32_t mask, double t_s, double& run_start_s) {
  int axes = 0;
  if ((mask & sim::kSensorGyro) == 0) return axes;
  const std::vector<int> rows = measurement_row_indices(mask);
  static constexpr int kGyroRow[3] = {kRowGyroP, kRowGyroQ, kRowGyroR};
  for (int axis = 0; axis < 3; ++axis) {
    const auto at = std::find(rows.begin(), rows.end(), kGyroRow[axis]);
    if (at == rows.end()) continue;
    const auto row = static_cast<Eigen::Index>(at - rows.begin());
    if (row >= report.row_normalized_innovation.size()) continue;
    const double z = report.row_normalized_innovation(row);
    const auto a = static_cast<std::size_t>(axis);
    if (t_s < rest_until_s_[a]) continue;
    double& g = cusum_[a];
    if (g == 0.0) run_start_s_[a] = t_s;  // a run may begin here
    g = std::max(0.0, g + z * z - detector_.drift);
    if (g < detector_.threshold) continue;
    // The model changed on this axis.
    axes |= 1 << axis;
    run_start_s = std::min(run_start_s, run_start_s_[a]);
    g = 0.0;
    rest_until_s_[a] = t_s + detector_.hold_s;
    ++releases_[a];
  }
  return axes;
}

void AircraftEstimator::release(int axes) {
  static const std::vector<std::vector<int>> kControls = {
      {kClDeltaA, kClDeltaR}, {kCmDeltaE}, {kCnDeltaR, kCnDeltaA}};
  for (int axis = 0; axis < 3; ++axis) {
    if ((axes & (1 << axis)) == 0) continue;
    for (const int d : kControls[static_cast<std::size_t>(axis)]) {
      const int k = derivative_state(d);
      const double sigma = detector_.release_fraction * std::abs(filter_.x()(k)) + detector_.release_floor;
      Vec v = Vec::Zero(filter_.n());
      v(k) = sigma;
      filter_.add_covariance(v);
    }
  }
}

std::string AircraftEstimator::history_header() const {
  std::ostringstream h;
  h << "t_s";
  if (aero_)
    for (const auto& k : table2_keys()) h << "," << k << "," << k << "_sigma";
  if (aero_ && aero_->state_dim() > kAeroNumStates)
    for (const char* k : {"wind_n_mps", "wind_e_mps", "wind_d_mps"}) h << "," << k << "," << k << "_sigma";
  if (!aero_)
    for (const auto& k : coefficient_names()) h << "," << k << "," << k << "_sigma";
  h << ",nis,u_thrust_n,u_elevator_rad,u_aileron_rad,u_rudder_rad,u_flap_rad,p_radps,q_radps,r_radps\n";
  return h.str();
}

std::string AircraftEstimator::history_row(const AircraftStepResult& r) const {
  std::ostringstream row;
  const Vec& x = filter_.x();
  const Mat& S = filter_.S();
  row << r.time_s;
  for (Eigen::Index k = kNumAircraftStates; k < x.size(); ++k) row << "," << x(k) << "," << S.row(k).norm();
  row << "," << last_nis_;
  for (Eigen::Index c = 0; c < r.u.size(); ++c) row << "," << r.u(c);
  row << "," << x(aircraft::kP) << "," << x(aircraft::kQ) << "," << x(aircraft::kR);
  row << "\n";
  return row.str();
}

std::string AircraftEstimator::report() const {
  char line[200];
  std::string out;
  if (aero_) {
    out += "| derivative | SR-SPF | 2 sigma |\n|---|---|---|\n";
    const Mat P = filter_.covariance();
    for (int i = 0; i < kNumDerivatives; ++i) {
      const int k = derivative_state(i);
      std::snprintf(line, sizeof line, "| %s | %.4f | %.4f |\n", table2_keys()[static_cast<std::size_t>(i)].c_str(),
                    filter_.x()(k), 2.0 * std::sqrt(P(k, k)));
      out += line;
    }
  } else {
    // With the smoother, the estimates still in its window too, smoothed with what there is.
    std::vector<TwoStepSample> samples = samples_;
    if (smoother_) {
      const std::vector<Vec> rest = smoother_->window();
      SmoothedEnd end = smoothed_end_;
      for (std::size_t i = 0; i < rest.size() && i < smoother_inputs_.size(); ++i)
        pair_smoothed(rest[i], smoother_inputs_[i], end, samples);
    }
    const TwoStepFit fit = fit_derivatives(samples, cfg_.known);
    out += "| derivative | two-step | 2 SE |\n|---|---|---|\n";
    for (const auto& key : table2_keys()) {
      const auto v = fit.value.find(key);
      const auto se = fit.std_error.find(key);
      std::snprintf(line, sizeof line, "| %s | %.4f | %.4f |\n", key.c_str(),
                    v != fit.value.end() ? v->second : std::nan(""),
                    se != fit.std_error.end() ? 2.0 * se->second : std::nan(""));
      out += line;
    }
    out += "\n" + fit.message + " (" + std::to_string(fit.samples) + " samples)\n";
  }
  return out;
}

}  // namespace ocp::spf
