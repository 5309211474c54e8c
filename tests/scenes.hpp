// Scene builders and exact helpers shared by test_engine.cpp, test_properties.cpp and test_cli.cpp.
//
// Everything here is exact (Rational, RigidMotion); doubles appear only where the library exports
// doubles (areas). The expected numbers themselves are derived by hand in the tests' comments.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <initializer_list>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "microtiles/decompose.hpp"
#include "microtiles/motion.hpp"
#include "microtiles/rational.hpp"
#include "microtiles/scene.hpp"

namespace scenes {

using microtiles::Decomposition;
using microtiles::Options;
using microtiles::Rational;
using microtiles::RigidMotion;
using microtiles::Scene;
using microtiles::TileInstance;
using microtiles::TileKind;
using microtiles::Vec3;

// ---------------------------------------------------------------------------------------------
// Numbers, paths, options

inline Rational Q(long p, long q = 1) {
  Rational r(p, q);
  r.canonicalize();
  return r;
}

inline std::string data_path(const std::string& name) { return std::string(MICROTILES_DATA) + "/" + name; }
inline std::string test_data_path(const std::string& name) {
  return std::string(MICROTILES_TEST_DATA) + "/" + name;
}

// Options with r given as exact text ("1/4", "0.25"): r2 = r^2 exactly.
inline Options options(const std::string& r_text, bool oriented = false, int threads = 1) {
  Options o;
  o.r2 = microtiles::radius_squared(r_text);
  o.r_text = r_text;
  o.oriented = oriented;
  o.threads = threads;
  return o;
}

// ---------------------------------------------------------------------------------------------
// Meshes

struct Mesh {
  std::vector<Vec3> v;
  std::vector<std::array<int, 3>> t;
  int add(const Vec3& p) {
    v.push_back(p);
    return static_cast<int>(v.size()) - 1;
  }
  // Every triangle gets its own vertex copies; Scene::from_triangles merges exactly equal ones.
  void tri(const Vec3& a, const Vec3& b, const Vec3& c) { t.push_back({add(a), add(b), add(c)}); }
};

inline Scene to_scene(const Mesh& m) { return Scene::from_triangles(m.v, m.t); }

// m with every triangle listed a second time, reversed.
inline Mesh twice_listed(Mesh m) {
  const std::size_t n = m.t.size();
  for (std::size_t i = 0; i < n; ++i) m.t.push_back({m.t[i][2], m.t[i][1], m.t[i][0]});
  return m;
}

enum class QuadSplit {
  Diagonal,  // (p00, p10, p11), (p00, p11, p01)
  Flipped,   // the other diagonal: (p00, p10, p01), (p10, p11, p01)
  Fan,       // four triangles around the quad's centre (an interior vertex of the face)
  Grid,      // n x n cells, each split along a diagonal that alternates with the cell parity
  // Not conforming (the scene re-triangulates them):
  TJunction,  // (p00, p10, m), (m, p10, p11), (p00, p11, p01): m, the diagonal's midpoint, lies inside an edge
  Overlap     // Diagonal plus (p00, p10, p01), which overlaps both
};

// The parallelogram o + [0,1] u + [0,1] v, CCW seen from the side u x v points to.
inline void add_quad(Mesh& m, const Vec3& o, const Vec3& u, const Vec3& v, QuadSplit split, int n = 4) {
  auto P = [&](const Rational& a, const Rational& b) { return o + a * u + b * v; };
  switch (split) {
    case QuadSplit::Diagonal:
      m.tri(P(0, 0), P(1, 0), P(1, 1));
      m.tri(P(0, 0), P(1, 1), P(0, 1));
      break;
    case QuadSplit::Flipped:
      m.tri(P(0, 0), P(1, 0), P(0, 1));
      m.tri(P(1, 0), P(1, 1), P(0, 1));
      break;
    case QuadSplit::Fan: {
      Vec3 c = P(Q(1, 2), Q(1, 2));
      m.tri(P(0, 0), P(1, 0), c);
      m.tri(P(1, 0), P(1, 1), c);
      m.tri(P(1, 1), P(0, 1), c);
      m.tri(P(0, 1), P(0, 0), c);
      break;
    }
    case QuadSplit::TJunction: {
      const Vec3 mid = P(Q(1, 2), Q(1, 2));
      m.tri(P(0, 0), P(1, 0), mid);
      m.tri(mid, P(1, 0), P(1, 1));
      m.tri(P(0, 0), P(1, 1), P(0, 1));
      break;
    }
    case QuadSplit::Overlap:
      m.tri(P(0, 0), P(1, 0), P(1, 1));
      m.tri(P(0, 0), P(1, 1), P(0, 1));
      m.tri(P(0, 0), P(1, 0), P(0, 1));
      break;
    case QuadSplit::Grid:
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          Vec3 a = P(Q(i, n), Q(j, n)), b = P(Q(i + 1, n), Q(j, n)), c = P(Q(i + 1, n), Q(j + 1, n)),
               d = P(Q(i, n), Q(j + 1, n));
          if ((i + j) % 2 == 0) {
            m.tri(a, b, c);
            m.tri(a, c, d);
          } else {
            m.tri(a, b, d);
            m.tri(b, c, d);
          }
        }
      break;
  }
}

