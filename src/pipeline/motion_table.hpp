// The candidate motions as a multiplication table (SPEC §2.3, §2.5): which candidate is the
// product a b or a b^-1 of two candidates (-1 when none is). Carrying a cell composes |L|^2 pairs
// and F_o's closure asks for millions of products, so they are looked up, not multiplied:
// - rotations are interned (rotation_id), with tables of R_a R_b and R_a R_b^T when there are at
//   most 256 distinct ones;
// - translations then meet in an exact hash (rotation, t), or, when every t lies on a lattice
//   Z^3 / D with |D t| < 2^62 and every rotation is N / q with q < 2^40 (decimal input gives
//   both), in 128-bit integers: D t' computed exactly, a t' off the lattice is no candidate's;
// - with more rotations, whole motions are multiplied and found in a hash of all candidates.
// Immutable after construction: safe to share between threads.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "microtiles/motion.hpp"
#include "util/splitmix64.hpp"

namespace microtiles {

// The integer forms of the lattice routes (MotionTable, and the candidates' translations):
// R = N / q with q the least common denominator of R's entries, below 2^40 (|N_k| <= q) ...
struct IntegerRotation {
  std::array<int64_t, 9> N;
  int64_t q;
};
std::optional<IntegerRotation> integer_rotation(const std::array<Rational, 9>& R);
// ... and points p_i as D p_i, int64 vectors, D the least common denominator of all their
// coordinates; nullopt unless D and every D p_i fit in 62 bits.
struct IntegerLattice {
  mpz_class D;
  std::vector<std::array<int64_t, 3>> scaled;
};
std::optional<IntegerLattice> integer_lattice(const std::vector<const Vec3*>& points);
// A motion on those routes: a rotation id and its translation as a 128-bit lattice vector, with a
// hash that needs no GMP.
struct LatticeMotionKey {
  int rotation;
  std::array<__int128, 3> t;
  bool operator==(const LatticeMotionKey& o) const { return rotation == o.rotation && t == o.t; }
};
struct LatticeMotionKeyHash {
  size_t operator()(const LatticeMotionKey& k) const {
    uint64_t h = splitmix64(static_cast<uint64_t>(k.rotation));
    for (const __int128 c : k.t) h = splitmix64(h ^ static_cast<uint64_t>(c) ^ splitmix64(static_cast<uint64_t>(c >> 64)));
    return static_cast<size_t>(h);
  }
};
// Distinct LatticeMotionKeys numbered in the order they come: open addressing over 8-byte slots
// (an id and 32 bits of the hash), the keys themselves in one array, so a lookup touches a slot
// and, on a tag match, its key (the candidates' alignments and the compact form's products are
// tens of millions on 64 copies of a part, most of them repeats).
class LatticeMotionIndex {
 public:
  // k's number, and whether k is new.
  std::pair<int, bool> insert(const LatticeMotionKey& k) {
    if (2 * (keys_.size() + 1) > slots_.size()) grow();
    const size_t hash = LatticeMotionKeyHash{}(k);
    const uint32_t tag = static_cast<uint32_t>(hash >> 32);
    size_t h = hash & mask_;
    for (; slots_[h].id >= 0; h = (h + 1) & mask_)
      if (slots_[h].tag == tag && keys_[size_t(slots_[h].id)] == k) return {slots_[h].id, false};
    slots_[h] = {static_cast<int>(keys_.size()), tag};
    keys_.push_back(k);
    return {slots_[h].id, true};
  }
  const std::vector<LatticeMotionKey>& keys() const { return keys_; }
  // The keys, the index emptied (its memory freed first).
  std::vector<LatticeMotionKey> release_keys() {
    std::vector<Slot>().swap(slots_);
    mask_ = 0;
    return std::move(keys_);
  }

