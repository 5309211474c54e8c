// Stage 5 of the voxel method (voxel.cpp): labels, tiles by region growing (26-neighbours, equal
// labels), the App. B small-tile merge, instances with their display geometry, discrete classes
// by voting and slippable classes by configuration / profile.
#include "voxel/voxel_engine.hpp"

namespace microtiles::voxel {

namespace {

// Signed squared cosine of two directions, exact.
Rational signed_cos2(const Vec3& a, const Vec3& b) {
  const Rational d = dot(a, b);
  Rational c = d * d / (norm2(a) * norm2(b));
  return sgn(d) < 0 ? Rational(-c) : c;
}

// Sutherland-Hodgman clip of a triangle by an axis box (display geometry only).
using D3 = std::array<double, 3>;
std::vector<D3> clip_to_box(std::vector<D3> poly, const D3& lo, const D3& hi) {
  for (int k = 0; k < 3 && !poly.empty(); ++k)
    for (int side = 0; side < 2 && !poly.empty(); ++side) {
      const double b = side ? hi[k] : lo[k];
      auto inside = [&](const D3& p) { return side ? p[k] <= b : p[k] >= b; };
      std::vector<D3> out;
      for (size_t i = 0; i < poly.size(); ++i) {
        const D3& p = poly[i];
        const D3& q = poly[(i + 1) % poly.size()];
        if (inside(p)) out.push_back(p);
        if (inside(p) != inside(q)) {
          const double s = (b - p[k]) / (q[k] - p[k]);
          D3 x{p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1]), p[2] + s * (q[2] - p[2])};
          x[k] = b;
          out.push_back(x);
        }
      }
      poly.swap(out);
    }
  return poly;
}

double polygon_area(const std::vector<D3>& p) {
  D3 n{0, 0, 0};
  for (size_t i = 0; i < p.size(); ++i) {
    const D3& a = p[i];
    const D3& b = p[(i + 1) % p.size()];
    n[0] += a[1] * b[2] - a[2] * b[1];
    n[1] += a[2] * b[0] - a[0] * b[2];
    n[2] += a[0] * b[1] - a[1] * b[0];
  }
  return 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

}  // namespace

// Labels: kind + normal/direction (+ planar sheet configuration) + F_o (discrete), and the tiles
// grown from them.
Tiling VoxelEngine::grow_tiles() const {
  Tiling tg;
  auto& label = tg.label;
  auto& labels = tg.labels;
  auto& tile_of = tg.tile_of;
  auto& tiles = tg.tiles;
  const int n = static_cast<int>(keys_.size());
  std::map<std::tuple<int, int, int, std::vector<int>>, int> label_of;
  label.resize(n);
  for (int ci = 0; ci < n; ++ci) {
    const CubeSlip& s = slip_[ci];
    auto key = std::make_tuple(int(s.kind), s.dir, s.config,
                               s.kind == CubeKind::Discrete ? fo_[ci] : std::vector<int>{});
    auto it = label_of.emplace(key, static_cast<int>(labels.size()));
    if (it.second) labels.push_back(key);
    label[ci] = it.first->second;
  }
  // Region growing over 26-neighbours with equal labels.
  tile_of.assign(n, -1);
  for (int ci = 0; ci < n; ++ci) {
    if (tile_of[ci] >= 0) continue;
    Tile tl;
    tl.label = label[ci];
    const int id = static_cast<int>(tiles.size());
    std::vector<int> stack{ci};
    tile_of[ci] = id;
    while (!stack.empty()) {
      const int x = stack.back();
      stack.pop_back();
      tl.cubes.push_back(x);
      neighbours(x, [&](int y) {
        if (tile_of[y] < 0 && label[y] == tl.label) {
          tile_of[y] = id;
          stack.push_back(y);
        }
      });
    }
    tiles.push_back(std::move(tl));
  }
  return tg;
}

