// Stage 2 of the voxel method (voxel.cpp): slippage per cube centre by the SPEC §1 rules, with
// exact rational distances behind exact integer filters, then the directions and planar sheet
// configurations interned.
#include "voxel/voxel_engine.hpp"

namespace microtiles::voxel {

namespace {

// Exact squared distance tests against r^2 (open ball: near iff dist^2 < r^2).
bool segment_near(const Vec3& x, const Vec3& a, const Vec3& b, const Rational& r2) {
  const Vec3 ab = b - a, ax = x - a;
  const Rational l2 = norm2(ab);
  Rational t = dot(ax, ab);
  if (sgn(t) <= 0) return norm2(ax) < r2;
  if (t >= l2) return norm2(x - b) < r2;
  // |ax|^2 - (ax.ab)^2 / |ab|^2 < r2
  return norm2(ax) * l2 - t * t < r2 * l2;
}

bool triangle_near(const Vec3& x, const std::array<Vec3, 3>& p, const Vec3& n, const Rational& r2) {
  const Rational s = dot(n, x - p[0]);
  const Rational n2 = norm2(n);
  if (s * s >= r2 * n2) return false;  // the plane is already too far
  // Projection inside the triangle: the plane distance decides.
  bool inside = true;
  for (int k = 0; k < 3 && inside; ++k)
    if (sgn(dot(cross(p[(k + 1) % 3] - p[k], x - p[k]), n)) < 0) inside = false;
  if (inside) return true;
  for (int k = 0; k < 3; ++k)
    if (segment_near(x, p[k], p[(k + 1) % 3], r2)) return true;
  return false;
}

bool point_near(const Vec3& x, const Vec3& p, const Rational& r2) { return norm2(x - p) < r2; }

}  // namespace

// The scene's triangles and the elements near each bucket of cubes, with the integer filters that
// rule out far elements before the rational tests.
struct SlipIndex {
  std::vector<std::array<Vec3, 3>> tri;
  std::vector<Vec3> nrm;
  int bs = 0;  // cubes per bucket side
  std::unordered_map<uint64_t, std::vector<int>> bucket_tris, bucket_edges, bucket_events;
  std::vector<std::pair<int, Vec3>> event_points;  // (line, point)
  std::vector<Idx> tri_lo, tri_hi, edge_lo, edge_hi;
  std::vector<int> pclass;
  std::vector<int64_t> plane_lo, plane_hi;
  std::vector<std::array<int64_t, 3>> plane_n;
  int64_t rho2_ceil = 0;
  bool oriented = false;
  const Features* F = nullptr;

