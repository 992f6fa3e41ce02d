// Built against the *installed* capstep with -fno-exceptions -fno-rtti -Werror, the walker
// declared extern (CAPSTEP_EXTERN_TEMPLATES) and compiled once in walker_instances.cpp.
#include <cstdio>

#include <capstep/capstep.hpp>
#include <capstep/gait/darwin_op.hpp>

int main() {
  const auto C = capstep::lipm::pendulum_constant(0.25f);
  const auto next = capstep::lipm::propagate(C.C, capstep::lipm::PendulumStatef{0.02f, 0.1f}, 0.0f, 0.01f);
  std::printf("capstep downstream: C = %.4f 1/s, x(0.01 s) = %.5f m (%s)\n", double(C.C),
              double(next.state.position), capstep::to_string(next.status));

  // The walker from a description, 3 s walking in place on perfect servos.
  namespace gait = capstep::gait;
  const auto description = gait::darwin_op_description<double>();
  const gait::DerivedWalkerParams<double> derived = gait::derive_walker_params(description);
  gait::Walkerd walker(gait::make_body_model(description), derived.params);
  gait::WalkerInput<double> in;
  in.walk_in_place = true;
  int steps = 0;
  capstep::Status worst = derived.status;
  for (int k = 0; k < 300; ++k) {
    const gait::WalkerOutput<double> out = walker.update(in);
    in.joint_position = out.joint_target;
    steps += out.exchanged ? 1 : 0;
    if (out.status != capstep::Status::ok) worst = out.status;
  }
  std::printf("capstep downstream: walker %d steps in 3 s (%s)\n", steps, capstep::to_string(worst));
  return next.status == capstep::Status::ok && worst == capstep::Status::ok && steps >= 3 ? 0 : 1;
}
