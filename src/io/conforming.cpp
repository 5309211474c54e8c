// See conforming.hpp. Exact rational throughout; the triangulation is polygon_sets.cpp's CDT.
#include "io/conforming.hpp"

#include <algorithm>
#include <map>
#include <string>
#include <utility>

#include "geometry/box_grid.hpp"
#include "util/cancel.hpp"
#include "geometry/chart.hpp"
#include "microtiles/candidates.hpp"
#include "microtiles/scene.hpp"
#include "geometry/polygon_sets.hpp"

namespace microtiles {

namespace {

using Tri2 = std::array<P2, 3>;

bool holds(const Tri2& t, int o, const P2& x) {
  for (int i = 0; i < 3; ++i)
    if (o * sgn(twice_area(t[i], t[(i + 1) % 3], x)) < 0) return false;
  return true;
}

// The part of a triangle not in the plane that lies on it: false for none, else the segment
// [a, b] (a == b for a point).
bool trace(const std::array<Vec3, 3>& g, const Plane& pl, Vec3& a, Vec3& b) {
  Rational s[3];
  int sg[3];
  for (int i = 0; i < 3; ++i) {
    s[i] = dot(pl.n, g[i]) - pl.d;
    sg[i] = sgn(s[i]);
  }
  std::vector<Vec3> pts;
  for (int i = 0; i < 3; ++i)
    if (sg[i] == 0) pts.push_back(g[i]);
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    if (sg[i] * sg[j] < 0) pts.push_back(g[i] + (s[i] / (s[i] - s[j])) * (g[j] - g[i]));
  }
  if (pts.empty()) return false;
  a = pts.front();
  b = pts.back();
  return true;
}

}  // namespace

ConformingStats make_conforming(std::vector<Vec3>& verts, std::vector<std::array<int, 3>>& tris) {
  ConformingStats st;
  if (tris.empty()) return st;
  for (int round = 0;; ++round) {
    const int n = static_cast<int>(tris.size());
    std::vector<std::array<Vec3, 3>> T(n);
    std::vector<Box3> boxes(n);
    std::map<Plane, std::vector<int>> by_plane;
    std::vector<const Plane*> plane_of(n);
    for (int f = 0; f < n; ++f) {
      T[f] = {verts[tris[f][0]], verts[tris[f][1]], verts[tris[f][2]]};
      boxes[f] = triangle_box(T[f]);
      const Vec3 c = canonical_direction(cross(T[f][1] - T[f][0], T[f][2] - T[f][0]));
      by_plane[Plane{c, dot(c, T[f][0])}].push_back(f);
    }
    for (const auto& [pl, faces] : by_plane)
      for (int f : faces) plane_of[f] = &pl;
    // Cells the size of a typical triangle (the median of the boxes' longest sides; the size
    // decides speed only): a plane's few triangles then query a few cells.
    std::vector<Rational> sides(n);
    for (int f = 0; f < n; ++f)
      for (int k = 0; k < 3; ++k) sides[f] = std::max(sides[f], Rational(boxes[f].hi[k] - boxes[f].lo[k]));
    std::nth_element(sides.begin(), sides.begin() + n / 2, sides.end());
    const Rational cell = sgn(sides[n / 2]) > 0 ? sides[n / 2] : Rational(1);
    const BoxGrid grid(boxes, cell);

    struct Redo {
      const Plane* plane;
      std::vector<std::pair<P2, P2>> traces;
      std::vector<Tri2> t2;  // the plane's triangles in its chart
      std::vector<int> o2;   // and their orientations there
      std::vector<Box3> b3;  // and their 3D boxes
    };
    std::vector<Redo> redo;
    for (const auto& [pl, faces] : by_plane) {
      const PlaneChart ch(pl);
      Box3 pbox = boxes[faces[0]];
      for (int f : faces) pbox = merge(pbox, boxes[f]);
      // Where the other planes' triangles meet this plane.
      std::vector<std::pair<P2, P2>> traces;
      for (int g : grid.query(pbox)) {
        if (plane_of[g] == &pl) continue;
        Vec3 a, b;
        if (trace(T[g], pl, a, b)) traces.emplace_back(ch.to2d(a), ch.to2d(b));
      }
      std::vector<Tri2> t2;
      for (int f : faces) t2.push_back({ch.to2d(T[f][0]), ch.to2d(T[f][1]), ch.to2d(T[f][2])});
      if (forms_triangulation(t2, traces)) continue;
      std::vector<int> o2;
      std::vector<Box3> b3;
      for (size_t k = 0; k < t2.size(); ++k) {
        o2.push_back(sgn(twice_area(t2[k][0], t2[k][1], t2[k][2])));
        b3.push_back(boxes[faces[k]]);
      }
      redo.push_back({&pl, std::move(traces), std::move(t2), std::move(o2), std::move(b3)});
    }
    if (redo.empty()) return st;
    if (round == 4) throw InputError("the mesh could not be made conforming (T-junctions, overlaps or crossing triangles)");

    std::map<Vec3, int> vertex_id;
    for (int v = 0; v < static_cast<int>(verts.size()); ++v) vertex_id.emplace(verts[v], v);
    auto id = [&](const Vec3& p) {
      auto it = vertex_id.emplace(p, static_cast<int>(verts.size()));
      if (it.second) verts.push_back(p);
      return it.first->second;
    };
    std::vector<char> replaced(n, 0);
    std::vector<std::array<int, 3>> added;
    for (const Redo& r : redo) {
      ++st.planes;
      const PlaneChart ch(*r.plane);
      for (int f : by_plane.at(*r.plane)) replaced[f] = 1;
      const std::vector<Tri2>& t2 = r.t2;
      const std::vector<int>& o2 = r.o2;
      const BoxGrid near(r.b3, cell);
      std::vector<std::pair<P2, P2>> segments;
      std::vector<P2> points;
      for (const auto& [p, q] : r.traces) {
        if (p == q)
          points.push_back(p);
        else
          segments.emplace_back(p, q);
      }
      for (const Tri2& t : RatPolygonSet::from_triangles(t2).triangles_with(segments, points)) {
        check_stop();
        const P2 m{(t[0].u + t[1].u + t[2].u) / 3, (t[0].v + t[1].v + t[2].v) / 3};
        int o = 0;
        bool both = false;
        for (int k : near.query(box_of(ch.to3d(m))))
          if (holds(t2[k], o2[k], m)) {
            if (o == 0) o = o2[k];
            if (o2[k] != o) both = true;
          }
        if (o == 0) throw InputError("conforming: a triangle of the union lies in no input triangle");  // not expected
        st.reversed += both;
        const int sense = o * sgn(twice_area(t[0], t[1], t[2]));
        std::array<int, 3> v{id(ch.to3d(t[0])), id(ch.to3d(t[1])), id(ch.to3d(t[2]))};
        if (sense < 0) std::swap(v[1], v[2]);
        added.push_back(v);
      }
    }
    std::vector<std::array<int, 3>> next;
    next.reserve(n + added.size());
    for (int f = 0; f < n; ++f)
      if (!replaced[f]) next.push_back(tris[f]);
    next.insert(next.end(), added.begin(), added.end());
    tris = std::move(next);
  }
}

}  // namespace microtiles
