// The exact r-neighbourhoods of src/conic_regions (SPEC §2.5) on hand-made inputs: which chart
// points ConicRegion::near covers, decided by exact intersection with tiny rational triangles.
#include <catch2/catch.hpp>

#include "../src/conic_regions.hpp"

using namespace microtiles;

namespace {

Rational q(long p, long d = 1) {
  Rational r(p, d);
  r.canonicalize();
  return r;
}

// Does `region` meet a tiny triangle at the chart point (u, v)?
bool covers(const ConicRegion& region, const Rational& u, const Rational& v) {
  const Rational e = q(1, 100000);
  const auto tiny = RatPolygonSet::from_triangles({{P2{u - e, v - e}, P2{u + e, v - e}, P2{u, v + e}}});
  return region.do_intersect(ConicRegion::from_rational(tiny));
}

}  // namespace

// The chart plane z = 0 and a triangle of Δ standing on it in the plane x = 0: (0,0,0), (0,2,0),
// (0,0,2). Its edge on the y-axis lies in the chart plane, and the side plane of that edge (spanned
// by the edge and the normal (1,0,0)) is the chart plane itself. The prism alone (no capsules: the
// edge may be a diagonal inside Δ) must still cover the points of z = 0 over the edge within r,
// e.g. (1/10, 1) at distance 1/10 < r = 1/4, and not (3/10, 1) at distance 3/10.
TEST_CASE("near: a prism whose side plane is the chart plane covers the points over its edge", "[regions]") {
  const PlaneChart chart(Plane{Vec3(0, 0, 1), 0});
  NearInput in;
  in.prisms.push_back({Plane{Vec3(1, 0, 0), 0}, {Vec3(0, 0, 0), Vec3(0, 2, 0), Vec3(0, 0, 2)}});
  const ConicRegion near = ConicRegion::near(chart, in, q(1, 16), P2{-1, -1}, P2{3, 3});
  // The chart of z = 0 has (u, v) = (x, y).
  CHECK(covers(near, q(1, 10), 1));
  CHECK(covers(near, q(-1, 10), 1));
  CHECK_FALSE(covers(near, q(3, 10), 1));
  CHECK_FALSE(covers(near, q(1, 10), 3));  // beyond the edge's end (y = 2): the capsule's job
}

// Δ's own plane crossing the chart plane at a right angle along a line of the triangle's interior:
// the prism's slab |x| < r cut by the chart plane z = 1 over the triangle (0,0,0), (0,2,0), (0,0,2)
// (which meets z = 1 for y in [0, 1]).
TEST_CASE("near: the slab of a perpendicular triangle cut by the chart plane", "[regions]") {
  const PlaneChart chart(Plane{Vec3(0, 0, 1), 1});
  NearInput in;
  in.prisms.push_back({Plane{Vec3(1, 0, 0), 0}, {Vec3(0, 0, 0), Vec3(0, 2, 0), Vec3(0, 0, 2)}});
  const ConicRegion near = ConicRegion::near(chart, in, q(1, 16), P2{-1, -1}, P2{3, 3});
  CHECK(covers(near, q(1, 5), q(1, 2)));
  CHECK_FALSE(covers(near, q(1, 5), q(3, 2)));  // over no point of the triangle
  CHECK_FALSE(covers(near, q(3, 10), q(1, 2)));
}
