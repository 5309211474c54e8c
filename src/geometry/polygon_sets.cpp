#include "geometry/polygon_sets.hpp"

#include "util/cancel.hpp"

#include "geometry/cdt_domains.hpp"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/mpq_class.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>

#include <list>
#include <map>

namespace microtiles {

namespace {
// Plain rationals with exact, unfiltered predicates. Scene coordinates are small rationals, and
// a filter converts every mpq to an interval (mpfr_set_q) on each call, which costs more than the
// exact test (keep: 4.9 -> 3.1 s on one thread). Not Epeck: every result is read back exactly,
// and its lazy exact() is a std::call_once per number.
using K = CGAL::Simple_cartesian<mpq_class>;
using Point = K::Point_2;
using Polygon = CGAL::Polygon_2<K>;
using Pwh = CGAL::Polygon_with_holes_2<K>;
using PSet = CGAL::Polygon_set_2<K>;

Point pt(const P2& p) { return Point(p.u, p.v); }
P2 p2(const Point& p) { return {p.x(), p.y()}; }

std::vector<P2> loop_of(const Polygon& poly) {
  std::vector<P2> out;
  for (auto it = poly.vertices_begin(); it != poly.vertices_end(); ++it) out.push_back(p2(*it));
  return out;
}
}  // namespace

struct RatPolygonSet::Impl {
  PSet set;
};

RatPolygonSet::RatPolygonSet() : impl_(new Impl) {}
RatPolygonSet::~RatPolygonSet() = default;
RatPolygonSet::RatPolygonSet(const RatPolygonSet& o) : impl_(new Impl(*o.impl_)) {}
RatPolygonSet& RatPolygonSet::operator=(const RatPolygonSet& o) {
  if (this != &o) impl_.reset(new Impl(*o.impl_));
  return *this;
}
RatPolygonSet::RatPolygonSet(RatPolygonSet&&) noexcept = default;
RatPolygonSet& RatPolygonSet::operator=(RatPolygonSet&&) noexcept = default;

namespace {
template <class Loops>
PSet union_of(const Loops& loops) {
  PSet s;
  std::vector<Polygon> polys;
  for (const auto& loop : loops) {
    Polygon p;
    for (const P2& q : loop) p.push_back(pt(q));
    CGAL::Orientation o = p.size() < 3 ? CGAL::COLLINEAR : p.orientation();
    if (o == CGAL::COLLINEAR) continue;
    if (o == CGAL::CLOCKWISE) p.reverse_orientation();
    polys.push_back(std::move(p));
  }
  if (!polys.empty()) s.join(polys.begin(), polys.end());
  return s;
}
}  // namespace

RatPolygonSet RatPolygonSet::from_triangles(const std::vector<std::array<P2, 3>>& tris) {
  RatPolygonSet s;
  s.impl_->set = union_of(tris);
  return s;
}

RatPolygonSet RatPolygonSet::from_polygons(const std::vector<std::vector<P2>>& polys) {
  RatPolygonSet s;
  s.impl_->set = union_of(polys);
  return s;
}

RatPolygonSet RatPolygonSet::from_disjoint_convex(const std::vector<std::vector<P2>>& pieces) {
  if (pieces.size() < 2) return from_polygons(pieces);
  std::vector<std::pair<P2, P2>> border;
  if (union_border(pieces, &border) && !border.empty()) {
    // One loop: following the edges from the first one comes back after all of them.
    std::map<P2, size_t> from;
    bool pinched = false;
    for (size_t i = 0; i < border.size() && !pinched; ++i) pinched = !from.emplace(border[i].first, i).second;
    Polygon p;
    for (size_t i = 0, n = 0; !pinched && n < border.size(); ++n) {
      p.push_back(pt(border[i].first));
      auto next = from.find(border[i].second);
      if (next == from.end()) break;
      i = next->second;
      if (i == 0) break;
    }
    if (!pinched && p.size() == border.size() && p.is_simple() && p.orientation() == CGAL::COUNTERCLOCKWISE) {
      RatPolygonSet s;
      s.impl_->set.insert(p);
      return s;
    }
  }
  return from_polygons(pieces);
}

RatPolygonSet RatPolygonSet::from_convex(std::vector<P2> poly) {
  RatPolygonSet s;
  if (poly.size() < 3) return s;
  Polygon p;
  for (const P2& q : poly) p.push_back(pt(q));
  if (!p.is_simple()) return s;
  CGAL::Orientation o = p.orientation();
  if (o == CGAL::COLLINEAR) return s;
  if (o == CGAL::CLOCKWISE) p.reverse_orientation();
  s.impl_->set.insert(p);
  return s;
}

void RatPolygonSet::join(const RatPolygonSet& o) { impl_->set.join(o.impl_->set); }
void RatPolygonSet::intersect(const RatPolygonSet& o) { impl_->set.intersection(o.impl_->set); }
void RatPolygonSet::difference(const RatPolygonSet& o) { impl_->set.difference(o.impl_->set); }
void RatPolygonSet::symmetric_difference(const RatPolygonSet& o) {
  impl_->set.symmetric_difference(o.impl_->set);
}
bool RatPolygonSet::empty() const { return impl_->set.is_empty(); }

std::vector<std::vector<std::vector<P2>>> RatPolygonSet::polygons() const {
  std::list<Pwh> res;
  impl_->set.polygons_with_holes(std::back_inserter(res));
  std::vector<std::vector<std::vector<P2>>> out;
  for (const Pwh& p : res) {
    std::vector<std::vector<P2>> loops;
    loops.push_back(loop_of(p.outer_boundary()));
    for (auto h = p.holes_begin(); h != p.holes_end(); ++h) loops.push_back(loop_of(*h));
    out.push_back(std::move(loops));
  }
  return out;
}

namespace {
// The loops without the vertices inside straight runs: the set's corners alone, whatever
// operations built it (those decide the vertices its arrangement keeps).
std::vector<std::vector<std::vector<P2>>> corner_loops(std::vector<std::vector<std::vector<P2>>> polys) {
  for (auto& poly : polys)
    for (auto& loop : poly) {
      std::vector<P2> keep;
      const size_t n = loop.size();
      for (size_t i = 0; i < n; ++i) {
        const P2 &p = loop[(i + n - 1) % n], &c = loop[i], &x = loop[(i + 1) % n];
        if (sgn(twice_area(p, c, x)) != 0) keep.push_back(c);
      }
      loop = std::move(keep);
    }
  return polys;
}
}  // namespace

std::vector<std::pair<P2, P2>> RatPolygonSet::boundary_edges() const {
  std::vector<std::pair<P2, P2>> out;
  for (const auto& poly : corner_loops(polygons()))
    for (const auto& loop : poly)
      for (size_t i = 0; i < loop.size(); ++i) out.emplace_back(loop[i], loop[(i + 1) % loop.size()]);
  return out;
}

bool RatPolygonSet::bbox(P2* lo, P2* hi) const {
  bool any = false;
  for (const auto& poly : polygons())
    for (const P2& p : poly[0]) {
      if (!any) {
        *lo = *hi = p;
        any = true;
      }
      if (p.u < lo->u) lo->u = p.u;
      if (p.v < lo->v) lo->v = p.v;
      if (p.u > hi->u) hi->u = p.u;
      if (p.v > hi->v) hi->v = p.v;
    }
  return any;
}

namespace {
struct FaceInfo {
  int nesting_level = -1;
};
using Vb = CGAL::Triangulation_vertex_base_2<K>;
using Fbi = CGAL::Triangulation_face_base_with_info_2<FaceInfo, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K, Fbi>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_intersections_tag>;

}  // namespace

std::vector<std::array<P2, 3>> RatPolygonSet::triangles() const {
  CDT cdt;
  for (const auto& poly : corner_loops(polygons()))
    for (const auto& loop : poly)
      for (size_t i = 0; i < loop.size(); ++i)
        cdt.insert_constraint(pt(loop[i]), pt(loop[(i + 1) % loop.size()]));
  mark_domains(cdt);
  std::vector<std::array<P2, 3>> out;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f)
    if (f->info().nesting_level % 2 == 1)
      out.push_back({p2(f->vertex(0)->point()), p2(f->vertex(1)->point()), p2(f->vertex(2)->point())});
  return out;
}

