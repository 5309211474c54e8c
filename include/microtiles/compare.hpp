// Measuring a decomposition (voxel, or any program writing the SPEC §4 files) against the exact
// one of the same mesh: area-weighted label agreement under a maximum-weight matching
// of classes (and of instances), unassigned area, misassigned area near / far from exact borders.
// Measurement only: areas come from deterministic sample points on the triangles of the exact
// tiles.ply, each looked up in the other tiles.ply (doubles are fine here: nothing is decided).
#pragma once
#include <ostream>
#include <string>
#include <vector>

namespace microtiles {

struct CompareOptions {
  double border_k = 2;   // misassigned within border_k * h of an exact border counts as discretisation
  double spacing = 0;    // sample spacing; 0: h/4 of OTHER (its "h"), or diag/1024 without one
  double h = 0;          // 0: OTHER's "h" (or diag/512 without one); the unit of border_k
};

struct CompareResult {
  std::string method;                    // OTHER's "method"
  double h = 0, spacing = 0, area = 0;   // area: total sampled area of |S|
  double border = 0;                     // k * h
  long long samples = 0;
  double class_agreement = 0;            // fraction of area whose class matches (max-weight matching)
  double instance_agreement = 0;         // the same for instances
  double unassigned = 0;                 // area OTHER leaves unassigned (kind "unassigned" or uncovered)
  double misassigned_near = 0;           // misassigned area within border_k * h of an exact border
  double misassigned_far = 0;            // misassigned area farther away (real errors)
  int exact_classes = 0, other_classes = 0, exact_instances = 0, other_instances = 0;  // unassigned excluded
  double fo_agreement = -1;              // area fraction of discrete-in-both samples with equal F_o; -1: none
};

// Throws InputError (one line) when a directory lacks decomposition.json / tiles.ply or they
// are malformed.
CompareResult compare_decompositions(const std::string& exact_dir, const std::string& other_dir,
                                     const CompareOptions& options = {});

// Maximum-weight assignment (Hungarian algorithm, O(n^2 m)) of rows to columns of a non-negative
// rows x cols weight matrix; returns, per row, its column or -1. Exposed for tests.
std::vector<int> max_weight_matching(const std::vector<std::vector<double>>& weight);

void write_compare_table(const CompareResult& r, std::ostream& out);
void write_compare_csv(const std::vector<std::string>& names, const std::vector<CompareResult>& rows,
                       std::ostream& out);

}  // namespace microtiles
