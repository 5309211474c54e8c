// The pipeline of SPEC §2: features -> candidates -> slippage -> per-motion regions -> per-plane
// overlay -> instances -> classes. Geometry lives in conic_regions / polygon_sets.
#include "microtiles/decompose.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <cmath>
#include <iostream>
#include <map>
#include <mutex>
#include <numeric>
#include <optional>
#include <set>
#include <unistd.h>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <tuple>
#include <unordered_map>

#include "box_grid.hpp"
#include "cancel.hpp"
#include "core_sandbox.hpp"
#include "chart.hpp"
#include "engine_common.hpp"
#include "feature_events.hpp"
#include "parallel.hpp"
#include "pipeline/motion_table.hpp"
#include "conic_regions.hpp"
#include "microtiles/candidates.hpp"
#include "microtiles/features.hpp"
#include "polygon_sets.hpp"
#include "splitmix64.hpp"

namespace microtiles {

Rational radius_squared(const std::string& r_text) {
  auto r = parse_rational(r_text);
  if (!r && rational_problem(r_text) != "invalid number")
    throw InputError("invalid radius '" + r_text + "': " + rational_problem(r_text));
  if (!r) throw InputError("invalid radius '" + r_text + "': expected a decimal or p/q");
  if (sgn(*r) <= 0) throw InputError("invalid radius '" + r_text + "': r must be > 0");
  return *r * *r;
}

Rational radius_squared_relative(const std::string& factor_text, const Rational& diag2) {
  auto f = parse_rational(factor_text);
  if (!f && rational_problem(factor_text) != "invalid number")
    throw InputError("invalid --r-rel '" + factor_text + "': " + rational_problem(factor_text));
  if (!f) throw InputError("invalid --r-rel '" + factor_text + "': expected a decimal or p/q");
  if (sgn(*f) <= 0) throw InputError("invalid --r-rel '" + factor_text + "': must be > 0");
  return *f * *f * diag2;
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Progress of the long stages on stderr, only when stderr is a terminal (or MICROTILES_PROGRESS=1).
// Every report is also a point where Ctrl-C stops the run (src/cancel.hpp).
void progress(const std::string& what) {
  check_stop();
  static const bool on = isatty(2) || (std::getenv("MICROTILES_PROGRESS") && std::string(std::getenv("MICROTILES_PROGRESS")) == "1");
  if (on) std::cerr << "[microtiles] " << what << std::endl;
}



struct SheetKey {
  int plane;
  int side;
  bool operator<(const SheetKey& o) const { return plane != o.plane ? plane < o.plane : side < o.side; }
};

struct LocalBorder;

// Faces of S and of T^-1 S near a window, by (plane, side).
using FacesBySheet =
    std::map<std::pair<Plane, int>, std::pair<std::vector<std::array<Vec3, 3>>, std::vector<std::array<Vec3, 3>>>>;

struct Sheet {
  SheetKey key;
  PlaneChart chart;
  std::vector<int> faces;
  RatPolygonSet region;
  bool faces_disjoint = false;  // no two faces overlap in area (the region's area is their sum)
  Box3 box;          // 3D box of its faces
  P2 lo, hi;         // chart box of its region
  ConicRegion planar, discrete;
  std::vector<std::pair<Vec3, ConicRegion>> extrusion;  // per direction
  // Every slippage direction tried (extrusion or not), with the event points of the feature lines
  // along it near the sheet: Disc lies within r of the violators of each (Engine::delta_covers).
  struct SlipDirection {
    Vec3 d;
    std::vector<std::pair<Vec3, std::vector<int>>> points;  // with the feature edges ending there
  };
  std::vector<SlipDirection> directions;
  // overlay cells: region + sorted motion labels
  std::vector<std::pair<ConicRegion, std::vector<int>>> cells;
  long long covered_windows = 0, eroded_windows = 0;  // erosions decided by delta_covers / built
  int translated = 0;  // erosions found as translates (empty ones included)
  // The window regions of the motions and their keys. Once the cells are built nothing reads them
  // again, and they are freed (the castle kept every sheet's to the end and used ~10 GB; freed,
  // its peak is 3.9 GB).
  struct WindowCaches {
    // Disc ∩ W for the window boxes W seen on this sheet (shared by all motions with that window),
    // only the part of it left to compute when cells were carried in
    std::map<Box3, int> omega_ids;
    std::vector<ConicRegion> omegas;
    std::vector<std::vector<P2>> sections;  // W ∩ plane in chart coordinates, per omega
    std::vector<Box3> reaches;              // W grown by r_up, per omega
    std::vector<char> live;  // per omega: it meets the part of the discrete region left to compute
    std::vector<char> whole;  // per omega: that part holds all of Disc ∩ W (omegas hold only that part)
    std::map<int, ConicRegion> full_omegas;  // Disc ∩ W of the omegas that are not whole, once asked
    std::map<int, Box3> part_boxes;          // 3D boxes holding the omegas that are not whole
    // The connected parts of the part left (Sheet::remaining) and the carried cells, with chart
    // boxes holding them.
    std::vector<std::pair<ChartBox, ConicRegion>> parts;
    std::vector<std::pair<ChartBox, const ConicRegion*>> known_boxes;
    // Eroded window regions Disc ∩ W \ (Δ ⊕ B_r), keyed by the window and the exact Δ near it:
    // repetitive scenes give thousands of motions with the same partial match near one window.
    std::map<std::string, int> eroded_ids;
    std::vector<ConicRegion> eroded;
    std::vector<int> eroded_omega;  // per eroded region: the window (omega id) it lies in
    // The planned outcomes (SheetPlan steps) of a window: for other motions by the window and the
    // faces of T^-1 S near it, for signed permutations by the window and the pull-back id
    // (Engine::pullback_id).
    std::map<std::string, int> window_outcomes;
    std::map<std::array<int, 2>, int> pullback_outcomes;
    // (window size, sheet offset, shape of S around the window, pull-back id), all relative to the
    // corner of q = the window grown by r_up -> (step, that corner): congruent windows.
    using WindowShape = std::tuple<Vec3, Rational, int, int>;
    std::map<WindowShape, std::pair<int, Vec3>> window_shapes;
    int seen_in_part = 0, repeats_in_part = 0;  // shapes first eroded in part, and seen again
  };
  WindowCaches windows;
  // Whole cells carried here from sheets done before (F_o(T x) = F_o(x) T^-1, Engine::carry_cells),
  // by label set, in the order they came.
  std::map<std::vector<int>, ConicRegion> known;
  std::vector<const std::vector<int>*> known_order;  // keys of `known` (stable in a std::map)
  std::set<std::vector<int>> carried_labels;  // the label sets of the carried cells among `cells`
  // Until the cells are built: the discrete region minus the first `subtracted` cells of
  // known_order, and a 3D box holding it (none when it is empty); Engine::update_remaining.
  bool has_remaining = false;
  size_t subtracted = 0;
  ConicRegion remaining;
  std::optional<Box3> remaining_box;
  bool computed = false;     // overlay() has built the cells
  bool carry_clash = false;  // a computed cell had the labels of a carried one (joined, not carried on)
  // Per distinct rotation R of the motions: R n = sign * c (c canonical) and c . R o, o the
  // chart's origin (filled on first use).
  struct RotatedPlane {
    bool known = false;
    Vec3 c;
    int sign = 0;
    Rational offset;
  };
  std::vector<RotatedPlane> rotated;
};

struct Piece {
  int sheet;
  TileKind kind;
  std::vector<int> labels;  // discrete
  Vec3 dir;                 // extrusion
  ConicRegion region;
  int instance = -1;
};

// Per feature line: the border intervals (piece, interval) of the pieces whose plane holds it.
using LineBorders = std::vector<std::vector<std::pair<int, std::shared_ptr<ConicRegion::Interval>>>>;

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

// The faces of S and of T^-1 S near a window on one (plane, side), in that plane's chart.
struct PlaneFaces {
  PlaneChart chart;
  std::vector<std::array<P2, 3>> mine, moved;
};

// The entries of a FacesBySheet in their charts, each converted on first use.
class ChartFaces {
 public:
  explicit ChartFaces(const FacesBySheet& by) : planes_(by.size()) {
    for (auto it = by.begin(); it != by.end(); ++it) entries_.push_back(it);
  }
  size_t size() const { return entries_.size(); }
  const Plane& plane(size_t i) const { return entries_[i]->first.first; }
  size_t index_of(FacesBySheet::const_iterator it) const {
    return std::lower_bound(entries_.begin(), entries_.end(), it, [](auto x, auto y) { return x->first < y->first; }) -
           entries_.begin();
  }
  const PlaneFaces& at(size_t i) {
    if (!planes_[i]) {
      const PlaneChart ch(plane(i));
      planes_[i] = PlaneFaces{ch, in_chart(ch, entries_[i]->second.first), in_chart(ch, entries_[i]->second.second)};
    }
    return *planes_[i];
  }

 private:
  std::vector<FacesBySheet::const_iterator> entries_;
  std::vector<std::optional<PlaneFaces>> planes_;
};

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

// P_T on one sheet: the union of cached window regions (Disc ∩ W) where S and T^-1 S agree
// near W ("clean"), plus cached eroded window regions elsewhere. Both are shared by every motion
// that sees the same windows and the same Δ, so P_T is named by the two id lists.
constexpr int kCleanWindow = -2;
constexpr int kSeenInPart = -3;  // WindowCaches::window_shapes: seen once, eroded in part only

struct MotionRegion {
  std::vector<int> clean;   // ids into Sheet::omegas
  std::vector<int> eroded;  // ids into Sheet::eroded (non-empty regions only)
  bool operator<(const MotionRegion& o) const {
    return clean != o.clean ? clean < o.clean : eroded < o.eroded;
  }
};

// A window erosion in two halves: its exact rational input (Δ near the window,
// Engine::prepare_erosion), which any thread may build, and the conic erosion
// (Engine::finish_erosion) on the sheet's thread, in plan order.
struct ErosionJob {
  int omega_id;
  Box3 w;
  bool part;            // erode only the part of the window left (see Engine::prepare_erosion)
  int motion;           // T
  bool have_moved;      // `moved` holds T^-1 S near the window already
  std::vector<std::array<Vec3, 3>> moved;
  // Copied from the window caches when planned (they grow while the job is prepared): the
  // window's section of the sheet (whole windows), the box of the part left (parts).
  std::vector<P2> section;
  Box3 part_box;
  // The rational half: decided without a conic (nothing left; `covered` when delta_covers said
  // so), or the input to erode by and its cache key.
  bool nothing_left = false, covered = false;
  NearInput in;
  std::string key;
};

// The window regions of a sheet's motions as planned (Engine::plan_window) before any conic
// erosion: outcomes are steps, resolved in order (so that eroded ids come out as if each step ran
// when planned).
struct SheetPlan {
  enum class Kind { Erode, Translate, Cut };
  struct Step {
    Kind kind;
    int arg;  // Erode: the job; Translate, Cut: an earlier step (its outcome)
    int omega_id;
    Vec3 src_o, o;  // Translate: the corners of the source window and of this one
  };
  struct Motion {
    int m;
    std::vector<int> clean;                    // omega ids
    std::vector<std::pair<int, int>> windows;  // (omega id, step): the outcome of the step there
  };
  // A live window of a motion, and what it needs from S (Engine::query_window, no conic).
  struct Query {
    int m, omega_id;
    Box3 w, reach;       // the window, and grown by r_up
    bool permutes_axes;  // T is a signed permutation
    bool clean = false;  // T carries S ∩ q onto S ∩ T(q)
    int pullback = -1;   // signed permutations: the id of T^-1 (S ∩ T(q)) relative to q's corner,
    int around = -1;     // and the shape of S around the window
    std::vector<std::array<Vec3, 3>> moved;  // other motions: T^-1 S near q,
    std::string key;                         // and its text
  };
  // Read by helpers while more are added (see Engine::overlay()).
  StableVector<Query> queries;
  StableVector<ErosionJob> jobs;
  std::vector<Step> steps;
  std::vector<Motion> motions;
  double waited_seconds = 0, conic_seconds = 0;  // the erosions' rational and conic halves (progress)
  int erode(const Sheet::WindowCaches& windows, int omega_id, const Box3& w, bool part, int m,
            std::vector<std::array<Vec3, 3>>* moved = nullptr) {
    jobs.push_back({omega_id, w, part, m, moved != nullptr, moved ? std::move(*moved) : std::vector<std::array<Vec3, 3>>{},
                    part ? std::vector<P2>{} : windows.sections[omega_id], part ? windows.part_boxes.at(omega_id) : Box3{}});
    steps.push_back({Kind::Erode, static_cast<int>(jobs.size()) - 1, omega_id, {}, {}});
    return static_cast<int>(steps.size()) - 1;
  }
  int translate(int src, const Vec3& src_o, const Vec3& o, int omega_id) {
    steps.push_back({Kind::Translate, src, omega_id, src_o, o});
    return static_cast<int>(steps.size()) - 1;
  }
  int cut(int src, int omega_id) {
    steps.push_back({Kind::Cut, src, omega_id, {}, {}});
    return static_cast<int>(steps.size()) - 1;
  }
};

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

// The border of S ∩ q (Engine::local_border) and its shape: the border relative to the box's lower
// corner together with the box's size. Boxes with one shape hold translates of one piece of S.
struct LocalBorder {
  std::vector<std::array<Vec3, 4>> edges;
  int shape = -1;
};

// A border list moved by -corner (plane offsets included), appended to `out`.
void append_relative(const std::vector<std::array<Vec3, 4>>& border, const Vec3& corner,
                     std::vector<std::array<Vec3, 4>>& out) {
  for (const auto& e : border)
    out.push_back({e[0], Vec3(e[1].x - dot(e[0], corner), e[1].y, 0), e[2] - corner, e[3] - corner});
}

class Engine {
 public:
  Engine(const Scene& s, const Options& o) : scene_(s), opt_(o) {}
  Decomposition run();

 private:
  const Scene& scene_;
  const Options& opt_;
  Features F_;
  CandidateSet C_;
  Rational r_up_;
  std::vector<std::array<Vec3, 3>> tris_;
  std::vector<Box3> tri_boxes_;
  std::unique_ptr<BoxGrid> grid_;
  std::vector<Sheet> sheets_;
  bool faces_disjoint_ = false;  // no two faces of a sheet overlap in area (Sheet::faces_disjoint)
  std::map<SheetKey, int> sheet_index_;
  std::vector<std::pair<Vec3, Vec3>> feature_segments_;
  std::vector<Vec3> feature_dirs_;
  std::vector<std::vector<int>> face_edges_;  // per face: the feature edges (into feature_segments_) on it
  std::map<Vec3, std::vector<int>> edges_at_;  // per vertex: the feature edges ending there
  std::vector<std::vector<Vec3>> line_events_;  // event points per feature line
  std::map<Plane, int> plane_index_;
  std::vector<std::vector<int>> sheet_motions_;  // motions with a window meeting the sheet

  int sheet_of_face(int f) const {
    return sheet_index_.at({F_.face_plane[f], opt_.oriented ? F_.face_side[f] : 0});
  }
  void build_sheets();
  void compute_events();
  void slippage(Sheet& sh);
  NearInput faces_input(const std::vector<int>& faces) const;
  // P_T on a sheet, planned in three steps (plan_windows): its live windows (collect_windows, on
  // the sheet's thread: it builds the window regions), what each needs from S (query_window, on
  // any thread) and, from that, the erosions (plan_window, on the sheet's thread in order).
  void collect_windows(int m, int sheet, int target, const Box3* landing, SheetPlan& plan);
  void query_window(SheetPlan::Query& query);
  void plan_window(Sheet& sh, SheetPlan::Query& query, SheetPlan& plan);
  long long plan_windows(int sheet, SheetPlan& plan, TaskBatch& prepare);
  std::map<MotionRegion, std::vector<int>> run_plan(Sheet& sh, SheetPlan& plan, TaskBatch& prepare);
  std::vector<std::array<Vec3, 3>> moved_faces(const RigidMotion& Ti, const RigidMotion& T, const Box3& q) const;
  void update_remaining(Sheet& sh);
  int image_sheet(int sheet, int m);
  int image_sheet(int sheet, int m, const Sheet::RotatedPlane& rp) const;  // rp filled: safe on threads
  static Sheet::RotatedPlane rotated_plane(const Sheet& sh, const RigidMotion& T);
  void prepare_erosion(const Sheet& sh, ErosionJob& job) const;  // safe on any thread
  int finish_erosion(Sheet& sh, ErosionJob& job);
  HelpBoard help_;  // the rational halves of erosions, for idle threads of a wave
  bool delta_covers(const Sheet& sh, const Box3& q, const std::vector<int>& near, const FacesBySheet& by_sheet) const;
  int translated_outcome(Sheet& sh, int src, const Vec3& src_o, const Vec3& o, int omega_id);
  int add_outcome(Sheet& sh, ConicRegion region, int omega_id);
  const LocalBorder& local_border(const Box3& q);
  // Shared by the sheets (guarded): S ∩ q is a 3D notion, every sheet asks for the same boxes.
  std::mutex border_mutex_;
  std::map<Box3, LocalBorder> borders_;
  std::map<std::vector<std::array<Vec3, 4>>, int> shapes_;
  // Signed permutations: (rotation, shape of S ∩ q, shape of S ∩ T(q)) -> T maps one onto the
  // other (see LocalBorder). A 3D question: shared by the sheets (guarded).
  std::mutex clean_mutex_;
  std::map<std::array<int, 3>, bool> clean_shapes_;
  // Signed permutations: T^-1 (S ∩ T(q)) relative to q's corner depends only on (rotation, shape
  // of S ∩ T(q)). Interned, it names T^-1 S ∩ q with q, so (window, pull-back id) -> outcome
  // merges rotations. Shared by the sheets (guarded).
  std::mutex pullback_mutex_;
  std::map<std::array<int, 2>, int> pullback_of_;
  std::map<std::vector<std::array<Vec3, 4>>, int> pullback_ids_;
  int pullback_id(int rotation, const LocalBorder& dst, const RigidMotion& T, const Vec3& corner) {
    const std::array<int, 2> key{rotation, dst.shape};
    {
      std::lock_guard<std::mutex> lock(pullback_mutex_);
      auto known = pullback_of_.find(key);
      if (known != pullback_of_.end()) return known->second;
    }
    std::vector<std::array<Vec3, 4>> rel;
    append_relative(moved_border(T.inverse(), dst.edges), corner, rel);
    std::lock_guard<std::mutex> lock(pullback_mutex_);
    const int id = pullback_ids_.emplace(std::move(rel), static_cast<int>(pullback_ids_.size())).first->second;
    pullback_of_.emplace(key, id);
    return id;
  }
  bool carries_onto(const RigidMotion& T, const std::array<int, 3>& key, const LocalBorder& src, const LocalBorder& dst) {
    {
      std::lock_guard<std::mutex> lock(clean_mutex_);
      auto known = clean_shapes_.find(key);
      if (known != clean_shapes_.end()) return known->second;
    }
    const bool onto = src.edges.size() == dst.edges.size() && moved_border(T, src.edges) == dst.edges;
    std::lock_guard<std::mutex> lock(clean_mutex_);
    clean_shapes_.emplace(key, onto);
    return onto;
  }
  std::unique_ptr<MotionTable> table_;  // products and inverses of the candidates
  std::vector<double> overlay_seconds_;  // per sheet: time spent splitting cells
  std::vector<double> sheet_seconds_;    // per sheet: all of overlay(), regions included
  void overlay(int sheet);
  // The sheets' cells, in waves (see compute_sheets), and the families of sheets whose regions
  // share exact numbers: each family stays on one thread (CORE's numbers are not thread-safe).
  void compute_sheets();
  void carry_cells(int sheet, const std::vector<char>& open, UnionFind* families,
                   const std::vector<char>* pending = nullptr,
                   std::set<std::pair<int, std::vector<int>>>* covered = nullptr);
  std::vector<std::vector<int>> families_;
  // offered_[b][a]: every cell of sheet a was carried to b where it could be (see overlay());
  // offer_incomplete_[b]: a carry into b was dropped (some V U^-1 is not a candidate).
  std::vector<std::vector<char>> offered_;
  std::vector<char> offer_incomplete_;
  std::vector<int> family_root_;  // per sheet, its family when the current wave started
  template <class F>
  void for_each_sheet(const F& f) const {
    parallel_for(static_cast<int>(families_.size()), opt_.threads, [&](int k) {
      for (int s : families_[k]) f(s);
    });
  }
  std::vector<Piece> pieces();
  void connect(const std::vector<Piece>& pieces, const LineBorders& on_lines, UnionFind& uf);
  LineBorders line_borders(const std::vector<Piece>& P) const;
  // The indices of the pieces on each sheet, in increasing order.
  std::vector<std::vector<int>> pieces_by_sheet(const std::vector<Piece>& P) const {
    std::vector<std::vector<int>> out(sheets_.size());
    for (int i = 0; i < static_cast<int>(P.size()); ++i) out[P[i].sheet].push_back(i);
    return out;
  }

  // Per extrusion instance (its pieces, its direction d): the d-parallel feature lines within r
  // of it (see Profile).
  std::vector<Profile> extrusion_profiles(const std::vector<Piece>& P, const LineBorders& on_lines,
                                          const std::vector<std::vector<int>>& pieces, const std::vector<Vec3>& dirs);
  std::vector<Rational> sheet_configuration(const std::vector<Piece>& P, const std::vector<int>& pieces);
};

void Engine::build_sheets() {
  const auto& V = scene_.vertices();
  for (const auto& t : scene_.triangles()) tris_.push_back({V[t[0]], V[t[1]], V[t[2]]});
  for (const auto& t : tris_) tri_boxes_.push_back(triangle_box(t));
  Rational cell = 4 * r_up_;
  Rational ext = F_.bbox_max.x - F_.bbox_min.x;
  for (int k = 1; k < 3; ++k)
    if (F_.bbox_max[k] - F_.bbox_min[k] > ext) ext = F_.bbox_max[k] - F_.bbox_min[k];
  if (cell * 64 < ext) cell = ext / 64;  // bounded cell count
  grid_.reset(new BoxGrid(tri_boxes_, cell));

  for (int f = 0; f < static_cast<int>(tris_.size()); ++f) {
    SheetKey key{F_.face_plane[f], opt_.oriented ? F_.face_side[f] : 0};
    auto it = sheet_index_.emplace(key, static_cast<int>(sheets_.size()));
    if (it.second) {
      Sheet sh;
      sh.key = key;
      sh.chart = PlaneChart(F_.planes[key.plane]);
      sh.box = tri_boxes_[f];
      sheets_.push_back(std::move(sh));
    }
    Sheet& sh = sheets_[it.first->second];
    sh.faces.push_back(f);
    sh.box = merge(sh.box, tri_boxes_[f]);
  }
  for (Sheet& sh : sheets_) {
    std::vector<std::array<P2, 3>> t2;
    for (int f : sh.faces) t2.push_back({sh.chart.to2d(tris_[f][0]), sh.chart.to2d(tris_[f][1]), sh.chart.to2d(tris_[f][2])});
    sh.region = RatPolygonSet::from_triangles(t2);
    sh.region.bbox(&sh.lo, &sh.hi);
    Rational faces_area = 0, region_area = 0;
    for (const auto& t : t2) faces_area += abs(twice_area(t[0], t[1], t[2]));
    for (const auto& poly : sh.region.polygons())
      for (const auto& loop : poly)
        region_area += twice_area(loop);
    sh.faces_disjoint = faces_area == region_area;
    Rational m = r_up_ + 1;
    sh.lo.u -= m;
    sh.lo.v -= m;
    sh.hi.u += m;
    sh.hi.v += m;
  }
  faces_disjoint_ = std::all_of(sheets_.begin(), sheets_.end(), [](const Sheet& sh) { return sh.faces_disjoint; });
  const auto& Vv = scene_.vertices();
  face_edges_.resize(tris_.size());
  for (const FeatureEdge& e : F_.edges) {
    const int id = static_cast<int>(feature_segments_.size());
    for (int f : e.faces) face_edges_[f].push_back(id);
    edges_at_[Vv[e.a]].push_back(id);
    edges_at_[Vv[e.b]].push_back(id);
    feature_segments_.emplace_back(Vv[e.a], Vv[e.b]);
    feature_dirs_.push_back(canonical_direction(Vv[e.b] - Vv[e.a]));
  }
}

void Engine::compute_events() { line_events_ = feature_line_events(scene_, F_, opt_.oriented); }

// Near-input for a set of faces seen from `target`: prisms of the faces plus the edges of the
// faces that are not shared by two faces of the set in one plane.
NearInput Engine::faces_input(const std::vector<int>& faces) const {
  NearInput in;
  std::map<std::pair<Vec3, Vec3>, std::vector<int>> edges;
  for (int f : faces) {
    in.prisms.push_back({F_.planes[F_.face_plane[f]], tris_[f]});
    for (int k = 0; k < 3; ++k) {
      Vec3 a = tris_[f][k], b = tris_[f][(k + 1) % 3];
      if (b < a) std::swap(a, b);
      edges[{a, b}].push_back(F_.face_plane[f]);
    }
  }
  for (auto& [e, planes] : edges) {
    bool interior = planes.size() == 2 && planes[0] == planes[1];
    if (!interior) in.segments.push_back(e);
  }
  return in;
}

void Engine::slippage(Sheet& sh) {
  check_stop();
  const Vec3& n = sh.chart.plane.n;
  Box3 q = inflate(sh.box, r_up_);
  std::vector<int> near_faces = grid_->query(q);
  std::vector<int> nonpar;
  std::set<Vec3> dirs;
  for (int f : near_faces) {
    const Vec3& m = F_.planes[F_.face_plane[f]].n;
    if (!parallel(m, n)) {
      nonpar.push_back(f);
      dirs.insert(canonical_direction(cross(n, m)));
    }
  }
  std::vector<int> edges;
  for (int e = 0; e < static_cast<int>(feature_segments_.size()); ++e) {
    Box3 b = triangle_box({feature_segments_[e].first, feature_segments_[e].second, feature_segments_[e].first});
    if (!boxes_meet(b, q)) continue;
    edges.push_back(e);
    if (sgn(dot(feature_dirs_[e], n)) == 0) dirs.insert(feature_dirs_[e]);
  }
  ConicRegion reg = ConicRegion::from_rational(sh.region);

  NearInput np = faces_input(nonpar);
  for (int e : edges) np.segments.push_back(feature_segments_[e]);
  sh.planar = reg;
  sh.planar.subtract_near(sh.chart, np, opt_.r2, sh.lo, sh.hi);
  ConicRegion notplanar = reg;
  notplanar.difference(sh.planar);
  sh.discrete = notplanar;
  for (const Vec3& d : dirs) {
    std::vector<int> viol_faces;
    for (int f : nonpar)
      if (sgn(dot(F_.planes[F_.face_plane[f]].n, d)) != 0) viol_faces.push_back(f);
    NearInput in = faces_input(viol_faces);
    for (int e : edges)
      if (!parallel(feature_dirs_[e], d)) in.segments.push_back(feature_segments_[e]);
    Sheet::SlipDirection sd{d, {}};
    for (size_t l = 0; l < F_.lines.size(); ++l)
      if (parallel(F_.lines[l].dir, d))
        for (const Vec3& p : line_events_[l]) {
          Box3 b{p, p};
          if (!boxes_meet(b, q)) continue;
          in.points.push_back(p);
          auto ending = edges_at_.find(p);
          sd.points.emplace_back(p, ending == edges_at_.end() ? std::vector<int>{} : ending->second);
        }
    sh.directions.push_back(std::move(sd));
    ConicRegion ext = notplanar;
    ext.subtract_near(sh.chart, in, opt_.r2, sh.lo, sh.hi);
    if (ext.empty()) continue;
    sh.discrete.difference(ext);  // discrete ⊂ notplanar: discrete ∩ u = discrete \ (notplanar \ u)
    sh.extrusion.emplace_back(d, std::move(ext));
  }
  sh.planar.compact_lines();
  sh.discrete.compact_lines();
  for (auto& e : sh.extrusion) e.second.compact_lines();
}

// The border of S ∩ q as a sorted list of (plane normal, (d, side, 0), a, b): directed edges a -> b
// with S ∩ q on their left seen from the canonical normal, collinear runs merged. Two boxes hold
// congruent pieces of S under T exactly when T maps one list onto the other; it does not depend on
// the triangulation.
const LocalBorder& Engine::local_border(const Box3& q) {
  {
    std::lock_guard<std::mutex> lock(border_mutex_);
    auto hit = borders_.find(q);
    if (hit != borders_.end()) return hit->second;
  }
  std::map<SheetKey, std::vector<std::array<P2, 3>>> by_sheet;
  for (int f : grid_->query(q)) {
    const int side = opt_.oriented ? F_.face_side[f] : 0;
    const PlaneChart& ch = sheets_[sheet_of_face(f)].chart;
    by_sheet[{F_.face_plane[f], side}].push_back({ch.to2d(tris_[f][0]), ch.to2d(tris_[f][1]), ch.to2d(tris_[f][2])});
  }
  std::vector<std::array<Vec3, 4>> out;
  for (auto& [key, tris] : by_sheet) {
    const Sheet& sheet = sheets_[sheet_index_.at(key)];
    const PlaneChart& ch = sheet.chart;
    const ChartBox b = chart_box(tris);
    const auto qs = box_section(ch, q, b.lo, b.hi);
    if (qs.empty()) continue;
    // Directed border edges in the chart, S ∩ q on their left, straight runs merged: from the
    // faces cut to q where they do not overlap (shared pieces cancel), else by polygon sets.
    std::vector<std::pair<P2, P2>> edges;
    if (!sheet.faces_disjoint || !union_border(pieces_in(qs, tris), &edges)) {
      edges.clear();
      RatPolygonSet reg = RatPolygonSet::from_triangles(tris);
      reg.intersect(RatPolygonSet::from_convex(qs));
      edges = reg.boundary_edges();  // between corners: straight runs are one edge
    }
    const bool flip = sgn(dot(cross(ch.ea, ch.eb), ch.plane.n)) < 0;
    for (const auto& [a2, b2] : edges) {
      Vec3 a = ch.to3d(a2), e = ch.to3d(b2);
      if (flip) std::swap(a, e);
      out.push_back({ch.plane.n, Vec3(ch.plane.d, Rational(key.side), 0), a, e});
    }
  }
  std::sort(out.begin(), out.end());  // lexicographic on (normal, (d, side, 0), a, b)
  std::vector<std::array<Vec3, 4>> rel;
  rel.reserve(out.size() + 1);
  rel.push_back({q.hi - q.lo, Vec3(), Vec3(), Vec3()});
  append_relative(out, q.lo, rel);
  std::lock_guard<std::mutex> lock(border_mutex_);
  const int shape = shapes_.emplace(std::move(rel), static_cast<int>(shapes_.size())).first->second;
  return borders_.emplace(q, LocalBorder{std::move(out), shape}).first->second;
}

// Whether Δ ⊕ B_r covers Disc ∩ w, q = w grown by r_up, decided on generators, without conics.
// Disc lies within r of the features of S not parallel to the sheet (else it would be planar) and,
// for each slippage direction d, within r of d's violators (else it would be an extrusion along
// d); slippage() took both sets from S near the sheet. A point x of Disc ∩ w has a witness y in
// such a set with |x - y| < r, and y lies inside q. When the whole set, inside q, lies in the
// closure of Δ, y is a point of Δ and x is eroded. Sufficient only: false means "erode".
bool Engine::delta_covers(const Sheet& sh, const Box3& q, const std::vector<int>& near,
                          const FacesBySheet& by_sheet) const {
  const Vec3& n = sh.chart.plane.n;
  std::vector<int> nonpar, segments;
  for (int f : near) {
    if (!parallel(F_.planes[F_.face_plane[f]].n, n)) nonpar.push_back(f);
    segments.insert(segments.end(), face_edges_[f].begin(), face_edges_[f].end());
  }
  std::sort(segments.begin(), segments.end());
  segments.erase(std::unique(segments.begin(), segments.end()), segments.end());
  ChartFaces planes(by_sheet);
  // A face f of S lies in Δ inside q when f ∩ q shares no area with T^-1 S on its plane and side
  // (f \ Δ = f ∩ T^-1 S there); where f ∩ q has no area, f misses the inside of q.
  std::map<int, bool> face_known, segment_known;
  auto face_in = [&](int f) {
    auto [known, fresh] = face_known.emplace(f, true);
    if (!fresh) return known->second;
    auto moved = by_sheet.find({F_.planes[F_.face_plane[f]], opt_.oriented ? F_.face_side[f] : 0});
    if (moved == by_sheet.end() || moved->second.second.empty()) return true;
    const PlaneFaces& pf = planes.at(planes.index_of(moved));
    const auto t = in_chart(pf.chart, {tris_[f]});
    const ChartBox b = chart_box(t);
    const auto sec = box_section(pf.chart, q, b.lo, b.hi);
    if (sec.empty()) return true;
    return known->second = !triangles_overlap_in(sec, t, pf.moved);
  };
  auto segment_in = [&](int e) {
    auto [known, fresh] = segment_known.emplace(e, true);
    if (fresh) known->second = segment_in_delta(feature_segments_[e].first, feature_segments_[e].second, q, planes);
    return known->second;
  };
  auto faces_in = [&](const Vec3* d) {
    for (int f : nonpar)
      if ((!d || sgn(dot(F_.planes[F_.face_plane[f]].n, *d)) != 0) && !face_in(f)) return false;
    return true;
  };
  auto segments_in = [&](const Vec3* d) {
    for (int e : segments)
      if ((!d || !parallel(feature_dirs_[e], *d)) && !segment_in(e)) return false;
    return true;
  };
  if (faces_in(nullptr) && segments_in(nullptr)) return true;
  // An event point is in the closure of Δ when a feature edge ending there is (inside q).
  auto points_in = [&](const Sheet::SlipDirection& sd) {
    for (const auto& [p, ending] : sd.points)
      if (std::none_of(ending.begin(), ending.end(), segment_in)) return false;
    return true;
  };
  for (const Sheet::SlipDirection& sd : sh.directions)
    if (faces_in(&sd.d) && segments_in(&sd.d) && points_in(sd)) return true;
  return false;
}

// T^-1 S near q as a sorted triangle list, each from its least vertex.
std::vector<std::array<Vec3, 3>> Engine::moved_faces(const RigidMotion& Ti, const RigidMotion& T, const Box3& q) const {
  std::vector<std::array<Vec3, 3>> moved;
  // The winding normal of a moved triangle is det(R) R n, but T carries the outward normal n to
  // R n: an improper T^-1 reverses the winding, so two vertices swap back (SPEC §1, --oriented).
  const bool improper = sgn(Ti.det()) < 0;
  for (int f : grid_->query(image_box(q, [&](const Vec3& p) { return T.apply(p); }))) {
    std::array<Vec3, 3> t{Ti.apply(tris_[f][0]), Ti.apply(tris_[f][1]), Ti.apply(tris_[f][2])};
    if (!boxes_meet(triangle_box(t), q)) continue;
    if (improper) std::swap(t[1], t[2]);
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());  // keeps orientation
    moved.push_back(t);
  }
  std::sort(moved.begin(), moved.end());
  return moved;
}

// The rational half of eroding the window w (Sheet::omegas[omega_id]) by T's Δ: the faces of S
// and of T^-1 S near it, the tests that need no conic, and else the exact Δ ⊕ B_r input. Reads
// only what the sheet's plan no longer changes.
void Engine::prepare_erosion(const Sheet& sh, ErosionJob& job) const {
  const Box3& w = job.w;
  const int omega_id = job.omega_id;
  const Box3 q = inflate(w, r_up_);
  if (!job.have_moved) {
    const RigidMotion& T = C_.motions[job.motion];
    job.moved = moved_faces(T.inverse(), T, q);
  }
  // Faces of S and of T^-1 S near q, grouped by sheet.
  FacesBySheet by_sheet;
  const std::vector<int> near = grid_->query(q);
  for (int f : near) {
    int side = opt_.oriented ? F_.face_side[f] : 0;
    by_sheet[{F_.planes[F_.face_plane[f]], side}].first.push_back(tris_[f]);
  }
  for (auto& t : job.moved) {
    Vec3 nrm = cross(t[1] - t[0], t[2] - t[0]);
    Vec3 c = canonical_direction(nrm);
    int side = opt_.oriented ? (sgn(dot(c, nrm)) > 0 ? 1 : -1) : 0;
    by_sheet[{Plane{c, dot(c, t[0])}, side}].second.push_back(std::move(t));
  }
  job.moved = {};
  // The usual failed candidate first: Δ covers all of S in the window on the sheet's own plane,
  // so the window region (inside S ∩ w) is eroded away without any conic. S ∩ w \ Δ is
  // S ∩ T^-1 S ∩ w there (w lies in q), empty when no face of S and no face of T^-1 S overlap in w.
  // For the part of a window left to compute, both tests below look only at its box (and the
  // features within r of it): they are then more often conclusive.
  const Box3* part_box = job.part ? &job.part_box : nullptr;
  const std::pair<Plane, int> own{sh.chart.plane, sh.key.side};
  {
    auto it = by_sheet.find(own);
    const std::vector<P2> sec =
        job.part ? box_section(sh.chart, box_meet(w, *part_box), sh.lo, sh.hi) : std::move(job.section);
    if (it != by_sheet.end() && !triangles_overlap_in(sec, in_chart(sh.chart, it->second.first),
                                                      in_chart(sh.chart, it->second.second))) {
      job.nothing_left = true;
      return;
    }
  }
  if (opt_.generator_covering && delta_covers(sh, job.part ? box_meet(q, inflate(*part_box, r_up_)) : q, near, by_sheet)) {
    job.nothing_left = job.covered = true;
    return;
  }
  NearInput& in = job.in;
  for (auto& [key, ab] : by_sheet) {
    // Δ ∩ q = (S ∩ q) Δ (T^-1 S ∩ q): faces of both cancel, and the rest are cut to q first
    // (everything farther than r from w does not matter), which keeps the polygon sets small.
    drop_common(ab.first, ab.second, faces_disjoint_);
    if (ab.first.empty() && ab.second.empty()) continue;
    PlaneChart ch(key.first);
    const auto mine = in_chart(ch, ab.first), moved = in_chart(ch, ab.second);
    ChartBox b = chart_box(mine.empty() ? moved : mine);
    if (!mine.empty() && !moved.empty()) b = b.join(chart_box(moved));
    const auto qs = box_section(ch, q, b.lo, b.hi);
    if (qs.empty()) continue;
    auto union_of = [&](const std::vector<std::array<P2, 3>>& tris) {
      return faces_disjoint_ ? RatPolygonSet::from_disjoint_convex(pieces_in(qs, tris))
                             : RatPolygonSet::from_polygons(pieces_in(qs, tris));
    };
    RatPolygonSet D = union_of(mine.empty() ? moved : mine);
    if (!mine.empty() && !moved.empty()) D.symmetric_difference(union_of(moved));
    if (D.empty()) continue;
    // In a canonical order (each triangle from its least vertex, edges from their least end), so
    // that one Δ gives one cache key however its arrangement was built.
    std::vector<std::array<Vec3, 3>> tris;
    for (const auto& t : D.triangles()) {
      std::array<Vec3, 3> t3{ch.to3d(t[0]), ch.to3d(t[1]), ch.to3d(t[2])};
      std::rotate(t3.begin(), std::min_element(t3.begin(), t3.end()), t3.end());  // keeps orientation
      tris.push_back(std::move(t3));
    }
    std::sort(tris.begin(), tris.end());
    for (auto& t : tris) in.prisms.push_back({key.first, std::move(t)});
    // Border edges on the faces of q come from the clipping; they are at distance >= r_up >= r
    // from w, so their open r-neighbourhoods miss w: skip them.
    const size_t first_segment = in.segments.size();
    for (const auto& [a, b] : D.boundary_edges()) {
      Vec3 A = ch.to3d(a), B = ch.to3d(b);
      bool on_q = false;
      for (int k = 0; k < 3; ++k)
        if ((A[k] == q.lo[k] && B[k] == q.lo[k]) || (A[k] == q.hi[k] && B[k] == q.hi[k])) on_q = true;
      if (B < A) std::swap(A, B);
      if (!on_q) in.segments.emplace_back(std::move(A), std::move(B));
    }
    std::sort(in.segments.begin() + first_segment, in.segments.end());
  }
  if (!in.prisms.empty() || !in.segments.empty())
    job.key = std::to_string(omega_id) + (job.part ? "p#" : "#") + near_key(in);
}

// Disc ∩ W \ (Δ ⊕ B_r) for a prepared job: kCleanWindow when S and T^-1 S agree near the window,
// -1 when nothing is left, else an id into Sheet::eroded (shared by every motion with the same
// exact Δ).
int Engine::finish_erosion(Sheet& sh, ErosionJob& job) {
  const int omega_id = job.omega_id;
  if (job.nothing_left) {
    sh.covered_windows += job.covered;
    return -1;
  }
  if (job.key.empty()) return kCleanWindow;
  auto known = sh.windows.eroded_ids.find(job.key);
  if (known != sh.windows.eroded_ids.end()) return known->second;
  ++sh.eroded_windows;
  if (!sh.windows.whole[omega_id] && !job.part && !sh.windows.full_omegas.count(omega_id)) {
    ConicRegion full = ConicRegion::from_rational(RatPolygonSet::from_convex(sh.windows.sections[omega_id]));
    full.intersect(sh.discrete);
    sh.windows.full_omegas.emplace(omega_id, std::move(full));
  }
  ConicRegion omega = sh.windows.whole[omega_id] || job.part ? sh.windows.omegas[omega_id] : sh.windows.full_omegas.at(omega_id);
  {
    ChartBox b = chart_box(sh.windows.sections[omega_id]);
    if (job.part) omega.outer_box(&b.lo, &b.hi);  // a smaller box
    omega.subtract_near(sh.chart, job.in, opt_.r2, b.lo, b.hi, &job.w);
  }
  int id = -1;
  if (!omega.empty()) {
    id = static_cast<int>(sh.windows.eroded.size());
    sh.windows.eroded.push_back(std::move(omega));
    sh.windows.eroded_omega.push_back(omega_id);
  }
  sh.windows.eroded_ids.emplace(std::move(job.key), id);
  return id;
}

// The outcome `src` of a window with corner src_o, moved to the congruent window omega_id with
// corner o (the in-plane shift o - src_o): a new eroded region when src is one.
int Engine::translated_outcome(Sheet& sh, int src, const Vec3& src_o, const Vec3& o, int omega_id) {
  ++sh.translated;
  if (src < 0) return src;
  const P2 a = sh.chart.to2d(src_o), b = sh.chart.to2d(o);
  return add_outcome(sh, sh.windows.eroded[src].translated(b.u - a.u, b.v - a.v), omega_id);
}

// A new eroded region, an outcome of the whole window omega_id, cut to the part of it left when
// that is not all of it (Sheet::WindowCaches::omegas); -1 when nothing is left.
int Engine::add_outcome(Sheet& sh, ConicRegion region, int omega_id) {
  if (!sh.windows.whole[omega_id]) {
    region.intersect(sh.windows.omegas[omega_id]);
    if (region.empty()) return -1;
  }
  sh.windows.eroded.push_back(std::move(region));
  sh.windows.eroded_omega.push_back(omega_id);
  return static_cast<int>(sh.windows.eroded.size()) - 1;
}

// The sheet that motion m carries `sheet` onto, -1 when its image plane holds no sheet. The
// image plane is c . x = c . R o + c . t: all but the last term depend on the rotation only.
int Engine::image_sheet(int sheet, int m) {
  Sheet::RotatedPlane& rp = sheets_[sheet].rotated[table_->rotation_id(m)];
  if (!rp.known) rp = rotated_plane(sheets_[sheet], C_.motions[m]);
  return image_sheet(sheet, m, rp);
}

Sheet::RotatedPlane Engine::rotated_plane(const Sheet& sh, const RigidMotion& T) {
  Sheet::RotatedPlane rp;
  const Vec3 n2 = T.rotate(sh.chart.plane.n);
  rp.c = canonical_direction(n2);
  rp.sign = sgn(dot(rp.c, n2));  // n2 = s c with s of this sign
  rp.offset = dot(rp.c, T.rotate(sh.chart.o));
  rp.known = true;
  return rp;
}

int Engine::image_sheet(int sheet, int m, const Sheet::RotatedPlane& rp) const {
  const Sheet& sh = sheets_[sheet];
  const RigidMotion& T = C_.motions[m];
  auto it = plane_index_.find(Plane{rp.c, rp.offset + dot(rp.c, T.t)});
  if (it == plane_index_.end()) return -1;
  auto image = sheet_index_.find({it->second, opt_.oriented ? (rp.sign * sh.key.side) : 0});
  return image == sheet_index_.end() ? -1 : image->second;
}

// P_T restricted to the discrete region of a sheet and to the windows of T; `target` is
// image_sheet(sheet, m). With `landing`, T x for x in the part left lies in that box whenever
// T is in F_o(x) (see overlay()): windows whose image misses it are skipped.
void Engine::collect_windows(int m, int sheet, int target, const Box3* landing, SheetPlan& plan) {
  if (target < 0) return;  // T must carry the sheet onto a sheet of S
  Sheet& sh = sheets_[sheet];
  const RigidMotion& T = C_.motions[m];
  // Cluster overlapping windows.
  std::vector<Box3> boxes;
  for (int w : C_.windows[m])
    if (boxes_meet(C_.window_boxes[w], sh.box)) boxes.push_back(C_.window_boxes[w]);
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t i = 0; i < boxes.size() && !changed; ++i)
      for (size_t j = i + 1; j < boxes.size(); ++j)
        if (boxes_meet(boxes[i], boxes[j])) {
          boxes[i] = merge(boxes[i], boxes[j]);
          boxes.erase(boxes.begin() + j);
          changed = true;
          break;
        }
  }
  const bool permutes_axes = T.is_signed_permutation();
  for (const Box3& w : boxes) {
    if (landing) {
      // Only the part of w in the box of the part left matters.
      if (!sh.remaining_box || !boxes_meet(w, *sh.remaining_box)) continue;
      const Box3 part = box_meet(w, *sh.remaining_box);
      if (!boxes_meet(image_box(part, [&](const Vec3& p) { return T.apply(p); }), *landing)) continue;
    }
    auto cached = sh.windows.omega_ids.find(w);
    if (cached == sh.windows.omega_ids.end()) {
      auto section = box_section(sh.chart, w, sh.lo, sh.hi);
      ConicRegion omega;
      bool whole = true;
      if (!section.empty()) {
        // The part left to compute (all of Disc without carried cells) in the window, cut from the
        // connected parts that meet it (far cheaper than one cut of the whole region); whether
        // it is all of Disc ∩ W (only those outcomes move to congruent windows).
        const ConicRegion square = ConicRegion::from_rational(RatPolygonSet::from_convex(section));
        const ChartBox sb = chart_box(section);
        std::vector<ConicRegion> bits;
        for (const auto& [box, part] : sh.windows.parts)
          if (box.interiors_meet(sb)) {
            bits.push_back(square);
            bits.back().intersect(part);
            if (bits.back().empty()) bits.pop_back();
          }
        if (bits.size() == 1) {
          omega = std::move(bits[0]);
        } else if (!bits.empty()) {
          std::vector<const ConicRegion*> ptrs;
          for (const ConicRegion& b : bits) ptrs.push_back(&b);
          omega.join_all(ptrs);
        }
        for (const auto& [box, cell] : sh.windows.known_boxes)
          if (whole && !omega.empty() && box.interiors_meet(sb) && square.do_intersect(*cell)) whole = false;
        if (ChartBox pb; !whole && omega.outer_box(&pb.lo, &pb.hi))
          sh.windows.part_boxes.emplace(static_cast<int>(sh.windows.omegas.size()), space_box(sh.chart, pb));
      }
      sh.windows.live.push_back(!omega.empty());
      sh.windows.whole.push_back(whole);
      cached = sh.windows.omega_ids.emplace(w, static_cast<int>(sh.windows.omegas.size())).first;
      sh.windows.omegas.push_back(std::move(omega));
      sh.windows.sections.push_back(std::move(section));
      sh.windows.reaches.push_back(inflate(w, r_up_));
    }
    const int omega_id = cached->second;
    if (!sh.windows.live[omega_id]) continue;
    plan.queries.push_back({m, omega_id, w, sh.windows.reaches[omega_id], permutes_axes});
  }
}

