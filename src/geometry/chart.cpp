#include "geometry/chart.hpp"
#include <algorithm>
#include <map>

namespace microtiles {

PlaneChart::PlaneChart(const Plane& p) : plane(p) {
  drop = 0;
  for (int k = 1; k < 3; ++k)
    if (abs(p.n[k]) > abs(p.n[drop])) drop = k;
  int iu = (drop + 1) % 3, iv = (drop + 2) % 3;
  // n[iu] u + n[iv] v + n[drop] z = d  =>  z = (d - n[iu] u - n[iv] v) / n[drop].
  o = Vec3();
  o[drop] = p.d / p.n[drop];
  ea = Vec3();
  ea[iu] = 1;
  ea[drop] = -p.n[iu] / p.n[drop];
  eb = Vec3();
  eb[iv] = 1;
  eb[drop] = -p.n[iv] / p.n[drop];
}

P2 PlaneChart::to2d(const Vec3& x) const {
  int iu = (drop + 1) % 3, iv = (drop + 2) % 3;
  return {x[iu], x[iv]};
}

P2 PlaneChart::project(const Vec3& x) const {
  Rational s = (plane.d - dot(plane.n, x)) / norm2(plane.n);
  return to2d(x + s * plane.n);
}

Line2 PlaneChart::linear(const Vec3& g, const Rational& k) const {
  return {dot(g, ea), dot(g, eb), dot(g, o) + k};
}

Conic2 sphere_section(const PlaneChart& ch, const Vec3& c, const Rational& rr) {
  Vec3 w = ch.o - c;
  return {norm2(ch.ea), norm2(ch.eb), 2 * dot(ch.ea, ch.eb), 2 * dot(ch.ea, w), 2 * dot(ch.eb, w),
          norm2(w) - rr};
}

Conic2 cylinder_section(const PlaneChart& ch, const Vec3& p, const Vec3& d, const Rational& rr) {
  Conic2 c = sphere_section(ch, p, rr);
  // subtract ((X - p) . d)^2 / |d|^2 with (X - p) . d = k0 + k1 u + k2 v.
  Rational dd = norm2(d);
  Rational k0 = dot(ch.o - p, d), k1 = dot(ch.ea, d), k2 = dot(ch.eb, d);
  c.r -= k1 * k1 / dd;
  c.s -= k2 * k2 / dd;
  c.t -= 2 * k1 * k2 / dd;
  c.p -= 2 * k0 * k1 / dd;
  c.q -= 2 * k0 * k2 / dd;
  c.w -= k0 * k0 / dd;
  return c;
}

}  // namespace microtiles

namespace microtiles {

bool union_border(const std::vector<std::vector<P2>>& convex_ccw, std::vector<std::pair<P2, P2>>* border) {
  // Per supporting line (direction (1, s) or (0, 1), offset cross(dir, p)): the pieces of edges
  // on it as parameter intervals t = dot(dir, p), +1 along dir and -1 against it.
  struct Line {
    bool vertical;
    Rational slope, offset;
    bool operator<(const Line& o) const {
      if (vertical != o.vertical) return vertical < o.vertical;
      if (slope != o.slope) return slope < o.slope;
      return offset < o.offset;
    }
  };
  std::map<Line, std::vector<std::pair<std::pair<Rational, Rational>, int>>> on_line;
  std::map<Line, std::map<Rational, P2>> points;
  for (const auto& poly : convex_ccw)
    for (size_t i = 0; i < poly.size(); ++i) {
      const P2 &a = poly[i], &b = poly[(i + 1) % poly.size()];
      const Rational du = b.u - a.u, dv = b.v - a.v;
      if (sgn(du) == 0 && sgn(dv) == 0) continue;
      Line l{sgn(du) == 0, 0, 0};
      P2 dir{l.vertical ? Rational(0) : Rational(1), l.vertical ? Rational(1) : dv / du};
      l.slope = dir.v;
      l.offset = dir.u * a.v - dir.v * a.u;
      const int along = l.vertical ? sgn(dv) : sgn(du);
      const Rational ta = dir.u * a.u + dir.v * a.v, tb = dir.u * b.u + dir.v * b.v;
      on_line[l].push_back({along > 0 ? std::make_pair(ta, tb) : std::make_pair(tb, ta), along});
      points[l].emplace(ta, a);
      points[l].emplace(tb, b);
    }
  border->clear();
  for (const auto& [l, pieces] : on_line) {
    const auto& at = points[l];
    std::vector<Rational> ts;
    for (const auto& [t, p] : at) ts.push_back(t);
    // Net direction on each elementary interval between consecutive parameters.
    std::vector<int> net(ts.size(), 0);
    for (const auto& [iv, along] : pieces) {
      const size_t i0 = std::lower_bound(ts.begin(), ts.end(), iv.first) - ts.begin();
      const size_t i1 = std::lower_bound(ts.begin(), ts.end(), iv.second) - ts.begin();
      for (size_t i = i0; i < i1; ++i) net[i] += along;
    }
    for (size_t i = 0; i + 1 < ts.size();) {
      if (net[i] < -1 || net[i] > 1) return false;
      if (net[i] == 0) {
        ++i;
        continue;
      }
      size_t j = i;
      while (j + 1 < ts.size() && net[j] == net[i]) ++j;
      const P2 &s = at.at(ts[i]), &e = at.at(ts[j]);
      border->push_back(net[i] > 0 ? std::make_pair(s, e) : std::make_pair(e, s));
      i = j;
    }
  }
  return true;
}

// Cuts the parameter range [lo, hi] to c0 + t c1 >= 0; false when nothing is left.
bool keep_nonnegative(const Rational& c0, const Rational& c1, Rational& lo, Rational& hi) {
  if (sgn(c1) == 0) return sgn(c0) >= 0;
  const Rational t = -c0 / c1;
  if (sgn(c1) > 0) {
    if (t > lo) lo = t;
  } else if (t < hi) {
    hi = t;
  }
  return lo <= hi;
}

// Cuts [lo, hi] to the parameters t of a + t (b - a) inside the closed triangle t (one chart);
// false when nothing is left.
bool range_in_triangle(const P2& a, const P2& b, const std::array<P2, 3>& t, Rational& lo, Rational& hi) {
  const int o = sgn(twice_area(t[0], t[1], t[2]));
  if (o == 0) return false;
  for (int k = 0; k < 3; ++k) {
    const P2 &p = t[k], &q = t[(k + 1) % 3];
    const Rational eu = q.u - p.u, ev = q.v - p.v;
    const Rational c0 = eu * (a.v - p.v) - ev * (a.u - p.u);  // cross(q - p, a - p)
    const Rational c1 = eu * (b.v - a.v) - ev * (b.u - a.u);  // cross(q - p, b - a)
    if (!keep_nonnegative(o * c0, o * c1, lo, hi)) return false;
  }
  return true;
}

ChartBox chart_box(const std::vector<P2>& poly) {
  ChartBox b{poly[0], poly[0]};
  for (const P2& p : poly) {
    if (p.u < b.lo.u) b.lo.u = p.u;
    if (p.v < b.lo.v) b.lo.v = p.v;
    if (p.u > b.hi.u) b.hi.u = p.u;
    if (p.v > b.hi.v) b.hi.v = p.v;
  }
  return b;
}

ChartBox chart_box(const std::vector<std::array<P2, 3>>& tris) {
  ChartBox b = chart_box({tris[0][0], tris[0][1], tris[0][2]});
  for (const auto& t : tris) b = b.join(chart_box({t[0], t[1], t[2]}));
  return b;
}

}  // namespace microtiles
