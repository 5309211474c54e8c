// r-similarity of two shapes (paper Sec. 4-5 and 8). No CGAL here.
//
// B is r-similar to A (B ≼ A) iff every point of B is r-symmetric to some point of A. Both are
// decomposed jointly, B moved by an exact translation so that the parts are farther than 2r apart
// (then no open r-ball meets both, and every neighbourhood is one of A's or one of B's); then
// B ≼ A iff every tile class with an instance in B also has an instance in A (slippable classes
// included). The paper's theorem (Sec. 5) is stated for (r+ε)-neighbourhoods; this test is exact
// for r itself.
#pragma once
#include <string>
#include <vector>

#include "microtiles/decompose.hpp"

namespace microtiles {

// A class of the joint decomposition that has instances on one side only.
struct MissingClass {
  int cls = -1;
  TileKind kind = TileKind::Discrete;
  std::vector<int> instances;  // joint instance ids (all on the side that has the class)
  double area = 0;             // their total area (display only)
};

struct Similarity {
  Decomposition joint;          // the joint decomposition (A, then B moved by `offset`)
  Vec3 offset;                  // exact translation applied to B
  Rational gap;                 // B's bounding box starts `gap` beyond A's along x; gap > 2r
  std::vector<int> side;        // per joint instance: 0 = A, 1 = B
  int triangles_a = 0, triangles_b = 0;
  bool b_in_a = false;          // B ≼ A
  bool a_in_b = false;          // A ≼ B
  std::vector<MissingClass> missing_in_a;  // classes of B without an instance in A (B ≼ A fails)
  std::vector<MissingClass> missing_in_b;  // classes of A without an instance in B (A ≼ B fails)
};

// The translation used by r_similarity: B's bounding box is moved to start `gap` beyond A's
// along x, with gap = 2 max(1, r^2) + 1 > 2r (exact), and aligned with A's minimum in y and z.
Vec3 separating_offset(const Scene& a, const Scene& b, const Rational& r2, Rational* gap);

// A ∪ (B + offset) as one scene (vertices of A first).
Scene joint_scene(const Scene& a, const Scene& b, const Vec3& offset);

// Decomposes A ∪ (B + offset) with `options` and compares the classes of the two sides.
// Throws InputError as decompose() does.
Similarity r_similarity(const Scene& a, const Scene& b, const Options& options);

// similarity.json ("microtiles-similarity/1") for the meshes named `a` and `b`; indent as JSON's
// dump (-1: one line). The joint scene in words, and the note the file carries, for reports.
std::string similarity_json(const Similarity& s, const std::string& a, const std::string& b, int indent = 1);
std::string similarity_joint_text(const Similarity& s);
extern const char* const kSimilarityNote;

}  // namespace microtiles
