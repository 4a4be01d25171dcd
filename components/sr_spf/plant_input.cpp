#include "plant_input.hpp"

#include "actuator_input.hpp"

#include <cmath>
#include <limits>

namespace ocp::spf {
namespace {
double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }
}  // namespace

PlantInputModel::PlantInputModel(const PlantInputParams& params)
    : params_(params), delay_ns_(static_cast<std::int64_t>(std::llround(1e9 * params.delay_s))) {
  for (std::size_t c = 0; c < rate_max_.size(); ++c)
    rate_max_[c] = params.rate_max[c] > 0.0 ? params.rate_max[c] : std::numeric_limits<double>::infinity();
}

void PlantInputModel::add_command(std::int64_t stamp_ns, const aircraft::InputVector<double>& u) {
  if (!u.allFinite()) return;
  if (!initialized_) {
    held_ = lag_state_ = u;
    initialized_ = true;
  }
  commands_.emplace_back(stamp_ns, u);
}

aircraft::InputVector<double> PlantInputModel::held_input(std::int64_t t0, std::int64_t t1) {
  aircraft::InputVector<double> u;
  const std::int64_t a = t0 - delay_ns_, b = t1 - delay_ns_;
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
  if (params_.fault_at_s >= 0.0 && seconds(t0) >= params_.fault_at_s) u(aircraft::kAileron) *= params_.fault_aileron_scale;
  return u;
}

}  // namespace ocp::spf
