// Curve evaluation (thesis 4.4-4.6): the four swing curves a walker samples every tick for one
// foot, each with value, first and second phase derivative: capstep::curves::sagittal (exchange
// slope r), lateral, lift, and push_lift (push depth, warp). Inputs phase (drawn slightly beyond
// [0, 1] to cover the clamp), r, depth, warp; outputs 4 x (value, d/dp, d2/dp2, status).
// Tolerance: the arguments reach 1.7 pi, so sin/cos in float are off by ~1e-7 absolute; values
// (<= 1) get 1e-6, first derivatives (<= 2 pi^2) 1e-5, second (<= ~300) 1e-4, each + 1e-5 rel.
#pragma once

#include <capstep/curves.hpp>

#include "case_support.hpp"

namespace capstep_fw {

struct Curves {
  static constexpr const char* name = "curves";
  static constexpr int inputs = 4;
  static constexpr int outputs = 16;
  static constexpr int cases = 128;
  static constexpr Tolerance v{1e-6f, 1e-5f}, d1{1e-5f, 1e-5f}, d2{1e-4f, 1e-5f};
  static constexpr Tolerance tolerance[outputs] = {v, d1, d2, exact, v, d1, d2, exact,
                                                   v, d1, d2, exact, v, d1, d2, exact};

  template <typename S>
  static void write(const capstep::curves::CurveSample<S>& c, S* out) noexcept {
    out[0] = c.value;
    out[1] = c.first_derivative;
    out[2] = c.second_derivative;
    out[3] = code<S>(c.status);
  }

  template <typename S>
  static void run(const S* in, S* out) noexcept {
    write(capstep::curves::sagittal(in[0], in[1]), out);
    write(capstep::curves::lateral(in[0]), out + 4);
    write(capstep::curves::lift(in[0]), out + 8);
    write(capstep::curves::push_lift(in[0], in[2], in[3]), out + 12);
  }

  static bool draw(Rng& rng, double* in) noexcept {
    in[0] = rng.uniform(-0.05, 1.05);
    in[1] = rng.uniform(0.0, 2.5);
    in[2] = rng.uniform(0.0, 1.0);
    in[3] = rng.uniform(-1.0, 1.0);
    return true;
  }
};

}  // namespace capstep_fw
