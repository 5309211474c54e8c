// The exact engine's internal types (SPEC §2): the sheets and their caches, the window plans,
// and Engine, whose member functions live in the file of their stage:
//   sheets.cpp      sheets of S and their slippage (planar / extrusion / discrete regions)
//   windows.cpp     P_T per motion on a sheet: window regions, erosions, their plans
//   overlay.cpp     the overlay of a sheet's P_T into cells
//   carry.cpp       whole cells carried to congruent sheets, and the schedule of sheets in waves
//   instances.cpp   pieces joined into instances across feature lines, extrusion profiles
//   adjacency.cpp   shared borders of instances and their docking images
//   classes.cpp     discrete classes as orbits (motion images), slippable classes, F_o in compact form
//   decompose.cpp   the driver (Engine::run), features and candidates, and decompose()
// window_geometry.cpp holds the exact geometry those share (box sections, Δ tests).
#pragma once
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

#include "geometry/box_grid.hpp"
#include "util/cancel.hpp"
#include "geometry/chart.hpp"
#include "pipeline/engine_common.hpp"
#include "pipeline/feature_events.hpp"
#include "util/parallel.hpp"
#include "util/progress.hpp"
#include "pipeline/motion_table.hpp"
#include "geometry/conic_regions.hpp"
#include "microtiles/candidates.hpp"
#include "microtiles/features.hpp"
#include "geometry/polygon_sets.hpp"
#include "util/splitmix64.hpp"

#include "microtiles/decompose.hpp"
#include "pipeline/routes.hpp"

namespace microtiles::pipeline {

using Clock = std::chrono::steady_clock;
inline double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }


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
  // again, and they are freed: they are most of a sheet's memory.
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
    // The connected parts of the part left (Sheet::CarriedIn::remaining) and the carried cells, with chart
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
    // (LocalShapes::pullback_id).
    std::map<std::string, int> window_outcomes;
    std::map<std::array<int, 2>, int> pullback_outcomes;
    // (window size, sheet offset, shape of S around the window, pull-back id), all relative to the
    // corner of q = the window grown by r_up -> (step, that corner): congruent windows.
    using WindowShape = std::tuple<Vec3, Rational, int, int>;
    std::map<WindowShape, std::pair<int, Vec3>> window_shapes;
    int seen_in_part = 0, repeats_in_part = 0;  // shapes first eroded in part, and seen again
  };
  WindowCaches windows;
  // Whole cells carried here from sheets done before (F_o(T x) = F_o(x) T^-1): written only by
  // Engine::carry_cells (carry.cpp), read by overlay() (overlay.cpp, windows.cpp).
  struct CarriedIn {
    // By label set, in the order they came.
    std::map<std::vector<int>, ConicRegion> known;
    std::vector<const std::vector<int>*> known_order;  // keys of `known` (stable in a std::map)
    std::set<std::vector<int>> labels;  // the label sets of the carried cells among `cells`
    // Until the cells are built: the discrete region minus the first `subtracted` cells of
    // known_order, and a 3D box holding it (none when it is empty); Engine::update_remaining.
    bool has_remaining = false;
    size_t subtracted = 0;
    ConicRegion remaining;
    std::optional<Box3> remaining_box;
    bool clash = false;  // a computed cell had the labels of a carried one (joined, not carried on)
  } carried;
  bool computed = false;  // overlay() has built the cells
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

// Geometry of windows and sheets (window_geometry.cpp).
// The convex polygon box(3D) ∩ plane, in chart coordinates (empty vector when empty).
std::vector<P2> box_section(const PlaneChart& ch, const Box3& b, const P2& lo, const P2& hi);
// A 3D box holding the part of the chart's plane over the chart box b (its corners' box).
Box3 space_box(const PlaneChart& ch, const ChartBox& b);
// The smallest box holding T(b): T(centre) -/+ |R| (half size).
Box3 rigid_image_box(const Box3& b, const RigidMotion& T);
// Triangles on the plane of `ch` in its coordinates.
std::vector<std::array<P2, 3>> in_chart(const PlaneChart& ch, const std::vector<std::array<Vec3, 3>>& tris);
// The convex polygon `poly` cut to the triangle t of orientation o (the sign of its area).
std::vector<P2> clip_to_triangle(std::vector<P2> poly, const std::array<P2, 3>& t, int o);
// Whether the convex polygon `sec`, a union of triangles `a` and a union of triangles `b` share an
// area (exact, without polygon sets).
bool triangles_overlap_in(const std::vector<P2>& sec, const std::vector<std::array<P2, 3>>& a,
                          const std::vector<std::array<P2, 3>>& b);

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

