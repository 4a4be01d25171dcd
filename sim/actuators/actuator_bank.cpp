#include "sim/actuators/actuator_bank.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ocp::sim {
namespace {

constexpr const char* kNames[kNumActuators] = {"thrust", "elevator", "aileron", "rudder", "flap"};

[[noreturn]] void fail(const std::string& field, double value, const char* expected) {
  std::ostringstream os;
  os << "actuator parameter '" << field << "' = " << value << ": expected " << expected;
  throw std::invalid_argument(os.str());
}

// Why a failure cannot be applied to a channel: the offending field and what was expected, or
// nullptr when it is valid.
struct FailureProblem {
  const char* field = nullptr;
  double value = 0.0;
  const char* expected = nullptr;
};

FailureProblem check_failure(const Failure& f, const ActuatorChannelParams& c) {
  const auto within_limits = [&](double v) {
    return std::isfinite(v) && v >= c.position_min && v <= c.position_max;
  };
  switch (f.mode) {
    case FailureMode::kNone:
      return {};
    case FailureMode::kEffectiveness:
      if (!(f.effectiveness >= 0.0 && f.effectiveness <= 1.0)) {
        return {"effectiveness", f.effectiveness, "a value in [0, 1]"};
      }
      return {};
    case FailureMode::kStuck:
      if (!f.at_current_position && !within_limits(f.position)) {
        return {"position", f.position, "a position within the channel's limits"};
      }
      return {};
    case FailureMode::kFloating:
      if (!within_limits(f.position)) {
        return {"position", f.position, "a float position within the channel's limits"};
      }
      if (!(std::isfinite(f.time_constant_s) && f.time_constant_s >= 0.0)) {
        return {"time_constant_s", f.time_constant_s, "a finite value >= 0"};
      }
      return {};
  }
  return {"mode", static_cast<double>(f.mode), "a FailureMode"};
}

}  // namespace

const char* actuator_name(int channel) {
  return channel >= 0 && channel < kNumActuators ? kNames[channel] : "?";
}

const char* to_string(FailureMode mode) {
  switch (mode) {
    case FailureMode::kNone:
      return "none";
    case FailureMode::kEffectiveness:
      return "effectiveness";
    case FailureMode::kStuck:
      return "stuck";
    case FailureMode::kFloating:
      return "floating";
  }
  return "?";
}

std::array<ActuatorChannelParams, kNumActuators> ActuatorParams::default_channels() {
  using ocp::aircraft::kAileron;
  using ocp::aircraft::kElevator;
  using ocp::aircraft::kFlap;
  using ocp::aircraft::kRudder;
  using ocp::aircraft::kThrust;
  std::array<ActuatorChannelParams, kNumActuators> c{};
  c[kThrust] = {0.0, 30.0, 40.0, 0.25};
  c[kElevator] = {-0.35, 0.35, 3.5, 0.02};
  c[kAileron] = {-0.35, 0.35, 3.5, 0.02};
  c[kRudder] = {-0.35, 0.35, 3.5, 0.02};
  c[kFlap] = {0.0, 0.35, 0.5, 0.0};
  return c;
}

void validate_actuator_params(const ActuatorParams& params) {
  for (int i = 0; i < kNumActuators; ++i) {
    const ActuatorChannelParams& c = params.channels[i];
    const std::string name = kNames[i];
    if (!std::isfinite(c.position_min)) fail(name + ".position_min", c.position_min, "finite");
    if (!std::isfinite(c.position_max)) fail(name + ".position_max", c.position_max, "finite");
    if (!(c.position_min <= c.position_max)) {
      fail(name + ".position_min", c.position_min, "<= position_max");
    }
    if (!(c.rate_max_per_s > 0.0)) {
      fail(name + ".rate_max_per_s", c.rate_max_per_s, "a value > 0 (infinity for no limit)");
    }
    if (!(std::isfinite(c.lag_time_constant_s) && c.lag_time_constant_s >= 0.0)) {
      fail(name + ".lag_time_constant_s", c.lag_time_constant_s, "a finite value >= 0 (0: none)");
    }
  }
}

