// Support polygon, signed margin, CoM/ZMP checks and the multi-mass ZMP (stability.hpp), each
// against an independent oracle: a brute-force hull (every pair of points tested as an edge),
// ray-casting point-in-polygon with segment distances, cart_table_zmp() for one mass and the
// moment balance evaluated directly for several.
#include <catch2/catch.hpp>

#include <algorithm>
#include <vector>

#include <Eigen/Geometry>

#include <capstep/cart_table.hpp>
#include <capstep/kinematics/stability.hpp>

#include "alloc_counter.hpp"
#include "fixtures.hpp"
#include "random.hpp"

namespace kin = capstep::kinematics;
using capstep::Status;
using namespace capstep_test;

namespace {

template <typename S>
using V2 = kin::Vector2<S>;

template <typename S>
S tolerance() {
  return std::is_same<S, float>::value ? S(2e-6) : S(1e-12);
}

/// Brute force: (i, j) is a counter-clockwise hull edge when every other point lies strictly
/// left of i -> j, or on the segment between them. Returns the sorted set of such edges.
template <typename S>
std::vector<std::pair<int, int>> brute_force_hull_edges(const std::vector<V2<S>>& p) {
  std::vector<std::pair<int, int>> edges;
  const int n = int(p.size());
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      bool edge = true;
      for (int k = 0; k < n && edge; ++k) {
        if (k == i || k == j) continue;
        const double cross = (double(p[j].x()) - p[i].x()) * (double(p[k].y()) - p[i].y()) -
                             (double(p[j].y()) - p[i].y()) * (double(p[k].x()) - p[i].x());
        if (cross < 0) edge = false;
        if (cross == 0) edge = false;  // general position: no three points collinear
      }
      if (edge) edges.emplace_back(i, j);
    }
  }
  std::sort(edges.begin(), edges.end());
  return edges;
}

/// Ray casting (even-odd) and the distance to the nearest boundary segment, in double.
template <typename S, int M>
double brute_force_margin(const kin::Polygon<S, M>& poly, const V2<S>& point) {
  const double px = point.x(), py = point.y();
  bool inside = false;
  double nearest = 1e300;
  for (int i = 0, j = poly.count - 1; i < poly.count; j = i++) {
    const double xi = poly.vertex[i].x(), yi = poly.vertex[i].y(), xj = poly.vertex[j].x(),
                 yj = poly.vertex[j].y();
    if ((yi > py) != (yj > py) && px < (xj - xi) * (py - yi) / (yj - yi) + xi) inside = !inside;
    const double ex = xj - xi, ey = yj - yi;
    double t = ((px - xi) * ex + (py - yi) * ey) / (ex * ex + ey * ey);
    t = std::min(1.0, std::max(0.0, t));
    nearest = std::min(nearest, std::hypot(px - (xi + t * ex), py - (yi + t * ey)));
  }
  return inside ? nearest : -nearest;
}

}  // namespace

TEMPLATE_TEST_CASE("stability: convex hull equals the brute-force hull of random points", "[stability]",
                   float, double) {
  using S = TestType;
  auto rng = seeded_rng(501);
  for (int n = 0; n < 300; ++n) {
    const int count = 1 + int(uniform<double>(rng, 0.0, 15.999));
    std::vector<V2<S>> points;
    for (int i = 0; i < count; ++i)
      points.emplace_back(uniform<S>(rng, -0.2, 0.2), uniform<S>(rng, -0.2, 0.2));
    const auto hull = kin::convex_hull<16>(points.data(), count);
    INFO("case " << n << " count " << count);
    REQUIRE(hull.status == Status::ok);
    if (count == 1) {
      CHECK(hull.polygon.count == 1);
      continue;
    }
    // Every hull vertex is an input point; consecutive vertices are brute-force edges.
    std::vector<std::pair<int, int>> edges;
    for (int v = 0; v < hull.polygon.count; ++v) {
      const auto index_of = [&](const V2<S>& q) {
        return int(std::find(points.begin(), points.end(), q) - points.begin());
      };
      const int a = index_of(hull.polygon.vertex[v]);
      const int b = index_of(hull.polygon.vertex[(v + 1) % hull.polygon.count]);
      REQUIRE(a < count);
      REQUIRE(b < count);
      if (hull.polygon.count > 2) edges.emplace_back(a, b);
    }
    std::sort(edges.begin(), edges.end());
    if (count >= 3) CHECK(edges == brute_force_hull_edges(points));
  }
}

