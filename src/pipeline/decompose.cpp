// The pipeline of SPEC §2: features -> candidates -> slippage -> per-motion regions -> per-plane
// overlay -> instances -> classes. Geometry lives in conic_regions / polygon_sets.
#include "microtiles/decompose.hpp"

#include "pipeline/engine.hpp"

#include "core_sandbox.hpp"

namespace microtiles {


Rational radius_squared(const std::string& r_text) {
  auto r = parse_rational(r_text);
  if (!r && rational_problem(r_text) != "invalid number")
    throw InputError("invalid radius '" + r_text + "': " + rational_problem(r_text));
  if (!r) throw InputError("invalid radius '" + r_text + "': expected a decimal or p/q");
  if (sgn(*r) <= 0) throw InputError("invalid radius '" + r_text + "': r must be > 0");
  return *r * *r;
}

Rational radius_squared_relative(const std::string& factor_text, const Rational& diag2) {
  auto f = parse_rational(factor_text);
  if (!f && rational_problem(factor_text) != "invalid number")
    throw InputError("invalid --r-rel '" + factor_text + "': " + rational_problem(factor_text));
  if (!f) throw InputError("invalid --r-rel '" + factor_text + "': expected a decimal or p/q");
  if (sgn(*f) <= 0) throw InputError("invalid --r-rel '" + factor_text + "': must be > 0");
  return *f * *f * diag2;
}

namespace pipeline {

void progress(const std::string& what) {
  check_stop();
  static const bool on = isatty(2) || (std::getenv("MICROTILES_PROGRESS") && std::string(std::getenv("MICROTILES_PROGRESS")) == "1");
  if (on) std::cerr << "[microtiles] " << what << std::endl;
}

Decomposition Engine::run() {
  auto t_start = Clock::now();
  Decomposition D;
  D.input = scene_.path();
  D.options = opt_;
  D.dropped_degenerate = scene_.dropped_degenerate();
  D.dropped_duplicate = scene_.dropped_duplicate();
  if (sgn(opt_.r2) <= 0) throw InputError("r must be > 0");

  auto t = Clock::now();
  F_ = extract_features(scene_);
  if (opt_.oriented) check_orientable(scene_, F_);
  check_precision(scene_, F_, opt_.r2);
  D.stats.seconds.features = since(t);
  r_up_ = sqrt_upper(opt_.r2);

  t = Clock::now();
  progress("candidates...");
  C_ = generate_candidates(scene_, F_, {opt_.r2, opt_.oriented, opt_.reflections, opt_.threads});
  progress(std::to_string(C_.frames) + " frames, " + std::to_string(C_.motions.size()) + " motions");
  table_ = std::make_unique<MotionTable>(C_.motions, opt_.integer_products);
  D.stats.seconds.candidates = since(t);
  record_irrational_alignments(D, C_);

  t = Clock::now();
  progress("slippage...");
  build_sheets();
  compute_events();
  // Sheets are independent (each owns its exact numbers: CORE's are not shared across threads).
  parallel_for(static_cast<int>(sheets_.size()), opt_.threads, [&](int i) { slippage(sheets_[i]); });
  D.stats.seconds.slippage = since(t);

  // Per-motion regions and the per-sheet overlay (cells split by each P_T).
  t = Clock::now();
  for (int i = 0; i < static_cast<int>(F_.planes.size()); ++i) plane_index_[F_.planes[i]] = i;
  sheet_motions_.assign(sheets_.size(), {});
  {
    std::vector<Box3> sheet_boxes;
    for (const Sheet& sh : sheets_) sheet_boxes.push_back(sh.box);
    BoxGrid sheet_grid(sheet_boxes, 4 * r_up_ + 1);
    // The sheets each distinct window meets, then per motion the union of its windows', on
    // contiguous ranges of the thread pool, merged in order.
    std::vector<std::vector<int>> window_sheets(C_.window_boxes.size());
    parallel_for(static_cast<int>(window_sheets.size()), opt_.threads,
                 [&](int w) { window_sheets[w] = sheet_grid.query(C_.window_boxes[w]); });
    const int nm = static_cast<int>(C_.motions.size()), parts = std::max(1, std::min(nm - 1, 16 * opt_.threads));
    std::vector<std::vector<std::pair<int, int>>> found(parts);  // (sheet, motion)
    parallel_for(parts, opt_.threads, [&](int c) {
      const int lo = 1 + static_cast<int>(static_cast<long long>(nm - 1) * c / parts);
      const int hi = 1 + static_cast<int>(static_cast<long long>(nm - 1) * (c + 1) / parts);
      for (int m = lo; m < hi; ++m) {
        std::vector<int> hit;
        for (int w : C_.windows[m]) hit.insert(hit.end(), window_sheets[w].begin(), window_sheets[w].end());
        std::sort(hit.begin(), hit.end());
        hit.erase(std::unique(hit.begin(), hit.end()), hit.end());
        for (int s : hit) found[c].emplace_back(s, m);
      }
    });
    for (const auto& part : found)
      for (const auto& [s, m] : part) sheet_motions_[s].push_back(m);
  }
  {
    for (Sheet& sh : sheets_) sh.rotated.resize(table_->rotation_count());
  }
  overlay_seconds_.assign(sheets_.size(), 0);
  sheet_seconds_.assign(sheets_.size(), 0);
  // Sheets are independent here; each is computed sequentially, so the result does not depend
  // on the number of threads.
  progress("regions and overlay on " + std::to_string(sheets_.size()) + " sheets...");
  const auto t_sheets = Clock::now();
  compute_sheets();
  // Wall time of the parallel stage, split between regions and overlay in proportion to the
  // per-sheet times (their sums exceed the wall time with several threads).
  double split = 0, all = 0;
  for (size_t i = 0; i < sheets_.size(); ++i) {
    split += overlay_seconds_[i];
    all += sheet_seconds_[i];
  }
  D.stats.seconds.overlay = all > 0 ? since(t_sheets) * split / all : 0;
  for (const Sheet& sh : sheets_) {
    D.stats.windows_eroded += sh.eroded_windows;
    D.stats.windows_covered += sh.covered_windows;
    D.stats.cells_carried += static_cast<long long>(sh.carried_labels.size());
    D.stats.cells_computed += static_cast<long long>(sh.cells.size() - sh.carried_labels.size());
  }
  D.stats.seconds.regions = since(t) - D.stats.seconds.overlay;

  // Instances.
  t = Clock::now();
  progress("instances and classes...");
  std::vector<Piece> P = pieces();
  UnionFind uf(static_cast<int>(P.size()));
  progress(std::to_string(P.size()) + " pieces; connecting across feature edges...");
  const LineBorders on_lines = line_borders(P);
  connect(P, on_lines, uf);
  progress("areas and polylines...");
  // Polylines per sheet, so that two pieces sharing an arc get the same points (display only).
  const double tol = opt_.tolerance > 0 ? opt_.tolerance : std::sqrt(opt_.r2.get_d()) / 100;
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

  // Adjacency between different instances (Sec. 6 docking sites): exact shared borders of
  // positive length, inside a sheet (common arcs of two pieces) and across feature lines (common
  // intervals of two pieces of different sheets, the same test that connect() uses).
  progress("adjacency...");
  auto t_adj = Clock::now();
  std::map<std::pair<int, int>, std::vector<std::unique_ptr<SharedBorder>>> shared;
  {
    auto add = [&](int i, int j, std::unique_ptr<SharedBorder> b) {
      if (!b) return;
      const int a = std::min(P[i].instance, P[j].instance), c = std::max(P[i].instance, P[j].instance);
      shared[{a, c}].push_back(std::move(b));
    };
    const std::vector<std::vector<int>> on_sheet = pieces_by_sheet(P);
    // One job per sheet: a sheet's pieces share exact numbers only with each other (as in overlay()).
    std::vector<std::vector<std::tuple<int, int, std::unique_ptr<SharedBorder>>>> in_sheet(sheets_.size());
    for_each_sheet([&](int s) {
      std::vector<const ConicRegion*> regions;
      std::vector<int> group;
      for (int i : on_sheet[s]) {
        regions.push_back(&P[i].region);
        group.push_back(P[i].instance);
      }
      for (auto& f : SharedBorder::among(regions, group, sheets_[s].chart))
        in_sheet[s].emplace_back(on_sheet[s][f.i], on_sheet[s][f.j], std::move(f.border));
    });
    for (auto& found : in_sheet)
      for (auto& [i, j, b] : found) add(i, j, std::move(b));
    for (size_t l = 0; l < F_.lines.size(); ++l) {
      const FeatureLine& L = F_.lines[l];
      const Vec3 d = L.q - L.p;
      const auto& iv = on_lines[l];
      // Pairs whose certified enclosures overlap, swept along the line, then in index order.
      std::vector<std::pair<double, double>> bounds;
      std::vector<size_t> order(iv.size());
      for (size_t a = 0; a < iv.size(); ++a) bounds.push_back(interval_bounds(*iv[a].second));
      std::iota(order.begin(), order.end(), 0);
      std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return bounds[a].first < bounds[b].first; });
      std::vector<std::pair<size_t, size_t>> pairs;
      for (size_t x = 0; x < order.size(); ++x)
        for (size_t y = x + 1; y < order.size() && bounds[order[y]].first <= bounds[order[x]].second; ++y)
          pairs.emplace_back(std::min(order[x], order[y]), std::max(order[x], order[y]));
      std::sort(pairs.begin(), pairs.end());
      for (const auto& [a, b] : pairs) {
        const int i = iv[a].first, j = iv[b].first;
        if (P[i].sheet == P[j].sheet || P[i].instance == P[j].instance) continue;
        add(i, j, SharedBorder::of_intervals(*iv[a].second, *iv[b].second, L.p, d));
      }
    }
    for (auto& [key, parts] : shared) {
      TileAdjacency adj;
      adj.a = key.first;
      adj.b = key.second;
      std::string exact = "[";
      for (size_t k = 0; k < parts.size(); ++k) {
        adj.length += parts[k]->length();
        for (auto& line : parts[k]->polylines(tol)) adj.polylines.push_back(std::move(line));
        if (opt_.exact_boundaries) exact += (k ? "," : "") + parts[k]->exact_json();
      }
      if (opt_.exact_boundaries) adj.exact = exact + "]";
      D.adjacency.push_back(std::move(adj));
    }
  }
  D.stats.seconds.adjacency = since(t_adj);