// Whether the segment [a, b], cut to the closed box q, lies in the closure of Δ = S Δ T^-1 S.
bool segment_in_delta(const Vec3& a, const Vec3& b, const Box3& q, ChartFaces& planes);
// Drops the triangles that a and b have in common (see window_geometry.cpp).
void drop_common(std::vector<std::array<Vec3, 3>>& a, std::vector<std::array<Vec3, 3>>& b, bool disjoint);
// The triangles cut to the convex polygon `sec`, as counterclockwise convex pieces with an area.
std::vector<std::vector<P2>> pieces_in(const std::vector<P2>& sec, const std::vector<std::array<P2, 3>>& tris);
// The chart u-range that points within r of the box b can have.
std::shared_ptr<ConicRegion::Interval> u_reach(const PlaneChart& ch, const Box3& b, const Rational& r_up);
// Exact u-ranges that share no interior point: the regions behind them cannot meet.
bool u_apart(const ConicRegion::Interval& a, const ConicRegion::Interval& b);
void append(std::string& key, const Vec3& v);
// A canonical border list (Engine::local_border) moved by the signed permutation T.
std::vector<std::array<Vec3, 4>> moved_border(const RigidMotion& T, const std::vector<std::array<Vec3, 4>>& border);
// Exact text of a near-input, the cache key of its erosion.
std::string near_key(const NearInput& in);
// A border list moved by -corner (plane offsets included), appended to `out`.
void append_relative(const std::vector<std::array<Vec3, 4>>& border, const Vec3& corner,
                     std::vector<std::array<Vec3, 4>>& out);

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

// The pieces joined into instances (build_instances), handed to the adjacency and class stages.
struct Tiling {
  std::vector<Piece> pieces;                  // Piece::instance set
  LineBorders on_lines;                       // per feature line, the pieces' border intervals on it
  std::vector<std::vector<int>> of_instance;  // per instance, its pieces in increasing order
};

// The exact shared borders of each pair of adjacent instances (a < b), kept for docking images.
using SharedBorders = std::map<std::pair<int, int>, std::vector<std::unique_ptr<SharedBorder>>>;

// The border of S ∩ q (Engine::local_border) and its shape: the border relative to the box's lower
// corner together with the box's size. Boxes with one shape hold translates of one piece of S.
struct LocalBorder {
  std::vector<std::array<Vec3, 4>> edges;
  int shape = -1;
};

// The border of S ∩ q per box q, interned by shape, and two questions about shapes under signed
// permutations (windows.cpp). S ∩ q is a 3D notion: every sheet asks for the same boxes, so one
// cache serves all sheets; each part is guarded by its own mutex (sheets run on threads).
class LocalShapes {
 public:
  // The border of S ∩ q when it is known, else nullptr.
  const LocalBorder* find(const Box3& q);
  // Records the border `edges` of S ∩ q (canonical, see Engine::local_border) with its shape.
  const LocalBorder& insert(const Box3& q, std::vector<std::array<Vec3, 4>> edges);
  // Signed permutations: T^-1 (S ∩ T(q)) relative to q's corner depends only on (rotation, shape
  // of S ∩ T(q)). Interned, it names T^-1 S ∩ q with q, so (window, pull-back id) -> outcome
  // merges rotations.
  int pullback_id(int rotation, const LocalBorder& dst, const RigidMotion& T, const Vec3& corner);
  // Signed permutations: whether T maps S ∩ q (src) onto S ∩ T(q) (dst); depends only on `key` =
  // (rotation, shape of src, shape of dst).
  bool carries_onto(const RigidMotion& T, const std::array<int, 3>& key, const LocalBorder& src, const LocalBorder& dst);