void Engine::query_window(SheetPlan::Query& query) {
  const RigidMotion& T = C_.motions[query.m];
  const Box3& q = query.reach;
  // Fast exact test: when T carries S ∩ q onto S ∩ T(q) (T(q) is a box for axis-permuting T),
  // S and T^-1 S agree near w and P_T ∩ w is the whole window region. Whether it does depends
  // only on the rotation and the two shapes; T^-1 S ∩ q, hence the window's outcome, only on
  // the window and the pull-back of S ∩ T(q).
  if (query.permutes_axes) {
    const Vec3 a = T.apply(q.lo), b = T.apply(q.hi);
    const LocalBorder& src = local_border(q);
    const LocalBorder& dst = local_border(merge(Box3{a, a}, Box3{b, b}));
    const int rotation = table_->rotation_id(query.m);
    if (carries_onto(T, {rotation, src.shape, dst.shape}, src, dst)) {
      query.clean = true;
      return;
    }
    query.pullback = pullback_id(rotation, dst, T, q.lo);
    query.around = local_border(inflate(query.w, 2 * r_up_)).shape;
    return;
  }
  // T^-1 S near q as a sorted triangle list: a sound key for any other T, cheaper than Δ (and
  // the erosion needs these faces anyway).
  query.moved = moved_faces(T.inverse(), T, q);
  query.key = std::to_string(query.omega_id) + "@";
  for (const auto& t : query.moved)
    for (const Vec3& v : t) append(query.key, v);
}

