// settings_check.hpp — the checks every settings struct's validation is made of, so that each
// bad field is reported the same way ("loop.sigma_xy must be > 0"). Internal to the core.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

namespace a1slam::settings_check {

/// Throws std::invalid_argument("<field> <rule>") unless `ok`.
inline void require(bool ok, const char* field, const char* rule) {
  if (!ok) throw std::invalid_argument(std::string(field) + " " + rule);
}
inline bool positive(double x) { return std::isfinite(x) && x > 0.0; }
inline bool non_negative(double x) { return std::isfinite(x) && x >= 0.0; }
inline bool unit_interval(double x) { return x >= 0.0 && x <= 1.0; }  ///< 0..1, NaN excluded

}  // namespace a1slam::settings_check