// The box origin + [0,a] x [0,b] x [0,c], six outward quads. With QuadSplit::Grid every face gets
// n x n cells, so the subdivisions of two faces agree along their common edge (no T-junctions).
inline Mesh box_mesh(const Rational& a, const Rational& b, const Rational& c, QuadSplit split = QuadSplit::Diagonal,
                     int n = 4, const Vec3& origin = Vec3()) {
  Mesh m;
  const Vec3 O = origin, X(a, 0, 0), Y(0, b, 0), Z(0, 0, c);
  add_quad(m, O, Y, X, split, n);      // z = 0, normal -z
  add_quad(m, O + Z, X, Y, split, n);  // z = c, normal +z
  add_quad(m, O, X, Z, split, n);      // y = 0, normal -y
  add_quad(m, O + Y, Z, X, split, n);  // y = b, normal +y
  add_quad(m, O, Z, Y, split, n);      // x = 0, normal -x
  add_quad(m, O + X, Y, Z, split, n);  // x = a, normal +x
  return m;
}

inline Mesh transformed(const Mesh& m, const RigidMotion& T) {
  Mesh out = m;
  for (Vec3& p : out.v) p = T.apply(p);
  return out;
}

inline Mesh merged(const std::vector<Mesh>& parts) {
  Mesh out;
  for (const Mesh& m : parts) {
    int off = static_cast<int>(out.v.size());
    out.v.insert(out.v.end(), m.v.begin(), m.v.end());
    for (const auto& t : m.t) out.t.push_back({t[0] + off, t[1] + off, t[2] + off});
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Motions

inline RigidMotion make_motion(const std::array<Rational, 9>& R, const Vec3& t) {
  RigidMotion m;
  m.R = R;
  m.t = t;
  return m;
}

// Rotation about z with cos = 3/5, sin = 4/5 (a Pythagorean angle, ~53.13 deg), then a translation.
inline RigidMotion rot_z_345(const Vec3& t) {
  return make_motion({Q(3, 5), Q(-4, 5), Q(0), Q(4, 5), Q(3, 5), Q(0), Q(0), Q(0), Q(1)}, t);
}

// The rotation of the quaternion (w, x, y, z) (not necessarily unit: divided by its norm^2), then t.
inline RigidMotion quaternion_rotation(long w, long x, long y, long z, const Vec3& t) {
  const long n = w * w + x * x + y * y + z * z;
  return make_motion({Q(w * w + x * x - y * y - z * z, n), Q(2 * (x * y - w * z), n), Q(2 * (x * z + w * y), n),
                      Q(2 * (x * y + w * z), n), Q(w * w - x * x + y * y - z * z, n), Q(2 * (y * z - w * x), n),
                      Q(2 * (x * z - w * y), n), Q(2 * (y * z + w * x), n), Q(w * w - x * x - y * y + z * z, n)},
                     t);
}

inline std::map<RigidMotion, int> motion_index(const Decomposition& d) {
  std::map<RigidMotion, int> idx;
  for (int i = 0; i < static_cast<int>(d.motions.size()); ++i) idx.emplace(d.motions[i], i);
  return idx;
}

inline std::set<RigidMotion> fo_set(const Decomposition& d, const TileInstance& inst) {
  std::set<RigidMotion> s;
  for (int m : inst.motions) s.insert(d.motions.at(m));
  return s;
}

inline std::set<Vec3> image(const RigidMotion& T, const std::vector<Vec3>& pts) {
  std::set<Vec3> s;
  for (const Vec3& p : pts) s.insert(T.apply(p));
  return s;
}

// A polyhedron's symmetry permutes its vertex set; for a box the 8 corners determine it.
inline bool maps_set_onto_itself(const RigidMotion& T, const std::vector<Vec3>& pts) {
  return image(T, pts) == std::set<Vec3>(pts.begin(), pts.end());
}

// A convex "octant" corner: the corner point and the unit directions of its three edges
// (pairwise orthogonal, rational). Its surface near c is the three quarter planes spanned by pairs.
struct Octant {
  Vec3 c;
  std::array<Vec3, 3> e;
};

// Every proper rigid motion mapping octant A onto octant B (as point sets near the corners):
// R maps the edge triple of A onto a permutation of the edge triple of B, t = B.c - R A.c.
// R = [b_pi1 b_pi2 b_pi3] [a1 a2 a3]^T; exactly three of the six permutations give det R = +1.
inline std::vector<RigidMotion> octant_alignments(const Octant& A, const Octant& B) {
  std::vector<RigidMotion> out;
  std::array<int, 3> pi{0, 1, 2};
  do {
    std::array<Rational, 9> R;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        Rational s = 0;
        for (int k = 0; k < 3; ++k) s += B.e[pi[k]][i] * A.e[k][j];
        R[3 * i + j] = s;
      }
    RigidMotion T = make_motion(R, Vec3());
    if (T.det() != 1) continue;
    T.t = B.c - T.rotate(A.c);
    out.push_back(T);
  } while (std::next_permutation(pi.begin(), pi.end()));
  return out;
}

// The 8 octant corners of origin + [0,a]x[0,b]x[0,c], moved by M.
inline std::vector<Octant> box_octants(const Rational& a, const Rational& b, const Rational& c,
                                       const RigidMotion& M = RigidMotion::identity(),
                                       const Vec3& origin = Vec3()) {
  std::vector<Octant> out;
  const Rational L[3] = {a, b, c};
  for (int bits = 0; bits < 8; ++bits) {
    Octant o;
    Vec3 p = origin;
    for (int k = 0; k < 3; ++k) {
      Vec3 e;
      if (bits >> k & 1) {
        p[k] += L[k];
        e[k] = -1;
      } else {
        e[k] = 1;
      }
      o.e[k] = M.rotate(e);
    }
    o.c = M.apply(p);
    out.push_back(o);
  }
  return out;
}

// F_o of a tile around octant corner `own` when every corner in `all` has the same neighbourhood:
// all alignments own -> any corner (3 per corner).
inline std::set<RigidMotion> octant_fo(const Octant& own, const std::vector<Octant>& all) {
  std::set<RigidMotion> s;
  for (const Octant& o : all)
    for (const RigidMotion& T : octant_alignments(own, o)) s.insert(T);
  return s;
}

// ---------------------------------------------------------------------------------------------
// Summaries

struct KindSummary {
  int classes = 0;
  int instances = 0;
  std::vector<double> areas;          // sorted
  std::vector<std::size_t> fo_sizes;  // sorted (discrete only)
  std::vector<int> class_sizes;       // sorted instance counts per class
};

inline KindSummary summary(const Decomposition& d, TileKind k) {
  KindSummary s;
  for (const auto& c : d.classes)
    if (c.kind == k) {
      ++s.classes;
      s.class_sizes.push_back(static_cast<int>(c.instances.size()));
    }
  for (const auto& i : d.instances)
    if (i.kind == k) {
      ++s.instances;
      s.areas.push_back(i.area);
      if (k == TileKind::Discrete) s.fo_sizes.push_back(i.motions.size());
    }
  std::sort(s.areas.begin(), s.areas.end());
  std::sort(s.fo_sizes.begin(), s.fo_sizes.end());
  std::sort(s.class_sizes.begin(), s.class_sizes.end());
  return s;
}

inline double total_area(const Decomposition& d) {
  double a = 0;
  for (const auto& i : d.instances) a += i.area;
  return a;
}

// Sum of the triangle areas |(b - a) x (c - a)| / 2; each |.|^2 is exact, only the sqrt is double.
inline double surface_area(const Scene& s) {
  double a = 0;
  const auto& V = s.vertices();
  for (const auto& t : s.triangles()) {
    Vec3 n = microtiles::cross(V[t[1]] - V[t[0]], V[t[2]] - V[t[0]]);
    a += std::sqrt(microtiles::norm2(n).get_d()) / 2;
  }
  return a;
}

// Element-wise comparison of two sorted lists of areas; returns the largest difference (or +inf
// when the lengths differ).
inline double max_area_diff(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return HUGE_VAL;
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}

// Two decompositions of one point set (re-triangulated or moved): per kind the same class and
// instance counts, class sizes, F_o sizes and areas (arc areas are closed-form, see kArcTol).
inline void check_same_summaries(const Decomposition& ref, const Decomposition& d) {
  for (TileKind k : {TileKind::Planar, TileKind::Extrusion, TileKind::Discrete}) {
    KindSummary a = summary(ref, k), b = summary(d, k);
    CHECK(a.classes == b.classes);
    CHECK(a.instances == b.instances);
    CHECK(a.class_sizes == b.class_sizes);
    CHECK(a.fo_sizes == b.fo_sizes);
    CHECK(max_area_diff(a.areas, b.areas) <= 1e-9);
  }
  CHECK(ref.motions.size() == d.motions.size());  // the motions of the tiles (keep_named_motions)
}

// Two routes to the decomposition of one scene, compared without their numbering (the order of a
// cell's connected parts depends on how its region was built): the summaries, and every class as
// the sorted list of its instances' F_o sets (exact motions).
inline void check_same_classes(const Decomposition& ref, const Decomposition& d) {
  check_same_summaries(ref, d);
  auto structure = [](const Decomposition& x) {
    std::vector<std::pair<TileKind, std::vector<std::set<RigidMotion>>>> classes;
    for (const auto& c : x.classes) {
      std::vector<std::set<RigidMotion>> fos;
      for (int i : c.instances) fos.push_back(fo_set(x, x.instances[i]));
      std::sort(fos.begin(), fos.end());
      classes.emplace_back(c.kind, std::move(fos));
    }
    std::sort(classes.begin(), classes.end());
    return classes;
  };
  CHECK(structure(ref) == structure(d));
}

// d is ref's scene moved by M: its motions are exactly M T M^-1 for the motions T of ref (the
// motions of the tiles are intrinsic, whatever the candidate filters let through).
inline void check_conjugate_motions(const Decomposition& ref, const Decomposition& d, const RigidMotion& M) {
  const RigidMotion Mi = M.inverse();
  std::set<RigidMotion> want, got(d.motions.begin(), d.motions.end());
  for (const RigidMotion& T : ref.motions) want.insert(M * T * Mi);
  CHECK(got.size() == d.motions.size());
  CHECK(want == got);
}

inline std::vector<double> sorted(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v;
}

inline std::vector<double> repeat(double x, int n) { return std::vector<double>(static_cast<std::size_t>(n), x); }

inline std::vector<double> concat(std::initializer_list<std::vector<double>> parts) {
  std::vector<double> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}


// ---------------------------------------------------------------------------------------------
// Expected areas
//
// Polygonal (rational) areas are compared within kExactTol: the engine's double shoelace of exact
// rational vertices is accurate to ~1e-15. Areas bounded by conic arcs are transcendental; the
// engine (src/geometry/conic_regions.cpp, chart_area -> green_area) integrates each arc in closed form
// (centre, Cholesky factor, angles in doubles), accurate to ~1e-14 here. They are compared within
// kArcTol = 1e-9: a chord approximation (the former route, ~1e-7 per quarter circle of radius 1/4
// at its vertical tangent) would fail it, and it is far below the smallest pi term that tells two
// derivations apart (pi r^2 / 4 ~ 4.9e-2, r^2 - pi r^2 / 4 ~ 1.3e-2).
constexpr double kExactTol = 1e-9;
constexpr double kArcTol = 1e-9;

struct ExpectedArea {
  double value;
  double tol;
};
inline ExpectedArea exact(double v) { return {v, kExactTol}; }
inline ExpectedArea arc(double v) { return {v, kArcTol}; }

inline std::vector<ExpectedArea> times(ExpectedArea a, int n) {
  return std::vector<ExpectedArea>(static_cast<std::size_t>(n), a);
}
inline std::vector<ExpectedArea> join(std::initializer_list<std::vector<ExpectedArea>> parts) {
  std::vector<ExpectedArea> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  std::sort(out.begin(), out.end(), [](const ExpectedArea& a, const ExpectedArea& b) { return a.value < b.value; });
  return out;
}

// "" when the sorted engine areas match the sorted expectation element-wise, else a description.
inline std::string compare_areas(const std::vector<double>& got_unsorted, std::vector<ExpectedArea> want) {
  std::vector<double> got = sorted(got_unsorted);
  std::sort(want.begin(), want.end(), [](const ExpectedArea& a, const ExpectedArea& b) { return a.value < b.value; });
  std::string msg;
  auto list = [&] {
    std::string s = "got [";
    for (double g : got) s += std::to_string(g) + " ";
    s += "] want [";
    for (const auto& w : want) s += std::to_string(w.value) + " ";
    return s + "]";
  };
  if (got.size() != want.size()) return "count differs: " + list();
  for (std::size_t i = 0; i < got.size(); ++i)
    if (!(std::fabs(got[i] - want[i].value) <= want[i].tol)) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "area #%zu: got %.12g want %.12g (tol %g); ", i, got[i], want[i].value,
                    want[i].tol);
      msg += buf;
    }
  return msg.empty() ? msg : msg + list();
}