 private:
  struct Slot {
    int id = -1;  // into keys_; -1: empty
    uint32_t tag = 0;
  };
  void grow() {
    slots_.assign(std::max<size_t>(1024, 2 * slots_.size()), Slot{});
    mask_ = slots_.size() - 1;
    for (size_t id = 0; id < keys_.size(); ++id) {
      const size_t hash = LatticeMotionKeyHash{}(keys_[id]);
      size_t h = hash & mask_;
      while (slots_[h].id >= 0) h = (h + 1) & mask_;
      slots_[h] = {static_cast<int>(id), static_cast<uint32_t>(hash >> 32)};
    }
  }
  std::vector<Slot> slots_;
  size_t mask_ = 0;
  std::vector<LatticeMotionKey> keys_;
};

// A 128-bit integer of those routes back in GMP.
inline mpz_class int128_to_mpz(__int128 x) {
  const bool negative = x < 0;
  const unsigned __int128 u = negative ? -static_cast<unsigned __int128>(x) : static_cast<unsigned __int128>(x);
  mpz_class z(static_cast<unsigned long>(u >> 64));
  z <<= 64;
  z += mpz_class(static_cast<unsigned long>(u & ~0UL));
  return negative ? mpz_class(-z) : z;
}

class MotionTable {
 public:
  // `motions` (sorted by rotation, the identity first, as generate_candidates returns them) must
  // outlive the table. `integer_products` allows the lattice route (a test switch: off compares
  // it with the exact hash).
  MotionTable(const std::vector<RigidMotion>& motions, bool integer_products);

  int rotation_id(int m) const { return rotation_id_[m]; }  // index among the distinct rotations
  int rotation_count() const { return static_cast<int>(rotations_.size()); }
  int product(int a, int b) const;        // motions[a] * motions[b]
  int times_inverse(int a, int b) const;  // motions[a] * motions[b]^-1
  // times_inverse(a, b) for every a in `as` (in order), with R t_b computed once per rotation.
  std::vector<int> each_times_inverse(const std::vector<int>& as, int b) const;

 private:
  void intern_rotations();
  void intern_lattice(bool integer_products);
  int motion_with(int rotation, const Vec3& t) const;
  // The motion with rotation r and D t = (q x + N y) / q for the rotation (N, q) of `by`.
  int lattice_motion(int r, int by, const std::array<int64_t, 3>& x, const std::array<__int128, 3>& Ny) const;
  std::array<__int128, 3> lattice_rotate(int rotation, const std::array<int64_t, 3>& y, int sign) const;

  const std::vector<RigidMotion>& motions_;
  std::vector<int> rotation_id_;        // per motion
  std::vector<RigidMotion> rotations_;  // the distinct rotations (t = 0)
  std::vector<int> rotation_product_, rotation_times_transpose_;  // [a * n + b]: R_a R_b, R_a R_b^T
  struct ByRotation {
    int rotation;
    const Vec3* t;
    bool operator==(const ByRotation& o) const { return rotation == o.rotation && *t == *o.t; }
  };
  struct ByRotationHash {
    size_t operator()(const ByRotation& k) const;
  };
  std::unordered_map<ByRotation, int, ByRotationHash> motion_by_rotation_;
  std::unordered_map<RigidMotion, int, RigidMotionHash> motion_index_;  // only without rotation tables
  // The lattice route: per motion D t, per rotation N = q R and q; (rotation, D t) -> motion by
  // open addressing with the keys in the slots, one cache line per lookup.
  std::vector<std::array<int64_t, 3>> lattice_t_;  // empty: no lattice
  std::vector<std::array<int64_t, 9>> rotation_num_;
  std::vector<int64_t> rotation_den_;
  struct LatticeIndex {
    struct Slot {
      int rotation = -1, motion = -1;
      std::array<int64_t, 3> t{};
    };
    std::vector<Slot> slots;
    size_t mask = 0;
    void insert(int rotation, const std::array<int64_t, 3>& t, int motion);  // the first motion of a key is kept
    int find(int rotation, const std::array<int64_t, 3>& t) const;
  } motion_by_lattice_;
};

}  // namespace microtiles
