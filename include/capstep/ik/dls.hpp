// Damped least squares (thesis 2.2.2, eq. 2.6): dq = J^T (J J^T + lambda^2 I)^-1 e, solved with
// a fixed-size LDL^T factorisation (no SVD), and the adaptive damping rule.
//
// Departure from the thesis: 2.6 adds a constant C^-1 to J J^T "to ensure invertibility". A
// constant damping either biases the solution everywhere (lambda large: slow, "lazy"
// convergence) or does nothing near singularities (lambda small: huge steps and oscillation when
// the target is out of reach - the thesis' "weak knees" near the stretched leg). Here:
//     lambda^2 = w(sigma_min) * min(lambda_max^2, kappa |e|)
//     w(sigma) = 1 - (sigma / epsilon)^2 for sigma < epsilon, else 0
// - w (Maciejewski & Klein 1988, Chiaverini 1994) makes the damping exactly zero away from
//   singularities: the step is the plain Gauss-Newton step, which converges quadratically.
// - kappa |e| (Levenberg-Marquardt as in Sugihara 2011) makes it vanish as the residual vanishes:
//   a reachable target that needs a near-singular pose (stretched knee) still converges, because
//   the damping fades out at the solution instead of freezing the last millimetre.
// - For a target out of reach at a singularity the residual e stays, and the damping bounds the
//   step along the lost direction by |e| / (2 lambda): with lambda^2 >= kappa |e| and kappa above
//   half the task's curvature there (about t s / (2 (t + s)) = 0.023 m for the default leg), the
//   iteration settles on the stretched pose instead of flipping the knee back and forth.
// sigma_min, the smallest singular value of J, is estimated by three steps of inverse iteration on
// the (almost undamped) factorisation of J J^T: three triangular solves, converging fastest where
// it matters (a small sigma_min is well separated from the others). Within one solve the next
// iteration starts from the last vector (J barely changes between iterations) and takes one step.
// Any start vector gives an upper bound of sigma_min.
#pragma once

#include <cmath>
#include <type_traits>

#include <Eigen/Core>

#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace ik {

/// The damping rule's parameters (units: those of the weighted task rows, per radian).
template <typename Scalar>
struct DampingParameters {
  Scalar singular_threshold = Scalar(0.01);  ///< epsilon: damping starts when sigma_min < epsilon
  Scalar max_damping = Scalar(0.05);         ///< lambda_max: the largest damping
  Scalar residual_gain = Scalar(0.05);       ///< kappa: lambda^2 <= kappa |e| near singularities
};

namespace detail {

// Full-unroll hint for the small fixed-size loops below (GCC and Clang; a no-op elsewhere).
#if defined(__GNUC__)
#define CAPSTEP_UNROLL_LOOP _Pragma("GCC unroll 8")
#else
#define CAPSTEP_UNROLL_LOOP
#endif

/// LDL^T of (A + shift I) for the leading n x n block of a MaxRows x MaxRows symmetric A (lower
/// triangle read), without pivoting: A + shift I is positive definite for shift > 0.
template <typename Scalar, int MaxRows>
struct SymmetricFactor {
  Eigen::Matrix<Scalar, MaxRows, MaxRows> L;
  Eigen::Matrix<Scalar, MaxRows, 1> d;
  Eigen::Matrix<Scalar, MaxRows, 1> d_inverse;  ///< 1 / d (the solves multiply)
  /// The last inverse-iteration vector of damped_factor(): the next call on a nearby matrix
  /// (the solver's next iteration) starts from it and needs one step instead of three.
  Eigen::Matrix<Scalar, MaxRows, 1> min_vector;
  int min_vector_size = 0;  ///< rows of min_vector (0: none yet)
  int n = 0;

  /// False when a pivot is not positive (A + shift I not numerically positive definite).
  bool factor(const Eigen::Matrix<Scalar, MaxRows, MaxRows>& A, int size, Scalar shift) noexcept {
    n = size;
    // A full-size level (the common case: one pose task) gets loops of compile-time length,
    // which the compiler unrolls; the arithmetic is the same.
    return n == MaxRows ? factor_n(A, std::integral_constant<int, MaxRows>{}, shift) : factor_n(A, n, shift);
  }

  /// b <- (A + shift I)^-1 b for the first n entries.
  template <typename Vec>
  void solve_in_place(Vec& b) const noexcept {
    if (n == MaxRows) {
      solve_n(b, std::integral_constant<int, MaxRows>{});
    } else {
      solve_n(b, n);
    }
  }

