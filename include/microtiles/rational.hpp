// Exact rational numbers and 3-vectors: the only number types that take part in geometric
// decisions. Decimal text is parsed straight into rationals ("0.6" is 3/5, never a double).
#pragma once
#include <gmpxx.h>

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace microtiles {

using Rational = mpq_class;

struct Vec3 {
  Rational x, y, z;
  Vec3() : x(0), y(0), z(0) {}
  Vec3(Rational a, Rational b, Rational c) : x(std::move(a)), y(std::move(b)), z(std::move(c)) {}
  const Rational& operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  Rational& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  bool is_zero() const { return sgn(x) == 0 && sgn(y) == 0 && sgn(z) == 0; }
  std::array<double, 3> to_double() const { return {x.get_d(), y.get_d(), z.get_d()}; }
};

inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
inline Vec3 operator*(const Rational& s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
inline Rational dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline Rational norm2(const Vec3& a) { return dot(a, a); }
inline bool operator==(const Vec3& a, const Vec3& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
inline bool operator!=(const Vec3& a, const Vec3& b) { return !(a == b); }
// Lexicographic order, for sorting and exact deduplication.
inline bool operator<(const Vec3& a, const Vec3& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.z < b.z;
}
inline bool parallel(const Vec3& a, const Vec3& b) { return cross(a, b).is_zero(); }

// Limits of the exact parser: the cost of a number must not grow with its exponent or
// digit count. Every finite double written out exactly in decimal (at most 767 significant digits,
// magnitude between 4.9e-324 and 1.8e308) is inside them.
struct RationalLimits {
  // Decimal "d.ddd e±x": significant digits (first to last non-zero mantissa digit); fraction
  // "p/q": digits of p and of q (leading zeros aside).
  std::size_t max_digits = 1000;
  // Decimal: a non-zero value must satisfy 10^-max_exponent <= |x| < 10^(max_exponent + 1).
  long max_exponent = 1000;
};

enum class RationalParse { Ok, Syntax, OutOfRange };

// Parses "12", "-0.25", "1e-3", "3/4", "+.5E2" exactly. Rejects nan, inf, empty, garbage, and
// numbers outside `limits` (status OutOfRange when `status` is given).
std::optional<Rational> parse_rational(std::string_view text, const RationalLimits& limits = {},
                                       RationalParse* status = nullptr);

// What parse_rational refused, for messages: "" when `text` parses within `limits`, else "invalid
// number" or "out of the supported range (at most 1000 significant digits, magnitude 1e-1000 to
// 1e+1000)".
std::string rational_problem(std::string_view text, const RationalLimits& limits = {});

// "p/q" in lowest terms, or "p" when q = 1 (the SPEC §4 interchange form).
std::string to_string(const Rational& q);

// Exact square root of a rational if it is a perfect square of a rational.
std::optional<Rational> exact_sqrt(const Rational& q);

// The same direction scaled to a primitive integer vector whose first non-zero entry is positive.
Vec3 canonical_direction(const Vec3& d);

}  // namespace microtiles
