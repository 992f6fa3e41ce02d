// The full control cycle a biped runs every tick (100 Hz): the capture-step controller update
// (observer + balance + step bookkeeping), motion generation (the swing foot along the thesis'
// curves, both soles placed in the hip frame) and the closed-form IK of both legs.
//
// The benchmark's own minimal composition of the library calls (the reference walker's full
// cycle is walker_cycle.hpp), with the default gait limits and the default DARwIn-OP-class leg:
//   hip frame   = above the CoM estimate at `hip_height`, level, no turning (yaw 0);
//   support sole at the support-frame origin, swing sole from its lift-off point to the
//   footstep S: x by curves::sagittal (exchange slope 2), y by curves::quintic, height by
//   curves::push_lift (depth 0.2) scaled by `lift_height`; at a support exchange the old support
//   foot (at -S of that exchange in the new frame) becomes the swing foot.
// Inputs: the controller's (capture_step.hpp) plus the swing foot's lift-off point (x, y) [m].
// Outputs: left then right leg joint angles [rad] (hip yaw .. ankle roll), the controller's
// phase, then statuses of the controller and both IKs, and the support side.
// Tolerance: the controller's outputs carry ~1e-6 m of float rounding where well-conditioned
// (capture_step.hpp), the curves ~1e-6 of phase; over the leg's ~0.1 m lever arms and the IK's
// own rounding (leg_ik.hpp) that is ~1e-5 rad: joint angles 1e-4 rad, phase 1e-5.
#pragma once

#include <capstep/capture_step/controller.hpp>
#include <capstep/curves.hpp>
#include <capstep/kinematics/transform.hpp>
#include <capstep/leg/leg_ik.hpp>

#include "capture_step.hpp"
#include "case_support.hpp"

namespace capstep_fw {

struct FullCycle {
  static constexpr const char* name = "composed_cycle";
  static constexpr int inputs = 12;
  static constexpr int outputs = 17;
  static constexpr int cases = 128;
  static constexpr Tolerance angle{1e-4f, 0.0f};
  static constexpr Tolerance tolerance[outputs] = {angle,         angle, angle, angle, angle, angle,
                                                   angle,         angle, angle, angle, angle, angle,
                                                   {1e-5f, 0.0f}, exact, exact, exact, exact};

  template <typename S>
  struct State {
    capstep::capture_step::Controller<S> controller{capstep::capture_step::make_params<S>()};
    capstep::leg::LegParameters<S> leg{};
    Eigen::Matrix<S, 2, 1> swing_start = Eigen::Matrix<S, 2, 1>::Zero();  ///< lift-off [m]
  };

  template <typename S>
  static void prepare(const S* in, State<S>& state) noexcept {
    detail::reset_controller(state.controller, in);
    state.swing_start = Eigen::Matrix<S, 2, 1>(in[10], in[11]);
  }

  template <typename S>
  static void run(State<S>& state, const S* in, S* out) noexcept {
    namespace cs = capstep::capture_step;
    namespace kin = capstep::kinematics;
    using capstep::leg::Side;
    using V2 = Eigen::Matrix<S, 2, 1>;
    using V3 = kin::Vector3<S>;
    const S hip_height = S(0.18);   // [m] hip centre above the support sole
    const S lift_height = S(0.03);  // [m] swing foot apex

    // 1. Controller (observer, balance, support exchange).
    cs::Measurement<S> m;
    m.com_position = V2(in[8], in[9]);
    const cs::ControllerOutput<S> o = state.controller.update(S(0.01), m, cs::Command<S>{in[0], in[1]});
    if (o.exchanged) state.swing_start = -o.last_step;

    // 2. Motion generation: the swing sole along the curves, both soles in the hip frame.
    const S phase = o.phase;
    const S along = capstep::curves::sagittal(phase, S(2)).value;
    const S across = capstep::curves::quintic(phase).value;
    const S up = capstep::curves::push_lift(phase, S(0.2)).value;
    const V2 swing = state.swing_start + (o.footstep - state.swing_start).cwiseProduct(V2(along, across));
    const V3 hip_in_support(o.com_estimate.position.x(), o.com_estimate.position.y(), hip_height);
    const kin::Transform<S> support_in_hip = kin::translation<S>(-hip_in_support);
    const kin::Transform<S> swing_in_hip =
        kin::translation<S>(V3(swing.x(), swing.y(), lift_height * up) - hip_in_support);

    // 3. Both legs' IK.
    const bool left_swings = o.support == capstep::Side::right;
    const auto left =
        capstep::leg::leg_ik(state.leg, Side::left, left_swings ? swing_in_hip : support_in_hip);
    const auto right =
        capstep::leg::leg_ik(state.leg, Side::right, left_swings ? support_in_hip : swing_in_hip);
    for (int k = 0; k < 6; ++k) {
      out[k] = left.q(k);
      out[6 + k] = right.q(k);
    }
    out[12] = phase;
    out[13] = code<S>(o.status);
    out[14] = code<S>(left.status);
    out[15] = code<S>(right.status);
    out[16] = capstep::swing_sign<S>(o.support);
  }

  static bool draw(Rng& rng, double* in) noexcept {
    if (!CaptureController::draw(rng, in)) return false;
    // Lift-off: where the previous support foot was, -S of the previous step: on the swing side.
    const double side = in[2];
    in[10] = rng.uniform(-0.1, 0.1);
    in[11] = side * rng.uniform(0.05, 0.12);
    return true;
  }
};

}  // namespace capstep_fw
