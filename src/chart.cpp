#include "chart.hpp"

namespace microtiles {

PlaneChart::PlaneChart(const Plane& p) : plane(p) {
  drop = 0;
  for (int k = 1; k < 3; ++k)
    if (abs(p.n[k]) > abs(p.n[drop])) drop = k;
  int iu = (drop + 1) % 3, iv = (drop + 2) % 3;
  // n[iu] u + n[iv] v + n[drop] z = d  =>  z = (d - n[iu] u - n[iv] v) / n[drop].
  o = Vec3();
  o[drop] = p.d / p.n[drop];
  ea = Vec3();
  ea[iu] = 1;
  ea[drop] = -p.n[iu] / p.n[drop];
  eb = Vec3();
  eb[iv] = 1;
  eb[drop] = -p.n[iv] / p.n[drop];
}

P2 PlaneChart::to2d(const Vec3& x) const {
  int iu = (drop + 1) % 3, iv = (drop + 2) % 3;
  return {x[iu], x[iv]};
}

P2 PlaneChart::project(const Vec3& x) const {
  Rational s = (plane.d - dot(plane.n, x)) / norm2(plane.n);
  return to2d(x + s * plane.n);
}

Line2 PlaneChart::linear(const Vec3& g, const Rational& k) const {
  return {dot(g, ea), dot(g, eb), dot(g, o) + k};
}

Conic2 sphere_section(const PlaneChart& ch, const Vec3& c, const Rational& rr) {
  Vec3 w = ch.o - c;
  return {norm2(ch.ea), norm2(ch.eb), 2 * dot(ch.ea, ch.eb), 2 * dot(ch.ea, w), 2 * dot(ch.eb, w),
          norm2(w) - rr};
}

Conic2 cylinder_section(const PlaneChart& ch, const Vec3& p, const Vec3& d, const Rational& rr) {
  Conic2 c = sphere_section(ch, p, rr);
  // subtract ((X - p) . d)^2 / |d|^2 with (X - p) . d = k0 + k1 u + k2 v.
  Rational dd = norm2(d);
  Rational k0 = dot(ch.o - p, d), k1 = dot(ch.ea, d), k2 = dot(ch.eb, d);
  c.r -= k1 * k1 / dd;
  c.s -= k2 * k2 / dd;
  c.t -= 2 * k1 * k2 / dd;
  c.p -= 2 * k0 * k1 / dd;
  c.q -= 2 * k0 * k2 / dd;
  c.w -= k0 * k0 / dd;
  return c;
}

}  // namespace microtiles
