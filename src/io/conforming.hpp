// Makes a set of triangles conforming without changing its point set (internal; the input layer
// calls it). Feature edges are read off mesh incidences (SPEC §1), which agrees with the geometry
// of |S| only when two triangles meet in nothing, a common vertex or a common edge. A vertex
// inside another triangle or its edge (a T-junction), overlapping coplanar triangles, or a
// triangle of another plane crossing or touching a triangle's interior break that; the planes
// where it happens are re-triangulated (the union of their triangles, constrained by where the
// other planes' triangles meet it), until no plane needs it.
#pragma once
#include <array>
#include <vector>

#include "microtiles/rational.hpp"

namespace microtiles {

struct ConformingStats {
  int planes = 0;     // planes re-triangulated
  int reversed = 0;   // new triangles covered by input triangles of both orientations (two-sided)
};

// verts may grow (new vertices are appended; unreferenced ones stay); tris is replaced where a
// plane is re-triangulated. Each new triangle keeps the orientation of an input triangle holding
// it. Throws InputError if the mesh cannot be made conforming (not expected).
ConformingStats make_conforming(std::vector<Vec3>& verts, std::vector<std::array<int, 3>>& tris);

}  // namespace microtiles
