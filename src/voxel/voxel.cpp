// The voxel method of paper Sec. 8 / App. B (issue 3), exact at cube level:
//  1. occupancy: cubes [o + h i, o + h (i+1)] (closed) met by a triangle, by an exact separating-
//     axis test in integer grid units (thresholds are floors/ceilings of exact rationals);
//  2. slippage per cube centre by the SPEC §1 rules, with exact rational distances;
//  3. the exact engine's candidate motions, pruned as in App. B (prune_candidates);
//  4. per kept motion T and window W: mismatch cubes b with occ(b) != occ(round(T b)) (both
//     directions of Δ_T at cube level; under --oriented also the outward normals through the
//     cubes), an exact squared Euclidean distance transform over W grown by r, and T annotated on
//     the occupied discrete cubes of W whose squared distance to every mismatch is >= (r/h)^2;
//  5. tiles by region growing (26-neighbours, equal labels), App. B small-tile merge, classes by
//     voting over the cubes a tile's motions carry it onto; tiles of <= 32 cubes are unassigned.
#include "microtiles/voxel.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <unordered_map>

#include "util/cancel.hpp"
#include "pipeline/engine_common.hpp"
#include "pipeline/feature_events.hpp"
#include "microtiles/candidates.hpp"
#include "microtiles/features.hpp"
#include "util/parallel.hpp"

