// Exact conic-arc regions: CGAL's conic traits over CORE (rational coefficients, algebraic
// points) with General_polygon_set_2. Every line is built from explicit coefficients
// a u + b v + c = 0 with c = c0 + c1 sqrt(q), which keeps CORE expressions shallow (fast).
#include "geometry/conic_regions.hpp"

#include "util/cancel.hpp"

#include <CGAL/CORE_algebraic_number_traits.h>
#include <CGAL/Arr_conic_traits_2.h>
#include <CGAL/Cartesian.h>
#include <CGAL/General_polygon_set_2.h>
#include <CGAL/Gps_traits_2.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <functional>
#include <list>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace microtiles {

namespace {
using Nt_traits = CGAL::CORE_algebraic_number_traits;
using BigRat = Nt_traits::Rational;
using Alg = Nt_traits::Algebraic;
using Rat_kernel = CGAL::Cartesian<BigRat>;
using Alg_kernel = CGAL::Cartesian<Alg>;
using Traits = CGAL::Arr_conic_traits_2<Rat_kernel, Alg_kernel, Nt_traits>;
using Point = Traits::Point_2;
using Curve = Traits::Curve_2;
using XCurve = Traits::X_monotone_curve_2;
using Gps_traits = CGAL::Gps_traits_2<Traits>;
using Polygon = Gps_traits::General_polygon_2;
using Pwh = Gps_traits::General_polygon_with_holes_2;
using Gps = CGAL::General_polygon_set_2<Gps_traits>;

const Traits& traits() {
  static thread_local Traits t;
  return t;
}

BigRat br(const Rational& q) { return BigRat(q.get_mpq_t()); }
Rational to_rational(const CORE::BigInt& z) { return Rational(mpz_class(z.get_mp())); }  // conic coefficients
Alg al(const Rational& q) { return Alg(br(q)); }

// The exact description of a straight border a u + b v + c + k sqrt(q) = 0 (a, b, c, q rational,
// q >= 0, k in {-1, 0, 1}), scaled so that the first non-zero of (a, b) is 1. CGAL keeps only the
// algebraic coefficients of a straight arc, so every region remembers the lines its borders lie
// on; boundaries.json needs them to print a straight arc exactly.
struct LineKey {
  Rational a, b, c, q;
  int k = 0;
  bool operator<(const LineKey& o) const {
    if (a != o.a) return a < o.a;
    if (b != o.b) return b < o.b;
    if (c != o.c) return c < o.c;
    if (k != o.k) return k < o.k;
    return q < o.q;
  }
  bool operator==(const LineKey& o) const { return a == o.a && b == o.b && c == o.c && k == o.k && q == o.q; }
};

LineKey line_key(const Rational& a, const Rational& b, const Rational& c, const Rational& q, int k) {
  const Rational s = 1 / (sgn(a) != 0 ? a : b);
  LineKey key{a * s, b * s, c * s, k != 0 ? q * s * s : Rational(0), k != 0 ? k * sgn(s) : 0};
  if (sgn(key.q) == 0) key.k = 0;
  return key;
}

using LineKeys = std::vector<LineKey>;  // sorted, unique

void merge_keys(LineKeys& into, const LineKeys& from) {
  if (from.empty()) return;
  LineKeys out;
  out.reserve(into.size() + from.size());
  std::set_union(into.begin(), into.end(), from.begin(), from.end(), std::back_inserter(out));
  into.swap(out);
}

// A line a u + b v + c0 + k sqrt(q) = 0, half-plane ">= 0".
struct ELine {
  Alg a, b, c;
  LineKey key;
};

struct EPoint {
  Alg x, y;
};

EPoint meet(const ELine& l, const ELine& m) {
  Alg det = l.a * m.b - m.a * l.b;
  return {(l.b * m.c - m.b * l.c) / det, (l.c * m.a - m.c * l.a) / det};
}

Alg eval(const ELine& h, const EPoint& p) { return h.a * p.x + h.b * p.y + h.c; }

// A convex polygon with, for each vertex i, the line of the edge from vertex i to vertex i+1.
struct ConvexPoly {
  std::vector<EPoint> v;
  std::vector<ELine> edge;
};

ConvexPoly box_poly(const P2& lo, const P2& hi) {
  ConvexPoly p;
  Alg x0 = al(lo.u), y0 = al(lo.v), x1 = al(hi.u), y1 = al(hi.v);
  p.v = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  // Edges ccw: bottom (v - y0 >= 0), right (x1 - u >= 0), top (y1 - v >= 0), left (u - x0 >= 0).
  p.edge = {{Alg(0), Alg(1), -y0, line_key(0, 1, -lo.v, 0, 0)},
            {Alg(-1), Alg(0), x1, line_key(-1, 0, hi.u, 0, 0)},
            {Alg(0), Alg(-1), y1, line_key(0, -1, hi.v, 0, 0)},
            {Alg(1), Alg(0), -x0, line_key(1, 0, -lo.u, 0, 0)}};
  return p;
}

void clip(ConvexPoly& P, const ELine& h) {
  ConvexPoly out;
  const size_t n = P.v.size();
  std::vector<int> s(n);
  for (size_t i = 0; i < n; ++i) s[i] = CGAL::sign(eval(h, P.v[i]));
  for (size_t i = 0; i < n; ++i) {
    size_t j = (i + 1) % n;
    if (s[i] >= 0) {
      if (s[j] >= 0) {
        out.v.push_back(P.v[i]);
        out.edge.push_back(P.edge[i]);
      } else if (s[i] > 0) {
        out.v.push_back(P.v[i]);
        out.edge.push_back(P.edge[i]);
        out.v.push_back(meet(P.edge[i], h));
        out.edge.push_back(h);
      } else {
        out.v.push_back(P.v[i]);
        out.edge.push_back(h);
      }
    } else if (s[j] > 0) {
      out.v.push_back(meet(P.edge[i], h));
      out.edge.push_back(P.edge[i]);
    }
  }
  P = std::move(out);
}

bool same_point(const EPoint& a, const EPoint& b) { return a.x == b.x && a.y == b.y; }

bool to_polygon(const ConvexPoly& P, Polygon* out, LineKeys* keys, LineKeys* cycle = nullptr) {
  // Drop repeated vertices (clipping through a vertex).
  std::vector<EPoint> v;
  std::vector<ELine> e;
  for (size_t i = 0; i < P.v.size(); ++i) {
    if (!v.empty() && same_point(v.back(), P.v[i])) {
      e.back() = P.edge[i];
      continue;
    }
    v.push_back(P.v[i]);
    e.push_back(P.edge[i]);
  }
  while (v.size() > 1 && same_point(v.front(), v.back())) {
    v.pop_back();
    e.pop_back();
  }
  if (v.size() < 3) return false;
  Polygon pg;
  for (size_t i = 0; i < v.size(); ++i) {
    const EPoint &a = v[i], &b = v[(i + 1) % v.size()];
    pg.push_back(XCurve(e[i].a, e[i].b, e[i].c, Point(a.x, a.y), Point(b.x, b.y)));
    keys->push_back(e[i].key);
  }
  *out = std::move(pg);
  if (cycle) {
    // The lines of the edges in ccw order, from the least: consecutive lines meet in the
    // vertices, so equal cycles are equal polygons.
    cycle->clear();
    for (const ELine& l : e) cycle->push_back(l.key);
    std::rotate(cycle->begin(), std::min_element(cycle->begin(), cycle->end()), cycle->end());
  }
  return true;
}

// The full ellipse r u^2 + s v^2 + t uv + p u + q v + w = 0 as a ccw polygon (interior < 0 side
// for our conics, which are |X - c|^2 - rr style forms with positive definite quadratic part).
bool ellipse_polygon(const Conic2& c, Polygon* out) {
  Curve cv(br(c.r), br(c.s), br(c.t), br(c.p), br(c.q), br(c.w));
  if (!cv.is_valid()) return false;
  std::vector<boost::variant<Point, XCurve>> parts;
  traits().make_x_monotone_2_object()(cv, std::back_inserter(parts));
  std::vector<XCurve> arcs;
  for (auto& o : parts)
    if (const XCurve* x = boost::get<XCurve>(&o)) arcs.push_back(*x);
  if (arcs.size() != 2) return false;
  auto cmp = traits().compare_y_at_x_right_2_object();
  XCurve lower = arcs[0], upper = arcs[1];
  if (cmp(lower, upper, lower.left()) == CGAL::LARGER) std::swap(lower, upper);
  auto opp = traits().construct_opposite_2_object();
  if (!lower.is_directed_right()) lower = opp(lower);
  if (upper.is_directed_right()) upper = opp(upper);
  Polygon pg;
  pg.push_back(lower);
  pg.push_back(upper);
  *out = std::move(pg);
  return true;
}

// The pieces of an r-neighbourhood as they are built. A consumer may take each piece as it comes
// and say when no more are wanted (done).
struct Accumulator {
  std::vector<Pwh> pieces;  // kept when there is no consumer
  LineKeys lines;           // unsorted until the end
  std::function<void(const Pwh&)> consume;
  bool done = false;
  void add(Pwh p) {
    if (done) return;
    check_stop();  // Ctrl-C between two pieces of a long erosion (src/util/cancel.hpp)
    if (consume)
      consume(p);
    else
      pieces.push_back(std::move(p));
  }
  void add(const Polygon& p) { add(Pwh(p)); }
  // A convex piece, once: the prism of a face's triangle at its border edge and that edge's
  // capsule often give the very same strip, and a union gains nothing from a copy (CGAL pays
  // for every overlapping curve with exact zero tests).
  std::set<LineKeys> convex_seen;
  void add_convex(const ConvexPoly& P) {
    Polygon pg;
    LineKeys cycle;
    if (to_polygon(P, &pg, &lines, &cycle) && convex_seen.insert(std::move(cycle)).second) add(pg);
  }
  void add(const Gps& g) {
    std::vector<Pwh> v;
    g.polygons_with_holes(std::back_inserter(v));
    for (Pwh& p : v) add(std::move(p));
  }
  void sort_lines() {
    std::sort(lines.begin(), lines.end());
    lines.erase(std::unique(lines.begin(), lines.end()), lines.end());
  }
};

// The half-plane sign (l + k sqrt(q)) >= 0 of the chart linear form l = a u + b v + c (q >= 0).
ELine eline(const Line2& l, const Rational& q = 0, int k = 0, int sign = 1) {
  const Alg root = k == 0 || sgn(q) == 0 ? Alg(0) : Alg(k) * CGAL::sqrt(al(q));
  const LineKey key = line_key(l.a, l.b, l.c, q, k);
  if (sign > 0) return {al(l.a), al(l.b), al(l.c) + root, key};
  return {-al(l.a), -al(l.b), -al(l.c) - root, key};
}

}  // namespace

