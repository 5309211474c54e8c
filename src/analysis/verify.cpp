// microtiles verify: an independent, pointwise and exact check of a decomposition (see verify.hpp).
//
// Route. Points x are sampled on tiles.ply (area-weighted, barycentric denominators 2^16), moved
// exactly onto the supporting plane of S they belong to, and kept when they lie in a face of S and
// farther than the margin from every tiles.ply triangle of another instance. At each x, SPEC §1 is
// re-derived from the faces and feature edges of S within r (squared distances, exact):
//   kind          the slippage definitions of §1, read off those faces and edges;
//   soundness     x ∈ P_T ⟺ dist(x, Δ_T) ≥ r: for every plane π with faces within r of x or Tx,
//                 Reg(π) and T⁻¹Reg(Tπ) (only 2D coincidence agrees; under "oriented" per outward
//                 side, normals carried by R) agree on the disc B(x, r) ∩ π, decided by comparing
//                 their directed borders there (agree_on_disc); --cross-check also decides it the
//                 brief's way, D = Reg(π) \ T⁻¹Reg(Tπ) as polygon sets and dist(x, D)² ≥ r², on both
//                 sides (x with T, Tx with T⁻¹), and stops if the two routes ever disagree;
//   completeness  one frame at x (§2.3: two lines, a line and a plane, three planes) aligned in
//                 every admitted way with every congruent frame of S; the rational alignments
//                 that pass the soundness test must be exactly the claimed F_o;
//   classes       Tx located in tiles.ply: its instance J is in x's class and F_o(J) = F_o(I) T⁻¹;
//   partition     areas add up (doubles, display) and every tiles.ply triangle lies on S.
// Nothing here comes from the engine's regions, erosion, overlay, carrying or candidates: only the
// readers (Scene, read_decomposition, the tiles.ply reader of render.cpp), extract_features, the
// exact number and motion types and RatPolygonSet / PlaneChart as generic exact 2D geometry.
// Doubles are used for display, for area sums, for choosing which triangle to sample and which
// plane a tiles.ply triangle lies on, and in a grid index whose boxes are rounded outwards (it
// only narrows what the exact tests look at, it never decides).
#include "microtiles/verify.hpp"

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

