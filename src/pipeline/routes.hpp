// Switches between two exact routes to one answer, for the tests that compare them (CGAL's model:
// tests that compare two algorithms). Not user settings: every default is the fast route, and
// every route gives the same decomposition.json (congruent_parts: the same up to the numbering of
// instances, classes and motions, and the work counted in "stats").
#pragma once
#include "microtiles/decompose.hpp"

namespace microtiles {

struct Routes {
  // Decide a window as eroded away from the features generating its discrete region, without
  // conics, where they lie in S Δ T^-1 S (a sufficient test); off: every window by conics.
  bool generator_covering = true;
  // Find the motion images of one instance per orbit by narrowing candidates and derive the rest
  // from them (T'(U tau) = (T'U)(tau)); off: every instance by narrowing.
  bool orbit_images = true;
  // Compose candidate motions on integers (exactly, in 128 bits) when their translations lie on a
  // common lattice Z^3 / D (MotionTable); off: on rationals.
  bool integer_products = true;
  // Decompose one copy of each part of S that recurs apart from the others and move the result to
  // its copies (pipeline/parts.hpp); off: the whole scene at once.
  bool congruent_parts = true;
};

// decompose() along the given routes.
Decomposition decompose(const Scene& scene, const Options& options, const Routes& routes);

}  // namespace microtiles
