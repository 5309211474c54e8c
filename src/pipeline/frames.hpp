// Frames and their alignment (SPEC §2.3), for generate_candidates (candidates.cpp): the frame
// record, the reach of each frame kind, and Builder, which aligns source frames with congruent
// targets (one copy per thread). Internal.
#pragma once
#include <algorithm>
#include <atomic>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <tuple>
#include <unordered_map>

#include "geometry/biquadratic.hpp"
#include "geometry/box_grid.hpp"
#include "util/cancel.hpp"
#include "util/parallel.hpp"
#include "util/splitmix64.hpp"
#include "microtiles/candidates.hpp"
#include "pipeline/motion_table.hpp"

namespace microtiles::candidates_detail {


inline bool intersect(const Box3& a, const Box3& b, Box3* out) {
  Box3 c;
  for (int k = 0; k < 3; ++k) {
    c.lo[k] = a.lo[k] > b.lo[k] ? a.lo[k] : b.lo[k];
    c.hi[k] = a.hi[k] < b.hi[k] ? a.hi[k] : b.hi[k];
    if (c.lo[k] > c.hi[k]) return false;
  }
  if (out) *out = c;
  return true;
}
inline Box3 segment_box(const Vec3& p, const Vec3& q) { return merge(box_of(p), box_of(q)); }

inline Rational clamp01(const Rational& x) { return x < 0 ? Rational(0) : (x > 1 ? Rational(1) : x); }

// Exact squared distance between segments [p0,p1] and [q0,q1] (closest points are rational).
inline Rational segment_distance2(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  Vec3 u = p1 - p0, v = q1 - q0, w = p0 - q0;
  Rational a = dot(u, u), b = dot(u, v), c = dot(v, v), d = dot(u, w), e = dot(v, w);
  Rational den = a * c - b * b;
  auto at = [&](const Rational& s, const Rational& t) { return norm2((p0 + s * u) - (q0 + t * v)); };
  Rational best = -1;
  auto consider = [&](const Rational& s, const Rational& t) {
    Rational dd = at(clamp01(s), clamp01(t));
    if (best < 0 || dd < best) best = dd;
  };
  if (sgn(den) != 0) {
    Rational s = (b * e - c * d) / den, t = (a * e - b * d) / den;
    if (s >= 0 && s <= 1 && t >= 0 && t <= 1) return at(s, t);
  }
  // Otherwise the minimum lies on the border of the parameter square.
  for (int k = 0; k < 2; ++k) {
    Rational s(k);
    consider(s, (b * s + e) / c);
    Rational t(k);
    consider((b * t - d) / a, t);
  }
  return best;
}

// A frame: anchor point plus ordered directions. kind 0: line-line (u0, u1 lines, foot = vector
// between the feet of the common perpendicular); kind 1: line-plane (u0 line, u1 normal);
// kind 2: plane-plane-plane (u0, u1, u2 normals).
struct Frame {
  int kind = 0;
  Vec3 anchor;
  Vec3 u[3];
  bool oriented_normal[3] = {false, false, false};  // normal sign is fixed (oriented planes)
  Vec3 foot;
  Box3 window;
  std::vector<Rational> key;  // exact invariants
  // The elements themselves: feature lines (index into Features::lines) and patches, in the
  // order of u[]: a motion must map each element onto its partner with positive overlap.
  int line[2] = {-1, -1};
  int patch[3] = {-1, -1, -1};
  // One ordering of each element set is enough on the source side: pairing it with every
  // ordering of the target frames yields every alignment.
  bool source = true;
  // For lines: bit 0 when the segment reaches beyond the anchor along +u, bit 1 along -u.
  int rays[2] = {3, 3};
  // Frames with the same kind, directions and orientation flags share one id: their
  // aligning rotations are the same.
  int direction = -1;
};

// ceil(x 2^16) / 2^16: a short upper bound (window corners enter every region computation).
inline Rational dyadic_up(const Rational& x) {
  mpz_class n = x.get_num() << 16, q;
  mpz_cdiv_q(q.get_mpz_t(), n.get_mpz_t(), x.get_den_mpz_t());
  Rational out(q, mpz_class(1) << 16);
  out.canonicalize();
  return out;
}

// |a_k| / |a| for a rational vector a: a rational upper bound.
inline Rational unit_component_up(const Vec3& a, int k) { return sqrt_upper(a[k] * a[k] / norm2(a)); }

// Shrinks a frame's window to anchor ± e. e[k] bounds |x_k - anchor_k| over the points x within r
// of all the frame's elements (taken as whole lines and planes), so the window stays a superset
// of where the frame can pin a motion down; with oblique elements the boxes of the elements grown
// by r are far larger. False when nothing is left.
inline bool clip_to_reach(Box3& window, const Vec3& anchor, const std::array<Rational, 3>& e) {
  Vec3 lo = anchor, hi = anchor;
  for (int k = 0; k < 3; ++k) {
    const Rational ek = dyadic_up(e[k]);
    lo[k] -= ek;
    hi[k] += ek;
  }
  return intersect(window, Box3{lo, hi}, &window);
}

// Two non-parallel lines through the anchor's neighbourhood, directions u, v. In the plane of
// u, v the points within r of both project into the rhombus with vertices ±α u ± β v,
// α = r|v|/√G, β = r|u|/√G, G = |u|²|v|² - (u.v)²; across it they stay within r.
inline std::array<Rational, 3> line_line_reach(const Vec3& u, const Vec3& v, const Rational& r_up) {
  const Rational G = norm2(u) * norm2(v) - dot(u, v) * dot(u, v);
  const Rational a = r_up * sqrt_upper(norm2(v) / G), b = r_up * sqrt_upper(norm2(u) / G);
  const Vec3 n = cross(u, v);
  std::array<Rational, 3> e;
  for (int k = 0; k < 3; ++k) e[k] = a * abs(u[k]) + b * abs(v[k]) + r_up * unit_component_up(n, k);
  return e;
}

// A line (direction u) and a plane (normal n) meeting at the anchor at angle φ: a point within r
// of both is s û + e with e ⊥ u, |e| < r and |s| sin φ < r (1 + cos φ).
inline std::array<Rational, 3> line_plane_reach(const Vec3& u, const Vec3& n, const Rational& r_up) {
  const Rational sin2 = dot(u, n) * dot(u, n) / (norm2(u) * norm2(n));
  const Rational s = r_up * (1 + sqrt_upper(1 - sin2)) * sqrt_upper(1 / sin2);
  std::array<Rational, 3> e;
  for (int k = 0; k < 3; ++k) {
    const Rational c2 = u[k] * u[k] / norm2(u);
    e[k] = s * sqrt_upper(c2) + r_up * sqrt_upper(1 - c2);
  }
  return e;
}

// Three planes with independent normals n_i: x - anchor = Σ_i b_i m_i with b_i = n_i.(x - anchor),
// |b_i| < r |n_i|, and m_a = (n_b x n_c) / det etc. the columns of the inverse normal matrix.
inline std::array<Rational, 3> plane_triple_reach(const Vec3& na, const Vec3& nb, const Vec3& nc, const Rational& r_up) {
  const Rational det = dot(na, cross(nb, nc));
  const std::array<std::pair<Vec3, Vec3>, 3> cols{{{cross(nb, nc), na}, {cross(nc, na), nb}, {cross(na, nb), nc}}};
  std::array<Rational, 3> e{0, 0, 0};
  for (const auto& [m, n] : cols) {
    const Rational len = r_up * sqrt_upper(norm2(n)) / abs(det);
    for (int k = 0; k < 3; ++k) e[k] += len * abs(m[k]);
  }
  return e;
}

inline int ray_mask(const FeatureLine& L, const Vec3& u, const Vec3& anchor) {
  Rational a = dot(anchor, u), p = dot(L.p, u), q = dot(L.q, u);
  Rational hi = p > q ? p : q, lo = p > q ? q : p;
  return (hi > a ? 1 : 0) | (lo < a ? 2 : 0);
}

inline Rational cos2(const Vec3& a, const Vec3& b) {
  Rational d = dot(a, b);
  return d * d / (norm2(a) * norm2(b));
}

// floor and ceil of x * 2^24, or the whole range when that does not fit: exact integer bounds
// that decide most comparisons of two numbers without GMP (see less()).
struct Fix {
  long lo = std::numeric_limits<long>::min(), hi = std::numeric_limits<long>::max();
};
inline Fix fix_of(const Rational& x) {
  mpz_class n(x.get_num()), q, r;
  mpz_mul_2exp(n.get_mpz_t(), n.get_mpz_t(), 24);
  mpz_fdiv_qr(q.get_mpz_t(), r.get_mpz_t(), n.get_mpz_t(), x.get_den_mpz_t());
  Fix f;
  if (mpz_sizeinbase(q.get_mpz_t(), 2) < 62) {
    f.lo = q.get_si();
    f.hi = f.lo + (sgn(r) != 0 ? 1 : 0);
  }
  return f;
}
// x < y, exactly: on the bounds when they separate x and y, otherwise on the rationals.
inline bool less(const Fix& fx, const Rational& x, const Fix& fy, const Rational& y) {
  if (fx.hi < fy.lo) return true;
  if (fx.lo >= fy.hi) return false;
  return x < y;
}

struct Builder {
  const CandidateOptions& opt;
  const Scene& scene;
  const Features& f;
  const std::vector<PlanePatch>& patches;
  // Per feature line: the in-face directions (perpendicular to the line) of its adjacent faces,
  // when they are the same along the whole line; empty otherwise.
  std::vector<std::vector<Vec3>> halfplanes;
  Rational r_up;  // rational upper bound of r
  long long irrational = 0, unresolved = 0, alignments = 0;
  // Found motions as (rotation id, translation) -> the source frames generating them.
  std::vector<RigidMotion> rotation_table;
  std::map<std::array<Rational, 9>, int> rotation_ids;
  struct FoundHash {
    size_t operator()(const std::pair<int, Vec3>& k) const {
      uint64_t h = splitmix64(static_cast<uint64_t>(k.first));
      for (int c = 0; c < 3; ++c) h = mix_rational(h, k.second[c]);
      return static_cast<size_t>(h);
    }
  };
  // (Hashed: millions of alignments land on a few hundred thousand motions.)
  std::unordered_map<std::pair<int, Vec3>, std::vector<int>, FoundHash> found;
  const std::vector<Frame>* all_frames = nullptr;

