#include "plant_input.hpp"

#include "actuator_input.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ocp::spf {
namespace {
double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }
}  // namespace

PlantInputModel::PlantInputModel(const PlantInputParams& params)
    : params_(params),
      delay_ns_(static_cast<std::int64_t>(std::llround(1e9 * params.delay_s))),
      step_ns_(static_cast<std::int64_t>(std::llround(1e9 * params.plant_step_s))) {
  for (std::size_t c = 0; c < rate_max_.size(); ++c)
    rate_max_[c] = params.rate_max[c] > 0.0 ? params.rate_max[c] : std::numeric_limits<double>::infinity();
}

void PlantInputModel::add_command(std::int64_t stamp_ns, const aircraft::InputVector<double>& u) {
  if (!u.allFinite()) return;
  if (!initialized_) {
    held_ = lag_state_ = step_u_ = u;
    initialized_ = true;
  }
  commands_.emplace_back(stamp_ns, u);
}

aircraft::InputVector<double> PlantInputModel::held_input(std::int64_t t0, std::int64_t t1) {
  const std::int64_t a = t0 - delay_ns_, b = t1 - delay_ns_;
  pieces_.resize(aircraft::kNumInputs, 0);
  aircraft::InputVector<double> u = step_ns_ > 0 ? plant_step_average(a, b) : continuous_average(a, b);
  if (params_.fault_at_s >= 0.0 && seconds(t0) >= params_.fault_at_s) {
    u(aircraft::kAileron) *= params_.fault_aileron_scale;
    pieces_.row(aircraft::kAileron) *= params_.fault_aileron_scale;
  }
  return u;
}

aircraft::InputVector<double> PlantInputModel::continuous_average(std::int64_t a, std::int64_t b) {
  aircraft::InputVector<double> u;
  for (int c = 0; c < aircraft::kNumInputs; ++c) {
    const double tau = params_.lag_s[static_cast<std::size_t>(c)];
    const double rate_max = rate_max_[static_cast<std::size_t>(c)];
    double y = lag_state_(c);
    double current = held_(c);
    double sum = 0.0;
    std::size_t i = 0;
    std::int64_t from = a;
    while (from < b) {
      while (i < commands_.size() && commands_[i].first <= from) current = commands_[i++].second(c);
      std::int64_t until = b;
      if (i < commands_.size() && commands_[i].first < until) until = commands_[i].first;
      const ActuatorPiece piece = advance_actuator(y, current, seconds(until - from), tau, rate_max);
      sum += piece.integral;
      y = piece.end;
      from = until;
    }
    u(c) = b > a ? sum / seconds(b - a) : y;
    lag_state_(c) = y;
  }
  // Consume the commands in force before b: the next interval starts there.
  while (!commands_.empty() && commands_.front().first <= b) {
    held_ = commands_.front().second;
    commands_.pop_front();
  }
  return u;
}

void PlantInputModel::advance_plant_step() {
  // The plant's step at t_j takes the newest command stamped strictly before t_j.
  const std::int64_t t_j = next_step_ * step_ns_;
  while (!commands_.empty() && commands_.front().first < t_j) {
    held_ = commands_.front().second;
    commands_.pop_front();
  }
  const double h = seconds(step_ns_);
  for (int c = 0; c < aircraft::kNumInputs; ++c) {
    const double tau = params_.lag_s[static_cast<std::size_t>(c)];
    const double fraction = tau > 0.0 ? -std::expm1(-h / tau) : 1.0;
    const double max_change = rate_max_[static_cast<std::size_t>(c)] * h;  // inf for none
    lag_state_(c) += std::clamp((held_(c) - lag_state_(c)) * fraction, -max_change, max_change);
  }
  step_u_ = lag_state_;  // the step's end output, held over the step
  ++next_step_;
}

aircraft::InputVector<double> PlantInputModel::plant_step_average(std::int64_t a, std::int64_t b) {
  if (!(b > a)) return step_u_;
  // Steps are taken in order: the first call starts the grid at the step holding a.
  if (next_step_ == 0) next_step_ = a >= 0 ? a / step_ns_ : 0;
  const bool on_grid = a % step_ns_ == 0 && b % step_ns_ == 0 && a >= 0;
  if (on_grid) pieces_.resize(aircraft::kNumInputs, static_cast<Eigen::Index>((b - a) / step_ns_));
  aircraft::InputVector<double> sum = aircraft::InputVector<double>::Zero();
  std::int64_t from = a;
  Eigen::Index piece = 0;
  while (from < b) {
    // The step holding `from`: steps already taken are not taken again (their input is kept).
    while (next_step_ * step_ns_ <= from) advance_plant_step();
    const std::int64_t until = std::min(b, next_step_ * step_ns_);
    sum += step_u_ * seconds(until - from);
    if (on_grid) pieces_.col(piece++) = step_u_;
    from = until;
  }
  return sum / seconds(b - a);
}

}  // namespace ocp::spf