// App. B filter: a small tile (at most min_class_cubes cubes) without a cube whose occupied
// neighbours all lie in the tile merges into the adjacent tile of the same kind whose motion set
// agrees best (Jaccard >= 1/2; slippable tiles: same normal/direction), smallest tiles first.
void VoxelEngine::merge_small_tiles(Tiling& tg) const {
  auto& tiles = tg.tiles;
  auto& tile_of = tg.tile_of;
  const auto& labels = tg.labels;
  std::vector<int> order(tiles.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return tiles[a].cubes.size() < tiles[b].cubes.size(); });
  for (int ti : order) {
    Tile& tl = tiles[ti];
    if (tl.cubes.empty() || static_cast<int>(tl.cubes.size()) > opt_.min_class_cubes) continue;
    bool has_interior = false;
    std::map<int, int> contact;
    for (int x : tl.cubes) {
      bool interior = true;
      neighbours(x, [&](int y) {
        if (tile_of[y] != ti) {
          interior = false;
          ++contact[tile_of[y]];
        }
      });
      has_interior = has_interior || interior;
    }
    if (has_interior) continue;
    const auto& mine = labels[tl.label];
    int best = -1;
    std::tuple<Rational, int, size_t, int> best_score{-1, 0, 0, 0};
    for (auto [tj, cnt] : contact) {
      const auto& other = labels[tiles[tj].label];
      if (std::get<0>(other) != std::get<0>(mine) || tiles[tj].cubes.size() < tl.cubes.size()) continue;
      if (std::get<0>(mine) != int(CubeKind::Discrete) && std::get<1>(other) != std::get<1>(mine)) continue;
      const auto &A = std::get<3>(mine), &B = std::get<3>(other);
      std::vector<int> common;
      std::set_intersection(A.begin(), A.end(), B.begin(), B.end(), std::back_inserter(common));
      const size_t uni = A.size() + B.size() - common.size();
      const Rational jac = uni == 0 ? Rational(1) : Rational(long(common.size()), long(uni));
      if (2 * common.size() < uni) continue;
      auto score = std::make_tuple(jac, cnt, tiles[tj].cubes.size(), -tj);
      if (score > best_score) best_score = score, best = tj;
    }
    if (best < 0) continue;
    for (int x : tl.cubes) tile_of[x] = best;
    tiles[best].cubes.insert(tiles[best].cubes.end(), tl.cubes.begin(), tl.cubes.end());
    tl.cubes.clear();
  }
}

// Instances: surviving tiles in order of their first cube.
void VoxelEngine::build_instances(Tiling& tg, Decomposition& D) const {
  auto& tiles = tg.tiles;
  const int n = static_cast<int>(keys_.size());
  std::vector<int> tile_ids;
  for (int ti = 0; ti < static_cast<int>(tiles.size()); ++ti)
    if (!tiles[ti].cubes.empty()) {
      std::sort(tiles[ti].cubes.begin(), tiles[ti].cubes.end());
      tile_ids.push_back(ti);
    }
  std::sort(tile_ids.begin(), tile_ids.end(), [&](int a, int b) { return tiles[a].cubes[0] < tiles[b].cubes[0]; });
  for (int ti : tile_ids) {
    Tile& tl = tiles[ti];
    tl.id = static_cast<int>(D.instances.size());
    D.instances.push_back(tile_instance(tl, tg.labels[tl.label]));
  }
  const int ni = static_cast<int>(D.instances.size());
  auto& inst_cubes = tg.inst_cubes;
  auto& inst_of_cube = tg.inst_of_cube;
  inst_cubes.resize(ni);
  for (const Tile& tl : tiles)
    if (!tl.cubes.empty()) inst_cubes[tl.id] = static_cast<long>(tl.cubes.size());
  inst_of_cube.resize(n);
  for (int ci = 0; ci < n; ++ci) inst_of_cube[ci] = tiles[tg.tile_of[ci]].id;
}

