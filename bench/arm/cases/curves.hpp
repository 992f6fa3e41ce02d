// Curve evaluation (thesis 4.4-4.6): the four swing curves a walker samples every tick for one
// foot, each with value, first and second phase derivative: capstep::curves::sagittal (exchange
// slope r), lateral, lift, and push_lift (push depth, warp). Inputs phase (drawn slightly beyond
// [0, 1] to cover the clamp), r, depth, warp; outputs 4 x (value, d/dp, d2/dp2, status).
// Tolerance: float evaluates the warped phase (and the trig arguments, up to 1.7 pi) a few ulps
// off, ~2.4e-7 in phase terms, so each output is off by up to that times its own phase
// derivative: |f'| <= ~10, |f''| <= ~100, |f'''| <= ~1000 over the drawn warps (<= 2x speed-up),
// giving 2.4e-6, 2.4e-5, 2.4e-4. Tolerances: 5e-6 (values), 5e-5 (first), 5e-4 (second
// derivatives), each + 1e-5 relative.
#pragma once

#include <capstep/curves.hpp>

#include "case_support.hpp"

namespace capstep_fw {

struct Curves {
  static constexpr const char* name = "curves";
  static constexpr int inputs = 4;
  static constexpr int outputs = 16;
  static constexpr int cases = 128;
  static constexpr Tolerance v{5e-6f, 1e-5f}, d1{5e-5f, 1e-5f}, d2{5e-4f, 1e-5f};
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
