// 01: the README's first snippet. A DARwIn-OP-class pendulum (CoM height 0.25 m) leaves its
// apex; when does it reach the support-exchange location, and how fast is it then?
#include <cstdio>

#include <capstep/capstep.hpp>

int main() {
  // --8<-- [readme-snippet]
  using namespace capstep;
  const auto C = lipm::pendulum_constant(0.25);  // C = sqrt(g/h) [1/s]
  const lipm::PendulumStated apex{0.02, 0.0};    // 2 cm from the ZMP, at rest
  const auto when =
      lipm::earliest_crossing(lipm::time_to_position(C.C, apex, 0.0, 0.037),  // reach 3.7 cm ...
                              lipm::CrossingDirection::velocity_positive);    // ... moving outward
  const auto later = lipm::propagate(C.C, apex, 0.0, when.crossing.time);
  std::printf("t = %.4f s, x = %.4f m, v = %.4f m/s (%s)\n", when.crossing.time, later.state.position,
              later.state.velocity, to_string(when.status));
  // --8<-- [readme-snippet]
  return when.status == Status::ok ? 0 : 1;
}