void Engine::plan_window(Sheet& sh, SheetPlan::Query& query, SheetPlan& plan) {
  const int m = query.m, omega_id = query.omega_id;
  const Box3& w = query.w;
  const Box3& q = sh.windows.reaches[omega_id];
  SheetPlan::Motion& result = plan.motions.back();
  if (query.clean) {
    result.clean.push_back(omega_id);
    return;
  }
  // Otherwise the exact T^-1 S ∩ q names the outcome: many motions bring the same faces here.
  if (query.pullback >= 0) {
    const std::array<int, 2> window_key{omega_id, query.pullback};
    auto known = sh.windows.pullback_outcomes.find(window_key);
    if (known == sh.windows.pullback_outcomes.end()) {
      // The outcome depends on the window only through S near it (within 2 r_up), the sheet's
      // offset and the pull-back, all relative to q's corner: congruent windows get translates
      // of the whole window's outcome. A window of which only a part is left is eroded in that
      // part alone, unless its shape was seen before (then it repeats: erode it whole once) or
      // shapes have kept repeating on this sheet.
      const Sheet::WindowCaches::WindowShape shape{w.hi - w.lo, sh.chart.plane.d - dot(sh.chart.plane.n, q.lo),
                                                   query.around, query.pullback};
      auto seen = sh.windows.window_shapes.find(shape);
      const bool whole = sh.windows.whole[omega_id];
      int step;
      const bool repeated = seen != sh.windows.window_shapes.end();
      if (repeated && seen->second.first == kSeenInPart) ++sh.windows.repeats_in_part;
      const bool part_first = sh.windows.repeats_in_part < 4 || 4 * sh.windows.repeats_in_part <= sh.windows.seen_in_part;
      if (repeated && seen->second.first != kSeenInPart) {
        step = plan.translate(seen->second.first, seen->second.second, q.lo, omega_id);
      } else if (whole || repeated || !part_first) {
        const int eroded = plan.erode(sh.windows, omega_id, w, false, m);  // the whole window
        sh.windows.window_shapes.insert_or_assign(shape, std::make_pair(eroded, q.lo));
        step = whole ? eroded : plan.cut(eroded, omega_id);
      } else {
        step = plan.erode(sh.windows, omega_id, w, true, m);
        sh.windows.window_shapes.emplace(shape, std::make_pair(kSeenInPart, q.lo));
        ++sh.windows.seen_in_part;
      }
      known = sh.windows.pullback_outcomes.emplace(window_key, step).first;
    }
    result.windows.emplace_back(omega_id, known->second);
    return;
  }
  auto known = sh.windows.window_outcomes.find(query.key);
  if (known == sh.windows.window_outcomes.end())
    known = sh.windows.window_outcomes.emplace(std::move(query.key), plan.erode(sh.windows, omega_id, w, !sh.windows.whole[omega_id], m, &query.moved)).first;
  result.windows.emplace_back(omega_id, known->second);
}

