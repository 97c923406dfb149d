// plot_ticks.hpp — the axis ticks shared by the PNG plots and the report's SVG plots.
#pragma once

#include <cmath>

namespace a1slam::io {

/// A "nice" tick spacing for a span: 1, 2 or 5 times a power of ten, about 5 ticks.
inline double tick_step(double span) {
  const double raw = span / 5.0;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (raw <= m * p) return m * p;
  }
  return 10.0 * p;
}

}  // namespace a1slam::io
