// The exact microtile decomposition of a scene (SPEC §1-§2): motions, instances, classes.
#pragma once
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "microtiles/boundaries.hpp"
#include "microtiles/motion.hpp"
#include "microtiles/scene.hpp"

namespace microtiles {

struct Options {
  Rational r2;                 // r squared, exact; must be > 0
  std::string r_text;          // r as the user gave it (for the JSON)
  bool oriented = false;       // neighbourhoods carry the outward side (--oriented)
  bool reflections = false;    // admit improper motions (--reflections)
  double tolerance = 0;        // polyline tolerance for exported curves; 0 means r/100
  bool exact_boundaries = false;
  int threads = 1;
  // Carry every computed cell to the places its motions map it to (F_o(T x) = F_o(x) T^-1), so
  // congruent parts of later sheets are not computed again; off (--no-carry): every cell computed
  // where it is (the same result, slower).
  bool carry_congruent_cells = true;
  // Every discrete instance's F_o list, its images and the docking images per motion (n |G_τ|
  // entries per instance of a class of n: quadratic in repetition). Off (the CLI's default), the
  // result holds F_o in compact form only (TileClass, TileInstance::canonical) and
  // expand_fo_lists() makes the lists when they are wanted; the partition, classes and every F_o
  // are the same.
  bool fo_lists = true;
};

// Unassigned: surface a voxel decomposition could not put into a class (tiles of at most the class
// threshold of cubes, paper Sec. 8); the exact engine never produces it.
enum class TileKind { Planar, Extrusion, Discrete, Unassigned };
const char* to_string(TileKind k);

// One connected plane piece of an instance: a polygon with holes in 3D, borders approximated by
// polylines (display and export only; every decision was made exactly before).
struct TilePiece {
  int plane = -1;
  std::vector<std::vector<std::array<double, 3>>> loops;  // loops[0] outer, then holes
  bool convex = false;  // one convex loop (voxel cube cuts): tiles.ply fans it instead of a CDT
};

struct TileInstance {
  int id = 0;
  int cls = -1;
  TileKind kind = TileKind::Discrete;
  std::vector<int> motions;        // F_o as indices into Decomposition::motions (discrete only)
  std::vector<int> images;         // images[k]: the instance motions[k] maps this one onto (-1: not found)
  // F_o in compact form (SPEC §4, microtiles/2): a motion of F_o(τ_0) mapping the class's
  // representative τ_0 onto this instance (the least id, or U C_τ on a copy U(τ) of a separated
  // part; the identity for τ_0), or -1 when the class has no compact form (voxel classes need
  // not be orbits).
  int canonical = -1;
  std::optional<Vec3> direction;   // extrusion only
  double area = 0;
  std::vector<TilePiece> pieces;
  // An input triangle whose closure meets the tile, decided exactly (-1 when read back from a
  // file): tells which connected part of a scene a tile lies on without any rounding.
  int face = -1;
};

// Two instances whose closures share a border of positive length (decided exactly in the engine;
// paper Sec. 6 docking sites). An extension of SPEC §4 ("adjacency" in decomposition.json).
struct TileAdjacency {
  int a = -1, b = -1;  // instance ids, a < b
  double length = 0;   // 3D length of the shared border (display only)
  std::vector<std::vector<std::array<double, 3>>> polylines;  // the shared border, 3D (display)
  std::vector<ExactBorder> exact;  // its exact pieces (Options::exact_boundaries only)
  // When exactly one of a, b is discrete (call it τ, the other σ): docking images. images[k] is the
  // instance other than T(τ) whose closure holds T(p), for T = motions[k] of F_o(τ) and p an
  // interior point of the shared border (-1: none or several). T maps the docking site (τ, σ)
  // onto (T(τ), images[k]). Empty otherwise.
  std::vector<int> images;
  // The same in compact form: an index into TileClass::docking of τ's class (-1: none). For
  // T = C_j g C_τ⁻¹ ≠ id in F_o(τ), images[k] = docking[carrier][j |G| + g]; the identity maps
  // the site onto itself (the other end).
  int carrier = -1;
};

struct TileClass {
  int id = 0;
  TileKind kind = TileKind::Discrete;
  std::vector<int> instances;
  // F_o in compact form (discrete classes of the exact engine): F_o(τ_i) = ⋃_j C_j G C_i⁻¹ with
  // τ_0 = `representative` (instances[0]), G = `stabilizer` = {T ∈ F_o(τ_0) : T(τ_0) = τ_0}
  // (sorted motion ids) and C_j = instances[j]'s canonical motion; C_j g C_i⁻¹ maps τ_i onto τ_j.
  int representative = -1;  // -1: no compact form (the instances' lists only)
  std::vector<int> stabilizer;
  // Docking images per site up to motions: docking[c][j |G| + g] is the instance other than
  // C_j g(τ_0) whose closure holds C_j g(x), x a site point of the class's carrier c (-1: none
  // or several); the adjacencies sharing x name c (TileAdjacency::carrier).
  std::vector<std::vector<int>> docking;
};

struct StageSeconds {
  double read = 0, features = 0, candidates = 0, slippage = 0, regions = 0, overlay = 0,
         classes = 0, total = 0;
  double adjacency = 0;  // part of classes: shared borders and docking images (after total: aggregate init)
};

// What the voxel method's App. B pruning did with the generator's motions (identity included in
// `generated`; it is never pruned).
struct PruningStats {
  bool enabled = false;
  int generated = 0;
  int corner = 0;  // no corner the motion was generated at is r-symmetric under it at cube level
  int line = 0;    // a corner passes, but every such frame fails the line-to-line test
};

struct Stats {
  int triangles = 0, vertices = 0, planes = 0, feature_edges = 0, feature_lines = 0;
  long long frames = 0, candidates = 0;
  int motions = 0;  // distinct motions tested (exact engine: the candidates, tiles or not)
  // |{id} ∪ ⋃ F_o| (exact engine; the voxel method: its motions after pruning), also when only the
  // compact form is held and Decomposition::motions has fewer.
  long long fo_motions = 0;
  // Window erosions Disc ∩ W \ (Δ ⊕ B_r) that were built with conics, and those found empty
  // from their generators (the generator-covering route, src/pipeline/routes.hpp).
  long long windows_eroded = 0, windows_covered = 0;
  // Cells of the sheets' discrete regions computed there, and carried there from a congruent
  // place (Options::carry_congruent_cells).
  long long cells_computed = 0, cells_carried = 0;
  long long cubes = 0;  // voxel method: occupied cubes
  // Parts of S decomposed as exact copies of another part, apart from every other part by more
  // than 2 r (src/pipeline/parts.hpp): frames, candidates, motions, windows and cells above then
  // count the work on one copy of each part; 0 when the whole scene was decomposed.
  int copied_parts = 0;
  std::optional<PruningStats> pruning;  // voxel method
  StageSeconds seconds;
};

struct Decomposition {
  std::string input;
  std::string method = "exact";  // "exact", or "voxel" (paper Sec. 8, src/voxel/)
  std::string h_text;            // voxel: the exact cube side h as "p/q"; empty for exact
  Options options;
  bool complete = true;
  long long irrational_alignments = 0;  // candidate alignments needing an irrational rotation
  long long irrational_unresolved = 0;  // of those, not excluded by exact tests: complete = (0)
  int dropped_degenerate = 0;
  int dropped_duplicate = 0;  // repeated triangles (S is a set)
  // motions[0] is the identity. Exact engine: the motions in some instance's F_o, or with
  // Options::fo_lists off those the compact form names (the transforms of decomposition.json).
  // Voxel method: its generated motions left after pruning.
  std::vector<RigidMotion> motions;
  std::vector<TileInstance> instances;
  std::vector<TileClass> classes;
  std::vector<TileAdjacency> adjacency;  // sorted by (a, b)
  bool adjacency_known = true;           // false: read from a file written without "adjacency"
  Stats stats;
  std::vector<ExactPiece> boundaries;  // every piece's exact border (options.exact_boundaries only)
};

// Throws InputError for r <= 0 and for inconsistently oriented input under `oriented`.
// CORE (CGAL's algebraic numbers) writes its diagnostics to "Core_Diagnostics" in the working
// directory and exits the process if it cannot: while decompose runs, the working directory is a
// private temporary one (src/util/core_sandbox.hpp), removed afterwards. Other threads of the caller
// must not rely on relative paths during the call.
Decomposition decompose(const Scene& scene, const Options& options);

// The F_o lists, their images and the docking images of a decomposition made with
// Options::fo_lists off (nothing to do otherwise): every query of queries.hpp, verify and compare
// need them. Quadratic in repetition, like the lists themselves.
void expand_fo_lists(Decomposition& d);

// r given as text: "0.25", "1/4" (absolute) or relative to the bounding-box diagonal.
// Returns r^2 exactly; throws InputError when r is not a positive rational.
Rational radius_squared(const std::string& r_text);
Rational radius_squared_relative(const std::string& factor_text, const Rational& diag2);

}  // namespace microtiles
