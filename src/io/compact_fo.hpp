// F_o in compact form (SPEC §4, format microtiles/2): per discrete class a representative τ_0 and
// its stabiliser G = {T ∈ F_o(τ_0) : T(τ_0) = τ_0}, per instance τ_i a canonical motion C_i with
// C_i(τ_0) = τ_i; then F_o(τ_i) = ⋃_j C_j G C_i⁻¹ and C_j g C_i⁻¹ maps τ_i onto τ_j. Linear in the
// instances where the lists are quadratic. The writer of microtiles/2 will write these; here they
// are computed from a decomposition and expanded again, exactly, to check that nothing is lost.
#pragma once
#include <string>
#include <vector>

#include "microtiles/decompose.hpp"

namespace microtiles {

struct CompactClass {
  int cls = -1;
  int representative = -1;      // τ_0: the class's first instance
  std::vector<int> stabilizer;  // G as ids into Decomposition::motions, sorted
};

struct CompactFo {
  std::vector<CompactClass> classes;  // the discrete classes, in class order
  std::vector<int> canonical;         // per instance: C_i (the smallest id with C_i(τ_0) = τ_i); -1 if not discrete
};

// Throws std::logic_error when a discrete class is not an orbit under its recorded images (a
// representative that does not reach an instance of its class).
CompactFo compact_fo(const Decomposition& d);

// F_o(τ_i) = ⋃_j C_j G C_i⁻¹ with the instance each motion maps τ_i onto, as motions (not ids:
// products need not be in Decomposition::motions), sorted by motion; empty for slippable ones.
struct ExpandedMotion {
  RigidMotion motion;
  int image = -1;
};
std::vector<ExpandedMotion> expanded_fo(const Decomposition& d, const CompactFo& c, int instance);

// "" when expanded_fo gives every discrete instance's F_o and images exactly as listed; else why.
std::string check_compact_fo(const Decomposition& d, const CompactFo& c);

}  // namespace microtiles
