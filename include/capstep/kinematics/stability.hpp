// Static and dynamic stability checks (thesis 2.4) and the multi-mass ZMP (thesis 2.1.4).
//
// - Support polygon (2.4.1): the convex hull of the sole corners of the feet on the ground, one
//   foot or two, projected on the ground plane z = 0 of the frame the soles are given in; a
//   fixed-size polygon (at most MaxVertices vertices), counter-clockwise.
// - Signed margin of a point: the distance to the polygon's boundary, positive inside, negative
//   outside (the distance to the polygon), so "margin >= m" is "inside with m to spare".
// - Centre-of-mass criterion (2.4.1): the CoM's ground projection lies in the support polygon
//   (static stability); ZMP criterion (2.4.2): the ZMP lies in it (dynamic stability).
// - Multi-mass ZMP (2.1.4, e.g. the 3-mass LIPM of torso and two legs): point masses m_i at c_i
//   with accelerations c''_i; the moments of gravity and inertia about a ground point p vanish in
//   x and y when
//       p_xy = sum m_i ((c''_iz + g) c_i,xy - c_iz c''_i,xy) / sum m_i (c''_iz + g)
//   (point masses: no rotational inertia). For one mass it is cart_table_zmp() (thesis 2.1.1).
//   The thesis' 2.4.2 writes T_ZMP = T_com + T_com'', which adds a position to an acceleration;
//   the moment balance above is the dimensionally consistent form it stands for.
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "capstep/cart_table.hpp"
#include "capstep/kinematics/transform.hpp"
#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace kinematics {

template <typename Scalar>
using Vector2 = Eigen::Matrix<Scalar, 2, 1>;

/// A convex polygon on the ground plane, counter-clockwise, at most MaxVertices vertices [m].
/// count 1 or 2 is a degenerate polygon (a point, a segment): nothing is strictly inside.
template <typename Scalar, int MaxVertices>
struct Polygon {
  static_assert(MaxVertices >= 3, "a polygon needs room for three vertices");
  std::array<Vector2<Scalar>, MaxVertices> vertex{};
  int count = 0;
};

/// The rectangular sole in its own frame: x forward, y left [m] (all four distances > 0).
template <typename Scalar>
struct SoleGeometry {
  Scalar front = Scalar(0.06);  ///< sole frame origin to the toe edge [m]
  Scalar back = Scalar(0.045);  ///< to the heel edge [m]
  Scalar left = Scalar(0.03);   ///< to the left edge [m]
  Scalar right = Scalar(0.03);  ///< to the right edge [m]
  bool valid() const noexcept {
    return std::isfinite(front) && std::isfinite(back) && std::isfinite(left) && std::isfinite(right) &&
           front + back > Scalar(0) && left + right > Scalar(0);
  }
};

/// Result of convex_hull() and support_polygon().
template <typename Scalar, int MaxVertices>
struct HullResult {
  Polygon<Scalar, MaxVertices> polygon;  ///< empty (count 0) when status != ok
  Status status;  ///< ok, invalid_input (NaN/Inf point or pose), invalid_parameter (count or geometry)
};

