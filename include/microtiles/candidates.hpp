// Candidate motions from congruent frames (SPEC §2.3, paper App. A): pairs of non-parallel feature
// lines, line-plane pairs and plane triples whose elements lie within 2r, bucketed by exact
// invariants and aligned in every proper (and, on request, improper) way.
#pragma once
#include <vector>

#include "microtiles/features.hpp"
#include "microtiles/motion.hpp"

namespace microtiles {

struct Box3 {
  Vec3 lo, hi;
};
bool operator==(const Box3& a, const Box3& b);
bool operator<(const Box3& a, const Box3& b);
Box3 box_of(const Vec3& p);                 // the degenerate box {p}
Box3 merge(const Box3& a, const Box3& b);   // smallest box holding both
Box3 inflate(const Box3& b, const Rational& e);
bool boxes_meet(const Box3& a, const Box3& b);  // closed boxes share a point

// A plane patch: an edge-connected set of coplanar faces (with one orientation under `oriented`).
struct PlanePatch {
  int plane = -1;
  int side = 0;             // +1/-1 under `oriented`, 0 otherwise
  std::vector<int> faces;
  Box3 box;
};

struct CandidateOptions {
  Rational r2;
  bool oriented = false;
  bool reflections = false;
  int threads = 1;  // the alignments are tested on this many threads; the result is the same
  // Translations of axis-permuting alignments found as exact 128-bit integers over a common
  // denominator when every anchor fits (decimal input); off: on rationals. Same result (a test
  // switch, as Routes::integer_products).
  bool integer_translations = true;
};

struct CandidateSet {
  std::vector<RigidMotion> motions;          // motions[0] is the identity; sorted otherwise
  // For each motion, boxes that contain every discrete point x with T in F_o(x) found through one
  // of the frames generating T (x lies within r of every element of that frame): increasing ids
  // into window_boxes, the distinct boxes in their order (motions share most of them).
  std::vector<std::vector<int>> windows;
  std::vector<Box3> window_boxes;
  std::vector<PlanePatch> patches;
  long long frames = 0;                      // frames built (all orderings)
  long long alignments = 0;                  // rational alignments tried (before deduplication)
  long long irrational_alignments = 0;       // alignments whose rotation is not rational
  long long irrational_unresolved = 0;       // of those, the ones no exact necessary test excludes
};

CandidateSet generate_candidates(const Scene& scene, const Features& features,
                                 const CandidateOptions& options);

// A rational upper bound of sqrt(q) (q >= 0), within 2^-20 relative; used only to enlarge
// conservative search boxes.
Rational sqrt_upper(const Rational& q);

}  // namespace microtiles