  bool box_far(const Idx& c, const Idx& lo, const Idx& hi) const {
    int64_t s = 0;
    for (int k = 0; k < 3; ++k) {
      const int64_t d = std::max<int64_t>({0, 2 * int64_t(lo[k]) - 2 * c[k] - 1, 2 * int64_t(c[k]) + 1 - 2 * int64_t(hi[k]) - 2});
      s += d * d;
    }
    return s >= 4 * rho2_ceil;
  }
  bool plane_far(const Idx& c, int t) const {
    const auto& n = plane_n[t];
    const int64_t m = 2 * (n[0] * c[0] + n[1] * c[1] + n[2] * c[2]) + n[0] + n[1] + n[2];
    return m >= plane_hi[t] || m <= plane_lo[t];
  }
  // A sheet: a plane, and under --oriented one side of it (2 plane + 1 for side -1).
  int sheet_of(int t) const { return 2 * F->face_plane[t] + (oriented && F->face_side[t] < 0 ? 1 : 0); }
  const std::vector<int>& list(const std::unordered_map<uint64_t, std::vector<int>>& m, uint64_t key) const {
    static const std::vector<int> none;
    auto it = m.find(key);
    return it == m.end() ? none : it->second;
  }
};

void VoxelEngine::slippage() {
  SlipIndex ix;
  ix.rho2_ceil = rho2_ceil_;
  ix.oriented = opt_.oriented;
  ix.F = &F_;
  slip_buckets(ix);
  slip_filters(ix);
  const int n = static_cast<int>(keys_.size());
  slip_.assign(n, {});
  const int chunk = 512;
  parallel_for((n + chunk - 1) / chunk, opt_.threads, [&](int part) {
    for (int ci = part * chunk; ci < std::min(n, (part + 1) * chunk); ++ci) classify_cube(ci, ix);
  });
  intern_slippage();
}

// Buckets of `bs` cubes per side list the elements whose box grown by r meets the bucket.
void VoxelEngine::slip_buckets(SlipIndex& ix) const {
  const auto& V = scene_.vertices();
  const int nt = static_cast<int>(scene_.triangles().size());
  auto& tri = ix.tri;
  auto& event_points = ix.event_points;
  auto &bucket_tris = ix.bucket_tris, &bucket_edges = ix.bucket_edges, &bucket_events = ix.bucket_events;
  tri.resize(nt);
  ix.nrm.resize(nt);
  for (int t = 0; t < nt; ++t) {
    const auto& T = scene_.triangles()[t];
    tri[t] = {V[T[0]], V[T[1]], V[T[2]]};
    ix.nrm[t] = F_.planes[F_.face_plane[t]].n;
  }
  ix.bs = std::max(4, reach_);
  const int bs = ix.bs;
  const Rational r_up = sqrt_upper(opt_.r2);
  auto bucket_range = [&](const Vec3& lo, const Vec3& hi, Idx* blo, Idx* bhi) {
    for (int k = 0; k < 3; ++k) {
      (*blo)[k] = int(floor_q(grid(lo[k] - r_up, k)).get_si()) - 1;
      (*bhi)[k] = int(floor_q(grid(hi[k] + r_up, k)).get_si()) + 1;
      (*blo)[k] = (*blo)[k] >= 0 ? (*blo)[k] / bs : -((-(*blo)[k] + bs - 1) / bs);
      (*bhi)[k] = (*bhi)[k] >= 0 ? (*bhi)[k] / bs : -((-(*bhi)[k] + bs - 1) / bs);
    }
  };
  auto insert = [&](std::unordered_map<uint64_t, std::vector<int>>& into, int id, const Vec3& lo, const Vec3& hi) {
    Idx a, b;
    bucket_range(lo, hi, &a, &b);
    for (int i = a[0]; i <= b[0]; ++i)
      for (int j = a[1]; j <= b[1]; ++j)
        for (int k = a[2]; k <= b[2]; ++k) into[pack({i, j, k})].push_back(id);
  };
  for (int t = 0; t < nt; ++t) {
    Vec3 lo = tri[t][0], hi = tri[t][0];
    for (int m = 1; m < 3; ++m)
      for (int k = 0; k < 3; ++k) {
        if (tri[t][m][k] < lo[k]) lo[k] = tri[t][m][k];
        if (tri[t][m][k] > hi[k]) hi[k] = tri[t][m][k];
      }
    insert(bucket_tris, t, lo, hi);
  }
  for (int e = 0; e < static_cast<int>(F_.edges.size()); ++e) {
    const Vec3 &a = V[F_.edges[e].a], &b = V[F_.edges[e].b];
    Vec3 lo = a, hi = a;
    for (int k = 0; k < 3; ++k) {
      if (b[k] < lo[k]) lo[k] = b[k];
      if (b[k] > hi[k]) hi[k] = b[k];
    }
    insert(bucket_edges, e, lo, hi);
  }
  for (int l = 0; l < static_cast<int>(events_.size()); ++l)
    for (const Vec3& p : events_[l]) {
      insert(bucket_events, static_cast<int>(event_points.size()), p, p);
      event_points.emplace_back(l, p);
    }
}

// Exact integer filters before the rational tests. Element index boxes: the element lies in
// grid coordinates [lo, hi + 1]; a centre c + 1/2 farther than reach in box distance is far
// (SlipIndex::box_far).
void VoxelEngine::slip_filters(SlipIndex& ix) const {
  const auto& V = scene_.vertices();
  const int nt = static_cast<int>(scene_.triangles().size());
  const auto& tri = ix.tri;
  const auto& nrm = ix.nrm;
  auto &tri_lo = ix.tri_lo, &tri_hi = ix.tri_hi, &edge_lo = ix.edge_lo, &edge_hi = ix.edge_hi;
  auto& pclass = ix.pclass;
  auto &plane_lo = ix.plane_lo, &plane_hi = ix.plane_hi;
  auto& plane_n = ix.plane_n;
  auto index_box = [&](const std::vector<Vec3>& pts, Idx* lo, Idx* hi) {
    for (int k = 0; k < 3; ++k) {
      Rational mn = pts[0][k], mx = pts[0][k];
      for (const Vec3& p : pts) mn = std::min(mn, p[k]), mx = std::max(mx, p[k]);
      (*lo)[k] = int(floor_q(grid(mn, k)).get_si());
      (*hi)[k] = int(floor_q(grid(mx, k)).get_si());
    }
  };
  tri_lo.resize(nt), tri_hi.resize(nt), edge_lo.resize(F_.edges.size()), edge_hi.resize(F_.edges.size());
  for (int t = 0; t < nt; ++t) index_box({tri[t][0], tri[t][1], tri[t][2]}, &tri_lo[t], &tri_hi[t]);
  for (size_t e = 0; e < F_.edges.size(); ++e) index_box({V[F_.edges[e].a], V[F_.edges[e].b]}, &edge_lo[e], &edge_hi[e]);
  // Plane filter: with m = 2 n.c + sum(n) (n primitive integer), the centre's plane offset in grid
  // units is (P/Q + m) / 2; the plane is at distance >= r when m >= plane_hi or m <= plane_lo
  // (thresholds rounded outwards from -P/Q -+ 2 sqrt_upper(rho2 |n|^2)).
  // Parallel planes share a normal class: faces are compared by integers in the loop below.
  std::map<Vec3, int> normal_class;
  pclass.resize(F_.planes.size());
  for (size_t p = 0; p < F_.planes.size(); ++p)
    pclass[p] = normal_class.emplace(canonical_direction(F_.planes[p].n), static_cast<int>(normal_class.size())).first->second;
  plane_lo.resize(nt), plane_hi.resize(nt);
  plane_n.resize(nt);
  for (int t = 0; t < nt; ++t) {
    const Vec3 n = canonical_direction(nrm[t]);
    for (int k = 0; k < 3; ++k) {
      if (!small_int(n[k])) throw InputError("voxel: coordinates too fine for the integer grid test");
      plane_n[t][k] = n[k].get_num().get_si();
    }
    const Rational two_a = 2 * (dot(n, origin_) - dot(n, tri[t][0])) / opt_.h;
    const Rational sig = 2 * sqrt_upper(rho2_ * norm2(n));
    const mpz_class hi = ceil_q(-two_a + sig), lo = floor_q(-two_a - sig);
    const mpz_class lim = mpz_class(1) << 62;
    plane_hi[t] = hi > lim ? (int64_t(1) << 62) : (hi < -lim ? -(int64_t(1) << 62) : hi.get_si());
    plane_lo[t] = lo > lim ? (int64_t(1) << 62) : (lo < -lim ? -(int64_t(1) << 62) : lo.get_si());
  }
}

// The slippage of cube ci: planar, extrusion or discrete.
void VoxelEngine::classify_cube(int ci, const SlipIndex& ix) {
  const auto& V = scene_.vertices();
  const Idx c = unpack(keys_[ci]);
  Idx b;
  for (int k = 0; k < 3; ++k) b[k] = c[k] >= 0 ? c[k] / ix.bs : -((-c[k] + ix.bs - 1) / ix.bs);
  const uint64_t bk = pack(b);
  std::optional<Vec3> centre_point;  // the rational centre, built only when a test needs it
  auto X = [&]() -> const Vec3& {
    if (!centre_point) centre_point = centre(c);
    return *centre_point;
  };
  // The cube's own triangles always count; other faces of their sheets change nothing (same
  // normal, same offset, same side), so only faces of other sheets are tested.
  std::vector<int> faces(tri_list_.begin() + tri_start_[ci], tri_list_.begin() + tri_start_[ci + 1]);
  std::vector<int> own_sheets;
  for (int t : faces) own_sheets.push_back(ix.sheet_of(t));
  for (int t : ix.list(ix.bucket_tris, bk)) {
    if (std::find(own_sheets.begin(), own_sheets.end(), ix.sheet_of(t)) != own_sheets.end()) continue;
    if (ix.box_far(c, ix.tri_lo[t], ix.tri_hi[t]) || ix.plane_far(c, t)) continue;
    if (triangle_near(X(), ix.tri[t], ix.nrm[t], opt_.r2)) faces.push_back(t);
  }
  std::vector<int> edges;
  for (int e : ix.list(ix.bucket_edges, bk))
    if (!ix.box_far(c, ix.edge_lo[e], ix.edge_hi[e]) && segment_near(X(), V[F_.edges[e].a], V[F_.edges[e].b], opt_.r2))
      edges.push_back(e);
  CubeSlip& s = slip_[ci];
  const Vec3& n0 = ix.nrm[faces[0]];
  bool all_parallel = true;
  for (int t : faces)
    if (ix.pclass[F_.face_plane[t]] != ix.pclass[F_.face_plane[faces[0]]]) all_parallel = false;
  if (all_parallel && edges.empty()) {
    s.kind = CubeKind::Planar;
    const int own = ix.sheet_of(tri_list_[tri_start_[ci]]);
    s.planes.push_back(own);
    for (int t : faces)
      if (ix.sheet_of(t) != own) s.planes.push_back(ix.sheet_of(t));
    std::sort(s.planes.begin() + 1, s.planes.end());
    s.planes.erase(std::unique(s.planes.begin() + 1, s.planes.end()), s.planes.end());
    return;
  }
  // Extrusion: one direction d with every near face normal ⟂ d, every near edge ∥ d and no
  // event point of a d-parallel line within r.
  Vec3 d;
  if (!edges.empty()) {
    d = F_.lines[F_.edges[edges[0]].line].dir;
  } else {
    for (int t : faces)
      if (!parallel(ix.nrm[t], n0)) {
        d = canonical_direction(cross(n0, ix.nrm[t]));
        break;
      }
  }
  bool ok = !d.is_zero();
  for (int e : edges)
    if (ok && !parallel(F_.lines[F_.edges[e].line].dir, d)) ok = false;
  for (int t : faces)
    if (ok && sgn(dot(ix.nrm[t], d)) != 0) ok = false;
  if (ok)
    for (int id : ix.list(ix.bucket_events, bk)) {
      const auto& [l, p] = ix.event_points[id];
      if (parallel(F_.lines[l].dir, d) && point_near(X(), p, opt_.r2)) {
        ok = false;
        break;
      }
    }
  if (ok) {
    s.kind = CubeKind::Extrusion;
    s.d = d;
    for (int e : edges) s.lines.push_back(F_.edges[e].line);
    std::sort(s.lines.begin(), s.lines.end());
    s.lines.erase(std::unique(s.lines.begin(), s.lines.end()), s.lines.end());
  }
}

void VoxelEngine::intern_slippage() {
  // Intern directions and planar configurations (serially, so ids are deterministic). A planar
  // configuration lists the parallel sheets within r as signed squared offsets from the cube's own
  // sheet, up to the flip of the normal (a single sheet: empty); under --oriented each offset
  // carries the sheet's side relative to the own one (as the exact engine's configuration).
  std::map<Vec3, int> dir_id;
  std::map<std::vector<Rational>, int> config_id;
  std::map<std::vector<int>, std::pair<int, int>> planar_memo;
  auto intern_dir = [&](const Vec3& d) {
    auto it = dir_id.emplace(d, static_cast<int>(dirs_.size()));
    if (it.second) dirs_.push_back(d);
    return it.first->second;
  };
  for (CubeSlip& s : slip_) {
    if (s.kind == CubeKind::Extrusion) {
      s.dir = intern_dir(s.d);
      s.d = Vec3();
    } else if (s.kind == CubeKind::Planar) {
      auto memo = planar_memo.find(s.planes);
      if (memo == planar_memo.end()) {
        // Offsets along the canonical normal n: a point p of plane P has n . p = P.d (n . P.n) / |P.n|^2.
        const Vec3 n = canonical_direction(F_.planes[s.planes[0] / 2].n);
        auto offset = [&](const Plane& P) -> Rational { return P.d * dot(n, P.n) / norm2(P.n); };
        const Rational d_own = offset(F_.planes[s.planes[0] / 2]);
        std::vector<std::pair<Rational, int>> offs;
        for (size_t i = 1; i < s.planes.size(); ++i) {
          const Rational dd = offset(F_.planes[s.planes[i] / 2]) - d_own;
          const Rational q = dd * dd / norm2(n);
          offs.emplace_back(sgn(dd) < 0 ? Rational(-q) : q, (s.planes[i] % 2 == s.planes[0] % 2) ? 1 : -1);
        }
        auto encode = [&](int flip) {
          std::vector<std::pair<Rational, int>> v = offs;
          for (auto& o : v) o.first *= flip;
          std::sort(v.begin(), v.end());
          std::vector<Rational> out;
          for (const auto& [o, side] : v) {
            out.push_back(o);
            if (opt_.oriented) out.push_back(side);
          }
          return out;
        };
        const std::vector<Rational> key = std::min(encode(1), encode(-1));
        auto c = config_id.emplace(key, static_cast<int>(configs_.size()));
        if (c.second) configs_.push_back(key);
        memo = planar_memo.emplace(s.planes, std::make_pair(intern_dir(n), c.first->second)).first;
      }
      s.dir = memo->second.first;
      s.config = memo->second.second;
      s.planes.clear();
    }
  }
}

}  // namespace microtiles::voxel
