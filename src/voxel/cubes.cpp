// Stage 1 of the voxel method (voxel.cpp): occupancy of the cube grid by an exact separating-axis
// test, and the cube maps of motions with the one mismatch test (Δ_T at cube level) that
// annotation and pruning share.
#include "voxel/voxel_engine.hpp"

namespace microtiles::voxel {

namespace {

// One separating axis of a triangle in integer grid units: a . c + [neg, pos] (the cube's
// projection, c its index) meets the triangle's projection iff lo <= a . c <= hi.
struct Axis {
  std::array<i128, 3> a;
  i128 lo, hi;
  bool admits(const Idx& c) const {
    const i128 s = a[0] * c[0] + a[1] * c[1] + a[2] * c[2];
    return lo <= s && s <= hi;
  }
};

}  // namespace

Idx VoxelEngine::CubeMap::operator()(const Idx& c) const {
  Idx out;
  if (fast) {
    for (int r = 0; r < 3; ++r) {
      const i128 num = M[3 * r] * c[0] + M[3 * r + 1] * c[1] + M[3 * r + 2] * c[2] + t[r];
      // floor((num / q) + 1/2) = floor((2 num + q) / (2 q)), q > 0
      const i128 n2 = 2 * num + q, d2 = 2 * q;
      i128 f = n2 / d2;
      if ((n2 % d2 != 0) && (n2 < 0)) --f;
      out[r] = int(f);
    }
    return out;
  }
  for (int r = 0; r < 3; ++r) {
    Rational v = R[3 * r] * c[0] + R[3 * r + 1] * c[1] + R[3 * r + 2] * c[2] + tau[r] + Rational(1, 2);
    out[r] = int(floor_q(v).get_si());
  }
  return out;
}

// In cube units, T maps the centre c + 1/2 to R c + tau + 1/2 with tau = (R (o + h/2) + t - o)/h - 1/2.
VoxelEngine::CubeMap VoxelEngine::cube_map(const RigidMotion& T) const {
  CubeMap cm;
  cm.R = T.R;
  const Rational half_h = opt_.h / 2;
  const Vec3 image = T.apply(origin_ + Vec3(half_h, half_h, half_h));
  for (int k = 0; k < 3; ++k) cm.tau[k] = (image[k] - origin_[k]) / opt_.h - Rational(1, 2);
  mpz_class q = 1;
  for (const Rational& x : T.R) mpz_lcm(q.get_mpz_t(), q.get_mpz_t(), x.get_den_mpz_t());
  for (int k = 0; k < 3; ++k) mpz_lcm(q.get_mpz_t(), q.get_mpz_t(), cm.tau[k].get_den_mpz_t());
  const mpz_class lim = mpz_class(1) << 60;
  cm.fast = q < lim;
  for (int i = 0; i < 9 && cm.fast; ++i) {
    mpz_class v = T.R[i].get_num() * (q / T.R[i].get_den());
    cm.fast = abs(v) < lim;
    if (cm.fast) cm.M[i] = v.get_si();
  }
  for (int k = 0; k < 3 && cm.fast; ++k) {
    mpz_class v = cm.tau[k].get_num() * (q / cm.tau[k].get_den());
    cm.fast = abs(v) < lim;
    if (cm.fast) cm.t[k] = v.get_si();
  }
  if (cm.fast) cm.q = q.get_si();
  // Signed permutation: round(R b + tau) = R b + round(tau) for integer R b.
  cm.permutation = cm.fast;
  for (int r = 0; r < 3 && cm.permutation; ++r) {
    int nz = 0;
    for (int k = 0; k < 3; ++k) {
      const Rational& x = T.R[3 * r + k];
      if (sgn(x) != 0) ++nz;
      if (sgn(x) != 0 && abs(x) != 1) cm.permutation = false;
    }
    if (nz != 1) cm.permutation = false;
  }
  if (cm.permutation) {
    for (int i = 0; i < 9; ++i) cm.M[i] = T.R[i].get_num().get_si();  // entries -1, 0, 1
    for (int r = 0; r < 3; ++r) cm.shift[r] = floor_q(cm.tau[r] + Rational(1, 2)).get_si();
    cm.q = 1;
    for (int r = 0; r < 3; ++r) cm.t[r] = cm.shift[r];
    cm.lattice = cm.tau[0].get_den() == 1 && cm.tau[1].get_den() == 1 && cm.tau[2].get_den() == 1;
  }
  if (opt_.oriented) oriented_maps(T, cm);
  return cm;
}

// --oriented: the images of the outward normals and of the normal sets under T.
void VoxelEngine::oriented_maps(const RigidMotion& T, CubeMap& cm) const {
  const RigidMotion inv = T.inverse();
  auto id_of = [&](const Vec3& v) {
    const Vec3 c = canonical_direction(v);
    auto it = normal_id_.find(sgn(dot(c, v)) < 0 ? -c : c);
    return it == normal_id_.end() ? -1 : it->second;
  };
  for (const Vec3& n : normals_) {
    cm.normal_image.push_back(id_of(T.rotate(n)));
    cm.normal_preimage.push_back(id_of(inv.rotate(n)));
  }
  for (const std::vector<int>& set : normal_sets_) {
    std::vector<int> img;
    for (int n : set) img.push_back(cm.normal_image[n]);
    std::sort(img.begin(), img.end());
    auto it = std::lower_bound(normal_sets_.begin(), normal_sets_.end(), img);
    cm.set_image.push_back(!img.empty() && img[0] >= 0 && it != normal_sets_.end() && *it == img
                               ? static_cast<int>(it - normal_sets_.begin())
                               : -1);
  }
}

bool VoxelEngine::block_carries(const Idx& centre, int set, const std::vector<int>& image) const {
  for (int n : normal_sets_[set]) {
    const int m = image[n];
    bool found = false;
    for (int a = -1; a <= 1 && !found && m >= 0; ++a)
      for (int b = -1; b <= 1 && !found; ++b)
        for (int e = -1; e <= 1 && !found; ++e) {
          const int ci = table_.find(Idx{centre[0] + a, centre[1] + b, centre[2] + e});
          if (ci >= 0) found = std::binary_search(normal_sets_[cube_normals_[ci]].begin(),
                                                  normal_sets_[cube_normals_[ci]].end(), m);
        }
    if (!found) return false;
  }
  return true;
}

// Δ_T at cube level: b is a mismatch when b is occupied and round(T b) is not, or the other way
// round. Off the lattice (T not mapping cubes onto cubes), nearest-cube rounding moves a centre by
// up to h/2 per axis, so an image may miss the image surface's cubes by one: there "not occupied"
// means no occupied cube in the 3x3x3 block (a plane through a cube reaches the block around its
// rounded image: both offsets along the normal n are at most h |n|_1 / 2, the block reaches
// 3 h |n|_1 / 2). On the lattice the test is exact occupancy. Under --oriented the surface carries
// its outward side: on the lattice the rotated normal set of b must be the set of T b; off it,
// every rotated normal must occur in the block (the same one-cube tolerance).
bool VoxelEngine::mismatch(const CubeMap& T, const Idx& b) const {
  const Idx img = T(b);
  const int here = table_.find(b), there = table_.find(img);
  if (here < 0 && there < 0) return false;
  if (!opt_.oriented) {
    const CubeTable& match = T.lattice ? table_ : near_table_;
    return (here >= 0 && match.find(img) < 0) || (there >= 0 && match.find(b) < 0);
  }
  if (T.lattice) return here < 0 || there < 0 || T.set_image[cube_normals_[here]] != cube_normals_[there];
  return (here >= 0 && !block_carries(img, cube_normals_[here], T.normal_image)) ||
         (there >= 0 && !block_carries(b, cube_normals_[there], T.normal_preimage));
}

void VoxelEngine::occupancy() {
  std::vector<std::pair<uint64_t, int>> hits;
  for (int t = 0; t < static_cast<int>(scene_.triangles().size()); ++t) cover_triangle(t, hits);
  index_cubes(hits);
  if (opt_.oriented) outward_normals();
  near_cubes();
}

// The cubes met by triangle t, as (cube key, t), appended to `hits`.
void VoxelEngine::cover_triangle(int t, std::vector<std::pair<uint64_t, int>>& hits) const {
  const auto& V = scene_.vertices();
  const Vec3 unit[3] = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  const auto& T = scene_.triangles()[t];
  const Vec3 g[3] = {Vec3(grid(V[T[0]].x, 0), grid(V[T[0]].y, 1), grid(V[T[0]].z, 2)),
                     Vec3(grid(V[T[1]].x, 0), grid(V[T[1]].y, 1), grid(V[T[1]].z, 2)),
                     Vec3(grid(V[T[2]].x, 0), grid(V[T[2]].y, 1), grid(V[T[2]].z, 2))};
  auto make_axis = [&](const Vec3& dir, Axis* ax) {
    if (dir.is_zero()) return false;
    const Vec3 a = canonical_direction(dir);  // primitive integers: the grid test stays integral
    for (int k = 0; k < 3; ++k)
      if (!small_int(a[k])) throw InputError("voxel: coordinates too fine for the integer grid test");
    Rational tmin = dot(a, g[0]), tmax = tmin;
    for (int m = 1; m < 3; ++m) {
      const Rational p = dot(a, g[m]);
      if (p < tmin) tmin = p;
      if (p > tmax) tmax = p;
    }
    Rational neg = 0, pos = 0;
    for (int k = 0; k < 3; ++k) (sgn(a[k]) < 0 ? neg : pos) += a[k];
    for (int k = 0; k < 3; ++k) ax->a[k] = a[k].get_num().get_si();
    ax->lo = to_i128(ceil_q(tmin - pos));
    ax->hi = to_i128(floor_q(tmax - neg));
    return true;
  };
  const Vec3 e[3] = {V[T[1]] - V[T[0]], V[T[2]] - V[T[1]], V[T[0]] - V[T[2]]};
  Axis box[3], normal;
  for (int k = 0; k < 3; ++k) make_axis(unit[k], &box[k]);
  make_axis(cross(e[0], e[1]), &normal);
  std::vector<Axis> others;
  for (int m = 0; m < 3; ++m)
    for (int k = 0; k < 3; ++k) {
      Axis ax;
      if (make_axis(cross(e[m], unit[k]), &ax)) others.push_back(ax);
    }
  // Walk the columns along the dominant normal component; the normal axis bounds each column.
  int w = 0;
  for (int k = 1; k < 3; ++k)
    if ((normal.a[k] < 0 ? -normal.a[k] : normal.a[k]) > (normal.a[w] < 0 ? -normal.a[w] : normal.a[w])) w = k;
  const int u = (w + 1) % 3, v = (w + 2) % 3;
  const i128 nw = normal.a[w];
  auto fdiv = [](i128 a, i128 b) {  // floor(a / b), b > 0
    i128 q = a / b;
    if ((a % b != 0) && (a < 0)) --q;
    return q;
  };
  for (i128 iu = box[u].lo; iu <= box[u].hi; ++iu)
    for (i128 iv = box[v].lo; iv <= box[v].hi; ++iv) {
      const i128 rest = normal.a[u] * iu + normal.a[v] * iv;
      i128 lo = normal.lo - rest, hi = normal.hi - rest;  // lo <= nw * iw <= hi
      i128 wlo, whi;
      if (nw > 0) {
        wlo = -fdiv(-lo, nw);
        whi = fdiv(hi, nw);
      } else {
        wlo = -fdiv(hi, -nw);
        whi = fdiv(-lo, -nw);
      }
      wlo = std::max(wlo, box[w].lo);
      whi = std::min(whi, box[w].hi);
      for (i128 iw = wlo; iw <= whi; ++iw) {
        Idx c;
        c[u] = int(iu);
        c[v] = int(iv);
        c[w] = int(iw);
        bool in = true;
        for (const Axis& ax : others)
          if (!ax.admits(c)) {
            in = false;
            break;
          }
        if (in) hits.emplace_back(pack(c), t);
      }
    }
}

// The occupied cubes (sorted keys), their triangles (CSR) and the cube table.
void VoxelEngine::index_cubes(std::vector<std::pair<uint64_t, int>>& hits) {
  std::sort(hits.begin(), hits.end());
  for (size_t i = 0; i < hits.size(); ++i) {
    if (i == 0 || hits[i].first != hits[i - 1].first) {
      keys_.push_back(hits[i].first);
      tri_start_.push_back(static_cast<int>(tri_list_.size()));
    }
    tri_list_.push_back(hits[i].second);
  }
  tri_start_.push_back(static_cast<int>(tri_list_.size()));
  table_.build(keys_);
}

// --oriented: the outward normals and the normal set of each cube.
void VoxelEngine::outward_normals() {
  std::vector<int> tri_normal(scene_.triangles().size());
  for (size_t t = 0; t < tri_normal.size(); ++t) {
    const Vec3 n = Rational(F_.face_side[t]) * F_.planes[F_.face_plane[t]].n;
    auto it = normal_id_.emplace(n, static_cast<int>(normals_.size()));
    if (it.second) normals_.push_back(n);
    tri_normal[t] = it.first->second;
  }
  std::vector<std::vector<int>> sets(keys_.size());
  for (size_t ci = 0; ci < keys_.size(); ++ci) {
    for (int j = tri_start_[ci]; j < tri_start_[ci + 1]; ++j) sets[ci].push_back(tri_normal[tri_list_[j]]);
    std::sort(sets[ci].begin(), sets[ci].end());
    sets[ci].erase(std::unique(sets[ci].begin(), sets[ci].end()), sets[ci].end());
  }
  normal_sets_ = sets;
  std::sort(normal_sets_.begin(), normal_sets_.end());
  normal_sets_.erase(std::unique(normal_sets_.begin(), normal_sets_.end()), normal_sets_.end());
  for (const auto& set : sets)
    cube_normals_.push_back(static_cast<int>(std::lower_bound(normal_sets_.begin(), normal_sets_.end(), set) - normal_sets_.begin()));
}

// The occupied cubes and their 26 neighbours.
void VoxelEngine::near_cubes() {
  std::vector<uint64_t> near;
  for (uint64_t k : keys_) {
    const Idx c = unpack(k);
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (int e = -1; e <= 1; ++e) near.push_back(pack({c[0] + a, c[1] + b, c[2] + e}));
  }
  std::sort(near.begin(), near.end());
  near.erase(std::unique(near.begin(), near.end()), near.end());
  near_table_.build(near);
}

}  // namespace microtiles::voxel
