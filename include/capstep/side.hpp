// Left or right: one type for a leg (leg::), the support foot (capture_step::, gait::) and the
// index of a leg's six joints in a 12-joint vector (left first).
#pragma once

namespace capstep {

enum class Side : int { left = 0, right = 1 };

/// 0 for the left, 1 for the right: the leg's block in joint vectors, the body's frames.
constexpr int index(Side side) noexcept { return static_cast<int>(side); }
constexpr Side side_from_index(int i) noexcept { return i == 0 ? Side::left : Side::right; }
constexpr Side other(Side side) noexcept { return side == Side::left ? Side::right : Side::left; }

/// +1 for the left (the torso's +y), -1 for the right: the y mirror of a leg's geometry.
template <typename Scalar>
constexpr Scalar lateral_sign(Side side) noexcept {
  return side == Side::left ? Scalar(1) : Scalar(-1);
}

/// The thesis' lambda of a step on `support`: +1 when the swing foot (and the CoM's lateral
/// apex) is on the support foot's left, i.e. the right foot supports.
template <typename Scalar>
constexpr Scalar swing_sign(Side support) noexcept {
  return lateral_sign<Scalar>(other(support));
}
/// The support foot of a step with lambda `swing_sign` (>= 0: the right; otherwise, NaN
/// included, the left).
template <typename Scalar>
constexpr Side support_from_swing_sign(Scalar swing_sign) noexcept {
  return swing_sign >= Scalar(0) ? Side::right : Side::left;
}

}  // namespace capstep
