// The exact geometry and motion bookkeeping of `microtiles verify` (analysis/verify.cpp), kept
// apart from the engine's: squared distances, boxes and a grid index, interned motions, and
// the frames and alignments of SPEC §2.3 re-derived on their own.
#pragma once
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "util/cancel.hpp"
#include "geometry/chart.hpp"
#include "microtiles/decompose.hpp"
#include "microtiles/features.hpp"
#include "microtiles/motion.hpp"
#include "microtiles/queries.hpp"
#include "microtiles/render.hpp"
#include "microtiles/scene.hpp"
#include "geometry/point_triangle_distance.hpp"
#include "geometry/polygon_sets.hpp"
#include "util/splitmix64.hpp"


namespace microtiles::verify_detail {

// ---------------------------------------------------------------------------------------------
// Exact distances.

inline Rational dist2_point_segment(const Vec3& x, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a, ax = x - a;
  const Rational L = norm2(ab);
  if (sgn(L) == 0) return norm2(ax);
  const Rational t = dot(ax, ab);
  if (sgn(t) <= 0) return norm2(ax);
  if (t >= L) return norm2(x - b);
  return norm2(ax) - t * t / L;
}

inline Rational dist2_point_triangle(const Vec3& x, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = cross(b - a, c - a);
  const Rational nn = norm2(n);
  // Inside the prism over the triangle (the test on x equals the test on its projection).
  if (sgn(nn) != 0 && sgn(dot(cross(b - a, x - a), n)) >= 0 && sgn(dot(cross(c - b, x - b), n)) >= 0 &&
      sgn(dot(cross(a - c, x - c), n)) >= 0) {
    const Rational h = dot(x - a, n);
    return h * h / nn;
  }
  Rational d = dist2_point_segment(x, a, b);
  Rational e = dist2_point_segment(x, b, c);
  if (e < d) d = e;
  e = dist2_point_segment(x, c, a);
  if (e < d) d = e;
  return d;
}

// A rational u >= sqrt(q) (q >= 0), close to it: for box inflation only.
inline Rational sqrt_upper(const Rational& q) {
  if (auto s = exact_sqrt(q)) return *s;
  Rational u(std::sqrt(q.get_d()));
  Rational step = u / 1000000;
  if (sgn(step) == 0) step = Rational(1, 1000000);
  while (u * u < q) {
    u += step;
    step *= 2;
  }
  return u;
}

struct Box {
  Vec3 lo, hi;
  void add(const Vec3& p) {
    for (int k = 0; k < 3; ++k) {
      if (p[k] < lo[k]) lo[k] = p[k];
      if (p[k] > hi[k]) hi[k] = p[k];
    }
  }
};
inline Box box_of(std::initializer_list<const Vec3*> pts) {
  Box b{**pts.begin(), **pts.begin()};
  for (const Vec3* p : pts) b.add(*p);
  return b;
}
inline bool boxes_meet(const Box& a, const Box& b) {
  for (int k = 0; k < 3; ++k)
    if (a.hi[k] < b.lo[k] || b.hi[k] < a.lo[k]) return false;
  return true;
}
inline Rational box_dist2(const Box& a, const Box& b) {
  Rational s = 0;
  for (int k = 0; k < 3; ++k) {
    if (b.lo[k] > a.hi[k]) {
      const Rational g = b.lo[k] - a.hi[k];
      s += g * g;
    } else if (a.lo[k] > b.hi[k]) {
      const Rational g = a.lo[k] - b.hi[k];
      s += g * g;
    }
  }
  return s;
}

// ---------------------------------------------------------------------------------------------
// A uniform grid over double boxes, rounded outwards from exact ones: a query returns a superset
// of the items whose exact boxes meet the exact query box (floor of the double coordinate is
// monotone), and the exact tests decide.

using DBox = std::array<double, 6>;  // lo x y z, hi x y z
inline double down(const Rational& q) { return std::nextafter(q.get_d(), -std::numeric_limits<double>::infinity()); }
inline double up(const Rational& q) { return std::nextafter(q.get_d(), std::numeric_limits<double>::infinity()); }
inline DBox dbox(const Box& b) {
  return {down(b.lo.x), down(b.lo.y), down(b.lo.z), up(b.hi.x), up(b.hi.y), up(b.hi.z)};
}
inline DBox dbox_around(const Vec3& p, const Rational& rad) {
  return dbox(Box{p - Vec3(rad, rad, rad), p + Vec3(rad, rad, rad)});
}

class Grid {
 public:
  // cell: the preferred cell side (queries are balls of radius r: cells of about r); at most 64
  // cells per axis.
  void build(const std::vector<DBox>& boxes, double cell = 0) {
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (const DBox& b : boxes)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], b[k]);
        hi[k] = std::max(hi[k], b[3 + k]);
      }
    if (boxes.empty()) lo[0] = lo[1] = lo[2] = hi[0] = hi[1] = hi[2] = 0;
    const double ext = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1e-300});
    const double per_axis = cell > 0 ? std::clamp(ext / cell, 1.0, 64.0)
                                     : std::clamp(std::cbrt(double(boxes.size())) * 2, 1.0, 64.0);
    cell_ = ext / per_axis;
    for (int k = 0; k < 3; ++k) {
      lo_[k] = lo[k];
      n_[k] = std::max(1, std::min(64, int((hi[k] - lo[k]) / cell_) + 1));
    }
    cells_.assign(size_t(n_[0]) * n_[1] * n_[2], {});
    for (size_t i = 0; i < boxes.size(); ++i)
      visit(boxes[i], [&](std::vector<int>& c) { c.push_back(int(i)); });
    stamp_.assign(boxes.size(), 0);
  }
  template <class F>
  void query(const DBox& b, F&& f) const {
    if (++cur_ == 0) {
      std::fill(stamp_.begin(), stamp_.end(), 0);
      cur_ = 1;
    }
    const_cast<Grid*>(this)->visit(b, [&](std::vector<int>& c) {
      for (int i : c)
        if (stamp_[size_t(i)] != cur_) {
          stamp_[size_t(i)] = cur_;
          f(i);
        }
    });
  }

 private:
  int index(double v, int k) const {
    const double q = std::floor((v - lo_[k]) / cell_);
    if (!(q >= 0)) return 0;
    return q >= n_[k] ? n_[k] - 1 : int(q);
  }
  template <class F>
  void visit(const DBox& b, F&& f) {
    int a[3], z[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = index(b[k], k);
      z[k] = index(b[3 + k], k);
    }
    for (int i = a[0]; i <= z[0]; ++i)
      for (int j = a[1]; j <= z[1]; ++j)
        for (int k = a[2]; k <= z[2]; ++k) f(cells_[(size_t(i) * n_[1] + j) * n_[2] + k]);
  }
  double lo_[3] = {0, 0, 0}, cell_ = 1;
  int n_[3] = {1, 1, 1};
  std::vector<std::vector<int>> cells_;
  mutable std::vector<unsigned> stamp_;
  mutable unsigned cur_ = 0;
};