// The sheet's motions in order (overlay() says which are skipped): their live windows
// (collect_windows), what each needs from S (query_window, on any idle thread as soon as it is
// collected) and the erosions they need (plan_window, in order), published to `prepare` as they
// are planned. Returns the skipped count.
long long Engine::plan_windows(int sheet, SheetPlan& plan, TaskBatch& prepare) {
  Sheet& sh = sheets_[sheet];
  long long pruned = 0;
  {
    constexpr size_t kAhead = 4096;  // queries of other motions hold faces and keys: bound them
    StableVector<SheetPlan::Query>& queries = plan.queries;
    TaskBatch batch(queries.capacity(), [&](size_t k) { query_window(queries[k]); }, kAhead, 0);
    HelpBoard::Posted posted(help_, &batch);
    size_t planned = 0;
    auto plan_next = [&] {
      batch.wait_for(planned);
      SheetPlan::Query& query = queries[planned++];
      if (plan.motions.empty() || plan.motions.back().m != query.m) plan.motions.push_back({query.m, {}, {}});
      plan_window(sh, query, plan);
      query = {};
      prepare.publish(plan.jobs.size());
    };
    // Under --reflections the prune drops motions of F_o on the courthouse (its L-corners lose a
    // quarter disc to a piece with 8 of their 32 motions; the carried cells alone are right):
    // its invariant is not shown for improper motions, so they are all tested there.
    const bool prune = !opt_.reflections && !offered_.empty() && !offer_incomplete_[sheet];
    for (int m : sheet_motions_[sheet]) {
      check_stop();  // on the sheet's own thread; Posted retires the batch before it unwinds
      const int target = image_sheet(sheet, m);
      if (prune && target >= 0 && offered_[sheet][target]) {
        ++pruned;
        continue;
      }
      const Box3* landing = nullptr;
      // (The family first: sheets of other families may be written on other threads.)
      if (prune && target >= 0 &&
          (target == sheet || (family_root_[target] == family_root_[sheet] && !sheets_[target].computed))) {
        Sheet& tb = sheets_[target];
        update_remaining(tb);
        if (!tb.remaining_box) {
          ++pruned;
          continue;
        }
        landing = &*tb.remaining_box;
      }
      collect_windows(m, sheet, target, landing, plan);
      batch.publish(plan.queries.size());
      // Plan what the helpers have done; with too many waiting (they hold memory), catch up.
      while (planned < plan.queries.size() && (batch.done(planned) || plan.queries.size() - planned > kAhead))
        plan_next();
    }
    while (planned < plan.queries.size()) plan_next();
  }
  plan.queries = StableVector<SheetPlan::Query>();
  return pruned;
}

// The plan's steps in order: the rational halves of its erosions (`prepare`, on any idle thread
// ahead of this one), the conic halves, translates and cuts here. P_T of each motion, by its
// window ids -> the motions with that P_T.
std::map<MotionRegion, std::vector<int>> Engine::run_plan(Sheet& sh, SheetPlan& plan, TaskBatch& batch) {
  std::vector<int> outcome(plan.steps.size());
  for (size_t k = 0; k < plan.steps.size(); ++k) {
    check_stop();
    const SheetPlan::Step& step = plan.steps[k];
    switch (step.kind) {
      case SheetPlan::Kind::Erode: {
        const auto asked = Clock::now();
        batch.wait_for(step.arg);
        const auto ready = Clock::now();
        plan.waited_seconds += std::chrono::duration<double>(ready - asked).count();
        outcome[k] = finish_erosion(sh, plan.jobs[step.arg]);
        plan.conic_seconds += since(ready);
        plan.jobs[step.arg] = {};
        break;
      }
      case SheetPlan::Kind::Translate:
        outcome[k] = translated_outcome(sh, outcome[step.arg], step.src_o, step.o, step.omega_id);
        break;
      case SheetPlan::Kind::Cut: {
        const int src = outcome[step.arg];
        outcome[k] = src >= 0 ? add_outcome(sh, sh.windows.eroded[src], step.omega_id) : src;
        break;
      }
    }
  }
  std::map<MotionRegion, std::vector<int>> groups;
  for (const SheetPlan::Motion& pm : plan.motions) {
    MotionRegion mr{pm.clean, {}};
    for (const auto& [omega_id, step] : pm.windows) {
      if (outcome[step] == kCleanWindow) mr.clean.push_back(omega_id);
      if (outcome[step] >= 0) mr.eroded.push_back(outcome[step]);
    }
    for (auto* ids : {&mr.clean, &mr.eroded}) {
      std::sort(ids->begin(), ids->end());
      ids->erase(std::unique(ids->begin(), ids->end()), ids->end());
    }
    if (!mr.clean.empty() || !mr.eroded.empty()) groups[mr].push_back(pm.m);
  }
  return groups;
}

// Brings Sheet::remaining and its box up to date with the cells carried in since the last call.
void Engine::update_remaining(Sheet& sh) {
  bool changed = !sh.has_remaining;
  if (changed) {
    sh.remaining = sh.discrete;
    sh.has_remaining = true;
  }
  if (sh.subtracted < sh.known_order.size()) {
    std::vector<const ConicRegion*> parts;
    for (size_t k = sh.subtracted; k < sh.known_order.size(); ++k) parts.push_back(&sh.known.at(*sh.known_order[k]));
    ConicRegion carried;
    carried.join_all(parts);
    sh.remaining.difference(carried);
    sh.subtracted = sh.known_order.size();
    changed = true;
  }
  if (!changed) return;
  sh.remaining_box.reset();
  ChartBox b;
  if (sh.remaining.outer_box(&b.lo, &b.hi)) sh.remaining_box = space_box(sh.chart, b);
}

