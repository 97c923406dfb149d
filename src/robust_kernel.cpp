#include "a1slam/robust_kernel.hpp"

#include <cmath>
#include <stdexcept>

namespace a1slam {

std::string to_string(RobustKernel kernel) {
  switch (kernel) {
    case RobustKernel::none:
      return "none";
    case RobustKernel::huber:
      return "huber";
    case RobustKernel::cauchy:
      return "cauchy";
    case RobustKernel::dcs:
      return "dcs";
  }
  return "none";
}

RobustKernel robust_kernel_from_string(const std::string& name) {
  if (name == "none") return RobustKernel::none;
  if (name == "huber") return RobustKernel::huber;
  if (name == "cauchy") return RobustKernel::cauchy;
  if (name == "dcs") return RobustKernel::dcs;
  throw std::invalid_argument("unknown robust kernel '" + name + "' (none, huber, cauchy, dcs)");
}

double robust_cost(RobustKernel kernel, double width, double s) {
  switch (kernel) {
    case RobustKernel::huber: {
      const double e = std::sqrt(s);
      return e <= width ? s : 2.0 * width * e - width * width;
    }
    case RobustKernel::cauchy:
      return width * width * std::log1p(s / (width * width));
    case RobustKernel::dcs: {
      // The integral of the weight: continuous at Φ, approaching 3Φ.
      const double phi = width * width;
      return s <= phi ? s : 3.0 * phi - 4.0 * phi * phi / (phi + s);
    }
    case RobustKernel::none:
      break;
  }
  return s;
}

}  // namespace a1slam
