// The voxel engine's internal types (paper Sec. 8 / App. B, see voxel.cpp) and VoxelEngine, whose
// member functions live in the file of their stage:
//   cubes.cpp       occupancy of the cube grid, cube maps of motions, the mismatch test (Δ_T)
//   slippage.cpp    slippage per cube centre by the SPEC §1 rules, interned directions/configurations
//   pruning.cpp     the App. B pruning of the candidate motions (corners, lines)
//   annotate.cpp    per motion: mismatch cubes, exact distance transform, annotated cubes (F_o)
//   tiles.cpp       labels, region growing, small-tile merge, instances and classes
//   voxel.cpp       the driver (VoxelEngine::run), the grid set-up and voxel_decompose()
#pragma once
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
#include <tuple>
#include <unordered_map>

#include "microtiles/voxel.hpp"
#include "util/cancel.hpp"
#include "pipeline/engine_common.hpp"
#include "pipeline/feature_events.hpp"
#include "microtiles/candidates.hpp"
#include "microtiles/features.hpp"
#include "util/parallel.hpp"

namespace microtiles::voxel {

using Clock = std::chrono::steady_clock;
inline double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
using i128 = __int128;
using Idx = std::array<int, 3>;

inline mpz_class floor_q(const Rational& q) {
  mpz_class r;
  mpz_fdiv_q(r.get_mpz_t(), q.get_num_mpz_t(), q.get_den_mpz_t());
  return r;
}
inline mpz_class ceil_q(const Rational& q) {
  mpz_class r;
  mpz_cdiv_q(r.get_mpz_t(), q.get_num_mpz_t(), q.get_den_mpz_t());
  return r;
}
// Clamped to +-2^100: thresholds beyond any reachable integer projection behave the same.
inline i128 to_i128(const mpz_class& z) {
  static const mpz_class lim = mpz_class(1) << 100;
  if (z > lim) return i128(1) << 100;
  if (z < -lim) return -(i128(1) << 100);
  if (z.fits_slong_p()) return z.get_si();
  mpz_class hi = z >> 62, lo = z - (hi << 62);
  return (i128(hi.get_si()) << 62) + i128(lo.get_si());
}
inline bool small_int(const Rational& q) { return q.get_den() == 1 && abs(q.get_num()) < (mpz_class(1) << 40); }

// Cube keys: three 21-bit offsets in one word (indices within +-2^20 of the origin cube).
constexpr int kBias = 1 << 20;
inline uint64_t pack(const Idx& c) {
  return (uint64_t(c[0] + kBias) << 42) | (uint64_t(c[1] + kBias) << 21) | uint64_t(c[2] + kBias);
}
inline Idx unpack(uint64_t k) {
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

// A cube's label: kind, normal/direction, planar sheet configuration, F_o (discrete).
using Label = std::tuple<int, int, int, std::vector<int>>;

// The tiles of the cubes (tiles.cpp), from region growing to instances.
struct Tiling {
  std::vector<int> label;     // per cube: index into labels
  std::vector<Label> labels;
  std::vector<int> tile_of;   // per cube: its tile
  std::vector<Tile> tiles;
  std::vector<long> inst_cubes;   // per instance: its number of cubes
  std::vector<int> inst_of_cube;  // per cube: its instance
};

// Display geometry only (tiles.cpp).
using D3 = std::array<double, 3>;

struct SlipIndex;      // slippage.cpp: buckets and exact integer filters of the elements near cubes
struct PruneContext;   // pruning.cpp: candidate frames and their sources
struct RotatedFrames;  // pruning.cpp: anchors and frame directions rotated by one R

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

  // voxel.cpp: the driver's first steps.
  void check_options() const;
  Decomposition start_decomposition() const;
  void find_features(Decomposition& D);
  void set_up_grid();
  void find_candidates(Decomposition& D);
  void prune(Decomposition& D, VoxelPruning* pruning);

  // cubes.cpp
  void occupancy();
  void cover_triangle(int t, std::vector<std::pair<uint64_t, int>>& hits) const;
  void index_cubes(std::vector<std::pair<uint64_t, int>>& hits);
  void outward_normals();
  void near_cubes();

  // slippage.cpp
  void slippage();
  void slip_buckets(SlipIndex& ix) const;
  void slip_filters(SlipIndex& ix) const;
  void classify_cube(int ci, const SlipIndex& ix);
  void intern_slippage();

  // annotate.cpp
  void annotate_all(Decomposition& D);
  std::vector<int> annotate(int m) const;
  std::vector<std::pair<Idx, Idx>> window_boxes(int m) const;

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
  // Marks the mismatch cubes of T in the index box [blo, blo + dim) with 0 in f (annotate.cpp);
  // whether there is one.
  bool mark_mismatches(const CubeMap& T, const Idx& blo, const Idx& dim, std::vector<int64_t>& f) const;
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
  void oriented_maps(const RigidMotion& T, CubeMap& cm) const;
  // b is a cube of Δ_T at cube level (see annotate); the one test of annotation and pruning.
  bool mismatch(const CubeMap& T, const Idx& b) const;
  // Every normal of the set, carried by `image` (normal_image or normal_preimage), is the
  // outward normal of a triangle through an occupied cube of the 3x3x3 block around `centre`.
  bool block_carries(const Idx& centre, int set, const std::vector<int>& image) const;

  // pruning.cpp
  VoxelPruning prune_candidates();
  void candidate_frames(PruneContext& ctx) const;
  void frame_sources(PruneContext& ctx) const;
  void prune_chunk(const PruneContext& ctx, int first, int last, std::vector<uint8_t>& verdict) const;
  uint8_t prune_verdict(const PruneContext& ctx, const RotatedFrames& rot, int m) const;
  // The cube c is an extrusion cube along the feature line.
  bool along(const Idx& c, int line) const {
    const int ci = table_.find(c);
    return ci >= 0 && slip_[ci].kind == CubeKind::Extrusion &&
           std::binary_search(slip_[ci].lines.begin(), slip_[ci].lines.end(), line);
  }

  // tiles.cpp
  template <class Fn>
  void neighbours(int ci, Fn&& f) const {
    const Idx c = unpack(keys_[ci]);
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (int e = -1; e <= 1; ++e) {
          if (!a && !b && !e) continue;
          const int nj = table_.find(Idx{c[0] + a, c[1] + b, c[2] + e});
          if (nj >= 0) f(nj);
        }
  }
  Tiling grow_tiles() const;
  void merge_small_tiles(Tiling& T) const;
  void build_instances(Tiling& T, Decomposition& D) const;
  TileInstance tile_instance(Tile& tl, const Label& lab) const;
  void discrete_classes(const Tiling& T, UnionFind& cuf, Decomposition& D) const;
  void slippable_classes(const Tiling& T, UnionFind& cuf, Decomposition& D) const;
  std::vector<Rational> extrusion_key(const Tile& tl, const TileInstance& inst, Profile& profile) const;
};

}  // namespace microtiles::voxel
