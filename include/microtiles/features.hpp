// Planes, plane regions, feature edges and feature lines of a scene (SPEC §1, §2.2).
#pragma once
#include <array>
#include <vector>

#include "microtiles/scene.hpp"

namespace microtiles {

// The exact supporting plane n . x = d, n a primitive integer vector with first non-zero entry > 0
// (planes are unoriented; face orientation is kept per face as `side`).
struct Plane {
  Vec3 n;
  Rational d;
};
bool operator==(const Plane& a, const Plane& b);
bool operator<(const Plane& a, const Plane& b);

struct FeatureEdge {
  int a = 0, b = 0;          // vertex indices, a < b
  int line = -1;             // index into Features::lines
  std::vector<int> faces;    // incident triangles
};

// A maximal chain of collinear feature edges: the segment [p, q] with q - p parallel to `dir`.
struct FeatureLine {
  Vec3 p, q;
  Vec3 dir;                  // canonical_direction(q - p)
  std::vector<int> edges;    // ordered from p to q
};

struct Features {
  std::vector<Plane> planes;
  std::vector<int> face_plane;   // triangle -> plane index
  std::vector<int> face_side;    // +1 if the triangle's winding normal is along planes[].n, else -1
  std::vector<std::vector<int>> plane_faces;
  std::vector<FeatureEdge> edges;
  std::vector<FeatureLine> lines;
  int components = 0;            // connected components over shared edges
  bool manifold = true;          // every edge has at most two faces
  bool closed = true;            // every edge has exactly two faces
  bool consistently_oriented = true;  // each manifold interior edge is traversed in both directions
  Vec3 bbox_min, bbox_max;
  Rational diag2;                // squared bounding-box diagonal
};

Features extract_features(const Scene& scene);

// The direction inside `face` perpendicular to the edge, pointing away from it, scaled to a
// primitive integer vector (so equal directions compare equal).
Vec3 in_face_direction(const Scene& scene, const FeatureEdge& edge, int face);

}  // namespace microtiles