// ---------------------------------------------------------------------------------------------
// Group-like properties of F_o (SPEC §1: x in P_T, F_o(x) = {T : x in P_T}).
//
// For T in F_o(tau), T maps tau onto an instance tau' of the same class and
// F_o(tau') = F_o(tau) T^-1 = {U T^-1 : U in F_o(tau)} (because N_r(U x) = U N_r(x) =
// U T^-1 N_r(T x)). Hence U T^-1 is in the motion set (closure), T^-1 = id T^-1 is in F_o(tau'),
// and some instance of class(tau) has exactly that F_o. Returns "" or the first problems found.
inline std::string check_fo_algebra(const Decomposition& d) {
  std::string msg;
  auto idx = motion_index(d);
  std::map<std::vector<int>, std::vector<int>> by_fo;  // sorted F_o -> instances
  for (const auto& in : d.instances)
    if (in.kind == TileKind::Discrete) {
      std::vector<int> f = in.motions;
      std::sort(f.begin(), f.end());
      by_fo[f].push_back(in.id);
    }
  int problems = 0;
  for (const auto& in : d.instances) {
    if (in.kind != TileKind::Discrete) continue;
    for (int t : in.motions) {
      const RigidMotion Ti = d.motions.at(t).inverse();
      std::vector<int> target;
      bool closed = true;
      for (int u : in.motions) {
        auto it = idx.find(d.motions.at(u) * Ti);
        if (it == idx.end()) {
          closed = false;
          if (problems++ < 5)
            msg += "instance " + std::to_string(in.id) + ": U T^-1 not in motion set (T=" + std::to_string(t) +
                   ", U=" + std::to_string(u) + "); ";
          break;
        }
        target.push_back(it->second);
      }
      if (!closed) continue;
      std::sort(target.begin(), target.end());
      auto hit = by_fo.find(target);
      bool same_class = false;
      if (hit != by_fo.end())
        for (int j : hit->second)
          if (d.instances[j].cls == in.cls) same_class = true;
      if (!same_class && problems++ < 5)
        msg += "instance " + std::to_string(in.id) + ": no instance of its class has F_o(tau) T^-1 (T=" +
               std::to_string(t) + "); ";
    }
  }
  if (problems > 5) msg += "(" + std::to_string(problems) + " problems in all)";
  return msg;
}

