// Pieces shared by the exact engine and the voxel method (private header): union-find, class
// numbering from union-find roots, and the scene statistics of a Decomposition.
#pragma once
#include <numeric>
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

// Motions (the candidates) and the scene/candidate counts of D.stats.
void fill_scene_stats(Decomposition& D, const Scene& scene, const Features& F, const CandidateSet& C);

}  // namespace microtiles
