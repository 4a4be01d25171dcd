// The failure estimation's measures (settling_evaluator.hpp).
#include "settling_evaluator.hpp"

#include <cmath>
#include <limits>

namespace ocp::eval {

SettlingEvaluator::SettlingEvaluator(SettlingEvaluatorParams params) : p_(params) {}

void SettlingEvaluator::add_command(TimeNs stamp, double channel_rad) {
  const double t = to_seconds(stamp);
  if (activity_s_ < 0.0 && t > p_.failure_at_s && std::abs(channel_rad) >= p_.activity_rad) activity_s_ = t;
}

void SettlingEvaluator::add_estimate(TimeNs stamp, double value) {
  value_end_ = value;
  have_value_ = true;
  const double t = to_seconds(stamp);
  if (activity_s_ < 0.0 || t < activity_s_ + p_.settle_s) return;
  const double e = std::abs(value - p_.expected) / std::abs(p_.expected);
  if (after_ == 0) error_at_settle_ = e;
  ++after_;
  in_band_ += e <= p_.band;
}

std::vector<std::pair<std::string, double>> SettlingEvaluator::list() const {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const bool settled = after_ > 0;
  return {{"activity_s", activity_s_ >= 0.0 ? activity_s_ : kNaN},
          {"settle_at_s", activity_s_ >= 0.0 ? activity_s_ + p_.settle_s : kNaN},
          {"error_at_settle", settled ? error_at_settle_ : kNaN},
          {"in_band_at_settle", settled ? (error_at_settle_ <= p_.band ? 1.0 : 0.0) : kNaN},
          {"estimates_after", static_cast<double>(after_)},
          {"fraction_in_band", settled ? static_cast<double>(in_band_) / static_cast<double>(after_) : kNaN},
          {"value_end", have_value_ ? value_end_ : kNaN},
          {"expected", p_.expected}};
}

}  // namespace ocp::eval