TEMPLATE_TEST_CASE("stability: signed margin matches ray casting and segment distances", "[stability]", float,
                   double) {
  using S = TestType;
  auto rng = seeded_rng(502);
  int inside = 0, outside = 0;
  for (int n = 0; n < 200; ++n) {
    std::vector<V2<S>> points;
    for (int i = 0; i < 8; ++i) points.emplace_back(uniform<S>(rng, -0.1, 0.1), uniform<S>(rng, -0.1, 0.1));
    const auto hull = kin::convex_hull<8>(points.data(), 8);
    REQUIRE(hull.status == Status::ok);
    for (int k = 0; k < 20; ++k) {
      const V2<S> p(uniform<S>(rng, -0.15, 0.15), uniform<S>(rng, -0.15, 0.15));
      const auto m = kin::polygon_margin(hull.polygon, p);
      const double oracle = brute_force_margin(hull.polygon, p);
      INFO("case " << n << " point " << p.transpose() << " margin " << m.margin << " oracle " << oracle);
      REQUIRE(m.status == Status::ok);
      // Near the boundary the sign may differ by rounding only.
      CHECK(std::abs(double(m.margin) - oracle) <= 4 * tolerance<S>());
      if (std::abs(oracle) > 1e-5) CHECK(m.inside == (oracle > 0));
      (oracle > 0 ? inside : outside)++;
    }
  }
  CHECK(inside > 500);  // both signs well exercised
  CHECK(outside > 500);
}

TEMPLATE_TEST_CASE("stability: one-foot and two-feet support polygons from the sole corners", "[stability]",
                   float, double) {
  using S = TestType;
  const kin::SoleGeometry<S> sole;  // 0.06 front / 0.045 back / 0.03 each side
  const kin::Transform<S> left{kin::rotation_z(S(0.2)), kin::Vector3<S>(S(0.01), S(0.05), S(0))};
  const kin::Transform<S> right{kin::rotation_z(S(-0.1)), kin::Vector3<S>(S(-0.02), S(-0.05), S(0))};
  const auto one = kin::support_polygon(left, sole);
  REQUIRE(one.status == Status::ok);
  CHECK(one.polygon.count == 4);
  // The sole origin sits 0.03 m from the side edges and 0.045 m from the heel: margin 0.03.
  CHECK(kin::polygon_margin(one.polygon, V2<S>(left.translation.template head<2>())).margin ==
        Approx(0.03).margin(tolerance<S>()));
  const auto both = kin::support_polygon(left, right, sole);
  REQUIRE(both.status == Status::ok);
  CHECK(both.polygon.count >= 4);
  // Between the feet: inside the double-support polygon, outside either foot.
  const V2<S> between(S(0), S(0));
  CHECK(kin::polygon_margin(both.polygon, between).margin > S(0));
  CHECK(kin::polygon_margin(one.polygon, between).margin < S(0));
  // Every corner of each foot is inside or on the two-feet polygon.
  for (const auto& X : {left, right}) {
    for (const V2<S>& c : kin::sole_corners(X, sole))
      CHECK(kin::polygon_margin(both.polygon, c).margin >= -tolerance<S>());
  }
  // CoM check (2.4.1) with a required margin, ZMP check (2.4.2).
  CHECK(kin::com_stable(both.polygon, kin::Vector3<S>(S(0), S(0), S(0.25))).inside);
  CHECK_FALSE(kin::com_stable(both.polygon, kin::Vector3<S>(S(0), S(0), S(0.25)), S(0.5)).inside);
  CHECK_FALSE(kin::zmp_stable(one.polygon, V2<S>(S(0.3), S(0))).inside);
  CHECK(kin::zmp_stable(one.polygon, V2<S>(left.translation.template head<2>()), S(0.02)).inside);
}