struct ConicRegion::Impl {
  Gps set;
  LineKeys lines;  // the lines of its straight borders (a superset)
  // The exact u-range of the set (x extremes of x-monotone arcs are end points), computed on
  // demand for point tests; reset by every change of the set.
  mutable bool u_known = false;
  mutable std::optional<std::pair<Alg, Alg>> u_extent;  // nullopt for the empty set
  const std::optional<std::pair<Alg, Alg>>& u_range() const;
  void changed() { u_known = false; }
};

struct ConicRegion::Interval {
  Alg lo, hi;
};

ConicRegion::ConicRegion() : impl_(new Impl) {}
ConicRegion::~ConicRegion() = default;
ConicRegion::ConicRegion(const ConicRegion& o) : impl_(new Impl(*o.impl_)) {}
ConicRegion& ConicRegion::operator=(const ConicRegion& o) {
  if (this != &o) impl_.reset(new Impl(*o.impl_));
  return *this;
}
ConicRegion::ConicRegion(ConicRegion&&) noexcept = default;
ConicRegion& ConicRegion::operator=(ConicRegion&&) noexcept = default;

ConicRegion ConicRegion::from_rational(const RatPolygonSet& s) {
  ConicRegion out;
  std::vector<Pwh> pieces;
  for (const auto& poly : s.polygons()) {
    std::vector<Polygon> loops;
    for (const auto& loop : poly) {
      Polygon pg;
      for (size_t i = 0; i < loop.size(); ++i) {
        const P2 &a = loop[i], &b = loop[(i + 1) % loop.size()];
        Alg ax = al(a.u), ay = al(a.v), bx = al(b.u), by = al(b.v);
        // Line through a and b: (ay - by) u + (bx - ax) v + (ax by - bx ay) = 0.
        Rational la = a.v - b.v, lb = b.u - a.u, lc = a.u * b.v - b.u * a.v;
        pg.push_back(XCurve(al(la), al(lb), al(lc), Point(ax, ay), Point(bx, by)));
        out.impl_->lines.push_back(line_key(la, lb, lc, 0, 0));
      }
      loops.push_back(std::move(pg));
    }
    pieces.emplace_back(loops[0], loops.begin() + 1, loops.end());
  }
  if (!pieces.empty()) out.impl_->set.join(pieces.begin(), pieces.end());
  auto& keys = out.impl_->lines;
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return out;
}

namespace {
void collect_near(const PlaneChart& ch, const NearInput& in, const Rational& r2, const P2& lo, const P2& hi,
                  const Box3* reach, Accumulator& acc) {
  const Vec3& n = ch.plane.n;
  const Rational nn = norm2(n);
  auto height2 = [&](const Vec3& x) -> Rational {  // squared distance of x to the chart's plane
    Rational e = dot(n, x) - ch.plane.d;
    return e * e / nn;
  };

  // Prisms of flat triangles: inside the three side planes, |n_s . X - d_s| < r |n_s|.
  // First: when a consumer stops early (subtract_near), a slab has usually covered everything.
  for (const auto& [pl, tri] : in.prisms) {
    if (acc.done) return;
    Line2 cap = ch.linear(pl.n, -pl.d);
    ConvexPoly P = box_poly(lo, hi);
    if (sgn(cap.a) == 0 && sgn(cap.b) == 0) {
      if (cap.c * cap.c >= r2 * norm2(pl.n)) continue;  // parallel plane farther than r
    } else {
      const Rational off2 = r2 * norm2(pl.n);
      clip(P, eline(cap, off2, 1));
      clip(P, eline(cap, off2, -1, -1));
    }
    bool empty = false;
    for (int i = 0; i < 3 && !empty; ++i) {
      const Vec3 &a = tri[i], &b = tri[(i + 1) % 3], &c = tri[(i + 2) % 3];
      Vec3 m = cross(b - a, pl.n);
      if (sgn(dot(m, c - a)) < 0) m = -m;
      Line2 side = ch.linear(m, -dot(m, a));
      if (sgn(side.a) == 0 && sgn(side.b) == 0) {
        // The side plane is parallel to the chart's plane. When it is that plane, the points there
        // lie over the edge (a, b), within r of it where the cap allows: keep them. The edge may be
        // a diagonal inside Δ, with no capsule of its own to cover them.
        if (sgn(side.c) < 0) empty = true;
        continue;
      }
      clip(P, eline(side));
      if (P.v.size() < 3) empty = true;
    }
    if (!empty) acc.add_convex(P);
  }

  // Balls, each centre once (segments share their end points).
  std::set<Vec3> centres;
  auto ball = [&](const Vec3& c) {
    if (height2(c) >= r2) return;
    if (reach) {
      Rational d2 = 0;  // squared distance from c to the box
      for (int k = 0; k < 3; ++k) {
        Rational e = c[k] < reach->lo[k] ? reach->lo[k] - c[k] : (c[k] > reach->hi[k] ? c[k] - reach->hi[k] : Rational(0));
        d2 += e * e;
      }
      if (d2 >= r2) return;
    }
    if (!centres.insert(c).second) return;
    Polygon pg;
    if (ellipse_polygon(sphere_section(ch, c, r2), &pg)) acc.add(pg);
  };
  for (const Vec3& p : in.points) ball(p);

  // Capsules: the cylinder part between the end planes, plus the end balls.
  for (const auto& [p, q] : in.segments) {
    if (acc.done) return;
    ball(p);
    ball(q);
    Vec3 d = q - p;
    Rational dd = norm2(d);
    Line2 s0 = ch.linear(d, -dot(d, p));       // (X - p) . d >= 0
    Line2 s1 = ch.linear(-d, dot(d, q));       // (q - X) . d >= 0
    if (sgn(dot(d, n)) == 0) {
      // Segment parallel to the plane: |(X - p) . e| < sqrt((r^2 - h^2) |e|^2), e = n x d.
      Rational h2 = height2(p);
      if (h2 >= r2) continue;
      Vec3 e = cross(n, d);
      Line2 le = ch.linear(e, -dot(e, p));
      const Rational off2 = (r2 - h2) * norm2(e);
      ConvexPoly P = box_poly(lo, hi);
      clip(P, eline(s0));
      clip(P, eline(s1));
      clip(P, eline(le, off2, 1));       // le + off >= 0
      clip(P, eline(le, off2, -1, -1));  // off - le >= 0
      acc.add_convex(P);
    } else if (parallel(d, n)) {
      // Perpendicular segment: a disk where the plane crosses the open segment.
      Rational along = dot(ch.o - p, d);  // (X - p) . d is constant on the plane
      if (sgn(along) <= 0 || along >= dd) continue;
      Polygon pg;
      if (ellipse_polygon(cylinder_section(ch, p, d, r2), &pg)) acc.add(pg);
    } else {
      Polygon ell;
      if (!ellipse_polygon(cylinder_section(ch, p, d, r2), &ell)) continue;
      ConvexPoly P = box_poly(lo, hi);
      clip(P, eline(s0));
      clip(P, eline(s1));
      Polygon strip;
      if (!to_polygon(P, &strip, &acc.lines)) continue;
      Gps g(ell);
      g.intersection(strip);
      acc.add(g);
    }
  }
}
}  // namespace

ConicRegion ConicRegion::near(const PlaneChart& ch, const NearInput& in, const Rational& r2,
                              const P2& lo, const P2& hi, const Box3* reach) {
  Accumulator acc;
  collect_near(ch, in, r2, lo, hi, reach, acc);
  ConicRegion out;
  if (!acc.pieces.empty()) out.impl_->set.join(acc.pieces.begin(), acc.pieces.end());
  acc.sort_lines();
  out.impl_->lines = std::move(acc.lines);
  return out;
}

void ConicRegion::subtract_near(const PlaneChart& ch, const NearInput& in, const Rational& r2, const P2& lo,
                                const P2& hi, const Box3* reach) {
  // this \ (A_1 ∪ ... ∪ A_n) = ((this \ A_1) \ A_2) ...: piece by piece, stopping when nothing is
  // left. A failed motion's window region is usually gone after a few slabs, and the set shrinks
  // with every piece, which costs less than the union of overlapping pieces (keep: 2.73 -> 2.46 s
  // on one thread against the first three one by one and then the union of the rest).
  Accumulator acc;
  acc.consume = [&](const Pwh& p) {
    impl_->set.difference(p);
    acc.done = impl_->set.is_empty();
  };
  collect_near(ch, in, r2, lo, hi, reach, acc);
  acc.sort_lines();
  merge_keys(impl_->lines, acc.lines);
  impl_->changed();
}

void ConicRegion::join(const ConicRegion& o) {
  impl_->set.join(o.impl_->set);
  impl_->changed();
  merge_keys(impl_->lines, o.impl_->lines);
}
void ConicRegion::join_all(const std::vector<const ConicRegion*>& parts) {
  std::vector<Pwh> pieces;
  impl_->set.polygons_with_holes(std::back_inserter(pieces));
  for (const ConicRegion* p : parts) {
    p->impl_->set.polygons_with_holes(std::back_inserter(pieces));
    merge_keys(impl_->lines, p->impl_->lines);
  }
  Gps joined;
  joined.join(pieces.begin(), pieces.end());
  impl_->set = std::move(joined);
  impl_->changed();
}
void ConicRegion::intersect(const ConicRegion& o) {
  impl_->set.intersection(o.impl_->set);
  impl_->changed();
  merge_keys(impl_->lines, o.impl_->lines);
}
void ConicRegion::difference(const ConicRegion& o) {
  impl_->set.difference(o.impl_->set);
  impl_->changed();
  merge_keys(impl_->lines, o.impl_->lines);
}
bool ConicRegion::do_intersect(const ConicRegion& o) const { return impl_->set.do_intersect(o.impl_->set); }
bool ConicRegion::empty() const { return impl_->set.is_empty(); }

