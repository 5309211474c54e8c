// Classes of instances (SPEC §1, §2.9): discrete ones as orbits, tau ~ T(tau) for T in
// F_o(tau), with each instance's motion images; slippable ones by their exact local configuration.
#include "pipeline/engine.hpp"

namespace microtiles::pipeline {

// For each instance, a face of S under its first piece (decomposition.json's "face").
void Engine::locate_faces(const Tiling& tiling, Decomposition& D) {
  const std::vector<Piece>& P = tiling.pieces;
  const std::vector<std::vector<int>>& inst_pieces = tiling.of_instance;
  // One job per sheet (a sheet's pieces share exact numbers only with each other).
  std::vector<std::vector<int>> first_on_sheet(sheets_.size());
  for (const auto& inst : D.instances) first_on_sheet[P[inst_pieces[inst.id][0]].sheet].push_back(inst.id);
  for_each_sheet([&](int s) {
    const Sheet& sh = sheets_[s];
    if (first_on_sheet[s].empty()) return;
    // The sheet's faces in its chart, with their chart boxes (once, not per instance).
    std::vector<std::array<P2, 3>> face2;
    std::vector<ChartBox> face_box;
    for (int f : sh.faces) {
      const auto& t = index_.tris[f];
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
        if (!face_box[k].meets(box) || u_apart(*range, *u_reach(sh.chart, index_.tri_boxes[f], 0))) continue;
        if (!face_region[k]) face_region[k] = ConicRegion::from_rational(RatPolygonSet::from_triangles({face2[k]}));
        if (piece.region.do_intersect(*face_region[k])) {
          D.instances[id].face = f;
          break;
        }
      }
    }
  });
}

// What narrowing an instance's images reads: who holds each motion, the labels' inverses, boxes
// and sheets of the instances; and the rotated planes the threads will read, filled first.
Engine::ImageIndex Engine::image_index(const Tiling& tiling, const Decomposition& D) {
  const std::vector<Piece>& P = tiling.pieces;
  const std::vector<std::vector<int>>& inst_pieces = tiling.of_instance;
  const int ni = static_cast<int>(D.instances.size());
  // Instances holding a motion: T(tau) has T^-1 in its F_o, which narrows the search at once.
  ImageIndex x;
  std::vector<std::vector<int>>& holders = x.holders;
  holders.assign(C_.motions.size(), {});
  for (const auto& inst : D.instances)
    for (int m : inst.motions) holders[m].push_back(inst.id);
  auto label_count = [&](int j) { return D.instances[j].motions.size(); };
  for (auto& h : holders)  // by label count, so that those with as many labels are one range
    std::stable_sort(h.begin(), h.end(), [&](int a, int b) { return label_count(a) < label_count(b); });
  // Candidates narrowed by rational motions and lookups; the rare ties settled by exact point
  // location.
  std::vector<int>& discrete_ids = x.discrete_ids;
  for (const auto& inst : D.instances)
    if (inst.kind == TileKind::Discrete) discrete_ids.push_back(inst.id);
  // The image holds T^-1 among as many labels, and a piece on the sheet T carries tau's first
  // piece onto; most often that leaves one. The inverses of the labels are looked up once.
  std::vector<int>& inverse_of = x.inverse_of;
  inverse_of.assign(C_.motions.size(), -2);
  for (int id : discrete_ids)
    for (int m : D.instances[id].motions) inverse_of[m] = -1;
  parallel_for(static_cast<int>(C_.motions.size()), opt_.threads, [&](int m) {
    if (inverse_of[m] == -1) inverse_of[m] = table_->times_inverse(0, m);  // motions[0] is the identity
  });
  // T(tau) is the image itself, so the image's box meets the box of T(box of tau): boxes of the
  // discrete instances from their pieces' outer boxes.
  std::vector<std::optional<Box3>>& inst_box = x.boxes;
  inst_box.assign(ni, std::nullopt);
  for (int id : discrete_ids) inst_box[id] = pieces_box(P, inst_pieces[id]);
  std::vector<std::vector<int>>& sheets_of = x.sheets_of;
  sheets_of.assign(ni, {});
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
  return x;
}

// The image of instance `inst` under its label slot mk, by narrowing (safe on threads): set when
// one candidate is left, else the candidates are kept in `tied` (settled by settle()).
void Engine::direct_image(const Tiling& tiling, const ImageIndex& x, const Decomposition& D, TileInstance& inst,
                          size_t mk, Ties& tied) const {
  const std::vector<Piece>& P = tiling.pieces;
  const std::vector<std::vector<int>>& inst_pieces = tiling.of_instance;
  const auto& holders = x.holders;
  const auto& inverse_of = x.inverse_of;
  const auto& inst_box = x.boxes;
  const auto& sheets_of = x.sheets_of;
  auto label_count = [&](int j) { return D.instances[j].motions.size(); };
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
}

