// Rational affine charts of planes and exact 2D rational primitives (internal, light).
#pragma once
#include <array>
#include <vector>

#include "microtiles/features.hpp"

namespace microtiles {

struct P2 {
  Rational u, v;
};
inline bool operator==(const P2& a, const P2& b) { return a.u == b.u && a.v == b.v; }
inline bool operator<(const P2& a, const P2& b) { return a.u != b.u ? a.u < b.u : a.v < b.v; }

// Twice the signed area of the triangle (a, b, c) and of a polygon (> 0 counterclockwise).
inline Rational twice_area(const P2& a, const P2& b, const P2& c) {
  return (b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u);
}
inline Rational twice_area(const std::vector<P2>& poly) {
  Rational s = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const P2 &p = poly[i], &q = poly[(i + 1) % poly.size()];
    s += p.u * q.v - q.u * p.v;
  }
  return s;
}

// a u + b v + c = 0 (c exact rational).
struct Line2 {
  Rational a, b, c;
};

// X(u, v) = o + u ea + v eb: the plane n.x = d parametrised by the two coordinates other than the
// dominant axis of n. Exact and invertible on the plane; not isometric (circles become ellipses).
struct PlaneChart {
  Plane plane;
  int drop = 2;          // the eliminated coordinate
  Vec3 o, ea, eb;

  explicit PlaneChart(const Plane& p);
  PlaneChart() = default;
  Vec3 to3d(const P2& p) const { return o + p.u * ea + p.v * eb; }
  P2 to2d(const Vec3& x) const;  // x must lie on the plane (or is projected along the drop axis)
  // Orthogonal projection onto the plane followed by to2d.
  P2 project(const Vec3& x) const;
  // The linear form x -> g . x + k as a function of (u, v): returns (a, b, c) with
  // a u + b v + c = g . X(u, v) + k.
  Line2 linear(const Vec3& g, const Rational& k) const;
  // Area of a unit square of chart coordinates, squared (3D area = chart area * sqrt(this)).
  Rational area_scale2() const { return norm2(cross(ea, eb)); }
};

// Conic r u^2 + s v^2 + t u v + p u + q v + w (same letters as CGAL's r, s, t, u, v, w).
struct Conic2 {
  Rational r, s, t, p, q, w;
};

// |X(u,v) - c|^2 - rr as a conic in chart coordinates.
Conic2 sphere_section(const PlaneChart& ch, const Vec3& c, const Rational& rr);
// dist^2(X(u,v), line(p, d)) - rr.
Conic2 cylinder_section(const PlaneChart& ch, const Vec3& p, const Vec3& d, const Rational& rr);

}  // namespace microtiles

namespace microtiles {

// Cuts the parameter range [lo, hi] to c0 + t c1 >= 0; false when nothing is left.
bool keep_nonnegative(const Rational& c0, const Rational& c1, Rational& lo, Rational& hi);
// Cuts [lo, hi] to the parameters t of a + t (b - a) inside the closed triangle t (one chart);
// false when nothing is left (or t has no area).
bool range_in_triangle(const P2& a, const P2& b, const std::array<P2, 3>& t, Rational& lo, Rational& hi);

// An axis box of a chart; regions inside boxes with disjoint interiors cannot meet.
struct ChartBox {
  P2 lo, hi;
  bool interiors_meet(const ChartBox& o) const {
    return lo.u < o.hi.u && o.lo.u < hi.u && lo.v < o.hi.v && o.lo.v < hi.v;
  }
  bool meets(const ChartBox& o) const {  // the closed boxes share a point
    return lo.u <= o.hi.u && o.lo.u <= hi.u && lo.v <= o.hi.v && o.lo.v <= hi.v;
  }
  ChartBox join(const ChartBox& o) const {
    ChartBox b = *this;
    if (o.lo.u < b.lo.u) b.lo.u = o.lo.u;
    if (o.lo.v < b.lo.v) b.lo.v = o.lo.v;
    if (o.hi.u > b.hi.u) b.hi.u = o.hi.u;
    if (o.hi.v > b.hi.v) b.hi.v = o.hi.v;
    return b;
  }
  ChartBox meet(const ChartBox& o) const {
    ChartBox b = *this;
    if (o.lo.u > b.lo.u) b.lo.u = o.lo.u;
    if (o.lo.v > b.lo.v) b.lo.v = o.lo.v;
    if (o.hi.u < b.hi.u) b.hi.u = o.hi.u;
    if (o.hi.v < b.hi.v) b.hi.v = o.hi.v;
    return b;
  }
};
ChartBox chart_box(const std::vector<P2>& poly);
ChartBox chart_box(const std::vector<std::array<P2, 3>>& tris);

// The border of the union of convex polygons with pairwise disjoint interiors (each given
// counterclockwise) as directed edges with the union on their left, every maximal straight run
// one edge. Shared pieces cancel (two neighbours run along them in opposite directions). False
// when some piece is covered twice from one side, i.e. the interiors were not disjoint.
bool union_border(const std::vector<std::vector<P2>>& convex_ccw, std::vector<std::pair<P2, P2>>* border);

}  // namespace microtiles