namespace {
// A rational box holding an x-monotone arc: certified enclosures of its ends (it spans their
// u-range) and, for a curved arc, the v-range of its whole ellipse: the roots of the
// discriminant in u, (t v + p)^2 - 4 r (s v^2 + q v + w) >= 0.
ChartBox arc_box(const XCurve& e) {
  const auto su = CGAL::to_interval(e.source().x()), sv = CGAL::to_interval(e.source().y());
  const auto tu = CGAL::to_interval(e.target().x()), tv = CGAL::to_interval(e.target().y());
  ChartBox b{{Rational(std::min(su.first, tu.first)), Rational(std::min(sv.first, tv.first))},
             {Rational(std::max(su.second, tu.second)), Rational(std::max(sv.second, tv.second))}};
  if (e.orientation() == CGAL::COLLINEAR) return b;
  const Rational r = to_rational(e.r()), s = to_rational(e.s()), t = to_rational(e.t()), p = to_rational(e.u()),
                 q = to_rational(e.v()), w = to_rational(e.w());
  const Rational A = t * t - 4 * r * s, B = 2 * t * p - 4 * r * q, C = p * p - 4 * r * w;
  if (sgn(A) >= 0) throw std::logic_error("internal error: a curved border that is no ellipse");
  const Rational centre = -B / (2 * A), half = sqrt_upper(B * B - 4 * A * C) / (2 * abs(A));
  if (centre - half < b.lo.v) b.lo.v = centre - half;
  if (centre + half > b.hi.v) b.hi.v = centre + half;
  return b;
}
}  // namespace

bool ConicRegion::outer_box(P2* lo, P2* hi) const {
  bool any = false;
  ChartBox all;
  std::list<Pwh> res;
  impl_->set.polygons_with_holes(std::back_inserter(res));
  for (const Pwh& pwh : res)
    for (auto e = pwh.outer_boundary().curves_begin(); e != pwh.outer_boundary().curves_end(); ++e) {
      all = any ? all.join(arc_box(*e)) : arc_box(*e);
      any = true;
    }
  if (any) {
    *lo = all.lo;
    *hi = all.hi;
  }
  return any;
}

namespace {
// The bounded faces of g's arrangement that g contains, each as a set of its own. CGAL joins
// contained faces that touch at a vertex into one polygon with holes (its boundary pinched
// there), but a tile is a connected open set (SPEC §1): faces meeting at a point are apart.
std::vector<Gps> contained_faces(Gps g) {
  int count = 0;
  for (auto f = g.arrangement().faces_begin(); f != g.arrangement().faces_end(); ++f)
    if (f->contained() && !f->is_unbounded()) ++count;
  if (count <= 1) return {std::move(g)};
  std::vector<Gps> out;
  for (int keep = 0; keep < count; ++keep) {
    Gps one = g;  // a copy of the arrangement lists its faces in the same order
    int k = 0;
    for (auto f = one.arrangement().faces_begin(); f != one.arrangement().faces_end(); ++f)
      if (f->contained() && !f->is_unbounded()) f->set_contained(k++ == keep);
    one.remove_redundant_edges();
    out.push_back(std::move(one));
  }
  return out;
}
}  // namespace

std::vector<ConicRegion> ConicRegion::components() const {
  std::list<Pwh> res;
  impl_->set.polygons_with_holes(std::back_inserter(res));
  std::vector<ConicRegion> out;
  for (const Pwh& p : res) {
    Gps whole;
    whole.insert(p);
    for (Gps& face : contained_faces(std::move(whole))) {
      ConicRegion c;
      c.impl_->set = std::move(face);
      c.impl_->lines = impl_->lines;
      out.push_back(std::move(c));
    }
  }
  return out;
}

namespace {
template <class F>
void for_each_loop(const Gps& g, F f) {
  std::list<Pwh> res;
  g.polygons_with_holes(std::back_inserter(res));
  int k = 0;
  for (const Pwh& p : res) {
    f(k, p.outer_boundary(), true);
    for (auto h = p.holes_begin(); h != p.holes_end(); ++h) f(k, *h, false);
    ++k;
  }
}

}  // namespace

namespace {
// A conic arc as a piece of the ellipse X = c + sqrt(kk) L^-T (cos th, sin th), Q = L L^T
// (Cholesky, Q the quadratic part scaled to a positive definite matrix), th from th0 by dth (its
// sign the arc's orientation). Doubles: display only. False when the arc is straight or its conic
// is not an ellipse (never built by this module).
struct EllipseArc {
  double cx, cy, kk, l11, l21, l22, th0, dth;
  // X'(th) in the chart.
  std::array<double, 2> tangent(double th) const {
    const double r = std::sqrt(kk), eu = -std::sin(th), ev = std::cos(th);
    return {r * (eu / l11 - l21 * ev / (l11 * l22)), r * ev / l22};
  }
  // The parameter of the point X (cos th, sin th) ~ L^T (X - c), and the point of parameter th.
  double angle(double x, double y) const {
    const double px = x - cx, py = y - cy;
    return std::atan2(l22 * py, l11 * px + l21 * py);
  }
  std::array<double, 2> at(double th) const {
    const double r = std::sqrt(kk), py = r * std::sin(th) / l22;
    return {cx + (r * std::cos(th) - l21 * py) / l11, cy + py};
  }
};
// The ellipse r u^2 + s v^2 + t uv + p u + q v + w = 0 (k in that order) as c, kk and L; false
// unless it is a real ellipse.
bool ellipse_params(std::array<double, 6> k, EllipseArc* e) {
  double big = 0;
  for (double x : k) big = std::max(big, std::fabs(x));
  if (k[0] < 0) big = -big;  // the same conic with a positive definite Q (CGAL may store -Q)
  for (double& x : k) x /= big;
  const double a = k[0], b = k[2] / 2, d = k[1];  // Q = [[a, b], [b, d]]
  const double det = a * d - b * b;
  if (!(det > 0)) return false;
  // Centre: Q c = -(u, v) / 2; then (X - c)^T Q (X - c) = kk with kk = -(w + (u cx + v cy) / 2).
  e->cx = (-k[3] / 2 * d + k[4] / 2 * b) / det;
  e->cy = (-k[4] / 2 * a + k[3] / 2 * b) / det;
  e->kk = -(k[5] + (k[3] * e->cx + k[4] * e->cy) / 2);
  if (!(e->kk > 0) || !(a > 0)) return false;
  e->l11 = std::sqrt(a);
  e->l21 = b / e->l11;
  e->l22 = std::sqrt(d - e->l21 * e->l21);
  return true;
}

bool ellipse_arc(const XCurve& c, EllipseArc* e) {
  if (c.orientation() == CGAL::COLLINEAR) return false;
  if (!ellipse_params({CGAL::to_double(c.r()), CGAL::to_double(c.s()), CGAL::to_double(c.t()),
                       CGAL::to_double(c.u()), CGAL::to_double(c.v()), CGAL::to_double(c.w())},
                      e))
    return false;
  e->th0 = e->angle(CGAL::to_double(c.source().x()), CGAL::to_double(c.source().y()));
  e->dth = e->angle(CGAL::to_double(c.target().x()), CGAL::to_double(c.target().y())) - e->th0;
  const double two_pi = 2 * std::acos(-1.0);
  if (c.orientation() == CGAL::COUNTERCLOCKWISE) {
    while (e->dth <= 0) e->dth += two_pi;
  } else {
    while (e->dth >= 0) e->dth -= two_pi;
  }
  return true;
}

// (1/2) closed integral of (x dy - y dx) along one arc, source to target, in closed form: for a
// segment (1/2) X0 x X1; for an elliptic arc (1/2) c x (X1 - X0) + (1/2) det M (th1 - th0),
// det M = kk / sqrt(det Q). Display only (doubles), but free of the chord error that a polyline
// leaves at vertical tangents (~1e-7 on a quarter circle of radius 1/4).
double green_area(const XCurve& c) {
  const double x0 = CGAL::to_double(c.source().x()), y0 = CGAL::to_double(c.source().y());
  const double x1 = CGAL::to_double(c.target().x()), y1 = CGAL::to_double(c.target().y());
  const double chord = 0.5 * (x0 * y1 - x1 * y0);
  if (c.orientation() == CGAL::COLLINEAR) return chord;
  EllipseArc e;
  if (!ellipse_arc(c, &e)) {
    std::vector<std::pair<double, double>> ap;
    c.polyline_approximation(4096, std::back_inserter(ap));
    if (!c.is_directed_right()) std::reverse(ap.begin(), ap.end());
    double sum = 0;
    for (size_t i = 0; i + 1 < ap.size(); ++i) sum += 0.5 * (ap[i].first * ap[i + 1].second - ap[i + 1].first * ap[i].second);
    return sum;
  }
  const double det_m = e.kk / (e.l11 * e.l22);  // sqrt(det Q) = l11 l22
  return 0.5 * (e.cx * (y1 - y0) - e.cy * (x1 - x0)) + 0.5 * det_m * e.dth;
}

// The 3D length of one arc in the chart `ch`: the chord of a segment; for an elliptic arc the
// integral of |X'(th)| (mapped to 3D) by 8-point Gauss-Legendre on pieces of at most pi/8, far
// below 1e-12 relative for these smooth integrands. Display only (doubles).
double arc_length(const XCurve& c, const PlaneChart& ch) {
  std::array<double, 3> ea, eb;
  for (int k = 0; k < 3; ++k) {
    ea[k] = ch.ea[k].get_d();
    eb[k] = ch.eb[k].get_d();
  }
  auto norm3 = [&](double du, double dv) {
    double s = 0;
    for (int k = 0; k < 3; ++k) s += (du * ea[k] + dv * eb[k]) * (du * ea[k] + dv * eb[k]);
    return std::sqrt(s);
  };
  if (c.orientation() == CGAL::COLLINEAR)
    return norm3(CGAL::to_double(c.target().x()) - CGAL::to_double(c.source().x()),
                 CGAL::to_double(c.target().y()) - CGAL::to_double(c.source().y()));
  EllipseArc e;
  if (!ellipse_arc(c, &e)) {  // never built by this module: its polyline
    std::vector<std::pair<double, double>> ap;
    c.polyline_approximation(4096, std::back_inserter(ap));
    double len = 0;
    for (size_t i = 0; i + 1 < ap.size(); ++i) len += norm3(ap[i + 1].first - ap[i].first, ap[i + 1].second - ap[i].second);
    return len;
  }
  static const double x[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363};
  static const double w[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};
  const int pieces = std::max(1, static_cast<int>(std::ceil(std::fabs(e.dth) / (std::acos(-1.0) / 8))));
  const double h = e.dth / pieces;
  double len = 0;
  for (int p = 0; p < pieces; ++p) {
    const double mid = e.th0 + (p + 0.5) * h, half = 0.5 * h;
    for (int i = 0; i < 4; ++i)
      for (int sgn_ = -1; sgn_ <= 1; sgn_ += 2) {
        const auto t = e.tangent(mid + sgn_ * x[i] * half);
        len += w[i] * std::fabs(half) * norm3(t[0], t[1]);
      }
  }
  return len;
}
}  // namespace

