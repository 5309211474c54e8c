// Pieces shared by the exact engine and the voxel method (private header): union-find, class
// numbering from union-find roots, the scene statistics of a Decomposition, and the exact
// congruence of extrusion profiles.
#pragma once
#include <numeric>
#include <utility>
#include <vector>

#include "microtiles/candidates.hpp"
#include "microtiles/decompose.hpp"
#include "microtiles/features.hpp"

namespace microtiles {

struct UnionFind {
  std::vector<int> p;
  explicit UnionFind(int n) : p(n) { std::iota(p.begin(), p.end(), 0); }
  int find(int x) { return p[x] == x ? x : p[x] = find(p[x]); }
  void unite(int a, int b) { p[find(a)] = find(b); }
};

// One class per union-find root, numbered in order of the first instance (deterministic); sets
// every instance's cls and fills D.classes.
void number_classes(Decomposition& D, UnionFind& classes);

// Motions (the candidates, moved out of C: the engines call this last) and the scene/candidate
// counts of D.stats.
void fill_scene_stats(Decomposition& D, const Scene& scene, const Features& F, CandidateSet&& C);

// Throws InputError unless the scene can be read under --oriented: consistently oriented, and no
// triangle repeated with the opposite orientation (a two-sided face; the scene kept one side).
void check_orientable(const Scene& scene, const Features& F);

// Throws InputError when r or two distinct vertex coordinates on an axis are closer than 10^-15
// of the bounding-box diagonal: the exact arrangements are not supported at that scale ratio.
void check_precision(const Scene& scene, const Features& F, const Rational& r2);

// The irrational alignment counts of C in D; D is incomplete (with a warning on stderr) when some
// of them pass every exact necessary test (SPEC §3).
void record_irrational_alignments(Decomposition& D, const CandidateSet& C);

// The cross-section profile of an extrusion tile (SPEC §1): the d-parallel feature lines within r
// of it (a point of each), each with the in-face directions of its adjacent faces and, under
// --oriented, their outward normals (zero otherwise).
struct Profile {
  Vec3 d;
  std::vector<Vec3> points;
  std::vector<std::vector<std::pair<Vec3, Vec3>>> faces;  // (in-face direction, normal or 0)
};

// Two profiles are congruent when a motion maps lines onto lines and faces onto faces (the
// paper's line-to-line transformations, App. A, with the slide along d left free). Line orders
// are tried for up to 6 lines.
bool congruent(const Profile& a, const Profile& b);

}  // namespace microtiles
