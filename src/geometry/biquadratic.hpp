// Exact numbers x0 + x1 sqrt(alpha) + x2 sqrt(beta) + x3 sqrt(alpha beta) (alpha, beta > 0
// rational): the entries of a rotation that aligns two frames whose length ratios are sqrt(alpha)
// and sqrt(beta). Enough to test an irrational candidate alignment exactly (SPEC §3) without
// CORE: signs are decided on squares of rationals.
#pragma once
#include <array>

#include "microtiles/rational.hpp"

namespace microtiles {

struct BiquadraticField {
  Rational alpha, beta;

  using Number = std::array<Rational, 4>;  // coefficients of 1, sqrt a, sqrt b, sqrt(a b)
  using Vector = std::array<Number, 3>;

  static Number rational(const Rational& x) { return {x, 0, 0, 0}; }
  static Number add(const Number& x, const Number& y) { return {x[0] + y[0], x[1] + y[1], x[2] + y[2], x[3] + y[3]}; }
  static Number sub(const Number& x, const Number& y) { return {x[0] - y[0], x[1] - y[1], x[2] - y[2], x[3] - y[3]}; }
  static Number scale(const Rational& s, const Number& x) { return {s * x[0], s * x[1], s * x[2], s * x[3]}; }
  Number mul(const Number& x, const Number& y) const {
    // sqrt a * sqrt(a b) = a sqrt b, sqrt b * sqrt(a b) = b sqrt a.
    return {x[0] * y[0] + alpha * x[1] * y[1] + beta * x[2] * y[2] + alpha * beta * x[3] * y[3],
            x[0] * y[1] + x[1] * y[0] + beta * (x[2] * y[3] + x[3] * y[2]),
            x[0] * y[2] + x[2] * y[0] + alpha * (x[1] * y[3] + x[3] * y[1]),
            x[0] * y[3] + x[3] * y[0] + x[1] * y[2] + x[2] * y[1]};
  }

  // Sign of p + q sqrt(s), s > 0.
  static int sign2(const Rational& p, const Rational& q, const Rational& s) {
    const int sp = sgn(p), sq = sgn(q);
    if (sq == 0) return sp;
    if (sp == 0 || sp == sq) return sq;
    const Rational d = p * p - q * q * s;  // |p| against |q| sqrt s
    return sgn(d) > 0 ? sp : (sgn(d) < 0 ? sq : 0);
  }
  // Sign of X + Y sqrt(beta) with X = x0 + x1 sqrt a, Y = x2 + x3 sqrt a.
  int sign(const Number& x) const {
    const int sx = sign2(x[0], x[1], alpha), sy = sign2(x[2], x[3], alpha);
    if (sy == 0) return sx;
    if (sx == 0 || sx == sy) return sy;
    // X^2 - beta Y^2, itself in Q(sqrt a).
    const Rational p = x[0] * x[0] + alpha * x[1] * x[1] - beta * (x[2] * x[2] + alpha * x[3] * x[3]);
    const Rational q = 2 * (x[0] * x[1] - beta * x[2] * x[3]);
    const int s = sign2(p, q, alpha);
    return s > 0 ? sx : (s < 0 ? sy : 0);
  }
  int compare(const Number& x, const Number& y) const { return sign(sub(x, y)); }

  static Vector rational(const Vec3& v) { return {rational(v.x), rational(v.y), rational(v.z)}; }
  static Vector sub(const Vector& a, const Vector& b) { return {sub(a[0], b[0]), sub(a[1], b[1]), sub(a[2], b[2])}; }
  static Vector add(const Vector& a, const Vector& b) { return {add(a[0], b[0]), add(a[1], b[1]), add(a[2], b[2])}; }
  Number dot(const Vector& a, const Vector& b) const {
    return add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]));
  }
  Vector cross(const Vector& a, const Vector& b) const {
    return {sub(mul(a[1], b[2]), mul(a[2], b[1])), sub(mul(a[2], b[0]), mul(a[0], b[2])),
            sub(mul(a[0], b[1]), mul(a[1], b[0]))};
  }
  bool is_zero(const Vector& a) const { return sign(a[0]) == 0 && sign(a[1]) == 0 && sign(a[2]) == 0; }
};

}  // namespace microtiles