double ConicRegion::chart_area() const {
  double area = 0;
  for_each_loop(impl_->set, [&](int, const Polygon& pg, bool) {
    for (auto it = pg.curves_begin(); it != pg.curves_end(); ++it) area += green_area(*it);
  });
  return area;
}

namespace {
// The conic r u^2 + s v^2 + t uv + p u + q v + w = 0 of a curved arc, divided by its first
// non-zero coefficient: equal for every arc on one ellipse, however CGAL scaled it.
using ConicKey = std::array<Rational, 6>;
ConicKey conic_key(const XCurve& c) {
  ConicKey k{to_rational(c.r()), to_rational(c.s()), to_rational(c.t()),
             to_rational(c.u()), to_rational(c.v()), to_rational(c.w())};
  const auto first = std::find_if(k.begin(), k.end(), [](const Rational& x) { return sgn(x) != 0; });
  const Rational d = *first;
  for (Rational& x : k) x /= d;
  return k;
}

// The double nearest to x (ties to the lower one), decided exactly: CGAL::to_double truncates an
// approximation whose last bit depends on how x was computed, so one point reached by two routes
// would print two ways.
double nearest_double(const Alg& x) {
  const double d = CGAL::to_double(x);
  if (!std::isfinite(d)) return d;
  const double up = std::nextafter(d, HUGE_VAL), down = std::nextafter(d, -HUGE_VAL);
  // The midpoints (d + up) / 2 and (down + d) / 2 are exact binary fractions.
  if (x > (Alg(d) + Alg(up)) / 2) return up;
  if (x <= (Alg(down) + Alg(d)) / 2) return down;
  return d;
}

// Polylines of conic arcs that depend on the ellipse, not on how an arc was split or scaled: a
// curved arc is sampled at a grid of its ellipse's parameter angle, th = j step (step
// sqrt(2 tol / a), a the major semi-axis: a chord within about tol / 4), and at every vertex
// registered on that ellipse inside the arc; its ends are its exact end points. Two tiles sharing
// an arc, however each split it, then get one chain of points, and tiles.ply covers the surface
// once, not twice in slivers. Display only (doubles).
class ArcSampler {
 public:
  explicit ArcSampler(double tol) : tol_(std::max(tol, 1e-12)) {}

  void add_vertices(const Polygon& pg) {
    for (auto it = pg.curves_begin(); it != pg.curves_end(); ++it)
      if (Ellipse* e = ellipse_of(*it))
        for (const Point& p : {it->source(), it->target()}) {
          const double u = nearest_double(p.x()), v = nearest_double(p.y());
          e->vertices.push_back({e->angle(u, v), u, v});
          e->sorted = false;
        }
  }

  // The arc's source and the points strictly inside it, in its direction (not its target).
  void sample(const XCurve& c, std::vector<std::array<double, 2>>& pts) {
    const double su = nearest_double(c.source().x()), sv = nearest_double(c.source().y());
    pts.push_back({su, sv});
    if (c.orientation() == CGAL::COLLINEAR) return;
    Ellipse* e = ellipse_of(c);
    if (!e) {  // not an ellipse (never built by this module): CGAL's own polyline
      std::vector<std::pair<double, double>> ap;
      c.polyline_approximation(64, std::back_inserter(ap));
      if (!c.is_directed_right()) std::reverse(ap.begin(), ap.end());
      for (size_t i = 1; i + 1 < ap.size(); ++i) pts.push_back({ap[i].first, ap[i].second});
      return;
    }
    if (!e->sorted) {
      std::sort(e->vertices.begin(), e->vertices.end());
      e->vertices.erase(std::unique(e->vertices.begin(), e->vertices.end()), e->vertices.end());
      e->sorted = true;
    }
    const double tu = nearest_double(c.target().x()), tv = nearest_double(c.target().y());
    const double th0 = e->angle(su, sv), dir = c.orientation() == CGAL::COUNTERCLOCKWISE ? 1 : -1;
    double sweep = dir * (e->angle(tu, tv) - th0);  // in (0, 2 pi]
    while (sweep <= 0) sweep += kTwoPi;
    while (sweep > kTwoPi) sweep -= kTwoPi;
    std::vector<std::pair<double, std::array<double, 2>>> inner;  // (distance from the source, point)
    for (const auto& [th, u, v] : e->vertices) {
      double d = std::fmod(dir * (th - th0), kTwoPi);
      if (d < 0) d += kTwoPi;
      if (d > kEps && d < sweep - kEps) inner.push_back({d, {u, v}});
    }
    for (double j = dir > 0 ? std::floor(th0 / e->step) + 1 : std::ceil(th0 / e->step) - 1;; j += dir) {
      const double d = dir * (j * e->step - th0);
      if (d >= sweep - kEps) break;
      if (d > kEps) inner.push_back({d, e->at(j * e->step)});
    }
    std::sort(inner.begin(), inner.end());
    for (const auto& [d, q] : inner) pts.push_back(q);
  }

 private:
  static constexpr double kTwoPi = 6.283185307179586, kEps = 1e-12;
  struct Ellipse {
    EllipseArc e;  // th0, dth unused
    double step = 0;
    std::vector<std::array<double, 3>> vertices;  // (th, u, v)
    bool sorted = true;
    double angle(double u, double v) const { return e.angle(u, v); }
    std::array<double, 2> at(double th) const { return e.at(th); }
  };

  Ellipse* ellipse_of(const XCurve& c) {
    if (c.orientation() == CGAL::COLLINEAR) return nullptr;
    ConicKey key = conic_key(c);
    auto it = ellipses_.find(key);
    if (it == ellipses_.end()) {
      Ellipse s;
      std::array<double, 6> k;
      for (int i = 0; i < 6; ++i) k[i] = key[i].get_d();
      if (!ellipse_params(k, &s.e)) return nullptr;
      const double a = k[0], b = k[2] / 2, d = k[1];  // Q, its smallest eigenvalue gives the major axis
      const double lmin = 0.5 * (a + d) - std::sqrt(0.25 * (a - d) * (a - d) + b * b);
      const double major = std::sqrt(s.e.kk / std::max(lmin, 1e-300));
      s.step = kTwoPi / std::clamp(std::ceil(kTwoPi / std::sqrt(2 * tol_ / major)), 16.0, 4096.0);
      it = ellipses_.emplace(std::move(key), std::move(s)).first;
    }
    return &it->second;
  }

  double tol_;
  std::map<ConicKey, Ellipse> ellipses_;
};
}  // namespace

std::vector<std::vector<std::vector<std::vector<std::array<double, 2>>>>> ConicRegion::polylines_of(
    const std::vector<const ConicRegion*>& regions, double tol) {
  ArcSampler sampler(tol);
  for (const ConicRegion* r : regions)
    for_each_loop(r->impl_->set, [&](int, const Polygon& pg, bool) { sampler.add_vertices(pg); });
  std::vector<std::vector<std::vector<std::vector<std::array<double, 2>>>>> out(regions.size());
  for (size_t i = 0; i < regions.size(); ++i)
    for_each_loop(regions[i]->impl_->set, [&](int k, const Polygon& pg, bool) {
      if (static_cast<int>(out[i].size()) <= k) out[i].resize(k + 1);
      std::vector<std::array<double, 2>> loop;
      for (auto it = pg.curves_begin(); it != pg.curves_end(); ++it) sampler.sample(*it, loop);
      out[i][k].push_back(std::move(loop));
    });
  return out;
}

namespace {
// 20 significant digits, evaluated by CORE to that precision (not through a double).
std::string num(const Alg& x) { return x.toString(20, true); }

bool on_line(const LineKey& k, const Point& p) {
  const Alg root = k.k == 0 ? Alg(0) : Alg(k.k) * CGAL::sqrt(al(k.q));
  return CGAL::sign(al(k.a) * p.x() + al(k.b) * p.y() + al(k.c) + root) == CGAL::ZERO;
}

// The line of `keys` holding both end points of the straight arc c, decided exactly (nullptr when
// none does); doubles only order the search: the likeliest line first, then all by likelihood.
const LineKey* find_line(const XCurve& c, const LineKeys& keys) {
  const double sx = CGAL::to_double(c.source().x()), sy = CGAL::to_double(c.source().y());
  const double tx = CGAL::to_double(c.target().x()), ty = CGAL::to_double(c.target().y());
  std::vector<std::pair<double, const LineKey*>> order;
  order.reserve(keys.size());
  for (const LineKey& k : keys) {
    const double a = k.a.get_d(), b = k.b.get_d(), cc = k.c.get_d() + k.k * std::sqrt(k.q.get_d());
    order.emplace_back(std::fabs(a * sx + b * sy + cc) + std::fabs(a * tx + b * ty + cc), &k);
  }
  auto holds = [&](const LineKey& k) { return on_line(k, c.source()) && on_line(k, c.target()); };
  if (order.empty()) return nullptr;
  const auto best = std::min_element(order.begin(), order.end());
  if (holds(*best->second)) return best->second;
  std::sort(order.begin(), order.end());
  for (const auto& [miss, k] : order)
    if (holds(*k)) return k;
  return nullptr;
}

const LineKey& line_of(const XCurve& c, const LineKeys& keys) {
  if (const LineKey* k = find_line(c, keys)) return *k;
  throw std::logic_error("internal error: a straight border arc lies on no recorded line");
}

}  // namespace

size_t ConicRegion::line_count() const { return impl_->lines.size(); }

void ConicRegion::compact_lines() {
  LineKeys used;
  for_each_loop(impl_->set, [&](int, const Polygon& pg, bool) {
    for (auto it = pg.curves_begin(); it != pg.curves_end(); ++it)
      if (it->orientation() == CGAL::COLLINEAR) used.push_back(line_of(*it, impl_->lines));
  });
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  impl_->lines = std::move(used);
}