  // The integer route of the translations (decimal input gives it): every anchor times one
  // common denominator D is an int64 vector (anchor_D, empty when they do not fit), a rotation is
  // N / q with integers below 2^40, and t = B.anchor - R A.anchor is then found as the exact
  // int128 vector q D t and hashed without GMP; settle_found() turns the distinct ones into
  // rationals once. Repetition makes the pairs quadratic and the motions far fewer.
  mpz_class anchor_den = 1;
  std::vector<std::array<int64_t, 3>> anchor_D;  // per frame
  std::vector<std::optional<IntegerRotation>> int_rotation;  // per rotation_table entry
  using IntKey = LatticeMotionKey;  // t = q D t
  // (rotation, q D t) -> source frames.
  struct IntFound {
    LatticeMotionIndex index;
    std::vector<std::vector<int>> lists;  // per key
    std::vector<int>& operator[](const IntKey& k) {
      const auto [id, added] = index.insert(k);
      if (added) lists.emplace_back();
      return lists[size_t(id)];
    }
  } found_int;

  // D and the scaled anchors, when every one fits in 62 bits.
  void scale_anchors(const std::vector<Frame>& frames) {
    std::vector<const Vec3*> anchors;
    anchors.reserve(frames.size());
    for (const Frame& fr : frames) anchors.push_back(&fr.anchor);
    if (std::optional<IntegerLattice> lattice = integer_lattice(anchors)) {
      anchor_den = std::move(lattice->D);
      anchor_D = std::move(lattice->scaled);
    }
  }
  // The integer route's motions as rationals, joined to those found on the rational route.
  void settle_found() {
    for (size_t e = 0; e < found_int.index.keys().size(); ++e) {
      const IntKey& k = found_int.index.keys()[e];
      std::vector<int>& sources = found_int.lists[e];
      const mpz_class den = int_rotation[size_t(k.rotation)]->q * anchor_den;
      Vec3 t;
      for (int c = 0; c < 3; ++c) {
        t[c] = Rational(int128_to_mpz(k.t[c]), den);
        t[c].canonicalize();
      }
      auto [into, fresh] = found.try_emplace({k.rotation, std::move(t)});
      if (fresh) into->second = std::move(sources);
      else into->second.insert(into->second.end(), sources.begin(), sources.end());
    }
    found_int = {};  // its memory back now, not at the end of the stage
  }

