#include "microtiles/motion.hpp"

#include "util/splitmix64.hpp"

namespace microtiles {

RigidMotion RigidMotion::identity() {
  RigidMotion m;
  for (int i = 0; i < 9; ++i) m.R[i] = (i % 4 == 0) ? 1 : 0;
  return m;
}

RigidMotion RigidMotion::inverse() const {
  // R orthogonal: R^-1 = R^T, t' = -R^T t.
  RigidMotion m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.R[3 * i + j] = R[3 * j + i];
  m.t = -m.rotate(t);
  return m;
}

namespace {
// e += r x with zero and unit factors skipped: most motions of architectural scenes are signed
// permutations, and a GMP product costs an allocation even for 0 and 1.
void add_product(Rational& e, const Rational& r, const Rational& x) {
  if (sgn(r) == 0 || sgn(x) == 0) return;
  if (r == 1)
    e += x;
  else if (r == -1)
    e -= x;
  else
    e += r * x;
}
}  // namespace

Vec3 RigidMotion::rotate(const Vec3& v) const {
  Vec3 out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) add_product(out[i], R[3 * i + j], v[j]);
  return out;
}

bool RigidMotion::is_identity() const { return *this == identity(); }

bool RigidMotion::is_signed_permutation() const {
  for (int i = 0; i < 3; ++i) {
    int nz = 0;
    for (int j = 0; j < 3; ++j) {
      const Rational& x = R[3 * i + j];
      if (sgn(x) == 0) continue;
      if (x != 1 && x != -1) return false;
      ++nz;
    }
    if (nz != 1) return false;
  }
  return true;
}

bool RigidMotion::is_orthogonal() const {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Rational s = R[i] * R[j] + R[3 + i] * R[3 + j] + R[6 + i] * R[6 + j];
      if (s != (i == j ? 1 : 0)) return false;
    }
  return true;
}

Rational RigidMotion::det() const {
  return R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
         R[2] * (R[3] * R[7] - R[4] * R[6]);
}

std::optional<RigidMotion> rotation_mapping(const Vec3& u0, const Vec3& u1, const Vec3& a,
                                            const Vec3& b, bool proper) {
  if (norm2(a) != norm2(u0) || norm2(b) != norm2(u1) || dot(a, b) != dot(u0, u1)) return std::nullopt;
  // Equal Gram matrices, so R = [a b c] [u0 u1 w]^-1 is orthogonal; the inverse of [u0 u1 w] is
  // the transposed cofactor rows divided by det = |w|^2.
  Vec3 c = cross(a, b);
  if (!proper) c = -c;
  Vec3 w = cross(u0, u1);
  Vec3 r0 = cross(u1, w), r1 = cross(w, u0);
  Rational det = norm2(w);
  RigidMotion m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.R[3 * i + j] = (a[i] * r0[j] + b[i] * r1[j] + c[i] * w[j]) / det;
  return m;
}

RigidMotion operator*(const RigidMotion& a, const RigidMotion& b) {
  RigidMotion m;  // zero entries
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) add_product(m.R[3 * i + j], a.R[3 * i + k], b.R[3 * k + j]);
  m.t = a.rotate(b.t) + a.t;
  return m;
}

bool operator==(const RigidMotion& a, const RigidMotion& b) {
  return a.R == b.R && a.t == b.t;
}

size_t RigidMotionHash::operator()(const RigidMotion& m) const {
  uint64_t h = 0;
  for (const Rational& q : m.R) h = mix_rational(h, q);
  for (int k = 0; k < 3; ++k) h = mix_rational(h, m.t[k]);
  return static_cast<size_t>(h);
}

bool operator<(const RigidMotion& a, const RigidMotion& b) {
  for (int i = 0; i < 9; ++i)
    if (a.R[i] != b.R[i]) return a.R[i] < b.R[i];
  return a.t < b.t;
}

std::string motion_text(const RigidMotion& m) {
  std::string s = "R = [";
  for (int r = 0; r < 3; ++r) {
    s += r ? ", [" : "[";
    for (int c = 0; c < 3; ++c) s += (c ? ", " : "") + to_string(m.R[3 * r + c]);
    s += "]";
  }
  return s + "], t = [" + to_string(m.t.x) + ", " + to_string(m.t.y) + ", " + to_string(m.t.z) + "]";
}

}  // namespace microtiles
