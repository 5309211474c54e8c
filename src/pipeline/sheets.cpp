// Sheets of S (one per plane and side) and their slippage (SPEC §2.4): the planar, extrusion and
// discrete regions of each sheet.
#include "pipeline/engine.hpp"

namespace microtiles::pipeline {

void Engine::build_sheets() {
  const auto& V = scene_.vertices();
  for (const auto& t : scene_.triangles()) index_.tris.push_back({V[t[0]], V[t[1]], V[t[2]]});
  for (const auto& t : index_.tris) index_.tri_boxes.push_back(triangle_box(t));
  index_.grid.reset(new BoxGrid(index_.tri_boxes, grid_cell(r_up_, F_.bbox_min, F_.bbox_max)));

  for (int f = 0; f < static_cast<int>(index_.tris.size()); ++f) {
    SheetKey key{F_.face_plane[f], opt_.oriented ? F_.face_side[f] : 0};
    auto it = index_.sheet_index.emplace(key, static_cast<int>(sheets_.size()));
    if (it.second) {
      Sheet sh;
      sh.key = key;
      sh.chart = PlaneChart(F_.planes[key.plane]);
      sh.box = index_.tri_boxes[f];
      sheets_.push_back(std::move(sh));
    }
    Sheet& sh = sheets_[it.first->second];
    sh.faces.push_back(f);
    sh.box = merge(sh.box, index_.tri_boxes[f]);
  }
  for (Sheet& sh : sheets_) {
    std::vector<std::array<P2, 3>> t2;
    for (int f : sh.faces) t2.push_back({sh.chart.to2d(index_.tris[f][0]), sh.chart.to2d(index_.tris[f][1]), sh.chart.to2d(index_.tris[f][2])});
    sh.region = RatPolygonSet::from_triangles(t2);
    sh.region.bbox(&sh.lo, &sh.hi);
    Rational faces_area = 0, region_area = 0;
    for (const auto& t : t2) faces_area += abs(twice_area(t[0], t[1], t[2]));
    for (const auto& poly : sh.region.polygons())
      for (const auto& loop : poly)
        region_area += twice_area(loop);
    sh.faces_disjoint = faces_area == region_area;
    Rational m = r_up_ + 1;
    sh.lo.u -= m;
    sh.lo.v -= m;
    sh.hi.u += m;
    sh.hi.v += m;
  }
  index_.faces_disjoint = std::all_of(sheets_.begin(), sheets_.end(), [](const Sheet& sh) { return sh.faces_disjoint; });
  const auto& Vv = scene_.vertices();
  index_.face_edges.resize(index_.tris.size());
  for (const FeatureEdge& e : F_.edges) {
    const int id = static_cast<int>(index_.feature_segments.size());
    for (int f : e.faces) index_.face_edges[f].push_back(id);
    index_.edges_at[Vv[e.a]].push_back(id);
    index_.edges_at[Vv[e.b]].push_back(id);
    index_.feature_segments.emplace_back(Vv[e.a], Vv[e.b]);
    index_.feature_dirs.push_back(canonical_direction(Vv[e.b] - Vv[e.a]));
  }
}

void Engine::compute_events() { index_.line_events = feature_line_events(scene_, F_, opt_.oriented); }

// Near-input for a set of faces seen from `target`: prisms of the faces plus the edges of the
// faces that are not shared by two faces of the set in one plane.
NearInput Engine::faces_input(const std::vector<int>& faces) const {
  NearInput in;
  std::map<std::pair<Vec3, Vec3>, std::vector<int>> edges;
  for (int f : faces) {
    in.prisms.push_back({F_.planes[F_.face_plane[f]], index_.tris[f]});
    for (int k = 0; k < 3; ++k) {
      Vec3 a = index_.tris[f][k], b = index_.tris[f][(k + 1) % 3];
      if (b < a) std::swap(a, b);
      edges[{a, b}].push_back(F_.face_plane[f]);
    }
  }
  for (auto& [e, planes] : edges) {
    bool interior = planes.size() == 2 && planes[0] == planes[1];
    if (!interior) in.segments.push_back(e);
  }
  return in;
}

// The faces of a sheet in clusters no two of which come within 2 r_up of each other (boxes):
// slippage at a point depends on S within r of it only, so each cluster is computed with the
// faces and features near it (a plane shared by n copies of a part costs n times one copy, not n²).
std::vector<std::vector<int>> Engine::face_clusters(const Sheet& sh) const {
  std::map<int, int> local;  // face -> index in sh.faces
  for (size_t k = 0; k < sh.faces.size(); ++k) local.emplace(sh.faces[k], static_cast<int>(k));
  UnionFind uf(static_cast<int>(sh.faces.size()));
  const Rational reach = 2 * r_up_;
  for (size_t k = 0; k < sh.faces.size(); ++k) {
    const Box3 near = inflate(index_.tri_boxes[sh.faces[k]], reach);
    for (int g : index_.grid->query(near)) {
      auto it = local.find(g);
      if (it != local.end() && boxes_meet(index_.tri_boxes[g], near)) uf.unite(static_cast<int>(k), it->second);
    }
  }
  std::map<int, std::vector<int>> by_root;
  for (size_t k = 0; k < sh.faces.size(); ++k) by_root[uf.find(static_cast<int>(k))].push_back(sh.faces[k]);
  std::vector<std::vector<int>> out;
  for (auto& [root, faces] : by_root) out.push_back(std::move(faces));
  return out;
}

// Slippage (SPEC §2.4) of the faces `faces` of a sheet: their planar and discrete regions and,
// per direction of `dirs`, their extrusion region (empty ones included).
Engine::ClusterSlippage Engine::cluster_slippage(const Sheet& sh, const std::vector<int>& faces,
                                                 const std::set<Vec3>& dirs) const {
  const Vec3& n = sh.chart.plane.n;
  Box3 box = index_.tri_boxes[faces[0]];
  std::vector<std::array<P2, 3>> t2;
  for (int f : faces) {
    box = merge(box, index_.tri_boxes[f]);
    t2.push_back({sh.chart.to2d(index_.tris[f][0]), sh.chart.to2d(index_.tris[f][1]), sh.chart.to2d(index_.tris[f][2])});
  }
  const Box3 q = inflate(box, r_up_);
  const RatPolygonSet region = RatPolygonSet::from_triangles(t2);
  P2 lo, hi;
  region.bbox(&lo, &hi);
  const Rational m = r_up_ + 1;
  lo.u -= m;
  lo.v -= m;
  hi.u += m;
  hi.v += m;
  std::vector<int> nonpar, edges;
  for (int f : index_.grid->query(q)) {
    if (!parallel(F_.planes[F_.face_plane[f]].n, n)) nonpar.push_back(f);
    // A feature edge lies on its faces, so one meeting q is on a face whose box meets q.
    for (int e : index_.face_edges[f]) {
      const auto& [a, b] = index_.feature_segments[e];
      if (boxes_meet(triangle_box({a, b, a}), q)) edges.push_back(e);
    }
  }
  std::sort(edges.begin(), edges.end());  // in feature order, once each
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  const ConicRegion reg = ConicRegion::from_rational(region);
  ClusterSlippage out;
  NearInput np = faces_input(nonpar);
  for (int e : edges) np.segments.push_back(index_.feature_segments[e]);
  out.planar = reg;
  out.planar.subtract_near(sh.chart, np, opt_.r2, lo, hi);
  ConicRegion notplanar = reg;
  notplanar.difference(out.planar);
  out.discrete = notplanar;
  for (const Vec3& d : dirs) {
    std::vector<int> viol_faces;
    for (int f : nonpar)
      if (sgn(dot(F_.planes[F_.face_plane[f]].n, d)) != 0) viol_faces.push_back(f);
    NearInput in = faces_input(viol_faces);
    for (int e : edges)
      if (!parallel(index_.feature_dirs[e], d)) in.segments.push_back(index_.feature_segments[e]);
    for (size_t l = 0; l < F_.lines.size(); ++l)
      if (parallel(F_.lines[l].dir, d))
        for (const Vec3& p : index_.line_events[l])
          if (boxes_meet(Box3{p, p}, q)) in.points.push_back(p);
    ConicRegion ext = notplanar;
    ext.subtract_near(sh.chart, in, opt_.r2, lo, hi);
    if (!ext.empty()) out.discrete.difference(ext);  // discrete ⊂ notplanar
    out.extrusion.push_back(std::move(ext));
  }
  return out;
}

void Engine::slippage(Sheet& sh) {
  check_stop();
  const Vec3& n = sh.chart.plane.n;
  Box3 q = inflate(sh.box, r_up_);
  std::set<Vec3> dirs;
  for (int f : index_.grid->query(q)) {
    const Vec3& m = F_.planes[F_.face_plane[f]].n;
    if (!parallel(m, n)) dirs.insert(canonical_direction(cross(n, m)));
  }
  for (int e = 0; e < static_cast<int>(index_.feature_segments.size()); ++e) {
    Box3 b = triangle_box({index_.feature_segments[e].first, index_.feature_segments[e].second, index_.feature_segments[e].first});
    if (boxes_meet(b, q) && sgn(dot(index_.feature_dirs[e], n)) == 0) dirs.insert(index_.feature_dirs[e]);
  }
  for (const Vec3& d : dirs) {
    Sheet::SlipDirection sd{d, {}};
    for (size_t l = 0; l < F_.lines.size(); ++l)
      if (parallel(F_.lines[l].dir, d))
        for (const Vec3& p : index_.line_events[l]) {
          if (!boxes_meet(Box3{p, p}, q)) continue;
          auto ending = index_.edges_at.find(p);
          sd.points.emplace_back(p, ending == index_.edges_at.end() ? std::vector<int>{} : ending->second);
        }
    sh.directions.push_back(std::move(sd));
  }
  std::vector<ConicRegion> planar, discrete;
  std::vector<std::vector<ConicRegion>> extrusion(dirs.size());
  for (const std::vector<int>& faces : face_clusters(sh)) {
    ClusterSlippage c = cluster_slippage(sh, faces, dirs);
    planar.push_back(std::move(c.planar));
    discrete.push_back(std::move(c.discrete));
    for (size_t k = 0; k < dirs.size(); ++k) extrusion[k].push_back(std::move(c.extrusion[k]));
  }
  auto join = [](const std::vector<ConicRegion>& parts) {
    if (parts.size() == 1) return parts[0];
    std::vector<const ConicRegion*> ptrs;
    for (const ConicRegion& p : parts) ptrs.push_back(&p);
    ConicRegion all;
    all.join_all(ptrs);
    return all;
  };
  sh.planar = join(planar);
  sh.discrete = join(discrete);
  size_t k = 0;
  for (const Vec3& d : dirs) {
    ConicRegion ext = join(extrusion[k++]);
    if (!ext.empty()) sh.extrusion.emplace_back(d, std::move(ext));
  }
  sh.planar.compact_lines();
  sh.discrete.compact_lines();
  for (auto& e : sh.extrusion) e.second.compact_lines();
}

void Engine::find_slippage(Decomposition& D) {
  const auto t = Clock::now();
  build_sheets();
  compute_events();
  // Sheets are independent (each owns its exact numbers: CORE's are not shared across threads).
  ProgressStage stage("slippage", static_cast<long long>(sheets_.size()));
  parallel_for(static_cast<int>(sheets_.size()), opt_.threads, [&](int i) {
    slippage(sheets_[i]);
    stage.advance();
  });
  D.stats.seconds.slippage = since(t);
}

}  // namespace microtiles::pipeline