ActuatorBank::ActuatorBank(const ActuatorParams& params, std::vector<ScheduledFailure> schedule,
                           const ActuatorVector& initial_position)
    : params_(params), schedule_(std::move(schedule)) {
  validate_actuator_params(params_);
  for (std::size_t k = 0; k < schedule_.size(); ++k) {
    const ScheduledFailure& s = schedule_[k];
    const std::string prefix = "schedule[" + std::to_string(k) + "].";
    if (!std::isfinite(s.time_s)) fail(prefix + "time_s", s.time_s, "a finite time");
    if (s.channel < 0 || s.channel >= kNumActuators) {
      fail(prefix + "channel", s.channel, "0..4 (thrust, elevator, aileron, rudder, flap)");
    }
    const FailureProblem problem = check_failure(s.failure, params_.channels[s.channel]);
    if (problem.field != nullptr) {
      fail(prefix + "failure." + problem.field, problem.value, problem.expected);
    }
  }
  std::stable_sort(schedule_.begin(), schedule_.end(),
                   [](const ScheduledFailure& a, const ScheduledFailure& b) {
                     return a.time_s < b.time_s;
                   });
  reset(initial_position);
}

void ActuatorBank::reset(const ActuatorVector& position) {
  for (int i = 0; i < kNumActuators; ++i) {
    const ActuatorChannelParams& c = params_.channels[i];
    const double p = std::isfinite(position(i)) ? position(i) : 0.0;
    position_(i) = std::clamp(p, c.position_min, c.position_max);
  }
  last_command_ = position_;
  update_outputs();
}

bool ActuatorBank::inject(int channel, const Failure& failure) {
  if (channel < 0 || channel >= kNumActuators) return false;
  if (check_failure(failure, params_.channels[channel]).field != nullptr) return false;
  apply(channel, failure, time_s_);
  return true;
}

bool ActuatorBank::clear(int channel) { return inject(channel, Failure::none()); }

void ActuatorBank::apply(int channel, const Failure& failure, double since_s) {
  FailureState state{failure, since_s};
  if (failure.mode == FailureMode::kStuck) {
    if (failure.at_current_position) state.failure.position = position_(channel);
    position_(channel) = state.failure.position;  // a jam at a given angle takes it at once
  }
  failures_[channel] = state;
  update_outputs();
}

void ActuatorBank::update_outputs() {
  for (int i = 0; i < kNumActuators; ++i) {
    const Failure& f = failures_[i].failure;
    output_(i) = f.mode == FailureMode::kEffectiveness ? f.effectiveness * position_(i)
                                                       : position_(i);
  }
}

ActuatorVector ActuatorBank::step(double t_s, double dt_s, const ActuatorVector& command) {
  if (!(std::isfinite(t_s) && std::isfinite(dt_s) && dt_s > 0.0)) {
    ++invalid_input_count_;
    return output_;
  }
  // Scheduled failures first (1 ns tolerance: t accumulated from dt may fall just short).
  while (next_scheduled_ < schedule_.size() &&
         schedule_[next_scheduled_].time_s <= t_s + 1e-9) {
    const ScheduledFailure& s = schedule_[next_scheduled_++];
    apply(s.channel, s.failure, s.time_s);
  }

  bool bad_command = false;
  for (int i = 0; i < kNumActuators; ++i) {
    if (std::isfinite(command(i))) {
      last_command_(i) = command(i);
    } else {
      bad_command = true;  // keep the last valid command on this channel
    }
    const ActuatorChannelParams& c = params_.channels[i];
    const Failure& f = failures_[i].failure;
    double p = position_(i);
    switch (f.mode) {
      case FailureMode::kNone:
      case FailureMode::kEffectiveness: {
        const double target = std::clamp(last_command_(i), c.position_min, c.position_max);
        // Exact step of tau dp/dt = c - p with c held: the fraction -expm1(-dt / tau).
        const double fraction =
            c.lag_time_constant_s > 0.0 ? -std::expm1(-dt_s / c.lag_time_constant_s) : 1.0;
        const double max_change = c.rate_max_per_s * dt_s;  // inf when unlimited
        const double change = std::clamp((target - p) * fraction, -max_change, max_change);
        p = p + change;
        break;
      }
      case FailureMode::kStuck:
        p = f.position;
        break;
      case FailureMode::kFloating:
        p = f.time_constant_s > 0.0
                ? f.position + (p - f.position) * std::exp(-dt_s / f.time_constant_s)
                : f.position;
        break;
    }
    position_(i) = std::clamp(p, c.position_min, c.position_max);
  }
  if (bad_command) ++invalid_input_count_;
  time_s_ = t_s + dt_s;
  update_outputs();
  return output_;
}

}  // namespace ocp::sim
