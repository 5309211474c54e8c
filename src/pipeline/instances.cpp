// Pieces (cells) joined into instances across feature lines (SPEC §2.8), and the exact local
// configurations that classify extrusion and planar instances.
#include "pipeline/engine.hpp"

namespace microtiles::pipeline {

std::vector<Piece> Engine::pieces() {
  // Piece's move may throw (mpq_class members), so a growing vector would copy every region:
  // collect the components first and reserve.
  struct Source {
    int sheet;
    TileKind kind;
    const std::vector<int>* labels;
    const Vec3* dir;
    std::vector<ConicRegion> parts;
  };
  // One job per sheet (its regions share exact numbers only with each other), in sheet order.
  std::vector<std::vector<Source>> on_sheet(sheets_.size());
  for_each_sheet([&](int s) {
    Sheet& sh = sheets_[s];
    auto& v = on_sheet[s];
    for (auto& [reg, labels] : sh.cells) v.push_back({s, TileKind::Discrete, &labels, nullptr, reg.components()});
    v.push_back({s, TileKind::Planar, nullptr, nullptr, sh.planar.components()});
    for (auto& [d, reg] : sh.extrusion) v.push_back({s, TileKind::Extrusion, nullptr, &d, reg.components()});
  });
  std::vector<Source> sources;
  size_t total = 0;
  for (auto& v : on_sheet)
    for (Source& src : v) {
      total += src.parts.size();
      sources.push_back(std::move(src));
    }
  std::vector<Piece> out;
  out.reserve(total);
  for (Source& src : sources)
    for (ConicRegion& c : src.parts)
      out.push_back({src.sheet, src.kind, src.labels ? *src.labels : std::vector<int>{}, src.dir ? *src.dir : Vec3(),
                     std::move(c)});
  return out;
}

// Pieces of different sheets that share a border segment of positive length on a feature line and
// carry the same labels are one instance (connectivity across feature edges).
LineBorders Engine::line_borders(const std::vector<Piece>& P) const {
  // One job per sheet (a sheet's regions share exact numbers only with each other): the lines
  // in its plane against its pieces, skipping pieces whose exact u-range misses the segment's.
  const std::vector<std::vector<int>> on_sheet = pieces_by_sheet(P);
  std::vector<std::vector<int>> lines_of(sheets_.size());
  for (size_t s = 0; s < sheets_.size(); ++s) {
    const Plane& pl = sheets_[s].chart.plane;
    for (int l = 0; l < static_cast<int>(F_.lines.size()); ++l)
      if (dot(pl.n, F_.lines[l].p) == pl.d && dot(pl.n, F_.lines[l].q) == pl.d) lines_of[s].push_back(l);
  }
  std::vector<std::vector<std::tuple<int, int, std::shared_ptr<ConicRegion::Interval>>>> found(sheets_.size());
  for_each_sheet([&](int s) {
    const PlaneChart& ch = sheets_[s].chart;
    std::map<int, std::optional<ChartBox>> boxes;  // outer boxes of the pieces, once asked
    for (int l : lines_of[s]) {
      const FeatureLine& L = F_.lines[l];
      const P2 a = ch.to2d(L.p), b = ch.to2d(L.q);
      const auto reach = rational_interval(std::min(a.u, b.u), std::max(a.u, b.u));
      const ChartBox segment = chart_box(std::vector<P2>{a, b});
      for (int i : on_sheet[s]) {
        const auto range = P[i].region.u_range();
        if (!range || u_apart(*range, *reach)) continue;
        auto [box, fresh] = boxes.try_emplace(i);
        if (fresh) {
          ChartBox c;
          if (P[i].region.outer_box(&c.lo, &c.hi)) box->second = c;
        }
        if (!box->second || !box->second->meets(segment)) continue;
        for (auto& x : P[i].region.border_on_line(ch, L.p, L.q - L.p)) found[s].emplace_back(l, i, std::move(x));
      }
    }
  });
  // Per line, pieces in index order (the order the shared borders are listed in).
  LineBorders out(F_.lines.size());
  for (auto& per_sheet : found)
    for (auto& [l, i, x] : per_sheet) out[l].emplace_back(i, std::move(x));
  for (auto& iv : out)
    std::stable_sort(iv.begin(), iv.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  return out;
}

void Engine::connect(const std::vector<Piece>& P, const LineBorders& on_lines, UnionFind& uf) {
  for (const auto& iv : on_lines) {
    for (size_t a = 0; a < iv.size(); ++a)
      for (size_t b = a + 1; b < iv.size(); ++b) {
        const Piece &A = P[iv[a].first], &B = P[iv[b].first];
        if (A.sheet == B.sheet || A.kind != B.kind) continue;
        if (A.kind == TileKind::Discrete && A.labels != B.labels) continue;
        if (A.kind == TileKind::Extrusion && A.dir != B.dir) continue;
        if (A.kind == TileKind::Planar) continue;
        if (uf.find(iv[a].first) == uf.find(iv[b].first)) continue;
        if (intervals_overlap(*iv[a].second, *iv[b].second)) uf.unite(iv[a].first, iv[b].first);
      }
  }
}

std::optional<Box3> Engine::pieces_box(const std::vector<Piece>& P, const std::vector<int>& pieces) const {
  std::optional<Box3> box;
  for (int pi : pieces) {
    ChartBox c;
    if (!P[size_t(pi)].region.outer_box(&c.lo, &c.hi)) continue;
    const Box3 b = space_box(sheets_[size_t(P[size_t(pi)].sheet)].chart, c);
    box = box ? merge(*box, b) : b;
  }
  return box;
}

std::vector<Profile> Engine::extrusion_profiles(const std::vector<Piece>& P, const LineBorders& on_lines,
                                               const std::vector<std::vector<int>>& pieces,
                                               const std::vector<Vec3>& dirs) {
  const auto unit = rational_interval(0, 1);  // the line's segment p + t (q - p)
  // A segment of a feature line (the whole line, or one run of it) tested against a piece.
  struct Query {
    int n, segment, piece;
  };
  struct Segment {
    Vec3 p, q;
  };
  std::vector<Segment> segments;
  // Whether the pieces come within r of the segments, one job per sheet (a sheet's regions share
  // exact numbers only with each other, as in overlay()).
  auto strip_hits = [&](const std::vector<std::vector<Query>>& on_sheet) {
    std::vector<std::vector<char>> hit(sheets_.size());
    for_each_sheet([&](int s) {
      const Sheet& sh = sheets_[s];
      std::map<int, ConicRegion> strips;  // the r-neighbourhood of a segment on this sheet
      for (const Query& q : on_sheet[s]) {
        auto strip = strips.find(q.segment);
        if (strip == strips.end()) {
          NearInput in;
          in.segments.push_back({segments[q.segment].p, segments[q.segment].q});
          strip = strips.emplace(q.segment, ConicRegion::near(sh.chart, in, opt_.r2, sh.lo, sh.hi)).first;
        }
        hit[s].push_back(P[q.piece].region.do_intersect(strip->second));
      }
    });
    return hit;
  };
  // Queues the pieces of instance n that may come within r of the segment.
  auto ask = [&](std::vector<std::vector<Query>>& on_sheet, int n, int segment) {
    const Segment& g = segments[segment];
    const Box3 lb = triangle_box({g.p, g.q, g.p});
    for (int pi : pieces[n]) {
      const Sheet& sh = sheets_[P[pi].sheet];
      const Plane& pl = sh.chart.plane;
      Rational h = dot(pl.n, g.p) - pl.d;  // the line is parallel to the sheet: constant height
      if (h * h >= opt_.r2 * norm2(pl.n)) continue;
      if (!boxes_meet(inflate(lb, r_up_), sh.box)) continue;
      const auto range = P[pi].region.u_range();
      if (!range || u_apart(*range, *u_reach(sh.chart, lb, r_up_))) continue;
      on_sheet[P[pi].sheet].push_back({n, segment, pi});
    }
  };

  // The lines each instance may be within r of: parallel to its direction, with a box within
  // r_up of the instance's (necessary for both tests below; found on a grid, so n copies of a part
  // cost n times one, not n times every line of the scene). In line order.
  std::vector<std::vector<int>> cand(pieces.size());
  {
    std::vector<Box3> line_box;
    for (const FeatureLine& L : F_.lines) line_box.push_back(triangle_box({L.p, L.q, L.p}));
    const BoxGrid grid(line_box, grid_cell(r_up_, F_.bbox_min, F_.bbox_max));
    std::map<Vec3, std::vector<char>> parallel_to;  // per direction: per line
    for (size_t n = 0; n < pieces.size(); ++n) {
      std::vector<char>& par = parallel_to[dirs[n]];
      if (par.empty())
        for (const FeatureLine& L : F_.lines) par.push_back(parallel(L.dir, dirs[n]) ? 1 : 0);
      const std::optional<Box3> box = pieces_box(P, pieces[n]);
      if (!box) continue;  // empty pieces are near nothing
      for (int l : grid.query(inflate(*box, r_up_)))
        if (par[size_t(l)]) cand[n].push_back(l);
    }
  }
  auto slot = [&](int n, int l) {
    const auto& c = cand[size_t(n)];
    return static_cast<size_t>(std::lower_bound(c.begin(), c.end(), l) - c.begin());
  };

  // near[n][c]: line cand[n][c] is within r of instance n. A piece bordering the segment along a
  // positive length has points arbitrarily close to it; the other (instance, line) pairs are
  // asked of the pieces geometrically.
  std::vector<std::vector<char>> near(pieces.size());
  for (const FeatureLine& L : F_.lines) segments.push_back({L.p, L.q});
  std::vector<std::vector<Query>> on_sheet(sheets_.size());
  for (size_t n = 0; n < pieces.size(); ++n) {
    near[n].assign(cand[n].size(), 0);
    for (size_t c = 0; c < cand[n].size(); ++c) {
      const int l = cand[n][c];
      for (const auto& [pi, iv] : on_lines[size_t(l)])
        if (std::find(pieces[n].begin(), pieces[n].end(), pi) != pieces[n].end() && intervals_overlap(*iv, *unit))
          near[n][c] = 1;
      if (!near[n][c]) ask(on_sheet, static_cast<int>(n), l);
    }
  }
  std::vector<std::vector<char>> hit = strip_hits(on_sheet);
  for (size_t s = 0; s < sheets_.size(); ++s)
    for (size_t k = 0; k < on_sheet[s].size(); ++k)
      if (hit[s][k]) near[size_t(on_sheet[s][k].n)][slot(on_sheet[s][k].n, on_sheet[s][k].segment)] = 1;

  // The faces along a line (in-face direction, and the outward normal under `oriented`) change
  // only at its event points, which an extrusion instance stays r away from (SPEC §1): the
  // profile takes the faces of the run between events that the instance is near.
  std::vector<std::vector<std::vector<std::pair<Vec3, Vec3>>>> runs(F_.lines.size());  // faces per run
  std::vector<std::vector<int>> run_segment(F_.lines.size());
  for (size_t l = 0; l < F_.lines.size(); ++l) {
    const FeatureLine& L = F_.lines[l];
    for (int e_id : L.edges) {
      const FeatureEdge& e = F_.edges[e_id];
      std::vector<std::pair<Vec3, Vec3>> faces;
      for (int f : e.faces) {
        Vec3 nrm = opt_.oriented ? Rational(F_.face_side[f]) * F_.planes[F_.face_plane[f]].n : Vec3();
        faces.push_back({in_face_direction(scene_, e, f), nrm});
      }
      std::sort(faces.begin(), faces.end());
      const Vec3 &a = scene_.vertices()[e.a], &b = scene_.vertices()[e.b];
      const bool fresh = runs[l].empty() || runs[l].back() != faces;
      if (fresh) {
        runs[l].push_back(std::move(faces));
        run_segment[l].push_back(static_cast<int>(segments.size()));
        segments.push_back({a, b});
      }
      Segment& g = segments[run_segment[l].back()];  // the run's ends, extreme along the line
      for (const Vec3* v : {&a, &b}) {
        if (dot(*v, L.dir) < dot(g.p, L.dir)) g.p = *v;
        if (dot(*v, L.dir) > dot(g.q, L.dir)) g.q = *v;
      }
    }
  }
  std::vector<std::pair<int, int>> run_at(segments.size(), {-1, -1});  // run segment -> (line, run)
  for (size_t l = 0; l < F_.lines.size(); ++l)
    for (size_t r = 0; r < run_segment[l].size(); ++r) run_at[size_t(run_segment[l][r])] = {static_cast<int>(l), static_cast<int>(r)};
  std::vector<std::vector<int>> run_of(pieces.size());  // per instance and slot of cand
  std::vector<std::vector<Query>> on_runs(sheets_.size());
  for (size_t n = 0; n < pieces.size(); ++n) {
    run_of[n].assign(cand[n].size(), 0);
    for (size_t c = 0; c < cand[n].size(); ++c)
      if (near[n][c] && runs[size_t(cand[n][c])].size() > 1) {
        run_of[n][c] = -1;
        for (int seg : run_segment[size_t(cand[n][c])]) ask(on_runs, static_cast<int>(n), seg);
      }
  }
  hit = strip_hits(on_runs);
  for (size_t s = 0; s < sheets_.size(); ++s)
    for (size_t k = 0; k < on_runs[s].size(); ++k) {
      const Query& q = on_runs[s][k];
      if (!hit[s][k]) continue;
      const auto [l, run] = run_at[size_t(q.segment)];
      int& of = run_of[size_t(q.n)][slot(q.n, l)];
      if (of < 0 || run < of) of = run;
    }

  std::vector<Profile> out(pieces.size());
  for (size_t n = 0; n < pieces.size(); ++n) {
    out[n].d = dirs[n];
    for (size_t c = 0; c < cand[n].size(); ++c) {
      if (!near[n][c]) continue;
      if (run_of[n][c] < 0) throw std::logic_error("internal error: an extrusion instance near a line is near none of its runs");
      out[n].points.push_back(F_.lines[size_t(cand[n][c])].p);
      out[n].faces.push_back(runs[size_t(cand[n][c])][size_t(run_of[n][c])]);
    }
  }
  return out;
}

// Signed squared offsets of the parallel sheets within r of a planar instance, up to the flip
// of the normal; under `oriented` each offset carries the sheet's side relative to ours.
std::vector<Rational> Engine::sheet_configuration(const std::vector<Piece>& P, const std::vector<int>& pieces) {
  std::vector<Rational> key;
  if (pieces.empty()) return key;
  const Sheet& sh = sheets_[P[pieces[0]].sheet];
  const Plane& pl = sh.chart.plane;
  std::vector<std::pair<Rational, int>> offs;
  for (const Sheet& other : sheets_) {
    if (&other == &sh) continue;
    const Plane& q = other.chart.plane;
    if (q.n != pl.n) continue;
    Rational delta = q.d - pl.d;
    Rational d2 = delta * delta / norm2(pl.n);
    if (d2 >= opt_.r2 && delta != 0) continue;
    if (!boxes_meet(inflate(other.box, r_up_), sh.box)) continue;
    const auto reach = u_reach(sh.chart, other.box, r_up_);
    std::vector<int> close;
    for (int pi : pieces)
      if (auto range = P[pi].region.u_range(); range && !u_apart(*range, *reach)) close.push_back(pi);
    if (close.empty()) continue;
    const ConicRegion around = ConicRegion::near(sh.chart, faces_input(other.faces), opt_.r2, sh.lo, sh.hi);
    bool near = false;
    for (int pi : close) near = near || P[pi].region.do_intersect(around);
    if (!near) continue;
    offs.push_back({sgn(delta) * d2, other.key.side * sh.key.side});
  }
  auto encode = [](std::vector<std::pair<Rational, int>> v) {
    std::sort(v.begin(), v.end());
    std::vector<Rational> out;
    for (auto& [o, s] : v) {
      out.push_back(o);
      out.push_back(s);
    }
    return out;
  };
  std::vector<Rational> k1 = encode(offs);
  for (auto& o : offs) o.first = -o.first;
  std::vector<Rational> k2 = encode(offs);
  return std::min(k1, k2);
}

Tiling Engine::build_instances(Decomposition& D) {
  ProgressStage stage("instances", 0);
  Tiling tiling;
  std::vector<Piece>& P = tiling.pieces;
  P = pieces();
  UnionFind uf(static_cast<int>(P.size()));
  progress_detail(std::to_string(P.size()) + " pieces; connecting across feature edges");
  tiling.on_lines = line_borders(P);
  connect(P, tiling.on_lines, uf);
  progress_detail("areas and polylines");
  // Polylines per sheet, so that two pieces sharing an arc get the same points (display only).
  const double tol = display_tolerance();
  std::vector<std::vector<std::vector<std::vector<std::array<double, 2>>>>> piece_polylines(P.size());
  {
    const std::vector<std::vector<int>> on_sheet = pieces_by_sheet(P);
    for_each_sheet([&](int s) {
      std::vector<const ConicRegion*> regions;
      for (int i : on_sheet[s]) regions.push_back(&P[i].region);
      auto lines = ConicRegion::polylines_of(regions, tol);
      for (size_t k = 0; k < lines.size(); ++k) piece_polylines[on_sheet[s][k]] = std::move(lines[k]);
    });
  }
  std::map<int, int> root_instance;
  for (int i = 0; i < static_cast<int>(P.size()); ++i) {
    int r = uf.find(i);
    auto it = root_instance.emplace(r, static_cast<int>(D.instances.size()));
    if (it.second) {
      TileInstance inst;
      inst.id = it.first->second;
      inst.kind = P[i].kind;
      if (P[i].kind == TileKind::Discrete) inst.motions = P[i].labels;
      if (P[i].kind == TileKind::Extrusion) inst.direction = P[i].dir;
      D.instances.push_back(inst);
    }
    P[i].instance = it.first->second;
    TileInstance& inst = D.instances[P[i].instance];
    const Sheet& sh = sheets_[P[i].sheet];
    double scale = std::sqrt(sh.chart.area_scale2().get_d());
    inst.area += std::fabs(P[i].region.chart_area()) * scale;
    for (auto& poly : piece_polylines[i]) {
      TilePiece tp;
      tp.plane = sh.key.plane;
      for (auto& loop : poly) {
        std::vector<std::array<double, 3>> l3;
        for (auto& q : loop) {
          std::array<double, 3> x;
          for (int k = 0; k < 3; ++k)
            x[k] = sh.chart.o[k].get_d() + q[0] * sh.chart.ea[k].get_d() + q[1] * sh.chart.eb[k].get_d();
          l3.push_back(x);
        }
        tp.loops.push_back(std::move(l3));
      }
      inst.pieces.push_back(std::move(tp));
    }
  }
  tiling.of_instance.assign(D.instances.size(), {});
  for (int i = 0; i < static_cast<int>(P.size()); ++i) tiling.of_instance[P[i].instance].push_back(i);
  return tiling;
}

// Per instance and piece: the sheet's chart X(u,v) = o + u ea + v eb and the exact border arcs
// r u^2 + s v^2 + t uv + p u + q v + w = 0 between algebraic endpoints (boundaries.json).
std::vector<ExactPiece> Engine::exact_boundaries(const Tiling& tiling) const {
  std::vector<ExactPiece> out;
  for (const Piece& piece : tiling.pieces) {
    const Sheet& sh = sheets_[piece.sheet];
    out.push_back({piece.instance, sh.key.plane, {sh.chart.o, sh.chart.ea, sh.chart.eb}, piece.region.exact_boundary()});
  }
  return out;
}

double Engine::display_tolerance() const {
  return opt_.tolerance > 0 ? opt_.tolerance : std::sqrt(opt_.r2.get_d()) / 100;
}

}  // namespace microtiles::pipeline
