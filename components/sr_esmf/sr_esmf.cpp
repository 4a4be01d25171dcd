#include "sr_esmf.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace ocp::esmf {

namespace {

[[noreturn]] void reject(const char* field, double value, const char* expected) {
  std::ostringstream s;
  s.precision(17);
  s << "SrEsmfOptions." << field << " = " << value << ": expected " << expected;
  throw std::invalid_argument(s.str());
}

void require_open_unit(const char* field, double value) {
  if (!(value > 0.0 && value < 1.0)) reject(field, value, "a value in (0, 1)");
}

}  // namespace

void validate_options(const SrEsmfOptions& o) {
  const int choice = static_cast<int>(o.parameter_choice);
  if (choice < 0 || choice > 2) {
    reject("parameter_choice", choice, "kTrace (0), kVolume (1) or kFixed (2)");
  }
  const int weighting = static_cast<int>(o.trace_weighting);
  if (weighting < 0 || weighting > 1) reject("trace_weighting", weighting, "kNone (0) or kRelative (1)");
  const int remainder = static_cast<int>(o.remainder_bound);
  if (remainder < 0 || remainder > 1) {
    reject("remainder_bound", remainder, "kEllipsoid (0) or kSegments (1)");
  }
  const int bound = static_cast<int>(o.box_bound);
  if (bound < 0 || bound > 1) reject("box_bound", bound, "kVolume (0) or kTrace (1)");
  require_open_unit("fixed_beta", o.fixed_beta);
  require_open_unit("fixed_rho", o.fixed_rho);
  require_open_unit("fixed_beta_q", o.fixed_beta_q);
  require_open_unit("fixed_beta_r", o.fixed_beta_r);
  if (!(o.inflation_factor > 1.0 && std::isfinite(o.inflation_factor))) {
    reject("inflation_factor", o.inflation_factor, "a finite factor > 1");
  }
  if (o.max_inflations < 0 || o.max_inflations > 1000) {
    reject("max_inflations", o.max_inflations, "0 to 1000");
  }
  if (!(o.inflation_delta_max > 0.0 && o.inflation_delta_max < 1.0)) {
    reject("inflation_delta_max", o.inflation_delta_max, "a value in (0, 1)");
  }
  for (Eigen::Index i = 0; i < o.state_weights.size(); ++i) {
    if (!(o.state_weights(i) > 0.0 && std::isfinite(o.state_weights(i)))) {
      reject("state_weights[i]", o.state_weights(i), "finite values > 0 (or none)");
    }
  }
  if (!(o.rounding_margin >= 0.0 && o.rounding_margin < 1e-3)) {
    reject("rounding_margin", o.rounding_margin, "0 <= rounding_margin < 1e-3");
  }
  if (o.search.grid_points < 3 || o.search.grid_points > 10000) {
    reject("search.grid_points", o.search.grid_points, "3 to 10000");
  }
  if (!(o.search.logit_span > 0.0 && o.search.logit_span <= 30.0)) {
    reject("search.logit_span", o.search.logit_span, "0 < logit_span <= 30");
  }
  if (!(o.search.tolerance > 0.0 && o.search.tolerance < 1.0)) {
    reject("search.tolerance", o.search.tolerance, "a value in (0, 1)");
  }
}

const char* to_string(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return "ok";
    case StatusCode::kNotInitialized: return "not initialized";
    case StatusCode::kNoRows: return "no measurement rows";
    case StatusCode::kDisjointInflated: return "sets disjoint, updated with inflated bounds";
    case StatusCode::kDisjointSkipped: return "sets disjoint, update skipped";
    case StatusCode::kRemainderNotFinite: return "remainder bound not finite";
    case StatusCode::kNumericalFailure: return "numerical failure";
    case StatusCode::kBadInput: return "bad input";
  }
  return "unknown";
}

namespace detail {

void remainder_half_widths(const RemainderBox& box, const VectorX& value, const MatrixX& jacobian,
                           const VectorX& s, const SrEsmfOptions& options, VectorX* half_widths,
                           VectorX* shift) {
  // The interval bound is rigorous for the real-valued remainder; the filter's own f(x_hat),
  // A and A (x - x_hat) are rounded doubles, off by a few ulps of |f| and of |A| |x - x_hat|.
  const VectorX margin =
      options.rounding_margin * (value.cwiseAbs() + jacobian.cwiseAbs() * s);
  if (options.center_remainder) {
    *shift = box.midpoint();
    *half_widths = box.radius() + margin + (*shift).cwiseAbs() * options.rounding_margin;
  } else {
    *shift = VectorX::Zero(box.lower.size());
    *half_widths = box.magnitude() + margin;
  }
  // sim/aircraft's OutwardRounding steps every bound one ulp outward, exact zeros included, so an
  // exactly linear component comes back as [-4.9e-324, 4.9e-324]. Subnormal widths are that
  // artefact (no state or measurement of this project is resolved at 1e-308): zero, so that a
  // linear component has no remainder term at all (Q_hat = Q, R_hat = R).
  for (Eigen::Index i = 0; i < half_widths->size(); ++i) {
    if ((*half_widths)(i) < std::numeric_limits<double>::min()) (*half_widths)(i) = 0.0;
    if (std::abs((*shift)(i)) < std::numeric_limits<double>::min()) (*shift)(i) = 0.0;
  }
}

}  // namespace detail

}  // namespace ocp::esmf
