#include "sim/aircraft/aircraft_params.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ocp::aircraft {
namespace {

// Levenshtein distance, for the "did you mean" hint of an unknown key (keys are short).
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const std::size_t substitution = diagonal + (a[i - 1] == b[j - 1] ? 0 : 1);
      row[j] = std::min({above + 1, row[j - 1] + 1, substitution});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string describe_value(const char* key, double value, const char* expected) {
  std::ostringstream os;
  os << "aircraft parameter '" << key << "' = " << value << ": expected " << expected;
  return os.str();
}

}  // namespace

std::vector<ParamInfo> aircraft_param_info() {
  std::vector<ParamInfo> rows;
  AircraftParams defaults;
  for_each_param(defaults, [&](const char* key, const char* unit, const char* source, double v) {
    rows.push_back(ParamInfo{key, unit, source, v});
  });
  return rows;
}

std::map<std::string, double> to_map(const AircraftParams& params) {
  std::map<std::string, double> out;
  for_each_param(params, [&](const char* key, const char*, const char*, double v) {
    out[key] = v;
  });
  return out;
}

AircraftParams aircraft_params_from_map(const std::map<std::string, double>& values,
                                        const AircraftParams& base) {
  AircraftParams params = base;
  std::size_t applied = 0;
  for_each_param(params, [&](const char* key, const char*, const char*, double& member) {
    const auto it = values.find(key);
    if (it != values.end()) {
      member = it->second;
      ++applied;
    }
  });
  if (applied != values.size()) {
    // At least one key matched nothing: report the first (map order) with the closest known key.
    std::vector<std::string> known;
    for_each_param(params, [&](const char* key, const char*, const char*, double) {
      known.emplace_back(key);
    });
    for (const auto& [key, value] : values) {
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      const auto closest = std::min_element(
          known.begin(), known.end(), [&](const std::string& a, const std::string& b) {
            return edit_distance(key, a) < edit_distance(key, b);
          });
      std::ostringstream os;
      os << "unknown aircraft parameter '" << key << "'";
      if (closest != known.end() && edit_distance(key, *closest) <= 3) {
        os << "; did you mean '" << *closest << "'?";
      }
      os << " (known keys:";
      for (const auto& k : known) os << ' ' << k;
      os << ')';
      throw std::invalid_argument(os.str());
    }
  }
  validate_aircraft_params(params);
  return params;
}

void validate_aircraft_params(const AircraftParams& p) {
  for_each_param(p, [](const char* key, const char*, const char*, double v) {
    if (!std::isfinite(v)) throw std::invalid_argument(describe_value(key, v, "a finite number"));
  });
  const auto require_positive = [](const char* key, double v) {
    if (!(v > 0.0)) throw std::invalid_argument(describe_value(key, v, "a value > 0"));
  };
  const auto require_non_negative = [](const char* key, double v) {
    if (!(v >= 0.0)) throw std::invalid_argument(describe_value(key, v, "a value >= 0"));
  };
  require_positive("mass_kg", p.mass_kg);
  require_positive("Ixx_kgm2", p.ixx_kgm2);
  require_positive("Iyy_kgm2", p.iyy_kgm2);
  require_positive("Izz_kgm2", p.izz_kgm2);
  require_positive("wing_span_m", p.wing_span_m);
  require_positive("wing_area_m2", p.wing_area_m2);
  require_positive("mean_chord_m", p.mean_chord_m);
  require_non_negative("gravity_mps2", p.gravity_mps2);
  require_non_negative("air_density_sea_level_kgpm3", p.air_density_sea_level_kgpm3);
  require_non_negative("thrust_max_n", p.thrust_max_n);
  // The moment equations divide by Gamma = Ixx Izz - Ixz^2 (the determinant of the x-z block of
  // the inertia matrix); it must be positive for the inertia matrix to be positive definite.
  const double gamma = p.ixx_kgm2 * p.izz_kgm2 - p.ixz_kgm2 * p.ixz_kgm2;
  if (!(gamma > 0.0)) {
    throw std::invalid_argument(describe_value(
        "Ixz_kgm2", p.ixz_kgm2, "Ixx_kgm2 * Izz_kgm2 - Ixz_kgm2^2 > 0 (positive definite inertia)"));
  }
}

}  // namespace ocp::aircraft