// The cells of a sheet: its discrete region split by label set, T being a label where x ∈ P_T.
// Every P_T is a union of cached window regions (Sheet::omegas, Sheet::eroded), so the sheet is
// first cut into the atoms of the overlay of the distinct regions (each region cuts once, however
// many motions use it; SPEC §2.7), an atom's labels are the motions using one of its regions, and
// atoms with equal labels are joined.
void Engine::overlay(int sheet) {
  struct Timer {
    double& total;
    Clock::time_point start;
    ~Timer() { total += since(start); }
  } timer{sheet_seconds_[sheet], Clock::now()};
  Sheet& sh = sheets_[sheet];
  if (sh.discrete.empty()) return;
  // Carried cells are whole cells: only the rest of the discrete region is computed, and only
  // windows meeting it are eroded (in that part, see collect_windows()).
  update_remaining(sh);
  for (ConicRegion& part : sh.remaining.components()) {
    ChartBox box;
    if (part.outer_box(&box.lo, &box.hi)) sh.windows.parts.emplace_back(box, std::move(part));
  }
  for (const auto& [labels, cell] : sh.known) {
    ChartBox box;
    if (cell.outer_box(&box.lo, &box.hi)) sh.windows.known_boxes.emplace_back(box, &cell);
  }
  // Let x be in the rest, T in F_o(x) and T x on sheet b. Then T x lies in no cell that was carried
  // into b before this sheet started: that cell's source also offered its image by T^-1 (a label
  // of it) here, and x would lie in a carried cell. So a motion onto a sheet whose every cell was
  // offered here is skipped; onto this sheet, or one of its family not computed yet (they run on
  // this thread), T must land in that sheet's rest as it stands now: a motion onto an empty rest
  // is skipped (plan_windows()), and a window whose image misses the rest's box (collect_windows()).
  SheetPlan plan;
  // At most one query per window of a motion, and one erosion per query: at stable addresses, so
  // that helpers read them while more are added.
  size_t bound = 0;
  if (!sh.remaining.empty())
    for (int m : sheet_motions_[sheet]) bound += C_.windows[m].size();
  plan.queries = StableVector<SheetPlan::Query>(bound);
  plan.jobs = StableVector<ErosionJob>(bound);
  TaskBatch prepare(bound, [&](size_t k) { prepare_erosion(sh, plan.jobs[k]); }, TaskBatch::kAll, 0);
  HelpBoard::Posted posted(help_, &prepare);
  const long long pruned = sh.remaining.empty() ? 0 : plan_windows(sheet, plan, prepare);
  const double plan_seconds = since(timer.start);
  const std::map<MotionRegion, std::vector<int>> groups = run_plan(sh, plan, prepare);  // P_T by window ids -> motions
  // Region k: omega k, or eroded k - omegas.size(); the groups (by index) using it.
  const int n_omega = static_cast<int>(sh.windows.omegas.size());
  std::vector<std::vector<int>> users(n_omega + sh.windows.eroded.size());
  std::vector<const std::vector<int>*> group_motions;
  int eroded_groups = 0;
  for (const auto& [ids, motions] : groups) {
    const int g = static_cast<int>(group_motions.size());
    for (int id : ids.clean) users[id].push_back(g);
    for (int id : ids.eroded) users[n_omega + id].push_back(g);
    group_motions.push_back(&motions);
    eroded_groups += !ids.eroded.empty();
  }
  auto t_split = Clock::now();
  struct Atom {
    ConicRegion region;
    ChartBox box;             // a chart box holding it
    std::vector<int> inside;  // the regions holding it
  };
  std::vector<Atom> atoms;
  if (!sh.remaining.empty()) atoms.push_back({sh.remaining, ChartBox{sh.lo, sh.hi}, {}});
  for (int k = 0; k < static_cast<int>(users.size()); ++k) {
    if (users[k].empty()) continue;
    const ConicRegion& P = k < n_omega ? sh.windows.omegas[k] : sh.windows.eroded[k - n_omega];
    if (P.empty()) continue;
    const ChartBox pbox = chart_box(sh.windows.sections[k < n_omega ? k : sh.windows.eroded_omega[k - n_omega]]);
    std::vector<Atom> next;
    next.reserve(2 * atoms.size());  // Atom's move may throw (mpq_class), so growth would copy regions
    for (Atom& a : atoms) {
      if (!a.box.interiors_meet(pbox) || !a.region.do_intersect(P)) {
        next.push_back(std::move(a));
        continue;
      }
      Atom in{a.region, a.box.meet(pbox), a.inside};
      in.region.intersect(P);
      in.inside.push_back(k);
      a.region.difference(P);
      if (!a.region.empty()) next.push_back(std::move(a));
      if (!in.region.empty()) next.push_back(std::move(in));
    }
    atoms = std::move(next);
  }
  const size_t n_atoms = atoms.size();
  std::vector<size_t> seen(group_motions.size(), n_atoms);
  std::map<std::vector<int>, size_t> cell_of;
  for (size_t a = 0; a < atoms.size(); ++a) {
    std::vector<int> labels{0};
    for (int k : atoms[a].inside)
      for (int g : users[k])
        if (seen[g] != a) {
          seen[g] = a;
          labels.insert(labels.end(), group_motions[g]->begin(), group_motions[g]->end());
        }
    std::sort(labels.begin(), labels.end());
    auto it = cell_of.emplace(std::move(labels), sh.cells.size());
    if (it.second)
      sh.cells.push_back({std::move(atoms[a].region), it.first->first});
    else
      sh.cells[it.first->second].first.join(atoms[a].region);
  }
  for (auto& cell : sh.cells) cell.first.compact_lines();  // before they are carried and joined
  const size_t carried = sh.known.size();
  for (auto& [labels, region] : sh.known) {
    auto it = cell_of.emplace(labels, sh.cells.size());
    if (it.second) {
      sh.cells.push_back({std::move(region), labels});
    } else {
      sh.cells[it.first->second].first.join(region);
      sh.carry_clash = true;  // cannot happen with a complete candidate set
    }
    sh.carried_labels.insert(labels);
  }
  sh.known.clear();
  sh.known_order.clear();
  sh.remaining = ConicRegion();
  sh.remaining_box.reset();
  sh.computed = true;
  // A canonical order (by labels), whatever order the regions cut in.
  std::sort(sh.cells.begin(), sh.cells.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  overlay_seconds_[sheet] += since(t_split);
  progress("sheet " + std::to_string(sheet) + ": " + std::to_string(sheet_motions_[sheet].size()) +
           " motions, " + std::to_string(groups.size()) + " groups (" + std::to_string(eroded_groups) +
           " with eroded windows, " + std::to_string(sh.windows.eroded.size()) + " distinct, " + std::to_string(sh.translated) + " as translates), " +
           std::to_string(n_atoms) + " atoms, " + std::to_string(sh.cells.size()) + " cells (" + std::to_string(carried) +
           " carried in, " + std::to_string(pruned) + " motions onto done sheets); windows " +
           std::to_string(sh.eroded_windows) + " eroded, " + std::to_string(sh.covered_windows) + " covered, " +
           std::to_string(since(timer.start)) + " s (planned in " + std::to_string(plan_seconds) + " s; " +
           std::to_string(plan.jobs.size()) + " erosions: " + std::to_string(plan.waited_seconds) + " s for their rational halves, " +
           std::to_string(plan.conic_seconds) + " s conic)");
  sh.windows = {};  // nothing reads them after the cells
}

// Sheets with fewer motions first, in waves of a fixed size (so the result does not depend on the
// number of threads). Each computed cell is carried to the sheets not started yet: for x in a
// cell with labels L and U in L, F_o(U x) = L U^-1 (V U^-1 maps N_r(U x) = U N_r(x) onto
// V N_r(x) = N_r(V x) for V in L, and W U is in L for W in F_o(U x), by composition), so U maps
// the whole cell onto the whole cell with labels L U^-1 of its image sheet. A repetitive scene
// then computes few cells of each orbit directly (the castle: ~2% of its discrete area). A cell is
// not carried when some V U^-1 is not a candidate: the image sheet computes that part itself.
void Engine::compute_sheets() {
  const int n = static_cast<int>(sheets_.size());
  UnionFind families(n);
  if (!opt_.carry_congruent_cells) {
    parallel_for(n, opt_.threads, [&](int i) { overlay(i); });
  } else {
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return sheet_motions_[a].size() < sheet_motions_[b].size(); });
    // A wave takes the next sheets in that order, but not two with the same number of motions or
    // the same discrete area to 1e-6 (likely congruent: the second one is then mostly carried in),
    // looking a few sheets ahead. Doubles only order the work here.
    constexpr size_t kWave = 4, kLookahead = 8;
    std::vector<long long> area_key(n);
    for (int s = 0; s < n; ++s)
      area_key[s] = std::llround(std::fabs(sheets_[s].discrete.chart_area()) *
                                 std::sqrt(sheets_[s].chart.area_scale2().get_d()) * 1e6);
    offered_.assign(n, std::vector<char>(n, 0));
    offer_incomplete_.assign(n, 0);
    std::vector<char> started(n, 0);
    std::vector<int> pending = order;
    while (!pending.empty()) {
      std::vector<int> wave;
      std::set<size_t> counts;
      std::set<long long> areas;
      for (size_t k = 0; k < pending.size() && k < kLookahead && wave.size() < kWave;)
        if (!counts.count(sheet_motions_[pending[k]].size()) && !areas.count(area_key[pending[k]])) {
          counts.insert(sheet_motions_[pending[k]].size());
          areas.insert(area_key[pending[k]]);
          wave.push_back(pending[k]);
          pending.erase(pending.begin() + k);
        } else {
          ++k;
        }
      for (int s : wave) started[s] = 1;
      family_root_.resize(n);
      for (int s = 0; s < n; ++s) family_root_[s] = families.find(s);
      // Sheets holding cells carried from one family run on one thread, one after the other,
      // each carrying its cells to the next ones of its job at once.
      std::map<int, std::vector<int>> jobs;
      for (int s : wave) jobs[families.find(s)].push_back(s);
      std::vector<std::vector<int>> list;
      for (auto& [root, sheets] : jobs) list.push_back(std::move(sheets));
      // A thread without a job of its own helps with the others' erosions (HelpBoard).
      std::atomic<size_t> next_job{0}, jobs_left{list.size()};
      parallel_for(opt_.threads, opt_.threads, [&](int) {
        for (size_t j; (j = next_job++) < list.size();) {
          struct Done {
            std::atomic<size_t>& left;
            ~Done() { --left; }  // also when the job throws: the helpers must stop
          } done{jobs_left};
          const std::vector<int>& job = list[j];
          for (size_t k = 0; k < job.size(); ++k) {
            overlay(job[k]);
            if (k + 1 == job.size()) break;
            std::vector<char> next(n, 0);
            for (size_t l = k + 1; l < job.size(); ++l) next[job[l]] = 1;
            carry_cells(job[k], next, nullptr);
          }
        }
        while (jobs_left > 0)
          if (!help_.help()) std::this_thread::sleep_for(std::chrono::microseconds(100));
      });
      // Then to the later waves, in order (so the result does not depend on the threads).
      std::vector<char> later(n, 0), to_carry(n, 0);
      for (int s = 0; s < n; ++s) later[s] = !started[s];
      for (int s : wave) to_carry[s] = 1;
      std::set<std::pair<int, std::vector<int>>> covered;
      for (int s : wave) {
        to_carry[s] = 0;
        carry_cells(s, later, &families, &to_carry, &covered);
      }
    }
  }
  std::map<int, std::vector<int>> by_root;
  for (int s = 0; s < n; ++s) by_root[families.find(s)].push_back(s);
  families_.clear();
  for (auto& [root, sheets] : by_root) families_.push_back(std::move(sheets));
  std::sort(families_.begin(), families_.end());
}

// The cells computed on `sheet` (not those carried in) moved onto the sheets b with open[b];
// `families` joins the source's and the targets' (null: they are one family already). With
// `pending` (the sheets of this wave still to carry from), a cell there that is the image of one
// carried now is marked in `covered` and not carried again: its orbit is the same.
void Engine::carry_cells(int sheet, const std::vector<char>& open, UnionFind* families,
                         const std::vector<char>* pending, std::set<std::pair<int, std::vector<int>>>* covered) {
  const Sheet& A = sheets_[sheet];
  // L U^-1, sorted; empty when some V U^-1 is not a candidate.
  auto labels_moved = [&](const std::vector<int>& L, int u) {
    std::vector<int> image = table_->each_times_inverse(L, u);
    if (std::find(image.begin(), image.end(), -1) != image.end()) return std::vector<int>{};
    std::sort(image.begin(), image.end());
    return image;
  };
  for (const auto& [region, L] : A.cells) {
    if (L.size() < 2 || A.carried_labels.count(L)) continue;
    if (covered && covered->count({sheet, L})) continue;
    // The stabiliser of the cell, {W in L : L W^-1 = L}: U and U W carry it to the same place.
    // Other W onto this sheet or a pending one name cells of the same orbit (covered).
    std::vector<int> stabiliser;
    for (int w : L) {
      if (w == 0) continue;
      const int t = image_sheet(sheet, w);
      const bool pending_target = t >= 0 && pending && (*pending)[t];
      if (t != sheet && !pending_target) continue;
      std::vector<int> image = labels_moved(L, w);
      if (image == L)
        stabiliser.push_back(w);
      else if (covered && !image.empty())
        covered->emplace(t, std::move(image));
    }
    std::set<int> cosets;
    for (int u : L) {
      if (u == 0) continue;
      const int b = image_sheet(sheet, u);
      if (b < 0 || !open[b]) continue;
      if (!stabiliser.empty()) {
        int first = u;
        for (int w : stabiliser) {
          const int uw = table_->product(u, w);  // in L: L W = L
          if (uw < 0) throw std::logic_error("internal error: a label times a stabiliser element is not a candidate");
          first = std::min(first, uw);
        }
        if (!cosets.insert(first).second) continue;
      }
      std::vector<int> image = labels_moved(L, u);
      if (image.empty()) {
        offer_incomplete_[b] = 1;
        continue;
      }
      Sheet& B = sheets_[b];
      if (B.known.count(image)) continue;  // the same cell, from another cell of its orbit
      auto placed = B.known.emplace(std::move(image), region.moved(A.chart, C_.motions[u], B.chart)).first;
      B.known_order.push_back(&placed->first);
      if (families) families->unite(sheet, b);
    }
  }
  // The cells carried into `sheet` were offered to the same targets by their sources.
  if (!A.carry_clash)
    for (int b = 0; b < static_cast<int>(open.size()); ++b)
      if (open[b]) offered_[b][sheet] = 1;
}

