// Joint-target correction for servo lag and friction (thesis 5.3.2, "simple hand-made solution"):
// where a joint lags its target by more than a threshold, raise the target further in the same
// direction. The thesis gives no formula; here the correction grows continuously from zero at the
// threshold (a dead band, so small tracking noise is never amplified), linearly with `gain`, and
// is bounded by `max_correction`:
//     e = target - measured,   c = gain * sign(e) * max(|e| - threshold, 0),   |c| <= max_correction
//     corrected = target + c
// The thesis also raises the servo speed; position servos here take angles only. Off by default in
// the walker; evaluated in the simulation (capstep_sim --servo-correction on).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

template <typename Scalar>
struct ServoCorrectionParams {
  Scalar threshold = Scalar(0.02);       ///< dead band of the tracking error [rad]
  Scalar gain = Scalar(0.5);             ///< correction per radian of error beyond it
  Scalar max_correction = Scalar(0.15);  ///< bound of the correction [rad]

  bool valid() const noexcept {
    return capstep::detail::all_finite(threshold, gain, max_correction) && threshold >= Scalar(0) &&
           gain >= Scalar(0) && max_correction >= Scalar(0);
  }
};

/// Result of correct_servo_targets().
template <typename Scalar, int N>
struct ServoCorrection {
  Eigen::Matrix<Scalar, N, 1> target;  ///< corrected joint targets [rad]
  Status status;  ///< ok; invalid_input (a NaN/Inf joint keeps its target uncorrected), invalid_parameter
};

/// The corrected targets for `target` given the `measured` joint angles [rad].
template <typename Scalar, int N>
[[nodiscard]] inline ServoCorrection<Scalar, N> correct_servo_targets(
    const ServoCorrectionParams<Scalar>& params, const Eigen::Matrix<Scalar, N, 1>& target,
    const Eigen::Matrix<Scalar, N, 1>& measured) noexcept {
  ServoCorrection<Scalar, N> out{target, Status::ok};
  if (!params.valid()) {
    out.status = Status::invalid_parameter;
    return out;
  }
  for (int i = 0; i < N; ++i) {
    const Scalar e = target[i] - measured[i];
    if (!std::isfinite(e)) {
      out.status = Status::invalid_input;
      if (!std::isfinite(target[i])) out.target[i] = std::isfinite(measured[i]) ? measured[i] : Scalar(0);
      continue;
    }
    const Scalar excess = std::abs(e) - params.threshold;
    if (!(excess > Scalar(0))) continue;
    const Scalar c = capstep::detail::clamp(params.gain * excess, Scalar(0), params.max_correction);
    out.target[i] += e > Scalar(0) ? c : -c;
  }
  return out;
}

using ServoCorrectionParamsf = ServoCorrectionParams<float>;
using ServoCorrectionParamsd = ServoCorrectionParams<double>;

}  // namespace gait
}  // namespace capstep
