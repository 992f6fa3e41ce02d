// The walker's measured joint angles with per-joint validity: a servo that did not answer (its
// bit clear in the valid mask, or a NaN/Inf reading) is measured at its last valid reading for
// at most max_stale_time; beyond that it is reported as faulted, and the walker enters
// joint_fault (state_machine.hpp). One bounded hold per joint, no extrapolation: a held angle
// is where the servo last was, the safest guess for a position servo that holds its target.
#pragma once

#include <cmath>
#include <cstdint>

#include "capstep/gait/body_model.hpp"

namespace capstep {
namespace gait {

/// A valid mask with every joint's reading fresh (bit i: joint i).
inline constexpr std::uint32_t all_joints_valid = (std::uint32_t(1) << walker_joints) - 1;

/// Result of JointReadings::update(): bit i for joint i.
struct JointReadingsUpdate {
  std::uint32_t stale = 0;    ///< measured at its last valid reading this cycle
  std::uint32_t faulted = 0;  ///< missing beyond max_stale_time
};

template <typename Scalar>
class JointReadings {
 public:
  /// `initial`: the angles assumed until the first valid readings (e.g. the start pose).
  explicit JointReadings(const JointVector<Scalar>& initial = JointVector<Scalar>::Zero()) noexcept
      : readings_(initial) {}

  /// Takes this cycle's readings; `dt` [s] since the last update, `max_stale_time` [s] the hold's
  /// bound (NaN: none is held). Half a cycle of slack: a bound that is a whole number of cycles
  /// (0.05 s at 100 Hz: five) holds that many cycles in float and in double.
  JointReadingsUpdate update(const JointVector<Scalar>& measured, std::uint32_t valid, Scalar dt,
                             Scalar max_stale_time) noexcept {
    JointReadingsUpdate out;
    const Scalar step = std::isfinite(dt) && dt > Scalar(0) ? dt : Scalar(0);
    for (int i = 0; i < walker_joints; ++i) {
      const std::uint32_t bit = std::uint32_t(1) << i;
      if ((valid & bit) != 0 && std::isfinite(measured[i])) {
        readings_[i] = measured[i];
        stale_time_[i] = Scalar(0);
        continue;
      }
      stale_time_[i] += step;
      out.stale |= bit;
      if (!(stale_time_[i] - Scalar(0.5) * step <= max_stale_time)) out.faulted |= bit;
    }
    return out;
  }

  /// The last valid reading of each joint [rad] (the initial angles where none came yet).
  const JointVector<Scalar>& readings() const noexcept { return readings_; }

 private:
  JointVector<Scalar> readings_;
  JointVector<Scalar> stale_time_ = JointVector<Scalar>::Zero();  ///< [s] since each was read
};

using JointReadingsf = JointReadings<float>;
using JointReadingsd = JointReadings<double>;

}  // namespace gait
}  // namespace capstep