namespace {

// A straight arc's exact line a u + b v + c + k sqrt(q) = 0 and the rational conic holding it:
// the line itself (k = 0) or the line pair (a u + b v + c)^2 = q.
ExactArc exact_arc(const XCurve& c, const LineKeys& keys) {
  ExactArc arc;
  if (c.orientation() == CGAL::COLLINEAR) {
    const LineKey& k = line_of(c, keys);
    if (k.k == 0)
      arc.conic = {0, 0, 0, k.a, k.b, k.c};
    else
      arc.conic = {k.a * k.a, k.b * k.b, 2 * k.a * k.b, 2 * k.a * k.c, 2 * k.b * k.c, k.c * k.c - k.q};
    arc.line = ExactLine{k.a, k.b, k.c, k.q, k.k};
  } else {
    auto q = [](const auto& coefficient) {
      std::ostringstream os;
      os << coefficient;
      return Rational(os.str());
    };
    arc.conic = {q(c.r()), q(c.s()), q(c.t()), q(c.u()), q(c.v()), q(c.w())};
  }
  arc.orientation = static_cast<int>(c.orientation());
  arc.source = {num(c.source().x()), num(c.source().y())};
  arc.target = {num(c.target().x()), num(c.target().y())};
  return arc;
}
}  // namespace

ConicRegion ConicRegion::translated(const Rational& du, const Rational& dv) const {
  return mapped({1, 0, 0, 1}, du, dv);
}

ConicRegion ConicRegion::moved(const PlaneChart& from, const RigidMotion& T, const PlaneChart& to) const {
  const P2 p0 = to.to2d(T.apply(from.o)), p1 = to.to2d(T.apply(from.o + from.ea)), p2 = to.to2d(T.apply(from.o + from.eb));
  return mapped({p1.u - p0.u, p2.u - p0.u, p1.v - p0.v, p2.v - p0.v}, p0.u, p0.v);
}

// (u, v) -> (m0 u + m1 v + du, m2 u + m3 v + dv), M invertible. Lines keep their exact form
// (a, b) M^-1 and the same root; a conic F becomes F o A^-1 (rational). A reflection (det M < 0)
// turns every loop around, so loops are walked backwards to stay counterclockwise outside. When
// u' depends on v (m1 != 0) an x-monotone arc may stop being one: it is split again.
ConicRegion ConicRegion::mapped(const std::array<Rational, 4>& m, const Rational& du, const Rational& dv) const {
  const Rational det = m[0] * m[3] - m[1] * m[2];
  if (sgn(det) == 0) throw std::logic_error("internal error: a singular chart map");
  const bool flip = sgn(det) < 0, resplit = sgn(m[1]) != 0;
  // Inverse: (u, v) = N (u', v') + e.
  const std::array<Rational, 4> n{m[3] / det, -m[1] / det, -m[2] / det, m[0] / det};
  const Rational e0 = -(n[0] * du + n[1] * dv), e1 = -(n[2] * du + n[3] * dv);
  const Alg adu = al(du), adv = al(dv);
  auto term = [](const Rational& k, const Alg& x) -> std::optional<Alg> {
    if (sgn(k) == 0) return std::nullopt;
    if (k == 1) return x;
    if (k == -1) return -x;
    return al(k) * x;
  };
  auto coord = [&](const Rational& a, const Alg& x, const Rational& b, const Alg& y, const Alg& d, const Rational& dq) {
    std::optional<Alg> s = term(a, x), t = term(b, y);
    Alg out = s ? (t ? *s + *t : *s) : (t ? *t : Alg(0));
    return sgn(dq) == 0 ? out : out + d;
  };
  auto move = [&](const Point& p) {
    return Point(coord(m[0], p.x(), m[1], p.y(), adu, du), coord(m[2], p.x(), m[3], p.y(), adv, dv));
  };
  auto move_key = [&](const LineKey& k) {
    // a u + b v + c = (a n0 + b n2) u' + (a n1 + b n3) v' + a e0 + b e1 + c.
    return LineKey{k.a * n[0] + k.b * n[2], k.a * n[1] + k.b * n[3], k.a * e0 + k.b * e1 + k.c, k.q, k.k};
  };
  // F(u, v) with u = n0 U + n1 V + e0, v = n2 U + n3 V + e1, as coefficients in (U, V).
  const BigRat a1 = br(n[0]), b1 = br(n[1]), g1 = br(e0), a2 = br(n[2]), b2 = br(n[3]), g2 = br(e1);
  auto append_curve = [&](const XCurve& c, std::vector<XCurve>& out) {
    const Point src = move(flip ? c.target() : c.source()), tgt = move(flip ? c.source() : c.target());
    if (c.orientation() == CGAL::COLLINEAR) {
      const LineKey k = move_key(line_of(c, impl_->lines));
      const Alg root = k.k == 0 ? Alg(0) : Alg(k.k) * CGAL::sqrt(al(k.q));
      out.emplace_back(al(k.a), al(k.b), al(k.c) + root, src, tgt);
      return;
    }
    const BigRat r(c.r()), s(c.s()), t(c.t()), p(c.u()), q(c.v()), w(c.w());
    const BigRat r2 = r * a1 * a1 + s * a2 * a2 + t * a1 * a2;
    const BigRat s2 = r * b1 * b1 + s * b2 * b2 + t * b1 * b2;
    const BigRat t2 = 2 * r * a1 * b1 + 2 * s * a2 * b2 + t * (a1 * b2 + a2 * b1);
    const BigRat p2 = 2 * r * a1 * g1 + 2 * s * a2 * g2 + t * (a1 * g2 + a2 * g1) + p * a1 + q * a2;
    const BigRat q2 = 2 * r * b1 * g1 + 2 * s * b2 * g2 + t * (b1 * g2 + b2 * g1) + p * b1 + q * b2;
    const BigRat w2 = r * g1 * g1 + s * g2 * g2 + t * g1 * g2 + p * g1 + q * g2 + w;
    // A reflection reverses the sense of the arc, and walking it backwards reverses it again.
    const Curve arc(r2, s2, t2, p2, q2, w2, c.orientation(), src, tgt);
    if (!resplit) {
      out.emplace_back(arc);
      return;
    }
    std::vector<boost::variant<Point, XCurve>> parts;
    traits().make_x_monotone_2_object()(arc, std::back_inserter(parts));
    for (const auto& part : parts)
      if (const XCurve* x = boost::get<XCurve>(&part)) out.push_back(*x);
  };
  auto move_polygon = [&](const Polygon& pg) {
    std::vector<XCurve> curves;
    if (flip) {
      std::vector<XCurve> old(pg.curves_begin(), pg.curves_end());
      for (auto it = old.rbegin(); it != old.rend(); ++it) append_curve(*it, curves);
    } else {
      for (auto it = pg.curves_begin(); it != pg.curves_end(); ++it) append_curve(*it, curves);
    }
    return Polygon(curves.begin(), curves.end());
  };
  ConicRegion out;
  std::list<Pwh> res;
  impl_->set.polygons_with_holes(std::back_inserter(res));
  for (const Pwh& p : res) {
    std::vector<Polygon> holes;
    for (auto h = p.holes_begin(); h != p.holes_end(); ++h) holes.push_back(move_polygon(*h));
    out.impl_->set.insert(Pwh(move_polygon(p.outer_boundary()), holes.begin(), holes.end()));
  }
  for (const LineKey& k : impl_->lines) {
    const LineKey moved = move_key(k);
    out.impl_->lines.push_back(line_key(moved.a, moved.b, moved.c, moved.q, moved.k));
  }
  std::sort(out.impl_->lines.begin(), out.impl_->lines.end());
  out.impl_->lines.erase(std::unique(out.impl_->lines.begin(), out.impl_->lines.end()), out.impl_->lines.end());
  return out;
}

std::vector<ExactLoop> ConicRegion::exact_boundary() const {
  std::vector<ExactLoop> loops;
  for_each_loop(impl_->set, [&](int, const Polygon& pg, bool outer) {
    ExactLoop& loop = loops.emplace_back();
    loop.outer = outer;
    for (auto it = pg.curves_begin(); it != pg.curves_end(); ++it) loop.arcs.push_back(exact_arc(*it, impl_->lines));
  });
  return loops;
}

std::vector<std::shared_ptr<ConicRegion::Interval>> ConicRegion::border_on_line(
    const PlaneChart& ch, const Vec3& p, const Vec3& d) const {
  std::vector<std::shared_ptr<Interval>> out;
  P2 a = ch.to2d(p), b = ch.to2d(p + d);
  Alg la = al(a.v - b.v), lb = al(b.u - a.u), lc = al(a.u * b.v - b.u * a.v);
  Line2 tp = ch.linear((1 / norm2(d)) * d, -dot(d, p) / norm2(d));
  Alg ta = al(tp.a), tb = al(tp.b), tc = al(tp.c);
  for_each_loop(impl_->set, [&](int, const Polygon& pg, bool) {
    for (auto it = pg.curves_begin(); it != pg.curves_end(); ++it) {
      const XCurve& c = *it;
      if (c.orientation() != CGAL::COLLINEAR) continue;
      const Point &s = c.source(), &t = c.target();
      if (CGAL::sign(la * s.x() + lb * s.y() + lc) != CGAL::ZERO) continue;
      if (CGAL::sign(la * t.x() + lb * t.y() + lc) != CGAL::ZERO) continue;
      Alg t0 = ta * s.x() + tb * s.y() + tc, t1 = ta * t.x() + tb * t.y() + tc;
      if (t1 < t0) std::swap(t0, t1);
      // A border beyond the segment lies on a collinear feature line of its own (or on none):
      // reported here it would count a shared border twice.
      if (t0 < 0) t0 = 0;
      if (t1 > 1) t1 = 1;
      if (t0 < t1) out.push_back(std::make_shared<Interval>(Interval{t0, t1}));
    }
  });
  return out;
}

std::shared_ptr<ConicRegion::Interval> rational_interval(const Rational& lo, const Rational& hi) {
  return std::make_shared<ConicRegion::Interval>(ConicRegion::Interval{al(lo), al(hi)});
}