std::vector<Piece> Engine::pieces() {
  // Piece's move may throw (mpq_class members), so a growing vector would copy every region:
  // collect the components first and reserve.
  struct Source {
    int sheet;
    TileKind kind;
    const std::vector<int>* labels;
    const Vec3* dir;
    std::vector<ConicRegion> parts;
  };
  // One job per sheet (its regions share exact numbers only with each other), in sheet order.
  std::vector<std::vector<Source>> on_sheet(sheets_.size());
  for_each_sheet([&](int s) {
    Sheet& sh = sheets_[s];
    auto& v = on_sheet[s];
    for (auto& [reg, labels] : sh.cells) v.push_back({s, TileKind::Discrete, &labels, nullptr, reg.components()});
    v.push_back({s, TileKind::Planar, nullptr, nullptr, sh.planar.components()});
    for (auto& [d, reg] : sh.extrusion) v.push_back({s, TileKind::Extrusion, nullptr, &d, reg.components()});
  });
  std::vector<Source> sources;
  size_t total = 0;
  for (auto& v : on_sheet)
    for (Source& src : v) {
      total += src.parts.size();
      sources.push_back(std::move(src));
    }
  std::vector<Piece> out;
  out.reserve(total);
  for (Source& src : sources)
    for (ConicRegion& c : src.parts)
      out.push_back({src.sheet, src.kind, src.labels ? *src.labels : std::vector<int>{}, src.dir ? *src.dir : Vec3(),
                     std::move(c)});
  return out;
}