  // Everything the pair tests compare, relative to the frame's anchor: a motion aligning A with B
  // has translation B.anchor - R A.anchor, so "R X + t against Y" becomes "R X - R A.anchor
  // against Y - B.anchor" and a pair is decided by comparisons alone. Directions and half-plane
  // sets are interned.
  std::map<Vec3, int> vector_ids;
  std::map<std::vector<int>, int> set_ids;
  int vector_id(const Vec3& v, bool insert) {
    auto it = vector_ids.find(v);
    if (it != vector_ids.end()) return it->second;
    if (!insert) return -2;
    return vector_ids.emplace(v, static_cast<int>(vector_ids.size())).first->second;
  }
  // Id of a set of (normalised) half-plane directions; -1 for the empty set (no constraint), -2
  // when the set occurs on no frame.
  int halfplane_set(const std::vector<Vec3>& dirs, bool insert) {
    if (dirs.empty()) return -1;
    std::vector<int> ids;
    for (const Vec3& d : dirs) {
      const Vec3 c = canonical_direction(d);
      const int id = vector_id(sgn(dot(c, d)) < 0 ? -c : c, insert);
      if (id < 0) return -2;
      ids.push_back(id);
    }
    std::sort(ids.begin(), ids.end());
    auto it = set_ids.find(ids);
    if (it != set_ids.end()) return it->second;
    if (!insert) return -2;
    return set_ids.emplace(std::move(ids), static_cast<int>(set_ids.size())).first->second;
  }
  struct Relative {
    Rational lo[2], hi[2];  // line extents along the (partner) line direction
    int half[2] = {-1, -1};
    Box3 patch[3];
    int foot = -1;
    // Integer bounds of the same numbers: most pairs are decided on them (see less()).
    Fix flo[2], fhi[2], fpatch_lo[3][3], fpatch_hi[3][3];
    void fix_bounds() {
      for (int i = 0; i < 2; ++i) {
        flo[i] = fix_of(lo[i]);
        fhi[i] = fix_of(hi[i]);
      }
      for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 3; ++c) {
          fpatch_lo[i][c] = fix_of(patch[i].lo[c]);
          fpatch_hi[i][c] = fix_of(patch[i].hi[c]);
        }
    }
  };
  std::vector<Relative> targets;  // per frame, as the target of an alignment

