// The paper's voxel prototype (Sec. 8, App. B) as a baseline for the exact engine.
// Cubes of side h that the surface passes through are annotated, per candidate motion T of the
// exact engine's generator, with T when their r-neighbourhood matches under T at cube level; tiles
// grow over cubes with equal annotations, classes come from transforming tiles and voting. Every
// decision is exact (integer/rational); doubles are only the exported geometry and areas.
#pragma once
#include <string>

#include "microtiles/decompose.hpp"

namespace microtiles {

struct VoxelOptions {
  Rational r2;               // r squared, exact, > 0
  std::string r_text;        // r as the user gave it (for the JSON)
  Rational h;                // cube side, exact, > 0
  int min_class_cubes = 32;  // classes only for tiles of more cubes (paper Sec. 8); others unassigned
  bool merge_small = true;   // App. B filter: small tiles near borders merge into a neighbour
  int threads = 1;
  bool oriented = false;     // SPEC §1 --oriented: a match needs the outward normals carried along
  bool reflections = false;  // admit improper motions (--reflections)
  bool prune = true;         // App. B candidate pruning at corners and along lines (see src/voxel/pruning.cpp)
  // Find mismatch cubes by scanning every cube of each window box, also for signed-permutation
  // motions (which otherwise visit only occupied cubes); the same result, for differential tests.
  bool dense_scan = false;
};

// h for `--resolution N`: diag/N rounded up to a rational m / 2^k with a 12-bit numerator m
// (diag = sqrt(diag2) taken as the rational upper bound sqrt_upper, within 2^-20), so
// diag/N <= h < diag/N * (1 + 2^-10). A short exact h keeps the grid arithmetic small.
// Throws InputError for N <= 0.
Rational voxel_side_for_resolution(const Rational& diag2, int resolution);
// Throws InputError when the voxel grid would be finer than 1/2048 of the diagonal or r would
// span more than 64 cubes: work that grows without bound in the numbers (README "Limits").
void check_voxel_budget(const Rational& diag2, const Rational& r2, const Rational& h);

// Decomposition::motions holds the generated motions minus the pruned ones; the counts are also in
// Decomposition::stats.pruning.
using VoxelPruning = PruningStats;

// The voxel decomposition in the SPEC §4 value type, with method = "voxel" and h_text set.
// Instances are cube-level tiles (pieces: the mesh triangles cut by their cubes, convex); kinds
// planar / extrusion / discrete / unassigned, one "unassigned" class holding the tiles of at most
// min_class_cubes cubes. Stats seconds: features, candidates (generation and pruning), regions
// (occupancy), slippage (per cube), overlay (per-motion annotation), classes. Throws InputError
// for r <= 0, h <= 0, and inconsistently oriented input under `oriented`.
Decomposition voxel_decompose(const Scene& scene, const VoxelOptions& options, VoxelPruning* pruning = nullptr);

}  // namespace microtiles
