// The exact r-neighbourhoods of src/conic_regions (SPEC §2.5) on hand-made inputs: which chart
// points ConicRegion::near covers, decided by exact intersection with tiny rational triangles.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>

#include "geometry/conic_regions.hpp"
#include "io/exact_json.hpp"

using namespace microtiles;

namespace {

// The region's exact border as boundaries.json writes it (io/exact_json.cpp).
std::string boundary_text(const ConicRegion& region) {
  nlohmann::ordered_json loops = nlohmann::ordered_json::array();
  for (const ExactLoop& loop : region.exact_boundary()) {
    nlohmann::ordered_json arcs = nlohmann::ordered_json::array();
    for (const ExactArc& a : loop.arcs) arcs.push_back(exact_json::arc(a));
    loops.push_back({{"outer", loop.outer}, {"arcs", arcs}});
  }
  return loops.dump();
}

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

// Exact point-set equality: both differences are empty.
bool same_set(const ConicRegion& a, const ConicRegion& b) {
  ConicRegion extra = a, missing = b;
  extra.difference(b);
  missing.difference(a);
  return extra.empty() && missing.empty();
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

// ConicRegion::translated against a second route: the r-neighbourhood of the moved input. Exact
// point-set equality (both differences empty) on an input with every kind of border: a circle (a
// ball cut by the chart plane), an ellipse (an oblique capsule), lines with irrational offsets
// (a segment parallel to the plane at height 1/5, r^2 = 1/8) and a prism's slab, in the chart of
// the axis plane z = 0 and of the tilted plane x + 2y + 2z = 0 (drop axis y, (u, v) = (z, x)).
TEST_CASE("translated: equals the neighbourhood of the translated input", "[regions]") {
  struct Case {
    Plane plane;
    Vec3 t;  // in the plane's direction space
  };
  const Case cases[] = {{Plane{Vec3(0, 0, 1), 0}, Vec3(q(3, 7), q(-5, 3), 0)},
                        {Plane{Vec3(1, 2, 2), 0}, Vec3(2, 0, -1)}};
  for (const Case& c : cases) {
    const PlaneChart chart(c.plane);
    REQUIRE(dot(c.plane.n, c.t) == 0);
    auto input = [&](const Vec3& t) {
      NearInput in;
      in.points.push_back(Vec3(1, 1, q(1, 10)) + t);
      in.segments.push_back({Vec3(0, 0, q(1, 5)) + t, Vec3(2, 0, q(1, 5)) + t});
      in.segments.push_back({Vec3(0, 2, 0) + t, Vec3(1, 3, 1) + t});
      in.prisms.push_back({Plane{Vec3(1, 0, 0), t.x}, {Vec3(0, 0, -1) + t, Vec3(0, 3, -1) + t, Vec3(0, 0, 2) + t}});
      return in;
    };
    const P2 s0 = chart.to2d(Vec3()), s1 = chart.to2d(c.t);
    const Rational du = s1.u - s0.u, dv = s1.v - s0.v;
    const ConicRegion a = ConicRegion::near(chart, input(Vec3()), q(1, 8), P2{-4, -4}, P2{4, 4});
    const ConicRegion b = ConicRegion::near(chart, input(c.t), q(1, 8), P2{-4 + du, -4 + dv}, P2{4 + du, 4 + dv});
    REQUIRE_FALSE(a.empty());
    const ConicRegion moved = a.translated(du, dv);
    CHECK(same_set(moved, b));
    INFO("areas " << std::setprecision(15) << a.chart_area() << " " << moved.chart_area() << " " << b.chart_area());
    CHECK(std::fabs(moved.chart_area() - a.chart_area()) < 1e-12 * a.chart_area());
    // Every straight border of the translate still lies on a recorded exact line.
    CHECK_NOTHROW(moved.exact_boundary());
    CHECK_FALSE(a.translated(0, 0).do_intersect(a.translated(10, 0)));
  }
}

// ConicRegion::moved against the same second route, under rigid motions whose chart maps are
// not translations: 90 degrees about z (u' depends on v, so arcs are split again where they turn
// vertical), 180 degrees about x (a reflection of the chart: loops are walked backwards), and
// the rotation of the quaternion (1, 2, 2, 4) on the tilted plane (a general rational map).
TEST_CASE("moved: equals the neighbourhood of the moved input", "[regions]") {
  auto motion = [](std::array<Rational, 9> R, const Vec3& t) {
    RigidMotion T;
    T.R = R;
    T.t = t;
    return T;
  };
  const Rational f = q(1, 25);  // (1, 2, 2, 4): |q|^2 = 25
  struct Case {
    Plane plane;
    RigidMotion T;
  };
  const Case cases[] = {
      {Plane{Vec3(0, 0, 1), 0}, motion({0, -1, 0, 1, 0, 0, 0, 0, 1}, Vec3(q(3, 7), q(-5, 3), 2))},
      {Plane{Vec3(0, 0, 1), 0}, motion({1, 0, 0, 0, -1, 0, 0, 0, -1}, Vec3(1, q(1, 3), q(-2, 5)))},
      {Plane{Vec3(1, 2, 2), 0},
       motion({-15 * f, 0 * f, 20 * f, 16 * f, -15 * f, 12 * f, 12 * f, 20 * f, 9 * f}, Vec3(q(1, 3), q(-2, 7), q(5, 2)))},
  };
  for (const Case& c : cases) {
    REQUIRE(c.T.is_orthogonal());
    const PlaneChart from(c.plane);
    const Vec3 n2 = c.T.rotate(c.plane.n);
    const PlaneChart to(Plane{n2, c.plane.d + dot(n2, c.T.t)});
    auto input = [&](const RigidMotion& T) {
      NearInput in;
      in.points.push_back(T.apply(Vec3(1, 1, q(1, 10))));
      in.segments.push_back({T.apply(Vec3(0, 0, q(1, 5))), T.apply(Vec3(2, 0, q(1, 5)))});
      in.segments.push_back({T.apply(Vec3(0, 2, 0)), T.apply(Vec3(1, 3, 1))});
      const Vec3 m = T.rotate(Vec3(1, 0, 0));
      in.prisms.push_back({Plane{m, dot(m, T.t)}, {T.apply(Vec3(0, 0, -1)), T.apply(Vec3(0, 3, -1)), T.apply(Vec3(0, 0, 2))}});
      return in;
    };
    // Boxes wide enough to hold the whole neighbourhood: nothing is cut by them.
    const ConicRegion a = ConicRegion::near(from, input(RigidMotion::identity()), q(1, 8), P2{-10, -10}, P2{10, 10});
    const ConicRegion b = ConicRegion::near(to, input(c.T), q(1, 8), P2{-60, -60}, P2{60, 60});
    REQUIRE_FALSE(a.empty());
    const ConicRegion moved = a.moved(from, c.T, to);
    CHECK(same_set(moved, b));
    CHECK_NOTHROW(moved.exact_boundary());
    CHECK(same_set(moved.moved(to, c.T.inverse(), from), a));  // the way back lands on the region
  }
}

// ConicRegion::outer_box: a rational box that holds the region (nothing is left outside it) and is
// not much larger, for a ball's circle, an oblique capsule's ellipse and a tilted plane's chart.
TEST_CASE("outer_box holds the region", "[regions]") {
  struct Case {
    Plane plane;
    Vec3 ball;                 // near the plane
    std::pair<Vec3, Vec3> seg;  // crossing it obliquely
  };
  const Case cases[] = {{Plane{Vec3(0, 0, 1), 0}, Vec3(1, 1, q(1, 10)), {Vec3(0, 2, 0), Vec3(1, 3, 1)}},
                        {Plane{Vec3(1, 2, 2), 0}, Vec3(2, -1, q(1, 10)), {Vec3(0, 0, 0), Vec3(1, 1, 1)}}};
  for (const Case& c : cases) {
    const PlaneChart chart(c.plane);
    NearInput in;
    in.points.push_back(c.ball);
    in.segments.push_back(c.seg);
    const ConicRegion a = ConicRegion::near(chart, in, q(1, 8), P2{-10, -10}, P2{10, 10});
    P2 lo, hi;
    REQUIRE(a.outer_box(&lo, &hi));
    ConicRegion outside = a;
    outside.difference(ConicRegion::from_rational(RatPolygonSet::from_convex({lo, P2{hi.u, lo.v}, hi, P2{lo.u, hi.v}})));
    CHECK(outside.empty());
    CHECK(hi.u - lo.u < 8);  // the input spans less than 4 chart units each way, r < 1/2
    CHECK(hi.v - lo.v < 8);
  }
  P2 lo, hi;
  CHECK_FALSE(ConicRegion().outer_box(&lo, &hi));
}

namespace {

// The r = 1/2 neighbourhood, in the chart of z = 0, of a ball centre, the oblique segment
// (1,0,0)-(2,4,1) (a capsule) and the face (5,0,0) (5,4,0) (4,0,1) on x + z = 5 (normal of
// irrational length: a strip with borders u = 5 -/+ sqrt(2)/2).
ConicRegion ball_capsule_strip(const PlaneChart& chart, const Vec3& ball) {
  NearInput in;
  in.points.push_back(ball);
  in.segments.push_back({Vec3(1, 0, 0), Vec3(2, 4, 1)});
  in.prisms.push_back({Plane{Vec3(1, 0, 1), 5}, {Vec3(5, 0, 0), Vec3(5, 4, 0), Vec3(4, 0, 1)}});
  return ConicRegion::near(chart, in, q(1, 4), P2{-10, -10}, P2{10, 10});
}

// The chart rectangle [u0, u1] x [0, 4].
ConicRegion band(const Rational& u0, const Rational& u1) {
  return ConicRegion::from_rational(RatPolygonSet::from_convex({P2{u0, 0}, P2{u1, 0}, P2{u1, 4}, P2{u0, 4}}));
}

}  // namespace

// SharedBorder::among (one sweep over all arcs) against of_regions (pair by pair). Two squares
// W = [0,4]^2 and V = [4,6] x [0,4] sharing the edge u = 4, cut by N, the neighbourhood of a ball
// crossing that edge, an oblique capsule and an irrational-offset strip (from a tilted face):
// A = W ∩ N, B = W \ N, C = V ∩ N, D = V \ N. Borders of positive length: A-B and C-D (arcs of N),
// A-C and B-D (pieces of u = 4 inside and outside N); A-D and B-C meet in finitely many points.
TEST_CASE("SharedBorder::among agrees with of_regions pair by pair", "[regions][borders]") {
  const PlaneChart chart(Plane{Vec3(0, 0, 1), 0});
  const ConicRegion N = ball_capsule_strip(chart, Vec3(4, 3, q(1, 10)));
  ConicRegion A = band(0, 4), B = band(0, 4), C = band(4, 6), D = band(4, 6);
  A.intersect(N);
  B.difference(N);
  C.intersect(N);
  D.difference(N);
  const std::vector<const ConicRegion*> regions{&A, &B, &C, &D};
  const std::vector<std::pair<int, int>> sharing{{0, 1}, {0, 2}, {1, 3}, {2, 3}};
  for (const std::vector<int>& group : {std::vector<int>{0, 1, 2, 3}, std::vector<int>{0, 0, 1, 1}}) {
    const auto found = SharedBorder::among(regions, group, chart);
    std::vector<std::pair<int, int>> pairs;
    for (const auto& f : found) {
      pairs.emplace_back(f.i, f.j);
      const auto direct = SharedBorder::of_regions(*regions[f.i], *regions[f.j], chart);
      REQUIRE(direct);
      CHECK(f.border->length() == Approx(direct->length()).epsilon(1e-12));
      CHECK(f.border->length() > 0);
    }
    std::vector<std::pair<int, int>> expected;
    for (const auto& [i, j] : sharing)
      if (group[i] != group[j]) expected.emplace_back(i, j);
    CHECK(pairs == expected);
  }
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      CHECK(static_cast<bool>(SharedBorder::of_regions(*regions[i], *regions[j], chart)) ==
            std::count(sharing.begin(), sharing.end(), std::make_pair(i, j)) > 0);
}

// SharedBorder::length on the tilted plane x = z, whose chart is not orthonormal: the ball of
// radius r = 1/4 centred at the origin (on the plane) cuts it in a circle of radius 1/4 in 3D,
// an ellipse in the chart. The disc N and a square W around it share the whole circle, of
// length 2 pi r = pi / 2; cut by a chart half-plane through the centre (a 3D line through it),
// they share a half circle, pi / 4. Chords would be off by ~1e-7 near vertical tangents.
TEST_CASE("SharedBorder::length of elliptic arcs in a tilted chart", "[regions][borders]") {
  const PlaneChart chart(Plane{Vec3(1, 0, -1), 0});
  const P2 c = chart.to2d(Vec3(0, 0, 0));
  NearInput ball;
  ball.points.push_back(Vec3(0, 0, 0));
  const ConicRegion N = ConicRegion::near(chart, ball, q(1, 16), P2{c.u - 4, c.v - 4}, P2{c.u + 4, c.v + 4});
  auto square = [&](const Rational& u0) {
    return ConicRegion::from_rational(
        RatPolygonSet::from_convex({{u0, c.v - 2}, {c.u + 2, c.v - 2}, {c.u + 2, c.v + 2}, {u0, c.v + 2}}));
  };
  const double pi = std::acos(-1.0);
  ConicRegion W = square(c.u - 2);
  W.difference(N);
  const auto whole = SharedBorder::of_regions(N, W, chart);
  REQUIRE(whole);
  CHECK(whole->length() == Approx(pi / 2).epsilon(1e-12));
  ConicRegion A = N, B = square(c.u);
  A.intersect(B);
  B.difference(N);
  const auto half = SharedBorder::of_regions(A, B, chart);
  REQUIRE(half);
  CHECK(half->length() == Approx(pi / 4).epsilon(1e-12));
}

// ConicRegion::compact_lines on W \ N cut to its left half: the lines of the irrational-offset strip
// u = 5 -/+ sqrt(2)/2 (from the face on x + z = 5) and of u = 6 bound nothing any more and are
// dropped; the set, its exact boundary text and its moved copy stay the same.
TEST_CASE("compact_lines drops only the lines no border lies on", "[regions]") {
  const PlaneChart chart(Plane{Vec3(0, 0, 1), 0});
  const ConicRegion N = ball_capsule_strip(chart, Vec3(2, 3, q(1, 10)));
  ConicRegion R = band(0, 6);
  R.difference(N);
  R.intersect(band(0, 3));
  ConicRegion C = R;
  C.compact_lines();
  CHECK(C.line_count() + 3 <= R.line_count());
  CHECK(same_set(C, R));
  CHECK(boundary_text(C) == boundary_text(R));
  RigidMotion quarter;
  quarter.R = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  quarter.t = Vec3(1, 2, 0);
  CHECK(same_set(C.moved(chart, quarter, chart), R.moved(chart, quarter, chart)));
  ConicRegion twice = C;
  twice.compact_lines();
  CHECK(twice.line_count() == C.line_count());
}

// ConicRegion::subtract_near against difference(near()): exact point-set equality on a square
// window minus an input with a slab, an irrational-offset strip, an oblique capsule and a ball,
// three cases: the slab covers the whole window (subtract_near stops after it), it covers part
// of it (more than kOneByOne pieces, so the tail is joined), and nothing covers it at all.
TEST_CASE("subtract_near: equals the difference with the whole neighbourhood", "[regions]") {
  const PlaneChart chart(Plane{Vec3(0, 0, 1), 0});
  auto square = [](const Rational& a, const Rational& b) {
    return ConicRegion::from_rational(RatPolygonSet::from_convex({P2{a, a}, P2{b, a}, P2{b, b}, P2{a, b}}));
  };
  NearInput in;
  in.prisms.push_back({Plane{Vec3(1, 0, 0), 0}, {Vec3(0, -3, -1), Vec3(0, 3, -1), Vec3(0, 0, 2)}});
  in.segments.push_back({Vec3(-2, 1, q(1, 5)), Vec3(2, 1, q(1, 5))});
  in.segments.push_back({Vec3(1, -2, 0), Vec3(2, -1, 1)});
  in.segments.push_back({Vec3(-1, -1, 0), Vec3(-1, -1, 1)});
  in.points.push_back(Vec3(q(3, 2), q(3, 2), q(1, 10)));
  const Rational r2 = q(1, 8);
  struct Case {
    ConicRegion window;
    bool emptied;
  };
  const Case cases[] = {{square(q(-1, 5), q(1, 5)), true},  // inside the slab |x| < r = 0.35...
                        {square(-2, 2), false},
                        {square(5, 6), false}};
  for (const Case& c : cases) {
    ConicRegion a = c.window, b = c.window;
    a.subtract_near(chart, in, r2, P2{-8, -8}, P2{8, 8});
    b.difference(ConicRegion::near(chart, in, r2, P2{-8, -8}, P2{8, 8}));
    CHECK(a.empty() == c.emptied);
    CHECK(same_set(a, b));
    CHECK_NOTHROW(a.exact_boundary());
  }
}

// Borders on a feature segment are cut to the segment. The square [0,2] x [0,1] of the plane
// z = 0 (chart u = x, v = y) has its border y = 0 for 0 <= x <= 2. On the segment x in [0,1]
// that is all of t in [0,1] (not [0,2]); on x in [1,3] (d = 2) it is t in [0,1/2]; on x in [3,4]
// nothing, though the supporting line holds the border (a collinear feature line of its own would
// report it, so it must not be counted here too).
TEST_CASE("border_on_line: only the part on the segment, of positive length", "[regions][borders]") {
  const PlaneChart ch(Plane{Vec3(0, 0, 1), 0});
  const auto square = ConicRegion::from_rational(
      RatPolygonSet::from_convex({P2{q(0), q(0)}, P2{q(2), q(0)}, P2{q(2), q(1)}, P2{q(0), q(1)}}));

  const auto whole = square.border_on_line(ch, Vec3(0, 0, 0), Vec3(1, 0, 0));
  REQUIRE(whole.size() == 1);
  CHECK(intervals_overlap(*whole[0], *rational_interval(q(9, 10), q(1))));
  CHECK_FALSE(intervals_overlap(*whole[0], *rational_interval(q(1), q(2))));  // t > 1 is off the segment

  const auto half = square.border_on_line(ch, Vec3(1, 0, 0), Vec3(2, 0, 0));
  REQUIRE(half.size() == 1);
  CHECK(intervals_overlap(*half[0], *rational_interval(q(2, 5), q(3, 5))));
  CHECK_FALSE(intervals_overlap(*half[0], *rational_interval(q(1, 2), q(1))));
  CHECK_FALSE(intervals_overlap(*half[0], *rational_interval(q(-1), q(0))));  // x < 1: before the segment

  CHECK(square.border_on_line(ch, Vec3(3, 0, 0), Vec3(1, 0, 0)).empty());
  CHECK(square.border_on_line(ch, Vec3(2, 0, 0), Vec3(1, 0, 0)).empty());  // touches at one point only
}

TEST_CASE("union_border: shared pieces cancel, straight runs merge, overlaps are refused", "[regions][borders]") {
  using microtiles::union_border;
  auto sq = [](int u0, int v0, int u1, int v1) {
    return std::vector<P2>{{Rational(u0), Rational(v0)}, {Rational(u1), Rational(v0)},
                           {Rational(u1), Rational(v1)}, {Rational(u0), Rational(v1)}};
  };
  std::vector<std::pair<P2, P2>> border;
  // [0,2]x[0,1] as two unit squares: the shared side x = 1 cancels and the bottom and top runs
  // merge, so the border is the rectangle's 4 sides, counterclockwise.
  REQUIRE(union_border({sq(0, 0, 1, 1), sq(1, 0, 2, 1)}, &border));
  std::sort(border.begin(), border.end());
  const std::vector<std::pair<P2, P2>> rectangle = {{{0, 0}, {2, 0}}, {{0, 1}, {0, 0}}, {{2, 0}, {2, 1}}, {{2, 1}, {0, 1}}};
  CHECK(border == rectangle);
  // A T-junction: [0,2]x[0,1] whole below two unit squares on top. The long top side of the
  // bottom square cancels against both short sides; the result is the 2x2 square's 4 sides.
  REQUIRE(union_border({sq(0, 0, 2, 1), sq(0, 1, 1, 2), sq(1, 1, 2, 2)}, &border));
  CHECK(border.size() == 4);
  // An L (three unit squares): 6 sides.
  REQUIRE(union_border({sq(0, 0, 1, 1), sq(1, 0, 2, 1), sq(0, 1, 1, 2)}, &border));
  CHECK(border.size() == 6);
  // Overlapping interiors are detected where one side is covered twice.
  CHECK_FALSE(union_border({sq(0, 0, 2, 1), sq(0, 0, 1, 1)}, &border));
}

// Two routes to the union of disjoint convex pieces: built from the border loop, or by CGAL's
// union (from_polygons). Equal sets have empty symmetric differences; the loop route is taken
// for one simple loop, and the others (a hole, two pieces touching at a corner) fall back.
TEST_CASE("from_disjoint_convex agrees with the union of the pieces", "[regions][borders]") {
  auto sq = [](int u0, int v0, int u1, int v1) {
    return std::vector<P2>{{Rational(u0), Rational(v0)}, {Rational(u1), Rational(v0)},
                           {Rational(u1), Rational(v1)}, {Rational(u0), Rational(v1)}};
  };
  const std::vector<std::pair<std::string, std::vector<std::vector<P2>>>> cases = {
      {"two triangles of a square", {{{0, 0}, {1, 0}, {1, 1}}, {{0, 0}, {1, 1}, {0, 1}}}},
      {"a T-junction", {sq(0, 0, 2, 1), sq(0, 1, 1, 2), sq(1, 1, 2, 2)}},
      {"an L", {sq(0, 0, 1, 1), sq(1, 0, 2, 1), sq(0, 1, 1, 2)}},
      {"a ring (one hole)", {sq(0, 0, 3, 1), sq(0, 2, 3, 3), sq(0, 1, 1, 2), sq(2, 1, 3, 2)}},
      {"corners touching", {sq(0, 0, 1, 1), sq(1, 1, 2, 2)}},
      {"apart", {sq(0, 0, 1, 1), sq(2, 0, 3, 1)}},
  };
  for (const auto& [name, pieces] : cases) {
    DYNAMIC_SECTION(name) {
      const RatPolygonSet fast = RatPolygonSet::from_disjoint_convex(pieces), slow = RatPolygonSet::from_polygons(pieces);
      RatPolygonSet d = fast;
      d.symmetric_difference(slow);
      CHECK(d.empty());
      CHECK_FALSE(fast.empty());
      // The same corners either way (what the erosion keys are built from).
      auto sorted = [](std::vector<std::pair<P2, P2>> e) {
        std::sort(e.begin(), e.end());
        return e;
      };
      CHECK(sorted(fast.boundary_edges()) == sorted(slow.boundary_edges()));
    }
  }
}

// forms_triangulation (one constrained triangulation, O(n log n)) against the definition it
// replaces in make_conforming: every edge and segment meets every triangle in nothing, a vertex or
// a whole edge (all pairs, exact). Random triangles on a 4 x 4 grid of points, so that shared
// vertices, shared edges, T-junctions, overlaps and crossings all occur often.
#include "geometry/chart.hpp"
#include "geometry/polygon_sets.hpp"
#include "util/splitmix64.hpp"

namespace {
bool conforms_pairwise(const microtiles::P2& p, const microtiles::P2& q, const std::array<microtiles::P2, 3>& t) {
  using microtiles::P2;
  auto is_vertex = [&](const P2& x) { return x == t[0] || x == t[1] || x == t[2]; };
  if (is_vertex(p) && is_vertex(q)) return true;
  microtiles::Rational lo = 0, hi = 1;
  if (!microtiles::range_in_triangle(p, q, t, lo, hi)) return true;
  auto at = [&](const microtiles::Rational& s) { return P2{p.u + s * (q.u - p.u), p.v + s * (q.v - p.v)}; };
  return is_vertex(at(lo)) && is_vertex(at(hi));
}
}  // namespace

TEST_CASE("forms_triangulation agrees with the pairwise conformity test", "[regions][conforming]") {
  using namespace microtiles;
  uint64_t state = 7;
  auto next = [&](int n) { return static_cast<int>(splitmix64(state++) % uint64_t(n)); };
  int yes = 0, no = 0;
  for (int round = 0; round < 400; ++round) {
    std::vector<std::array<P2, 3>> tris;
    const int n = 1 + next(4);
    // Half the rounds start from a conforming triangulation of grid cells (so "yes" is common).
    if (round % 2 == 0)
      for (int c = 0; c < 9; ++c)
        if (next(2)) {
          const Rational x = c % 3, y = c / 3;
          tris.push_back({P2{x, y}, P2{x + 1, y}, P2{x + 1, y + 1}});
          if (next(3)) tris.push_back({P2{x, y}, P2{x + 1, y + 1}, P2{x, y + 1}});
        }
    for (int k = 0; k < n && (round % 2 == 1 || next(3) == 0); ++k) {
      std::array<P2, 3> t;
      for (auto& p : t) p = P2{Rational(next(4)), Rational(next(4))};
      if (sgn(twice_area(t[0], t[1], t[2])) != 0) tris.push_back(t);
    }
    if (tris.empty()) continue;
    std::vector<std::pair<P2, P2>> segments;
    for (int k = next(3); k > 0; --k) segments.push_back({P2{Rational(next(4)), Rational(next(4))}, P2{Rational(next(4)), Rational(next(4))}});
    bool pairwise = true;
    std::vector<std::pair<P2, P2>> tests = segments;
    for (const auto& t : tris)
      for (int i = 0; i < 3; ++i) tests.push_back({t[i], t[(i + 1) % 3]});
    for (const auto& [p, q] : tests)
      for (const auto& t : tris) pairwise = pairwise && conforms_pairwise(p, q, t);
    INFO("round " << round);
    CHECK(forms_triangulation(tris, segments) == pairwise);
    (pairwise ? yes : no)++;
  }
  // Both answers must have been exercised, or the comparison says little.
  CHECK(yes > 40);
  CHECK(no > 40);
}

TEST_CASE("forms_triangulation: hand-made cases", "[regions][conforming]") {
  using namespace microtiles;
  const std::array<P2, 3> t{P2{0, 0}, P2{2, 0}, P2{0, 2}};
  // Two segments crossing at (4, 4), away from the triangle: still conforming.
  CHECK(forms_triangulation({t}, {{P2{3, 3}, P2{5, 5}}, {P2{3, 5}, P2{5, 3}}}));
  // A segment along the hypotenuse, and one from corner to corner: conforming.
  CHECK(forms_triangulation({t}, {{P2{2, 0}, P2{0, 2}}, {P2{0, 0}, P2{2, 0}}}));
  // A point inside, a point on an edge, a segment through: not.
  CHECK_FALSE(forms_triangulation({t}, {{P2{Rational(1, 2), Rational(1, 2)}, P2{Rational(1, 2), Rational(1, 2)}}}));
  CHECK_FALSE(forms_triangulation({t}, {{P2{1, 0}, P2{1, 0}}}));
  CHECK_FALSE(forms_triangulation({t}, {{P2{-1, 1}, P2{3, 1}}}));
  // A T-junction: (1, 1) is a corner of the second triangle and inside the first's hypotenuse.
  CHECK_FALSE(forms_triangulation({t, {P2{2, 0}, P2{2, 2}, P2{1, 1}}}, {}));
  // Two triangles sharing the hypotenuse: conforming.
  CHECK(forms_triangulation({t, {P2{2, 0}, P2{2, 2}, P2{0, 2}}}, {}));
}