TEMPLATE_TEST_CASE("stability: one-mass ZMP equals cart_table_zmp and several masses balance the moments",
                   "[stability]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(503);
  const S tol = std::is_same<S, float>::value ? S(1e-5) : S(1e-12);
  for (int n = 0; n < 200; ++n) {
    const kin::PointMass<S> m{
        uniform<S>(rng, 0.1, 5.0),
        kin::Vector3<S>(uniform<S>(rng, -0.1, 0.1), uniform<S>(rng, -0.1, 0.1), uniform<S>(rng, 0.1, 0.4)),
        kin::Vector3<S>(uniform<S>(rng, -3, 3), uniform<S>(rng, -3, 3), uniform<S>(rng, -3, 3))};
    const auto multi = kin::multi_mass_zmp(&m, 1);
    const auto cart = capstep::cart_table_zmp(m.position, m.acceleration);
    INFO("case " << n);
    REQUIRE(multi.status == Status::ok);
    REQUIRE(cart.status == Status::ok);
    CHECK((multi.zmp - cart.zmp).norm() <= tol);

    // Three masses (torso, two legs: thesis 2.1.4): the moment of gravity and inertia forces
    // about the returned ground point has no x or y component.
    kin::PointMass<S> three[3];
    for (auto& p : three) {
      p = {
          uniform<S>(rng, 0.1, 2.0),
          kin::Vector3<S>(uniform<S>(rng, -0.1, 0.1), uniform<S>(rng, -0.1, 0.1), uniform<S>(rng, 0.02, 0.4)),
          kin::Vector3<S>(uniform<S>(rng, -2, 2), uniform<S>(rng, -2, 2), uniform<S>(rng, -2, 2))};
    }
    const auto z3 = kin::multi_mass_zmp(three, 3);
    REQUIRE(z3.status == Status::ok);
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    const Eigen::Vector3d p(z3.zmp.x(), z3.zmp.y(), 0.0);
    for (const auto& q : three) {
      // Force the ground must supply to this mass: m (a - g_vec), g_vec = (0, 0, -g).
      const Eigen::Vector3d force =
          double(q.mass) * (q.acceleration.template cast<double>() + Eigen::Vector3d(0, 0, 9.80665));
      moment += (q.position.template cast<double>() - p).cross(force);
    }
    CHECK(std::abs(moment.x()) <= 50 * tol);
    CHECK(std::abs(moment.y()) <= 50 * tol);
  }
  // At rest the ZMP is the ground projection of the CoM (the CoM criterion's point).
  const kin::PointMass<S> rest[2] = {{S(1), {S(0.1), S(0), S(0.3)}, kin::Vector3<S>::Zero()},
                                     {S(3), {S(-0.1), S(0.2), S(0.1)}, kin::Vector3<S>::Zero()}};
  const auto z = kin::multi_mass_zmp(rest, 2);
  CHECK(z.zmp.x() == Approx(-0.05).margin(tol));
  CHECK(z.zmp.y() == Approx(0.15).margin(tol));
}

