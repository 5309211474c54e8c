// Exact rational 2D polygon sets (boolean operations on planar face regions). Internal; the CGAL
// types stay in polygon_sets.cpp.
#pragma once
#include <array>
#include <memory>
#include <utility>
#include <vector>

#include "geometry/chart.hpp"

namespace microtiles {

class RatPolygonSet {
 public:
  RatPolygonSet();
  ~RatPolygonSet();
  RatPolygonSet(const RatPolygonSet&);
  RatPolygonSet& operator=(const RatPolygonSet&);
  RatPolygonSet(RatPolygonSet&&) noexcept;
  RatPolygonSet& operator=(RatPolygonSet&&) noexcept;

  // Union of triangles (either orientation; degenerate ones ignored).
  static RatPolygonSet from_triangles(const std::vector<std::array<P2, 3>>& tris);
  // Union of simple polygons (either orientation; those without area ignored).
  static RatPolygonSet from_polygons(const std::vector<std::vector<P2>>& polys);
  // The union of convex counterclockwise polygons with pairwise disjoint interiors (the caller
  // knows they are: see union_border): built from its border when that is one simple loop, which
  // is far cheaper than a union, else as from_polygons.
  static RatPolygonSet from_disjoint_convex(const std::vector<std::vector<P2>>& pieces);
  // A convex polygon given counterclockwise or clockwise.
  static RatPolygonSet from_convex(std::vector<P2> poly);

  void join(const RatPolygonSet& o);
  void intersect(const RatPolygonSet& o);
  void difference(const RatPolygonSet& o);
  void symmetric_difference(const RatPolygonSet& o);
  bool empty() const;

  // Polygons with holes: [polygon][loop 0 outer ccw, holes cw][vertex].
  std::vector<std::vector<std::vector<P2>>> polygons() const;
  // Boundary edges of the regularised set, between its corners (straight runs are one edge).
  std::vector<std::pair<P2, P2>> boundary_edges() const;
  // A triangulation of the set (constrained Delaunay on its corners, inside triangles only).
  std::vector<std::array<P2, 3>> triangles() const;
  // The same with extra constraint segments and points (anywhere; their crossings become
  // vertices): the triangles inside the set, each in one face of the constrained arrangement.
  std::vector<std::array<P2, 3>> triangles_with(const std::vector<std::pair<P2, P2>>& segments,
                                                const std::vector<P2>& points) const;
  // Axis-aligned bounding box in chart coordinates (lo, hi); false when empty.
  bool bbox(P2* lo, P2* hi) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Whether non-degenerate triangles are the faces of one triangulation (edge to edge, interiors
// apart, no vertex inside another's edge or face) that every segment (a point when its ends are
// equal) meets in vertices and whole edges only. Exact: a constrained triangulation of all edges
// and segments must keep every triangle as a face; O(n log n) expected.
bool forms_triangulation(const std::vector<std::array<P2, 3>>& tris, const std::vector<std::pair<P2, P2>>& segments);

// Clips a convex polygon by the half-plane a u + b v + c >= 0 (exact).
std::vector<P2> clip_convex(const std::vector<P2>& poly, const Line2& h);

}  // namespace microtiles
