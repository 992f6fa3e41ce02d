// The swing leg's joint targets at the servos' speed (not in the thesis). A position servo moves
// at most at its no-load speed; asked for more, each joint of a leg lags by how far its own target
// ran ahead, so the leg leaves the path its IK planned. In the swing's lift the knee travels about
// twice as far as the hip pitch: at the limit the hip gets there first, the foot goes forward and
// stays low, and a backward step lands short (DARwIn-OP-class servos, 5.8 rad/s, fell walking
// backward at 0.15 m/s; docs/simulation.md). Here the swing leg's targets move toward the IK's
// at most at `max_speed`, its six joints scaled by one factor, so they stay on the straight
// joint-space line to the IK's targets and the servos can follow what they are sent. The support
// leg's targets pass as they are: it holds the torso on the planned pendulum, and scaled by its
// fastest joint (its targets jump a little at each exchange) the whole leg would lag (measured:
// maker_convention then falls walking at 0.2 m/s).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/gait/body_model.hpp"
#include "capstep/side.hpp"

namespace capstep {
namespace gait {

template <typename Scalar>
class JointSpeedLimit {
 public:
  /// Starts at `targets` (the pose the servos hold now; a non-finite entry starts at 0).
  explicit JointSpeedLimit(const JointVector<Scalar>& targets = JointVector<Scalar>::Zero()) noexcept {
    reset(targets);
  }

  void reset(const JointVector<Scalar>& targets) noexcept {
    limited_ = targets.array().isFinite().select(targets, Scalar(0));
  }

  /// One cycle of `dt` [s] toward `targets` [rad]. The `swing` leg moves by the step to its
  /// targets scaled so that none of its joints moves faster than `max_speed` [rad/s]; the other
  /// leg takes its targets. `max_speed` 0, negative or not finite:
  /// no limit. A joint whose target is not finite keeps its last target and leaves the others'
  /// scale alone; `dt` 0 or not finite does not move the swing leg.
  const JointVector<Scalar>& update(const JointVector<Scalar>& targets, Scalar max_speed, Scalar dt,
                                    Side swing) noexcept {
    const bool limited = std::isfinite(max_speed) && max_speed > Scalar(0);
    const Scalar step = std::isfinite(dt) && dt > Scalar(0) ? dt : Scalar(0);
    for (int leg = 0; leg < 2; ++leg) {
      Eigen::Matrix<Scalar, 6, 1> delta =
          targets.template segment<6>(6 * leg) - limited_.template segment<6>(6 * leg);
      bool moves[6];  // toward a finite target (what was sent is always finite)
      for (int k = 0; k < 6; ++k) {
        moves[k] = std::isfinite(delta[k]);
        if (!moves[k]) delta[k] = Scalar(0);
      }
      Scalar scale = Scalar(1);
      if (limited && leg == index(swing)) {
        const Scalar largest = delta.cwiseAbs().maxCoeff();
        const Scalar allowed = max_speed * step;
        if (largest > allowed) scale = allowed / largest;
      }
      for (int k = 0; k < 6; ++k) {
        Scalar& sent = limited_[6 * leg + k];
        if (scale < Scalar(1)) {
          sent += scale * delta[k];
        } else if (moves[k]) {
          sent = targets[6 * leg + k];  // exactly the IK's target, not sent + (target - sent)
        }
      }
    }
    return limited_;
  }

  const JointVector<Scalar>& targets() const noexcept { return limited_; }  ///< the last sent [rad]

 private:
  JointVector<Scalar> limited_;
};

}  // namespace gait
}  // namespace capstep
