// The walker's stride feedbacks (not in the thesis): what the feet really did, measured by FK at
// each support exchange, corrects what the controller is asked for.
//   - step length: the sagittal step falls short of the plan by a fraction (servo lag); the
//     fractions accumulate into a scale on V_x (WalkerParams::step_scale_gain);
//   - lateral stride: the same for the lateral progress of the last two steps, whose foot
//     separations cancel, against V_y integrated over them (WalkerParams::lateral_scale_gain);
//   - heading: the swing foot lands at the commanded heading (the integral of V_theta) instead of
//     V_theta times the step time from the support foot (WalkerParams::heading_feedback).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/capture_step/reference.hpp"
#include "capstep/curves.hpp"
#include "capstep/gait/command.hpp"
#include "capstep/gait/walker_params.hpp"
#include "capstep/scalar.hpp"

namespace capstep {
namespace gait {

template <typename Scalar>
class StrideFeedback {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  /// The controller's command: the filtered command scaled by the stride corrections.
  capture_step::Command<Scalar> command(const VelocityCommand<Scalar>& current) const noexcept {
    return {current.vx * (Scalar(1) + step_scale_), current.vy * (Scalar(1) + lateral_scale_)};
  }

  /// Walking starts with the support sole at world heading `support_heading` [rad].
  void start(Scalar support_heading) noexcept { heading_target_ = support_heading; }

  /// At a support exchange: `planned_step` is the step the controller planned (new support in the
  /// old support's frame), `measured_step` the one FK measured (valid: finite and measured).
  void exchange(const WalkerParams<Scalar>& p, const Vec2& planned_step, const Vec2& measured_step,
                bool measured_valid) noexcept {
    const Scalar cap = p.max_step_scale;
    // Sagittal only: the lateral step also carries the foot separation, set on purpose.
    const Scalar planned_x = planned_step.x();
    if (p.step_scale_gain > Scalar(0) && measured_valid && std::abs(planned_x) >= p.min_scaled_step) {
      const Scalar shortfall = (planned_x - measured_step.x()) / planned_x;
      step_scale_ = capstep::detail::clamp(step_scale_ + p.step_scale_gain * shortfall, -cap, cap);
    }
    if (p.lateral_scale_gain > Scalar(0) && measured_valid) {
      const Scalar commanded = lateral_commanded_ + lateral_commanded_previous_;
      const Scalar measured = measured_step.y() + lateral_measured_previous_;
      if (lateral_previous_valid_ && std::abs(commanded) >= p.min_scaled_step) {
        const Scalar shortfall = (commanded - measured) / commanded;
        lateral_scale_ = capstep::detail::clamp(lateral_scale_ + p.lateral_scale_gain * shortfall, -cap, cap);
      }
      lateral_measured_previous_ = measured_step.y();
      lateral_commanded_previous_ = lateral_commanded_;
      lateral_previous_valid_ = true;
    } else {
      lateral_previous_valid_ = false;
    }
    lateral_commanded_ = Scalar(0);
  }

  /// One stepping cycle of `dt` [s] under the filtered command `current`: integrates the commanded
  /// heading and lateral travel and returns the swing foot's landing yaw relative to the support
  /// foot [rad], |yaw| <= max_turn_per_step. `step_time` and `remaining_time` [s] are the current
  /// step's duration and what is left of it; `support_heading` the support sole's measured world
  /// heading (NaN: unknown, no heading feedback this cycle).
  Scalar advance(const WalkerParams<Scalar>& p, const VelocityCommand<Scalar>& current, Scalar dt,
                 Scalar step_time, Scalar remaining_time, Scalar support_heading) noexcept {
    heading_target_ += current.vyaw * dt;
    lateral_commanded_ += current.vy * dt;
    Scalar turn = current.vyaw * step_time;
    if (p.heading_feedback && std::isfinite(support_heading)) {
      const Scalar behind = capstep::detail::clamp(wrap_angle(heading_target_ - support_heading),
                                                   -p.max_turn_per_step, p.max_turn_per_step);
      heading_target_ = support_heading + behind;  // no wind-up while the feet cannot follow
      const Scalar ahead = remaining_time > Scalar(0) ? remaining_time : Scalar(0);
      turn = behind + current.vyaw * ahead;
    }
    return capstep::detail::clamp(turn, -p.max_turn_per_step, p.max_turn_per_step);
  }

  Scalar step_scale() const noexcept { return step_scale_; }          ///< V_x correction (1 + scale)
  Scalar lateral_scale() const noexcept { return lateral_scale_; }    ///< V_y correction (1 + scale)
  Scalar heading_target() const noexcept { return heading_target_; }  ///< commanded heading [rad]

  /// `a` wrapped into [-pi, pi).
  static Scalar wrap_angle(Scalar a) noexcept {
    const Scalar pi = curves::detail::pi<Scalar>;
    return a - Scalar(2) * pi * std::floor((a + pi) / (Scalar(2) * pi));
  }

 private:
  Scalar step_scale_ = Scalar(0);
  Scalar lateral_scale_ = Scalar(0);
  Scalar lateral_commanded_ = Scalar(0);           ///< V_y integrated since the last exchange [m]
  Scalar lateral_commanded_previous_ = Scalar(0);  ///< the same over the step before [m]
  Scalar lateral_measured_previous_ = Scalar(0);   ///< FK lateral step at the last exchange [m]
  bool lateral_previous_valid_ = false;
  Scalar heading_target_ = Scalar(0);  ///< commanded heading, integral of V_theta [rad]
};

}  // namespace gait
}  // namespace capstep
