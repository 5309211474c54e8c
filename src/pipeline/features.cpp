#include "microtiles/features.hpp"

#include "pipeline/engine_common.hpp"
#include "pipeline/feature_events.hpp"

#include <algorithm>
#include <map>
#include <numeric>
#include <set>

namespace microtiles {

bool operator==(const Plane& a, const Plane& b) { return a.n == b.n && a.d == b.d; }
bool operator<(const Plane& a, const Plane& b) {
  if (a.n != b.n) return a.n < b.n;
  return a.d < b.d;
}

namespace {

// Canonical key of the infinite line through p with direction d: (d, foot of the origin).
struct LineKey {
  Vec3 d, foot;
  bool operator<(const LineKey& o) const {
    if (d != o.d) return d < o.d;
    return foot < o.foot;
  }
};

LineKey line_key(const Vec3& p, const Vec3& q) {
  Vec3 d = canonical_direction(q - p);
  Rational s = dot(p, d) / norm2(d);
  return {d, p - s * d};
}

}  // namespace

Features extract_features(const Scene& scene) {
  Features f;
  const auto& V = scene.vertices();
  const auto& T = scene.triangles();
  const int nt = static_cast<int>(T.size());

  // Planes, unoriented and exact.
  std::map<Plane, int> plane_index;
  f.face_plane.resize(nt);
  f.face_side.resize(nt);
  for (int i = 0; i < nt; ++i) {
    const Vec3& a = V[T[i][0]];
    Vec3 n = cross(V[T[i][1]] - a, V[T[i][2]] - a);
    Vec3 c = canonical_direction(n);
    Plane pl{c, dot(c, a)};
    auto it = plane_index.emplace(pl, static_cast<int>(f.planes.size()));
    if (it.second) {
      f.planes.push_back(pl);
      f.plane_faces.emplace_back();
    }
    f.face_plane[i] = it.first->second;
    f.face_side[i] = sgn(dot(n, c)) > 0 ? 1 : -1;
    f.plane_faces[it.first->second].push_back(i);
  }

  // Edges and their incident faces; orientation consistency over manifold edges.
  std::map<std::pair<int, int>, std::vector<int>> edge_faces;
  std::map<std::pair<int, int>, int> directed;
  for (int i = 0; i < nt; ++i)
    for (int k = 0; k < 3; ++k) {
      int a = T[i][k], b = T[i][(k + 1) % 3];
      edge_faces[{std::min(a, b), std::max(a, b)}].push_back(i);
      directed[{a, b}]++;
    }
  UnionFind uf(nt);
  for (auto& [e, faces] : edge_faces) {
    for (size_t k = 1; k < faces.size(); ++k) uf.unite(faces[0], faces[k]);
    if (faces.size() > 2) f.manifold = false;
    if (faces.size() != 2) f.closed = false;
    if (faces.size() == 2) {
      int ab = directed[{e.first, e.second}], ba = directed[{e.second, e.first}];
      if (ab != 1 || ba != 1) f.consistently_oriented = false;
    }
    bool feature = faces.size() != 2 || f.face_plane[faces[0]] != f.face_plane[faces[1]];
    if (feature) f.edges.push_back({e.first, e.second, -1, faces});
  }
  for (int i = 0; i < nt; ++i)
    if (uf.find(i) == i) ++f.components;

  // Feature lines: maximal chains of collinear feature edges that touch or overlap.
  std::map<LineKey, std::vector<int>> by_line;
  for (int i = 0; i < static_cast<int>(f.edges.size()); ++i)
    by_line[line_key(V[f.edges[i].a], V[f.edges[i].b])].push_back(i);
  for (auto& [key, edges] : by_line) {
    auto param = [&](int v) { return dot(V[v], key.d); };
    struct Span { Rational lo, hi; int e; Vec3 plo, phi; };
    std::vector<Span> spans;
    for (int e : edges) {
      int a = f.edges[e].a, b = f.edges[e].b;
      if (param(a) > param(b)) std::swap(a, b);
      spans.push_back({param(a), param(b), e, V[a], V[b]});
    }
    std::sort(spans.begin(), spans.end(), [](const Span& x, const Span& y) { return x.lo < y.lo; });
    for (size_t i = 0; i < spans.size();) {
      FeatureLine line;
      line.dir = key.d;
      line.p = spans[i].plo;
      Rational hi = spans[i].hi;
      line.q = spans[i].phi;
      size_t j = i;
      while (j < spans.size() && spans[j].lo <= hi) {
        if (spans[j].hi > hi) {
          hi = spans[j].hi;
          line.q = spans[j].phi;
        }
        line.edges.push_back(spans[j].e);
        ++j;
      }
      for (int e : line.edges) f.edges[e].line = static_cast<int>(f.lines.size());
      f.lines.push_back(std::move(line));
      i = j;
    }
  }

  // Bounding box.
  f.bbox_min = f.bbox_max = V.empty() ? Vec3() : V[0];
  for (const Vec3& p : V)
    for (int k = 0; k < 3; ++k) {
      if (p[k] < f.bbox_min[k]) f.bbox_min[k] = p[k];
      if (p[k] > f.bbox_max[k]) f.bbox_max[k] = p[k];
    }
  f.diag2 = norm2(f.bbox_max - f.bbox_min);
  return f;
}

Vec3 in_face_direction(const Scene& scene, const FeatureEdge& e, int face) {
  const auto& V = scene.vertices();
  const auto& t = scene.triangles()[face];
  int c = t[0];
  for (int k = 0; k < 3; ++k)
    if (t[k] != e.a && t[k] != e.b) c = t[k];
  Vec3 d = V[e.b] - V[e.a], w = V[c] - V[e.a];
  Vec3 h = w - (dot(w, d) / norm2(d)) * d;
  Vec3 hc = canonical_direction(h);
  return sgn(dot(hc, h)) < 0 ? -hc : hc;
}

std::vector<std::vector<Vec3>> feature_line_events(const Scene& scene, const Features& F, bool oriented) {
  const auto& V = scene.vertices();
  std::vector<std::vector<Vec3>> events(F.lines.size());
  for (size_t l = 0; l < F.lines.size(); ++l) {
    const FeatureLine& L = F.lines[l];
    auto& ev = events[l];
    ev.push_back(L.p);
    ev.push_back(L.q);
    // Adjacency signature of each edge: set of (plane, in-face direction perpendicular to d).
    std::map<Vec3, std::set<std::pair<int, Vec3>>> at_vertex_sig;
    for (int e : L.edges) {
      const FeatureEdge& E = F.edges[e];
      std::set<std::pair<int, Vec3>> sig;
      for (int f : E.faces)
        sig.insert({oriented ? F.face_plane[f] * 2 + (F.face_side[f] > 0) : F.face_plane[f],
                    in_face_direction(scene, E, f)});
      for (const Vec3& v : {V[E.a], V[E.b]}) {
        auto it = at_vertex_sig.find(v);
        if (it == at_vertex_sig.end())
          at_vertex_sig[v] = sig;
        else if (it->second != sig)
          ev.push_back(v);
      }
    }
    std::sort(ev.begin(), ev.end());
    ev.erase(std::unique(ev.begin(), ev.end()), ev.end());
  }
  return events;
}

}  // namespace microtiles
