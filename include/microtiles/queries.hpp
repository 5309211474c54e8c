// Using the tiles (paper Sec. 3): partial-symmetry queries by set operations
// on F_o, and the permutation groups of the tile classes. No CGAL here: these work on a
// Decomposition, either freshly computed or read back from DIR/decomposition.json.
#pragma once
#include <string>
#include <vector>

#include "microtiles/decompose.hpp"

namespace microtiles {

// Reads DIR/decomposition.json (SPEC §4, with the "images" extension) back into a Decomposition:
// exact motions, options (r, r2, oriented, reflections), instances (kind, class, F_o, images,
// direction, area), classes and the integer stats. Tile geometry (pieces) is not in that file and
// stays empty. Throws InputError (one-line message) when the file is missing or malformed.
Decomposition read_decomposition(const std::string& dir);

// ∩ F_o(τ) over the given discrete instances: the motions that map all of them back into S at once.
// motions: indices into Decomposition::motions, sorted (index 0, the identity, always comes first).
// images[k][j]: the instance that motions[k] maps instances[j] onto (-1 if the decomposition does
// not know it).
struct QueryResult {
  std::vector<int> instances;  // the query, as given
  std::vector<int> motions;
  std::vector<std::vector<int>> images;
};

// Throws InputError for an empty list, unknown instance ids and non-discrete instances (their F_o
// is an infinite, continuous family of motions that the decomposition does not enumerate).
QueryResult partial_symmetries(const Decomposition& d, const std::vector<int>& instances);

// ∪ F_o(τ) over the instances of a class (sorted motion indices). Throws InputError for an unknown
// class; a slippable class gives an empty list (its F_o are infinite).
std::vector<int> class_motions(const Decomposition& d, int cls);

// The permutation group of one discrete class (paper Sec. 3 "Permutation groups"); see
// src/analysis/queries.cpp for why it is the wreath product G_τ ≀ S_n.
struct ClassGroup {
  int cls = -1;
  int n = 0;                       // number of instances of the class
  std::vector<int> instances;      // the class's instances; permutations below are over these
  int representative = -1;         // τ = instances[0]
  std::vector<int> self_motions;   // G_τ: the motions of F_o(τ) that map τ onto itself (sorted)
  std::vector<int> self_generators;  // a generating set of G_τ (subset of self_motions)
  std::string order;               // |G_τ|^n · n!, exact decimal
  // Generators of the tile-swap group. generators[g][i] is the instance that instances[i] is sent
  // to; generator_motions[g][i] is the motion (index into Decomposition::motions, an element of
  // F_o(instances[i])) applied to instances[i] (-1 if no such motion is recorded);
  // generator_kinds[g] is "transposition", "cycle" or "self" (an element of G_τ acting on τ only).
  // Empty when the decomposition holds F_o in compact form only (expand_fo_lists makes them).
  std::vector<std::vector<int>> generators;
  std::vector<std::vector<int>> generator_motions;
  std::vector<std::string> generator_kinds;
  int unknown_images = 0;          // entries of F_o(τ) whose image is not recorded (-1)
  // The recorded images must form a groupoid (src/analysis/queries.cpp): F_o(τ) hits every instance of the
  // class exactly |G_τ| times, T(τ) = τ' iff T⁻¹ ∈ F_o(τ') with T⁻¹(τ') = τ, and every instance
  // has |G_τ| self-motions. When they do not, the numbers above are not trustworthy: `consistent`
  // is false and `inconsistency` says what failed first.
  bool consistent = true;
  std::string inconsistency;
};

// One entry per discrete class, in class order.
std::vector<ClassGroup> permutation_groups(const Decomposition& d);

// Assembly rules (paper Sec. 6, "docking sites"), from Decomposition::adjacency. Every pair of
// adjacent instances of different classes is one occurrence; occurrences are reduced to rules up
// to motions (see src/analysis/queries.cpp for the exact equivalence used per kind of pair).
struct AssemblyRule {
  int class_a = -1, class_b = -1;  // class_a < class_b
  TileKind kind_a = TileKind::Discrete, kind_b = TileKind::Discrete;
  std::vector<int> occurrences;    // indices into Decomposition::adjacency (sorted)
  int representative = -1;         // occurrences[0]
  // true: occurrences were identified by motions (at least one discrete end); false: both classes
  // are slippable, their F_o are continuous families that are not enumerated, and the rule is the
  // class pair (every occurrence of it counted).
  bool up_to_motions = true;
};

struct SlippableBorders {
  int cls = -1;
  TileKind kind = TileKind::Planar;
  std::vector<int> bordering_classes;  // other classes with an instance adjacent to one of this class
  bool borders_itself = false;         // two instances of this class are adjacent (Sec. 6: extendable)
  int self_occurrences = 0;
};

struct AssemblyRules {
  std::vector<AssemblyRule> rules;            // sorted by (class_a, class_b, representative)
  std::vector<SlippableBorders> slippable;    // one per slippable class, in class order
  int same_class_discrete = 0;                // adjacent pairs of discrete instances of one class
  int unmatched = 0;  // motion images that did not land on a recorded adjacency (should be 0)
};

// Throws InputError when the decomposition carries no adjacency (a file written before it).
AssemblyRules assembly_rules(const Decomposition& d);
// rules.json ("microtiles-rules/1") for the rules of `d`, read from the folder `dir`; indent as
// JSON's dump (-1: one line).
std::string rules_json(const Decomposition& d, const AssemblyRules& rules, const std::string& dir, int indent = 1);

// Comma-separated non-negative integers ("3,5,9") for the CLI; throws InputError otherwise.
std::vector<int> parse_id_list(const std::string& text);

}  // namespace microtiles