bool intervals_overlap(const ConicRegion::Interval& a, const ConicRegion::Interval& b) {
  const Alg& lo = a.lo > b.lo ? a.lo : b.lo;
  const Alg& hi = a.hi < b.hi ? a.hi : b.hi;
  return lo < hi;
}

namespace {
// T X for an algebraic point X; zero and unit entries of R are skipped (shallower CORE expressions).
std::array<Alg, 3> moved_point(const RigidMotion& T, const std::array<Alg, 3>& X) {
  std::array<Alg, 3> Y;
  for (int k = 0; k < 3; ++k) {
    Alg y = al(T.t[k]);
    for (int j = 0; j < 3; ++j) {
      const Rational& r = T.R[3 * k + j];
      if (sgn(r) == 0) continue;
      y = r == 1 ? y + X[j] : (r == -1 ? y - X[j] : y + al(r) * X[j]);
    }
    Y[k] = y;
  }
  return Y;
}
}  // namespace

bool ConicRegion::maps_into(const PlaneChart& ca, const RigidMotion& T, const ConicRegion& other,
                            const PlaneChart& cb) const {
  std::list<Pwh> res;
  impl_->set.polygons_with_holes(std::back_inserter(res));
  if (res.empty()) return false;
  const Polygon& outer = res.front().outer_boundary();
  int tested = 0;
  for (auto it = outer.curves_begin(); it != outer.curves_end() && tested < 3; ++it, ++tested) {
    const Point& s = it->source();
    std::array<Alg, 3> X;
    for (int k = 0; k < 3; ++k) X[k] = al(ca.o[k]) + s.x() * al(ca.ea[k]) + s.y() * al(ca.eb[k]);
    const std::array<Alg, 3> Y = moved_point(T, X);
    // The image must lie on the other region's plane before its chart coordinates mean anything.
    const Plane& pl = cb.plane;
    if (CGAL::sign(al(pl.n.x) * Y[0] + al(pl.n.y) * Y[1] + al(pl.n.z) * Y[2] - al(pl.d)) != CGAL::ZERO)
      return false;
    int iu = (cb.drop + 1) % 3, iv = (cb.drop + 2) % 3;
    if (other.impl_->set.oriented_side(Point(Y[iu], Y[iv])) == CGAL::ON_NEGATIVE_SIDE) return false;
  }
  return tested > 0;
}

// ---------------------------------------------------------------------------------------------
// Shared borders (adjacency between tiles).

namespace {
// The curve a border piece lies on, exactly, in one chart: a line (straight pieces, with any
// rational square root folded into c) or a proper conic F = r u^2 + s v^2 + t uv + p u + q v + w
// (rational; the letters as CGAL names them). An x-monotone conic arc lies on one of the two
// branches over its x-range: `branch` is the sign of dF/dv inside it.
struct CurveSupport {
  bool straight = false;
  LineKey line;
  std::array<Rational, 6> conic;  // scaled so that its first non-zero coefficient is 1
  int branch = 0;
};

// A straight support as the 3D line base + sqrt(q) off + s dir (off = 0 when the line holds
// rational points; otherwise q is not a square, so x + sqrt(q) y = 0 only for x = y = 0).
struct Line3 {
  Vec3 base, off, dir;
};
}  // namespace

struct SharedBorder::Impl {
  PlaneChart chart;
  std::vector<XCurve> arcs;  // chart arcs (of_regions)
  LineKeys lines;            // the lines of its straight arcs
  bool on_line = false;      // of_intervals: p + t d, t in [t0, t1]
  Vec3 p, d;
  Alg t0, t1;
  bool has_site = false;  // the interior point used by maps_into, computed once
  std::array<Alg, 3> site;
  Alg site_t;             // on_line: the site's parameter
  std::array<Alg, 3> site_point();
  void ensure_site();     // site and site_t
  // maps_into and site_on are called for one motion with many regions or borders in a row: what
  // they found for the last motion (the moved site only computed when needed, the planes the site
  // was found on / off, the moved supporting curve).
  bool has_moved = false;
  RigidMotion moved_by;
  bool y_known = false;
  std::array<Alg, 3> moved;
  std::vector<std::pair<Plane, bool>> on_plane;      // maps_into
  std::vector<std::pair<Plane, int>> plane_verdict;  // site_on: -1 off it, 0 Unknown, 1 on it
  Vec3 moved_p, moved_d;                              // on_line: T(p), R d
  Vec3 moved_n, moved_o;                              // in a sheet: R n and T(o) of the chart
  Line3 own_line;                                     // in a sheet, straight site: its line
  Line3 moved_line;                                   // ... and T(its line)
  RigidMotion moved_inverse;                          // T^-1 (moved_support)
  bool has_moved_support = false;
  Plane moved_support_plane;
  CurveSupport moved_support;
  void move_to(const RigidMotion& T);
  const std::array<Alg, 3>& moved_site();
  // site_on: the supporting curve of every piece, found once (the site's is that of piece 0).
  std::vector<CurveSupport> supports;
  const CurveSupport& support(size_t i);
};

SharedBorder::SharedBorder() : impl_(new Impl) {}
SharedBorder::~SharedBorder() = default;

namespace {

std::vector<XCurve> border_curves(const Gps& g) {
  std::vector<XCurve> out;
  for_each_loop(g, [&](int, const Polygon& pg, bool) {
    for (auto it = pg.curves_begin(); it != pg.curves_end(); ++it) out.push_back(*it);
  });
  return out;
}

// [min x, max x] over the curves (x-monotone arcs: attained at endpoints).
void x_range(const std::vector<XCurve>& cs, Alg* lo, Alg* hi) {
  for (size_t i = 0; i < cs.size(); ++i) {
    const Alg& l = cs[i].left().x();
    const Alg& r = cs[i].right().x();
    if (i == 0 || l < *lo) *lo = l;
    if (i == 0 || r > *hi) *hi = r;
  }
}

// Can the two x-monotone arcs overlap in a piece of positive length? Exact necessary conditions:
// the same supporting line or conic and overlapping x-ranges (the overlap itself is CGAL's).
bool may_overlap(const XCurve& a, const XCurve& b) {
  if (a.is_vertical() != b.is_vertical()) return false;
  if (a.is_vertical()) {
    if (a.left().x() != b.left().x()) return false;
  } else {
    const Alg& lo = a.left().x() > b.left().x() ? a.left().x() : b.left().x();
    const Alg& hi = a.right().x() < b.right().x() ? a.right().x() : b.right().x();
    if (!(lo < hi)) return false;
  }
  const bool la = a.orientation() == CGAL::COLLINEAR, lb = b.orientation() == CGAL::COLLINEAR;
  if (la != lb) return false;  // our conic arcs lie on proper ellipses, which contain no segment
  if (la) {
    Alg_kernel k;
    auto orient = k.orientation_2_object();
    return orient(a.source(), a.target(), b.source()) == CGAL::COLLINEAR &&
           orient(a.source(), a.target(), b.target()) == CGAL::COLLINEAR;
  }
  using Int = std::decay_t<decltype(a.r())>;
  const std::array<Int, 6> A{a.r(), a.s(), a.t(), a.u(), a.v(), a.w()}, B{b.r(), b.s(), b.t(), b.u(), b.v(), b.w()};
  for (int i = 0; i < 6; ++i)
    for (int j = i + 1; j < 6; ++j)
      if (A[i] * B[j] != A[j] * B[i]) return false;
  return true;
}

std::array<Alg, 3> to3(const PlaneChart& ch, const Alg& u, const Alg& v) {
  std::array<Alg, 3> X;
  for (int k = 0; k < 3; ++k) X[k] = al(ch.o[k]) + u * al(ch.ea[k]) + v * al(ch.eb[k]);
  return X;
}

}  // namespace

// The midpoint of the first piece (of the segment or interval; for a curved arc the point above
// the midpoint of its x-range), never an endpoint.
std::array<Alg, 3> SharedBorder::Impl::site_point() {
  std::array<Alg, 3> X;
  if (on_line) {
    site_t = (t0 + t1) / Alg(2);
    for (int k = 0; k < 3; ++k) X[k] = al(p[k]) + site_t * al(d[k]);
  } else {
    const XCurve& c = arcs.front();
    if (c.is_vertical() || c.orientation() == CGAL::COLLINEAR) {
      X = to3(chart, (c.source().x() + c.target().x()) / Alg(2), (c.source().y() + c.target().y()) / Alg(2));
    } else {
      const Point m = c.point_at_x(Point((c.left().x() + c.right().x()) / Alg(2), Alg(0)));
      X = to3(chart, m.x(), m.y());
    }
  }
  return X;
}

const std::optional<std::pair<Alg, Alg>>& ConicRegion::Impl::u_range() const {
  if (!u_known) {
    const std::vector<XCurve> cs = border_curves(set);
    u_extent.reset();
    if (!cs.empty()) {
      u_extent.emplace();
      x_range(cs, &u_extent->first, &u_extent->second);
    }
    u_known = true;
  }
  return u_extent;
}

std::shared_ptr<ConicRegion::Interval> ConicRegion::u_range() const {
  const auto& range = impl_->u_range();
  if (!range) return nullptr;
  return std::make_shared<Interval>(Interval{range->first, range->second});
}

bool interval_lo_less(const ConicRegion::Interval& a, const ConicRegion::Interval& b) { return a.lo < b.lo; }
bool interval_ends_before(const ConicRegion::Interval& a, const ConicRegion::Interval& b) { return a.hi < b.lo; }
std::pair<double, double> interval_bounds(const ConicRegion::Interval& a) {
  return {CGAL::to_interval(a.lo).first, CGAL::to_interval(a.hi).second};
}

