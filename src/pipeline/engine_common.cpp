// See engine_common.hpp.
#include "pipeline/engine_common.hpp"

#include <algorithm>
#include <functional>
#include <iostream>
#include <map>
#include <numeric>
#include <sstream>

namespace microtiles {

void number_classes(Decomposition& D, UnionFind& cuf) {
  std::map<int, int> class_of_root;
  for (auto& inst : D.instances) {
    const int r = cuf.find(inst.id);
    auto it = class_of_root.emplace(r, static_cast<int>(D.classes.size()));
    if (it.second) D.classes.push_back({it.first->second, inst.kind, {}});
    inst.cls = it.first->second;
    D.classes[inst.cls].instances.push_back(inst.id);
  }
}

void fill_scene_stats(Decomposition& D, const Scene& scene, const Features& F, CandidateSet&& C) {
  D.stats.triangles = static_cast<int>(scene.triangles().size());
  D.stats.vertices = static_cast<int>(scene.vertices().size());
  D.stats.planes = static_cast<int>(F.planes.size());
  D.stats.feature_edges = static_cast<int>(F.edges.size());
  D.stats.feature_lines = static_cast<int>(F.lines.size());
  D.stats.frames = C.frames;
  D.stats.candidates = C.alignments;
  D.stats.motions = static_cast<int>(C.motions.size());
  D.motions = std::move(C.motions);
  D.stats.fo_motions = static_cast<long long>(D.motions.size());
}

// Exact congruence of two cross-section profiles under isometries of the plane perpendicular to
// d (reflections included: a half-turn about an axis perpendicular to d mirrors the profile).
// Decided on the Gram data of the configuration, so irrational rotations are fine: positions
// (relative to the first line) by dot products, directions by signed squared cosines.
bool congruent(const Profile& A, const Profile& B) {
  const size_t n = A.points.size();
  if (n != B.points.size()) return false;
  if (n == 0) return true;  // bare d-parallel planes: one class (see the closing note)
  auto perp = [](const Vec3& v, const Vec3& d) { return v - (dot(v, d) / norm2(d)) * d; };
  auto scos = [](const Vec3& u, const Vec3& v) {  // sgn(u.v) (u.v)^2 / |u|^2 |v|^2
    Rational c = dot(u, v);
    return Rational(sgn(c) * c * c / (norm2(u) * norm2(v)));
  };
  auto mixed = [](const Vec3& x, const Vec3& u) {  // sgn(x.u) (x.u)^2 / |u|^2
    Rational c = dot(x, u);
    return Rational(sgn(c) * c * c / norm2(u));
  };
  // Flattened configuration of a profile under a line order and per-line face orders.
  auto flatten = [&](const Profile& P, const std::vector<int>& order,
                     const std::vector<std::vector<int>>& face_order, std::vector<Vec3>* pos,
                     std::vector<Vec3>* dirs) {
    pos->clear();
    dirs->clear();
    for (size_t i = 0; i < order.size(); ++i) {
      int l = order[i];
      if (i > 0) pos->push_back(perp(P.points[l] - P.points[order[0]], P.d));
      for (int k : face_order[i]) {
        dirs->push_back(P.faces[l][k].first);
        if (!P.faces[l][k].second.is_zero()) dirs->push_back(P.faces[l][k].second);
      }
    }
  };
  std::vector<int> ia(n);
  std::iota(ia.begin(), ia.end(), 0);
  std::vector<std::vector<int>> fa(n);
  for (size_t i = 0; i < n; ++i) {
    fa[i].resize(A.faces[i].size());
    std::iota(fa[i].begin(), fa[i].end(), 0);
  }
  std::vector<Vec3> pa, da, pb, db;
  flatten(A, ia, fa, &pa, &da);
  std::vector<int> ib = ia;
  do {
    bool sizes = true;
    for (size_t i = 0; i < n; ++i) sizes = sizes && A.faces[i].size() == B.faces[ib[i]].size();
    if (!sizes) continue;
    // Every combination of face orders (faces per line are few).
    std::vector<std::vector<int>> fb(n);
    for (size_t i = 0; i < n; ++i) {
      fb[i].resize(B.faces[ib[i]].size());
      std::iota(fb[i].begin(), fb[i].end(), 0);
    }
    std::function<bool(size_t)> search = [&](size_t i) -> bool {
      if (i == n) {
        flatten(B, ib, fb, &pb, &db);
        if (da.size() != db.size()) return false;
        for (size_t x = 0; x < pa.size(); ++x) {
          for (size_t y = x; y < pa.size(); ++y)
            if (dot(pa[x], pa[y]) != dot(pb[x], pb[y])) return false;
          for (size_t u = 0; u < da.size(); ++u)
            if (mixed(pa[x], da[u]) != mixed(pb[x], db[u])) return false;
        }
        for (size_t u = 0; u < da.size(); ++u)
          for (size_t v = u + 1; v < da.size(); ++v)
            if (scos(da[u], da[v]) != scos(db[u], db[v])) return false;
        return true;
      }
      std::sort(fb[i].begin(), fb[i].end());
      do {
        if (search(i + 1)) return true;
      } while (std::next_permutation(fb[i].begin(), fb[i].end()));
      return false;
    };
    if (search(0)) return true;
  } while (n <= 6 && std::next_permutation(ib.begin(), ib.end()));
  return false;
}

void check_orientable(const Scene& scene, const Features& F) {
  if (!F.consistently_oriented) throw InputError(scene.path() + ": --oriented needs a consistently oriented mesh");
  if (scene.reversed_duplicate() > 0)
    throw InputError(scene.path() + ": --oriented: " + std::to_string(scene.reversed_duplicate()) +
                     " triangle(s) lie on triangles of the opposite orientation (two-sided faces, as where two "
                     "closed parts touch face to face, are not supported)");
}

void check_precision(const Scene& scene, const Features& F, const Rational& r2) {
  // CORE filters its exact numbers with doubles, which underflow on a scene 10^-150 across (a cube
  // got 11 classes) and overflow far out: the scene stays within 10^30 of the origin and at least
  // 10^-30 across, so the engine's polynomials of a few degrees in its numbers stay in range.
  const Rational big("1000000000000000000000000000000");  // 10^30
  const Rational big2 = big * big;
  if (F.diag2 * big2 < 1)
    throw InputError(scene.path() + ": the scene is less than 10^-30 across (beyond the supported range)");
  for (const Vec3& v : scene.vertices())
    for (int k = 0; k < 3; ++k)
      if (abs(v[k]) > big) throw InputError(scene.path() + ": a coordinate beyond 10^30 (beyond the supported range)");
  // (10^-15)^2 of the squared diagonal: below it the conic arrangements (CGAL's conic traits over
  // CORE) were seen to crash (a box corner moved by 10^-30) or to slow down without bound.
  const Rational floor2 = F.diag2 / Rational(mpz_class("1000000000000000000000000000000"));
  if (r2 < floor2) throw InputError("r is below the input's precision (10^-15 of the bounding-box diagonal)");
  const auto& V = scene.vertices();
  for (int k = 0; k < 3; ++k) {
    std::vector<Rational> values;
    values.reserve(V.size());
    for (const Vec3& v : V) values.push_back(v[k]);
    std::sort(values.begin(), values.end());
    values.erase(std::unique(values.begin(), values.end()), values.end());
    for (size_t i = 1; i < values.size(); ++i) {
      const Rational gap = values[i] - values[i - 1];
      if (gap * gap < floor2) {
        std::ostringstream msg;  // the gap in doubles: display only
        msg << scene.path() << ": two vertices' " << "xyz"[k] << " coordinates differ by " << gap.get_d()
            << ", less than 10^-15 of the bounding-box diagonal: below the supported precision";
        throw InputError(msg.str());
      }
    }
  }
}

void record_irrational_alignments(Decomposition& D, const CandidateSet& C) {
  D.irrational_alignments = C.irrational_alignments;
  D.irrational_unresolved = C.irrational_unresolved;
  D.complete = C.irrational_unresolved == 0;
  if (!D.complete)
    std::cerr << "warning: " << C.irrational_unresolved << " of " << C.irrational_alignments
              << " candidate alignment(s) need an irrational rotation and pass every exact necessary test; "
                 "result marked incomplete\n";
}

}  // namespace microtiles
