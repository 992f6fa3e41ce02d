// The walker's stride feedbacks (not in the thesis): what the feet really did, measured by FK at
// each support exchange, corrects what the controller is asked for.
//   - stride velocity: the progress of the last two steps (whose foot separations cancel, and
//     the alternating sagittal offsets of a turn in place) against the filtered command
//     integrated over them, sagittal and lateral. Their difference over the stride's duration is
//     a velocity error [m/s]; a fraction of it per exchange (WalkerParams::stride_feedback_gain)
//     accumulates, per component, into a scale of the command while it asks for at least a tenth
//     of the gait's V^max, and into an offset added to it below that: servo lag and compliant,
//     pitching torsos make the same gait walk off the command in proportion to it, and drift
//     when walking in place. A scale learnt at one speed carries over to the next, and the drift
//     offset stays where it was learnt (walking in place), not in what a stop comes back to;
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

  /// The controller's command: the filtered command, scaled and offset by the stride correction.
  capture_step::Command<Scalar> command(const VelocityCommand<Scalar>& current) const noexcept {
    const Vec2 v = Vec2(current.vx, current.vy).cwiseProduct(Vec2::Ones() + scale_) + offset_;
    return {v.x(), v.y(), current.vyaw};
  }

  /// Walking starts with the support sole at world heading `support_heading` [rad].
  void start(Scalar support_heading) noexcept { heading_target_ = support_heading; }

  /// At a support exchange: the step just ended. With step_measure_delay 0 `measured_step` is
  /// the step FK measured (new support sole in the old one's frame; valid: finite and measured);
  /// otherwise the step waits for measure() that long after the exchange (a step still waiting at
  /// the next exchange counts as not measured).
  void exchange(const WalkerParams<Scalar>& p, const Vec2& measured_step, bool measured_valid) noexcept {
    if (pending_) close_step(p, pending_step_, Vec2::Zero(), false);
    const Step ended{commanded_, Vec2::Zero(), elapsed_};
    commanded_.setZero();
    elapsed_ = Scalar(0);
    pending_ = p.step_measure_delay > Scalar(0);
    if (pending_) {
      pending_step_ = ended;
    } else {
      close_step(p, ended, measured_step, measured_valid);
    }
  }

  /// Each cycle, the step FK measures now (as for exchange()): taken for the last step once
  /// step_measure_delay has passed since its exchange.
  void measure(const WalkerParams<Scalar>& p, const Vec2& measured_step, bool measured_valid) noexcept {
    if (!pending_ || elapsed_ < p.step_measure_delay - Scalar(1e-6)) return;
    pending_ = false;
    close_step(p, pending_step_, measured_step, measured_valid);
  }

  /// One stepping cycle of `dt` [s] under the filtered command `current`: integrates the commanded
  /// heading and travel and returns the swing foot's landing yaw relative to the support
  /// foot [rad], |yaw| <= max_turn_per_step. `step_time` and `remaining_time` [s] are the current
  /// step's duration and what is left of it; `support_heading` the support sole's measured world
  /// heading (NaN: unknown, no heading feedback this cycle).
  Scalar advance(const WalkerParams<Scalar>& p, const VelocityCommand<Scalar>& current, Scalar dt,
                 Scalar step_time, Scalar remaining_time, Scalar support_heading) noexcept {
    heading_target_ += current.vyaw * dt;
    commanded_ += Vec2(current.vx, current.vy) * dt;
    elapsed_ += dt;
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

  const Vec2& scale() const noexcept { return scale_; }               ///< (V_x, V_y) times 1 + scale
  const Vec2& offset() const noexcept { return offset_; }             ///< ... plus offset [m/s]
  Scalar heading_target() const noexcept { return heading_target_; }  ///< commanded heading [rad]

  /// `a` wrapped into [-pi, pi).
  static Scalar wrap_angle(Scalar a) noexcept {
    const Scalar pi = curves::detail::pi<Scalar>;
    return a - Scalar(2) * pi * std::floor((a + pi) / (Scalar(2) * pi));
  }

 private:
  struct Step {
    Vec2 commanded = Vec2::Zero();  ///< (V_x, V_y) integrated over the step [m]
    Vec2 measured = Vec2::Zero();   ///< FK step [m]
    Scalar time = Scalar(0);        ///< [s]
  };
  /// With the step before it (also measured) a measured step closes a stride: per component,
  /// stride_feedback_gain times the stride's velocity error, over the mean commanded speed, adds
  /// to the scale (|scale| <= stride_scale_limit) when that speed is at least a tenth of the
  /// gait's V^max, and adds to the offset (|offset| <= stride_offset_limit times V^max) below it.
  void close_step(const WalkerParams<Scalar>& p, const Step& step, const Vec2& measured_step,
                  bool measured_valid) noexcept {
    const Scalar duration = step.time + previous_.time;
    if (measured_valid && previous_valid_ && p.stride_feedback_gain > Scalar(0) && duration > Scalar(0)) {
      const Vec2 commanded = (step.commanded + previous_.commanded) / duration;  // mean speed [m/s]
      const Vec2 error = commanded - (measured_step + previous_.measured) / duration;
      const Vec2 v_max(p.limits.max_velocity_x, p.limits.max_velocity_y);
      for (int i = 0; i < 2; ++i) {
        const Scalar gain_step = p.stride_feedback_gain * error[i];
        if (std::abs(commanded[i]) >= Scalar(0.1) * v_max[i]) {
          scale_[i] = capstep::detail::clamp(scale_[i] + gain_step / commanded[i], -p.stride_scale_limit,
                                             p.stride_scale_limit);
        } else {
          const Scalar cap = p.stride_offset_limit * v_max[i];
          offset_[i] = capstep::detail::clamp(offset_[i] + gain_step, -cap, cap);
        }
      }
    }
    previous_valid_ = measured_valid;
    previous_ = {step.commanded, measured_step, step.time};
  }

  Vec2 scale_ = Vec2::Zero();
  Vec2 offset_ = Vec2::Zero();     ///< [m/s]
  Vec2 commanded_ = Vec2::Zero();  ///< (V_x, V_y) integrated since the last exchange [m]
  Scalar elapsed_ = Scalar(0);     ///< since the last exchange [s]
  Step previous_{};                ///< the step before, the first half of a stride
  bool previous_valid_ = false;
  Step pending_step_{};  ///< ended, waiting for its measurement (step_measure_delay)
  bool pending_ = false;
  Scalar heading_target_ = Scalar(0);  ///< commanded heading, integral of V_theta [rad]
};

}  // namespace gait
}  // namespace capstep