namespace {
// The lines of the straight arcs of a border between two regions, from the regions' own lines
// (the whole lists can be long: a border keeps only its own).
LineKeys keys_of(const std::vector<XCurve>& arcs, const LineKeys& a, const LineKeys& b) {
  LineKeys out;
  for (const XCurve& c : arcs) {
    if (c.orientation() != CGAL::COLLINEAR) continue;
    const LineKey* k = find_line(c, a);
    out.push_back(k ? *k : line_of(c, b));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}
}  // namespace

std::unique_ptr<SharedBorder> SharedBorder::of_regions(const ConicRegion& a, const ConicRegion& b,
                                                       const PlaneChart& chart) {
  const std::vector<XCurve> ca = border_curves(a.impl_->set), cb = border_curves(b.impl_->set);
  if (ca.empty() || cb.empty()) return nullptr;
  Alg alo, ahi, blo, bhi;
  x_range(ca, &alo, &ahi);
  x_range(cb, &blo, &bhi);
  if (ahi < blo || bhi < alo) return nullptr;
  std::unique_ptr<SharedBorder> out;
  for (const XCurve& x : ca)
    for (const XCurve& y : cb) {
      if (!may_overlap(x, y)) continue;
      std::vector<boost::variant<std::pair<Point, unsigned int>, XCurve>> res;
      traits().intersect_2_object()(x, y, std::back_inserter(res));
      for (auto& o : res)
        if (const XCurve* c = boost::get<XCurve>(&o)) {
          if (!out) {
            out.reset(new SharedBorder);
            out->impl_->chart = chart;
          }
          out->impl_->arcs.push_back(*c);
        }
    }
  if (out) out->impl_->lines = keys_of(out->impl_->arcs, a.impl_->lines, b.impl_->lines);
  return out;
}

std::vector<SharedBorder::Found> SharedBorder::among(const std::vector<const ConicRegion*>& regions,
                                                    const std::vector<int>& group, const PlaneChart& chart) {
  // Every border arc with a double box that holds its certified rational one, swept along u.
  struct Arc {
    int region, index;
    double u0, u1, v0, v1;
  };
  auto down = [](const Rational& x) { return std::nextafter(x.get_d(), -HUGE_VAL); };  // get_d truncates
  auto up = [](const Rational& x) { return std::nextafter(x.get_d(), HUGE_VAL); };
  std::vector<std::vector<XCurve>> curves(regions.size());
  std::vector<Arc> arcs;
  for (size_t i = 0; i < regions.size(); ++i) {
    curves[i] = border_curves(regions[i]->impl_->set);
    for (size_t k = 0; k < curves[i].size(); ++k) {
      const ChartBox b = arc_box(curves[i][k]);
      arcs.push_back({static_cast<int>(i), static_cast<int>(k), down(b.lo.u), up(b.hi.u), down(b.lo.v), up(b.hi.v)});
    }
  }
  std::sort(arcs.begin(), arcs.end(), [](const Arc& a, const Arc& b) { return a.u0 < b.u0; });
  // (i, j), i < j -> (arc of i, arc of j, common piece), in the order found.
  std::map<std::pair<int, int>, std::vector<std::tuple<int, int, XCurve>>> common;
  std::vector<const Arc*> active;
  for (const Arc& a : arcs) {
    active.erase(std::remove_if(active.begin(), active.end(), [&](const Arc* b) { return b->u1 < a.u0; }), active.end());
    for (const Arc* b : active) {
      if (b->region == a.region || group[b->region] == group[a.region] || b->v1 < a.v0 || a.v1 < b->v0) continue;
      const Arc& x = a.region < b->region ? a : *b;
      const Arc& y = a.region < b->region ? *b : a;
      const XCurve &cx = curves[x.region][x.index], &cy = curves[y.region][y.index];
      if (!may_overlap(cx, cy)) continue;
      std::vector<boost::variant<std::pair<Point, unsigned int>, XCurve>> res;
      traits().intersect_2_object()(cx, cy, std::back_inserter(res));
      for (auto& o : res)
        if (const XCurve* c = boost::get<XCurve>(&o)) common[{x.region, y.region}].emplace_back(x.index, y.index, *c);
    }
    active.push_back(&a);
  }
  std::vector<Found> out;
  for (auto& [pair, pieces] : common) {
    // The order of of_regions: by the arc of i, then by the arc of j.
    std::stable_sort(pieces.begin(), pieces.end(), [](const auto& a, const auto& b) {
      return std::tie(std::get<0>(a), std::get<1>(a)) < std::tie(std::get<0>(b), std::get<1>(b));
    });
    std::unique_ptr<SharedBorder> border(new SharedBorder);
    border->impl_->chart = chart;
    for (auto& piece : pieces) border->impl_->arcs.push_back(std::move(std::get<2>(piece)));
    border->impl_->lines = keys_of(border->impl_->arcs, regions[pair.first]->impl_->lines, regions[pair.second]->impl_->lines);
    out.push_back({pair.first, pair.second, std::move(border)});
  }
  return out;
}

std::unique_ptr<SharedBorder> SharedBorder::of_intervals(const ConicRegion::Interval& a,
                                                         const ConicRegion::Interval& b, const Vec3& p,
                                                         const Vec3& d) {
  const Alg& lo = a.lo > b.lo ? a.lo : b.lo;
  const Alg& hi = a.hi < b.hi ? a.hi : b.hi;
  if (!(lo < hi)) return nullptr;
  std::unique_ptr<SharedBorder> out(new SharedBorder);
  out->impl_->on_line = true;
  out->impl_->p = p;
  out->impl_->d = d;
  out->impl_->t0 = lo;
  out->impl_->t1 = hi;
  return out;
}

std::vector<std::vector<std::array<double, 3>>> SharedBorder::polylines(double tol) const {
  std::vector<std::vector<std::array<double, 3>>> out;
  if (impl_->on_line) {
    const double t0 = CGAL::to_double(impl_->t0), t1 = CGAL::to_double(impl_->t1);
    std::vector<std::array<double, 3>> seg(2);
    for (int k = 0; k < 3; ++k) {
      seg[0][k] = impl_->p[k].get_d() + t0 * impl_->d[k].get_d();
      seg[1][k] = impl_->p[k].get_d() + t1 * impl_->d[k].get_d();
    }
    out.push_back(seg);
    return out;
  }
  const PlaneChart& ch = impl_->chart;
  ArcSampler sampler(tol);
  for (const XCurve& c : impl_->arcs) {
    std::vector<std::array<double, 2>> ap;
    sampler.sample(c, ap);
    ap.push_back({nearest_double(c.target().x()), nearest_double(c.target().y())});
    std::vector<std::array<double, 3>> line;
    for (const auto& [u, v] : ap) {
      std::array<double, 3> x;
      for (int k = 0; k < 3; ++k) x[k] = ch.o[k].get_d() + u * ch.ea[k].get_d() + v * ch.eb[k].get_d();
      line.push_back(x);
    }
    out.push_back(std::move(line));
  }
  return out;
}

double SharedBorder::length() const {
  if (impl_->on_line) {
    double s = 0;
    for (int k = 0; k < 3; ++k) s += impl_->d[k].get_d() * impl_->d[k].get_d();
    return std::fabs(CGAL::to_double(impl_->t1) - CGAL::to_double(impl_->t0)) * std::sqrt(s);
  }
  double len = 0;
  for (const XCurve& c : impl_->arcs) len += arc_length(c, impl_->chart);
  return len;
}

ExactBorder SharedBorder::exact() const {
  ExactBorder b;
  if (impl_->on_line) {
    b.on_line = true;
    b.p = impl_->p;
    b.d = impl_->d;
    b.t = {num(impl_->t0), num(impl_->t1)};
    return b;
  }
  const PlaneChart& ch = impl_->chart;
  b.chart = {ch.o, ch.ea, ch.eb};
  for (const XCurve& c : impl_->arcs) b.arcs.push_back(exact_arc(c, impl_->lines));
  return b;
}

void SharedBorder::Impl::ensure_site() {
  if (!has_site) {
    site = site_point();
    has_site = true;
  }
}

const std::array<Alg, 3>& SharedBorder::Impl::moved_site() {
  ensure_site();
  if (!y_known) {
    moved = moved_point(moved_by, site);
    y_known = true;
  }
  return moved;
}

bool SharedBorder::maps_into(const RigidMotion& T, const ConicRegion& region, const PlaneChart& cb) const {
  if (!impl_->on_line && impl_->arcs.empty()) return false;
  impl_->move_to(T);
  const std::array<Alg, 3>& Y = impl_->moved_site();
  const Plane& pl = cb.plane;
  int known = -1;
  for (const auto& [q, on] : impl_->on_plane)
    if (q.n == pl.n && q.d == pl.d) known = on;
  if (known < 0) {
    // Decided on the rational carrier of the site where possible: T(carrier) inside the plane, or
    // parallel to it and off it. Otherwise the exact sign at the moved site.
    auto on = [&](const Vec3& x) { return dot(pl.n, T.apply(x)) == pl.d; };
    const Vec3 dir = impl_->on_line ? T.rotate(impl_->d) : Vec3();
    if (impl_->on_line && on(impl_->p) && on(impl_->p + impl_->d))
      known = 1;
    else if (impl_->on_line && sgn(dot(pl.n, dir)) == 0)
      known = 0;
    else if (!impl_->on_line && parallel(T.rotate(impl_->chart.plane.n), pl.n))
      known = on(impl_->chart.o) ? 1 : 0;
    else
      known = CGAL::sign(al(pl.n.x) * Y[0] + al(pl.n.y) * Y[1] + al(pl.n.z) * Y[2] - al(pl.d)) == CGAL::ZERO;
    impl_->on_plane.emplace_back(pl, known == 1);
  }
  if (!known) return false;
  const int iu = (cb.drop + 1) % 3, iv = (cb.drop + 2) % 3;
  // Outside the region's exact u-range: no point location needed (most candidates are far).
  const auto& range = region.impl_->u_range();
  if (!range || Y[iu] < range->first || Y[iu] > range->second) return false;
  return region.impl_->set.oriented_side(Point(Y[iu], Y[iv])) != CGAL::ON_NEGATIVE_SIDE;
}

bool SharedBorder::site_maps_to(const RigidMotion& T, const SharedBorder& other) const {
  const auto has_point = [](const Impl& b) { return b.on_line || !b.arcs.empty(); };
  if (!has_point(*impl_) || !has_point(*other.impl_)) return false;
  impl_->move_to(T);
  const std::array<Alg, 3>& Y = impl_->moved_site();
  other.impl_->ensure_site();
  for (int k = 0; k < 3; ++k)
    if (Y[k] != other.impl_->site[k]) return false;
  return true;
}

// ---------------------------------------------------------------------------------------------
// Docking sites on supporting curves (SharedBorder::site_on).

namespace {

// c + k sqrt(q) folded into c when q is the square of a rational, so that equal lines have
// equal keys.
LineKey folded(LineKey key) {
  if (key.k == 0) return key;
  if (const auto root = exact_sqrt(key.q)) {
    key.c += key.k * *root;
    key.k = 0;
    key.q = 0;
  }
  return key;
}

// F scaled so that its first non-zero coefficient is 1: one curve, one coefficient list.
void normalize(std::array<Rational, 6>& F) {
  size_t i = 0;
  while (i < F.size() && sgn(F[i]) == 0) ++i;
  if (i == F.size() || F[i] == 1) return;
  const Rational s = 1 / F[i];
  for (size_t j = i; j < F.size(); ++j) F[j] *= s;
}

CurveSupport support_of(const XCurve& c, const LineKeys& keys) {
  CurveSupport out;
  if (c.orientation() == CGAL::COLLINEAR) {
    out.straight = true;
    out.line = folded(line_of(c, keys));
    return out;
  }
  out.conic = {to_rational(c.r()), to_rational(c.s()), to_rational(c.t()),
               to_rational(c.u()), to_rational(c.v()), to_rational(c.w())};
  normalize(out.conic);  // before the branch: dF/dv changes sign with F
  const Point m = c.point_at_x(Point((c.left().x() + c.right().x()) / Alg(2), Alg(0)));
  out.branch = CGAL::sign(Alg(2) * al(out.conic[1]) * m.y() + al(out.conic[2]) * m.x() + al(out.conic[4]));
  return out;
}

// The line through two rational chart points, as a key (the same key for either order).
LineKey line_through(const P2& a, const P2& b) {
  return folded(line_key(b.v - a.v, a.u - b.u, (b.u - a.u) * a.v - (b.v - a.v) * a.u, 0, 0));
}

// s (a support in chart A) seen in chart B, for a motion T (inverse Ti) with T(plane A) = plane B.
CurveSupport moved_support(const CurveSupport& s, const PlaneChart& A, const RigidMotion& Ti, const PlaneChart& B) {
  // (u, v) in A of the point T^-1 X_B(u', v'): u = a1 u' + b1 v' + e1, v = a2 u' + b2 v' + e2.
  const P2 e = A.to2d(Ti.apply(B.o)), cu = A.to2d(Ti.rotate(B.ea)), cv = A.to2d(Ti.rotate(B.eb));
  const Rational &a1 = cu.u, &b1 = cv.u, &e1 = e.u, &a2 = cu.v, &b2 = cv.v, &e2 = e.v;
  CurveSupport out;
  out.straight = s.straight;
  if (s.straight) {
    const LineKey& k = s.line;
    out.line = folded(line_key(k.a * a1 + k.b * a2, k.a * b1 + k.b * b2, k.a * e1 + k.b * e2 + k.c, k.q, k.k));
    return out;
  }
  const Rational &r = s.conic[0], &ss = s.conic[1], &t = s.conic[2], &p = s.conic[3], &q = s.conic[4], &w = s.conic[5];
  out.conic = {r * a1 * a1 + ss * a2 * a2 + t * a1 * a2,
               r * b1 * b1 + ss * b2 * b2 + t * b1 * b2,
               2 * r * a1 * b1 + 2 * ss * a2 * b2 + t * (a1 * b2 + a2 * b1),
               2 * r * a1 * e1 + 2 * ss * a2 * e2 + t * (a1 * e2 + a2 * e1) + p * a1 + q * a2,
               2 * r * b1 * e1 + 2 * ss * b2 * e2 + t * (b1 * e2 + b2 * e1) + p * b1 + q * b2,
               r * e1 * e1 + ss * e2 * e2 + t * e1 * e2 + p * e1 + q * e2 + w};
  normalize(out.conic);
  return out;
}

bool same_curve(const CurveSupport& a, const CurveSupport& b) {
  if (a.straight != b.straight) return false;
  return a.straight ? a.line == b.line : a.conic == b.conic;  // both normalized
}

using SiteVerdict = SharedBorder::SiteVerdict;

// lo < x < hi: Yes; x outside [lo, hi]: No; x at an end: Unknown.
SiteVerdict strictly_between(const Alg& x, const Alg& lo, const Alg& hi) {
  const CGAL::Comparison_result a = CGAL::compare(x, lo);
  if (a == CGAL::SMALLER) return SiteVerdict::No;
  if (a == CGAL::EQUAL) return SiteVerdict::Unknown;
  const CGAL::Comparison_result b = CGAL::compare(x, hi);
  if (b == CGAL::LARGER) return SiteVerdict::No;
  return b == CGAL::SMALLER ? SiteVerdict::Yes : SiteVerdict::Unknown;
}

bool on_plane(const Plane& pl, const Vec3& x) { return dot(pl.n, x) == pl.d; }

Line3 line3(const LineKey& k, const PlaneChart& A) {
  Line3 out;
  out.dir = k.b * A.ea - k.a * A.eb;
  const Rational g = sgn(k.a) != 0 ? k.a : k.b;
  const Vec3& e = sgn(k.a) != 0 ? A.ea : A.eb;  // a u + b v + c + k sqrt(q) = 0 at the point (u or v) e
  out.base = A.o - (k.c / g) * e;
  if (k.k != 0) out.off = (Rational(-k.k) / g) * e;
  return out;
}

}  // namespace

const CurveSupport& SharedBorder::Impl::support(size_t i) {
  if (supports.empty()) {
    supports.reserve(arcs.size());
    for (const XCurve& c : arcs) supports.push_back(support_of(c, lines));
  }
  return supports[i];
}

void SharedBorder::Impl::move_to(const RigidMotion& T) {
  if (has_moved && moved_by == T) return;
  moved_by = T;
  has_moved = true;
  y_known = false;
  has_moved_support = false;
  on_plane.clear();
  plane_verdict.clear();
  if (on_line) {
    ensure_site();  // site_on reads site_t
    moved_p = T.apply(p);
    moved_d = T.rotate(d);
  } else if (!arcs.empty()) {
    moved_n = T.rotate(chart.plane.n);
    moved_o = T.apply(chart.o);
    moved_inverse = T.inverse();
    const CurveSupport& own = support(0);
    if (own.straight) {
      if (own_line.dir.is_zero()) own_line = line3(own.line, chart);  // dir = (b, -a) in the chart, never 0
      const Line3& l = own_line;
      moved_line = {T.apply(l.base), T.rotate(l.off), T.rotate(l.dir)};
    }
  }
}

SharedBorder::SiteVerdict SharedBorder::site_on(const RigidMotion& T, const SharedBorder& target) const {
  Impl& S = *impl_;
  Impl& B = *target.impl_;
  if (!S.on_line && S.arcs.empty()) return SiteVerdict::No;
  S.move_to(T);
  if (B.on_line) {
    // The same line when T moves the site's line (a feature line, or a straight arc) onto it.
    Alg t;
    if (S.on_line) {
      if (!parallel(S.moved_d, B.d) || !parallel(S.moved_p - B.p, B.d)) return SiteVerdict::No;
      t = (al(dot(S.moved_p - B.p, B.d)) + S.site_t * al(dot(S.moved_d, B.d))) / al(norm2(B.d));
    } else {
      const Line3& l = S.moved_line;
      if (!S.support(0).straight || !parallel(l.dir, B.d) || !parallel(l.base - B.p, B.d) || !parallel(l.off, B.d))
        return SiteVerdict::No;
      const std::array<Alg, 3>& Y = S.moved_site();
      t = Alg(0);
      for (int k = 0; k < 3; ++k) t += (Y[k] - al(B.p[k])) * al(B.d[k]);
      t = t / al(norm2(B.d));
    }
    return strictly_between(t, B.t0, B.t1);
  }
  // A piece of a sheet: first how T moves the site's curve relative to its plane (once per plane).
  const Plane& pl = B.chart.plane;
  int where = 2;
  for (const auto& [q, w] : S.plane_verdict)
    if (q.n == pl.n && q.d == pl.d) where = w;
  if (where == 2) {
    if (S.on_line) {
      where = sgn(dot(pl.n, S.moved_d)) == 0 && on_plane(pl, S.moved_p) ? 1 : -1;  // else it meets the plane once
    } else if (parallel(S.moved_n, pl.n)) {
      where = on_plane(pl, S.moved_o) ? 1 : -1;
    } else {
      // Planes that meet in a line: only a straight site moved onto that line could lie there.
      const Line3& l = S.moved_line;
      where = S.support(0).straight && sgn(dot(pl.n, l.dir)) == 0 && on_plane(pl, l.base) && sgn(dot(pl.n, l.off)) == 0
                  ? 0 : -1;
    }
    S.plane_verdict.emplace_back(pl, where);
  }
  if (where < 0) return SiteVerdict::No;
  if (where == 0) return SiteVerdict::Unknown;
  if (!S.has_moved_support || !(S.moved_support_plane.n == pl.n && S.moved_support_plane.d == pl.d)) {
    if (S.on_line)
      S.moved_support = {true, line_through(B.chart.to2d(S.moved_p), B.chart.to2d(S.moved_p + S.moved_d)), {}, 0};
    else
      S.moved_support = moved_support(S.support(0), S.chart, S.moved_inverse, B.chart);
    S.moved_support_plane = pl;
    S.has_moved_support = true;
  }
  const CurveSupport& moved = S.moved_support;
  SiteVerdict verdict = SiteVerdict::No;
  for (size_t i = 0; i < B.arcs.size() && verdict != SiteVerdict::Yes; ++i) {
    const CurveSupport& sup = B.support(i);
    if (!same_curve(moved, sup)) continue;
    const std::array<Alg, 3>& Y = S.moved_site();
    const Alg& u = Y[(B.chart.drop + 1) % 3];
    const Alg& v = Y[(B.chart.drop + 2) % 3];
    const XCurve& c = B.arcs[i];
    SiteVerdict w;
    if (c.is_vertical())
      w = strictly_between(v, CGAL::min(c.source().y(), c.target().y()), CGAL::max(c.source().y(), c.target().y()));
    else
      w = strictly_between(u, c.left().x(), c.right().x());
    if (w == SiteVerdict::Yes && !sup.straight) {
      // Over the open x-range the conic has two points; the arc holds the one on its branch.
      const int side = CGAL::sign(Alg(2) * al(sup.conic[1]) * v + al(sup.conic[2]) * u + al(sup.conic[4]));
      if (side == 0 || sup.branch == 0)
        w = SiteVerdict::Unknown;
      else if (side != sup.branch)
        w = SiteVerdict::No;
    }
    if (w != SiteVerdict::No) verdict = w;
  }
  return verdict;
}

}  // namespace microtiles
