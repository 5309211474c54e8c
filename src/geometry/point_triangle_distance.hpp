// Squared distance from a point to a triangle in doubles (Ericson, Real-Time Collision Detection
// 5.1.5). Display and sampling statistics only: no geometric decision uses it.
#pragma once
#include <array>

namespace microtiles {

inline double dist2_point_triangle(const std::array<double, 3>& p, const std::array<double, 3>& a,
                                   const std::array<double, 3>& b, const std::array<double, 3>& c) {
  using D3 = std::array<double, 3>;
  auto sub = [](const D3& x, const D3& y) { return D3{x[0] - y[0], x[1] - y[1], x[2] - y[2]}; };
  auto dot = [](const D3& x, const D3& y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
  const D3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  auto at = [&](double v, double w) {
    const D3 q{a[0] + v * ab[0] + w * ac[0], a[1] + v * ab[1] + w * ac[1], a[2] + v * ab[2] + w * ac[2]};
    const D3 d = sub(p, q);
    return dot(d, d);
  };
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return at(0, 0);
  const D3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return at(1, 0);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return at(d1 / (d1 - d3), 0);
  const D3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return at(0, 1);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return at(0, d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return at(1 - w, w);
  }
  const double den = va + vb + vc;
  if (!(den != 0)) return at(0, 0);  // a degenerate triangle
  return at(vb / den, vc / den);
}

}  // namespace microtiles