 private:
  std::mutex border_mutex_;
  std::map<Box3, LocalBorder> borders_;
  std::map<std::vector<std::array<Vec3, 4>>, int> shapes_;
  std::mutex clean_mutex_;
  std::map<std::array<int, 3>, bool> clean_shapes_;
  std::mutex pullback_mutex_;
  std::map<std::array<int, 2>, int> pullback_of_;
  std::map<std::vector<std::array<Vec3, 4>>, int> pullback_ids_;
};

class Engine {
 public:
  Engine(const Scene& s, const Options& o, const Routes& routes) : scene_(s), opt_(o), routes_(routes) {}
  Decomposition run();  // the driver (decompose.cpp)

 private:
  friend struct EngineProbe;  // tests/test_stages.cpp: one stage at a time
  // The stages, in the order run() calls them.
  void find_features(Decomposition& D);
  void find_candidates(Decomposition& D);
  void find_slippage(Decomposition& D);                        // sheets.cpp
  void regions_and_overlay(Decomposition& D);                  // overlay.cpp
  Tiling build_instances(Decomposition& D);                    // instances.cpp
  SharedBorders find_adjacency(const Tiling& tiling, Decomposition& D);  // adjacency.cpp
  std::vector<ExactPiece> exact_boundaries(const Tiling& tiling) const;  // instances.cpp
  UnionFind discrete_classes(const Tiling& tiling, Decomposition& D);  // classes.cpp
  void docking_images(const Tiling& tiling, const SharedBorders& borders, UnionFind& classes,
                      Decomposition& D);                       // adjacency.cpp
  void slippable_classes(const Tiling& tiling, UnionFind& classes, Decomposition& D);  // classes.cpp
  void compact_form(Decomposition& D) const;                   // classes.cpp (SPEC §4)
  bool compact_class(TileClass& k, const std::vector<std::vector<int>>& docked, Decomposition& D) const;
  int docking_image(const Tiling& tiling, const SharedBorders& shared, const std::vector<std::vector<int>>& neighbours,
                    const TileAdjacency& adj, const TileInstance& tau, size_t k) const;  // adjacency.cpp

  void locate_faces(const Tiling& tiling, Decomposition& D);
  // Motion images of discrete instances (classes.cpp).
  struct ImageIndex {
    std::vector<std::vector<int>> holders;   // per motion: the instances holding it, by label count
    std::vector<int> inverse_of;             // per label motion: its inverse's id (-1: none; -2: no label)
    std::vector<std::optional<Box3>> boxes;  // per discrete instance: a box holding it
    std::vector<std::vector<int>> sheets_of;  // per instance: its sheets, sorted
    std::vector<int> discrete_ids;
  };
  using Ties = std::vector<std::pair<size_t, std::vector<int>>>;  // (label slot, candidate images)
  ImageIndex image_index(const Tiling& tiling, const Decomposition& D);
  void direct_image(const Tiling& tiling, const ImageIndex& x, const Decomposition& D, TileInstance& inst, size_t mk,
                    Ties& tied) const;
  void settle(const Tiling& tiling, TileInstance& inst, const Ties& tied) const;
  double display_tolerance() const;  // --tolerance, default r / 100 (polylines only)

