// Adjacency between instances and its docking images (Sec. 6 of the paper: docking sites).
#include "pipeline/engine.hpp"

namespace microtiles::pipeline {

// Exact shared borders of positive length between different instances, inside a sheet (common
// arcs of two pieces) and across feature lines (common intervals of two pieces of different
// sheets, the same test that connect() uses).
SharedBorders Engine::find_adjacency(const Tiling& tiling, Decomposition& D) {
  const std::vector<Piece>& P = tiling.pieces;
  const LineBorders& on_lines = tiling.on_lines;
  const double tol = display_tolerance();
  ProgressStage stage("adjacency", 0);
  const auto t_adj = Clock::now();
  SharedBorders shared;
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
      for (const auto& part : parts) {
        adj.length += part->length();
        for (auto& line : part->polylines(tol)) adj.polylines.push_back(std::move(line));
        if (opt_.exact_boundaries) adj.exact.push_back(part->exact());
      }
      D.adjacency.push_back(std::move(adj));
    }
  }
  D.stats.seconds.adjacency = since(t_adj);
  return shared;
}

// The neighbour of T(τ) = img (T = motions[k] of τ) whose closure holds T(site), -1 if not one.
int Engine::docking_image(const Tiling& tiling, const SharedBorders& shared,
                          const std::vector<std::vector<int>>& neighbours, const TileAdjacency& adj,
                          const TileInstance& tau, size_t k) const {
  const std::vector<Piece>& P = tiling.pieces;
  const std::vector<std::vector<int>>& inst_pieces = tiling.of_instance;
  const int m = tau.motions[k], img = tau.images[k];
  if (m == 0) return tau.id == adj.a ? adj.b : adj.a;
  if (img < 0) return -1;
  const SharedBorder& site = *shared.at({adj.a, adj.b}).front();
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
}

// Docking images of the adjacencies with exactly one discrete end τ: where each T in F_o(τ) sends
// the docking site, found among the neighbours of T(τ) by an exact point test.
void Engine::docking_images(const Tiling& tiling, const SharedBorders& shared, UnionFind& cuf, Decomposition& D) {
  ProgressStage stage("docking images", 0);
  const std::vector<Piece>& P = tiling.pieces;
  const std::vector<std::vector<int>>& inst_pieces = tiling.of_instance;
  const int ni = static_cast<int>(D.instances.size());
  auto t_adj = Clock::now();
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
  auto dock = [&](const TileAdjacency& adj, const TileInstance& tau, size_t k) {
    return docking_image(tiling, shared, neighbours, adj, tau, k);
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

}  // namespace microtiles::pipeline
