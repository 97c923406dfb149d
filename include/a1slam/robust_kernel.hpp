// robust_kernel.hpp — M-estimators that down-weight large errors, shared by registration and
// the pose graph. Errors enter as squared Mahalanobis norms s = eᵀ Ω e.
#pragma once

#include <cmath>
#include <string>

namespace a1slam {

/// dcs: Dynamic Covariance Scaling (Agarwal et al., ICRA 2013), the closed form of switchable
/// constraints: the information is scaled by min(1, 2Φ/(Φ + s))², Φ = width². Its cost is
/// bounded (3Φ), so a factor far off (a false loop closure) stops pulling altogether.
enum class RobustKernel { none, huber, cauchy, dcs };

std::string to_string(RobustKernel kernel);
/// "none", "huber", "cauchy" or "dcs"; throws std::invalid_argument otherwise.
RobustKernel robust_kernel_from_string(const std::string& name);

/// IRLS weight ρ'(s) at a squared error s; `width` is in units of √s. 1 without a kernel.
/// Inline: registration calls it for every point of every iteration.
inline double robust_weight(RobustKernel kernel, double width, double s) {
  switch (kernel) {
    case RobustKernel::huber: {
      const double e = std::sqrt(s);
      return e <= width ? 1.0 : width / e;
    }
    case RobustKernel::cauchy:
      return width * width / (width * width + s);  // one division: it sits in GICP's inner loop
    case RobustKernel::dcs: {
      const double phi = width * width;
      if (s <= phi) return 1.0;
      const double scale = 2.0 * phi / (phi + s);
      return scale * scale;
    }
    case RobustKernel::none:
      break;
  }
  return 1.0;
}
/// Robust cost ρ(s); s itself without a kernel.
double robust_cost(RobustKernel kernel, double width, double s);

}  // namespace a1slam