// Closed triangle containment in a chart (exact).
inline bool in_triangle(const P2& p, const P2& a, const P2& b, const P2& c) {
  const int s0 = sgn(twice_area(a, b, p)), s1 = sgn(twice_area(b, c, p)), s2 = sgn(twice_area(c, a, p));
  return (s0 >= 0 && s1 >= 0 && s2 >= 0) || (s0 <= 0 && s1 <= 0 && s2 <= 0);
}

inline std::vector<std::string> point_text(const Vec3& p) { return {to_string(p.x), to_string(p.y), to_string(p.z)}; }

// The plane n.x = d with n scaled to the canonical primitive direction (features.hpp's Plane).
inline Plane canonical_plane(const Vec3& n, const Rational& d) {
  const Vec3 c = canonical_direction(n);
  int k = 0;
  while (sgn(n[k]) == 0) ++k;
  return {c, d * (c[k] / n[k])};
}

// Canonical key of a supporting line: (canonical direction, foot of the origin).
inline std::pair<Vec3, Vec3> line_key(const Vec3& p, const Vec3& d) {
  const Vec3 c = canonical_direction(d);
  return {c, p - (dot(p, c) / norm2(c)) * c};
}

// ---------------------------------------------------------------------------------------------
// Motions by value, with ids: the decomposition's transforms first (so equal ids mean equal
// motions), then whatever the checks compute.

class MotionTable {
 public:
  int intern(const RigidMotion& m) {
    auto it = index_.find(m);
    if (it != index_.end()) return it->second;
    const int id = int(motions_.size());
    motions_.push_back(m);
    inverse_.push_back(-1);
    index_.emplace(m, id);
    return id;
  }
  int find(const RigidMotion& m) const {
    auto it = index_.find(m);
    return it == index_.end() ? -1 : it->second;
  }
  int inverse(int id) {
    if (inverse_[size_t(id)] < 0) {
      const int j = intern(motions_[size_t(id)].inverse());
      inverse_[size_t(id)] = j;
      inverse_[size_t(j)] = id;
    }
    return inverse_[size_t(id)];
  }
  const RigidMotion& operator[](int id) const { return motions_[size_t(id)]; }
  int size() const { return int(motions_.size()); }
  // Forgets the motions from id n on (a sample's candidates: the castle tests ~10^4 per sample).
  void truncate(int n) {
    while (size() > n) {
      index_.erase(motions_.back());
      motions_.pop_back();
      inverse_.pop_back();
    }
    for (int& i : inverse_)
      if (i >= n) i = -1;
  }