namespace microtiles {

Rational voxel_side_for_resolution(const Rational& diag2, int resolution) {
  if (resolution <= 0) throw InputError("--resolution must be > 0");
  const Rational x = sqrt_upper(diag2) / resolution;
  if (sgn(x) <= 0) throw InputError("the scene has an empty bounding box");
  // Smallest k with x * 2^k >= 2^11, then h = ceil(x * 2^k) / 2^k.
  int k = 0;
  Rational s = x;
  while (s < 2048) s *= 2, ++k;
  while (s >= 4096) s /= 2, --k;
  mpz_class m;
  mpz_cdiv_q(m.get_mpz_t(), s.get_num_mpz_t(), s.get_den_mpz_t());
  Rational h = k >= 0 ? Rational(m, mpz_class(1) << k) : Rational(m * (mpz_class(1) << -k), 1);
  h.canonicalize();
  return h;
}

void check_voxel_budget(const Rational& diag2, const Rational& r2, const Rational& h) {
  // The work is (surface cubes) x (cubes within r of each): about (diag/h)^2 (r/h)^3. The paper
  // used diag/h = 512 and r/h = 8; beyond diag/h = kMaxResolution or r/h = kMaxRadiusCubes a run
  // takes minutes to hours and gigabytes (the box at --resolution 10^6: no end; at --r 100
  // --resolution 8: 3 GB), so it is refused up front.
  constexpr int kMaxResolution = 2048, kMaxRadiusCubes = 64;
  const Rational h2 = h * h;
  if (diag2 > h2 * kMaxResolution * kMaxResolution)
    throw InputError("voxel: the cube side is below 1/" + std::to_string(kMaxResolution) +
                     " of the bounding-box diagonal (--resolution at most " + std::to_string(kMaxResolution) + ")");
  if (r2 > h2 * kMaxRadiusCubes * kMaxRadiusCubes)
    throw InputError("voxel: r is more than " + std::to_string(kMaxRadiusCubes) +
                     " cube sides (use a smaller r or larger cubes)");
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
using i128 = __int128;
using Idx = std::array<int, 3>;

mpz_class floor_q(const Rational& q) {
  mpz_class r;
  mpz_fdiv_q(r.get_mpz_t(), q.get_num_mpz_t(), q.get_den_mpz_t());
  return r;
}
mpz_class ceil_q(const Rational& q) {
  mpz_class r;
  mpz_cdiv_q(r.get_mpz_t(), q.get_num_mpz_t(), q.get_den_mpz_t());
  return r;
}
// Clamped to +-2^100: thresholds beyond any reachable integer projection behave the same.
i128 to_i128(const mpz_class& z) {
  static const mpz_class lim = mpz_class(1) << 100;
  if (z > lim) return i128(1) << 100;
  if (z < -lim) return -(i128(1) << 100);
  if (z.fits_slong_p()) return z.get_si();
  mpz_class hi = z >> 62, lo = z - (hi << 62);
  return (i128(hi.get_si()) << 62) + i128(lo.get_si());
}
bool small_int(const Rational& q) { return q.get_den() == 1 && abs(q.get_num()) < (mpz_class(1) << 40); }

// Cube keys: three 21-bit offsets in one word (indices within +-2^20 of the origin cube).
constexpr int kBias = 1 << 20;
uint64_t pack(const Idx& c) {
  return (uint64_t(c[0] + kBias) << 42) | (uint64_t(c[1] + kBias) << 21) | uint64_t(c[2] + kBias);
}
Idx unpack(uint64_t k) {
  return {int((k >> 42) & 0x1fffff) - kBias, int((k >> 21) & 0x1fffff) - kBias, int(k & 0x1fffff) - kBias};
}

// Open-addressing map cube key -> cube index (sparse occupancy; never a dense grid of the scene).
class CubeTable {
 public:
  void build(const std::vector<uint64_t>& keys) {
    size_t cap = 16;
    while (cap < 2 * keys.size() + 16) cap *= 2;
    slots_.assign(cap, {~0ull, -1});
    mask_ = cap - 1;
    for (size_t i = 0; i < keys.size(); ++i) {
      size_t s = hash(keys[i]);
      while (slots_[s].first != ~0ull) s = (s + 1) & mask_;
      slots_[s] = {keys[i], int(i)};
    }
  }
  int find(uint64_t key) const {
    for (size_t s = hash(key);; s = (s + 1) & mask_) {
      if (slots_[s].first == key) return slots_[s].second;
      if (slots_[s].first == ~0ull) return -1;
    }
  }
  int find(const Idx& c) const {
    for (int k = 0; k < 3; ++k)
      if (c[k] <= -kBias || c[k] >= kBias - 1) return -1;
    return find(pack(c));
  }

 private:
  size_t hash(uint64_t k) const {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdull;
    k ^= k >> 33;
    return size_t(k) & mask_;
  }
  std::vector<std::pair<uint64_t, int>> slots_;
  size_t mask_ = 0;
};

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

enum class CubeKind : uint8_t { Planar, Extrusion, Discrete };

struct CubeSlip {
  CubeKind kind = CubeKind::Discrete;
  int dir = -1;              // planar: its normal, extrusion: d; index into VoxelEngine::dirs_
  int config = -1;           // planar: parallel sheets within r; index into VoxelEngine::configs_
  std::vector<int> planes;   // planar, until interned: own sheet first, then the other near sheets
  Vec3 d;                    // extrusion, until interned
  std::vector<int> lines;    // extrusion: the d-parallel feature lines within r
};

struct Tile {
  std::vector<int> cubes;
  int label = -1;
  TileKind kind = TileKind::Discrete;
  int id = -1;
};

class VoxelEngine {
 public:
  VoxelEngine(const Scene& s, const VoxelOptions& o) : scene_(s), opt_(o) {}
  Decomposition run(VoxelPruning* pruning);

 private:
  const Scene& scene_;
  const VoxelOptions& opt_;
  Features F_;
  CandidateSet C_;
  Vec3 origin_;
  Rational rho2_;       // (r / h)^2: squared radius in cube units
  int64_t rho2_ceil_ = 0;  // integer squared distances d2 satisfy d2 >= rho2 iff d2 >= rho2_ceil
  int reach_ = 0;        // ceil(r / h)
  std::vector<uint64_t> keys_;               // occupied cubes, sorted
  CubeTable table_;
  CubeTable near_table_;  // occupied cubes and their 26 neighbours (see annotate)
  std::vector<int> tri_start_, tri_list_;   // CSR: triangles meeting each cube
  std::vector<CubeSlip> slip_;
  std::vector<Vec3> dirs_;                    // canonical normals and extrusion directions
  std::vector<std::vector<Rational>> configs_;  // planar sheet configurations
  std::vector<std::vector<Vec3>> events_;
  std::vector<std::vector<int>> fo_;        // per cube: annotated motions (discrete cubes)
  // --oriented: the outward normals (primitive integer vectors) and, per cube, the set of those of
  // the triangles through it (an index into normal_sets_, each sorted).
  std::vector<Vec3> normals_;
  std::map<Vec3, int> normal_id_;
  std::vector<std::vector<int>> normal_sets_;
  std::vector<int> cube_normals_;
  std::vector<std::vector<int>> line_cubes_;  // per feature line: the extrusion cubes along it

  Vec3 centre(const Idx& c) const {
    return origin_ + opt_.h * Vec3(Rational(2 * c[0] + 1, 2), Rational(2 * c[1] + 1, 2), Rational(2 * c[2] + 1, 2));
  }
  Rational grid(const Rational& world, int k) const { return (world - origin_[k]) / opt_.h; }
  void occupancy();
  void slippage();
  std::vector<int> annotate(int m) const;
  // The cube index nearest to T(c) for motion m (ties rounded up).
  struct CubeMap {
    bool fast = false;
    std::array<i128, 9> M;
    std::array<i128, 3> t;
    i128 q = 1;
    std::array<Rational, 9> R;
    Vec3 tau;
    bool permutation = false;        // R a signed permutation: T b = R b + shift exactly
    bool lattice = false;            // ... and tau integral: T maps cubes onto cubes
    std::array<i128, 3> shift{};
    // --oriented: normal id -> id of R n (normal_image) and of R^T n (normal_preimage), -1 when
    // no triangle has that outward normal; normal set -> set of the rotated normals, or -1.
    std::vector<int> normal_image, normal_preimage, set_image;
    Idx operator()(const Idx& c) const;
    Idx preimage(const Idx& img) const {  // permutation only: R^T (img - shift)
      Idx b{0, 0, 0};
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k)
          if (M[3 * r + k] != 0) b[k] = int((M[3 * r + k] > 0 ? 1 : -1) * (img[r] - shift[r]));
      return b;
    }
  };
  // Calls f for every occupied cube in the index box [lo, lo + dim).
  template <class Fn>
  void for_occupied(const Idx& lo, const Idx& dim, Fn&& f) const {
    for (int i = lo[0]; i < lo[0] + dim[0]; ++i)
      for (int j = lo[1]; j < lo[1] + dim[1]; ++j) {
        if (std::abs(i) >= kBias - 1 || std::abs(j) >= kBias - 1) continue;
        const int k0 = std::max(lo[2], -kBias + 1), k1 = std::min(lo[2] + dim[2] - 1, kBias - 2);
        if (k0 > k1) continue;
        auto it = std::lower_bound(keys_.begin(), keys_.end(), pack({i, j, k0}));
        const uint64_t end = pack({i, j, k1});
        for (; it != keys_.end() && *it <= end; ++it) f(unpack(*it));
      }
  }
  CubeMap cube_map(const RigidMotion& T) const;
  // b is a cube of Δ_T at cube level (see annotate); the one test of annotation and pruning.
  bool mismatch(const CubeMap& T, const Idx& b) const;
  // Every normal of the set, carried by `image` (normal_image or normal_preimage), is the
  // outward normal of a triangle through an occupied cube of the 3x3x3 block around `centre`.
  bool block_carries(const Idx& centre, int set, const std::vector<int>& image) const;
  VoxelPruning prune_candidates();
};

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
  if (opt_.oriented) {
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
  return cm;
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
  const auto& V = scene_.vertices();
  std::vector<std::pair<uint64_t, int>> hits;
  const Vec3 unit[3] = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  for (int t = 0; t < static_cast<int>(scene_.triangles().size()); ++t) {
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
  if (opt_.oriented) {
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

// Signed squared cosine of two directions, exact.
Rational signed_cos2(const Vec3& a, const Vec3& b) {
  const Rational d = dot(a, b);
  Rational c = d * d / (norm2(a) * norm2(b));
  return sgn(d) < 0 ? Rational(-c) : c;
}

void VoxelEngine::slippage() {
  const auto& V = scene_.vertices();
  const int nt = static_cast<int>(scene_.triangles().size());
  std::vector<std::array<Vec3, 3>> tri(nt);
  std::vector<Vec3> nrm(nt);
  for (int t = 0; t < nt; ++t) {
    const auto& T = scene_.triangles()[t];
    tri[t] = {V[T[0]], V[T[1]], V[T[2]]};
    nrm[t] = F_.planes[F_.face_plane[t]].n;
  }
  // Buckets of `bs` cubes per side list the elements whose box grown by r meets the bucket.
  const int bs = std::max(4, reach_);
  std::unordered_map<uint64_t, std::vector<int>> bucket_tris, bucket_edges, bucket_events;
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
  std::vector<std::pair<int, Vec3>> event_points;  // (line, point)
  for (int l = 0; l < static_cast<int>(events_.size()); ++l)
    for (const Vec3& p : events_[l]) {
      insert(bucket_events, static_cast<int>(event_points.size()), p, p);
      event_points.emplace_back(l, p);
    }
  // Exact integer filters before the rational tests. Element index boxes: the element lies in
  // grid coordinates [lo, hi + 1]; a centre c + 1/2 farther than reach in box distance is far.
  auto index_box = [&](const std::vector<Vec3>& pts, Idx* lo, Idx* hi) {
    for (int k = 0; k < 3; ++k) {
      Rational mn = pts[0][k], mx = pts[0][k];
      for (const Vec3& p : pts) mn = std::min(mn, p[k]), mx = std::max(mx, p[k]);
      (*lo)[k] = int(floor_q(grid(mn, k)).get_si());
      (*hi)[k] = int(floor_q(grid(mx, k)).get_si());
    }
  };
  auto box_far = [&](const Idx& c, const Idx& lo, const Idx& hi) {
    int64_t s = 0;
    for (int k = 0; k < 3; ++k) {
      const int64_t d = std::max<int64_t>({0, 2 * int64_t(lo[k]) - 2 * c[k] - 1, 2 * int64_t(c[k]) + 1 - 2 * int64_t(hi[k]) - 2});
      s += d * d;
    }
    return s >= 4 * rho2_ceil_;
  };
  std::vector<Idx> tri_lo(nt), tri_hi(nt), edge_lo(F_.edges.size()), edge_hi(F_.edges.size());
  for (int t = 0; t < nt; ++t) index_box({tri[t][0], tri[t][1], tri[t][2]}, &tri_lo[t], &tri_hi[t]);
  for (size_t e = 0; e < F_.edges.size(); ++e) index_box({V[F_.edges[e].a], V[F_.edges[e].b]}, &edge_lo[e], &edge_hi[e]);
  // Plane filter: with m = 2 n.c + sum(n) (n primitive integer), the centre's plane offset in grid
  // units is (P/Q + m) / 2; the plane is at distance >= r when m >= plane_hi or m <= plane_lo
  // (thresholds rounded outwards from -P/Q -+ 2 sqrt_upper(rho2 |n|^2)).
  // Parallel planes share a normal class: faces are compared by integers in the loop below.
  std::map<Vec3, int> normal_class;
  std::vector<int> pclass(F_.planes.size());
  for (size_t p = 0; p < F_.planes.size(); ++p)
    pclass[p] = normal_class.emplace(canonical_direction(F_.planes[p].n), static_cast<int>(normal_class.size())).first->second;
  std::vector<int64_t> plane_lo(nt), plane_hi(nt);
  std::vector<std::array<int64_t, 3>> plane_n(nt);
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
  auto plane_far = [&](const Idx& c, int t) {
    const auto& n = plane_n[t];
    const int64_t m = 2 * (n[0] * c[0] + n[1] * c[1] + n[2] * c[2]) + n[0] + n[1] + n[2];
    return m >= plane_hi[t] || m <= plane_lo[t];
  };
  // A sheet: a plane, and under --oriented one side of it (2 plane + 1 for side -1).
  auto sheet_of = [&](int t) { return 2 * F_.face_plane[t] + (opt_.oriented && F_.face_side[t] < 0 ? 1 : 0); };
  static const std::vector<int> none;
  auto list = [&](const std::unordered_map<uint64_t, std::vector<int>>& m, uint64_t key) -> const std::vector<int>& {
    auto it = m.find(key);
    return it == m.end() ? none : it->second;
  };

  const int n = static_cast<int>(keys_.size());
  slip_.assign(n, {});
  const int chunk = 512;
  parallel_for((n + chunk - 1) / chunk, opt_.threads, [&](int part) {
    for (int ci = part * chunk; ci < std::min(n, (part + 1) * chunk); ++ci) {
      const Idx c = unpack(keys_[ci]);
      Idx b;
      for (int k = 0; k < 3; ++k) b[k] = c[k] >= 0 ? c[k] / bs : -((-c[k] + bs - 1) / bs);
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
      for (int t : faces) own_sheets.push_back(sheet_of(t));
      for (int t : list(bucket_tris, bk)) {
        if (std::find(own_sheets.begin(), own_sheets.end(), sheet_of(t)) != own_sheets.end()) continue;
        if (box_far(c, tri_lo[t], tri_hi[t]) || plane_far(c, t)) continue;
        if (triangle_near(X(), tri[t], nrm[t], opt_.r2)) faces.push_back(t);
      }
      std::vector<int> edges;
      for (int e : list(bucket_edges, bk))
        if (!box_far(c, edge_lo[e], edge_hi[e]) && segment_near(X(), V[F_.edges[e].a], V[F_.edges[e].b], opt_.r2))
          edges.push_back(e);
      CubeSlip& s = slip_[ci];
      const Vec3& n0 = nrm[faces[0]];
      bool all_parallel = true;
      for (int t : faces)
        if (pclass[F_.face_plane[t]] != pclass[F_.face_plane[faces[0]]]) all_parallel = false;
      if (all_parallel && edges.empty()) {
        s.kind = CubeKind::Planar;
        const int own = sheet_of(tri_list_[tri_start_[ci]]);
        s.planes.push_back(own);
        for (int t : faces)
          if (sheet_of(t) != own) s.planes.push_back(sheet_of(t));
        std::sort(s.planes.begin() + 1, s.planes.end());
        s.planes.erase(std::unique(s.planes.begin() + 1, s.planes.end()), s.planes.end());
        continue;
      }
      // Extrusion: one direction d with every near face normal ⟂ d, every near edge ∥ d and no
      // event point of a d-parallel line within r.
      Vec3 d;
      if (!edges.empty()) {
        d = F_.lines[F_.edges[edges[0]].line].dir;
      } else {
        for (int t : faces)
          if (!parallel(nrm[t], n0)) {
            d = canonical_direction(cross(n0, nrm[t]));
            break;
          }
      }
      bool ok = !d.is_zero();
      for (int e : edges)
        if (ok && !parallel(F_.lines[F_.edges[e].line].dir, d)) ok = false;
      for (int t : faces)
        if (ok && sgn(dot(nrm[t], d)) != 0) ok = false;
      if (ok)
        for (int id : list(bucket_events, bk)) {
          const auto& [l, p] = event_points[id];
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
  });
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

// Exact squared Euclidean distance transform along one axis (Felzenszwalb-Huttenlocher lower
// envelope), in integers: parabola intersections are compared by cross-multiplication.
constexpr int64_t kFar = std::numeric_limits<int64_t>::max() / 4;
void edt_line(const int64_t* f, int64_t* d, int n, int stride, std::vector<int>& v, std::vector<int64_t>& out) {
  v.clear();
  auto F = [&](int q) { return f[int64_t(q) * stride] + int64_t(q) * q; };
  for (int q = 0; q < n; ++q) {
    if (f[int64_t(q) * stride] >= kFar) continue;
    while (v.size() >= 2) {
      const int a = v[v.size() - 2], b = v.back();
      // b is hidden when s(b, q) <= s(a, b), s(x, y) = (F(y) - F(x)) / (2 (y - x)).
      if (i128(F(q) - F(b)) * (b - a) <= i128(F(b) - F(a)) * (q - b))
        v.pop_back();
      else
        break;
    }
    v.push_back(q);
  }
  out.assign(n, kFar);
  if (!v.empty()) {
    size_t j = 0;
    for (int x = 0; x < n; ++x) {
      while (j + 1 < v.size() && i128(F(v[j + 1]) - F(v[j])) <= i128(2) * x * (v[j + 1] - v[j])) ++j;
      const int64_t dx = x - v[j];
      out[x] = dx * dx + f[int64_t(v[j]) * stride];
    }
  }
  for (int x = 0; x < n; ++x) d[int64_t(x) * stride] = out[x];
}

std::vector<int> VoxelEngine::annotate(int m) const {
  const CubeMap T = cube_map(C_.motions[m]);
  std::vector<int> out;
  std::vector<int> env;
  std::vector<int64_t> line;
  // Cube boxes meeting the windows; overlapping boxes merge when their union is no larger than
  // the two apart (the distance transform then runs once over the shared part).
  std::vector<std::pair<Idx, Idx>> boxes;
  for (int wid : C_.windows[m]) {
    const Box3& w = C_.window_boxes[wid];
    Idx lo, hi;
    for (int k = 0; k < 3; ++k) {
      lo[k] = int(ceil_q(grid(w.lo[k], k)).get_si()) - 1;
      hi[k] = int(floor_q(grid(w.hi[k], k)).get_si());
    }
    boxes.emplace_back(lo, hi);
  }
  auto volume = [&](const Idx& lo, const Idx& hi) {
    int64_t v = 1;
    for (int k = 0; k < 3; ++k) v *= int64_t(hi[k] - lo[k] + 1 + 2 * reach_);
    return v;
  };
  for (bool merged = true; merged;) {
    merged = false;
    for (size_t a = 0; a < boxes.size() && !merged; ++a)
      for (size_t b = a + 1; b < boxes.size() && !merged; ++b) {
        Idx lo, hi;
        for (int k = 0; k < 3; ++k) {
          lo[k] = std::min(boxes[a].first[k], boxes[b].first[k]);
          hi[k] = std::max(boxes[a].second[k], boxes[b].second[k]);
        }
        if (volume(lo, hi) <= volume(boxes[a].first, boxes[a].second) + volume(boxes[b].first, boxes[b].second)) {
          boxes[a] = {lo, hi};
          boxes.erase(boxes.begin() + b);
          merged = true;
        }
      }
  }
  for (const auto& [lo, hi] : boxes) {
    Idx blo, dim;
    int64_t vol = 1;
    for (int k = 0; k < 3; ++k) {
      blo[k] = lo[k] - reach_;
      dim[k] = hi[k] - lo[k] + 1 + 2 * reach_;
      vol *= dim[k];
    }
    std::vector<int64_t> f(vol, kFar);
    bool any = false;
    Idx c;
    auto cell = [&](const Idx& b) { return (int64_t(b[0] - blo[0]) * dim[1] + (b[1] - blo[1])) * dim[2] + (b[2] - blo[2]); };
    auto inside = [&](const Idx& b) {
      for (int k = 0; k < 3; ++k)
        if (b[k] < blo[k] || b[k] >= blo[k] + dim[k]) return false;
      return true;
    };
    if (T.permutation && !opt_.dense_scan) {
      // T b = P b + s is a bijection of the grid, and a mismatch has b or T b occupied: visit only
      // occupied cubes of B and occupied cubes of T(B) (through their preimages).
      for_occupied(blo, dim, [&](const Idx& b) {
        if (mismatch(T, b)) f[cell(b)] = 0, any = true;
      });
      Idx ilo, idim;
      for (int r = 0; r < 3; ++r) {
        int k = 0;
        while (T.M[3 * r + k] == 0) ++k;
        ilo[r] = T.M[3 * r + k] > 0 ? blo[k] + int(T.shift[r]) : -(blo[k] + dim[k] - 1) + int(T.shift[r]);
        idim[r] = dim[k];
      }
      for_occupied(ilo, idim, [&](const Idx& img) {
        const Idx b = T.preimage(img);
        if (inside(b) && mismatch(T, b)) f[cell(b)] = 0, any = true;
      });
    } else {
      for (c[0] = blo[0]; c[0] < blo[0] + dim[0]; ++c[0])
        for (c[1] = blo[1]; c[1] < blo[1] + dim[1]; ++c[1])
          for (c[2] = blo[2]; c[2] < blo[2] + dim[2]; ++c[2])
            if (mismatch(T, c)) f[cell(c)] = 0, any = true;
    }
    if (any) {
      std::vector<int64_t> g(vol);
      for (int i = 0; i < dim[0]; ++i)
        for (int j = 0; j < dim[1]; ++j) {
          const int64_t base = (int64_t(i) * dim[1] + j) * dim[2];
          edt_line(&f[base], &g[base], dim[2], 1, env, line);
        }
      for (int i = 0; i < dim[0]; ++i)
        for (int k = 0; k < dim[2]; ++k) {
          const int64_t base = int64_t(i) * dim[1] * dim[2] + k;
          edt_line(&g[base], &f[base], dim[1], dim[2], env, line);
        }
      for (int j = 0; j < dim[1]; ++j)
        for (int k = 0; k < dim[2]; ++k) {
          const int64_t base = int64_t(j) * dim[2] + k;
          edt_line(&f[base], &g[base], dim[0], dim[1] * dim[2], env, line);
        }
      f.swap(g);
    }
    for (c[0] = lo[0]; c[0] <= hi[0]; ++c[0])
      for (c[1] = lo[1]; c[1] <= hi[1]; ++c[1])
        for (c[2] = lo[2]; c[2] <= hi[2]; ++c[2]) {
          const int ci = table_.find(c);
          if (ci < 0 || slip_[ci].kind != CubeKind::Discrete) continue;
          const int64_t d2 = f[(int64_t(c[0] - blo[0]) * dim[1] + (c[1] - blo[1])) * dim[2] + (c[2] - blo[2])];
          if (!any || d2 >= rho2_ceil_) out.push_back(ci);
        }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}


// Exact squared distance between segments [p0,p1] and [q0,q1] (as the candidate generator's).
Rational clamp01(const Rational& x) { return x < 0 ? Rational(0) : (x > 1 ? Rational(1) : x); }
Rational segment_distance2(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const Vec3 u = p1 - p0, v = q1 - q0, w = p0 - q0;
  const Rational a = dot(u, u), b = dot(u, v), c = dot(v, v), d = dot(u, w), e = dot(v, w);
  const Rational den = a * c - b * b;
  auto at = [&](const Rational& s, const Rational& t) { return norm2((p0 + s * u) - (q0 + t * v)); };
  if (sgn(den) != 0) {
    const Rational s = (b * e - c * d) / den, t = (a * e - b * d) / den;
    if (s >= 0 && s <= 1 && t >= 0 && t <= 1) return at(s, t);
  }
  Rational best = -1;
  for (int k = 0; k < 2; ++k) {  // otherwise the minimum lies on the border of the parameter square
    const Rational x(k);
    for (const Rational& dd : {at(x, clamp01((b * x + e) / c)), at(clamp01((b * x - d) / a), x)})
      if (best < 0 || dd < best) best = dd;
  }
  return best;
}

bool on_triangle(const Vec3& x, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = cross(b - a, c - a);
  if (sgn(dot(n, x - a)) != 0) return false;
  return sgn(dot(cross(b - a, x - a), n)) >= 0 && sgn(dot(cross(c - b, x - b), n)) >= 0 &&
         sgn(dot(cross(a - c, x - c), n)) >= 0;
}

// A frame of the candidate generator (SPEC §2.3), rebuilt for the App. B pruning: the generator
// reports motions, not the frames that produced them. kind 0: two lines (anchor: the midpoint of
// their common perpendicular), 1: a line and a plane patch (their intersection), 2: three patches
// (their common point); u: the ordered directions (lines, then normals, signed under --oriented).
struct CandidateFrame {
  int kind = 0;
  Vec3 anchor;
  std::array<Vec3, 3> u;
  int dirs = 2;
  std::array<int, 2> line{-1, -1};
};

// App. B: "We discard duplicate transformations, and those that map corner points that are not
// r-symmetric. If a transformation matches two line features, we only consider it as a valid
// candidate if all 1-slippable voxels along the shorter feature are mapped to symmetric
// (1-slippable) voxels along the longer feature." A motion T is attributed the frame pairs (A, B)
// it aligns: T maps A's anchor onto B's, A's ordered directions onto B's (normals with their sign
// under --oriented), and each line of A onto B's partner line with a piece of positive length.
// A pair is valid when
//  (a) A's anchor, if it is a corner (a point of |S|), has its cube r-symmetric under T: no
//      mismatch cube (the annotation's own test) at squared cube distance < (r/h)^2; and
//  (b) for each line pair (L, L') of the frames, with S the shorter and G the longer (S = L when
//      equally long), every extrusion cube along S is carried by T (by T^-1 when S = L') onto an
//      extrusion cube along G; off the lattice onto one in the 3x3x3 block around the rounded
//      image, the annotation's tolerance. "Along" a line: the cube's centre is within r of it,
//      i.e. the line is one of those its slippage was decided by, so the test reads the same
//      neighbourhoods as the extrusion classes.
// T is kept when some pair is valid (a duplicate is one motion: any of its frames may vouch for
// it), and when no pair is found (nothing to judge). An anchor off the surface (skew lines, a line
// meeting a plane outside its faces) is no corner point, so only (b) applies to its frames.
// Not sound in general, like the paper: a corner's r-ball may see features that the points T
// serves do not, and then T is lost there; --no-prune keeps every motion.
VoxelPruning VoxelEngine::prune_candidates() {
  VoxelPruning out;
  out.generated = static_cast<int>(C_.motions.size());
  const auto& L = F_.lines;
  const auto& P = C_.patches;
  const auto& V = scene_.vertices();
  const Rational two_r_up = 2 * sqrt_upper(opt_.r2), four_r2 = 4 * opt_.r2;
  std::vector<CandidateFrame> frames;
  std::vector<char> source;  // one ordering of each element set (every target ordering is tried)
  std::vector<Box3> line_box, line_2r;  // a line's box, and grown by 2r: a cheap filter first
  for (const FeatureLine& l : L) {
    line_box.push_back(merge(box_of(l.p), box_of(l.q)));
    line_2r.push_back(inflate(line_box.back(), two_r_up));
  }
  for (int i = 0; i < static_cast<int>(L.size()); ++i)
    for (int j = 0; j < static_cast<int>(L.size()); ++j) {
      if (i == j || !boxes_meet(line_2r[i], line_box[j]) || parallel(L[i].dir, L[j].dir) ||
          segment_distance2(L[i].p, L[i].q, L[j].p, L[j].q) > four_r2)
        continue;
      const Vec3 &u = L[i].dir, &v = L[j].dir, w = L[i].p - L[j].p;
      const Rational a = dot(u, u), b = dot(u, v), c = dot(v, v), d = dot(u, w), e = dot(v, w), den = a * c - b * b;
      CandidateFrame f;
      f.anchor = Rational(1, 2) * ((L[i].p + ((b * e - c * d) / den) * u) + (L[j].p + ((a * e - b * d) / den) * v));
      f.u = {u, v, Vec3()};
      f.line = {i, j};
      frames.push_back(f);
      source.push_back(i < j);
    }
  for (int i = 0; i < static_cast<int>(L.size()); ++i)
    for (const PlanePatch& pp : P) {
      const Plane& pl = F_.planes[pp.plane];
      if (!boxes_meet(line_2r[i], pp.box) || sgn(dot(L[i].dir, pl.n)) == 0 || parallel(L[i].dir, pl.n)) continue;
      CandidateFrame f;
      f.kind = 1;
      f.anchor = L[i].p + ((pl.d - dot(pl.n, L[i].p)) / dot(pl.n, L[i].dir)) * L[i].dir;
      f.u = {L[i].dir, pp.side < 0 ? -pl.n : pl.n, Vec3()};
      f.line = {i, -1};
      frames.push_back(f);
      source.push_back(1);
    }
  std::vector<std::vector<int>> near(P.size());
  for (size_t a = 0; a < P.size(); ++a)
    for (size_t b = 0; b < P.size(); ++b)
      if (a != b && boxes_meet(inflate(P[a].box, two_r_up), P[b].box) &&
          !parallel(F_.planes[P[a].plane].n, F_.planes[P[b].plane].n))
        near[a].push_back(static_cast<int>(b));
  auto normal = [&](int k) { return P[k].side < 0 ? -F_.planes[P[k].plane].n : F_.planes[P[k].plane].n; };
  for (int a = 0; a < static_cast<int>(P.size()); ++a)
    for (int b : near[a])
      for (int c : near[a]) {
        if (b == c || !std::binary_search(near[b].begin(), near[b].end(), c)) continue;
        const Plane &pa = F_.planes[P[a].plane], &pb = F_.planes[P[b].plane], &pc = F_.planes[P[c].plane];
        const Rational det = dot(pa.n, cross(pb.n, pc.n));
        if (sgn(det) == 0) continue;
        CandidateFrame f;
        f.kind = 2;
        f.dirs = 3;
        f.anchor = (1 / det) * (pa.d * cross(pb.n, pc.n) + pb.d * cross(pc.n, pa.n) + pc.d * cross(pa.n, pb.n));
        f.u = {normal(a), normal(b), normal(c)};
        frames.push_back(f);
        source.push_back(a < b && b < c);
      }
  std::map<Vec3, std::vector<int>> at;  // anchor -> frames there
  for (int f = 0; f < static_cast<int>(frames.size()); ++f) at[frames[f].anchor].push_back(f);
  std::vector<Rational> anchor_x;  // a cheap first filter before the exact lookup of T(a)
  for (const auto& [a, fs] : at) anchor_x.push_back(a.x);
  anchor_x.erase(std::unique(anchor_x.begin(), anchor_x.end()), anchor_x.end());
  struct Source {
    Vec3 anchor;
    Idx cube;
    bool corner = false;
    std::vector<int> frames;
  };
  std::vector<Source> sources;
  for (const auto& [a, fs] : at) {
    Source s;
    s.anchor = a;
    for (int k = 0; k < 3; ++k) s.cube[k] = int(floor_q(grid(a[k], k)).get_si());
    for (int f : fs)
      if (source[f]) s.frames.push_back(f);
    if (s.frames.empty()) continue;
    const int ci = table_.find(s.cube);
    for (int j = ci < 0 ? 0 : tri_start_[ci]; ci >= 0 && j < tri_start_[ci + 1] && !s.corner; ++j) {
      const auto& tr = scene_.triangles()[tri_list_[j]];
      s.corner = on_triangle(a, V[tr[0]], V[tr[1]], V[tr[2]]);
    }
    sources.push_back(std::move(s));
  }
  std::vector<Idx> ball;  // cube offsets at squared distance < (r/h)^2
  for (int i = -reach_; i <= reach_; ++i)
    for (int j = -reach_; j <= reach_; ++j)
      for (int k = -reach_; k <= reach_; ++k)
        if (int64_t(i) * i + int64_t(j) * j + int64_t(k) * k < rho2_ceil_) ball.push_back({i, j, k});
  std::stable_sort(ball.begin(), ball.end(), [](const Idx& a, const Idx& b) {  // a mismatch shows early
    return a[0] * a[0] + a[1] * a[1] + a[2] * a[2] < b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
  });
  line_cubes_.assign(L.size(), {});
  for (int ci = 0; ci < static_cast<int>(slip_.size()); ++ci)
    if (slip_[ci].kind == CubeKind::Extrusion)
      for (int l : slip_[ci].lines) line_cubes_[l].push_back(ci);
  auto along = [&](const Idx& c, int line) {
    const int ci = table_.find(c);
    return ci >= 0 && slip_[ci].kind == CubeKind::Extrusion &&
           std::binary_search(slip_[ci].lines.begin(), slip_[ci].lines.end(), line);
  };

  // Frames by kind and directions up to sign: A and B can be aligned by R only if R carries A's
  // class onto B's.
  std::map<std::array<Vec3, 4>, int> direction_class;
  auto class_of = [&](int kind, const std::array<Vec3, 3>& u, int dirs, bool insert) {
    std::array<Vec3, 4> key{Vec3(kind, 0, 0), Vec3(), Vec3(), Vec3()};
    for (int k = 0; k < dirs; ++k) key[k + 1] = canonical_direction(u[k]);
    auto it = direction_class.find(key);
    if (it == direction_class.end() && insert)
      it = direction_class.emplace(key, static_cast<int>(direction_class.size())).first;
    return it == direction_class.end() ? -1 : it->second;
  };
  std::vector<int> frame_class;
  for (const CandidateFrame& f : frames) frame_class.push_back(class_of(f.kind, f.u, f.dirs, true));

  enum Verdict : uint8_t { Keep, CornerFails, LineFails };
  const int nm = static_cast<int>(C_.motions.size());
  std::vector<uint8_t> verdict(nm, Keep);
  // The generator's motions come sorted by rotation: what depends on R alone (rotated anchors and
  // frame directions) is computed once per chunk of motions with one R.
  std::vector<std::pair<int, int>> chunks;
  for (int m = 1; m < nm; ++m)
    if (chunks.empty() || C_.motions[m].R != C_.motions[m - 1].R || m - chunks.back().first >= 64)
      chunks.emplace_back(m, m + 1);
    else
      chunks.back().second = m + 1;
  parallel_for(static_cast<int>(chunks.size()), opt_.threads, [&](int chunk) {
    const RigidMotion rotation{C_.motions[chunks[chunk].first].R, Vec3()};
    std::vector<Vec3> rotated_anchor;
    for (const Source& s : sources) rotated_anchor.push_back(rotation.rotate(s.anchor));
    std::vector<int> rotated_class(frames.size(), -1);
    std::vector<std::array<Vec3, 3>> rotated_u(frames.size());
    for (const Source& s : sources)
      for (int fa : s.frames) {
        for (int k = 0; k < frames[fa].dirs; ++k) rotated_u[fa][k] = rotation.rotate(frames[fa].u[k]);
        rotated_class[fa] = class_of(frames[fa].kind, rotated_u[fa], frames[fa].dirs, false);
      }
    for (int m = chunks[chunk].first; m < chunks[chunk].second; ++m) {
      const RigidMotion& T = C_.motions[m];
      const CubeMap fwd = cube_map(T);
      std::optional<CubeMap> bwd;
      auto corner_symmetric = [&](const Source& s) {
        for (const Idx& d : ball)
          if (mismatch(fwd, {s.cube[0] + d[0], s.cube[1] + d[1], s.cube[2] + d[2]})) return false;
        return true;
      };
      auto lines_match = [&](int la, int lb) {
        const bool forward = norm2(L[la].q - L[la].p) <= norm2(L[lb].q - L[lb].p);
        if (!forward && !bwd) bwd = cube_map(T.inverse());
        const CubeMap& U = forward ? fwd : *bwd;
        const int S = forward ? la : lb, G = forward ? lb : la;
        for (int ci : line_cubes_[S]) {
          const Idx img = U(unpack(keys_[ci]));
          bool ok = along(img, G);
          for (int a = -1; a <= 1 && !ok && !U.lattice; ++a)
            for (int b = -1; b <= 1 && !ok; ++b)
              for (int e = -1; e <= 1 && !ok; ++e) ok = along({img[0] + a, img[1] + b, img[2] + e}, G);
          if (!ok) return false;
        }
        return true;
      };
      // T maps line la onto line lb (same supporting line, overlap of positive length).
      auto onto = [&](int la, int lb) {
        const Vec3 p = T.apply(L[la].p), q = T.apply(L[la].q), &d = L[lb].dir;
        if (!cross(p - L[lb].p, d).is_zero()) return false;
        Rational a0 = dot(p, d), a1 = dot(q, d), b0 = dot(L[lb].p, d), b1 = dot(L[lb].q, d);
        if (a1 < a0) std::swap(a0, a1);
        if (b1 < b0) std::swap(b0, b1);
        return std::max(a0, b0) < std::min(a1, b1);
      };
      // Whether some frame pair T aligns at source si is valid; `aligned`: whether T aligns any.
      bool aligned = false, some_corner_passes = false;
      auto valid_at = [&](size_t si) {
        const Source& s = sources[si];
        if (!std::binary_search(anchor_x.begin(), anchor_x.end(), Rational(rotated_anchor[si].x + T.t.x))) return false;
        auto targets = at.find(rotated_anchor[si] + T.t);
        if (targets == at.end()) return false;
        int corner = -1;  // unknown, 0 fails, 1 passes
        for (int fa : s.frames) {
          const CandidateFrame& A = frames[fa];
          if (rotated_class[fa] < 0) continue;
          for (int fb : targets->second) {
            const CandidateFrame& B = frames[fb];
            if (frame_class[fb] != rotated_class[fa]) continue;
            bool ok = true;
            for (int k = 0; k < A.dirs && ok && opt_.oriented; ++k)
              if (A.kind == 2 || (A.kind == 1 && k == 1)) ok = sgn(dot(rotated_u[fa][k], B.u[k])) > 0;
            for (int k = 0; k < 2 && ok; ++k)
              if (A.line[k] >= 0) ok = onto(A.line[k], B.line[k]);
            if (!ok) continue;
            aligned = true;
            if (s.corner && corner < 0) corner = corner_symmetric(s) ? 1 : 0;
            if (corner == 0) return false;
            some_corner_passes = true;
            bool lines_ok = true;
            for (int k = 0; k < 2 && lines_ok; ++k)
              if (A.line[k] >= 0) lines_ok = lines_match(A.line[k], B.line[k]);
            if (lines_ok) return true;
          }
        }
        return false;
      };
      // Sources in T's windows first (the generating corners lie there; sources are sorted by
      // anchor, so a window's x range is one run), then the rest: the order only saves time.
      auto valid_pair = [&]() {
        std::vector<char> tried(sources.size(), 0);
        for (int wid : C_.windows[m]) {
          const Box3& w = C_.window_boxes[wid];
          auto first = std::lower_bound(sources.begin(), sources.end(), w.lo.x,
                                        [](const Source& s, const Rational& x) { return s.anchor.x < x; });
          for (auto it = first; it != sources.end() && it->anchor.x <= w.hi.x; ++it) {
            const size_t si = it - sources.begin();
            if (tried[si] || it->anchor.y < w.lo.y || it->anchor.y > w.hi.y || it->anchor.z < w.lo.z || it->anchor.z > w.hi.z)
              continue;
            tried[si] = 1;
            if (valid_at(si)) return true;
          }
        }
        for (size_t si = 0; si < sources.size(); ++si)
          if (!tried[si] && valid_at(si)) return true;
        return false;
      };
      if (!valid_pair() && aligned) verdict[m] = some_corner_passes ? LineFails : CornerFails;
    }
  });
  CandidateSet kept;
  for (int m = 0; m < nm; ++m) {
    if (verdict[m] == CornerFails) ++out.corner;
    if (verdict[m] == LineFails) ++out.line;
    if (verdict[m] != Keep) continue;
    kept.motions.push_back(C_.motions[m]);
    kept.windows.push_back(C_.windows[m]);
  }
  C_.motions.swap(kept.motions);
  C_.windows.swap(kept.windows);
  return out;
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

Decomposition VoxelEngine::run(VoxelPruning* pruning) {
  const auto t_start = Clock::now();
  if (sgn(opt_.r2) <= 0) throw InputError("r must be > 0");
  if (sgn(opt_.h) <= 0) throw InputError("h must be > 0");
  if (opt_.threads < 1) throw InputError("--threads must be >= 1");
  Decomposition D;
  D.input = scene_.path();
  D.method = "voxel";
  D.h_text = to_string(opt_.h);
  D.options.r2 = opt_.r2;
  D.options.r_text = opt_.r_text;
  D.options.threads = opt_.threads;
  D.options.oriented = opt_.oriented;
  D.options.reflections = opt_.reflections;
  D.dropped_degenerate = scene_.dropped_degenerate();
  D.dropped_duplicate = scene_.dropped_duplicate();

  auto t = Clock::now();
  F_ = extract_features(scene_);
  if (opt_.oriented) check_orientable(scene_, F_);
  check_precision(scene_, F_, opt_.r2);
  check_voxel_budget(F_.diag2, opt_.r2, opt_.h);
  events_ = feature_line_events(scene_, F_, opt_.oriented);
  D.stats.seconds.features = since(t);
  const Rational half_h = opt_.h / 2;
  origin_ = F_.bbox_min - Vec3(half_h, half_h, half_h);  // faces on bbox planes cut cube centres
  for (int k = 0; k < 3; ++k)
    if ((F_.bbox_max[k] - origin_[k]) / opt_.h >= kBias - 2)
      throw InputError("h is too small for this scene (more than 2^20 cubes along an axis)");
  rho2_ = opt_.r2 / (opt_.h * opt_.h);
  {
    const mpz_class rc = ceil_q(rho2_);
    if (rc > mpz_class(1) << 40) throw InputError("r / h is too large for the voxel grid (more than 2^20 cubes)");
    rho2_ceil_ = rc.get_si();
    mpz_class s;
    mpz_sqrt(s.get_mpz_t(), rc.get_mpz_t());
    if (s * s < rc) s += 1;
    reach_ = int(s.get_si());
  }

  t = Clock::now();
  C_ = generate_candidates(scene_, F_, {opt_.r2, opt_.oriented, opt_.reflections, opt_.threads});
  D.stats.seconds.candidates = since(t);
  record_irrational_alignments(D, C_);

  t = Clock::now();
  occupancy();
  D.stats.seconds.regions = since(t);
  t = Clock::now();
  slippage();
  D.stats.seconds.slippage = since(t);
  t = Clock::now();
  VoxelPruning pruned;
  pruned.generated = static_cast<int>(C_.motions.size());
  if (opt_.prune) pruned = prune_candidates();
  pruned.enabled = opt_.prune;
  D.stats.pruning = pruned;
  if (pruning) *pruning = pruned;
  D.stats.seconds.candidates += since(t);

  // Per-motion annotation, in parallel; merged in motion order so F_o lists come out sorted.
  t = Clock::now();
  const int n = static_cast<int>(keys_.size());
  const int nm = static_cast<int>(C_.motions.size());
  std::vector<std::vector<int>> annotated(nm);
  parallel_for(nm - 1, opt_.threads, [&](int i) {
    check_stop();  // Ctrl-C (src/util/cancel.hpp), rethrown by parallel_for
    annotated[i + 1] = annotate(i + 1);
  });
  fo_.assign(n, {0});
  for (int m = 1; m < nm; ++m)
    for (int ci : annotated[m]) fo_[ci].push_back(m);
  annotated.clear();
  D.stats.seconds.overlay = since(t);

  // Labels: kind + normal/direction (+ planar sheet configuration) + F_o (discrete).
  t = Clock::now();
  std::map<std::tuple<int, int, int, std::vector<int>>, int> label_of;
  std::vector<int> label(n);
  std::vector<std::tuple<int, int, int, std::vector<int>>> labels;
  for (int ci = 0; ci < n; ++ci) {
    const CubeSlip& s = slip_[ci];
    auto key = std::make_tuple(int(s.kind), s.dir, s.config,
                               s.kind == CubeKind::Discrete ? fo_[ci] : std::vector<int>{});
    auto it = label_of.emplace(key, static_cast<int>(labels.size()));
    if (it.second) labels.push_back(key);
    label[ci] = it.first->second;
  }
  auto neighbours = [&](int ci, auto&& f) {
    const Idx c = unpack(keys_[ci]);
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (int e = -1; e <= 1; ++e) {
          if (!a && !b && !e) continue;
          const int nj = table_.find(Idx{c[0] + a, c[1] + b, c[2] + e});
          if (nj >= 0) f(nj);
        }
  };
  // Region growing over 26-neighbours with equal labels.
  std::vector<int> tile_of(n, -1);
  std::vector<Tile> tiles;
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
  // App. B filter: a small tile (at most min_class_cubes cubes) without a cube whose occupied
  // neighbours all lie in the tile merges into the adjacent tile of the same kind whose motion set
  // agrees best (Jaccard >= 1/2; slippable tiles: same normal/direction), smallest tiles first.
  if (opt_.merge_small) {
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
  std::vector<int> tile_ids;
  for (int ti = 0; ti < static_cast<int>(tiles.size()); ++ti)
    if (!tiles[ti].cubes.empty()) {
      std::sort(tiles[ti].cubes.begin(), tiles[ti].cubes.end());
      tile_ids.push_back(ti);
    }
  std::sort(tile_ids.begin(), tile_ids.end(), [&](int a, int b) { return tiles[a].cubes[0] < tiles[b].cubes[0]; });
  const auto& V = scene_.vertices();
  for (int ti : tile_ids) {
    Tile& tl = tiles[ti];
    tl.id = static_cast<int>(D.instances.size());
    const auto& lab = labels[tl.label];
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
    D.instances.push_back(std::move(inst));
  }
  const int ni = static_cast<int>(D.instances.size());
  std::vector<long> inst_cubes(ni);
  for (const Tile& tl : tiles)
    if (!tl.cubes.empty()) inst_cubes[tl.id] = static_cast<long>(tl.cubes.size());
  std::vector<int> inst_of_cube(n);
  for (int ci = 0; ci < n; ++ci) inst_of_cube[ci] = tiles[tile_of[ci]].id;

  // Discrete classes by voting (App. B): carry the tile's cubes by each T in its F_o and pick the
  // discrete tile hit most often (ties: closer in size, then more shared motions, then lower id).
  UnionFind cuf(ni);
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
  // Slippable classes: planar by sheet configuration; extrusion by exact congruence of the
  // cross-section profile of the d-parallel lines near the tile (see congruent), with a key that
  // congruent profiles share as a first filter: faces around each line as signed squared cosines
  // of their in-face directions (under --oriented also of each outward normal against the other
  // faces' in-face directions, which tells a convex edge from a concave one), pairwise squared
  // line distances.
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
      std::set<int> lines;
      for (int ci : tl.cubes) lines.insert(slip_[ci].lines.begin(), slip_[ci].lines.end());
      std::vector<std::vector<Rational>> per_line;
      Profile profile;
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
  number_classes(D, cuf);
  D.stats.seconds.classes = since(t);

  fill_scene_stats(D, scene_, F_, std::move(C_));
  D.stats.cubes = n;
  D.stats.seconds.total = since(t_start);
  return D;
}

}  // namespace

Decomposition voxel_decompose(const Scene& scene, const VoxelOptions& options, VoxelPruning* pruning) {
  VoxelEngine e(scene, options);
  return e.run(pruning);
}

}  // namespace microtiles