  // The rotations that align the directions of A with those of B (every sign choice the
  // orientation allows), cached: repetitive scenes have a few direction sets and thousands of
  // frames. nullopt when the length ratios are irrational.
  struct Rotation {
    int s0, s1;
    RigidMotion R;
    bool axis_permuting;  // a signed permutation: rotated boxes of axis-parallel patches stay tight
    int id;               // into rotation_table
  };
  std::map<std::pair<int, int>, std::optional<std::vector<Rotation>>> rotations;
  const std::optional<std::vector<Rotation>>& alignments_of(const Frame& A, const Frame& B) {
    const std::pair<int, int> key{A.direction, B.direction};
    auto it = rotations.find(key);
    if (it != rotations.end()) return it->second;
    std::optional<std::vector<Rotation>> out;
    auto l0 = exact_sqrt(norm2(A.u[0]) / norm2(B.u[0]));
    auto l1 = exact_sqrt(norm2(A.u[1]) / norm2(B.u[1]));
    if (l0 && l1) {
      out.emplace();
      for (int proper = 1; proper >= (opt.reflections ? 0 : 1); --proper)
        for (int s0 : {1, -1})
          for (int s1 : {1, -1}) {
            if (s0 < 0 && (A.oriented_normal[0] || B.oriented_normal[0])) continue;
            if (s1 < 0 && (A.oriented_normal[1] || B.oriented_normal[1])) continue;
            auto m = rotation_mapping(A.u[0], A.u[1], Rational(s0 * *l0) * B.u[0], Rational(s1 * *l1) * B.u[1],
                                      proper == 1);
            if (!m) continue;
            if (A.kind == 2) {
              Vec3 img = m->rotate(A.u[2]);
              if (!parallel(img, B.u[2])) continue;
              if ((A.oriented_normal[2] || B.oriented_normal[2]) && sgn(dot(img, B.u[2])) < 0) continue;
            }
            const int id = rotation_ids.emplace(m->R, static_cast<int>(rotation_table.size())).first->second;
            if (id == static_cast<int>(rotation_table.size())) {
              rotation_table.push_back(*m);
              int_rotation.push_back(integer_rotation(m->R));
            }
            out->push_back({s0, s1, *m, m->is_signed_permutation(), id});
          }
    }
    return rotations.emplace(key, std::move(out)).first->second;
  }