 private:
  std::deque<RigidMotion> motions_;  // a deque: references stay valid while motions are added
  std::vector<int> inverse_;
  std::unordered_map<RigidMotion, int, RigidMotionHash> index_;
};

// Signed permutation motions (every motion of an axis-parallel scene) in a form whose products
// cost three rational additions: R[i][col[i]] = sign[i]. The classes check multiplies |F_o|²
// motions per instance (the castle's F_o have hundreds).
struct PermMotion {
  bool ok = false;
  std::array<int, 3> col{}, sign{};
  Vec3 t;
};
inline PermMotion perm_form(const RigidMotion& m) {
  PermMotion p;
  if (!m.is_signed_permutation()) return p;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (sgn(m.R[3 * i + j]) != 0) {
        p.col[size_t(i)] = j;
        p.sign[size_t(i)] = sgn(m.R[3 * i + j]);
      }
  p.t = m.t;
  p.ok = true;
  return p;
}
// (a * b)(x) = a(b(x)) for two signed permutation motions.
inline PermMotion perm_product(const PermMotion& a, const PermMotion& b) {
  PermMotion p;
  p.ok = true;
  for (size_t i = 0; i < 3; ++i) {
    const size_t k = size_t(a.col[i]);
    p.col[i] = b.col[k];
    p.sign[i] = a.sign[i] * b.sign[k];
    if (a.sign[i] > 0)
      p.t[int(i)] = b.t[int(k)] + a.t[int(i)];
    else
      p.t[int(i)] = a.t[int(i)] - b.t[int(k)];
  }
  return p;
}
struct PermKeyHash {
  size_t operator()(const PermMotion& p) const {
    uint64_t h = uint64_t(p.col[0] + 3 * p.col[1] + 9 * p.col[2]) * 8 + uint64_t((p.sign[0] > 0) + 2 * (p.sign[1] > 0) + 4 * (p.sign[2] > 0));
    for (int k = 0; k < 3; ++k) h = mix_rational(h, p.t[k]);
    return size_t(h);
  }
};
struct PermKeyEq {
  bool operator()(const PermMotion& a, const PermMotion& b) const { return a.col == b.col && a.sign == b.sign && a.t == b.t; }
};

// ---------------------------------------------------------------------------------------------
// Frames (SPEC §2.3), built here from scratch.

struct Element {
  bool line = false;
  int id = -1;        // feature line, or plane
  int side = 0;       // plane: the outward side under "oriented" (+1/-1), else 0
  Vec3 v;             // line direction, or plane normal (times side when oriented)
  Vec3 p;             // line: a point on it
  bool fixed_sign = false;  // v's sign is part of the element (oriented planes)
};
struct Frame {
  int kind = 0;  // 0: two lines, 1: line and plane, 2: three planes
  std::vector<Element> e;
  Vec3 anchor;
  std::vector<Rational> key;  // exact invariants
};

inline Rational cos2(const Vec3& a, const Vec3& b) {
  const Rational d = dot(a, b);
  return d * d / (norm2(a) * norm2(b));
}

inline std::optional<Frame> frame_ll(const Element& a, const Element& b) {
  if (parallel(a.v, b.v)) return std::nullopt;
  Frame f;
  f.kind = 0;
  f.e = {a, b};
  const Vec3 w = a.p - b.p;
  const Rational A = norm2(a.v), B = dot(a.v, b.v), C = norm2(b.v), D = dot(a.v, w), E = dot(b.v, w);
  const Rational den = A * C - B * B;
  const Rational s = (B * E - C * D) / den, t = (A * E - B * D) / den;
  const Vec3 pa = a.p + s * a.v, pb = b.p + t * b.v;
  f.anchor = Rational(1, 2) * (pa + pb);
  f.key = {0, cos2(a.v, b.v), norm2(pa - pb)};
  return f;
}