TEMPLATE_TEST_CASE("stability: bad input gives a status and finite outputs", "[stability]", float, double) {
  using S = TestType;
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  V2<S> points[3] = {{S(0), S(0)}, {S(1), S(0)}, {nan, S(1)}};
  CHECK(kin::convex_hull<4>(points, 3).status == Status::invalid_input);
  CHECK(kin::convex_hull<4>(points, 0).status == Status::invalid_parameter);
  CHECK(kin::convex_hull<4>(points, 5).status == Status::invalid_parameter);
  CHECK(kin::convex_hull<4>(static_cast<const V2<S>*>(nullptr), 2).status == Status::invalid_parameter);
  const auto seg = kin::convex_hull<4>(points, 2);
  REQUIRE(seg.status == Status::ok);
  CHECK(seg.polygon.count == 2);
  CHECK(kin::polygon_margin(seg.polygon, V2<S>(S(0.5), S(0))).margin == Approx(0.0).margin(1e-7));
  CHECK(kin::polygon_margin(seg.polygon, V2<S>(S(0.5), S(0.25))).margin == Approx(-0.25).margin(1e-6));
  CHECK(kin::polygon_margin(seg.polygon, V2<S>(inf, S(0))).status == Status::invalid_input);
  CHECK(kin::polygon_margin(kin::Polygon<S, 4>{}, V2<S>(S(0), S(0))).status == Status::invalid_parameter);
  kin::SoleGeometry<S> bad_sole;
  bad_sole.front = nan;
  CHECK(kin::support_polygon(kin::Transform<S>{}, bad_sole).status == Status::invalid_parameter);
  kin::Transform<S> bad_pose{};
  bad_pose.translation.x() = inf;
  CHECK(kin::support_polygon(bad_pose).status == Status::invalid_input);
  CHECK(kin::support_polygon(kin::Transform<S>{}, bad_pose).status == Status::invalid_input);
  CHECK_FALSE(kin::com_stable(seg.polygon, kin::Vector3<S>(S(0), S(0), S(0)), nan).inside);

  kin::PointMass<S> m[2] = {{S(1), {S(0.1), S(0.2), S(0.3)}, kin::Vector3<S>::Zero()},
                            {S(1), {S(0), S(0), S(0.3)}, kin::Vector3<S>::Zero()}};
  m[1].acceleration.y() = nan;
  auto r = kin::multi_mass_zmp(m, 2);
  CHECK(r.status == Status::invalid_input);
  CHECK(r.zmp.allFinite());
  m[1].acceleration = kin::Vector3<S>(S(0), S(0), S(-30));  // falling faster than g: no contact force
  r = kin::multi_mass_zmp(m, 2);
  CHECK(r.status == Status::invalid_parameter);
  CHECK(r.zmp.allFinite());
  m[1] = {S(-1), {S(0), S(0), S(0.3)}, kin::Vector3<S>::Zero()};
  CHECK(kin::multi_mass_zmp(m, 2).status == Status::invalid_parameter);
  CHECK(kin::multi_mass_zmp(m, 0).status == Status::invalid_parameter);
  CHECK(kin::multi_mass_zmp(m, 1, nan).status == Status::invalid_input);
}

TEMPLATE_TEST_CASE("stability: hull and margins and multi-mass ZMP never allocate", "[stability][alloc]",
                   float, double) {
  using S = TestType;
  const kin::Transform<S> left{kin::rotation_z(S(0.2)), kin::Vector3<S>(S(0.01), S(0.05), S(0))};
  const kin::Transform<S> right{kin::rotation_z(S(-0.1)), kin::Vector3<S>(S(-0.02), S(-0.05), S(0))};
  const kin::PointMass<S> masses[3] = {{S(1.9), {S(0), S(0), S(0.3)}, {S(0.5), S(0), S(0)}},
                                       {S(0.3), {S(0), S(0.05), S(0.1)}, kin::Vector3<S>::Zero()},
                                       {S(0.3), {S(0.05), S(-0.05), S(0.12)}, {S(2), S(0), S(1)}}};
  S sink = S(0);
  const auto n = count_allocations([&] {
    const auto both = kin::support_polygon(left, right);
    const auto zmp = kin::multi_mass_zmp(masses, 3);
    sink += kin::zmp_stable(both.polygon, zmp.zmp).margin +
            kin::com_stable(both.polygon, masses[0].position).margin;
  });
  CHECK(n == 0);
  CHECK(std::isfinite(sink));
}
