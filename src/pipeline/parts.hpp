// Congruent separated parts (issue 25): a scene made of copies of a few parts, far enough apart
// that no r-neighbourhood sees two of them, is decomposed on one copy of each part and the result
// moved to the other copies (pipeline/parts.cpp).
//
// Why it is exact. Let the parts lie more than 2 r apart, A_i = U_i(A) with U_i a rational motion
// mapping A's triangles onto A_i's (under --oriented with their outward sides), in the admitted
// group (proper, or improper too under --reflections). Then N_r(U_i y) = U_i N_r(y), so
// F_o(U_i y) = F_o(y) U_i^-1, and a motion T of F_o(y) landing in A_j is U_j V with V landing in
// A: F_o^S(y) = ⋃_j U_j F_o^R(y)|_A, R the scene of the representatives. Distinct F_o^R give
// distinct F_o^S (the parts of the images differ), so the tiles of A are those of R and the tiles
// of A_i their images; classes are R's classes with every copy of their instances, and in compact
// form (SPEC §4) G and the docking tables are R's, the canonical motion of U_i(τ) is U_i C_τ.
#pragma once
#include <optional>

#include "microtiles/decompose.hpp"
#include "pipeline/routes.hpp"

namespace microtiles::pipeline {

// The decomposition of `scene` through its congruent parts; nullopt when no part has a copy (or
// the representatives' result has no compact form): the caller then runs the engine on the whole
// scene. Throws the engine's InputErrors for the whole scene.
std::optional<Decomposition> decompose_by_parts(const Scene& scene, const Options& options, const Routes& routes);

}  // namespace microtiles::pipeline