inline std::optional<Frame> frame_lp(const Element& l, const Element& pl, const Plane& plane) {
  const Rational nd = dot(plane.n, l.v);
  if (sgn(nd) == 0 || parallel(plane.n, l.v)) return std::nullopt;  // parallel, or no fixed turn
  Frame f;
  f.kind = 1;
  f.e = {l, pl};
  f.anchor = l.p + ((plane.d - dot(plane.n, l.p)) / nd) * l.v;
  f.key = {1, cos2(l.v, pl.v)};
  return f;
}

inline std::optional<Frame> frame_ppp(const Element& a, const Element& b, const Element& c, const Plane& pa,
                               const Plane& pb, const Plane& pc) {
  const Vec3 bc = cross(pb.n, pc.n), ca = cross(pc.n, pa.n), ab = cross(pa.n, pb.n);
  const Rational det = dot(pa.n, bc);
  if (sgn(det) == 0) return std::nullopt;
  Frame f;
  f.kind = 2;
  f.e = {a, b, c};
  f.anchor = (1 / det) * (pa.d * bc + pb.d * ca + pc.d * ab);
  // Pairwise cos², signed when the normals carry their outward side.
  auto inv = [](const Element& x, const Element& y) {
    Rational c2 = cos2(x.v, y.v);
    if (x.fixed_sign && sgn(dot(x.v, y.v)) < 0) c2 = -c2;
    return c2;
  };
  std::vector<Rational> k = {inv(a, b), inv(a, c), inv(b, c)};
  std::sort(k.begin(), k.end());
  f.key = {2, k[0], k[1], k[2]};
  return f;
}

// Every admitted alignment of frame f onto frame g (same kind and invariants): rotations mapping
// each element's vector onto the partner's up to the scale |v|/|v'| and, unless the sign is part
// of the element, its sign. An alignment with an irrational scale has no rational rotation: it is
// counted, not built.
inline void align(const Frame& f, const Frame& g, bool reflections, std::vector<RigidMotion>& out, long long& irrational) {
  static const int kPerm[6][3] = {{0, 1, 2}, {1, 0, 2}, {0, 2, 1}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  const int n = int(f.e.size());
  const int perms = f.kind == 0 ? 2 : (f.kind == 1 ? 1 : 6);
  for (int pi = 0; pi < perms; ++pi) {
    const int* perm = kPerm[pi];
    bool consistent = true;
    for (int i = 0; i < n && consistent; ++i)
      for (int j = i + 1; j < n && consistent; ++j) {
        const Element &a = f.e[i], &b = f.e[j], &a2 = g.e[perm[i]], &b2 = g.e[perm[j]];
        if (a.line != a2.line || b.line != b2.line || cos2(a.v, b.v) != cos2(a2.v, b2.v)) consistent = false;
        else if (a.fixed_sign && b.fixed_sign && sgn(dot(a.v, b.v)) != sgn(dot(a2.v, b2.v))) consistent = false;
      }
    if (!consistent) continue;
    std::vector<Rational> lambda(static_cast<size_t>(n));
    bool rational = true;
    for (int i = 0; i < n && rational; ++i) {
      auto l = exact_sqrt(norm2(f.e[i].v) / norm2(g.e[perm[i]].v));
      if (!l) rational = false;
      else lambda[size_t(i)] = *l;
    }
    if (!rational) {
      ++irrational;
      continue;
    }
    const Element &e0 = f.e[0], &e1 = f.e[1];
    const Element &h0 = g.e[perm[0]], &h1 = g.e[perm[1]];
    for (int s0 : {1, -1}) {
      if (s0 < 0 && e0.fixed_sign) continue;
      for (int s1 : {1, -1}) {
        if (s1 < 0 && e1.fixed_sign) continue;
        const Vec3 a = Rational(s0) * lambda[0] * h0.v, b = Rational(s1) * lambda[1] * h1.v;
        for (bool proper : {true, false}) {
          if (!proper && !reflections) continue;
          auto R = rotation_mapping(e0.v, e1.v, a, b, proper);
          if (!R) continue;
          if (n == 3) {
            const Vec3 rv = R->rotate(f.e[2].v), target = lambda[2] * g.e[perm[2]].v;
            if (!(rv == target || (!f.e[2].fixed_sign && rv == -target))) continue;
          }
          RigidMotion T = *R;
          T.t = g.anchor - T.rotate(f.anchor);
          bool ok = true;
          for (int i = 0; i < n && ok; ++i)
            if (f.e[i].line) {
              const Element& h = g.e[perm[i]];
              ok = parallel(T.apply(f.e[i].p) - h.p, h.v);
            }
          if (ok) out.push_back(std::move(T));
        }
      }
    }
  }
}


}  // namespace microtiles::verify_detail
