// Exact rigid motions x -> R x + t with rational orthogonal R (SPEC §1 "Motions", §3).
#pragma once
#include <array>
#include <cstddef>
#include <optional>
#include <string>

#include "microtiles/rational.hpp"

namespace microtiles {

struct RigidMotion {
  std::array<Rational, 9> R;  // row-major
  Vec3 t;

  static RigidMotion identity();
  Vec3 apply(const Vec3& p) const { return rotate(p) + t; }
  Vec3 rotate(const Vec3& v) const;
  RigidMotion inverse() const;
  bool is_identity() const;
  bool is_orthogonal() const;  // R^T R = I, exactly
  // R has one non-zero entry +-1 per row: T maps axis-parallel boxes onto axis-parallel boxes.
  bool is_signed_permutation() const;
  Rational det() const;
};

// The rotation R with R u0 = a and R u1 = b (u0, u1 independent), proper or improper; nullopt
// when no orthogonal R does that (|a| != |u0|, |b| != |u1| or a.b != u0.u1). t is zero.
std::optional<RigidMotion> rotation_mapping(const Vec3& u0, const Vec3& u1, const Vec3& a,
                                            const Vec3& b, bool proper);

// (a * b)(x) = a(b(x)).
RigidMotion operator*(const RigidMotion& a, const RigidMotion& b);
bool operator==(const RigidMotion& a, const RigidMotion& b);
inline bool operator!=(const RigidMotion& a, const RigidMotion& b) { return !(a == b); }
// A total order (lexicographic on R then t) for exact deduplication.
bool operator<(const RigidMotion& a, const RigidMotion& b);
// "R = [[..], [..], [..]], t = [..]" with exact rationals, for messages and reports.
std::string motion_text(const RigidMotion& m);
// A hash agreeing with == (canonical rationals hash alike), for unordered lookups of motions.
struct RigidMotionHash {
  size_t operator()(const RigidMotion& m) const;
};

}  // namespace microtiles