// Pieces of different sheets that share a border segment of positive length on a feature line and
// carry the same labels are one instance (connectivity across feature edges).
LineBorders Engine::line_borders(const std::vector<Piece>& P) const {
  // One job per sheet (a sheet's regions share exact numbers only with each other): the lines
  // in its plane against its pieces, skipping pieces whose exact u-range misses the segment's.
  const std::vector<std::vector<int>> on_sheet = pieces_by_sheet(P);
  std::vector<std::vector<int>> lines_of(sheets_.size());
  for (size_t s = 0; s < sheets_.size(); ++s) {
    const Plane& pl = sheets_[s].chart.plane;
    for (int l = 0; l < static_cast<int>(F_.lines.size()); ++l)
      if (dot(pl.n, F_.lines[l].p) == pl.d && dot(pl.n, F_.lines[l].q) == pl.d) lines_of[s].push_back(l);
  }
  std::vector<std::vector<std::tuple<int, int, std::shared_ptr<ConicRegion::Interval>>>> found(sheets_.size());
  for_each_sheet([&](int s) {
    const PlaneChart& ch = sheets_[s].chart;
    std::map<int, std::optional<ChartBox>> boxes;  // outer boxes of the pieces, once asked
    for (int l : lines_of[s]) {
      const FeatureLine& L = F_.lines[l];
      const P2 a = ch.to2d(L.p), b = ch.to2d(L.q);
      const auto reach = rational_interval(std::min(a.u, b.u), std::max(a.u, b.u));
      const ChartBox segment = chart_box(std::vector<P2>{a, b});
      for (int i : on_sheet[s]) {
        const auto range = P[i].region.u_range();
        if (!range || u_apart(*range, *reach)) continue;
        auto [box, fresh] = boxes.try_emplace(i);
        if (fresh) {
          ChartBox c;
          if (P[i].region.outer_box(&c.lo, &c.hi)) box->second = c;
        }
        if (!box->second || !box->second->meets(segment)) continue;
        for (auto& x : P[i].region.border_on_line(ch, L.p, L.q - L.p)) found[s].emplace_back(l, i, std::move(x));
      }
    }
  });
  // Per line, pieces in index order (the order the shared borders are listed in).
  LineBorders out(F_.lines.size());
  for (auto& per_sheet : found)
    for (auto& [l, i, x] : per_sheet) out[l].emplace_back(i, std::move(x));
  for (auto& iv : out)
    std::stable_sort(iv.begin(), iv.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  return out;
}

void Engine::connect(const std::vector<Piece>& P, const LineBorders& on_lines, UnionFind& uf) {
  for (const auto& iv : on_lines) {
    for (size_t a = 0; a < iv.size(); ++a)
      for (size_t b = a + 1; b < iv.size(); ++b) {
        const Piece &A = P[iv[a].first], &B = P[iv[b].first];
        if (A.sheet == B.sheet || A.kind != B.kind) continue;
        if (A.kind == TileKind::Discrete && A.labels != B.labels) continue;
        if (A.kind == TileKind::Extrusion && A.dir != B.dir) continue;
        if (A.kind == TileKind::Planar) continue;
        if (uf.find(iv[a].first) == uf.find(iv[b].first)) continue;
        if (intervals_overlap(*iv[a].second, *iv[b].second)) uf.unite(iv[a].first, iv[b].first);
      }
  }
}

std::vector<Profile> Engine::extrusion_profiles(const std::vector<Piece>& P, const LineBorders& on_lines,
                                               const std::vector<std::vector<int>>& pieces,
                                               const std::vector<Vec3>& dirs) {
  const auto unit = rational_interval(0, 1);  // the line's segment p + t (q - p)
  // A segment of a feature line (the whole line, or one run of it) tested against a piece.
  struct Query {
    int n, segment, piece;
  };
  struct Segment {
    Vec3 p, q;
  };
  std::vector<Segment> segments;
  // Whether the pieces come within r of the segments, one job per sheet (a sheet's regions share
  // exact numbers only with each other, as in overlay()).
  auto strip_hits = [&](const std::vector<std::vector<Query>>& on_sheet) {
    std::vector<std::vector<char>> hit(sheets_.size());
    for_each_sheet([&](int s) {
      const Sheet& sh = sheets_[s];
      std::map<int, ConicRegion> strips;  // the r-neighbourhood of a segment on this sheet
      for (const Query& q : on_sheet[s]) {
        auto strip = strips.find(q.segment);
        if (strip == strips.end()) {
          NearInput in;
          in.segments.push_back({segments[q.segment].p, segments[q.segment].q});
          strip = strips.emplace(q.segment, ConicRegion::near(sh.chart, in, opt_.r2, sh.lo, sh.hi)).first;
        }
        hit[s].push_back(P[q.piece].region.do_intersect(strip->second));
      }
    });
    return hit;
  };
  // Queues the pieces of instance n that may come within r of the segment.
  auto ask = [&](std::vector<std::vector<Query>>& on_sheet, int n, int segment) {
    const Segment& g = segments[segment];
    const Box3 lb = triangle_box({g.p, g.q, g.p});
    for (int pi : pieces[n]) {
      const Sheet& sh = sheets_[P[pi].sheet];
      const Plane& pl = sh.chart.plane;
      Rational h = dot(pl.n, g.p) - pl.d;  // the line is parallel to the sheet: constant height
      if (h * h >= opt_.r2 * norm2(pl.n)) continue;
      if (!boxes_meet(inflate(lb, r_up_), sh.box)) continue;
      const auto range = P[pi].region.u_range();
      if (!range || u_apart(*range, *u_reach(sh.chart, lb, r_up_))) continue;
      on_sheet[P[pi].sheet].push_back({n, segment, pi});
    }
  };

  // near[n][l]: line l is within r of instance n. A piece bordering the segment along a positive
  // length has points arbitrarily close to it; the other (instance, line) pairs are asked of the
  // pieces geometrically.
  std::vector<std::vector<char>> near(pieces.size(), std::vector<char>(F_.lines.size(), 0));
  for (const FeatureLine& L : F_.lines) segments.push_back({L.p, L.q});
  std::vector<std::vector<Query>> on_sheet(sheets_.size());
  for (size_t n = 0; n < pieces.size(); ++n)
    for (size_t l = 0; l < F_.lines.size(); ++l) {
      const FeatureLine& L = F_.lines[l];
      if (!parallel(L.dir, dirs[n])) continue;
      for (const auto& [pi, iv] : on_lines[l])
        if (std::find(pieces[n].begin(), pieces[n].end(), pi) != pieces[n].end() && intervals_overlap(*iv, *unit))
          near[n][l] = 1;
      if (!near[n][l]) ask(on_sheet, static_cast<int>(n), static_cast<int>(l));
    }
  std::vector<std::vector<char>> hit = strip_hits(on_sheet);
  for (size_t s = 0; s < sheets_.size(); ++s)
    for (size_t k = 0; k < on_sheet[s].size(); ++k)
      if (hit[s][k]) near[on_sheet[s][k].n][on_sheet[s][k].segment] = 1;

  // The faces along a line (in-face direction, and the outward normal under `oriented`) change
  // only at its event points, which an extrusion instance stays r away from (SPEC §1): the
  // profile takes the faces of the run between events that the instance is near.
  std::vector<std::vector<std::vector<std::pair<Vec3, Vec3>>>> runs(F_.lines.size());  // faces per run
  std::vector<std::vector<int>> run_segment(F_.lines.size());
  for (size_t l = 0; l < F_.lines.size(); ++l) {
    const FeatureLine& L = F_.lines[l];
    for (int e_id : L.edges) {
      const FeatureEdge& e = F_.edges[e_id];
      std::vector<std::pair<Vec3, Vec3>> faces;
      for (int f : e.faces) {
        Vec3 nrm = opt_.oriented ? Rational(F_.face_side[f]) * F_.planes[F_.face_plane[f]].n : Vec3();
        faces.push_back({in_face_direction(scene_, e, f), nrm});
      }
      std::sort(faces.begin(), faces.end());
      const Vec3 &a = scene_.vertices()[e.a], &b = scene_.vertices()[e.b];
      const bool fresh = runs[l].empty() || runs[l].back() != faces;
      if (fresh) {
        runs[l].push_back(std::move(faces));
        run_segment[l].push_back(static_cast<int>(segments.size()));
        segments.push_back({a, b});
      }
      Segment& g = segments[run_segment[l].back()];  // the run's ends, extreme along the line
      for (const Vec3* v : {&a, &b}) {
        if (dot(*v, L.dir) < dot(g.p, L.dir)) g.p = *v;
        if (dot(*v, L.dir) > dot(g.q, L.dir)) g.q = *v;
      }
    }
  }
  std::vector<std::vector<int>> run_of(pieces.size(), std::vector<int>(F_.lines.size(), 0));
  std::vector<std::vector<Query>> on_runs(sheets_.size());
  for (size_t n = 0; n < pieces.size(); ++n)
    for (size_t l = 0; l < F_.lines.size(); ++l)
      if (near[n][l] && runs[l].size() > 1) {
        run_of[n][l] = -1;
        for (int seg : run_segment[l]) ask(on_runs, static_cast<int>(n), seg);
      }
  hit = strip_hits(on_runs);
  for (size_t s = 0; s < sheets_.size(); ++s)
    for (size_t k = 0; k < on_runs[s].size(); ++k) {
      const Query& q = on_runs[s][k];
      if (!hit[s][k]) continue;
      for (size_t l = 0; l < F_.lines.size(); ++l) {
        const auto& segs = run_segment[l];
        auto it = std::find(segs.begin(), segs.end(), q.segment);
        if (it == segs.end()) continue;
        const int run = static_cast<int>(it - segs.begin());
        if (run_of[q.n][l] < 0 || run < run_of[q.n][l]) run_of[q.n][l] = run;
      }
    }

  std::vector<Profile> out(pieces.size());
  for (size_t n = 0; n < pieces.size(); ++n) {
    out[n].d = dirs[n];
    for (size_t l = 0; l < F_.lines.size(); ++l) {
      if (!near[n][l]) continue;
      if (run_of[n][l] < 0) throw std::logic_error("internal error: an extrusion instance near a line is near none of its runs");
      out[n].points.push_back(F_.lines[l].p);
      out[n].faces.push_back(runs[l][run_of[n][l]]);
    }
  }
  return out;
}

// Signed squared offsets of the parallel sheets within r of a planar instance, up to the flip
// of the normal; under `oriented` each offset carries the sheet's side relative to ours.
std::vector<Rational> Engine::sheet_configuration(const std::vector<Piece>& P, const std::vector<int>& pieces) {
  std::vector<Rational> key;
  if (pieces.empty()) return key;
  const Sheet& sh = sheets_[P[pieces[0]].sheet];
  const Plane& pl = sh.chart.plane;
  std::vector<std::pair<Rational, int>> offs;
  for (const Sheet& other : sheets_) {
    if (&other == &sh) continue;
    const Plane& q = other.chart.plane;
    if (q.n != pl.n) continue;
    Rational delta = q.d - pl.d;
    Rational d2 = delta * delta / norm2(pl.n);
    if (d2 >= opt_.r2 && delta != 0) continue;
    if (!boxes_meet(inflate(other.box, r_up_), sh.box)) continue;
    const auto reach = u_reach(sh.chart, other.box, r_up_);
    std::vector<int> close;
    for (int pi : pieces)
      if (auto range = P[pi].region.u_range(); range && !u_apart(*range, *reach)) close.push_back(pi);
    if (close.empty()) continue;
    const ConicRegion around = ConicRegion::near(sh.chart, faces_input(other.faces), opt_.r2, sh.lo, sh.hi);
    bool near = false;
    for (int pi : close) near = near || P[pi].region.do_intersect(around);
    if (!near) continue;
    offs.push_back({sgn(delta) * d2, other.key.side * sh.key.side});
  }
  auto encode = [](std::vector<std::pair<Rational, int>> v) {
    std::sort(v.begin(), v.end());
    std::vector<Rational> out;
    for (auto& [o, s] : v) {
      out.push_back(o);
      out.push_back(s);
    }
    return out;
  };
  std::vector<Rational> k1 = encode(offs);
  for (auto& o : offs) o.first = -o.first;
  std::vector<Rational> k2 = encode(offs);
  return std::min(k1, k2);
}

Decomposition Engine::run() {
  auto t_start = Clock::now();
  Decomposition D;
  D.input = scene_.path();
  D.options = opt_;
  D.dropped_degenerate = scene_.dropped_degenerate();
  D.dropped_duplicate = scene_.dropped_duplicate();
  if (sgn(opt_.r2) <= 0) throw InputError("r must be > 0");

  auto t = Clock::now();
  F_ = extract_features(scene_);
  if (opt_.oriented) check_orientable(scene_, F_);
  check_precision(scene_, F_, opt_.r2);
  D.stats.seconds.features = since(t);
  r_up_ = sqrt_upper(opt_.r2);

  t = Clock::now();
  progress("candidates...");
  C_ = generate_candidates(scene_, F_, {opt_.r2, opt_.oriented, opt_.reflections, opt_.threads});
  progress(std::to_string(C_.frames) + " frames, " + std::to_string(C_.motions.size()) + " motions");
  table_ = std::make_unique<MotionTable>(C_.motions, opt_.integer_products);
  D.stats.seconds.candidates = since(t);
  record_irrational_alignments(D, C_);

  t = Clock::now();
  progress("slippage...");
  build_sheets();
  compute_events();
  // Sheets are independent (each owns its exact numbers: CORE's are not shared across threads).
  parallel_for(static_cast<int>(sheets_.size()), opt_.threads, [&](int i) { slippage(sheets_[i]); });
  D.stats.seconds.slippage = since(t);

  // Per-motion regions and the per-sheet overlay (cells split by each P_T).
  t = Clock::now();
  for (int i = 0; i < static_cast<int>(F_.planes.size()); ++i) plane_index_[F_.planes[i]] = i;
  sheet_motions_.assign(sheets_.size(), {});
  {
    std::vector<Box3> sheet_boxes;
    for (const Sheet& sh : sheets_) sheet_boxes.push_back(sh.box);
    BoxGrid sheet_grid(sheet_boxes, 4 * r_up_ + 1);
    // The sheets each distinct window meets, then per motion the union of its windows', on
    // contiguous ranges of the thread pool, merged in order.
    std::vector<std::vector<int>> window_sheets(C_.window_boxes.size());
    parallel_for(static_cast<int>(window_sheets.size()), opt_.threads,
                 [&](int w) { window_sheets[w] = sheet_grid.query(C_.window_boxes[w]); });
    const int nm = static_cast<int>(C_.motions.size()), parts = std::max(1, std::min(nm - 1, 16 * opt_.threads));
    std::vector<std::vector<std::pair<int, int>>> found(parts);  // (sheet, motion)
    parallel_for(parts, opt_.threads, [&](int c) {
      const int lo = 1 + static_cast<int>(static_cast<long long>(nm - 1) * c / parts);
      const int hi = 1 + static_cast<int>(static_cast<long long>(nm - 1) * (c + 1) / parts);
      for (int m = lo; m < hi; ++m) {
        std::vector<int> hit;
        for (int w : C_.windows[m]) hit.insert(hit.end(), window_sheets[w].begin(), window_sheets[w].end());
        std::sort(hit.begin(), hit.end());
        hit.erase(std::unique(hit.begin(), hit.end()), hit.end());
        for (int s : hit) found[c].emplace_back(s, m);
      }
    });
    for (const auto& part : found)
      for (const auto& [s, m] : part) sheet_motions_[s].push_back(m);
  }
  {
    for (Sheet& sh : sheets_) sh.rotated.resize(table_->rotation_count());
  }
  overlay_seconds_.assign(sheets_.size(), 0);
  sheet_seconds_.assign(sheets_.size(), 0);
  // Sheets are independent here; each is computed sequentially, so the result does not depend
  // on the number of threads.
  progress("regions and overlay on " + std::to_string(sheets_.size()) + " sheets...");
  const auto t_sheets = Clock::now();
  compute_sheets();
  // Wall time of the parallel stage, split between regions and overlay in proportion to the
  // per-sheet times (their sums exceed the wall time with several threads).
  double split = 0, all = 0;
  for (size_t i = 0; i < sheets_.size(); ++i) {
    split += overlay_seconds_[i];
    all += sheet_seconds_[i];
  }
  D.stats.seconds.overlay = all > 0 ? since(t_sheets) * split / all : 0;
  for (const Sheet& sh : sheets_) {
    D.stats.windows_eroded += sh.eroded_windows;
    D.stats.windows_covered += sh.covered_windows;
    D.stats.cells_carried += static_cast<long long>(sh.carried_labels.size());
    D.stats.cells_computed += static_cast<long long>(sh.cells.size() - sh.carried_labels.size());
  }
  D.stats.seconds.regions = since(t) - D.stats.seconds.overlay;

  // Instances.
  t = Clock::now();
  progress("instances and classes...");
  std::vector<Piece> P = pieces();
  UnionFind uf(static_cast<int>(P.size()));
  progress(std::to_string(P.size()) + " pieces; connecting across feature edges...");
  const LineBorders on_lines = line_borders(P);
  connect(P, on_lines, uf);
  progress("areas and polylines...");
  // Polylines per sheet, so that two pieces sharing an arc get the same points (display only).
  const double tol = opt_.tolerance > 0 ? opt_.tolerance : std::sqrt(opt_.r2.get_d()) / 100;
  std::vector<std::vector<std::vector<std::vector<std::array<double, 2>>>>> piece_polylines(P.size());
  {
    const std::vector<std::vector<int>> on_sheet = pieces_by_sheet(P);
    for_each_sheet([&](int s) {
      std::vector<const ConicRegion*> regions;
      for (int i : on_sheet[s]) regions.push_back(&P[i].region);
      auto lines = ConicRegion::polylines_of(regions, tol);
      for (size_t k = 0; k < lines.size(); ++k) piece_polylines[on_sheet[s][k]] = std::move(lines[k]);
    });
  }
  std::map<int, int> root_instance;
  for (int i = 0; i < static_cast<int>(P.size()); ++i) {
    int r = uf.find(i);
    auto it = root_instance.emplace(r, static_cast<int>(D.instances.size()));
    if (it.second) {
      TileInstance inst;
      inst.id = it.first->second;
      inst.kind = P[i].kind;
      if (P[i].kind == TileKind::Discrete) inst.motions = P[i].labels;
      if (P[i].kind == TileKind::Extrusion) inst.direction = P[i].dir;
      D.instances.push_back(inst);
    }
    P[i].instance = it.first->second;
    TileInstance& inst = D.instances[P[i].instance];
    const Sheet& sh = sheets_[P[i].sheet];
    double scale = std::sqrt(sh.chart.area_scale2().get_d());
    inst.area += std::fabs(P[i].region.chart_area()) * scale;
    for (auto& poly : piece_polylines[i]) {
      TilePiece tp;
      tp.plane = sh.key.plane;
      for (auto& loop : poly) {
        std::vector<std::array<double, 3>> l3;
        for (auto& q : loop) {
          std::array<double, 3> x;
          for (int k = 0; k < 3; ++k)
            x[k] = sh.chart.o[k].get_d() + q[0] * sh.chart.ea[k].get_d() + q[1] * sh.chart.eb[k].get_d();
          l3.push_back(x);
        }
        tp.loops.push_back(std::move(l3));
      }
      inst.pieces.push_back(std::move(tp));
    }
  }

  // Adjacency between different instances (Sec. 6 docking sites): exact shared borders of
  // positive length, inside a sheet (common arcs of two pieces) and across feature lines (common
  // intervals of two pieces of different sheets, the same test that connect() uses).
  progress("adjacency...");
  auto t_adj = Clock::now();
  std::map<std::pair<int, int>, std::vector<std::unique_ptr<SharedBorder>>> shared;
  {
    auto add = [&](int i, int j, std::unique_ptr<SharedBorder> b) {
      if (!b) return;
      const int a = std::min(P[i].instance, P[j].instance), c = std::max(P[i].instance, P[j].instance);
      shared[{a, c}].push_back(std::move(b));
    };
    const std::vector<std::vector<int>> on_sheet = pieces_by_sheet(P);
    // One job per sheet: a sheet's pieces share exact numbers only with each other (as in overlay()).
    std::vector<std::vector<std::tuple<int, int, std::unique_ptr<SharedBorder>>>> in_sheet(sheets_.size());
    for_each_sheet([&](int s) {
      std::vector<const ConicRegion*> regions;
      std::vector<int> group;
      for (int i : on_sheet[s]) {
        regions.push_back(&P[i].region);
        group.push_back(P[i].instance);
      }
      for (auto& f : SharedBorder::among(regions, group, sheets_[s].chart))
        in_sheet[s].emplace_back(on_sheet[s][f.i], on_sheet[s][f.j], std::move(f.border));
    });
    for (auto& found : in_sheet)
      for (auto& [i, j, b] : found) add(i, j, std::move(b));
    for (size_t l = 0; l < F_.lines.size(); ++l) {
      const FeatureLine& L = F_.lines[l];
      const Vec3 d = L.q - L.p;
      const auto& iv = on_lines[l];
      // Pairs whose certified enclosures overlap, swept along the line, then in index order.
      std::vector<std::pair<double, double>> bounds;
      std::vector<size_t> order(iv.size());
      for (size_t a = 0; a < iv.size(); ++a) bounds.push_back(interval_bounds(*iv[a].second));
      std::iota(order.begin(), order.end(), 0);
      std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return bounds[a].first < bounds[b].first; });
      std::vector<std::pair<size_t, size_t>> pairs;
      for (size_t x = 0; x < order.size(); ++x)
        for (size_t y = x + 1; y < order.size() && bounds[order[y]].first <= bounds[order[x]].second; ++y)
          pairs.emplace_back(std::min(order[x], order[y]), std::max(order[x], order[y]));
      std::sort(pairs.begin(), pairs.end());
      for (const auto& [a, b] : pairs) {
        const int i = iv[a].first, j = iv[b].first;
        if (P[i].sheet == P[j].sheet || P[i].instance == P[j].instance) continue;
        add(i, j, SharedBorder::of_intervals(*iv[a].second, *iv[b].second, L.p, d));
      }
    }
    for (auto& [key, parts] : shared) {
      TileAdjacency adj;
      adj.a = key.first;
      adj.b = key.second;
      std::string exact = "[";
      for (size_t k = 0; k < parts.size(); ++k) {
        adj.length += parts[k]->length();
        for (auto& line : parts[k]->polylines(tol)) adj.polylines.push_back(std::move(line));
        if (opt_.exact_boundaries) exact += (k ? "," : "") + parts[k]->exact_json();
      }
      if (opt_.exact_boundaries) adj.exact = exact + "]";
      D.adjacency.push_back(std::move(adj));
    }
  }
  D.stats.seconds.adjacency = since(t_adj);

  if (opt_.exact_boundaries) {
    // Per instance and piece: the sheet's chart X(u,v) = o + u ea + v eb and the exact border arcs
    // r u^2 + s v^2 + t uv + p u + q v + w = 0 between algebraic endpoints.
    std::ostringstream js;
    auto vec = [](const Vec3& v) {
      return "[\"" + to_string(v.x) + "\",\"" + to_string(v.y) + "\",\"" + to_string(v.z) + "\"]";
    };
    js << "{\"format\":\"microtiles-boundaries/1\",\"pieces\":[";
    for (size_t i = 0; i < P.size(); ++i) {
      const PlaneChart& ch = sheets_[P[i].sheet].chart;
      js << (i ? "," : "") << "{\"instance\":" << P[i].instance << ",\"plane\":" << sheets_[P[i].sheet].key.plane
         << ",\"chart\":{\"o\":" << vec(ch.o) << ",\"ea\":" << vec(ch.ea) << ",\"eb\":" << vec(ch.eb)
         << "},\"loops\":" << P[i].region.exact_boundary_json() << "}";
    }
    js << "]}";
    D.boundaries_json = js.str();
  }

  progress("discrete classes...");
  // Classes. Discrete: tau ~ T(tau) for T in F_o(tau); F_o(T tau) = F_o(tau) T^-1 names the target.
  const int ni = static_cast<int>(D.instances.size());
  UnionFind cuf(ni);
  std::vector<std::vector<int>> inst_pieces(ni);
  for (int i = 0; i < static_cast<int>(P.size()); ++i) inst_pieces[P[i].instance].push_back(i);
  // A face under each instance's first piece, one job per sheet (see the shared borders above).
  std::vector<std::vector<int>> first_on_sheet(sheets_.size());
  for (const auto& inst : D.instances) first_on_sheet[P[inst_pieces[inst.id][0]].sheet].push_back(inst.id);
  for_each_sheet([&](int s) {
    const Sheet& sh = sheets_[s];
    if (first_on_sheet[s].empty()) return;
    // The sheet's faces in its chart, with their chart boxes (once, not per instance).
    std::vector<std::array<P2, 3>> face2;
    std::vector<ChartBox> face_box;
    for (int f : sh.faces) {
      const auto& t = tris_[f];
      face2.push_back({sh.chart.to2d(t[0]), sh.chart.to2d(t[1]), sh.chart.to2d(t[2])});
      face_box.push_back(chart_box(std::vector<std::array<P2, 3>>{face2.back()}));
    }
    std::vector<std::optional<ConicRegion>> face_region(sh.faces.size());  // built once asked
    for (int id : first_on_sheet[s]) {
      const Piece& piece = P[inst_pieces[id][0]];
      const auto range = piece.region.u_range();
      ChartBox box;
      if (!range || !piece.region.outer_box(&box.lo, &box.hi)) continue;
      for (size_t k = 0; k < sh.faces.size(); ++k) {
        const int f = sh.faces[k];
        if (!face_box[k].meets(box) || u_apart(*range, *u_reach(sh.chart, tri_boxes_[f], 0))) continue;
        if (!face_region[k]) face_region[k] = ConicRegion::from_rational(RatPolygonSet::from_triangles({face2[k]}));
        if (piece.region.do_intersect(*face_region[k])) {
          D.instances[id].face = f;
          break;
        }
      }
    }
  });
  progress("motion images of discrete instances...");
  // Instances holding a motion: T(tau) has T^-1 in its F_o, which narrows the search at once.
  std::vector<std::vector<int>> holders(C_.motions.size());
  for (const auto& inst : D.instances)
    for (int m : inst.motions) holders[m].push_back(inst.id);
  auto label_count = [&](int j) { return D.instances[j].motions.size(); };
  for (auto& h : holders)  // by label count, so that those with as many labels are one range
    std::stable_sort(h.begin(), h.end(), [&](int a, int b) { return label_count(a) < label_count(b); });
  // Candidates narrowed by rational motions and lookups; the rare ties settled by exact point
  // location.
  std::vector<int> discrete_ids;
  for (const auto& inst : D.instances)
    if (inst.kind == TileKind::Discrete) discrete_ids.push_back(inst.id);
  // The image holds T^-1 among as many labels, and a piece on the sheet T carries tau's first
  // piece onto; most often that leaves one. The inverses of the labels are looked up once.
  std::vector<int> inverse_of(C_.motions.size(), -2);
  for (int id : discrete_ids)
    for (int m : D.instances[id].motions) inverse_of[m] = -1;
  parallel_for(static_cast<int>(C_.motions.size()), opt_.threads, [&](int m) {
    if (inverse_of[m] == -1) inverse_of[m] = table_->times_inverse(0, m);  // motions[0] is the identity
  });
  // T(tau) is the image itself, so the image's box meets the box of T(box of tau): boxes of the
  // discrete instances from their pieces' outer boxes.
  std::vector<std::optional<Box3>> inst_box(ni);
  for (const Piece& piece : P) {
    ChartBox c;
    if (piece.kind != TileKind::Discrete || !piece.region.outer_box(&c.lo, &c.hi)) continue;
    const Box3 b = space_box(sheets_[piece.sheet].chart, c);
    std::optional<Box3>& all = inst_box[piece.instance];
    all = all ? merge(*all, b) : b;
  }
  std::vector<std::vector<int>> sheets_of(ni);  // per instance, sorted
  for (size_t i = 0; i < P.size(); ++i) sheets_of[P[i].instance].push_back(P[i].sheet);
  for (auto& v : sheets_of) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  for (int id : discrete_ids) {  // the rotated planes, once per sheet and rotation, before the threads read them
    Sheet& first = sheets_[P[inst_pieces[id][0]].sheet];
    for (int m : D.instances[id].motions)
      if (!first.rotated[table_->rotation_id(m)].known) first.rotated[table_->rotation_id(m)] = rotated_plane(first, C_.motions[m]);
  }
  // The image of instance `inst` under its label slot mk, by narrowing (safe on threads): set
  // when one candidate is left, else the candidates are kept in `tied` (settled by settle()).
  auto direct_image = [&](TileInstance& inst, size_t mk, std::vector<std::pair<size_t, std::vector<int>>>& tied) {
    const int m = inst.motions[mk];
    if (m == 0) {
      inst.images[mk] = inst.id;
      return;
    }
    const int first_sheet = P[inst_pieces[inst.id][0]].sheet;
    std::vector<int> same;
    if (inverse_of[m] >= 0) {
      const std::vector<int>& h = holders[inverse_of[m]];
      const size_t count = inst.motions.size();
      const auto lo = std::partition_point(h.begin(), h.end(), [&](int j) { return label_count(j) < count; });
      const auto hi = std::partition_point(lo, h.end(), [&](int j) { return label_count(j) == count; });
      if (hi - lo == 1) {
        same.push_back(*lo);
      } else if (const int target = image_sheet(first_sheet, m, sheets_[first_sheet].rotated[table_->rotation_id(m)]);
                 target >= 0 && inst_box[inst.id]) {
        const Box3 image = rigid_image_box(*inst_box[inst.id], C_.motions[m]);
        for (auto it = lo; it != hi; ++it)
          if (std::binary_search(sheets_of[*it].begin(), sheets_of[*it].end(), target) && inst_box[*it] &&
              boxes_meet(*inst_box[*it], image))
            same.push_back(*it);
      }
    }
    // Narrow the candidates to those whose F_o holds U T^-1 for the labels U of tau, one label at
    // a time, until at most one is left (the image's F_o is exactly F_o(tau) T^-1).
    for (size_t k = 0; k < inst.motions.size() && same.size() > 1; ++k) {
      if (inst.motions[k] == 0) continue;  // U = id gives T^-1, which they all hold
      const int ut = table_->times_inverse(inst.motions[k], m);
      if (ut < 0) {
        same.clear();
        break;
      }
      std::vector<int> keep;
      for (int j : same)
        if (std::binary_search(D.instances[j].motions.begin(), D.instances[j].motions.end(), ut))
          keep.push_back(j);
      same.swap(keep);
    }
    if (same.size() == 1)
      inst.images[mk] = same[0];
    else if (!same.empty())
      tied.emplace_back(mk, std::move(same));
  };
  // Ties settled by exact point location (CORE: not on the threads).
  auto settle = [&](TileInstance& inst, const std::vector<std::pair<size_t, std::vector<int>>>& tied) {
    const Piece& src = P[inst_pieces[inst.id][0]];
    for (const auto& [mk, candidates] : tied)
      for (int j : candidates) {
        for (int pi : inst_pieces[j])
          if (src.region.maps_into(sheets_[src.sheet].chart, C_.motions[inst.motions[mk]], P[pi].region,
                                   sheets_[P[pi].sheet].chart)) {
            inst.images[mk] = j;
            break;
          }
        if (inst.images[mk] >= 0) break;
      }
  };
  // One instance per orbit, in instance order, gets its images directly; each of its images
  // U(tau) then follows from them: T'(U tau) = (T' U)(tau), and T' U is a label of tau (F_o(U tau)
  // = F_o(tau) U^-1). Labels where that fails are found directly too.
  std::vector<int> source(ni, -1);  // the orbit's first instance
  std::vector<size_t> via(ni, 0);   // its label slot U with U(first) = this instance
  for (int id : discrete_ids) {
    TileInstance& inst = D.instances[id];
    inst.images.assign(inst.motions.size(), -1);
    if (source[id] >= 0) continue;
    std::vector<std::pair<size_t, std::vector<int>>> tied;
    for (size_t mk = 0; mk < inst.motions.size(); ++mk) direct_image(inst, mk, tied);
    settle(inst, tied);
    for (size_t mk = 0; mk < inst.motions.size() && opt_.orbit_images; ++mk) {
      const int j = inst.images[mk];
      if (j > id && source[j] < 0) {
        source[j] = id;
        via[j] = mk;
      }
    }
  }
  std::vector<std::vector<std::pair<size_t, std::vector<int>>>> ties(ni);  // (label slot, candidates)
  parallel_for(static_cast<int>(discrete_ids.size()), opt_.threads, [&](int n) {
    TileInstance& inst = D.instances[discrete_ids[n]];
    if (source[inst.id] < 0) return;
    const TileInstance& first = D.instances[source[inst.id]];
    for (size_t mk = 0; mk < inst.motions.size(); ++mk) {
      if (inst.motions[mk] != 0) {
        const int v = table_->product(inst.motions[mk], first.motions[via[inst.id]]);
        if (v >= 0) {
          auto at = std::lower_bound(first.motions.begin(), first.motions.end(), v);
          if (at != first.motions.end() && *at == v && first.images[at - first.motions.begin()] >= 0) {
            inst.images[mk] = first.images[at - first.motions.begin()];
            continue;
          }
        }
      }
      direct_image(inst, mk, ties[inst.id]);
    }
  });
  long long inconsistent = 0;
  for (int id : discrete_ids) {
    TileInstance& inst = D.instances[id];
    settle(inst, ties[id]);
    for (size_t mk = 0; mk < inst.motions.size(); ++mk) {
      if (inst.motions[mk] == 0) continue;
      if (inst.images[mk] < 0) {
        ++inconsistent;
        continue;
      }
      cuf.unite(id, inst.images[mk]);
    }
  }
  if (inconsistent > 0) {
    std::cerr << "warning: " << inconsistent
              << " motion image(s) of instances not found; result marked incomplete\n";
    D.complete = false;
  }
  progress("docking images...");
  // Docking images of the adjacencies with exactly one discrete end τ: where each T in F_o(τ)
  // sends the docking site, found among the neighbours of T(τ) by an exact point test.
  {
    std::vector<std::vector<int>> neighbours(ni);
    std::vector<std::vector<int>> docked(ni);  // per discrete τ: its adjacencies with a slippable end
    for (size_t a = 0; a < D.adjacency.size(); ++a) {
      const TileAdjacency& adj = D.adjacency[a];
      neighbours[adj.a].push_back(adj.b);
      neighbours[adj.b].push_back(adj.a);
      const bool da = D.instances[adj.a].kind == TileKind::Discrete, db = D.instances[adj.b].kind == TileKind::Discrete;
      if (da != db) docked[da ? adj.a : adj.b].push_back(static_cast<int>(a));
    }
    t_adj = Clock::now();
    auto site_of = [&](const TileAdjacency& adj) -> const SharedBorder& { return *shared.at({adj.a, adj.b}).front(); };
    // The neighbour of T(τ) = img (T = motions[k] of τ) whose closure holds T(site), -1 if not one.
    auto dock = [&](const TileAdjacency& adj, const TileInstance& tau, size_t k) {
      const int m = tau.motions[k], img = tau.images[k];
      if (m == 0) return tau.id == adj.a ? adj.b : adj.a;
      if (img < 0) return -1;
      const SharedBorder& site = site_of(adj);
      const RigidMotion& T = C_.motions[m];
      // T(p) lies on the border of T(τ), so it is in the closure of a neighbour c exactly when it
      // lies on a border T(τ) shares with c; those are compared curve by curve. Only when that
      // does not tell, or finds nothing, the closures are searched with point locations.
      int found = -1, count = 0;
      bool unsure = false;
      for (int c : neighbours[img]) {
        bool on = false;
        for (const auto& b : shared.at({std::min(img, c), std::max(img, c)})) {
          const SharedBorder::SiteVerdict v = site.site_on(T, *b);
          on = v == SharedBorder::SiteVerdict::Yes;
          unsure |= v == SharedBorder::SiteVerdict::Unknown;
          if (on) break;
        }
        if (on) {
          found = c;
          ++count;
        }
      }
      auto by_closures = [&] {
        int hit = -1, hits = 0;
        for (int c : neighbours[img])
          for (int pi : inst_pieces[c])
            if (site.maps_into(T, P[pi].region, sheets_[P[pi].sheet].chart)) {
              hit = c;
              ++hits;
              break;
            }
        return hits == 1 ? hit : -1;
      };
      if (unsure || count == 0) return by_closures();
#ifndef NDEBUG
      if ((count == 1 ? found : -1) != by_closures())
        throw std::logic_error("internal error: docking image by shared borders differs from the point test");
#endif
      return count == 1 ? found : -1;
    };
    // Within a class the answers carry over. Let ρ be the first instance of the class and
    // σ = S(ρ) with S in F_o(ρ); an adjacency of σ with site p asks, for each U in F_o(σ), for the
    // neighbour of U(σ) holding U(p). With V = U S in F_o(ρ) and U(σ) = V(ρ) that is the neighbour of
    // V(ρ) holding V(x), x = S^-1(p): one question per point x of ρ, whatever σ asks it. A carrier
    // keeps the answers for one x by the slot of V in F_o(ρ) (-2: not known); a site that maps
    // exactly onto a carrier's x copies them, any other slot is computed (and its site becomes a
    // carrier).
    struct Carrier {
      int adjacency;
      RigidMotion S_inverse;  // x = S^-1(site of the adjacency)
      std::vector<int> answer;
    };
    std::map<int, int> first_of_class;  // union-find root -> first discrete instance
    for (const auto& inst : D.instances)
      if (inst.kind == TileKind::Discrete) first_of_class.emplace(cuf.find(inst.id), inst.id);
    std::map<int, std::vector<Carrier>> carriers;  // by ρ
    for (const auto& sigma : D.instances) {
      if (sigma.kind != TileKind::Discrete || docked[sigma.id].empty()) continue;
      const TileInstance& rho = D.instances[first_of_class.at(cuf.find(sigma.id))];
      int j = -1;  // the slot of S in F_o(ρ)
      for (size_t k = 0; k < rho.images.size() && j < 0; ++k)
        if (rho.images[k] == sigma.id) j = static_cast<int>(k);
      std::vector<int> slot;  // slot[k]: that of V = U S in F_o(ρ) for U = motions[k] of σ, or -1
      if (j >= 0) {
        for (size_t k = 0; k < sigma.motions.size(); ++k) {
          int v = -1;
          const int V = table_->product(sigma.motions[k], rho.motions[j]);  // U S
          if (V >= 0) {
            auto it = std::lower_bound(rho.motions.begin(), rho.motions.end(), V);
            if (it != rho.motions.end() && *it == V) v = static_cast<int>(it - rho.motions.begin());
          }
          // Identities answer by definition (the adjacency's other end), not by the point test.
          if (v >= 0 && (sigma.motions[k] == 0 || rho.motions[v] == 0 || sigma.images[k] < 0 ||
                         sigma.images[k] != rho.images[v]))
            v = -1;
          slot.push_back(v);
        }
      }
      std::vector<Carrier>& known = carriers[rho.id];
      for (int a : docked[sigma.id]) {
        TileAdjacency& adj = D.adjacency[a];
        const Carrier* from = nullptr;
        if (j >= 0)
          for (const Carrier& c : known)
            if (site_of(D.adjacency[c.adjacency]).site_maps_to(C_.motions[rho.motions[j]] * c.S_inverse, site_of(adj))) {
              from = &c;
              break;
            }
        adj.images.resize(sigma.motions.size());
        for (size_t k = 0; k < adj.images.size(); ++k) {
          const int v = slot.empty() ? -1 : slot[k];
          if (from && v >= 0 && from->answer[v] != -2) {
            adj.images[k] = from->answer[v];
#ifndef NDEBUG
            if (adj.images[k] != dock(adj, sigma, k))
              throw std::logic_error("internal error: a docking image carried over within a class differs");
#endif
          } else {
            adj.images[k] = dock(adj, sigma, k);
          }
        }
        if (!from && j >= 0) {
          Carrier c{a, C_.motions[rho.motions[j]].inverse(), std::vector<int>(rho.motions.size(), -2)};
          for (size_t k = 0; k < slot.size(); ++k)
            if (slot[k] >= 0) c.answer[slot[k]] = adj.images[k];
          known.push_back(std::move(c));
        }
      }
    }
    D.stats.seconds.adjacency += since(t_adj);
  }
  progress("slippable classes...");
  // Slippable classes (SPEC §1): planar components by their sheet configuration, extrusion
  // components by exact congruence of their cross-section profile.
  std::vector<int> planar_ids, extrusion_ids;
  for (const auto& inst : D.instances) {
    if (inst.kind == TileKind::Planar) planar_ids.push_back(inst.id);
    if (inst.kind == TileKind::Extrusion) extrusion_ids.push_back(inst.id);
  }
  {
    std::map<std::vector<Rational>, int> by_config;
    for (int id : planar_ids) {
      auto key = sheet_configuration(P, inst_pieces[id]);
      auto it = by_config.emplace(key, id);
      if (!it.second) cuf.unite(id, it.first->second);
    }
  }
  {
    std::vector<std::vector<int>> pieces_of;
    std::vector<Vec3> dirs;
    for (int id : extrusion_ids) {
      pieces_of.push_back(inst_pieces[id]);
      dirs.push_back(*D.instances[id].direction);
    }
    const std::vector<Profile> profiles = extrusion_profiles(P, on_lines, pieces_of, dirs);
    std::vector<int> reps;  // one instance per class found so far
    for (size_t i = 0; i < extrusion_ids.size(); ++i) {
      bool placed = false;
      for (int r : reps)
        if (congruent(profiles[r], profiles[i])) {
          cuf.unite(extrusion_ids[i], extrusion_ids[r]);
          placed = true;
          break;
        }
      if (!placed) reps.push_back(static_cast<int>(i));
    }
  }
  number_classes(D, cuf);
  progress("classes done");
  D.stats.seconds.classes = since(t);

  fill_scene_stats(D, scene_, F_, std::move(C_));
  keep_tile_motions(D);
  D.stats.seconds.total = since(t_start);
  return D;
}

}  // namespace

Decomposition decompose(const Scene& scene, const Options& options) {
  CoreSandbox sandbox;  // CORE's diagnostics file, for library callers too (issue 28)
  Engine e(scene, options);
  return e.run();
}

}  // namespace microtiles