 private:
  // Rows-first LDL^T with w_k = L(j,k) d_k formed once per column j. The loops carry a full
  // unroll hint: for a compile-time size (Count = integral_constant) every bound becomes a
  // constant once the outer loop is unrolled, and GCC then flattens the whole factorisation into
  // straight-line code (about half the instructions of the rolled loops for 6 x 6).
  template <typename Count>
  bool factor_n(const Eigen::Matrix<Scalar, MaxRows, MaxRows>& A, Count count, Scalar shift) noexcept {
    const int size = count;
    Eigen::Matrix<Scalar, MaxRows, 1> w;
    CAPSTEP_UNROLL_LOOP
    for (int j = 0; j < size; ++j) {
      Scalar djj = A(j, j) + shift;
      CAPSTEP_UNROLL_LOOP
      for (int k = 0; k < j; ++k) {
        w[k] = L(j, k) * d[k];
        djj -= L(j, k) * w[k];
      }
      if (!(djj > Scalar(0)) || !std::isfinite(djj)) return false;
      d[j] = djj;
      const Scalar inv = Scalar(1) / djj;
      d_inverse[j] = inv;
      CAPSTEP_UNROLL_LOOP
      for (int i = j + 1; i < size; ++i) {
        Scalar lij = A(i, j);
        CAPSTEP_UNROLL_LOOP
        for (int k = 0; k < j; ++k) lij -= L(i, k) * w[k];
        L(i, j) = lij * inv;
      }
    }
    return true;
  }

  template <typename Vec, typename Count>
  void solve_n(Vec& b, Count count) const noexcept {
    const int size = count;
    CAPSTEP_UNROLL_LOOP
    for (int i = 0; i < size; ++i) {
      Scalar s = b[i];
      CAPSTEP_UNROLL_LOOP
      for (int k = 0; k < i; ++k) s -= L(i, k) * b[k];
      b[i] = s;
    }
    CAPSTEP_UNROLL_LOOP
    for (int i = 0; i < size; ++i) b[i] *= d_inverse[i];
    CAPSTEP_UNROLL_LOOP
    for (int i = size - 1; i >= 0; --i) {
      Scalar s = b[i];
      CAPSTEP_UNROLL_LOOP
      for (int k = i + 1; k < size; ++k) s -= L(k, i) * b[k];
      b[i] = s;
    }
  }
};

/// Result of damped_factor().
template <typename Scalar>
struct DampedFactor {
  Scalar damping_squared;  ///< lambda^2 actually used
  Scalar sigma_min;        ///< estimate of J's smallest singular value (an upper bound)
  bool ok;                 ///< false only for non-finite input
};

/// The tiny shift every factorisation of A = J J^T (leading n x n block) gets: it keeps the
/// factorisation of a rank-deficient A defined and perturbs an undamped solve by
/// shift / sigma^2 <= 1e-9 + eps trace(A) / epsilon^2 relative.
template <typename Scalar, int MaxRows>
inline Scalar factor_shift(const Eigen::Matrix<Scalar, MaxRows, MaxRows>& A, int n,
                           const DampingParameters<Scalar>& p) noexcept {
  Scalar trace = Scalar(0);
  for (int i = 0; i < n; ++i) trace += A(i, i);  // the leading n x n block only
  return Scalar(1e-9) * p.singular_threshold * p.singular_threshold +
         capstep::detail::epsilon<Scalar>() * trace;
}

/// Factors A = J J^T + lambda^2 I with lambda^2 from the rule above; `residual` = |e|, `scale`
/// multiplies the rule's lambda^2 (the solver's trust-region factor, 1 for a plain step).
template <typename Scalar, int MaxRows>
inline DampedFactor<Scalar> damped_factor(const Eigen::Matrix<Scalar, MaxRows, MaxRows>& A, int n,
                                          Scalar residual, const DampingParameters<Scalar>& p,
                                          SymmetricFactor<Scalar, MaxRows>& f,
                                          Scalar scale = Scalar(1)) noexcept {
  const Scalar eps2 = p.singular_threshold * p.singular_threshold;
  const Scalar kappa_e = p.residual_gain * residual;
  const Scalar lmax2 =
      scale * (p.max_damping * p.max_damping < kappa_e ? p.max_damping * p.max_damping : kappa_e);
  const Scalar shift = factor_shift<Scalar, MaxRows>(A, n, p);
  if (!f.factor(A, n, shift)) {
    const Scalar fallback = shift + p.max_damping * p.max_damping;
    if (!f.factor(A, n, fallback)) return {fallback, Scalar(0), false};
    return {fallback, Scalar(0), true};
  }
  // Inverse iteration: |B^-1 x| -> 1/lambda_min(B) for |x| = 1, B = A + shift I.
  Eigen::Matrix<Scalar, MaxRows, 1> x;
  const bool warm = f.min_vector_size == n;
  for (int i = 0; i < n; ++i) {
    x[i] = warm ? f.min_vector[i] : Scalar(1) + Scalar(0.37) * Scalar(i % 3) - Scalar(0.61) * Scalar(i % 2);
  }
  Scalar inv_norm = Scalar(0);
  // Plain loops over the leading n entries: GCC 12 at -O3 flags Eigen's vectorised head(n)
  // (-Warray-bounds), as it cannot see n <= MaxRows.
  const auto norm_n = [n](const Eigen::Matrix<Scalar, MaxRows, 1>& v) noexcept {
    Scalar sum = Scalar(0);
    for (int i = 0; i < n; ++i) sum += v[i] * v[i];
    return std::sqrt(sum);
  };
  for (int it = 0; it < (warm ? 1 : 3); ++it) {
    const Scalar inv_xn = Scalar(1) / norm_n(x);
    for (int i = 0; i < n; ++i) x[i] *= inv_xn;
    f.solve_in_place(x);
    inv_norm = Scalar(1) / norm_n(x);
  }
  if (std::isfinite(inv_norm) && inv_norm > Scalar(0)) {
    f.min_vector = x;
    f.min_vector_size = n;
  } else {
    f.min_vector_size = 0;
  }
  const Scalar sigma2 = inv_norm - shift > Scalar(0) ? inv_norm - shift : Scalar(0);
  if (!std::isfinite(sigma2)) return {shift, Scalar(0), false};
  const Scalar sigma_min = std::sqrt(sigma2);
  if (sigma2 >= eps2) return {shift, sigma_min, true};
  const Scalar lambda2 = lmax2 * (Scalar(1) - sigma2 / eps2);
  if (lambda2 > shift && !f.factor(A, n, lambda2)) return {lambda2, sigma_min, false};
  return {lambda2 > shift ? lambda2 : shift, sigma_min, true};
}

}  // namespace detail