namespace detail {

/// z of (b - a) x (c - a): > 0 when a, b, c turn counter-clockwise.
template <typename Scalar>
inline Scalar turn(const Vector2<Scalar>& a, const Vector2<Scalar>& b, const Vector2<Scalar>& c) noexcept {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

/// Distance from p to the segment [a, b].
template <typename Scalar>
inline Scalar segment_distance(const Vector2<Scalar>& p, const Vector2<Scalar>& a,
                               const Vector2<Scalar>& b) noexcept {
  const Vector2<Scalar> ab = b - a;
  const Scalar length2 = ab.squaredNorm();
  Scalar t = length2 > Scalar(0) ? (p - a).dot(ab) / length2 : Scalar(0);
  t = capstep::detail::clamp(t, Scalar(0), Scalar(1));
  return (p - (a + t * ab)).norm();
}

}  // namespace detail

/// Convex hull of `count` points (Andrew's monotone chain on a sorted fixed-size copy; collinear
/// points on an edge are dropped), counter-clockwise from the lowest-x point.
template <int MaxVertices, typename Scalar>
[[nodiscard]] inline HullResult<Scalar, MaxVertices> convex_hull(const Vector2<Scalar>* points,
                                                                 int count) noexcept {
  HullResult<Scalar, MaxVertices> out{{}, Status::ok};
  if (points == nullptr || count < 1 || count > MaxVertices) {
    out.status = Status::invalid_parameter;
    return out;
  }
  std::array<Vector2<Scalar>, MaxVertices> sorted;
  for (int i = 0; i < count; ++i) {
    if (!capstep::detail::all_finite(points[i])) {
      out.status = Status::invalid_input;
      return out;
    }
    // Insertion sort by (x, y): count is small and bounded.
    int j = i;
    while (j > 0 && (points[i].x() < sorted[j - 1].x() ||
                     (points[i].x() == sorted[j - 1].x() && points[i].y() < sorted[j - 1].y()))) {
      sorted[j] = sorted[j - 1];
      --j;
    }
    sorted[j] = points[i];
  }
  // Lower then upper chain into a buffer of 2 count entries at most.
  std::array<Vector2<Scalar>, 2 * MaxVertices> chain;
  int k = 0;
  for (int i = 0; i < count; ++i) {
    while (k >= 2 && !(detail::turn(chain[k - 2], chain[k - 1], sorted[i]) > Scalar(0))) --k;
    chain[k++] = sorted[i];
  }
  for (int i = count - 2, lower = k + 1; i >= 0; --i) {
    while (k >= lower && !(detail::turn(chain[k - 2], chain[k - 1], sorted[i]) > Scalar(0))) --k;
    chain[k++] = sorted[i];
  }
  int n = count == 1 ? 1 : k - 1;             // the last point repeats the first
  if (n == 2 && chain[0] == chain[1]) n = 1;  // all points equal
  for (int i = 0; i < n; ++i) out.polygon.vertex[i] = chain[i];
  out.polygon.count = n;
  return out;
}

/// The four sole corners of a foot at `ground_from_sole`, projected on the ground plane [m].
template <typename Scalar>
inline std::array<Vector2<Scalar>, 4> sole_corners(const Transform<Scalar>& ground_from_sole,
                                                   const SoleGeometry<Scalar>& sole) noexcept {
  const Vector3<Scalar> corners[4] = {{sole.front, sole.left, Scalar(0)},
                                      {-sole.back, sole.left, Scalar(0)},
                                      {-sole.back, -sole.right, Scalar(0)},
                                      {sole.front, -sole.right, Scalar(0)}};
  std::array<Vector2<Scalar>, 4> out;
  for (int i = 0; i < 4; ++i) out[i] = ground_from_sole.apply(corners[i]).template head<2>();
  return out;
}

/// Support polygon of one foot on the ground (thesis 2.4.1).
template <typename Scalar>
[[nodiscard]] inline HullResult<Scalar, 4> support_polygon(const Transform<Scalar>& ground_from_sole,
                                                           const SoleGeometry<Scalar>& sole = {}) noexcept {
  if (!sole.valid()) return {{}, Status::invalid_parameter};
  if (!ground_from_sole.all_finite()) return {{}, Status::invalid_input};
  const std::array<Vector2<Scalar>, 4> corners = sole_corners(ground_from_sole, sole);
  return convex_hull<4>(corners.data(), 4);
}

/// Support polygon of both feet on the ground (double support, thesis 2.4.1).
template <typename Scalar>
[[nodiscard]] inline HullResult<Scalar, 8> support_polygon(const Transform<Scalar>& ground_from_left_sole,
                                                           const Transform<Scalar>& ground_from_right_sole,
                                                           const SoleGeometry<Scalar>& sole = {}) noexcept {
  if (!sole.valid()) return {{}, Status::invalid_parameter};
  if (!ground_from_left_sole.all_finite() || !ground_from_right_sole.all_finite())
    return {{}, Status::invalid_input};
  const std::array<Vector2<Scalar>, 4> left = sole_corners(ground_from_left_sole, sole);
  const std::array<Vector2<Scalar>, 4> right = sole_corners(ground_from_right_sole, sole);
  Vector2<Scalar> corners[8];
  for (int i = 0; i < 4; ++i) {
    corners[i] = left[i];
    corners[4 + i] = right[i];
  }
  return convex_hull<8>(corners, 8);
}

/// Result of polygon_margin() and the stability checks.
template <typename Scalar>
struct PolygonMargin {
  Scalar margin;  ///< [m] > 0 inside (distance to the nearest edge), < 0 outside (minus the distance)
  bool inside;    ///< margin >= the required margin (stability checks) / margin >= 0
  Status status;  ///< ok, invalid_input (NaN/Inf point or polygon), invalid_parameter (empty polygon)
};

/// Signed margin of `point` [m] in the convex counter-clockwise `polygon`.
template <typename Scalar, int MaxVertices>
[[nodiscard]] inline PolygonMargin<Scalar> polygon_margin(const Polygon<Scalar, MaxVertices>& polygon,
                                                          const Vector2<Scalar>& point) noexcept {
  const int n = polygon.count;
  if (n < 1 || n > MaxVertices) return {Scalar(0), false, Status::invalid_parameter};
  bool finite = capstep::detail::all_finite(point);
  for (int i = 0; i < n; ++i) finite = finite && capstep::detail::all_finite(polygon.vertex[i]);
  if (!finite) return {Scalar(0), false, Status::invalid_input};
  if (n == 1) {
    const Scalar d = (point - polygon.vertex[0]).norm();
    return {-d, d == Scalar(0), Status::ok};
  }
  bool strictly_left_of_all = n >= 3;
  Scalar nearest_edge_line = std::numeric_limits<Scalar>::max();  // inside: distance to the boundary
  Scalar nearest_segment = std::numeric_limits<Scalar>::max();    // outside: distance to the polygon
  for (int i = 0; i < n; ++i) {
    const Vector2<Scalar>& a = polygon.vertex[i];
    const Vector2<Scalar>& b = polygon.vertex[(i + 1) % n];
    const Scalar length = (b - a).norm();
    const Scalar line_distance = length > Scalar(0) ? detail::turn(a, b, point) / length : Scalar(0);
    if (!(line_distance > Scalar(0))) strictly_left_of_all = false;
    if (line_distance < nearest_edge_line) nearest_edge_line = line_distance;
    const Scalar d = detail::segment_distance(point, a, b);
    if (d < nearest_segment) nearest_segment = d;
    if (n == 2) break;  // a segment has one edge
  }
  const Scalar margin = strictly_left_of_all ? nearest_edge_line : -nearest_segment;
  return {margin, margin >= Scalar(0), Status::ok};
}

/// Static stability (thesis 2.4.1): the ground projection of the centre of mass `com` [m] lies
/// in the support polygon with at least `required_margin` [m] to spare.
template <typename Scalar, int MaxVertices>
[[nodiscard]] inline PolygonMargin<Scalar> com_stable(const Polygon<Scalar, MaxVertices>& support,
                                                      const Vector3<Scalar>& com,
                                                      Scalar required_margin = Scalar(0)) noexcept {
  if (!std::isfinite(required_margin)) return {Scalar(0), false, Status::invalid_parameter};
  PolygonMargin<Scalar> out = polygon_margin(support, Vector2<Scalar>(com.template head<2>()));
  out.inside = out.status == Status::ok && out.margin >= required_margin;
  return out;
}

/// Dynamic stability (thesis 2.4.2): the ZMP `zmp` [m] lies in the support polygon with at
/// least `required_margin` [m] to spare.
template <typename Scalar, int MaxVertices>
[[nodiscard]] inline PolygonMargin<Scalar> zmp_stable(const Polygon<Scalar, MaxVertices>& support,
                                                      const Vector2<Scalar>& zmp,
                                                      Scalar required_margin = Scalar(0)) noexcept {
  if (!std::isfinite(required_margin)) return {Scalar(0), false, Status::invalid_parameter};
  PolygonMargin<Scalar> out = polygon_margin(support, zmp);
  out.inside = out.status == Status::ok && out.margin >= required_margin;
  return out;
}

/// A point mass of the multi-mass model: mass [kg], position and acceleration [m], [m/s^2] in
/// a frame whose z = 0 is the ground and whose z points up.
template <typename Scalar>
struct PointMass {
  Scalar mass;
  Vector3<Scalar> position;
  Vector3<Scalar> acceleration;
};

/// ZMP of `count` point masses (thesis 2.1.4; the formula in the header comment). Status
/// invalid_input for NaN/Inf, invalid_parameter for count < 1, a negative mass, no total mass,
/// or no upward contact force (sum m_i (c''_iz + g) <= 0); then the zmp is the masses' ground
/// projection centroid when that is finite, else zero.
template <typename Scalar>
[[nodiscard]] inline CartTableZmp<Scalar> multi_mass_zmp(const PointMass<Scalar>* masses, int count,
                                                         Scalar gravity = standard_gravity<Scalar>) noexcept {
  CartTableZmp<Scalar> out{Vector2<Scalar>::Zero(), Status::ok};
  if (masses == nullptr || count < 1) {
    out.status = Status::invalid_parameter;
    return out;
  }
  Scalar total_mass = Scalar(0), force = Scalar(0);
  Vector2<Scalar> weighted = Vector2<Scalar>::Zero(), moment = Vector2<Scalar>::Zero();
  bool finite = std::isfinite(gravity), negative = false;
  for (int i = 0; i < count; ++i) {
    const PointMass<Scalar>& m = masses[i];
    finite = finite && std::isfinite(m.mass) && capstep::detail::all_finite(m.position, m.acceleration);
    if (!finite) break;
    negative = negative || m.mass < Scalar(0);
    const Scalar vertical = m.mass * (m.acceleration.z() + gravity);  // contact force share [N]
    total_mass += m.mass;
    weighted += m.mass * m.position.template head<2>();
    force += vertical;
    moment += vertical * m.position.template head<2>() -
              (m.mass * m.position.z()) * m.acceleration.template head<2>();
  }
  if (!finite) {
    out.status = Status::invalid_input;
    return out;
  }
  if (total_mass > Scalar(0)) out.zmp = weighted / total_mass;
  if (!capstep::detail::all_finite(out.zmp)) out.zmp.setZero();
  if (negative || !(total_mass > Scalar(0)) || !(force > Scalar(0))) {
    out.status = Status::invalid_parameter;
    return out;
  }
  const Vector2<Scalar> zmp = moment / force;
  if (!capstep::detail::all_finite(zmp)) {
    out.status = Status::invalid_parameter;  // force underflowed against the moments
    return out;
  }
  out.zmp = zmp;
  return out;
}

}  // namespace kinematics
}  // namespace capstep