  // A source frame's elements rotated by one of its aligning rotations (no translation yet):
  // computed once per source frame and rotation, then tested against every target frame.
  struct Rotated {
    Vec3 anchor;
    std::optional<std::array<__int128, 3>> anchor_qD;  // N (D A.anchor) = q D R A.anchor, on the integer route
    std::vector<std::array<Vec3, 3>> faces[3];  // the rotated near_faces of each patch
    Relative rel;  // the rotated elements relative to the rotated anchor, against B's directions
  };
  const Frame* source = nullptr;
  std::map<const Rotation*, Rotated> rotated;
  const Rotated& rotated_source(const Frame& A, const Frame& B, const Rotation& rot) {
    if (source != &A) {
      rotated.clear();
      source = &A;
    }
    auto it = rotated.find(&rot);
    if (it != rotated.end()) return it->second;
    const RigidMotion& R = rot.R;
    Rotated x;
    x.anchor = R.rotate(A.anchor);
    if (!anchor_D.empty() && int_rotation[size_t(rot.id)]) {
      const auto& N = int_rotation[size_t(rot.id)]->N;
      const auto& a = anchor_D[size_t(&A - all_frames->data())];
      std::array<__int128, 3> y{};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) y[i] += static_cast<__int128>(N[3 * i + j]) * a[j];
      x.anchor_qD = y;
    }
    // B stands for every target of this rotation: they share its directions.
    for (int i = 0; i < 2; ++i) {
      if (A.line[i] < 0) continue;
      const FeatureLine& L = f.lines[A.line[i]];
      const Vec3& d = f.lines[B.line[i]].dir;
      extent(dot(R.rotate(L.p) - x.anchor, d), dot(R.rotate(L.q) - x.anchor, d), &x.rel.lo[i], &x.rel.hi[i]);
      std::vector<Vec3> half;
      for (const Vec3& h : halfplanes[A.line[i]]) half.push_back(R.rotate(h));
      x.rel.half[i] = halfplane_set(half, false);
    }
    for (int i = 0; i < 3; ++i) {
      if (A.patch[i] < 0) continue;
      // bounded by the rotated box of the patch's box
      const Box3 b = image_box(patches[A.patch[i]].box, [&](const Vec3& p) { return R.rotate(p); });
      x.rel.patch[i] = {b.lo - x.anchor, b.hi - x.anchor};
      if (!rot.axis_permuting)
        for (int t : near_faces(A, i)) {
          const auto& tri = scene.triangles()[t];
          x.faces[i].push_back({R.rotate(scene.vertices()[tri[0]]), R.rotate(scene.vertices()[tri[1]]),
                                R.rotate(scene.vertices()[tri[2]])});
        }
    }
    if (A.kind == 0) x.rel.foot = vector_id(R.rotate(A.foot), false);
    x.rel.fix_bounds();
    return rotated.emplace(&rot, std::move(x)).first->second;
  }
  static void extent(Rational a, Rational b, Rational* lo, Rational* hi) {
    if (b < a) std::swap(a, b);
    *lo = std::move(a);
    *hi = std::move(b);
  }
  Relative target_data(const Frame& B) {
    Relative r;
    for (int i = 0; i < 2; ++i) {
      if (B.line[i] < 0) continue;
      const FeatureLine& L = f.lines[B.line[i]];
      const Rational a = dot(B.anchor, L.dir);
      extent(dot(L.p, L.dir) - a, dot(L.q, L.dir) - a, &r.lo[i], &r.hi[i]);
      r.half[i] = halfplane_set(halfplanes[B.line[i]], true);
    }
    for (int i = 0; i < 3; ++i)
      if (B.patch[i] >= 0) r.patch[i] = {patches[B.patch[i]].box.lo - B.anchor, patches[B.patch[i]].box.hi - B.anchor};
    if (B.kind == 0) r.foot = vector_id(B.foot, true);
    r.fix_bounds();
    return r;
  }
  // The element tests of a pair on relative data: T(line) and its partner share a piece of
  // positive length, T maps the line's half-planes onto its partner's, and the box of T(patch)
  // (the rotated box of the patch's box) meets the partner's box in two dimensions (necessary
  // for a 2D overlap).
  static bool relative_overlap(const Frame& A, const Relative& a, const Relative& b) {
    for (int i = 0; i < 2; ++i) {
      if (A.line[i] < 0) continue;
      if (a.half[i] != -1 && b.half[i] != -1 && a.half[i] != b.half[i]) return false;
      // max(lo) < min(hi), each extent being lo <= hi.
      if (!less(a.flo[i], a.lo[i], b.fhi[i], b.hi[i]) || !less(b.flo[i], b.lo[i], a.fhi[i], a.hi[i]) ||
          !less(a.flo[i], a.lo[i], a.fhi[i], a.hi[i]) || !less(b.flo[i], b.lo[i], b.fhi[i], b.hi[i]))
        return false;
    }
    for (int i = 0; i < 3; ++i) {
      if (A.patch[i] < 0) continue;
      int positive = 0;
      for (int c = 0; c < 3; ++c) {
        const Fix &fal = a.fpatch_lo[i][c], &fah = a.fpatch_hi[i][c], &fbl = b.fpatch_lo[i][c], &fbh = b.fpatch_hi[i][c];
        const Rational &al = a.patch[i].lo[c], &ah = a.patch[i].hi[c], &bl = b.patch[i].lo[c], &bh = b.patch[i].hi[c];
        // The boxes' sides [al, ah] and [bl, bh] (al <= ah, bl <= bh) meet, in more than a point?
        if (less(fbh, bh, fal, al) || less(fah, ah, fbl, bl)) return false;
        if (less(fal, al, fbh, bh) && less(fbl, bl, fah, ah) && less(fal, al, fah, ah) && less(fbl, bl, fbh, bh))
          ++positive;
      }
      if (positive < 2) return false;
    }
    return true;
  }

  // The faces of a frame's patch i that a point of its window can see within r (box test): only
  // they can carry the patch's part of N_r(x). Cached per frame.
  std::map<std::pair<const Frame*, int>, std::vector<int>> near_face_cache;
  const std::vector<int>& near_faces(const Frame& F, int i) {
    auto it = near_face_cache.find({&F, i});
    if (it != near_face_cache.end()) return it->second;
    const Box3 reach = inflate(F.window, r_up);
    std::vector<int> out;
    for (int t : patches[F.patch[i]].faces) {
      const auto& tri = scene.triangles()[t];
      const auto& V = scene.vertices();
      if (boxes_meet(merge(merge(box_of(V[tri[0]]), box_of(V[tri[1]])), box_of(V[tri[2]])), reach)) out.push_back(t);
    }
    return near_face_cache.emplace(std::make_pair(&F, i), std::move(out)).first->second;
  }

  // Two coplanar triangles (plane normal n) share interior points: no edge normal separates
  // their projections (touching intervals separate).
  static bool triangles_overlap(const std::array<Vec3, 3>& P, const std::array<Vec3, 3>& Q, const Vec3& n) {
    for (const auto* T : {&P, &Q})
      for (int e = 0; e < 3; ++e) {
        const Vec3 m = cross((*T)[(e + 1) % 3] - (*T)[e], n);
        Rational plo = dot(m, P[0]), phi = plo, qlo = dot(m, Q[0]), qhi = qlo;
        for (int k = 1; k < 3; ++k) {
          const Rational p = dot(m, P[k]), q = dot(m, Q[k]);
          if (p < plo) plo = p;
          if (p > phi) phi = p;
          if (q < qlo) qlo = q;
          if (q > qhi) qhi = q;
        }
        if (phi <= qlo || qhi <= plo) return false;
      }
    return true;
  }
  // Exact version of patches_overlap for rotations that are not signed permutations (their
  // rotated boxes are loose): a near face of A's patch, moved by T, overlaps a near face of B's
  // partner patch in two dimensions. A motion in F_o(x) maps N_r(x) on the patch's plane onto S,
  // so some such pair of faces (of the patches actually met there) overlaps.
  bool faces_overlap(const Frame& A, const Frame& B, const Rotated& x, const Vec3& t) {
    for (int i = 0; i < 3; ++i) {
      if (A.patch[i] < 0) continue;
      const Vec3& n = f.planes[patches[B.patch[i]].plane].n;
      const std::vector<int>& target = near_faces(B, i);
      bool found = false;
      for (const auto& rf : x.faces[i]) {
        const std::array<Vec3, 3> moved{rf[0] + t, rf[1] + t, rf[2] + t};
        for (int g : target) {
          const auto& tri = scene.triangles()[g];
          const auto& V = scene.vertices();
          if (triangles_overlap(moved, {V[tri[0]], V[tri[1]], V[tri[2]]}, n)) {
            found = true;
            break;
          }
        }
        if (found) break;
      }
      if (!found) return false;
    }
    return true;
  }

  // An alignment whose rotation is irrational cannot be represented (SPEC §3). It is built in
  // Q(sqrt alpha, sqrt beta), alpha and beta the squared length ratios, and put through the same
  // necessary tests as a rational one (rays, foot, element overlaps); only the alignments that
  // pass might be r-symmetries, and they make the result incomplete.
  void align_irrational(const Frame& A, const Frame& B) {
    using F = BiquadraticField;
    const F K{norm2(A.u[0]) / norm2(B.u[0]), norm2(A.u[1]) / norm2(B.u[1])};
    const Vec3 w = cross(A.u[0], A.u[1]), r0 = cross(A.u[1], w), r1 = cross(w, A.u[0]), c = cross(B.u[0], B.u[1]);
    const Rational det = norm2(w);
    auto flip = [](int m, int s) { return s > 0 ? m : ((m & 1) << 1) | ((m & 2) >> 1); };
    for (int proper = 1; proper >= (opt.reflections ? 0 : 1); --proper)
      for (int s0 : {1, -1})
        for (int s1 : {1, -1}) {
          if (s0 < 0 && (A.oriented_normal[0] || B.oriented_normal[0])) continue;
          if (s1 < 0 && (A.oriented_normal[1] || B.oriented_normal[1])) continue;
          // R u0 = s0 sqrt(alpha) B.u0 and R u1 = s1 sqrt(beta) B.u1 keep the angle only when
          // s0 s1 sqrt(alpha beta) B.u0.B.u1 = A.u0.A.u1 (the bucket fixes it up to sign).
          if (K.sign({-dot(A.u[0], A.u[1]), 0, 0, s0 * s1 * dot(B.u[0], B.u[1])}) != 0) continue;
          // R = (a r0^T + b r1^T + c' w^T) / det as in rotation_mapping, a = s0 sqrt(alpha) B.u0,
          // b = s1 sqrt(beta) B.u1, c' = +-(a x b).
          std::array<F::Number, 9> R;
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
              R[3 * i + j] = {0, s0 * B.u[0][i] * r0[j] / det, s1 * B.u[1][i] * r1[j] / det,
                              (proper ? 1 : -1) * s0 * s1 * c[i] * w[j] / det};
          auto rotate = [&](const Vec3& v) {
            F::Vector out;
            for (int i = 0; i < 3; ++i)
              out[i] = F::add(F::add(F::scale(v[0], R[3 * i]), F::scale(v[1], R[3 * i + 1])), F::scale(v[2], R[3 * i + 2]));
            return out;
          };
          if (A.kind == 2) {
            const F::Vector img = rotate(A.u[2]), b2 = F::rational(B.u[2]);
            if (!K.is_zero(K.cross(img, b2))) continue;
            if ((A.oriented_normal[2] || B.oriented_normal[2]) && K.sign(K.dot(img, b2)) < 0) continue;
          }
          ++irrational;
          if (A.line[0] >= 0 && (flip(A.rays[0], s0) & B.rays[0]) == 0) continue;
          if (A.line[1] >= 0 && (flip(A.rays[1], s1) & B.rays[1]) == 0) continue;
          if (A.kind == 0 && !K.is_zero(F::sub(rotate(A.foot), F::rational(B.foot)))) continue;
          const F::Vector t = F::sub(F::rational(B.anchor), rotate(A.anchor));
          if (irrational_elements_overlap(K, A, B, rotate, t)) ++unresolved;
        }
  }
  template <class Rotate>
  bool irrational_elements_overlap(const BiquadraticField& K, const Frame& A, const Frame& B, const Rotate& rotate,
                                   const BiquadraticField::Vector& t) const {
    using F = BiquadraticField;
    auto less = [&](const F::Number& x, const F::Number& y) { return K.compare(x, y) < 0; };
    for (int i = 0; i < 2; ++i) {
      if (A.line[i] < 0) continue;
      const FeatureLine &a = f.lines[A.line[i]], &b = f.lines[B.line[i]];
      const F::Vector d = F::rational(b.dir);
      F::Number a0 = K.dot(F::add(rotate(a.p), t), d), a1 = K.dot(F::add(rotate(a.q), t), d);
      if (less(a1, a0)) std::swap(a0, a1);
      Rational b0 = dot(b.p, b.dir), b1 = dot(b.q, b.dir);
      if (b1 < b0) std::swap(b0, b1);
      const F::Number lo = less(a0, F::rational(b0)) ? F::rational(b0) : a0;
      const F::Number hi = less(F::rational(b1), a1) ? F::rational(b1) : a1;
      if (!less(lo, hi)) return false;
      const auto &ha = halfplanes[A.line[i]], &hb = halfplanes[B.line[i]];
      if (ha.empty() || hb.empty()) continue;
      if (ha.size() != hb.size()) return false;
      for (const Vec3& h : ha) {
        const F::Vector img = rotate(h);
        bool found = false;
        for (const Vec3& g : hb) {
          const F::Vector gg = F::rational(g);
          if (K.is_zero(K.cross(img, gg)) && K.sign(K.dot(img, gg)) > 0) found = true;
        }
        if (!found) return false;
      }
    }
    for (int i = 0; i < 3; ++i) {
      if (A.patch[i] < 0) continue;
      const Box3 &a = patches[A.patch[i]].box, &o = patches[B.patch[i]].box;
      int positive = 0;
      for (int k = 0; k < 3; ++k) {
        // The k-range of T(box of the patch): over its 8 corners.
        F::Number lo, hi;
        for (int corner = 0; corner < 8; ++corner) {
          const Vec3 p((corner & 1) ? a.hi.x : a.lo.x, (corner & 2) ? a.hi.y : a.lo.y, (corner & 4) ? a.hi.z : a.lo.z);
          const F::Number x = F::add(rotate(p)[k], t[k]);
          if (corner == 0 || less(x, lo)) lo = x;
          if (corner == 0 || less(hi, x)) hi = x;
        }
        const F::Number l = less(lo, F::rational(o.lo[k])) ? F::rational(o.lo[k]) : lo;
        const F::Number h = less(F::rational(o.hi[k]), hi) ? F::rational(o.hi[k]) : hi;
        if (less(h, l)) return false;
        if (less(l, h)) ++positive;
      }
      if (positive < 2) return false;
    }
    return true;
  }

  // Every alignment of source frame a with the frames `group` (one direction id, one bucket).
  void align(int a, const std::vector<int>& group) {
    const std::vector<Frame>& frames = *all_frames;
    const Frame& A = frames[a];
    const auto& rots = alignments_of(A, frames[group[0]]);
    if (!rots) {
      for (int b : group) align_irrational(A, frames[b]);
      return;
    }
    // A ray of each source line must land on a ray of its partner (cheap necessary test for the
    // overlaps checked next).
    auto flip = [](int m, int s) { return s > 0 ? m : ((m & 1) << 1) | ((m & 2) >> 1); };
    for (const Rotation& rot : *rots) {
      const int ray0 = A.line[0] >= 0 ? flip(A.rays[0], rot.s0) : 3, ray1 = A.line[1] >= 0 ? flip(A.rays[1], rot.s1) : 3;
      const Rotated* x = nullptr;
      for (int b : group) {
        const Frame& B = frames[b];
        if (A.line[0] >= 0 && (ray0 & B.rays[0]) == 0) continue;
        if (A.line[1] >= 0 && (ray1 & B.rays[1]) == 0) continue;
        if (!x) x = &rotated_source(A, B, rot);
        const Relative& tb = targets[b];
        if (A.kind == 0 && x->rel.foot != tb.foot) continue;
        if (!relative_overlap(A, x->rel, tb)) continue;
        // A source's alignments are found together: a motion it generates twice is kept once.
        auto add = [a](std::vector<int>& sources) {
          if (sources.empty() || sources.back() != a) sources.push_back(a);
        };
        if (rot.axis_permuting && x->anchor_qD) {
          const int64_t q = int_rotation[size_t(rot.id)]->q;
          const auto& b_D = anchor_D[size_t(b)];
          IntKey key{rot.id, {}};
          for (int c = 0; c < 3; ++c) key.t[c] = static_cast<__int128>(q) * b_D[c] - (*x->anchor_qD)[c];
          ++alignments;
          add(found_int[key]);
          continue;
        }
        Vec3 t = B.anchor - x->anchor;
        if (!rot.axis_permuting && !faces_overlap(A, B, *x, t)) continue;
        ++alignments;
        add(found[{rot.id, std::move(t)}]);
      }
    }
  }
};