// The instance of tile tl (its id set): kind, motions or direction, and its pieces of S.
TileInstance VoxelEngine::tile_instance(Tile& tl, const Label& lab) const {
  const auto& V = scene_.vertices();
  TileInstance inst;
  inst.id = tl.id;
  const CubeKind ck = CubeKind(std::get<0>(lab));
  inst.kind = ck == CubeKind::Planar ? TileKind::Planar : ck == CubeKind::Extrusion ? TileKind::Extrusion : TileKind::Discrete;
  if (static_cast<int>(tl.cubes.size()) <= opt_.min_class_cubes) inst.kind = TileKind::Unassigned;
  if (inst.kind == TileKind::Discrete) inst.motions = std::get<3>(lab);
  if (inst.kind == TileKind::Extrusion) inst.direction = dirs_[std::get<1>(lab)];
  tl.kind = inst.kind;
  for (int ci : tl.cubes) {
    const Idx c = unpack(keys_[ci]);
    D3 lo, hi;
    for (int k = 0; k < 3; ++k) {
      lo[k] = Rational(origin_[k] + opt_.h * c[k]).get_d();
      hi[k] = Rational(origin_[k] + opt_.h * (c[k] + 1)).get_d();
    }
    for (int j = tri_start_[ci]; j < tri_start_[ci + 1]; ++j) {
      const auto& T = scene_.triangles()[tri_list_[j]];
      std::vector<D3> poly = clip_to_box({V[T[0]].to_double(), V[T[1]].to_double(), V[T[2]].to_double()}, lo, hi);
      if (poly.size() < 3) continue;
      const double a = polygon_area(poly);
      if (!(a > 0)) continue;
      inst.area += a;
      TilePiece p;
      p.plane = F_.face_plane[tri_list_[j]];
      p.loops = {std::move(poly)};
      p.convex = true;
      inst.pieces.push_back(std::move(p));
    }
  }
  return inst;
}

// Discrete classes by voting (App. B): carry the tile's cubes by each T in its F_o and pick the
// discrete tile hit most often (ties: closer in size, then more shared motions, then lower id).
void VoxelEngine::discrete_classes(const Tiling& tg, UnionFind& cuf, Decomposition& D) const {
  const auto& tiles = tg.tiles;
  const auto& inst_cubes = tg.inst_cubes;
  const auto& inst_of_cube = tg.inst_of_cube;
  for (auto& inst : D.instances) {
    if (inst.kind != TileKind::Discrete) continue;
    const Tile& tl = *std::find_if(tiles.begin(), tiles.end(), [&](const Tile& x) { return x.id == inst.id && !x.cubes.empty(); });
    for (int m : inst.motions) {
      if (m == 0) {
        inst.images.push_back(inst.id);
        continue;
      }
      const CubeMap T = cube_map(C_.motions[m]);
      std::map<int, int> votes;
      for (int ci : tl.cubes) {
        const int cj = table_.find(T(unpack(keys_[ci])));
        if (cj >= 0 && D.instances[inst_of_cube[cj]].kind == TileKind::Discrete) ++votes[inst_of_cube[cj]];
      }
      int best = -1;
      std::tuple<int, long, size_t, int> best_score{0, 0, 0, 0};
      for (auto [j, cnt] : votes) {
        const TileInstance& o = D.instances[j];
        std::vector<int> common;
        std::set_intersection(inst.motions.begin(), inst.motions.end(), o.motions.begin(), o.motions.end(),
                              std::back_inserter(common));
        const long size_gap = -std::labs(inst_cubes[j] - inst_cubes[inst.id]);
        auto score = std::make_tuple(cnt, size_gap, common.size(), -j);
        if (best < 0 || score > best_score) best_score = score, best = j;
      }
      inst.images.push_back(best);
      if (best >= 0) cuf.unite(inst.id, best);
    }
  }
}

