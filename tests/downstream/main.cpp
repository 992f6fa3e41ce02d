// Built against the *installed* capstep with -fno-exceptions -fno-rtti -Werror.
#include <cstdio>

#include <capstep/capstep.hpp>

int main() {
  const auto C = capstep::lipm::pendulum_constant(0.25f);
  const auto next = capstep::lipm::propagate(C.C, capstep::lipm::PendulumStatef{0.02f, 0.1f}, 0.0f, 0.01f);
  std::printf("capstep downstream: C = %.4f 1/s, x(0.01 s) = %.5f m (%s)\n", double(C.C),
              double(next.state.position), capstep::to_string(next.status));
  return next.status == capstep::Status::ok ? 0 : 1;
}