// Edge-connected components of coplanar faces (split by orientation under `oriented`).
inline std::vector<PlanePatch> plane_patches(const Scene& scene, const Features& f, bool oriented) {
  const auto& T = scene.triangles();
  const auto& V = scene.vertices();
  std::vector<int> parent(T.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  std::map<std::pair<int, int>, std::vector<int>> edge_faces;
  for (int i = 0; i < static_cast<int>(T.size()); ++i)
    for (int k = 0; k < 3; ++k) {
      int a = T[i][k], b = T[i][(k + 1) % 3];
      edge_faces[{std::min(a, b), std::max(a, b)}].push_back(i);
    }
  for (auto& [e, faces] : edge_faces)
    for (size_t i = 0; i < faces.size(); ++i)
      for (size_t j = i + 1; j < faces.size(); ++j) {
        int a = faces[i], b = faces[j];
        if (f.face_plane[a] != f.face_plane[b]) continue;
        if (oriented && f.face_side[a] != f.face_side[b]) continue;
        parent[find(a)] = find(b);
      }
  std::map<int, int> index;
  std::vector<PlanePatch> patches;
  for (int i = 0; i < static_cast<int>(T.size()); ++i) {
    int root = find(i);
    auto it = index.emplace(root, static_cast<int>(patches.size()));
    if (it.second) {
      PlanePatch p;
      p.plane = f.face_plane[i];
      p.side = oriented ? f.face_side[i] : 0;
      p.box = {V[T[i][0]], V[T[i][0]]};
      patches.push_back(p);
    }
    PlanePatch& p = patches[it.first->second];
    p.faces.push_back(i);
    for (int k = 0; k < 3; ++k) p.box = merge(p.box, box_of(V[T[i][k]]));
  }
  return patches;
}

// Point of the plane n.x = d nearest to... intersection of line p + s u with plane n.x = d.
inline Vec3 line_plane(const Vec3& p, const Vec3& u, const Vec3& n, const Rational& d) {
  Rational s = (d - dot(n, p)) / dot(n, u);
  return p + s * u;
}

// The half-plane signature of each feature line (see Builder::halfplanes). A motion that maps
// N_r(x) onto N_r(Tx) maps the faces along a line within r of x onto the faces along its image.
inline std::vector<std::vector<Vec3>> line_halfplanes(const Scene& scene, const Features& f) {
  const auto& V = scene.vertices();
  const auto& T = scene.triangles();
  std::vector<std::vector<Vec3>> out(f.lines.size());
  for (size_t l = 0; l < f.lines.size(); ++l) {
    const Vec3& d = f.lines[l].dir;
    std::set<Vec3> first;
    bool uniform = true;
    for (size_t k = 0; k < f.lines[l].edges.size(); ++k) {
      const FeatureEdge& e = f.edges[f.lines[l].edges[k]];
      std::set<Vec3> sig;
      for (int face : e.faces) sig.insert(in_face_direction(scene, e, face));
      if (k == 0)
        first = sig;
      else if (sig != first)
        uniform = false;
    }
    if (uniform) out[l].assign(first.begin(), first.end());
  }
  return out;
}


}  // namespace microtiles::candidates_detail
