// Exact geometry of windows and sheets shared by the stages (declared in engine.hpp).
#include "pipeline/engine.hpp"

namespace microtiles::pipeline {

// The convex polygon box(3D) ∩ plane, in chart coordinates (empty vector when empty).
std::vector<P2> box_section(const PlaneChart& ch, const Box3& b, const P2& lo, const P2& hi) {
  std::vector<P2> poly = {{lo.u, lo.v}, {hi.u, lo.v}, {hi.u, hi.v}, {lo.u, hi.v}};
  for (int k = 0; k < 3 && poly.size() >= 3; ++k) {
    Vec3 e;
    e[k] = 1;
    poly = clip_convex(poly, ch.linear(e, -b.lo[k]));
    if (poly.size() >= 3) poly = clip_convex(poly, ch.linear(-e, b.hi[k]));
  }
  if (poly.size() < 3) poly.clear();
  return poly;
}

// A 3D box holding the part of the chart's plane over the chart box b (its corners' box).
Box3 space_box(const PlaneChart& ch, const ChartBox& b) {
  Box3 out = box_of(ch.to3d(b.lo));
  for (int c = 1; c < 4; ++c) out = merge(out, box_of(ch.to3d(P2{(c & 1) ? b.hi.u : b.lo.u, (c & 2) ? b.hi.v : b.lo.v})));
  return out;
}

// The smallest box holding T(b): T(centre) -/+ |R| (half size).
Box3 rigid_image_box(const Box3& b, const RigidMotion& T) {
  const Rational half(1, 2);
  const Vec3 c = T.apply(half * (b.lo + b.hi)), h = half * (b.hi - b.lo);
  Vec3 e;
  for (int k = 0; k < 3; ++k) e[k] = abs(T.R[3 * k]) * h.x + abs(T.R[3 * k + 1]) * h.y + abs(T.R[3 * k + 2]) * h.z;
  return {c - e, c + e};
}

// Triangles on the plane of `ch` in its coordinates.
std::vector<std::array<P2, 3>> in_chart(const PlaneChart& ch, const std::vector<std::array<Vec3, 3>>& tris) {
  std::vector<std::array<P2, 3>> out;
  out.reserve(tris.size());
  for (const auto& t : tris) out.push_back({ch.to2d(t[0]), ch.to2d(t[1]), ch.to2d(t[2])});
  return out;
}

// The convex polygon `poly` cut to the triangle t of orientation o (the sign of its area).
std::vector<P2> clip_to_triangle(std::vector<P2> poly, const std::array<P2, 3>& t, int o) {
  for (int k = 0; k < 3 && poly.size() >= 3; ++k) {
    const P2 &p = t[k], &q = t[(k + 1) % 3];
    const Rational du = q.u - p.u, dv = q.v - p.v;
    Line2 h{-dv, du, dv * p.u - du * p.v};  // > 0 left of p -> q
    if (o < 0) h = {-h.a, -h.b, -h.c};
    poly = clip_convex(poly, h);
  }
  return poly;
}

bool has_area(const std::vector<P2>& poly) { return poly.size() >= 3 && sgn(twice_area(poly)) != 0; }


// Whether the convex polygon `sec`, a union of triangles `a` and a union of triangles `b` (all in
// one chart) share an area: some (triangle of a) ∩ (triangle of b) ∩ sec has one, since a finite
// union has an area only where one of its terms has. Exact and without polygon sets.
bool triangles_overlap_in(const std::vector<P2>& sec, const std::vector<std::array<P2, 3>>& a,
                          const std::vector<std::array<P2, 3>>& b) {
  std::vector<std::vector<P2>> in_sec;
  for (const auto& t : a)
    if (const int o = sgn(twice_area(t[0], t[1], t[2])); o != 0) {
      auto piece = clip_to_triangle(sec, t, o);
      if (has_area(piece)) in_sec.push_back(std::move(piece));
    }
  for (const auto& t : b)
    if (const int o = sgn(twice_area(t[0], t[1], t[2])); o != 0)
      for (const auto& piece : in_sec)
        if (has_area(clip_to_triangle(piece, t, o))) return true;
  return false;
}

// Whether the segment [a, b], cut to the closed box q, lies in the closure of Δ = S Δ T^-1 S,
// given the faces of S and T^-1 S near q per plane and side. On a plane holding the segment, a
// triangle that meets it along a piece of positive length covers that piece from each side where
// it has a vertex; a point y of the segment is in the closure of Δ when, for some plane, side and
// orientation, exactly one of S and T^-1 S covers y from that side. Decided on the elementary
// intervals between all such pieces' ends. Exact, without polygon sets.
bool segment_in_delta(const Vec3& a, const Vec3& b, const Box3& q, ChartFaces& planes) {
  Rational lo = 0, hi = 1;
  const Vec3 d = b - a;
  for (int k = 0; k < 3; ++k)
    if (!keep_nonnegative(a[k] - q.lo[k], d[k], lo, hi) || !keep_nonnegative(q.hi[k] - a[k], -d[k], lo, hi))
      return true;  // the segment misses q
  if (lo == hi) return true;  // it touches q at one point of q's border
  struct Cover {
    int layer;  // 4 (plane, side) + 2 (of T^-1 S) + (right side)
    Rational lo, hi;
  };
  std::vector<Cover> covers;
  std::vector<Rational> ends{lo, hi};
  int plane = 0;
  for (size_t i = 0; i < planes.size(); ++i) {
    const Plane& pl = planes.plane(i);
    if (dot(pl.n, a) != pl.d || dot(pl.n, b) != pl.d) continue;
    const PlaneFaces& pf = planes.at(i);
    const P2 a2 = pf.chart.to2d(a), b2 = pf.chart.to2d(b);
    for (int moved = 0; moved < 2; ++moved)
      for (const auto& t : moved ? pf.moved : pf.mine) {
        Rational tlo = lo, thi = hi;
        if (!range_in_triangle(a2, b2, t, tlo, thi) || tlo == thi) continue;
        for (int right = 0; right < 2; ++right)
          for (const P2& v : t) {
            if (sgn(twice_area(a2, b2, v)) == (right ? -1 : 1)) {
              covers.push_back({4 * plane + 2 * moved + right, tlo, thi});
              break;
            }
          }
        ends.push_back(tlo);
        ends.push_back(thi);
      }
    ++plane;
  }
  std::sort(ends.begin(), ends.end());
  ends.erase(std::unique(ends.begin(), ends.end()), ends.end());
  std::vector<char> covered(4 * plane);
  for (size_t i = 0; i + 1 < ends.size(); ++i) {
    const Rational mid = (ends[i] + ends[i + 1]) / 2;
    std::fill(covered.begin(), covered.end(), 0);
    for (const Cover& c : covers)
      if (c.lo <= mid && mid <= c.hi) covered[c.layer] = 1;
    bool in = false;
    for (int k = 0; k < plane && !in; ++k)
      in = covered[4 * k] != covered[4 * k + 2] || covered[4 * k + 1] != covered[4 * k + 3];
    if (!in) return false;
  }
  return true;
}

// The triangles cut to the convex polygon `sec`, as counterclockwise convex pieces with an area.
// Drops the triangles that a and b have in common (the same three vertices). When the triangles
// of each list are interior-disjoint, A Δ B is unchanged (a common one counts twice); otherwise only
// equal lists are dropped (then A = B).
void drop_common(std::vector<std::array<Vec3, 3>>& a, std::vector<std::array<Vec3, 3>>& b, bool disjoint) {
  auto sorted_keys = [](const std::vector<std::array<Vec3, 3>>& t) {
    std::vector<std::pair<std::array<Vec3, 3>, size_t>> keys;
    for (size_t i = 0; i < t.size(); ++i) {
      keys.emplace_back(t[i], i);
      std::sort(keys.back().first.begin(), keys.back().first.end());
    }
    std::sort(keys.begin(), keys.end());
    return keys;
  };
  const auto ka = sorted_keys(a), kb = sorted_keys(b);
  std::vector<char> drop_a(a.size(), 0), drop_b(b.size(), 0);
  size_t common = 0;
  for (size_t i = 0, j = 0; i < ka.size() && j < kb.size();) {
    if (ka[i].first < kb[j].first) {
      ++i;
    } else if (kb[j].first < ka[i].first) {
      ++j;
    } else {
      drop_a[ka[i++].second] = drop_b[kb[j++].second] = 1;
      ++common;
    }
  }
  if (!disjoint) {
    if (common == a.size() && common == b.size()) a.clear(), b.clear();
    return;
  }
  auto keep = [](std::vector<std::array<Vec3, 3>>& t, const std::vector<char>& drop) {
    size_t n = 0;
    for (size_t i = 0; i < t.size(); ++i)
      if (!drop[i]) t[n++] = std::move(t[i]);
    t.resize(n);
  };
  keep(a, drop_a);
  keep(b, drop_b);
}

std::vector<std::vector<P2>> pieces_in(const std::vector<P2>& sec, const std::vector<std::array<P2, 3>>& tris) {
  std::vector<std::vector<P2>> out;
  for (const auto& t : tris)
    if (const int o = sgn(twice_area(t[0], t[1], t[2])); o != 0) {
      auto piece = clip_to_triangle(sec, t, o);
      if (!has_area(piece)) continue;
      if (sgn(twice_area(piece)) < 0) std::reverse(piece.begin(), piece.end());
      out.push_back(std::move(piece));
    }
  return out;
}

// The chart u-range that points within r of the box b can have: u is the 3D coordinate
// (drop + 1) % 3, so it moves by at most the distance (r <= r_up).
std::shared_ptr<ConicRegion::Interval> u_reach(const PlaneChart& ch, const Box3& b, const Rational& r_up) {
  const int iu = (ch.drop + 1) % 3;
  return rational_interval(b.lo[iu] - r_up, b.hi[iu] + r_up);
}

// Exact u-ranges that share no interior point: the regions behind them cannot meet.
bool u_apart(const ConicRegion::Interval& a, const ConicRegion::Interval& b) {
  return interval_ends_before(a, b) || interval_ends_before(b, a);
}

void append(std::string& key, const Vec3& v) {
  for (int k = 0; k < 3; ++k) {
    key += to_string(v[k]);
    key += ',';
  }
}

// A canonical border list (Engine::local_border) moved by the signed permutation T, in canonical
// form again: T maps the primitive integer normals onto primitive integer vectors, so only the sign
// of each normal needs fixing (no gcd).
std::vector<std::array<Vec3, 4>> moved_border(const RigidMotion& T, const std::vector<std::array<Vec3, 4>>& border) {
  std::vector<std::array<Vec3, 4>> img;
  img.reserve(border.size());
  // S lies left of a border edge seen along its normal n. T carries n to R n and the edge's
  // inward side m = n x (b - a) to R m = det(R) (R n x R(b - a)): an improper T puts S on the
  // right, and so does flipping R n to its canonical sign; either flip reverses the edge.
  const bool improper = sgn(T.det()) < 0;
  for (const auto& e : border) {
    Vec3 c = T.rotate(e[0]);
    const int lead = sgn(c.x) != 0 ? sgn(c.x) : (sgn(c.y) != 0 ? sgn(c.y) : sgn(c.z));
    const bool rev = lead < 0;
    if (rev) c = -c;
    Rational side = rev ? -e[1].y : e[1].y;  // the outward normal side·n goes to side·R n
    Vec3 a = T.apply(e[2]), b = T.apply(e[3]);
    if (rev != improper) std::swap(a, b);
    img.push_back({c, Vec3(dot(c, a), side, 0), a, b});
  }
  std::sort(img.begin(), img.end());
  return img;
}


// Exact text of a near-input, the cache key of its erosion.
std::string near_key(const NearInput& in) {
  std::string k;
  for (const auto& [pl, t] : in.prisms) {
    append(k, pl.n);
    k += to_string(pl.d);
    k += ':';
    for (const Vec3& v : t) append(k, v);
    k += ';';
  }
  k += '|';
  for (const auto& [a, b] : in.segments) {
    append(k, a);
    append(k, b);
    k += ';';
  }
  return k;
}

// A border list moved by -corner (plane offsets included), appended to `out`.
void append_relative(const std::vector<std::array<Vec3, 4>>& border, const Vec3& corner,
                     std::vector<std::array<Vec3, 4>>& out) {
  for (const auto& e : border)
    out.push_back({e[0], Vec3(e[1].x - dot(e[0], corner), e[1].y, 0), e[2] - corner, e[3] - corner});
}

}  // namespace microtiles::pipeline