// Slippable classes: planar by sheet configuration; extrusion by exact congruence of the
// cross-section profile of the d-parallel lines near the tile (see congruent), with a key that
// congruent profiles share as a first filter: faces around each line as signed squared cosines
// of their in-face directions (under --oriented also of each outward normal against the other
// faces' in-face directions, which tells a convex edge from a concave one), pairwise squared
// line distances.
void VoxelEngine::slippable_classes(const Tiling& tg, UnionFind& cuf, Decomposition& D) const {
  const auto& tiles = tg.tiles;
  const auto& labels = tg.labels;
  std::map<std::vector<Rational>, int> planar_class;
  std::map<std::vector<Rational>, std::vector<std::pair<int, Profile>>> extrusion_class;
  int unassigned_rep = -1;
  for (const Tile& tl : tiles) {
    if (tl.cubes.empty()) continue;
    TileInstance& inst = D.instances[tl.id];
    if (inst.kind == TileKind::Planar) {
      auto it = planar_class.emplace(configs_[std::get<2>(labels[tl.label])], inst.id);
      if (!it.second) cuf.unite(inst.id, it.first->second);
    } else if (inst.kind == TileKind::Extrusion) {
      Profile profile;
      const std::vector<Rational> key = extrusion_key(tl, inst, profile);
      auto& reps = extrusion_class[key];
      auto same = std::find_if(reps.begin(), reps.end(), [&](const auto& r) { return congruent(r.second, profile); });
      if (same != reps.end())
        cuf.unite(inst.id, same->first);
      else
        reps.emplace_back(inst.id, std::move(profile));
    } else if (inst.kind == TileKind::Unassigned) {
      if (unassigned_rep < 0) unassigned_rep = inst.id;
      cuf.unite(inst.id, unassigned_rep);
    }
  }
}

// The first-filter key of an extrusion tile's profile (see slippable_classes), and the profile.
std::vector<Rational> VoxelEngine::extrusion_key(const Tile& tl, const TileInstance& inst, Profile& profile) const {
  std::set<int> lines;
  for (int ci : tl.cubes) lines.insert(slip_[ci].lines.begin(), slip_[ci].lines.end());
  std::vector<std::vector<Rational>> per_line;
  profile.d = *inst.direction;
  for (int l : lines) {
    const FeatureEdge& E = F_.edges[F_.lines[l].edges[0]];
    std::vector<Vec3> dirs, outward;
    profile.points.push_back(F_.lines[l].p);
    profile.faces.emplace_back();
    for (int f : E.faces) {
      dirs.push_back(in_face_direction(scene_, E, f));
      outward.push_back(Rational(F_.face_side[f]) * F_.planes[F_.face_plane[f]].n);
      profile.faces.back().emplace_back(dirs.back(), opt_.oriented ? outward.back() : Vec3());
    }
    std::vector<Rational> key{Rational(static_cast<long>(dirs.size()))};
    std::vector<Rational> cs, ns;
    for (size_t a = 0; a < dirs.size(); ++a)
      for (size_t b = 0; b < dirs.size(); ++b) {
        if (a < b) cs.push_back(signed_cos2(dirs[a], dirs[b]));
        if (a != b && opt_.oriented) ns.push_back(signed_cos2(outward[a], dirs[b]));
      }
    std::sort(cs.begin(), cs.end());
    std::sort(ns.begin(), ns.end());
    key.insert(key.end(), cs.begin(), cs.end());
    key.insert(key.end(), ns.begin(), ns.end());
    per_line.push_back(key);
  }
  std::sort(per_line.begin(), per_line.end());
  std::vector<Rational> key{Rational(static_cast<long>(lines.size()))};
  for (const auto& k : per_line) key.insert(key.end(), k.begin(), k.end());
  std::vector<Rational> dist;
  const Vec3& d = *inst.direction;
  for (auto a = lines.begin(); a != lines.end(); ++a)
    for (auto b = std::next(a); b != lines.end(); ++b) {
      const Vec3 w = F_.lines[*b].p - F_.lines[*a].p;
      const Rational t = dot(w, d) / norm2(d);
      dist.push_back(norm2(w - t * d));
    }
  std::sort(dist.begin(), dist.end());
  key.insert(key.end(), dist.begin(), dist.end());
  return key;
}

}  // namespace microtiles::voxel