  const Scene& scene_;
  const Options& opt_;
  const Routes routes_;
  Features F_;
  CandidateSet C_;
  Rational r_up_;
  // S indexed for the stages: built by build_sheets and compute_events (sheets.cpp) and by
  // regions_and_overlay (plane_index), read only afterwards.
  struct SceneIndex {
    std::vector<std::array<Vec3, 3>> tris;  // the faces as point triples
    std::vector<Box3> tri_boxes;
    std::unique_ptr<BoxGrid> grid;  // over tri_boxes
    std::vector<std::pair<Vec3, Vec3>> feature_segments;
    std::vector<Vec3> feature_dirs;
    std::vector<std::vector<int>> face_edges;  // per face: the feature edges (into feature_segments) on it
    std::map<Vec3, std::vector<int>> edges_at;  // per vertex: the feature edges ending there
    std::vector<std::vector<Vec3>> line_events;  // event points per feature line
    std::map<Plane, int> plane_index;
    std::map<SheetKey, int> sheet_index;
    bool faces_disjoint = false;  // no two faces of a sheet overlap in area (Sheet::faces_disjoint)
  } index_;
  std::vector<Sheet> sheets_;
  std::vector<std::vector<int>> sheet_motions_;  // motions with a window meeting the sheet

  int sheet_of_face(int f) const {
    return index_.sheet_index.at({F_.face_plane[f], opt_.oriented ? F_.face_side[f] : 0});
  }
  void build_sheets();
  void compute_events();
  void slippage(Sheet& sh);
  struct ClusterSlippage {
    ConicRegion planar, discrete;
    std::vector<ConicRegion> extrusion;  // per direction of the sheet
  };
  std::vector<std::vector<int>> face_clusters(const Sheet& sh) const;
  ClusterSlippage cluster_slippage(const Sheet& sh, const std::vector<int>& faces, const std::set<Vec3>& dirs) const;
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
  LocalShapes shapes_;  // S ∩ q per box and its shape, shared by the sheets (windows.cpp)
  std::unique_ptr<MotionTable> table_;  // products and inverses of the candidates
  struct SheetTimes {
    std::vector<double> overlay;  // per sheet: time spent splitting cells
    std::vector<double> all;      // per sheet: all of overlay(), regions included
  } sheet_times_;
  void prepare_rest(Sheet& sh);  // overlay.cpp
  void overlay(int sheet);        // overlay.cpp
  // carry.cpp: the sheets' cells, in waves (see compute_sheets), and the families of sheets whose regions
  // share exact numbers: each family stays on one thread (CORE's numbers are not thread-safe).
  void compute_sheets(ProgressStage& sheets_done);
  void carry_cells(int sheet, const std::vector<char>& open, UnionFind* families,
                   const std::vector<char>* pending = nullptr,
                   std::set<std::pair<int, std::vector<int>>>* covered = nullptr);
  void update_remaining(Sheet& sh);
  // The one flow against the order of the stages: cells computed on a sheet are carried to
  // sheets not started yet (carry_cells writes Sheet::carried there, overlay reads it), and what
  // was offered lets plan_windows skip motions (carry.cpp, windows.cpp).
  struct CarryState {
    // The families of sheets whose regions share exact numbers (each stays on one thread).
    std::vector<std::vector<int>> families;
    // offered[b][a]: every cell of sheet a was carried to b where it could be (see overlay());
    // offer_incomplete[b]: a carry into b was dropped (some V U^-1 is not a candidate).
    std::vector<std::vector<char>> offered;
    std::vector<char> offer_incomplete;
    std::vector<int> family_root;  // per sheet, its family when the current wave started
  } carry_;
  template <class F>
  void for_each_sheet(const F& f) const {
    parallel_for(static_cast<int>(carry_.families.size()), opt_.threads, [&](int k) {
      for (int s : carry_.families[k]) f(s);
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

  // A box holding the given pieces (their outer boxes in space); nullopt when all are empty.
  std::optional<Box3> pieces_box(const std::vector<Piece>& P, const std::vector<int>& pieces) const;  // instances.cpp
  // Per extrusion instance (its pieces, its direction d): the d-parallel feature lines within r
  // of it (see Profile).
  std::vector<Profile> extrusion_profiles(const std::vector<Piece>& P, const LineBorders& on_lines,
                                          const std::vector<std::vector<int>>& pieces, const std::vector<Vec3>& dirs);
  std::vector<Rational> sheet_configuration(const std::vector<Piece>& P, const std::vector<int>& pieces);
};

}  // namespace microtiles::pipeline