namespace microtiles {

namespace {

// ---------------------------------------------------------------------------------------------
// Exact distances.

Rational dist2_point_segment(const Vec3& x, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a, ax = x - a;
  const Rational L = norm2(ab);
  if (sgn(L) == 0) return norm2(ax);
  const Rational t = dot(ax, ab);
  if (sgn(t) <= 0) return norm2(ax);
  if (t >= L) return norm2(x - b);
  return norm2(ax) - t * t / L;
}

Rational dist2_point_triangle(const Vec3& x, const Vec3& a, const Vec3& b, const Vec3& c) {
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
Rational sqrt_upper(const Rational& q) {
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
Box box_of(std::initializer_list<const Vec3*> pts) {
  Box b{**pts.begin(), **pts.begin()};
  for (const Vec3* p : pts) b.add(*p);
  return b;
}
bool boxes_meet(const Box& a, const Box& b) {
  for (int k = 0; k < 3; ++k)
    if (a.hi[k] < b.lo[k] || b.hi[k] < a.lo[k]) return false;
  return true;
}
Rational box_dist2(const Box& a, const Box& b) {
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
double down(const Rational& q) { return std::nextafter(q.get_d(), -std::numeric_limits<double>::infinity()); }
double up(const Rational& q) { return std::nextafter(q.get_d(), std::numeric_limits<double>::infinity()); }
DBox dbox(const Box& b) {
  return {down(b.lo.x), down(b.lo.y), down(b.lo.z), up(b.hi.x), up(b.hi.y), up(b.hi.z)};
}
DBox dbox_around(const Vec3& p, const Rational& rad) {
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
bool in_triangle(const P2& p, const P2& a, const P2& b, const P2& c) {
  const int s0 = sgn(twice_area(a, b, p)), s1 = sgn(twice_area(b, c, p)), s2 = sgn(twice_area(c, a, p));
  return (s0 >= 0 && s1 >= 0 && s2 >= 0) || (s0 <= 0 && s1 <= 0 && s2 <= 0);
}

std::vector<std::string> point_text(const Vec3& p) { return {to_string(p.x), to_string(p.y), to_string(p.z)}; }

// The plane n.x = d with n scaled to the canonical primitive direction (features.hpp's Plane).
Plane canonical_plane(const Vec3& n, const Rational& d) {
  const Vec3 c = canonical_direction(n);
  int k = 0;
  while (sgn(n[k]) == 0) ++k;
  return {c, d * (c[k] / n[k])};
}

// Canonical key of a supporting line: (canonical direction, foot of the origin).
std::pair<Vec3, Vec3> line_key(const Vec3& p, const Vec3& d) {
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
PermMotion perm_form(const RigidMotion& m) {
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
PermMotion perm_product(const PermMotion& a, const PermMotion& b) {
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

Rational cos2(const Vec3& a, const Vec3& b) {
  const Rational d = dot(a, b);
  return d * d / (norm2(a) * norm2(b));
}

std::optional<Frame> frame_ll(const Element& a, const Element& b) {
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

std::optional<Frame> frame_lp(const Element& l, const Element& pl, const Plane& plane) {
  const Rational nd = dot(plane.n, l.v);
  if (sgn(nd) == 0 || parallel(plane.n, l.v)) return std::nullopt;  // parallel, or no fixed turn
  Frame f;
  f.kind = 1;
  f.e = {l, pl};
  f.anchor = l.p + ((plane.d - dot(plane.n, l.p)) / nd) * l.v;
  f.key = {1, cos2(l.v, pl.v)};
  return f;
}

std::optional<Frame> frame_ppp(const Element& a, const Element& b, const Element& c, const Plane& pa,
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
void align(const Frame& f, const Frame& g, bool reflections, std::vector<RigidMotion>& out, long long& irrational) {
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

// ---------------------------------------------------------------------------------------------
// The checker.

struct NearSet {
  std::vector<int> faces, edges;  // within r (squared distance < r²)
};

// The faces of one plane (and outward side under "oriented") near a point.
struct PlaneGroup {
  int plane = -1, side = 0;
  std::vector<int> faces;
};

// D = Reg(π) \ T⁻¹Reg(Tπ) near a point, in π's chart and in 3D.
struct DiffSet {
  bool empty = true;
  std::vector<std::vector<P2>> loops;
  std::vector<std::pair<Vec3, Vec3>> edges;
};

struct Failure {
  VerifyFailure f;
  Vec3 x;
  int instance = -1;
};

class Verifier {
 public:
  // Takes d's motions into its own table (the castle has 136,345).
  Verifier(const Scene& scene, Decomposition& d, const TriangleSoup& soup, const Rational& margin2,
           bool cross_check, VerifyReport& report)
      : scene_(scene), V_(scene.vertices()), T_(scene.triangles()), d_(d), soup_(soup), report_(report) {
    cross_check_ = cross_check;
    r2_ = d.options.r2;
    r_up_ = sqrt_upper(r2_);
    margin2_ = margin2;
    margin_up_ = sqrt_upper(margin2);
    oriented_ = d.options.oriented;
    reflections_ = d.options.reflections;
    F_ = extract_features(scene);
    if (oriented_ && !F_.consistently_oriented)
      throw InputError("the decomposition is \"oriented\" but the mesh is not consistently oriented");
    prepare_scene();
    prepare_tiles();
    for (const RigidMotion& m : d.motions) claimed_id_.push_back(motions_.intern(m));
    std::vector<RigidMotion>().swap(d.motions);
    for (int id = 0; id < motions_.size(); ++id) {
      perm_.push_back(perm_form(motions_[id]));
      if (perm_.back().ok) perm_index_.emplace(perm_.back(), id);
    }
  }

  void run(long long n_samples, uint64_t seed);
  void partition();
  // Worst first: partition problems, then by distance to another instance (a disagreement far
  // from every tile border is no discretisation effect); distances are display doubles.
  void rank_failures() {
    for (size_t k = 0; k < failures_.size() && k < 10000; ++k)
      if (failures_[k].f.sample >= 0)
        failures_[k].f.other_instance_distance = other_instance_distance(failures_[k].x, failures_[k].instance);
    std::stable_sort(failures_.begin(), failures_.end(), [](const Failure& a, const Failure& b) {
      const bool pa = a.f.sample < 0, pb = b.f.sample < 0;
      if (pa != pb) return pa;
      return a.f.other_instance_distance > b.f.other_instance_distance;
    });
  }
  std::vector<Failure>& failures() { return failures_; }

 private:
  // ---- scene
  void prepare_scene() {
    const int nf = int(T_.size());
    for (size_t i = 0; i < F_.planes.size(); ++i) {
      plane_index_.emplace(F_.planes[i], int(i));
      charts_.emplace_back(F_.planes[i]);
    }
    std::vector<DBox> fb;
    for (int f = 0; f < nf; ++f) {
      face_box_.push_back(box_of({&V_[T_[f][0]], &V_[T_[f][1]], &V_[T_[f][2]]}));
      fb.push_back(dbox(face_box_.back()));
    }
    face_grid_.build(fb, r_up_.get_d());
    std::vector<DBox> eb;
    for (const FeatureEdge& e : F_.edges) {
      edge_box_.push_back(box_of({&V_[e.a], &V_[e.b]}));
      eb.push_back(dbox(edge_box_.back()));
    }
    edge_grid_.build(eb, r_up_.get_d());
    for (const FeatureLine& l : F_.lines) line_keys_.insert(line_key(l.p, l.dir));
    // Where a feature line ends or its adjacent faces change (SPEC §1, extrusion): its two ends and
    // every vertex between consecutive edges with different (plane [, side], in-face direction) sets.
    events_.resize(F_.lines.size());
    for (size_t l = 0; l < F_.lines.size(); ++l) {
      const FeatureLine& L = F_.lines[l];
      auto& ev = events_[l];
      ev = {L.p, L.q};
      struct Span {
        Rational lo, hi;
        Vec3 plo, phi;
        std::set<std::pair<int, Vec3>> adjacent;
      };
      std::vector<Span> spans;
      for (int e : L.edges) {
        const FeatureEdge& E = F_.edges[size_t(e)];
        Span s;
        s.plo = V_[E.a];
        s.phi = V_[E.b];
        s.lo = dot(s.plo, L.dir);
        s.hi = dot(s.phi, L.dir);
        if (s.hi < s.lo) {
          std::swap(s.lo, s.hi);
          std::swap(s.plo, s.phi);
        }
        for (int f : E.faces)
          s.adjacent.insert({oriented_ ? 2 * F_.face_plane[f] + (F_.face_side[f] > 0) : F_.face_plane[f],
                             in_face_direction(scene_, E, f)});
        spans.push_back(std::move(s));
      }
      std::sort(spans.begin(), spans.end(), [](const Span& a, const Span& b) { return a.lo < b.lo; });
      for (size_t k = 1; k < spans.size(); ++k) {
        if (spans[k].lo != spans[k - 1].hi) {  // a gap or an overlap: both places are events
          ev.push_back(spans[k - 1].phi);
          ev.push_back(spans[k].plo);
        } else if (spans[k].adjacent != spans[k - 1].adjacent) {
          ev.push_back(spans[k].plo);
        }
      }
    }
    double area = 0;
    for (int f = 0; f < nf; ++f)
      area += std::sqrt(norm2(cross(V_[T_[f][1]] - V_[T_[f][0]], V_[T_[f][2]] - V_[T_[f][0]])).get_d()) / 2;
    report_.area_scene = area;
  }

  NearSet near(const Vec3& y) const {
    NearSet s;
    const DBox q = dbox_around(y, r_up_);
    const Box ball{y - Vec3(r_up_, r_up_, r_up_), y + Vec3(r_up_, r_up_, r_up_)};
    face_grid_.query(q, [&](int f) {
      if (!boxes_meet(ball, face_box_[size_t(f)])) return;
      const Plane& P = F_.planes[size_t(F_.face_plane[f])];
      const Rational h = dot(P.n, y) - P.d;
      if (h * h >= r2_ * norm2(P.n)) return;  // the plane alone is too far
      if (dist2_point_triangle(y, V_[T_[f][0]], V_[T_[f][1]], V_[T_[f][2]]) < r2_) s.faces.push_back(f);
    });
    edge_grid_.query(q, [&](int e) {
      if (!boxes_meet(ball, edge_box_[size_t(e)])) return;
      if (dist2_point_segment(y, V_[F_.edges[size_t(e)].a], V_[F_.edges[size_t(e)].b]) < r2_) s.edges.push_back(e);
    });
    std::sort(s.faces.begin(), s.faces.end());
    std::sort(s.edges.begin(), s.edges.end());
    return s;
  }

  int side_key(int f) const { return oriented_ ? F_.face_side[f] : 0; }

  std::vector<PlaneGroup> groups(const std::vector<int>& faces) const {
    std::map<std::pair<int, int>, std::vector<int>> g;
    for (int f : faces) g[{F_.face_plane[f], side_key(f)}].push_back(f);
    std::vector<PlaneGroup> out;
    for (auto& [k, v] : g) out.push_back({k.first, k.second, std::move(v)});
    return out;
  }

  // The face of plane `pl` whose closed triangle holds y (y on the plane), -1 if none.
  int face_at(const Vec3& y, int pl) const {
    const P2 u = charts_[size_t(pl)].to2d(y);
    int found = -1;
    face_grid_.query(dbox_around(y, 0), [&](int f) {
      if (found >= 0 || F_.face_plane[f] != pl) return;
      const PlaneChart& ch = charts_[size_t(pl)];
      if (in_triangle(u, ch.to2d(V_[T_[f][0]]), ch.to2d(V_[T_[f][1]]), ch.to2d(V_[T_[f][2]]))) found = f;
    });
    return found;
  }
  // A face of S holding y, on any plane through y.
  bool on_surface(const Vec3& y) const {
    bool found = false;
    face_grid_.query(dbox_around(y, 0), [&](int f) {
      if (found) return;
      const Plane& pl = F_.planes[size_t(F_.face_plane[f])];
      if (dot(pl.n, y) != pl.d) return;
      const PlaneChart& ch = charts_[size_t(F_.face_plane[f])];
      found = in_triangle(ch.to2d(y), ch.to2d(V_[T_[f][0]]), ch.to2d(V_[T_[f][1]]), ch.to2d(V_[T_[f][2]]));
    });
    return found;
  }

  // T(plane) as an index of S's planes (-1: not a plane of S), memoised per (motion, plane).
  int image_plane(int m, int pl) {
    if (int(image_plane_.size()) <= m) image_plane_.resize(size_t(m) + 1);
    std::vector<int>& row = image_plane_[size_t(m)];
    if (row.empty()) row.assign(F_.planes.size(), -2);
    if (row[size_t(pl)] != -2) return row[size_t(pl)];
    const RigidMotion& T = motions_[m];
    const Plane& p = F_.planes[size_t(pl)];
    const Vec3 n = T.rotate(p.n);
    auto f = plane_index_.find(canonical_plane(n, p.d + dot(n, T.t)));
    const int j = f == plane_index_.end() ? -1 : f->second;
    image_plane_[size_t(m)][size_t(pl)] = j;
    return j;
  }

  // ---- tiles.ply
  void prepare_tiles() {
    const size_t nt = soup_.triangles.size();
    std::vector<Vec3> tv;
    tv.reserve(soup_.vertices.size());
    for (const auto& v : soup_.vertices) tv.emplace_back(Rational(v[0]), Rational(v[1]), Rational(v[2]));
    // Unit normals and offsets of S's planes, to pick each tiles.ply triangle's plane (doubles
    // choose, the exact projection and containment tests then decide).
    struct DPlane {
      double n[3], d;
    };
    std::vector<DPlane> dp;
    for (const Plane& p : F_.planes) {
      const double nx = p.n.x.get_d(), ny = p.n.y.get_d(), nz = p.n.z.get_d();
      const double l = std::sqrt(nx * nx + ny * ny + nz * nz);
      dp.push_back({{nx / l, ny / l, nz / l}, p.d.get_d() / l});
    }
    std::vector<DBox> boxes;
    tile_.resize(nt);
    double area = 0;
    for (size_t t = 0; t < nt; ++t) {
      const auto& tri = soup_.triangles[t];
      Tile& T = tile_[t];
      T.instance = soup_.instance[t];
      for (int k = 0; k < 3; ++k) T.v[size_t(k)] = tv[size_t(tri[size_t(k)])];
      const auto &a = soup_.vertices[size_t(tri[0])], &b = soup_.vertices[size_t(tri[1])], &c = soup_.vertices[size_t(tri[2])];
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
      const double nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      T.area = nl / 2;
      area += T.area;
      double best = 1e300;
      for (size_t p = 0; p < dp.size(); ++p) {
        double dev = 0;
        for (const auto* q : {&a, &b, &c})
          dev = std::max(dev, std::abs(dp[p].n[0] * (*q)[0] + dp[p].n[1] * (*q)[1] + dp[p].n[2] * (*q)[2] - dp[p].d));
        if (nl > 0) {
          const double cosang = std::abs(dp[p].n[0] * n[0] + dp[p].n[1] * n[1] + dp[p].n[2] * n[2]) / nl;
          dev += (1 - cosang) * std::sqrt(nl);
        }
        if (dev < best) {
          best = dev;
          T.plane = int(p);
        }
      }
      const PlaneChart& ch = charts_[size_t(T.plane)];
      for (int k = 0; k < 3; ++k) T.uv[size_t(k)] = ch.to2d(T.v[size_t(k)]);
      T.degenerate = sgn(twice_area(T.uv[0], T.uv[1], T.uv[2])) == 0;
      boxes.push_back(dbox(box_of({&T.v[0], &T.v[1], &T.v[2]})));
    }
    tile_grid_.build(boxes, r_up_.get_d());
    report_.area_tiles = area;
    double ia = 0;
    for (const TileInstance& i : d_.instances) ia += i.area;
    report_.area_instances = ia;
  }

  // The instance of the tiles.ply triangles holding y (on plane pl, in its chart): >= 0, -1 none,
  // -2 several instances.
  int locate_instance(const Vec3& y, int pl) const {
    const P2 u = charts_[size_t(pl)].to2d(y);
    int found = -1;
    tile_grid_.query(dbox_around(y, 0), [&](int t) {
      const Tile& T = tile_[size_t(t)];
      if (T.plane != pl || T.degenerate || found == -2 || T.instance == found) return;
      if (in_triangle(u, T.uv[0], T.uv[1], T.uv[2])) found = found == -1 ? T.instance : -2;
    });
    return found;
  }

  // Every tiles.ply triangle of an instance other than `inst` is farther than the margin from y
  // (squared distances, exact).
  bool farther_than_margin(const Vec3& y, int inst) const {
    bool far = true;
    tile_grid_.query(dbox_around(y, margin_up_), [&](int t) {
      const Tile& T = tile_[size_t(t)];
      if (!far || T.instance == inst) return;
      if (dist2_point_triangle(y, T.v[0], T.v[1], T.v[2]) <= margin2_) far = false;
    });
    return far;
  }

  // Display: the distance to the nearest tiles.ply triangle of another instance (doubles).
  double other_instance_distance(const Vec3& y, int inst) const {
    const std::array<double, 3> p{y.x.get_d(), y.y.get_d(), y.z.get_d()};
    double best = std::numeric_limits<double>::infinity();
    for (size_t t = 0; t < tile_.size(); ++t) {
      if (tile_[t].instance == inst) continue;
      const auto& tri = soup_.triangles[t];
      best = std::min(best, microtiles::dist2_point_triangle(p, soup_.vertices[size_t(tri[0])], soup_.vertices[size_t(tri[1])],
                                                  soup_.vertices[size_t(tri[2])]));
    }
    return std::sqrt(best);
  }

  // ---- check 1: kind (SPEC §1 slippage)
  struct Kind {
    TileKind kind = TileKind::Discrete;
    Vec3 dir;
  };
  Kind kind_at(const Vec3& x, int pl, const NearSet& nx) const {
    const Vec3& n0 = F_.planes[size_t(pl)].n;
    bool all_parallel = true;
    for (int f : nx.faces)
      if (F_.planes[size_t(F_.face_plane[f])].n != n0) all_parallel = false;  // canonical normals
    if (all_parallel && nx.edges.empty()) return {TileKind::Planar, Vec3()};
    Vec3 d;
    if (!nx.edges.empty()) {
      d = F_.lines[size_t(F_.edges[size_t(nx.edges[0])].line)].dir;
      for (int e : nx.edges)
        if (F_.lines[size_t(F_.edges[size_t(e)].line)].dir != d) return {};
    } else {
      for (int f : nx.faces) {
        const Vec3& n = F_.planes[size_t(F_.face_plane[f])].n;
        if (n != n0) {
          d = canonical_direction(cross(n0, n));
          break;
        }
      }
    }
    for (int f : nx.faces)
      if (sgn(dot(F_.planes[size_t(F_.face_plane[f])].n, d)) != 0) return {};
    std::set<int> lines;
    for (int e : nx.edges) lines.insert(F_.edges[size_t(e)].line);
    for (int l : lines)
      for (const Vec3& p : events_[size_t(l)])
        if (norm2(p - x) < r2_) return {};
    return {TileKind::Extrusion, d};
  }

  // ---- check 2: x ∈ P_T
  // dist(y, D) < r for the plane pl's D (y within r of the plane's faces).
  bool closer_than_r(const Vec3& y, int pl, const DiffSet& D) const {
    const Plane& P = F_.planes[size_t(pl)];
    const Rational s = (P.d - dot(P.n, y)) / norm2(P.n);
    const Vec3 foot = y + s * P.n;
    const P2 u = charts_[size_t(pl)].to2d(foot);
    bool inside = false;  // crossing parity; points on a border are caught by the edges below
    for (const auto& loop : D.loops)
      for (size_t i = 0; i < loop.size(); ++i) {
        const P2 &a = loop[i], &b = loop[(i + 1) % loop.size()];
        if ((a.v > u.v) != (b.v > u.v)) {
          const Rational t = (u.v - a.v) / (b.v - a.v);
          if (u.u < a.u + t * (b.u - a.u)) inside = !inside;
        }
      }
    if (inside) return true;  // the distance is that to the plane, and a face of it is within r
    for (const auto& [a, b] : D.edges)
      if (dist2_point_segment(y, a, b) < r2_) return true;
    return false;
  }

  const DiffSet& difference(const PlaneGroup& A, int m, const std::vector<int>& B) {
    std::vector<int> key = {A.plane, A.side, m, int(A.faces.size())};
    key.insert(key.end(), A.faces.begin(), A.faces.end());
    key.insert(key.end(), B.begin(), B.end());
    std::string k(reinterpret_cast<const char*>(key.data()), key.size() * sizeof(int));
    auto it = diff_cache_.find(k);
    if (it != diff_cache_.end()) return it->second;
    const PlaneChart& ch = charts_[size_t(A.plane)];
    const RigidMotion& Tinv = motions_[motions_.inverse(m)];
    std::vector<std::array<P2, 3>> ta, tb;
    for (int f : A.faces) ta.push_back({ch.to2d(V_[T_[f][0]]), ch.to2d(V_[T_[f][1]]), ch.to2d(V_[T_[f][2]])});
    for (int g : B)
      tb.push_back({ch.to2d(Tinv.apply(V_[T_[g][0]])), ch.to2d(Tinv.apply(V_[T_[g][1]])),
                    ch.to2d(Tinv.apply(V_[T_[g][2]]))});
    DiffSet D;
    // Every face of A is a face of T⁻¹B (as a vertex set): nothing is left, no polygon operation.
    auto sorted = [](std::array<P2, 3> t) {
      std::sort(t.begin(), t.end());
      return t;
    };
    std::set<std::array<P2, 3>> bset;
    for (const auto& t : tb) bset.insert(sorted(t));
    bool covered = true;
    for (const auto& t : ta)
      if (!bset.count(sorted(t))) covered = false;
    if (!covered) {
      RatPolygonSet a = RatPolygonSet::from_triangles(ta);
      a.difference(RatPolygonSet::from_triangles(tb));
      if (!a.empty()) {
        D.empty = false;
        for (const auto& poly : a.polygons())
          for (const auto& loop : poly) {
            D.loops.push_back(loop);
            for (size_t i = 0; i < loop.size(); ++i)
              D.edges.push_back({ch.to3d(loop[i]), ch.to3d(loop[(i + 1) % loop.size()])});
          }
      }
    }
    return diff_cache_.emplace(std::move(k), std::move(D)).first->second;
  }

  // The directed border of Reg(plane, side) (the region on its left in the plane's chart), with
  // each edge's 3D box; built once per plane and side.
  struct Border {
    std::vector<std::pair<P2, P2>> edges;
    std::vector<Box> boxes;
    Grid grid;  // over the edges' 3D boxes
  };
  const Border& border(int pl, int side) {
    auto it = borders_.find({pl, side});
    if (it != borders_.end()) return it->second;
    const PlaneChart& ch = charts_[size_t(pl)];
    std::vector<std::array<P2, 3>> tris;
    for (int f : F_.plane_faces[size_t(pl)])
      if (side_key(f) == side) tris.push_back({ch.to2d(V_[T_[f][0]]), ch.to2d(V_[T_[f][1]]), ch.to2d(V_[T_[f][2]])});
    Border b;
    b.edges = RatPolygonSet::from_triangles(tris).boundary_edges();
    std::vector<DBox> db;
    for (const auto& [p, q] : b.edges) {
      const Vec3 a = ch.to3d(p), c = ch.to3d(q);
      b.boxes.push_back(box_of({&a, &c}));
      db.push_back(dbox(b.boxes.back()));
    }
    b.grid.build(db, r_up_.get_d());
    return borders_.emplace(std::make_pair(pl, side), std::move(b)).first->second;
  }

  // Directed border pieces inside an open chart box, merged per supporting line and direction:
  // (vertical, slope, offset, direction) -> disjoint parameter intervals.
  using Pieces = std::map<std::tuple<bool, Rational, Rational, int>, std::vector<std::pair<Rational, Rational>>>;
  static void add_piece(Pieces& out, const P2& a, const P2& b, const P2& lo, const P2& hi) {
    Rational t0 = 0, t1 = 1;
    const Rational wu = b.u - a.u, wv = b.v - a.v;
    auto cut = [&](const Rational& a0, const Rational& w, const Rational& l, const Rational& h) {
      if (sgn(w) == 0) return l < a0 && a0 < h;
      Rational s0 = (l - a0) / w, s1 = (h - a0) / w;
      if (s1 < s0) std::swap(s0, s1);
      if (s0 > t0) t0 = s0;
      if (s1 < t1) t1 = s1;
      return t0 < t1;
    };
    if (!cut(a.u, wu, lo.u, hi.u) || !cut(a.v, wv, lo.v, hi.v) || !(t0 < t1)) return;
    const P2 p{a.u + t0 * wu, a.v + t0 * wv}, q{a.u + t1 * wu, a.v + t1 * wv};
    if (sgn(wu) != 0) {
      const Rational slope = wv / wu;
      out[{false, slope, p.v - slope * p.u, sgn(wu)}].push_back(p.u < q.u ? std::make_pair(p.u, q.u) : std::make_pair(q.u, p.u));
    } else {
      out[{true, Rational(0), p.u, sgn(wv)}].push_back(p.v < q.v ? std::make_pair(p.v, q.v) : std::make_pair(q.v, p.v));
    }
  }
  static void merge(Pieces& pieces) {
    for (auto& [key, iv] : pieces) {
      std::sort(iv.begin(), iv.end());
      std::vector<std::pair<Rational, Rational>> out;
      for (auto& i : iv)
        if (!out.empty() && i.first <= out.back().second) {
          if (i.second > out.back().second) out.back().second = i.second;
        } else {
          out.push_back(i);
        }
      iv = std::move(out);
    }
  }

  // Route 1 (the decision). For a plane π with faces within r of y, Reg(π) and B = T⁻¹Reg(Tπ)
  // (the faces of Tπ with the matching outward side under "oriented") agree on the open disc
  // B(y, r) ∩ π iff their directed borders (region on the left) coincide inside it: equal sets
  // have equal borders, and with equal borders every component of the disc minus the border
  // touches a border piece whose direction says whether both sets hold it (with no piece inside,
  // both fill the disc, each having a face within r of y). So the pieces inside an open chart box
  // Q holding the disc are compared, and where they differ, whether the difference comes within
  // r of y is decided by exact point-segment distances in 3D. The caller has checked that both
  // sets have faces within r of y. This is SPEC §1's dist(y, Δ_T) ≥ r for the plane.
  bool agree_on_disc(const Vec3& y, int pl, int side, int m, int j, int j_side) {
    const PlaneChart& ch = charts_[size_t(pl)];
    const int iu = (ch.drop + 1) % 3, iv = (ch.drop + 2) % 3;
    // Chart coordinates are two of the 3D coordinates: |p_k - y_k| < r on the disc.
    const P2 lo{y[iu] - r_up_, y[iv] - r_up_}, hi{y[iu] + r_up_, y[iv] + r_up_};
    // Only the border within r of y decides (below), and each point of it lies on an edge whose
    // box meets the ball's box; B's such points are images of points within r of Ty.
    Pieces pa, pb;
    const Box ball{y - Vec3(r_up_, r_up_, r_up_), y + Vec3(r_up_, r_up_, r_up_)};
    const Border& ba = border(pl, side);
    ba.grid.query(dbox(ball), [&](int k) {
      if (boxes_meet(ball, ba.boxes[size_t(k)])) add_piece(pa, ba.edges[size_t(k)].first, ba.edges[size_t(k)].second, lo, hi);
    });
    const Vec3 ty = motions_[m].apply(y);
    const Box image_ball{ty - Vec3(r_up_, r_up_, r_up_), ty + Vec3(r_up_, r_up_, r_up_)};
    const RigidMotion& Tinv = motions_[motions_.inverse(m)];
    const PlaneChart& cj = charts_[size_t(j)];
    const Border& bb = border(j, j_side);
    // The affine map chart_j -> chart_π; where it reverses orientation, so do the borders.
    auto map = [&](const P2& p) { return ch.to2d(Tinv.apply(cj.to3d(p))); };
    const bool flip = sgn(twice_area(map({0, 0}), map({1, 0}), map({0, 1}))) < 0;
    bb.grid.query(dbox(image_ball), [&](int k) {
      if (!boxes_meet(image_ball, bb.boxes[size_t(k)])) return;
      const P2 a = map(bb.edges[size_t(k)].first), b = map(bb.edges[size_t(k)].second);
      if (flip) add_piece(pb, b, a, lo, hi);
      else add_piece(pb, a, b, lo, hi);
    });
    merge(pa);
    merge(pb);
    if (pa == pb) return true;
    // Where the pieces differ: elementary intervals between all endpoints of one line's pieces
    // held by exactly one of the two.
    auto differs_near = [&](const std::tuple<bool, Rational, Rational, int>& key,
                            const std::vector<std::pair<Rational, Rational>>& ia,
                            const std::vector<std::pair<Rational, Rational>>& ib) {
      std::vector<Rational> ends;
      for (const auto* iv2 : {&ia, &ib})
        for (const auto& [s0, s1] : *iv2) {
          ends.push_back(s0);
          ends.push_back(s1);
        }
      std::sort(ends.begin(), ends.end());
      ends.erase(std::unique(ends.begin(), ends.end()), ends.end());
      auto holds = [](const std::vector<std::pair<Rational, Rational>>& iv2, const Rational& t) {
        for (const auto& [s0, s1] : iv2)
          if (s0 < t && t < s1) return true;
        return false;
      };
      auto at = [&](const Rational& t) {
        const auto& [vertical, slope, offset, dir] = key;
        (void)dir;
        return ch.to3d(vertical ? P2{offset, t} : P2{t, slope * t + offset});
      };
      for (size_t k = 0; k + 1 < ends.size(); ++k) {
        const Rational mid = (ends[k] + ends[k + 1]) / 2;
        if (holds(ia, mid) != holds(ib, mid) && dist2_point_segment(y, at(ends[k]), at(ends[k + 1])) < r2_) return true;
      }
      return false;
    };
    static const std::vector<std::pair<Rational, Rational>> none;
    for (const auto& [key, iv2] : pa) {
      auto f = pb.find(key);
      if (differs_near(key, iv2, f == pb.end() ? none : f->second)) return false;
    }
    for (const auto& [key, iv2] : pb)
      if (!pa.count(key) && differs_near(key, none, iv2)) return false;
    return true;
  }

  // The outward side of Tπ's faces that agrees with side `side` of π: under "oriented" a face of
  // Tπ agrees when its outward normal, carried back by R⁻¹ (not by the winding, which a
  // reflection reverses), is π's; sigma says whether R n_π and n_Tπ point the same way.
  int image_side(int m, int pl, int j, int side) const {
    if (!oriented_) return 0;
    const int sigma = sgn(dot(motions_[m].rotate(F_.planes[size_t(pl)].n), F_.planes[size_t(j)].n));
    return side * sigma;
  }
  static bool has_group(const std::vector<PlaneGroup>& g, int pl, int side) {
    for (const PlaneGroup& G : g)
      if (G.plane == pl && G.side == side) return true;
    return false;
  }

  // x ∈ P_T by route 1: every plane (and side) with faces within r of x or of Tx has a partner
  // under T with faces within r of the other point, and the two agree on the disc.
  bool in_PT_borders(const Vec3& x, const std::vector<PlaneGroup>& gx, int m, const std::vector<PlaneGroup>& gtx) {
    for (const PlaneGroup& A : gx) {
      const int j = image_plane(m, A.plane);
      if (j < 0) return false;
      const int js = image_side(m, A.plane, j, A.side);
      if (!has_group(gtx, j, js) || !agree_on_disc(x, A.plane, A.side, m, j, js)) return false;
    }
    const int inv = motions_.inverse(m);
    for (const PlaneGroup& A : gtx) {  // partners were compared above when they exist
      const int j = image_plane(inv, A.plane);
      if (j < 0 || !has_group(gx, j, image_side(inv, A.plane, j, A.side))) return false;
    }
    return true;
  }

  // Route 2 (--cross-check only; the brief's route): per plane near y,
  // D = Reg(π) \ T⁻¹Reg(Tπ) as polygon sets from the faces within r of y and Ty (D ∩ B(y, r) is
  // the same), and dist(y, D)² ≥ r².
  bool one_side(const Vec3& y, const std::vector<PlaneGroup>& ny, int m, const std::vector<PlaneGroup>& nty) {
    for (const PlaneGroup& A : ny) {
      const int j = image_plane(m, A.plane);
      if (j < 0) return false;  // A's faces within r have no partner at all
      const int js = image_side(m, A.plane, j, A.side);
      std::vector<int> B;
      for (const PlaneGroup& G : nty)
        if (G.plane == j && G.side == js) B.insert(B.end(), G.faces.begin(), G.faces.end());
      if (B.empty()) return false;
      std::sort(B.begin(), B.end());
      const DiffSet& D = difference(A, m, B);
      if (!D.empty && closer_than_r(y, A.plane, D)) return false;
    }
    return true;
  }

  // x ∈ P_T (SPEC §1), memoised per sample in `memo`.
  bool in_PT(const Vec3& x, const std::vector<PlaneGroup>& gx, int m, std::map<int, bool>& memo) {
    auto it = memo.find(m);
    if (it != memo.end()) return it->second;
    ++report_.motions_tested;
    const RigidMotion& T = motions_[m];
    bool ok = true;
    if (!reflections_ && T.det() < 0) ok = false;
    if (ok) {
      const Vec3 tx = T.apply(x);
      const std::vector<PlaneGroup> gtx = groups(near(tx).faces);
      ok = in_PT_borders(x, gx, m, gtx);
      if (cross_check_) {
        const bool ok2 = one_side(x, gx, m, gtx) && one_side(tx, gtx, motions_.inverse(m), gx);
        if (ok != ok2)
          throw std::logic_error("verify: the border and polygon-set routes disagree on x in P_T at x = (" +
                                 to_string(x.x) + ", " + to_string(x.y) + ", " + to_string(x.z) + ") for " +
                                 motion_text(T));
      }
    }
    memo.emplace(m, ok);
    return ok;
  }

  // ---- check 3: frames
  Element line_element(int l) const {
    Element e;
    e.line = true;
    e.id = l;
    e.v = F_.lines[size_t(l)].dir;
    e.p = F_.lines[size_t(l)].p;
    return e;
  }
  Element plane_element(int pl, int side) const {
    Element e;
    e.id = pl;
    e.side = side;
    e.v = side < 0 ? -F_.planes[size_t(pl)].n : F_.planes[size_t(pl)].n;
    e.fixed_sign = oriented_;
    return e;
  }

  // Frames of S whose elements lie within 2r of each other (conservatively: their faces' and
  // edges' boxes do), of one kind, bucketed by their exact invariants; built on first use.
  const std::map<std::vector<Rational>, std::vector<Frame>>& global_frames(int kind) {
    auto& buckets = buckets_[kind];
    if (built_[kind]) return buckets;
    built_[kind] = true;
    const Rational four_r2 = 4 * r2_;
    const Rational two_r = 2 * r_up_;
    auto inflate = [&](const Box& b) { return dbox(Box{b.lo - Vec3(two_r, two_r, two_r), b.hi + Vec3(two_r, two_r, two_r)}); };
    if (kind == 0) {
      std::set<std::pair<int, int>> pairs;
      for (size_t e = 0; e < F_.edges.size(); ++e)
        edge_grid_.query(inflate(edge_box_[e]), [&](int g) {
          const int a = F_.edges[e].line, b = F_.edges[size_t(g)].line;
          if (a < b && !pairs.count({a, b}) && box_dist2(edge_box_[e], edge_box_[size_t(g)]) < four_r2) pairs.insert({a, b});
        });
      for (const auto& [a, b] : pairs)
        if (auto f = frame_ll(line_element(a), line_element(b))) buckets[f->key].push_back(std::move(*f));
    } else if (kind == 1) {
      std::set<std::tuple<int, int, int>> pairs;  // line, plane, side
      for (size_t e = 0; e < F_.edges.size(); ++e)
        face_grid_.query(inflate(edge_box_[e]), [&](int f) {
          const auto key = std::make_tuple(F_.edges[e].line, F_.face_plane[f], side_key(f));
          if (!pairs.count(key) && box_dist2(edge_box_[e], face_box_[size_t(f)]) < four_r2) pairs.insert(key);
        });
      for (const auto& [l, pl, s] : pairs)
        if (auto f = frame_lp(line_element(l), plane_element(pl, s), F_.planes[size_t(pl)]))
          buckets[f->key].push_back(std::move(*f));
    } else {
      std::map<std::pair<int, int>, std::set<std::pair<int, int>>> adj;  // plane-side graph
      for (size_t f = 0; f < T_.size(); ++f)
        face_grid_.query(inflate(face_box_[f]), [&](int g) {
          const std::pair<int, int> a{F_.face_plane[f], side_key(int(f))}, b{F_.face_plane[size_t(g)], side_key(g)};
          if (a < b && !adj[a].count(b) && box_dist2(face_box_[f], face_box_[size_t(g)]) < four_r2) {
            adj[a].insert(b);
            adj[b];
          }
        });
      for (const auto& [a, na] : adj)
        for (const auto& b : na) {
          auto ib = adj.find(b);
          if (ib == adj.end()) continue;
          for (const auto& c : ib->second) {
            if (!na.count(c)) continue;
            if (auto f = frame_ppp(plane_element(a.first, a.second), plane_element(b.first, b.second),
                                   plane_element(c.first, c.second), F_.planes[size_t(a.first)],
                                   F_.planes[size_t(b.first)], F_.planes[size_t(c.first)]))
              buckets[f->key].push_back(std::move(*f));
          }
        }
    }
    return buckets;
  }

  // The frames at x (elements within r of x), preferred kind first.
  std::vector<Frame> frames_at(const NearSet& nx) const {
    std::vector<int> lines;
    for (int e : nx.edges) lines.push_back(F_.edges[size_t(e)].line);
    std::sort(lines.begin(), lines.end());
    lines.erase(std::unique(lines.begin(), lines.end()), lines.end());
    std::set<std::pair<int, int>> ps;
    for (int f : nx.faces) ps.insert({F_.face_plane[f], side_key(f)});
    const std::vector<std::pair<int, int>> planes(ps.begin(), ps.end());
    std::vector<Frame> out;
    for (size_t i = 0; i < lines.size(); ++i)
      for (size_t j = i + 1; j < lines.size(); ++j)
        if (auto f = frame_ll(line_element(lines[i]), line_element(lines[j]))) out.push_back(std::move(*f));
    for (int l : lines)
      for (const auto& [pl, s] : planes)
        if (auto f = frame_lp(line_element(l), plane_element(pl, s), F_.planes[size_t(pl)])) out.push_back(std::move(*f));
    for (size_t i = 0; i < planes.size(); ++i)
      for (size_t j = i + 1; j < planes.size(); ++j)
        for (size_t k = j + 1; k < planes.size(); ++k) {
          const auto &a = planes[i], &b = planes[j], &c = planes[k];
          if (auto f = frame_ppp(plane_element(a.first, a.second), plane_element(b.first, b.second),
                                 plane_element(c.first, c.second), F_.planes[size_t(a.first)],
                                 F_.planes[size_t(b.first)], F_.planes[size_t(c.first)]))
            out.push_back(std::move(*f));
        }
    return out;
  }

  // Cheap exact necessary conditions for T ∈ F_o(x): Tx on S, the lines and planes near x onto
  // lines and planes of S.
  bool plausible(const Vec3& x, const NearSet& nx, int m) {
    const RigidMotion& T = motions_[m];
    if (!on_surface(T.apply(x))) return false;
    std::set<int> lines;
    for (int e : nx.edges) lines.insert(F_.edges[size_t(e)].line);
    for (int l : lines) {
      const FeatureLine& L = F_.lines[size_t(l)];
      if (!line_keys_.count(line_key(T.apply(L.p), T.rotate(L.dir)))) return false;
    }
    std::set<int> planes;
    for (int f : nx.faces) planes.insert(F_.face_plane[f]);
    for (int pl : planes)
      if (image_plane(m, pl) < 0) return false;
    return true;
  }

  void record(const std::string& check, long long sample, const Vec3& x, int inst, const std::string& detail,
              const std::vector<int>& claimed = {}, const std::vector<int>& found = {}) {
    Failure f;
    f.f.check = check;
    f.f.sample = sample;
    f.f.point = point_text(x);
    f.f.instance = inst;
    f.f.detail = detail;
    for (int m : claimed) f.f.claimed.push_back(motion_text(motions_[m]));
    for (int m : found) f.f.found.push_back(motion_text(motions_[m]));
    f.x = x;
    f.instance = inst;
    failures_.push_back(std::move(f));
  }

  void check_sample(long long index, const Vec3& x, int pl, int inst);

  struct Tile {
    std::array<Vec3, 3> v;
    std::array<P2, 3> uv;  // in the chart of `plane`
    int plane = -1, instance = -1;
    bool degenerate = false;
    double area = 0;
  };

  const Scene& scene_;
  const std::vector<Vec3>& V_;
  const std::vector<std::array<int, 3>>& T_;
  const Decomposition& d_;
  const TriangleSoup& soup_;
  VerifyReport& report_;
  Features F_;
  Rational r2_, r_up_, margin2_, margin_up_;
  bool oriented_ = false, reflections_ = false, cross_check_ = false;
  std::map<Plane, int> plane_index_;
  std::vector<PlaneChart> charts_;
  std::vector<Box> face_box_, edge_box_;
  Grid face_grid_, edge_grid_, tile_grid_;
  std::set<std::pair<Vec3, Vec3>> line_keys_;
  std::vector<std::vector<Vec3>> events_;
  std::vector<Tile> tile_;
  MotionTable motions_;
  std::vector<int> claimed_id_;  // decomposition motion index -> table id
  std::vector<PermMotion> perm_;  // per claimed table id
  std::unordered_map<PermMotion, int, PermKeyHash, PermKeyEq> perm_index_;  // claimed signed permutations
  std::vector<std::vector<int>> image_plane_;  // per motion id, per plane (-2: not yet known)
  std::unordered_map<std::string, DiffSet> diff_cache_;
  std::map<std::pair<int, int>, Border> borders_;
  std::map<std::vector<Rational>, std::vector<Frame>> buckets_[3];
  bool built_[3] = {false, false, false};
  std::map<std::pair<int, int>, std::string> class_memo_;  // (instance, motion) -> "J=<J>:<problem or empty>"
  std::vector<Failure> failures_;
};

void Verifier::check_sample(long long index, const Vec3& x, int pl, int inst) {
  // What this sample adds to the motion table is forgotten afterwards (failures keep their text).
  struct Forget {
    Verifier& v;
    int mark;
    ~Forget() {
      v.motions_.truncate(mark);
      if (v.image_plane_.size() > size_t(mark)) v.image_plane_.resize(size_t(mark));
      v.diff_cache_.clear();  // keyed by motion ids, which are reused
    }
  } forget{*this, motions_.size()};
  const TileInstance& I = d_.instances[size_t(inst)];
  const NearSet nx = near(x);
  const std::vector<PlaneGroup> gx = groups(nx.faces);

  // 1. kind
  Kind found{TileKind::Discrete, Vec3()};
  if (I.kind == TileKind::Unassigned) {
    ++report_.unassigned;
  } else {
    found = kind_at(x, pl, nx);
    ++report_.kind.checked;
    bool ok = found.kind == I.kind;
    if (ok && found.kind == TileKind::Extrusion) ok = I.direction && !I.direction->is_zero() && parallel(*I.direction, found.dir);
    if (ok) {
      ++report_.kind.passed;
    } else {
      std::string got = to_string(found.kind);
      if (found.kind == TileKind::Extrusion)
        got += " along (" + to_string(found.dir.x) + ", " + to_string(found.dir.y) + ", " + to_string(found.dir.z) + ")";
      std::string claimed = to_string(I.kind);
      if (I.kind == TileKind::Extrusion && I.direction)
        claimed += " along (" + to_string(I.direction->x) + ", " + to_string(I.direction->y) + ", " +
                   to_string(I.direction->z) + ")";
      record("kind", index, x, inst, "claimed " + claimed + ", found " + got);
    }
  }
  if (I.kind != TileKind::Discrete) return;

  std::vector<int> claimed;
  for (int m : I.motions) claimed.push_back(claimed_id_[size_t(m)]);
  std::sort(claimed.begin(), claimed.end());
  claimed.erase(std::unique(claimed.begin(), claimed.end()), claimed.end());
  std::map<int, bool> memo;

  // 2. soundness: every claimed T has x ∈ P_T
  {
    ++report_.soundness.checked;
    std::vector<int> bad;
    for (int m : claimed)
      if (!in_PT(x, gx, m, memo)) bad.push_back(m);
    if (bad.empty()) {
      ++report_.soundness.passed;
    } else {
      std::string why = std::to_string(bad.size()) + " of " + std::to_string(claimed.size()) +
                        " claimed motions do not have x in P_T";
      if (!reflections_)
        for (int m : bad)
          if (motions_[m].det() < 0) {
            why += " (improper motions claimed under \"reflections\": false)";
            break;
          }
      record("soundness", index, x, inst, why, bad);
    }
  }

  // 3. completeness: the rational alignments of one frame at x that pass are exactly F_o(I)
  if (found.kind == TileKind::Discrete) {
    std::vector<Frame> frames = frames_at(nx);
    // Preferred kind first (two lines, then line-plane, then three planes), then fewest partners.
    std::vector<std::pair<std::pair<int, size_t>, size_t>> order;
    for (size_t k = 0; k < frames.size(); ++k) {
      const auto& b = global_frames(frames[k].kind);
      auto it = b.find(frames[k].key);
      order.push_back({{frames[k].kind, it == b.end() ? 0 : it->second.size()}, k});
    }
    std::sort(order.begin(), order.end());
    std::vector<RigidMotion> cands;
    long long irrational = -1;
    for (const auto& o : order) {
      const Frame& f = frames[o.second];
      const auto& b = global_frames(f.kind);
      auto it = b.find(f.key);
      std::vector<RigidMotion> c;
      long long irr = 0;
      if (it != b.end())
        for (const Frame& g : it->second) align(f, g, reflections_, c, irr);
      if (irrational < 0 || irr < irrational) {
        irrational = irr;
        cands = std::move(c);
      }
      if (irrational == 0) break;
    }
    const bool decidable = irrational == 0;
    std::vector<int> passing;
    if (!frames.empty()) {
      std::set<int> ids;
      for (const RigidMotion& T : cands) ids.insert(motions_.intern(T));
      report_.candidates += (long long)ids.size();
      for (int m : ids)
        if (plausible(x, nx, m) && in_PT(x, gx, m, memo)) passing.push_back(m);
    }
    std::vector<int> missing, extra;
    std::set_difference(passing.begin(), passing.end(), claimed.begin(), claimed.end(), std::back_inserter(missing));
    std::set_difference(claimed.begin(), claimed.end(), passing.begin(), passing.end(), std::back_inserter(extra));
    if (frames.empty()) {
      ++report_.not_decidable;  // no frame pins x down (SPEC §2.3 names no other)
    } else if (decidable || !missing.empty()) {
      ++report_.completeness.checked;
      if (missing.empty() && extra.empty()) {
        ++report_.completeness.passed;
      } else {
        std::string why;
        if (!missing.empty()) why += std::to_string(missing.size()) + " r-symmetries at x are not claimed";
        if (!extra.empty())
          why += std::string(why.empty() ? "" : "; ") + std::to_string(extra.size()) +
                 " claimed motions are not r-symmetries at x";
        if (!decidable) why += " (other alignments need irrational rotations)";
        why += " (claimed: claimed but not found; found: found but not claimed)";
        record("completeness", index, x, inst, why, extra, missing);
      }
    } else {
      ++report_.not_decidable;
    }
  }

  // 4. classes: Tx in an instance J of I's class with F_o(J) = F_o(I) T⁻¹
  {
    ++report_.classes.checked;
    std::string why;
    std::vector<int> bad;
    for (int m : claimed) {
      const int j_pl = image_plane(m, pl);
      const Vec3 tx = motions_[m].apply(x);
      const int J = j_pl < 0 ? -1 : locate_instance(tx, j_pl);
      std::string problem;
      if (J == -1) {
        problem = "Tx lies on no tiles.ply triangle";
      } else if (J == -2) {
        problem = "Tx lies on tiles.ply triangles of several instances";
      } else {
        auto key = std::make_pair(inst, m);
        auto it = class_memo_.find(key);
        if (it != class_memo_.end() && it->second.rfind("J=" + std::to_string(J) + ":", 0) == 0) {
          problem = it->second.substr(it->second.find(':') + 1);
        } else {
          const TileInstance& TJ = d_.instances[size_t(J)];
          if (TJ.cls != I.cls) {
            problem = "Tx is in instance " + std::to_string(J) + " of class " + std::to_string(TJ.cls) +
                      ", x in class " + std::to_string(I.cls);
          } else if (TJ.kind != TileKind::Discrete) {
            problem = "Tx is in instance " + std::to_string(J) + " of kind " + to_string(TJ.kind);
          } else {
            std::vector<int> fj;
            for (int u : TJ.motions) fj.push_back(claimed_id_[size_t(u)]);
            std::sort(fj.begin(), fj.end());
            fj.erase(std::unique(fj.begin(), fj.end()), fj.end());
            const RigidMotion& Tinv = motions_[motions_.inverse(m)];
            const PermMotion pinv = perm_form(Tinv);
            std::vector<int> prod;
            bool unknown = false;
            for (int u : claimed) {
              int p;
              if (pinv.ok && perm_[size_t(u)].ok) {  // a product of signed permutations is one
                auto f = perm_index_.find(perm_product(perm_[size_t(u)], pinv));
                p = f == perm_index_.end() ? -1 : f->second;
              } else {
                p = motions_.find(motions_[u] * Tinv);
              }
              if (p < 0) unknown = true;
              else prod.push_back(p);
            }
            std::sort(prod.begin(), prod.end());
            prod.erase(std::unique(prod.begin(), prod.end()), prod.end());
            if (unknown || prod != fj)
              problem = "F_o(" + std::to_string(J) + ") != F_o(" + std::to_string(inst) + ") T^-1 (" +
                        std::to_string(fj.size()) + " motions against " + std::to_string(claimed.size()) + ")";
          }
          class_memo_[key] = "J=" + std::to_string(J) + ":" + problem;
        }
      }
      if (!problem.empty()) {
        if (why.empty()) why = problem;
        bad.push_back(m);
      }
    }
    if (bad.empty()) {
      ++report_.classes.passed;
    } else {
      record("classes", index, x, inst,
             why + (bad.size() > 1 ? " (and " + std::to_string(bad.size() - 1) + " more motions)" : ""), bad);
    }
  }
}

void Verifier::run(long long n_samples, uint64_t seed) {
  std::vector<double> prefix;
  double total = 0;
  for (const Tile& t : tile_) {
    total += t.degenerate ? 0 : t.area;
    prefix.push_back(total);
  }
  if (!(total > 0)) throw InputError("tiles.ply has no triangle with area");
  uint64_t state = seed;
  auto next = [&] {
    const uint64_t r = splitmix64(state);
    state += 0x9E3779B97F4A7C15ull;
    return r;
  };
  const uint64_t den = uint64_t(1) << 16;
  const long long max_attempts = std::max<long long>(10000, 100 * n_samples);
  while (report_.samples < n_samples && report_.attempts < max_attempts) {
    check_stop();
    ++report_.attempts;
    const double u = double(next() >> 11) * (1.0 / 9007199254740992.0) * total;
    size_t t = size_t(std::upper_bound(prefix.begin(), prefix.end(), u) - prefix.begin());
    if (t >= tile_.size()) t = tile_.size() - 1;
    const Tile& tile = tile_[t];
    if (tile.degenerate) continue;
    // Barycentric coordinates a, b, c >= 1 over 2^16 (strictly inside the triangle).
    uint64_t a = 1 + next() % (den - 1), b = 1 + next() % (den - 1);
    if (a + b > den) {
      a = den - a;
      b = den - b;
    }
    if (a + b >= den) continue;
    const uint64_t c = den - a - b;
    // (mpq_class(p, q) is not reduced, and GMP needs canonical operands.)
    Rational qa(static_cast<unsigned long>(a), static_cast<unsigned long>(den)),
        qb(static_cast<unsigned long>(b), static_cast<unsigned long>(den)),
        qc(static_cast<unsigned long>(c), static_cast<unsigned long>(den));
    qa.canonicalize();
    qb.canonicalize();
    qc.canonicalize();
    const Vec3 p = qa * tile.v[0] + qb * tile.v[1] + qc * tile.v[2];
    // Exactly onto the scene plane along its normal, and into a face of S.
    const Plane& P = F_.planes[size_t(tile.plane)];
    const Vec3 x = p + ((P.d - dot(P.n, p)) / norm2(P.n)) * P.n;
    if (face_at(x, tile.plane) < 0) {
      ++report_.rejected_outside;
      continue;
    }
    if (!farther_than_margin(x, tile.instance)) {
      ++report_.rejected_margin;
      continue;
    }
    check_sample(report_.samples, x, tile.plane, tile.instance);
    ++report_.samples;
  }
}

void Verifier::partition() {
  const double tol = 1e-9 * report_.area_scene;
  ++report_.partition.checked;
  if (std::abs(report_.area_instances - report_.area_scene) <= tol) {
    ++report_.partition.passed;
  } else {
    std::ostringstream os;
    os.precision(12);
    os << "instance areas sum to " << report_.area_instances << ", the surface area of S is " << report_.area_scene;
    record("partition", -1, Vec3(), -1, os.str());
  }
  ++report_.partition.checked;
  if (std::abs(report_.area_tiles - report_.area_scene) <= tol) {
    ++report_.partition.passed;
  } else {
    std::ostringstream os;
    os.precision(12);
    os << "tiles.ply triangles' areas sum to " << report_.area_tiles << ", the surface area of S is "
       << report_.area_scene;
    // Where: the planes whose tiles.ply area differs from their region's (display doubles).
    std::vector<double> scene_area(F_.planes.size(), 0), tile_area(F_.planes.size(), 0);
    for (size_t f = 0; f < T_.size(); ++f)
      scene_area[size_t(F_.face_plane[f])] +=
          std::sqrt(norm2(cross(V_[T_[f][1]] - V_[T_[f][0]], V_[T_[f][2]] - V_[T_[f][0]])).get_d()) / 2;
    for (const Tile& t : tile_) tile_area[size_t(t.plane)] += t.area;
    std::vector<std::pair<double, size_t>> off_planes;
    for (size_t p = 0; p < F_.planes.size(); ++p)
      if (std::abs(tile_area[p] - scene_area[p]) > tol) off_planes.push_back({-std::abs(tile_area[p] - scene_area[p]), p});
    std::sort(off_planes.begin(), off_planes.end());
    os << "; " << off_planes.size() << " planes differ";
    for (size_t k = 0; k < off_planes.size() && k < 3; ++k) {
      const size_t p = off_planes[k].second;
      const Plane& P = F_.planes[p];
      std::set<int> insts;
      for (const Tile& t : tile_)
        if (t.plane == int(p)) insts.insert(t.instance);
      os << (k ? "; " : ": ") << "(" << to_string(P.n.x) << ", " << to_string(P.n.y) << ", " << to_string(P.n.z)
         << ") . x = " << to_string(P.d) << " has tiles " << tile_area[p] << " against " << scene_area[p] << " ("
         << insts.size() << " instances)";
    }
    record("partition", -1, Vec3(), -1, os.str());
  }
  // Every tiles.ply triangle on S: its centroid, projected exactly onto its plane, in a face.
  long long off = 0;
  Vec3 first;
  int first_inst = -1;
  for (const Tile& t : tile_) {
    if (t.degenerate) continue;
    ++report_.partition.checked;
    const Vec3 c = Rational(1, 3) * (t.v[0] + t.v[1] + t.v[2]);
    const Plane& P = F_.planes[size_t(t.plane)];
    const Vec3 x = c + ((P.d - dot(P.n, c)) / norm2(P.n)) * P.n;
    if (face_at(x, t.plane) >= 0) {
      ++report_.partition.passed;
    } else if (off++ == 0) {
      first = x;
      first_inst = t.instance;
    }
  }
  if (off > 0)
    record("partition", -1, first, first_inst,
           std::to_string(off) + " tiles.ply triangles have their centroid off S (this is the first)");
}

}  // namespace

VerifyReport verify_decomposition(const std::string& mesh, const std::string& dir, const VerifyOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (options.samples <= 0 || options.samples > kMaxVerifySamples)
    throw InputError("--samples must be between 1 and " + std::to_string(kMaxVerifySamples) + " (got " +
                     std::to_string(options.samples) + ")");
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError("no decomposition directory " + dir);
  const Scene scene = Scene::load(mesh);
  Decomposition d = read_decomposition(dir);
  if (!(sgn(d.options.r2) > 0)) throw InputError(dir + "/decomposition.json: \"r2\" must be a positive rational");
  const std::string ply = (fs::path(dir) / "tiles.ply").string();
  if (!fs::exists(ply, ec)) throw InputError("cannot read " + ply);
  const TriangleSoup soup = load_render_input(dir);
  for (size_t t = 0; t < soup.triangles.size(); ++t)
    if (soup.instance[t] < 0 || soup.instance[t] >= int(d.instances.size()))
      throw InputError(ply + ": face " + std::to_string(t) + " has instance " + std::to_string(soup.instance[t]) +
                       " (decomposition.json has " + std::to_string(d.instances.size()) + " instances)");
  Rational margin2 = d.options.r2 / 400;  // (r/20)²
  if (!options.margin.empty()) {
    auto m = parse_rational(options.margin);
    if (!m || sgn(*m) < 0) throw InputError("bad --margin '" + options.margin + "': expected a decimal or p/q >= 0");
    margin2 = *m * *m;
    if (margin2 >= d.options.r2) throw InputError("bad --margin '" + options.margin + "': it must be smaller than r");
  }

  VerifyReport report;
  report.mesh = mesh;
  report.dir = dir;
  report.method = d.method;
  report.r2 = to_string(d.options.r2);
  report.margin2 = to_string(margin2);
  report.oriented = d.options.oriented;
  report.reflections = d.options.reflections;
  report.samples_requested = options.samples;
  Verifier v(scene, d, soup, margin2, options.cross_check, report);
  v.run(options.samples, options.seed);
  if (report.samples == 0)
    throw InputError("no sample point found on S farther than the margin from other instances (" +
                     std::to_string(report.attempts) + " attempts)");
  v.partition();

  v.rank_failures();
  report.failures_total = (long long)v.failures().size();
  for (Failure& f : v.failures()) report.failures.push_back(std::move(f.f));
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

void write_verify_report(const VerifyReport& r, std::ostream& out, bool json) {
  const std::pair<const char*, const VerifyCount*> checks[] = {{"kind", &r.kind},
                                                               {"soundness", &r.soundness},
                                                               {"completeness", &r.completeness},
                                                               {"classes", &r.classes},
                                                               {"partition", &r.partition}};
  if (json) {
    nlohmann::ordered_json j;
    j["format"] = "microtiles-verify/1";
    j["mesh"] = r.mesh;
    j["dir"] = r.dir;
    j["method"] = r.method;
    j["oriented"] = r.oriented;
    j["reflections"] = r.reflections;
    j["r2"] = r.r2;
    j["margin2"] = r.margin2;
    j["samples"] = r.samples;
    j["samples_requested"] = r.samples_requested;
    j["attempts"] = r.attempts;
    j["rejected_outside"] = r.rejected_outside;
    j["rejected_margin"] = r.rejected_margin;
    nlohmann::ordered_json c;
    for (const auto& [name, k] : checks)
      c[name] = {{"checked", k->checked}, {"passed", k->passed}, {"failed", k->failed()}};
    j["checks"] = c;
    j["not_decidable"] = r.not_decidable;
    j["unassigned"] = r.unassigned;
    j["candidates"] = r.candidates;
    j["motions_tested"] = r.motions_tested;
    j["areas"] = {{"scene", r.area_scene}, {"instances", r.area_instances}, {"tiles", r.area_tiles}};
    j["pass"] = r.passed();
    j["failures_total"] = r.failures_total;
    nlohmann::ordered_json fl = nlohmann::ordered_json::array();
    for (const VerifyFailure& f : r.failures) {
      nlohmann::ordered_json o;
      o["check"] = f.check;
      o["sample"] = f.sample;
      o["point"] = f.point;
      o["instance"] = f.instance;
      o["detail"] = f.detail;
      o["claimed"] = f.claimed;
      o["found"] = f.found;
      if (f.other_instance_distance >= 0) o["other_instance_distance"] = f.other_instance_distance;
      fl.push_back(o);
    }
    j["failures"] = fl;
    j["seconds"] = r.seconds;
    out << j.dump() << '\n';
    return;
  }
  char buf[256];
  out << "verify: " << r.mesh << " against " << r.dir << " (method " << r.method << ", "
      << (r.oriented ? "oriented" : "unoriented") << ", "
      << (r.reflections ? "reflections admitted" : "proper motions only") << ")\n";
  out << "r^2 = " << r.r2 << ", margin^2 = " << r.margin2 << "\n";
  out << "samples: " << r.samples << " of " << r.samples_requested << " (" << r.attempts << " drawn; "
      << r.rejected_outside << " off S, " << r.rejected_margin << " within the margin of another instance)\n";
  std::snprintf(buf, sizeof buf, "%-14s %9s %9s %9s %9s\n", "check", "checked", "passed", "failed", "rate");
  out << buf;
  for (const auto& [name, k] : checks) {
    std::snprintf(buf, sizeof buf, "%-14s %9lld %9lld %9lld %8.2f%%\n", name, k->checked, k->passed, k->failed(),
                  k->checked ? 100.0 * double(k->passed) / double(k->checked) : 100.0);
    out << buf;
  }
  out << "not decidable (completeness needs an irrational rotation or no frame pins x): " << r.not_decidable << "\n";
  if (r.unassigned) out << "samples on unassigned tiles (kind not checked): " << r.unassigned << "\n";
  std::snprintf(buf, sizeof buf, "areas: S %.12g, instances %.12g, tiles.ply %.12g\n", r.area_scene, r.area_instances,
                r.area_tiles);
  out << buf;
  std::snprintf(buf, sizeof buf, "candidate motions %lld, P_T tests %lld, %.2f s\n", r.candidates, r.motions_tested,
                r.seconds);
  out << buf;
  if (!r.failures.empty()) {
    out << "worst offenders (" << r.failures_total << " failures):\n";
    std::map<std::string, int> shown;
    for (const VerifyFailure& f : r.failures) {
      if (shown[f.check]++ >= 5) continue;
      out << "  [" << f.check << "]";
      if (f.sample >= 0) out << " sample " << f.sample;
      if (!f.point.empty() && f.sample >= 0)
        out << " x = (" << f.point[0] << ", " << f.point[1] << ", " << f.point[2] << ")";
      if (f.instance >= 0) out << " instance " << f.instance;
      if (f.other_instance_distance >= 0) {
        std::snprintf(buf, sizeof buf, " (%.3g from another instance)", f.other_instance_distance);
        out << buf;
      }
      out << ": " << f.detail << "\n";
      const size_t cap = 6;
      for (size_t k = 0; k < f.claimed.size() && k < cap; ++k) out << "      claimed " << f.claimed[k] << "\n";
      if (f.claimed.size() > cap) out << "      ... " << f.claimed.size() - cap << " more claimed\n";
      for (size_t k = 0; k < f.found.size() && k < cap; ++k) out << "      found   " << f.found[k] << "\n";
      if (f.found.size() > cap) out << "      ... " << f.found.size() - cap << " more found\n";
    }
  }
  out << "result: " << (r.passed() ? "PASS" : "FAIL") << "\n";
}

}  // namespace microtiles