// Ties settled by exact point location (CORE: not on the threads).
void Engine::settle(const Tiling& tiling, TileInstance& inst, const Ties& tied) const {
  const std::vector<Piece>& P = tiling.pieces;
  const std::vector<std::vector<int>>& inst_pieces = tiling.of_instance;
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
}

// F_o(T tau) = F_o(tau) T^-1 names the image: each discrete instance's images under its motions,
// and the classes as the orbits they join.
UnionFind Engine::discrete_classes(const Tiling& tiling, Decomposition& D) {
  ProgressStage stage("classes", 0);
  locate_faces(tiling, D);
  const int ni = static_cast<int>(D.instances.size());
  UnionFind cuf(ni);
  progress_detail("motion images of discrete instances");
  const ImageIndex x = image_index(tiling, D);
  const std::vector<int>& discrete_ids = x.discrete_ids;
  // One instance per orbit, in instance order, gets its images directly; each of its images
  // U(tau) then follows from them: T'(U tau) = (T' U)(tau), and T' U is a label of tau (F_o(U tau)
  // = F_o(tau) U^-1). Labels where that fails are found directly too.
  std::vector<int> source(ni, -1);  // the orbit's first instance
  std::vector<size_t> via(ni, 0);   // its label slot U with U(first) = this instance
  for (int id : discrete_ids) {
    TileInstance& inst = D.instances[id];
    inst.images.assign(inst.motions.size(), -1);
    if (source[id] >= 0) continue;
    Ties tied;
    for (size_t mk = 0; mk < inst.motions.size(); ++mk) direct_image(tiling, x, D, inst, mk, tied);
    settle(tiling, inst, tied);
    for (size_t mk = 0; mk < inst.motions.size() && routes_.orbit_images; ++mk) {
      const int j = inst.images[mk];
      if (j > id && source[j] < 0) {
        source[j] = id;
        via[j] = mk;
      }
    }
  }
  std::vector<Ties> ties(ni);  // (label slot, candidates)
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
      direct_image(tiling, x, D, inst, mk, ties[inst.id]);
    }
  });
  long long inconsistent = 0;
  for (int id : discrete_ids) {
    TileInstance& inst = D.instances[id];
    settle(tiling, inst, ties[id]);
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
  return cuf;
}

// Slippable classes (SPEC §1): planar components by their sheet configuration, extrusion
// components by exact congruence of their cross-section profile.
void Engine::slippable_classes(const Tiling& tiling, UnionFind& cuf, Decomposition& D) {
  ProgressStage stage("slippable classes", 0);
  const std::vector<Piece>& P = tiling.pieces;
  const std::vector<std::vector<int>>& inst_pieces = tiling.of_instance;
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
    const std::vector<Profile> profiles = extrusion_profiles(P, tiling.on_lines, pieces_of, dirs);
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
}

namespace {

// A site's docking images as a table over (j, g), -2 where it says nothing.
bool compatible(const std::vector<int>& carrier, const std::vector<int>& table) {
  for (size_t s = 0; s < table.size(); ++s)
    if (carrier[s] != -2 && table[s] != -2 && carrier[s] != table[s]) return false;
  return true;
}

}  // namespace

