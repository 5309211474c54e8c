// F_o in compact form (SPEC §4, format microtiles/2): per discrete class a representative τ_0,
// its stabiliser G = {T ∈ F_o(τ_0) : T(τ_0) = τ_0} and docking tables, per instance τ_i a
// canonical motion C_i with C_i(τ_0) = τ_i; then F_o(τ_i) = ⋃_j C_j G C_i⁻¹, and C_j g C_i⁻¹ maps
// τ_i onto τ_j (decompose.hpp: TileClass, TileInstance::canonical, TileAdjacency::carrier).
// Linear in the instances where the lists are quadratic. The engine computes the compact form
// (pipeline/classes.cpp); here it is expanded again, exactly, for the reader and the tests.
#pragma once
#include <string>
#include <vector>

#include "microtiles/decompose.hpp"

namespace microtiles {

// F_o(τ_i) from the compact form, as motions (products need not be in Decomposition::motions),
// sorted by motion, each with the instance it maps τ_i onto and its slot j |G| + g; empty unless
// the instance's class has a compact form.
struct ExpandedMotion {
  RigidMotion motion;
  int image = -1;
  int slot = -1;
};
std::vector<ExpandedMotion> expanded_fo(const Decomposition& d, int instance);

// "" when the compact form gives every discrete instance's F_o and images, and every docking
// image, exactly as listed; else why.
std::string check_compact_fo(const Decomposition& d);

// The reader's half (decomposition_reader.cpp): the lists of every compact class whose instances
// came without them, and the docking images of the adjacencies that name a carrier. The motions
// then become the identity and the union of every F_o sorted (as the engine numbers them), the
// ids of the compact form renumbered with them. Throws std::invalid_argument on an inconsistent
// compact form (a damaged file), naming what, and when the lists would hold more than
// `max_entries` entries (the reader's bound on what a few bytes of file may ask for).
constexpr long double kReaderMaxFoEntries = 1e8;  // ~2 GB of lists
constexpr long double kUnboundedFoEntries = 1e300;
void expand_compact_fo(Decomposition& d, long double max_entries = kReaderMaxFoEntries);

// |{id} ∪ ⋃ F_o| of a scene of separated copies of parts (pipeline/parts.hpp), counted, not
// listed, from R, the decomposition of one copy of each part, which holds its lists: a motion M
// of F_o^R from an instance on part b onto one on part a becomes U M V⁻¹ on the whole scene, for
// U the identity or a motion of a onto one of its copies and V likewise for b (moves[p]: the
// identity and those of part p; part_of[i]: R's instance i's part). |moves|² products per
// distinct (M, a, b), not one per instance pair of every class (64 keeps: 0.6 M against 8 M).
// Throws std::invalid_argument when an image of R's lists is unknown.
long long count_copied_fo_motions(const Decomposition& R, const std::vector<std::vector<RigidMotion>>& moves,
                                  const std::vector<int>& part_of);

// d.motions reduced to the identity and the motions a list, a canonical motion or a stabiliser
// names, the identity first and then by value (as the engine numbers them); every list and
// stabiliser must stay sorted under that map (std::logic_error otherwise).
void keep_named_motions(Decomposition& d);

// The compact form only (Options::fo_lists off): the lists of compact classes' instances and the
// docking images of adjacencies naming a carrier are dropped, then keep_named_motions.
void keep_compact_form_only(Decomposition& d);

// Throws InputError naming `what` when d holds the compact form only (expand_fo_lists first).
void require_fo_lists(const Decomposition& d, const std::string& what);

}  // namespace microtiles