// Within one discrete class all F_o are translates F_o(tau0) T^-1 (T in F_o(tau0)) and all
// instances are congruent, so they have the same |F_o| and the same area.
inline std::string check_discrete_classes(const Decomposition& d, double area_tol) {
  std::string msg;
  auto idx = motion_index(d);
  for (const auto& c : d.classes) {
    if (c.kind != TileKind::Discrete || c.instances.empty()) continue;
    const TileInstance& a = d.instances.at(c.instances[0]);
    std::set<std::vector<int>> translates;
    for (int t : a.motions) {
      const RigidMotion Ti = d.motions.at(t).inverse();
      std::vector<int> f;
      for (int u : a.motions) {
        auto it = idx.find(d.motions.at(u) * Ti);
        f.push_back(it == idx.end() ? -1 : it->second);
      }
      std::sort(f.begin(), f.end());
      translates.insert(f);
    }
    for (int i : c.instances) {
      const TileInstance& b = d.instances.at(i);
      std::vector<int> f = b.motions;
      std::sort(f.begin(), f.end());
      if (b.motions.size() != a.motions.size())
        msg += "class " + std::to_string(c.id) + ": |F_o| " + std::to_string(a.motions.size()) + " vs " +
               std::to_string(b.motions.size()) + "; ";
      else if (!translates.count(f))
        msg += "class " + std::to_string(c.id) + ": F_o of instance " + std::to_string(i) +
               " is no translate F_o(tau0) T^-1; ";
      if (!(std::fabs(a.area - b.area) <= area_tol))
        msg += "class " + std::to_string(c.id) + ": areas " + std::to_string(a.area) + " vs " +
               std::to_string(b.area) + "; ";
    }
  }
  return msg;
}

}  // namespace scenes