// One discrete class in compact form (SPEC §4, microtiles/2), read off τ_0's motions and images:
// G, the canonical C_j (the least motion of F_o(τ_0) onto τ_j), and each docking site's images
// as a table over the (j, g) of V = U C_σ = C_j g, shared by the sites with one table. False
// (nothing written) when the lists do not have that form or a product is no candidate.
bool Engine::compact_class(TileClass& k, const std::vector<std::vector<int>>& docked, Decomposition& D) const {
  const TileInstance& rho = D.instances[size_t(k.instances[0])];
  const size_t n = k.instances.size();
  std::unordered_map<int, int> index_of;  // instance id -> j
  for (size_t j = 0; j < n; ++j) index_of.emplace(k.instances[j], static_cast<int>(j));
  std::vector<int> canonical(n, -1), stabilizer;
  for (size_t v = 0; v < rho.motions.size(); ++v) {
    const auto it = index_of.find(v < rho.images.size() ? rho.images[v] : -1);
    if (it == index_of.end()) return false;
    if (canonical[size_t(it->second)] < 0) canonical[size_t(it->second)] = rho.motions[v];  // sorted: the least
    if (it->first == rho.id) stabilizer.push_back(rho.motions[v]);
  }
  if (canonical[0] != 0 || std::count(canonical.begin(), canonical.end(), -1) ||
      rho.motions.size() != n * stabilizer.size())
    return false;
  const size_t order = stabilizer.size();
  // (j, g) of each slot v of F_o(τ_0): g = C_j^-1 V.
  std::vector<int> inverse_canonical(n), jg_of(rho.motions.size());
  for (size_t j = 0; j < n; ++j)
    if ((inverse_canonical[j] = table_->times_inverse(0, canonical[j])) < 0) return false;
  for (size_t v = 0; v < rho.motions.size(); ++v) {
    const int j = index_of.at(rho.images[v]);
    const int g = table_->product(inverse_canonical[size_t(j)], rho.motions[v]);
    const auto it = std::lower_bound(stabilizer.begin(), stabilizer.end(), g);
    if (g < 0 || it == stabilizer.end() || *it != g) return false;
    jg_of[v] = j * static_cast<int>(order) + static_cast<int>(it - stabilizer.begin());
  }
  std::vector<std::vector<int>> carriers;
  std::vector<std::pair<int, int>> carrier_of;  // (adjacency, carrier)
  int last = -1;
  for (size_t i = 0; i < n; ++i) {
    const TileInstance& sigma = D.instances[size_t(k.instances[i])];
    if (docked[size_t(sigma.id)].empty()) continue;
    // (j, g) of U C_σ per motion U of σ; the identity's slot holds the site's other end, so that
    // only sites that are images of each other share a table (a copy of τ_0's part reads its
    // neighbours there, pipeline/parts.hpp).
    std::vector<int> slot(sigma.motions.size(), -1);
    for (size_t u = 0; u < sigma.motions.size(); ++u) {
      const int V = table_->product(sigma.motions[u], canonical[i]);
      const auto it = std::lower_bound(rho.motions.begin(), rho.motions.end(), V);
      if (V < 0 || it == rho.motions.end() || *it != V) return false;
      slot[u] = jg_of[size_t(it - rho.motions.begin())];
    }
    for (int a : docked[size_t(sigma.id)]) {
      const TileAdjacency& adj = D.adjacency[size_t(a)];
      if (adj.images.size() != slot.size()) return false;
      std::vector<int> table(n * order, -2);
      for (size_t u = 0; u < slot.size(); ++u)
        if (slot[u] >= 0) table[size_t(slot[u])] = adj.images[u];
      // The carrier matched last first: congruent sites come in runs.
      int c = -1;
      if (last >= 0 && compatible(carriers[size_t(last)], table)) c = last;
      for (int e = 0; c < 0 && e < static_cast<int>(carriers.size()); ++e)
        if (e != last && compatible(carriers[size_t(e)], table)) c = e;
      if (c < 0) {
        c = static_cast<int>(carriers.size());
        carriers.push_back(std::move(table));
      } else {
        std::vector<int>& known = carriers[size_t(c)];
        for (size_t s = 0; s < table.size(); ++s)
          if (known[s] == -2) known[s] = table[s];
      }
      last = c;
      carrier_of.emplace_back(a, c);
    }
  }
  k.representative = rho.id;
  k.stabilizer = std::move(stabilizer);
  for (auto& table : carriers) std::replace(table.begin(), table.end(), -2, -1);  // asked by no site
  k.docking = std::move(carriers);
  for (size_t j = 0; j < n; ++j) D.instances[size_t(k.instances[j])].canonical = canonical[j];
  for (const auto& [a, c] : carrier_of) D.adjacency[size_t(a)].carrier = c;
  return true;
}

void Engine::compact_form(Decomposition& D) const {
  std::vector<std::vector<int>> docked(D.instances.size());  // per discrete instance: adjacencies with images
  for (size_t a = 0; a < D.adjacency.size(); ++a) {
    const TileAdjacency& adj = D.adjacency[a];
    if (adj.images.empty()) continue;
    docked[size_t(D.instances[size_t(adj.a)].kind == TileKind::Discrete ? adj.a : adj.b)].push_back(static_cast<int>(a));
  }
  for (TileClass& k : D.classes)
    if (k.kind == TileKind::Discrete && !k.instances.empty() && !compact_class(k, docked, D))
      std::cerr << "warning: class " << k.id << " has no compact form; decomposition.json lists its F_o\n";
}

}  // namespace microtiles::pipeline