std::vector<std::array<P2, 3>> RatPolygonSet::triangles_with(const std::vector<std::pair<P2, P2>>& segments,
                                                             const std::vector<P2>& points) const {
  CDT cdt;
  for (const auto& poly : polygons())
    for (const auto& loop : poly)
      for (size_t i = 0; i < loop.size(); ++i)
        cdt.insert_constraint(pt(loop[i]), pt(loop[(i + 1) % loop.size()]));
  for (const auto& [a, b] : segments) cdt.insert_constraint(pt(a), pt(b));
  for (const P2& p : points) cdt.insert(pt(p));
  // Inside or out by the centroid (the extra constraints break mark_domains' parity).
  std::vector<std::array<P2, 3>> out;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    const Point &a = f->vertex(0)->point(), &b = f->vertex(1)->point(), &c = f->vertex(2)->point();
    const Point m((a.x() + b.x() + c.x()) / 3, (a.y() + b.y() + c.y()) / 3);
    if (impl_->set.oriented_side(m) == CGAL::ON_POSITIVE_SIDE) out.push_back({p2(a), p2(b), p2(c)});
  }
  return out;
}

bool forms_triangulation(const std::vector<std::array<P2, 3>>& tris, const std::vector<std::pair<P2, P2>>& segments) {
  CDT cdt;
  std::map<std::pair<Rational, Rational>, CDT::Vertex_handle> at;
  auto vertex = [&](const P2& p) {
    auto [it, fresh] = at.try_emplace({p.u, p.v});
    if (fresh) it->second = cdt.insert(pt(p));
    return it->second;
  };
  std::vector<std::array<CDT::Vertex_handle, 3>> faces;
  faces.reserve(tris.size());
  for (const auto& t : tris) faces.push_back({vertex(t[0]), vertex(t[1]), vertex(t[2])});
  std::vector<std::pair<CDT::Vertex_handle, CDT::Vertex_handle>> edges;
  for (const auto& [a, b] : segments) edges.emplace_back(vertex(a), vertex(b));
  for (const auto& f : faces)
    for (int i = 0; i < 3; ++i) {
      check_stop();
      cdt.insert_constraint(f[i], f[(i + 1) % 3]);
    }
  for (const auto& [a, b] : edges)
    if (a != b) cdt.insert_constraint(a, b);
  // A vertex in a triangle's closure other than its corners (an input point, or where two
  // constraints cross) or a constraint through it splits it; crossings away from every triangle
  // (two segments of other planes beside this plane's faces) do not matter.
  for (const auto& f : faces)
    if (!cdt.is_face(f[0], f[1], f[2])) return false;
  return true;
}

std::vector<P2> clip_convex(const std::vector<P2>& poly, const Line2& h) {
  std::vector<P2> out;
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const P2 &a = poly[i], &b = poly[(i + 1) % n];
    Rational fa = h.a * a.u + h.b * a.v + h.c, fb = h.a * b.u + h.b * b.v + h.c;
    if (sgn(fa) >= 0) out.push_back(a);
    if ((sgn(fa) > 0 && sgn(fb) < 0) || (sgn(fa) < 0 && sgn(fb) > 0)) {
      Rational s = fa / (fa - fb);
      out.push_back({a.u + s * (b.u - a.u), a.v + s * (b.v - a.v)});
    }
  }
  return out;
}

}  // namespace microtiles
