// robust_kernel.hpp — M-estimators that down-weight large errors, shared by registration and
// the pose graph. Errors enter as squared Mahalanobis norms s = eᵀ Ω e.
#pragma once

#include <string>

namespace a1slam {

enum class RobustKernel { none, huber, cauchy };

std::string to_string(RobustKernel kernel);
/// "none", "huber" or "cauchy"; throws std::invalid_argument otherwise.
RobustKernel robust_kernel_from_string(const std::string& name);

/// IRLS weight ρ'(s) at a squared error s; `width` is in units of √s. 1 without a kernel.
double robust_weight(RobustKernel kernel, double width, double s);
/// Robust cost ρ(s); s itself without a kernel.
double robust_cost(RobustKernel kernel, double width, double s);

}  // namespace a1slam