/// Result of dls_step().
template <typename Scalar, int NumJoints>
struct DlsStep {
  Eigen::Matrix<Scalar, NumJoints, 1> dq;  ///< joint step [rad]; zero when status != ok
  Scalar damping;                          ///< lambda used
  Scalar sigma_min;                        ///< estimate of J's smallest singular value
  Status status;                           ///< ok, invalid_input (NaN/Inf in J or e)
};

/// One damped least-squares step for a single task, dq = J^T (J J^T + lambda^2 I)^-1 e, with the
/// adaptive damping above (thesis 2.6). Rows of J and e are the task (weight them before).
template <typename Scalar, int Rows, int NumJoints>
[[nodiscard]] inline DlsStep<Scalar, NumJoints> dls_step(
    const Eigen::Matrix<Scalar, Rows, NumJoints>& J, const Eigen::Matrix<Scalar, Rows, 1>& e,
    const DampingParameters<Scalar>& damping = {}) noexcept {
  DlsStep<Scalar, NumJoints> out{Eigen::Matrix<Scalar, NumJoints, 1>::Zero(), Scalar(0), Scalar(0),
                                 Status::ok};
  if (!capstep::detail::all_finite(J, e)) {
    out.status = Status::invalid_input;
    return out;
  }
  const Eigen::Matrix<Scalar, Rows, Rows> A = J.lazyProduct(J.transpose());
  detail::SymmetricFactor<Scalar, Rows> f;
  const detail::DampedFactor<Scalar> df = detail::damped_factor<Scalar, Rows>(A, Rows, e.norm(), damping, f);
  if (!df.ok) {
    out.status = Status::invalid_input;
    return out;
  }
  Eigen::Matrix<Scalar, Rows, 1> y = e;
  f.solve_in_place(y);
  out.dq = J.transpose().lazyProduct(y);
  out.damping = std::sqrt(df.damping_squared);
  out.sigma_min = df.sigma_min;
  return out;
}

}  // namespace ik
}  // namespace capstep