  if (opt_.exact_boundaries) {
    // Per instance and piece: the sheet's chart X(u,v) = o + u ea + v eb and the exact border arcs
    // r u^2 + s v^2 + t uv + p u + q v + w = 0 between algebraic endpoints.
    std::ostringstream js;
    auto vec = [](const Vec3& v) {
      return "[\"" + to_string(v.x) + "\",\"" + to_string(v.y) + "\",\"" + to_string(v.z) + "\"]";
    };
    js << "{\"format\":\"microtiles-boundaries/1\",\"pieces\":[";
    for (size_t i = 0; i < P.size(); ++i) {
      const PlaneChart& ch = sheets_[P[i].sheet].chart;
      js << (i ? "," : "") << "{\"instance\":" << P[i].instance << ",\"plane\":" << sheets_[P[i].sheet].key.plane
         << ",\"chart\":{\"o\":" << vec(ch.o) << ",\"ea\":" << vec(ch.ea) << ",\"eb\":" << vec(ch.eb)
         << "},\"loops\":" << P[i].region.exact_boundary_json() << "}";
    }
    js << "]}";
    D.boundaries_json = js.str();
  }

  progress("discrete classes...");
  // Classes. Discrete: tau ~ T(tau) for T in F_o(tau); F_o(T tau) = F_o(tau) T^-1 names the target.
  const int ni = static_cast<int>(D.instances.size());
  UnionFind cuf(ni);
  std::vector<std::vector<int>> inst_pieces(ni);
  for (int i = 0; i < static_cast<int>(P.size()); ++i) inst_pieces[P[i].instance].push_back(i);
  // A face under each instance's first piece, one job per sheet (see the shared borders above).
  std::vector<std::vector<int>> first_on_sheet(sheets_.size());
  for (const auto& inst : D.instances) first_on_sheet[P[inst_pieces[inst.id][0]].sheet].push_back(inst.id);
  for_each_sheet([&](int s) {
    const Sheet& sh = sheets_[s];
    if (first_on_sheet[s].empty()) return;
    // The sheet's faces in its chart, with their chart boxes (once, not per instance).
    std::vector<std::array<P2, 3>> face2;
    std::vector<ChartBox> face_box;
    for (int f : sh.faces) {
      const auto& t = tris_[f];
      face2.push_back({sh.chart.to2d(t[0]), sh.chart.to2d(t[1]), sh.chart.to2d(t[2])});
      face_box.push_back(chart_box(std::vector<std::array<P2, 3>>{face2.back()}));
    }
    std::vector<std::optional<ConicRegion>> face_region(sh.faces.size());  // built once asked
    for (int id : first_on_sheet[s]) {
      const Piece& piece = P[inst_pieces[id][0]];
      const auto range = piece.region.u_range();
      ChartBox box;
      if (!range || !piece.region.outer_box(&box.lo, &box.hi)) continue;
      for (size_t k = 0; k < sh.faces.size(); ++k) {
        const int f = sh.faces[k];
        if (!face_box[k].meets(box) || u_apart(*range, *u_reach(sh.chart, tri_boxes_[f], 0))) continue;
        if (!face_region[k]) face_region[k] = ConicRegion::from_rational(RatPolygonSet::from_triangles({face2[k]}));
        if (piece.region.do_intersect(*face_region[k])) {
          D.instances[id].face = f;
          break;
        }
      }
    }
  });
  progress("motion images of discrete instances...");
  // Instances holding a motion: T(tau) has T^-1 in its F_o, which narrows the search at once.
  std::vector<std::vector<int>> holders(C_.motions.size());
  for (const auto& inst : D.instances)
    for (int m : inst.motions) holders[m].push_back(inst.id);
  auto label_count = [&](int j) { return D.instances[j].motions.size(); };
  for (auto& h : holders)  // by label count, so that those with as many labels are one range
    std::stable_sort(h.begin(), h.end(), [&](int a, int b) { return label_count(a) < label_count(b); });
  // Candidates narrowed by rational motions and lookups; the rare ties settled by exact point
  // location.
  std::vector<int> discrete_ids;
  for (const auto& inst : D.instances)
    if (inst.kind == TileKind::Discrete) discrete_ids.push_back(inst.id);
  // The image holds T^-1 among as many labels, and a piece on the sheet T carries tau's first
  // piece onto; most often that leaves one. The inverses of the labels are looked up once.
  std::vector<int> inverse_of(C_.motions.size(), -2);
  for (int id : discrete_ids)
    for (int m : D.instances[id].motions) inverse_of[m] = -1;
  parallel_for(static_cast<int>(C_.motions.size()), opt_.threads, [&](int m) {
    if (inverse_of[m] == -1) inverse_of[m] = table_->times_inverse(0, m);  // motions[0] is the identity
  });
  // T(tau) is the image itself, so the image's box meets the box of T(box of tau): boxes of the
  // discrete instances from their pieces' outer boxes.
  std::vector<std::optional<Box3>> inst_box(ni);
  for (const Piece& piece : P) {
    ChartBox c;
    if (piece.kind != TileKind::Discrete || !piece.region.outer_box(&c.lo, &c.hi)) continue;
    const Box3 b = space_box(sheets_[piece.sheet].chart, c);
    std::optional<Box3>& all = inst_box[piece.instance];
    all = all ? merge(*all, b) : b;
  }
  std::vector<std::vector<int>> sheets_of(ni);  // per instance, sorted
  for (size_t i = 0; i < P.size(); ++i) sheets_of[P[i].instance].push_back(P[i].sheet);
  for (auto& v : sheets_of) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  for (int id : discrete_ids) {  // the rotated planes, once per sheet and rotation, before the threads read them
    Sheet& first = sheets_[P[inst_pieces[id][0]].sheet];
    for (int m : D.instances[id].motions)
      if (!first.rotated[table_->rotation_id(m)].known) first.rotated[table_->rotation_id(m)] = rotated_plane(first, C_.motions[m]);
  }
  // The image of instance `inst` under its label slot mk, by narrowing (safe on threads): set
  // when one candidate is left, else the candidates are kept in `tied` (settled by settle()).
  auto direct_image = [&](TileInstance& inst, size_t mk, std::vector<std::pair<size_t, std::vector<int>>>& tied) {
    const int m = inst.motions[mk];
    if (m == 0) {
      inst.images[mk] = inst.id;
      return;
    }
    const int first_sheet = P[inst_pieces[inst.id][0]].sheet;
    std::vector<int> same;
    if (inverse_of[m] >= 0) {
      const std::vector<int>& h = holders[inverse_of[m]];
      const size_t count = inst.motions.size();
      const auto lo = std::partition_point(h.begin(), h.end(), [&](int j) { return label_count(j) < count; });
      const auto hi = std::partition_point(lo, h.end(), [&](int j) { return label_count(j) == count; });
      if (hi - lo == 1) {
        same.push_back(*lo);
      } else if (const int target = image_sheet(first_sheet, m, sheets_[first_sheet].rotated[table_->rotation_id(m)]);
                 target >= 0 && inst_box[inst.id]) {
        const Box3 image = rigid_image_box(*inst_box[inst.id], C_.motions[m]);
        for (auto it = lo; it != hi; ++it)
          if (std::binary_search(sheets_of[*it].begin(), sheets_of[*it].end(), target) && inst_box[*it] &&
              boxes_meet(*inst_box[*it], image))
            same.push_back(*it);
      }
    }
    // Narrow the candidates to those whose F_o holds U T^-1 for the labels U of tau, one label at
    // a time, until at most one is left (the image's F_o is exactly F_o(tau) T^-1).
    for (size_t k = 0; k < inst.motions.size() && same.size() > 1; ++k) {
      if (inst.motions[k] == 0) continue;  // U = id gives T^-1, which they all hold
      const int ut = table_->times_inverse(inst.motions[k], m);
      if (ut < 0) {
        same.clear();
        break;
      }
      std::vector<int> keep;
      for (int j : same)
        if (std::binary_search(D.instances[j].motions.begin(), D.instances[j].motions.end(), ut))
          keep.push_back(j);
      same.swap(keep);
    }
    if (same.size() == 1)
      inst.images[mk] = same[0];
    else if (!same.empty())
      tied.emplace_back(mk, std::move(same));
  };
  // Ties settled by exact point location (CORE: not on the threads).
  auto settle = [&](TileInstance& inst, const std::vector<std::pair<size_t, std::vector<int>>>& tied) {
    const Piece& src = P[inst_pieces[inst.id][0]];
    for (const auto& [mk, candidates] : tied)
      for (int j : candidates) {
        for (int pi : inst_pieces[j])
          if (src.region.maps_into(sheets_[src.sheet].chart, C_.motions[inst.motions[mk]], P[pi].region,
                                   sheets_[P[pi].sheet].chart)) {
            inst.images[mk] = j;
            break;
          }
        if (inst.images[mk] >= 0) break;
      }
  };
  // One instance per orbit, in instance order, gets its images directly; each of its images
  // U(tau) then follows from them: T'(U tau) = (T' U)(tau), and T' U is a label of tau (F_o(U tau)
  // = F_o(tau) U^-1). Labels where that fails are found directly too.
  std::vector<int> source(ni, -1);  // the orbit's first instance
  std::vector<size_t> via(ni, 0);   // its label slot U with U(first) = this instance
  for (int id : discrete_ids) {
    TileInstance& inst = D.instances[id];
    inst.images.assign(inst.motions.size(), -1);
    if (source[id] >= 0) continue;
    std::vector<std::pair<size_t, std::vector<int>>> tied;
    for (size_t mk = 0; mk < inst.motions.size(); ++mk) direct_image(inst, mk, tied);
    settle(inst, tied);
    for (size_t mk = 0; mk < inst.motions.size() && opt_.orbit_images; ++mk) {
      const int j = inst.images[mk];
      if (j > id && source[j] < 0) {
        source[j] = id;
        via[j] = mk;
      }
    }
  }
  std::vector<std::vector<std::pair<size_t, std::vector<int>>>> ties(ni);  // (label slot, candidates)
  parallel_for(static_cast<int>(discrete_ids.size()), opt_.threads, [&](int n) {
    TileInstance& inst = D.instances[discrete_ids[n]];
    if (source[inst.id] < 0) return;
    const TileInstance& first = D.instances[source[inst.id]];
    for (size_t mk = 0; mk < inst.motions.size(); ++mk) {
      if (inst.motions[mk] != 0) {
        const int v = table_->product(inst.motions[mk], first.motions[via[inst.id]]);
        if (v >= 0) {
          auto at = std::lower_bound(first.motions.begin(), first.motions.end(), v);
          if (at != first.motions.end() && *at == v && first.images[at - first.motions.begin()] >= 0) {
            inst.images[mk] = first.images[at - first.motions.begin()];
            continue;
          }
        }
      }
      direct_image(inst, mk, ties[inst.id]);
    }
  });
  long long inconsistent = 0;
  for (int id : discrete_ids) {
    TileInstance& inst = D.instances[id];
    settle(inst, ties[id]);
    for (size_t mk = 0; mk < inst.motions.size(); ++mk) {
      if (inst.motions[mk] == 0) continue;
      if (inst.images[mk] < 0) {
        ++inconsistent;
        continue;
      }
      cuf.unite(id, inst.images[mk]);
    }
  }
  if (inconsistent > 0) {
    std::cerr << "warning: " << inconsistent
              << " motion image(s) of instances not found; result marked incomplete\n";
    D.complete = false;
  }
  progress("docking images...");
  // Docking images of the adjacencies with exactly one discrete end τ: where each T in F_o(τ)
  // sends the docking site, found among the neighbours of T(τ) by an exact point test.
  {
    std::vector<std::vector<int>> neighbours(ni);
    std::vector<std::vector<int>> docked(ni);  // per discrete τ: its adjacencies with a slippable end
    for (size_t a = 0; a < D.adjacency.size(); ++a) {
      const TileAdjacency& adj = D.adjacency[a];
      neighbours[adj.a].push_back(adj.b);
      neighbours[adj.b].push_back(adj.a);
      const bool da = D.instances[adj.a].kind == TileKind::Discrete, db = D.instances[adj.b].kind == TileKind::Discrete;
      if (da != db) docked[da ? adj.a : adj.b].push_back(static_cast<int>(a));
    }
    t_adj = Clock::now();
    auto site_of = [&](const TileAdjacency& adj) -> const SharedBorder& { return *shared.at({adj.a, adj.b}).front(); };
    // The neighbour of T(τ) = img (T = motions[k] of τ) whose closure holds T(site), -1 if not one.
    auto dock = [&](const TileAdjacency& adj, const TileInstance& tau, size_t k) {
      const int m = tau.motions[k], img = tau.images[k];
      if (m == 0) return tau.id == adj.a ? adj.b : adj.a;
      if (img < 0) return -1;
      const SharedBorder& site = site_of(adj);
      const RigidMotion& T = C_.motions[m];
      // T(p) lies on the border of T(τ), so it is in the closure of a neighbour c exactly when it
      // lies on a border T(τ) shares with c; those are compared curve by curve. Only when that
      // does not tell, or finds nothing, the closures are searched with point locations.
      int found = -1, count = 0;
      bool unsure = false;
      for (int c : neighbours[img]) {
        bool on = false;
        for (const auto& b : shared.at({std::min(img, c), std::max(img, c)})) {
          const SharedBorder::SiteVerdict v = site.site_on(T, *b);
          on = v == SharedBorder::SiteVerdict::Yes;
          unsure |= v == SharedBorder::SiteVerdict::Unknown;
          if (on) break;
        }
        if (on) {
          found = c;
          ++count;
        }
      }
      auto by_closures = [&] {
        int hit = -1, hits = 0;
        for (int c : neighbours[img])
          for (int pi : inst_pieces[c])
            if (site.maps_into(T, P[pi].region, sheets_[P[pi].sheet].chart)) {
              hit = c;
              ++hits;
              break;
            }
        return hits == 1 ? hit : -1;
      };
      if (unsure || count == 0) return by_closures();
#ifndef NDEBUG
      if ((count == 1 ? found : -1) != by_closures())
        throw std::logic_error("internal error: docking image by shared borders differs from the point test");
#endif
      return count == 1 ? found : -1;
    };
    // Within a class the answers carry over. Let ρ be the first instance of the class and
    // σ = S(ρ) with S in F_o(ρ); an adjacency of σ with site p asks, for each U in F_o(σ), for the
    // neighbour of U(σ) holding U(p). With V = U S in F_o(ρ) and U(σ) = V(ρ) that is the neighbour of
    // V(ρ) holding V(x), x = S^-1(p): one question per point x of ρ, whatever σ asks it. A carrier
    // keeps the answers for one x by the slot of V in F_o(ρ) (-2: not known); a site that maps
    // exactly onto a carrier's x copies them, any other slot is computed (and its site becomes a
    // carrier).
    struct Carrier {
      int adjacency;
      RigidMotion S_inverse;  // x = S^-1(site of the adjacency)
      std::vector<int> answer;
    };
    std::map<int, int> first_of_class;  // union-find root -> first discrete instance
    for (const auto& inst : D.instances)
      if (inst.kind == TileKind::Discrete) first_of_class.emplace(cuf.find(inst.id), inst.id);
    std::map<int, std::vector<Carrier>> carriers;  // by ρ
    for (const auto& sigma : D.instances) {
      if (sigma.kind != TileKind::Discrete || docked[sigma.id].empty()) continue;
      const TileInstance& rho = D.instances[first_of_class.at(cuf.find(sigma.id))];
      int j = -1;  // the slot of S in F_o(ρ)
      for (size_t k = 0; k < rho.images.size() && j < 0; ++k)
        if (rho.images[k] == sigma.id) j = static_cast<int>(k);
      std::vector<int> slot;  // slot[k]: that of V = U S in F_o(ρ) for U = motions[k] of σ, or -1
      if (j >= 0) {
        for (size_t k = 0; k < sigma.motions.size(); ++k) {
          int v = -1;
          const int V = table_->product(sigma.motions[k], rho.motions[j]);  // U S
          if (V >= 0) {
            auto it = std::lower_bound(rho.motions.begin(), rho.motions.end(), V);
            if (it != rho.motions.end() && *it == V) v = static_cast<int>(it - rho.motions.begin());
          }
          // Identities answer by definition (the adjacency's other end), not by the point test.
          if (v >= 0 && (sigma.motions[k] == 0 || rho.motions[v] == 0 || sigma.images[k] < 0 ||
                         sigma.images[k] != rho.images[v]))
            v = -1;
          slot.push_back(v);
        }
      }
      std::vector<Carrier>& known = carriers[rho.id];
      for (int a : docked[sigma.id]) {
        TileAdjacency& adj = D.adjacency[a];
        const Carrier* from = nullptr;
        if (j >= 0)
          for (const Carrier& c : known)
            if (site_of(D.adjacency[c.adjacency]).site_maps_to(C_.motions[rho.motions[j]] * c.S_inverse, site_of(adj))) {
              from = &c;
              break;
            }
        adj.images.resize(sigma.motions.size());
        for (size_t k = 0; k < adj.images.size(); ++k) {
          const int v = slot.empty() ? -1 : slot[k];
          if (from && v >= 0 && from->answer[v] != -2) {
            adj.images[k] = from->answer[v];
#ifndef NDEBUG
            if (adj.images[k] != dock(adj, sigma, k))
              throw std::logic_error("internal error: a docking image carried over within a class differs");
#endif
          } else {
            adj.images[k] = dock(adj, sigma, k);
          }
        }
        if (!from && j >= 0) {
          Carrier c{a, C_.motions[rho.motions[j]].inverse(), std::vector<int>(rho.motions.size(), -2)};
          for (size_t k = 0; k < slot.size(); ++k)
            if (slot[k] >= 0) c.answer[slot[k]] = adj.images[k];
          known.push_back(std::move(c));
        }
      }
    }
    D.stats.seconds.adjacency += since(t_adj);
  }
  progress("slippable classes...");
  // Slippable classes (SPEC §1): planar components by their sheet configuration, extrusion
  // components by exact congruence of their cross-section profile.
  std::vector<int> planar_ids, extrusion_ids;
  for (const auto& inst : D.instances) {
    if (inst.kind == TileKind::Planar) planar_ids.push_back(inst.id);
    if (inst.kind == TileKind::Extrusion) extrusion_ids.push_back(inst.id);
  }
  {
    std::map<std::vector<Rational>, int> by_config;
    for (int id : planar_ids) {
      auto key = sheet_configuration(P, inst_pieces[id]);
      auto it = by_config.emplace(key, id);
      if (!it.second) cuf.unite(id, it.first->second);
    }
  }
  {
    std::vector<std::vector<int>> pieces_of;
    std::vector<Vec3> dirs;
    for (int id : extrusion_ids) {
      pieces_of.push_back(inst_pieces[id]);
      dirs.push_back(*D.instances[id].direction);
    }
    const std::vector<Profile> profiles = extrusion_profiles(P, on_lines, pieces_of, dirs);
    std::vector<int> reps;  // one instance per class found so far
    for (size_t i = 0; i < extrusion_ids.size(); ++i) {
      bool placed = false;
      for (int r : reps)
        if (congruent(profiles[r], profiles[i])) {
          cuf.unite(extrusion_ids[i], extrusion_ids[r]);
          placed = true;
          break;
        }
      if (!placed) reps.push_back(static_cast<int>(i));
    }
  }
  number_classes(D, cuf);
  progress("classes done");
  D.stats.seconds.classes = since(t);

  fill_scene_stats(D, scene_, F_, std::move(C_));
  keep_tile_motions(D);
  D.stats.seconds.total = since(t_start);
  return D;
}


}  // namespace pipeline

Decomposition decompose(const Scene& scene, const Options& options) {
  CoreSandbox sandbox;  // CORE's diagnostics file, for library callers too (issue 28)
  pipeline::Engine e(scene, options);
  return e.run();
}

}  // namespace microtiles
