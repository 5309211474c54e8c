// End-to-end tests of the exact engine (SPEC §1-§3) on scenes whose decomposition is derived by
// hand below. Every expected number is derived in the comments; nothing was copied from the
// engine's output.
//
// Conventions used in the derivations: r is the radius, all boxes' sides are > 2r and all gaps
// between components are > 2r, so the r-ball around any point sees at most one corner.
//
//  * A point of a face at distance >= r from every feature edge sees only its plane: planar.
//  * A point within r of exactly one feature edge (a 90 degree dihedral) and at distance >= r from
//    the edge's end points is 1-slippable along the edge: extrusion.
//  * On a face of a box corner (an "octant": three pairwise orthogonal quarter planes), the points
//    with both in-face distances to the corner's two edges < r are within r of two non-parallel
//    edges: discrete. A point with distance s < r to one edge and w >= r to the other is at
//    distance sqrt(s^2 + w^2) >= r from the corner, i.e. an extrusion point. So the discrete part
//    of an octant corner is three r x r squares: area 3 r^2.
//  * Its F_o: a motion maps N_r(x) onto N_r(Tx) iff it maps the octant at x's corner c onto an
//    octant c' (the two edge lines seen in the ball determine c even when c itself is outside
//    the ball). The octant's proper self-alignments are the 3 rotations about its diagonal (the 3
//    even permutations of its edges), so |F_o| = 3 * (number of octant corners of the scene).
//    F_o is the same on the whole r x r x 3 corner tile (a point seeing only the two edges of a
//    face has the unique proper alignment to each face of each octant, which is one of those 3),
//    so each corner gives exactly one instance, and all corner tiles form one class.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "microtiles/decompose.hpp"
#include "microtiles/export.hpp"
#include "microtiles/features.hpp"
#include "scenes.hpp"

using namespace scenes;
using microtiles::decompose;

namespace {

const double kPi = std::acos(-1.0);

// The 2x3x5 box with its top face as 2 x 2 cells and the others as single quads: the midpoints
// of the top face's edges are vertices of the top face only (T-junctions with the side faces).
Mesh top_face_split() {
  Mesh m;
  const Vec3 O, X(2, 0, 0), Y(0, 3, 0), Z(0, 0, 5);
  add_quad(m, O, Y, X, QuadSplit::Diagonal);
  add_quad(m, O + Z, X, Y, QuadSplit::Grid, 2);
  add_quad(m, O, X, Z, QuadSplit::Diagonal);
  add_quad(m, O + Y, Z, X, QuadSplit::Diagonal);
  add_quad(m, O, Z, Y, QuadSplit::Diagonal);
  add_quad(m, O + X, Y, Z, QuadSplit::Diagonal);
  return m;
}

using FoSets = std::set<std::set<RigidMotion>>;

FoSets discrete_fo_sets(const Decomposition& d) {
  FoSets s;
  for (const auto& i : d.instances)
    if (i.kind == TileKind::Discrete) s.insert(fo_set(d, i));
  return s;
}

std::vector<Vec3> corner_points(const std::vector<Octant>& o) {
  std::vector<Vec3> p;
  for (const auto& x : o) p.push_back(x.c);
  return p;
}

const Decomposition& box_reference() {
  static const Decomposition d = decompose(to_scene(box_mesh(2, 3, 5)), options("1/4"));
  return d;
}

// ---------------------------------------------------------------------------------------------
// Box [0,2] x [0,3] x [0,5], r = 1/4 (r^2 = 1/16).
//
// Surface area 2 (2*3 + 2*5 + 3*5) = 62.
// Corners: 8 octants, one discrete class of 8 instances, each 3 r^2 = 3/16 (total 3/2), each with
//   |F_o| = 3 * 8 = 24. The box's proper symmetry group (sides 2, 3, 5 pairwise different) is
//   D2 = {id, half-turns about the three axes through the centre (1, 3/2, 5/2)}; each of them maps
//   every corner octant onto an octant, so exactly these 4 of the 24 motions of each F_o are
//   global symmetries (a motion of the 24 that maps the corner set onto itself maps the box, the
//   hull of its corners, onto itself).
// Edges: each of the 12 edges (4 each of length 2, 3, 5) is one extrusion instance: on both faces
//   a strip of width r minus the two r x r corner squares: 2 r (L - 2r) = (L - 1/2) / 2, i.e.
//   3/4, 5/4, 9/4; total 4 (3/4 + 5/4 + 9/4) = 17. All are plain convex 90 degree edges: one
//   class.
// Planar: each face minus its border strip: (a - 1/2)(b - 1/2): faces 2x3 -> 3/2 * 5/2 = 15/4,
//   2x5 -> 3/2 * 9/2 = 27/4, 3x5 -> 5/2 * 9/2 = 45/4, two of each: 87/2. One class (single sheets).
// 3/2 + 17 + 87/2 = 62. Total 3 classes, 26 instances.
// All frames are built from axis-parallel lines and planes, so every alignment is a signed
// permutation: rational, nothing irrational, complete.

std::vector<ExpectedArea> box_planar_areas() {
  return join({times(exact(15.0 / 4), 2), times(exact(27.0 / 4), 2), times(exact(45.0 / 4), 2)});
}
std::vector<ExpectedArea> box_edge_areas() {
  return join({times(exact(3.0 / 4), 4), times(exact(5.0 / 4), 4), times(exact(9.0 / 4), 4)});
}
std::vector<ExpectedArea> box_corner_areas() { return times(exact(3.0 / 16), 8); }

// Checks a decomposition of the 2x3x5 box moved by M (any triangulation) against the derivation.
void check_box(const Decomposition& d, const RigidMotion& M) {
  REQUIRE(!d.motions.empty());
  CHECK(d.motions[0].is_identity());
  CHECK(d.complete);
  CHECK(d.irrational_alignments == 0);
  CHECK(d.classes.size() == 3);
  CHECK(d.instances.size() == 26);

  KindSummary P = summary(d, TileKind::Planar), E = summary(d, TileKind::Extrusion),
              D = summary(d, TileKind::Discrete);
  CHECK(P.classes == 1);
  CHECK(P.instances == 6);
  CHECK(E.classes == 1);
  CHECK(E.instances == 12);
  CHECK(D.classes == 1);
  CHECK(D.instances == 8);
  CHECK(D.fo_sizes == std::vector<std::size_t>(8, 24));
  CHECK(compare_areas(P.areas, box_planar_areas()) == "");
  CHECK(compare_areas(E.areas, box_edge_areas()) == "");
  CHECK(compare_areas(D.areas, box_corner_areas()) == "");
  double planar = 0, edges = 0, corners = 0;
  for (const auto& i : d.instances)
    (i.kind == TileKind::Planar ? planar : i.kind == TileKind::Extrusion ? edges : corners) += i.area;
  CHECK(planar == Approx(87.0 / 2).margin(1e-9));
  CHECK(edges == Approx(17.0).margin(1e-9));
  CHECK(corners == Approx(3.0 / 2).margin(1e-9));
  CHECK(planar + edges + corners == Approx(62.0).margin(1e-9));

  // F_o of each corner tile: the 24 alignments of its octant onto the 8 octants.
  const std::vector<Octant> oct = box_octants(2, 3, 5, M);
  FoSets want;
  for (const Octant& o : oct) want.insert(octant_fo(o, oct));
  CHECK(discrete_fo_sets(d) == want);

  // Exactly 4 global symmetries in each discrete F_o: D2 conjugated by M.
  const std::vector<Vec3> corners_pts = corner_points(oct);
  const RigidMotion Mi = M.inverse();
  std::set<RigidMotion> d2;
  d2.insert(RigidMotion::identity());
  d2.insert(M * make_motion({1, 0, 0, 0, -1, 0, 0, 0, -1}, Vec3(0, 3, 5)) * Mi);  // about x
  d2.insert(M * make_motion({-1, 0, 0, 0, 1, 0, 0, 0, -1}, Vec3(2, 0, 5)) * Mi);  // about y
  d2.insert(M * make_motion({-1, 0, 0, 0, -1, 0, 0, 0, 1}, Vec3(2, 3, 0)) * Mi);  // about z
  for (const auto& i : d.instances) {
    if (i.kind != TileKind::Discrete) {
      CHECK(i.motions.empty());
      continue;
    }
    REQUIRE(!i.motions.empty());
    CHECK(i.motions[0] == 0);  // the identity, listed first
    std::set<RigidMotion> global;
    for (int m : i.motions)
      if (maps_set_onto_itself(d.motions[m], corners_pts)) global.insert(d.motions[m]);
    CHECK(global.size() == 4);
    CHECK(global == d2);
  }
}

}  // namespace

TEST_CASE("box 2x3x5, r = 1/4: classes, instances, areas, corner F_o", "[engine][box]") {
  check_box(box_reference(), RigidMotion::identity());
}

// The decomposition depends only on the point set |S| (SPEC §1) and is equivariant under rigid
// motions: every variant below must reproduce the counts, the sorted area lists and the F_o sizes
// of the reference (and, moved by M, the exact F_o sets derived above).
//  (a) fan: each face as 4 triangles around its centre (an interior vertex, no new features);
//  (b) the other diagonal of every face;
//  (c) each face as a 4 x 4 grid of cells (cells 1/2 .. 5/4 wide) with alternating diagonals:
//      192 triangles, edges subdivided into 4 collinear feature edges (one feature line each);
//  (d) rotated about z by cos = 3/5, sin = 4/5 and translated by (1/3, -2/7, 5/11);
//  (e) every triangle listed twice, the repeat reversed: the same point set (S is a set; the
//      repeats are dropped and counted, else every edge would have 4 faces);
//  (f) not conforming, re-triangulated by the scene: a T-junction inside every face, two
//      overlapping triangles in every face, and the top face as 2 x 2 cells against single
//      quads around it (T-junctions on the box's feature edges, across planes).
// (A rotation with no axis-parallel plane left is in the hidden test "[quaternion]" below.)
TEST_CASE("box 2x3x5: other triangulations and rational rigid motions give the same decomposition",
          "[engine][box][invariance]") {
  struct Variant {
    std::string name;
    Mesh mesh;
    RigidMotion M;
    int duplicates = 0;  // triangles the scene must drop as repeats
  };
  const RigidMotion id = RigidMotion::identity();
  const RigidMotion rz = rot_z_345(Vec3(Q(1, 3), Q(-2, 7), Q(5, 11)));
  REQUIRE(rz.is_orthogonal());
  REQUIRE(rz.det() == 1);
  const std::vector<Variant> variants = {
      {"fan around face centres", box_mesh(2, 3, 5, QuadSplit::Fan), id},
      {"flipped diagonals", box_mesh(2, 3, 5, QuadSplit::Flipped), id},
      {"4x4 grid per face", box_mesh(2, 3, 5, QuadSplit::Grid, 4), id},
      {"rotated cos 3/5 sin 4/5 about z + translation", transformed(box_mesh(2, 3, 5), rz), rz},
      {"every triangle twice", twice_listed(box_mesh(2, 3, 5)), id, 12},
      {"a T-junction inside every face", box_mesh(2, 3, 5, QuadSplit::TJunction), id},
      {"overlapping triangles in every face", box_mesh(2, 3, 5, QuadSplit::Overlap), id},
      {"2 x 2 top face, T-junctions on its edges", top_face_split(), id},
  };
  const Decomposition& ref = box_reference();
  for (const Variant& v : variants) {
    DYNAMIC_SECTION(v.name) {
      const Scene scene = to_scene(v.mesh);
      CHECK(scene.dropped_duplicate() == v.duplicates);
      Decomposition d = decompose(scene, options("1/4"));
      check_box(d, v.M);
      check_same_summaries(ref, d);
      check_conjugate_motions(ref, d, v.M);
    }
  }
}

// Repeats under --oriented: one in the same orientation (a cyclic shift of the vertices) is
// the same oriented face and is dropped as under the default convention; one with the opposite
// orientation would be a two-sided face, which the scene cannot keep (it drops the repeat), so
// --oriented refuses it.
TEST_CASE("box 2x3x5 --oriented: repeated triangles", "[engine][box][oriented]") {
  Options o = options("1/4");
  o.oriented = true;
  const Decomposition ref = decompose(to_scene(box_mesh(2, 3, 5)), o);
  Mesh same = box_mesh(2, 3, 5);
  for (std::size_t i = 0, n = same.t.size(); i < n; ++i) same.t.push_back({same.t[i][1], same.t[i][2], same.t[i][0]});
  const Scene s = to_scene(same);
  CHECK(s.dropped_duplicate() == 12);
  CHECK(s.reversed_duplicate() == 0);
  check_same_summaries(ref, decompose(s, o));

  const Scene two_sided = to_scene(twice_listed(box_mesh(2, 3, 5)));
  CHECK(two_sided.dropped_duplicate() == 12);
  CHECK(two_sided.reversed_duplicate() == 12);
  CHECK_THROWS_AS(decompose(two_sided, o), microtiles::InputError);
  CHECK_NOTHROW(decompose(two_sided, options("1/4")));
}

// A box 4 x 4 x 1 with a unit cube standing on its top face, once as two closed boxes (the cube's
// bottom lies inside the big top face: T-junctions and an overlap, which the scene
// re-triangulates) and once conforming by hand (every face of the big box as 4 x 4 cells, so the
// cube's footprint is a cell, and the cube without its bottom). Same point set, so the same
// decomposition. r = 1/4. Planar: 5 big faces, the top face around the cube, the footprint under
// it, and the cube's 5 faces = 12 instances. Extrusion classes: the 90° dihedral (convex and
// concave are congruent point sets: every edge of the big box, the cube's vertical and top
// edges) and the T of the cube's bottom edges (the top face on both sides, the wall up): 2.
// Read as the mesh's incidences, the cube's bottom edges were plain 90° edges (1 class).
TEST_CASE("a cube standing on a box: non-conforming input = conforming by hand", "[engine][conforming]") {
  const Mesh two_boxes = merged({box_mesh(4, 4, 1), box_mesh(1, 1, 1, QuadSplit::Diagonal, 4, Vec3(1, 1, 1))});
  Mesh by_hand = box_mesh(4, 4, 1, QuadSplit::Grid, 4);
  {
    Mesh cube;  // the unit cube at (1, 1, 1) without its bottom
    const Vec3 O(1, 1, 1), X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
    add_quad(cube, O + Z, X, Y, QuadSplit::Diagonal);
    add_quad(cube, O, X, Z, QuadSplit::Diagonal);
    add_quad(cube, O + Y, Z, X, QuadSplit::Diagonal);
    add_quad(cube, O, Z, Y, QuadSplit::Diagonal);
    add_quad(cube, O + X, Y, Z, QuadSplit::Diagonal);
    by_hand = merged({by_hand, cube});
  }
  const Scene a = to_scene(two_boxes), b = to_scene(by_hand);
  CHECK(a.retriangulated_planes() == 1);  // z = 1 (the walls of the cube meet it along edges of theirs)
  CHECK(b.retriangulated_planes() == 0);  // already conforming: kept as given
  CHECK(b.triangles().size() == by_hand.t.size());
  const Decomposition da = decompose(a, options("1/4")), db = decompose(b, options("1/4"));
  check_same_summaries(db, da);
  CHECK(summary(da, TileKind::Planar).instances == 12);
  CHECK(summary(da, TileKind::Extrusion).classes == 2);
  CHECK(da.complete);
  // The footprint, a unit square (2 triangles), lies on the big top face (up) and on the cube's
  // bottom (down): a two-sided face, which --oriented refuses.
  CHECK(a.reversed_duplicate() == 2);
  CHECK_THROWS_AS(decompose(a, options("1/4", true)), microtiles::InputError);
}

// Two 4 x 2 squares crossing along the z axis (the planes y = 0 and x = 0), once as two squares
// (each crosses the other's interior; the scene re-triangulates both planes) and once as four
// half squares meeting along the crossing line. The same point set, the same decomposition.
TEST_CASE("two squares crossing = four half squares", "[engine][conforming]") {
  Mesh crossing, halves;
  const Vec3 X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 2);
  add_quad(crossing, Vec3(-2, 0, 0), 4 * X, Z, QuadSplit::Diagonal);
  add_quad(crossing, Vec3(0, -2, 0), 4 * Y, Z, QuadSplit::Diagonal);
  for (const Vec3& o : {Vec3(-2, 0, 0), Vec3(0, 0, 0)}) add_quad(halves, o, 2 * X, Z, QuadSplit::Diagonal);
  for (const Vec3& o : {Vec3(0, -2, 0), Vec3(0, 0, 0)}) add_quad(halves, o, 2 * Y, Z, QuadSplit::Diagonal);
  const Scene a = to_scene(crossing), b = to_scene(halves);
  CHECK(a.retriangulated_planes() == 2);
  CHECK(b.retriangulated_planes() == 0);
  const Decomposition da = decompose(a, options("1/4")), db = decompose(b, options("1/4"));
  check_same_summaries(db, da);
  // The crossing line has 4 half-planes at right angles; the 8 free edges are plain boundaries.
  CHECK(summary(da, TileKind::Extrusion).classes == 2);
}

// The same box under the rotation of the quaternion (1, 2, 2, 4) (matrix entries p/25; no face
// plane stays axis-parallel) and the translation (-3/2, 7/5, 1/9). Same expectations as above.
// Slow for a 12-triangle box (~10 s in Release against < 1 s unrotated): no motion is a signed
// permutation, so every window takes the general route.
TEST_CASE("box 2x3x5 under a general rational rotation", "[engine][slow][quaternion]") {
  const RigidMotion rq = quaternion_rotation(1, 2, 2, 4, Vec3(Q(-3, 2), Q(7, 5), Q(1, 9)));
  REQUIRE(rq.is_orthogonal());
  REQUIRE(rq.det() == 1);
  const Decomposition d = decompose(to_scene(transformed(box_mesh(2, 3, 5), rq)), options("1/4"));
  check_box(d, rq);
  check_conjugate_motions(box_reference(), d, rq);
}

// ---------------------------------------------------------------------------------------------
// data/seven_boxes.off: seven separated boxes of pairwise different sizes, sides >= 1 and gaps
// >= 2 (data/README.md), r = 1/4: all sides > 2r = 1/2, gaps > 2r.
// Every corner is the same octant, every edge the same convex 90 degree dihedral, every face
// interior a single sheet, so: 1 discrete class of 7 * 8 = 56 corner instances, each with
// |F_o| = 3 * 56 = 168 (alignments onto every corner of every box), area 3/16 each;
// 1 extrusion class of 7 * 12 = 84 instances, area (L - 1/2)/2 for an edge of length L;
// 1 planar class of 7 * 6 = 42 instances, area (a - 1/2)(b - 1/2) for an a x b face.
// 3 classes in total. The box dimensions are read from the scene (bounding boxes of its 7
// connected components, each 8 vertices and 12 triangles).
TEST_CASE("seven boxes, r = 1/4: 3 classes, 56 corner, 84 edge and 42 planar instances", "[engine][seven][slow]") {
  const Scene s = Scene::load(data_path("seven_boxes.off"));
  // Components by union-find over triangle vertices.
  const int nv = static_cast<int>(s.vertices().size());
  std::vector<int> p(nv);
  for (int i = 0; i < nv; ++i) p[i] = i;
  std::function<int(int)> find = [&](int x) { return p[x] == x ? x : p[x] = find(p[x]); };
  for (const auto& t : s.triangles()) {
    p[find(t[0])] = find(t[1]);
    p[find(t[1])] = find(t[2]);
  }
  std::map<int, std::vector<int>> comp;
  for (int i = 0; i < nv; ++i) comp[find(i)].push_back(i);
  REQUIRE(comp.size() == 7);
  std::vector<Octant> oct;
  std::vector<ExpectedArea> planar, edges;
  for (const auto& [root, vs] : comp) {
    REQUIRE(vs.size() == 8);
    Vec3 lo = s.vertices()[vs[0]], hi = lo;
    for (int v : vs)
      for (int k = 0; k < 3; ++k) {
        if (s.vertices()[v][k] < lo[k]) lo[k] = s.vertices()[v][k];
        if (s.vertices()[v][k] > hi[k]) hi[k] = s.vertices()[v][k];
      }
    const Vec3 L = hi - lo;
    for (int k = 0; k < 3; ++k) REQUIRE(L[k] > Q(1, 2));
    for (const Octant& o : box_octants(L.x, L.y, L.z, RigidMotion::identity(), lo)) oct.push_back(o);
    const double a = L.x.get_d(), b = L.y.get_d(), c = L.z.get_d();
    for (double e : {a, b, c}) {
      auto x = times(exact((e - 0.5) / 2), 4);
      edges.insert(edges.end(), x.begin(), x.end());
    }
    for (double f : {(a - 0.5) * (b - 0.5), (a - 0.5) * (c - 0.5), (b - 0.5) * (c - 0.5)}) {
      auto x = times(exact(f), 2);
      planar.insert(planar.end(), x.begin(), x.end());
    }
  }
  REQUIRE(oct.size() == 56);

  const Decomposition d = decompose(s, options("1/4"));
  CHECK(d.complete);
  CHECK(d.classes.size() == 3);
  KindSummary P = summary(d, TileKind::Planar), E = summary(d, TileKind::Extrusion),
              D = summary(d, TileKind::Discrete);
  CHECK(D.classes == 1);
  CHECK(D.instances == 56);
  CHECK(E.classes == 1);
  CHECK(E.instances == 84);
  CHECK(P.classes == 1);
  CHECK(P.instances == 42);
  CHECK(D.fo_sizes == std::vector<std::size_t>(56, 168));
  CHECK(compare_areas(D.areas, times(exact(3.0 / 16), 56)) == "");
  CHECK(compare_areas(E.areas, edges) == "");
  CHECK(compare_areas(P.areas, planar) == "");
  FoSets want;
  for (const Octant& o : oct) want.insert(octant_fo(o, oct));
  CHECK(discrete_fo_sets(d) == want);
  CHECK(total_area(d) == Approx(surface_area(s)).epsilon(1e-9));
}

// ---------------------------------------------------------------------------------------------
// data/l_prism.off: L = [0,3]x[0,1] u [0,1]x[0,3] (vertices (0,0) (3,0) (3,1) (1,1) (1,3) (0,3),
// reflex at (1,1)) extruded over z in [0,2]; r = 1/4. Surface area 2 * 5 + 2 * 2 * (3+1+2+2+1+3) = 34.
//
// Features: 6 side faces (y=0: 3x2, x=3: 1x2, y=1 (x in [1,3]): 2x2, x=1 (y in [1,3]): 2x2,
// y=3: 1x2, x=0: 3x2), top and bottom (L, area 5). Vertical edges (length 2): 5 convex, 1 concave
// at (1,1). Top and bottom boundaries: 6 convex edges each (lengths 3,1,2,2,1,3). Corners: 10 convex
// octants (5 convex polygon vertices x top/bottom), and 2 "L-corners" C_t = (1,1,2), C_b = (1,1,0)
// where the concave edge meets the top / bottom face. Every edge is >= 1 = 4r long, the nearest
// features of different corners are >= 1 apart, so corners do not interact.
//
// Proper global symmetries: the solid is symmetric under x<->y and under z -> 2-z (both improper),
// so {id, H} with H = their product, the half-turn (x,y,z) -> (y, x, 2-z) about the line x = y,
// z = 1. H swaps C_t and C_b, the faces y=1 and x=1, top and bottom.
//
// Near an L-corner (local coordinates X = x-1, Y = y-1, Z = z-2 at C_t): top = {Z=0, X<=0 or
// Y<=0} (3/4 plane), side faces Q1 = {Y=0, X>=0, Z<=0} (face y=1) and Q2 = {X=0, Y>=0, Z<=0}
// (face x=1).
//  * Top face: a point within r of C_t is within r of both top edges and of the concave edge:
//    discrete. A point (1+s, 1-v), 0 < v < r, s^2 + v^2 >= r^2 sees only the edge y=1 (the notch
//    corner is outside its ball): extrusion. So the discrete part on the top face is the 3/4 disc
//    of radius r around C_t, area 3 pi r^2 / 4, and the top-edge strips lose a quarter disc.
//  * Side face Q1, point (1+s, 1, 2-w): within r of the concave edge iff s < r, of the top edge iff
//    w < r; extrusion if exactly one of them (the corner is at sqrt(s^2+w^2) >= r then). Discrete
//    part: the r x r square, area r^2; same on Q2.
//  * F_o there: the L-corner cone (3/4 plane + two quarter planes) has no proper self-symmetry
//    other than id (a rotation fixing C_t must keep the plane Z=0, the only one with a 3/4 sector,
//    and the missing quadrant; the only candidate, the half-turn about X=Y, Z=0, maps Q2 to
//    {Y=0, X>=0, Z>=0} which is not in S), so points seeing C_t have F_o = {id, H}.
//  * The square of Q1 minus its quarter disc (s, w < r, s^2 + w^2 >= r^2) does not see C_t; it
//    sees the quarter plane Q1 with two perpendicular 90 degree dihedrals attached along its two
//    edges, the one at the concave edge on the +Y side (face x=1 goes to y > 1), the one at the
//    top edge on the -Y side (the top face goes to y < 1): "opposite sides". The half-turn
//      G1: (X,Y,Z) -> (-Z, -Y, -X), i.e. (x,y,z) -> (3-z, 2-y, 3-x)   (det +1)
//    about the bisector of Q1 fixes C_t, maps Q1 onto itself swapping its edges and flipping its
//    side, maps Q2 into the top plane and the top onto the plane X=0: it maps S onto itself away
//    from C_t; Delta_G1 = {Z=0, X<=0} u {X=0, Z>=0} near C_t, at distance sqrt(s^2+w^2) from the
//    point: so G1 is in F_o exactly where s^2 + w^2 >= r^2. (A same-side quarter plane -- the
//    face of an octant -- has no such proper symmetry: swapping its edges with the side kept is a
//    reflection.) G1 flips the face's side, so it exists only for bare point sets (default
//    convention), not under --oriented.
//  * The opposite-side configuration is chiral: its isometries are {id, G1}, both proper, and
//    the mirror x<->y takes Q1 to Q2, so no proper motion maps Q1's configuration onto Q2's
//    (det(edge_vertical, edge_top, n) = -1 for Q1 and +1 for Q2 with n the side of the concave
//    edge's attachment). H maps Q1 (top, face y=1) onto Q4 (bottom, face x=1) and Q2 onto Q3
//    (bottom, face y=1).
//
// Convex corners: octants as in the header comment: 10 instances, 3/16 each,
// |F_o| = 3 * 10 = 30, both conventions (the octant points never match L-corner points: the cone
// at C_t has a 3/4 plane, and the side-face configurations are same-side vs opposite-side).
//
// Areas (r = 1/4, r^2 = 1/16):
//  * vertical edges: 2 r (2 - 2r) = 3/4 each (5 convex + the concave one);
//  * top/bottom edges of length 3 and 1: 2r(L - 2r) = 5/4 and 1/4 (2 each per cap, 8 in all);
//  * the two top edges ending at C_t (y=1, x in [1,3] and x=1, y in [1,3]) and the two at C_b:
//    top strip (2 - r) r - pi r^2 / 4 (from the corner at (1,1) to the convex corner square) plus
//    side strip r (2 - 2r): r (4 - 3r) - pi r^2/4 = 13/16 - pi/64 each;
//  * planar: side faces (L - 1/2)(2 - 1/2): 15/4, 3/4, 9/4, 9/4, 3/4, 15/4; top and bottom: the L
//    eroded by r = [r,3-r]x[r,1-r] u [r,1-r]x[r,3-r] u ([1-r,1]^2 minus the quarter disc around
//    (1,1)): 5/4 + 5/4 - 1/4 + r^2 - pi r^2/4 = 37/16 - pi/64 each;
//  * oriented L-corner: 3/4 disc + 2 squares: 3 pi r^2/4 + 2 r^2 = 3 pi/64 + 1/8;
//    default: core = 3/4 disc + 2 quarter discs = 5 pi r^2/4 = 5 pi/64, wing = r^2 - pi r^2/4 =
//    1/16 - pi/64 (4 wings).
// Check (oriented split): 6*3/4 + 4*5/4 + 4*1/4 + 4*(13/16 - pi/64) + 10*3/16 + 2*(3 pi/64 + 1/8)
//   + 27/2 + 2*(37/16 - pi/64) = 4.5 + 5 + 1 + 3.25 + 1.875 + 0.25 + 13.5 + 4.625 = 34, and the pi
//   terms cancel (-2 + 3 - 1 = 0 in units of pi/32). Default split: 2 * 5 pi/64 + 4 (1/16 - pi/64)
//   = 3 pi/32 + 1/4 = 2 * (3 pi/64 + 1/8), the same total.

namespace {

const RigidMotion& H() {
  static const RigidMotion h = make_motion({0, 1, 0, 1, 0, 0, 0, 0, -1}, Vec3(0, 0, 2));
  return h;
}
// G1 (x,y,z) -> (3-z, 2-y, 3-x): face y=1 at C_t. G2 = sigma G1 sigma (sigma: x<->y):
// (x,y,z) -> (2-x, 3-z, 3-y): face x=1 at C_t. G3 = H G2 H (face y=1 at C_b), G4 = H G1 H
// (face x=1 at C_b).
RigidMotion G1() { return make_motion({0, 0, -1, 0, -1, 0, -1, 0, 0}, Vec3(3, 2, 3)); }
RigidMotion G2() { return make_motion({-1, 0, 0, 0, 0, -1, 0, -1, 0}, Vec3(2, 3, 3)); }
RigidMotion G3() { return H() * G2() * H(); }
RigidMotion G4() { return H() * G1() * H(); }

std::vector<Octant> l_prism_octants() {
  const Vec3 X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
  struct V2 {
    int x, y;
    Vec3 a, b;
  };
  const std::vector<V2> convex = {{0, 0, X, Y}, {3, 0, -X, Y}, {3, 1, -X, -Y}, {1, 3, -X, -Y}, {0, 3, X, -Y}};
  std::vector<Octant> out;
  for (const V2& v : convex) {
    out.push_back({Vec3(v.x, v.y, 0), {v.a, v.b, Z}});
    out.push_back({Vec3(v.x, v.y, 2), {v.a, v.b, -Z}});
  }
  return out;
}

const Decomposition& l_prism(bool oriented) {
  static const Decomposition d0 = decompose(Scene::load(data_path("l_prism.off")), options("1/4", false));
  static const Decomposition d1 = decompose(Scene::load(data_path("l_prism.off")), options("1/4", true));
  return oriented ? d1 : d0;
}

std::vector<ExpectedArea> l_planar_areas() {
  return join({times(exact(15.0 / 4), 2), times(exact(3.0 / 4), 2), times(exact(9.0 / 4), 2),
               times(arc(37.0 / 16 - kPi / 64), 2)});
}
std::vector<ExpectedArea> l_convex_edge_areas() {
  return join({times(exact(3.0 / 4), 5), times(exact(5.0 / 4), 4), times(exact(1.0 / 4), 4),
               times(arc(13.0 / 16 - kPi / 64), 4)});
}

// The extrusion instance along the concave edge: all its border points within r (+ slack) of the
// line x = y = 1.
int concave_edge_instance(const Decomposition& d) {
  int found = -1, count = 0;
  for (const auto& i : d.instances) {
    if (i.kind != TileKind::Extrusion || i.pieces.empty()) continue;
    bool near = true;
    for (const auto& pc : i.pieces)
      for (const auto& loop : pc.loops)
        for (const auto& q : loop)
          if (std::fabs(q[0] - 1) > 0.2500001 || std::fabs(q[1] - 1) > 0.2500001) near = false;
    if (near) {
      found = i.id;
      ++count;
    }
  }
  return count == 1 ? found : -1;
}

void check_l_common(const Decomposition& d) {
  REQUIRE(!d.motions.empty());
  CHECK(d.motions[0].is_identity());
  CHECK(d.complete);
  KindSummary P = summary(d, TileKind::Planar);
  CHECK(P.classes == 1);
  CHECK(P.instances == 8);
  CHECK(compare_areas(P.areas, l_planar_areas()) == "");
  // Convex corners: exact F_o sets, 3/16 each, one class of 10.
  const std::vector<Octant> oct = l_prism_octants();
  std::set<std::set<RigidMotion>> want;
  for (const Octant& o : oct) want.insert(octant_fo(o, oct));
  std::set<int> classes;
  int n = 0;
  for (const auto& i : d.instances)
    if (i.kind == TileKind::Discrete && want.count(fo_set(d, i))) {
      ++n;
      classes.insert(i.cls);
      CHECK(i.area == Approx(3.0 / 16).margin(kExactTol));
    }
  CHECK(n == 10);
  CHECK(classes.size() == 1);
  if (classes.size() == 1) CHECK(d.classes.at(*classes.begin()).instances.size() == 10);
  CHECK(total_area(d) == Approx(34.0).epsilon(1e-9));
}

}  // namespace

// --oriented: convex and concave parts differ. G1..G4 flip a face's side, so they are not
// motions here, the L-corner tile is the whole 3/4 disc + 2 squares with F_o = {id, H}, and the
// concave edge is an extrusion class of its own.
//   planar:    1 class,  8 instances (areas above)
//   extrusion: 2 classes: convex 90 degree edges (17 instances: 5 vertical, 12 top/bottom) and the
//              concave edge (1 instance, 3/4)
//   discrete:  2 classes: convex corners (10, |F_o| = 30, 3/16) and L-corners (2, F_o = {id, H},
//              3 pi/64 + 1/8 each)
//   total 5 classes, 38 instances.
TEST_CASE("L-prism, r = 1/4, oriented: instances, discrete classes, F_o", "[engine][lprism][oriented]") {
  const Decomposition& d = l_prism(true);
  check_l_common(d);
  CHECK(d.instances.size() == 38);
  KindSummary E = summary(d, TileKind::Extrusion), D = summary(d, TileKind::Discrete);
  CHECK(E.instances == 18);
  CHECK(compare_areas(E.areas, join({l_convex_edge_areas(), {exact(3.0 / 4)}})) == "");
  const int ce = concave_edge_instance(d);
  REQUIRE(ce >= 0);
  CHECK(d.instances[ce].area == Approx(3.0 / 4).margin(kExactTol));

  CHECK(D.instances == 12);
  CHECK(D.classes == 2);
  CHECK(D.class_sizes == std::vector<int>{2, 10});
  std::vector<std::size_t> fo = {2, 2};
  fo.insert(fo.end(), 10, 30);
  CHECK(D.fo_sizes == fo);
  CHECK(compare_areas(D.areas, join({times(exact(3.0 / 16), 10), times(arc(3 * kPi / 64 + 1.0 / 8), 2)})) == "");
  const std::set<RigidMotion> idH = {RigidMotion::identity(), H()};
  int lc = 0;
  for (const auto& i : d.instances)
    if (i.kind == TileKind::Discrete && fo_set(d, i) == idH) ++lc;
  CHECK(lc == 2);
  // No side-flipping half-turn G_i may be in any F_o under --oriented (it may still be a candidate).
  for (const auto& i : d.instances)
    if (i.kind == TileKind::Discrete) {
      const auto f = fo_set(d, i);
      for (const RigidMotion& g : {G1(), G2(), G3(), G4()}) CHECK(f.count(g) == 0);
    }
}

// SPEC §1: under --oriented convex and concave parts differ, and extrusion classes are by exact
// congruence of the profile, so the concave edge (profile: two half-planes at 90 degrees, with
// the outward sides facing the 270-degree region) is not in the class of the 17 convex edges:
// 2 extrusion classes (sizes 1 and 17), 5 classes in all.
TEST_CASE("L-prism, r = 1/4, oriented: the concave edge is an extrusion class of its own",
          "[engine][lprism][oriented]") {
  const Decomposition& d = l_prism(true);
  KindSummary E = summary(d, TileKind::Extrusion);
  CHECK(E.classes == 2);
  CHECK(E.class_sizes == std::vector<int>{1, 17});
  const int ce = concave_edge_instance(d);
  REQUIRE(ce >= 0);
  CHECK(d.classes.at(d.instances[ce].cls).instances.size() == 1);
  CHECK(d.classes.size() == 5);
}

// Default convention (bare point sets): a convex and a concave 90 degree edge are congruent, and
// the L-corner splits: the core (points seeing C_t: 3/4 disc on top + two quarter discs on the
// side faces, connected across the top edges) keeps F_o = {id, H}; the 4 wings (square minus
// quarter disc on Q1..Q4) gain their half-turn G_i: F_o(Q1 wing) = {id, G1, H, H G1}, and
// F_o(Q4 wing) = F_o(Q1 wing) H^-1 = {id, G4, H, H G4}, etc. Wings Q1 ~ Q4 and Q2 ~ Q3 (via H)
// are two classes (chiral mirror images, no proper motion between them).
//   planar:    1 class,  8 instances
//   extrusion: 1 class, 18 instances (17 convex + the concave edge, areas as above)
//   discrete:  4 classes: convex corners (10, |F_o| 30, 3/16), L-cores (2, {id, H}, 5 pi/64),
//              wings {Q1, Q4} and {Q2, Q3} (2 + 2, |F_o| 4, 1/16 - pi/64)
//   total 6 classes, 42 instances.
// The L prism under the quaternion rotation (1, 2, 2, 4) and a translation: the same counts, class
// sizes and F_o sizes as unrotated. No face is axis-parallel any more, so every motion takes the
// general route (Δ from the moved faces), which once missed the prism of a Δ triangle whose side
// plane is the sheet's plane (see test_regions). ~25 s in Release.
TEST_CASE("L-prism under a general rational rotation", "[engine][lprism][slow][quaternion]") {
  const RigidMotion rq = quaternion_rotation(1, 2, 2, 4, Vec3(Q(1, 3), Q(-2, 7), Q(5, 2)));
  const Scene base = Scene::load(data_path("l_prism.off"));
  std::vector<Vec3> v;
  for (const Vec3& p : base.vertices()) v.push_back(rq.apply(p));
  const Decomposition d = decompose(Scene::from_triangles(v, base.triangles()), options("1/4"));
  const Decomposition& ref = l_prism(false);
  CHECK(d.complete);
  check_same_summaries(ref, d);
  // The box filters of the candidate tests let 440 motions through here against 284 unrotated;
  // the 204 motions of the tiles are the same (conjugated).
  check_conjugate_motions(ref, d, rq);
}

TEST_CASE("L-prism, r = 1/4, default (unoriented): 6 classes, 42 instances", "[engine][lprism]") {
  const Decomposition& d = l_prism(false);
  check_l_common(d);
  CHECK(d.classes.size() == 6);
  CHECK(d.instances.size() == 42);
  KindSummary E = summary(d, TileKind::Extrusion), D = summary(d, TileKind::Discrete);
  CHECK(E.instances == 18);
  CHECK(E.classes == 1);
  CHECK(compare_areas(E.areas, join({l_convex_edge_areas(), {exact(3.0 / 4)}})) == "");

  CHECK(D.instances == 16);
  CHECK(D.classes == 4);
  CHECK(D.class_sizes == std::vector<int>{2, 2, 2, 10});
  std::vector<std::size_t> fo = {2, 2, 4, 4, 4, 4};
  fo.insert(fo.end(), 10, 30);
  CHECK(D.fo_sizes == fo);
  CHECK(compare_areas(D.areas, join({times(exact(3.0 / 16), 10), times(arc(5 * kPi / 64), 2),
                                     times(arc(1.0 / 16 - kPi / 64), 4)})) == "");

  const RigidMotion id = RigidMotion::identity();
  const std::set<RigidMotion> core = {id, H()};
  auto wing = [&](const RigidMotion& g) { return std::set<RigidMotion>{id, g, H(), H() * g}; };
  const std::set<RigidMotion> w1 = wing(G1()), w2 = wing(G2()), w3 = wing(G3()), w4 = wing(G4());
  // Consistency of the derivation itself: F_o(Q4) = F_o(Q1) H^-1.
  {
    std::set<RigidMotion> t;
    for (const RigidMotion& u : w1) t.insert(u * H().inverse());
    REQUIRE(t == w4);
  }
  std::map<int, int> cls_of;  // 0 core, 1..4 wings
  int cores = 0;
  std::set<int> core_classes;
  for (const auto& i : d.instances) {
    if (i.kind != TileKind::Discrete) continue;
    const auto f = fo_set(d, i);
    if (f == core) {
      ++cores;
      core_classes.insert(i.cls);
    }
    for (int k = 1; k <= 4; ++k)
      if (f == (k == 1 ? w1 : k == 2 ? w2 : k == 3 ? w3 : w4)) {
        CHECK(cls_of.count(k) == 0);
        cls_of[k] = i.cls;
      }
  }
  CHECK(cores == 2);
  CHECK(core_classes.size() == 1);
  REQUIRE(cls_of.size() == 4);
  CHECK(cls_of[1] == cls_of[4]);
  CHECK(cls_of[2] == cls_of[3]);
  CHECK(cls_of[1] != cls_of[2]);
}

// ---------------------------------------------------------------------------------------------
// data/wedge.off: cross-section (y,z) = (0,0), (2,0), (2,4), x in [0,6]; faces z = 0 (bottom),
// y = 2 (side), z = 2y (slanted, normal (0,-2,1)/sqrt 5), end caps x = 0 and x = 6. r = 1/4.
// Surface area: 2*6 + 4*6 + sqrt(20)*6 + 2 * (2*4/2) = 44 + 12 sqrt 5.
//
// Where r matters: a point (x, y, 0) of the bottom is at distance y from the apex edge
// (y = z = 0) but only 2y/sqrt 5 from the slanted plane (foot (y/5, 2y/5) lies on the face), so the
// band r <= y < sqrt(5) r / 2 (~ 0.2795 for r = 1/4) is within r of the slanted face and not of the
// apex edge -- for every r > 0; with x < r these points are also within r of the cap edge
// (0, t, 0): discrete points whose frame is a line (cap edge) and a plane (slanted face), which
// App. A alone would miss. r = 1/4 keeps every other feature pair apart (edges >= 2, the cap's
// inradius 4 / (3 + sqrt 5) ~ 0.76 > r).
//
// Global symmetries: the cross-section is a scalene triangle (angles 90, atan 2 ~ 63.4, ~ 26.6
// degrees), so the only isometries of the prism are id and the mirror x -> 6 - x (improper); a
// proper "half-turn swapping the end caps" would act on the cross-section as a reflection, which
// the scalene triangle does not have. So the only motion mapping the 6 vertices onto themselves
// is the identity (an isometry permuting the vertices of a convex polyhedron maps it onto itself).
//
// Irrationality: the apex corner cone at (0,0,0) (cap x=0, bottom, slanted; dihedral angles 90,
// 90, atan 2) is mirror-symmetric under the reflection rho fixing the apex edge and swapping the
// directions (0,1,0) and (0,1,2)/sqrt 5 -- an irrational reflection. The proper motion
// K = (x -> 6-x) o rho is the half-turn about the line through (3,0,0) with direction
// (0, 1 + 1/sqrt 5, 2/sqrt 5); it maps the apex corner cone at x = 0 onto the one at x = 6, so the
// discrete points near (0,0,0) have K in F_o. K's matrix has entries like 1/sqrt 5 (it maps the
// normal (0,0,1) of z=0 to the slanted normal (0,-2,1)/sqrt 5 up to sign): not rational. The
// engine cannot represent it, so it must count irrational alignments and report complete = false
// (SPEC §3: K is an r-symmetry at its seed, nothing can prove otherwise). Likewise no rational
// motion can map the plane z=0 onto the plane z=2y.
//
// The other irrational alignments fail an exact necessary test in Q(sqrt a, sqrt b) (e.g. the turn
// about the apex edge carrying (0,1,0) onto (0,1,2)/sqrt 5 maps the bottom face's in-face
// direction onto the slanted one's but not the slanted one's back onto the bottom's). What is
// left: K at the apex cones and K' at the top cones (0,2,4) / (6,2,4) (cap, side y=2, slanted;
// dihedral angles 90, 90, 26.6: mirror-symmetric in the same way), each for both ordered pairs of
// its cones (x=0 -> 6, 6 -> 0), so 4 anchor pairs. Each is found from every frame at the cone:
// 3 pairs of its 3 lines, 2 line-plane frames (a cap edge with the lateral face it does not lie
// in; the extrusion edge is perpendicular to the cap, so it makes none) and 1 plane triple:
// 4 x (3 + 2 + 1) = 24 alignments not excluded.
//
// What is rational and derivable: the octant corners (0,2,0) (edges +x, -y, +z) and (6,2,0)
// (edges -x, -y, +z) -- cap, bottom, side pairwise orthogonal -- each get the r x r x 3 tile
// (3/16; the slanted face is >= (4 - 1/4)/sqrt 5 > 1 away from it) with F_o = the 3 + 3
// alignments onto both octants (|F_o| = 6), e.g. T1: (x,y,z) -> (y+4, 2-x, z), a quarter-turn
// about a vertical axis mapping (0,2,0) to (6,2,0). One class of 2 instances, one on each cap.
//
// Slippable part: planar 1 class, 5 instances (bottom, side, slanted, 2 caps; each face's
// interior is connected). Extrusion: 9 feature lines, each one connected extrusion component
// (apex edge with the bands on bottom and slanted faces; the top edge y=2, z=4 with its bands;
// the bottom edge y=2, z=0; 3 cap edges per cap). Profiles: a plain 90 degree dihedral (bottom
// edge and the 6 cap edges: the caps are perpendicular to all three lateral faces), the 63.4
// degree apex and the 26.6 degree top edge: 3 extrusion classes with 7, 1, 1 instances.

namespace {

const Decomposition& wedge() {
  static const Decomposition d = decompose(Scene::load(data_path("wedge.off")), options("1/4"));
  return d;
}

}  // namespace

TEST_CASE("wedge, r = 1/4: irrational alignments, octant corner class, no global symmetry",
          "[engine][wedge]") {
  const Decomposition& d = wedge();
  REQUIRE(!d.motions.empty());
  CHECK(d.motions[0].is_identity());
  CHECK(d.irrational_unresolved == 24);
  CHECK(d.irrational_alignments > d.irrational_unresolved);
  CHECK_FALSE(d.complete);

  const Scene s = Scene::load(data_path("wedge.off"));
  int global = 0;
  for (const RigidMotion& T : d.motions) {
    CHECK(T.is_orthogonal());
    CHECK(T.det() == 1);
    if (maps_set_onto_itself(T, s.vertices())) ++global;
    // z = 0 (normal (0,0,1)) onto z = 2y (normal +-(0,-2,1)/sqrt 5) would need R e_z irrational.
    const Vec3 n = T.rotate(Vec3(0, 0, 1));
    CHECK_FALSE((n.x == 0 && n.z == -2 * n.y));
  }
  CHECK(global == 1);

  const Octant o0{Vec3(0, 2, 0), {Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(0, 0, 1)}};
  const Octant o6{Vec3(6, 2, 0), {Vec3(-1, 0, 0), Vec3(0, -1, 0), Vec3(0, 0, 1)}};
  const std::set<RigidMotion> f0 = octant_fo(o0, {o0, o6}), f6 = octant_fo(o6, {o0, o6});
  REQUIRE(f0.size() == 6);
  const RigidMotion T1 = make_motion({0, 1, 0, -1, 0, 0, 0, 0, 1}, Vec3(4, 2, 0));
  REQUIRE(f0.count(T1) == 1);
  int i0 = -1, i6 = -1;
  for (const auto& i : d.instances) {
    if (i.kind != TileKind::Discrete) continue;
    const auto f = fo_set(d, i);
    if (f == f0) i0 = (i0 == -1 ? i.id : -2);
    if (f == f6) i6 = (i6 == -1 ? i.id : -2);
  }
  REQUIRE(i0 >= 0);
  REQUIRE(i6 >= 0);
  CHECK(d.instances[i0].area == Approx(3.0 / 16).margin(kExactTol));
  CHECK(d.instances[i6].area == Approx(3.0 / 16).margin(kExactTol));
  CHECK(d.instances[i0].cls == d.instances[i6].cls);
  CHECK(d.classes.at(d.instances[i0].cls).instances.size() == 2);

  // Closure where defined (rational motions compose to rational ones).
  CHECK(check_fo_algebra(d) == "");
  CHECK(total_area(d) == Approx(44 + 12 * std::sqrt(5.0)).epsilon(1e-9));
}

// The two cap-slanted edges (direction (0,1,2)) have the same right-angle profile as the other
// five 90 degree edges (the cap's normal (1,0,0) is perpendicular to the slanted face's normal
// (0,-2,1)), although no rational rotation carries one direction onto the other: profiles are
// compared by exact Gram data, not through a rational motion.
TEST_CASE("wedge, r = 1/4: slippable classes by profile", "[engine][wedge]") {
  const Decomposition& d = wedge();
  KindSummary P = summary(d, TileKind::Planar), E = summary(d, TileKind::Extrusion);
  CHECK(P.classes == 1);
  CHECK(P.instances == 5);
  CHECK(E.instances == 9);
  CHECK(E.classes == 3);
  CHECK(E.class_sizes == std::vector<int>{1, 1, 7});
}

// boundaries.json (SPEC §4) prints every straight border exactly: its line a u + b v + c + k sqrt(q)
// = 0 in the sheet's chart and the rational conic holding it. On the wedge some offsets are
// irrational: the r-band of the apex edge (direction d = (1,0,0)) on the slanted face z = 2y
// (normal n = (0,-2,1)) is |(X - p).e| < r |e| with e = n x d = (0,1,2), |e|^2 = 5, an offset
// r sqrt 5 = sqrt(5/16). Such a line lies on the rational line pair (a u + b v + c)^2 = q.
TEST_CASE("wedge, r = 1/4: exact straight borders in boundaries.json", "[engine][wedge][boundaries]") {
  Options o = options("1/4");
  o.exact_boundaries = true;
  const Decomposition d = decompose(Scene::load(data_path("wedge.off")), o);
  const auto b = nlohmann::json::parse(boundaries_json(d));
  auto rat = [](const nlohmann::json& x) { return *microtiles::parse_rational(x.get<std::string>()); };
  int straight = 0, irrational = 0;
  for (const auto& piece : b["pieces"])
    for (const auto& loop : piece["loops"])
      for (const auto& arc : loop["arcs"]) {
        std::vector<Rational> conic;
        for (const auto& x : arc["conic"]) conic.push_back(rat(x));
        REQUIRE(conic.size() == 6);
        CHECK_FALSE(std::all_of(conic.begin(), conic.end(), [](const Rational& x) { return sgn(x) == 0; }));
        if (arc["orientation"] != 0) continue;  // a conic arc, printed by CGAL's own coefficients
        ++straight;
        const auto& L = arc["line"];
        const Rational a = rat(L["a"]), bb = rat(L["b"]), c = rat(L["c"]), q = rat(L["sqrt"]);
        const int k = L["sign"];
        CHECK((a == 1 || (sgn(a) == 0 && bb == 1)));  // normalised
        if (k == 0) {
          CHECK(conic == std::vector<Rational>{0, 0, 0, a, bb, c});
        } else {
          CHECK(sgn(q) > 0);
          CHECK(conic == std::vector<Rational>{a * a, bb * bb, 2 * a * bb, 2 * a * c, 2 * bb * c, c * c - q});
          if (!microtiles::exact_sqrt(q)) ++irrational;
        }
        // The 20-digit end points lie on the line (a display check of the printed approximations).
        const double off = c.get_d() + k * std::sqrt(q.get_d());
        for (const char* end : {"source", "target"}) {
          const double u = std::stod(arc[end][0].get<std::string>()), v = std::stod(arc[end][1].get<std::string>());
          CHECK(std::fabs(a.get_d() * u + bb.get_d() * v + off) < 1e-12);
        }
      }
  CHECK(straight > 0);
  CHECK(irrational > 0);
}

// The mirror pair (data/mirror_pair.off), r = 1/4: the "screw" tetracube S1 = cells (0,0,0),
// (1,0,0), (1,1,0), (1,1,1) and its mirror image S2 under x -> 5 - x. Each solid has 18 unit
// squares of surface (36 in all). Its tiles, derived per solid from the octants filled around each
// lattice vertex (features are 1 >= 4r apart, so every r-ball sees at most one vertex):
//  * 12 vertices with one octant: convex corners, tile 3 r^2 (see the top of this file).
//    Proper self-alignments 3 (rotations about the diagonal), 6 with mirrors; achiral.
//  * 2 vertices with an L of three octants, (1,1,0) and (2,1,1): a concave edge ending on an
//    L-shaped face. Tile: quarter discs on the two faces of the concave edge and 3/4 of a disc on
//    the L face, (1/4 + 1/4 + 3/4) pi r^2 = 5 pi / 64. Its only self-map is the mirror through
//    the concave edge: |G| = 1, 2 with reflections; achiral.
//  * 1 vertex, (1,1,1), with four octants in a chain (---, +--, ++-, +++ about it): the "screw
//    vertex". Tile: quarter discs on the two faces y = 1 that have a corner there, half discs on
//    z = 1 and x = 1 (their edges change from convex to concave there): 3/2 pi r^2 = 3 pi / 32.
//    Its signed-permutation self-maps: the half-turn (x,y,z) -> (-z,-y,-x) and, as bare point
//    sets (the surface of a set of octants is the surface of its complement), two proper motions
//    onto the complementary chain. No improper one: chiral. |G| = 4, oriented 2 (the two onto
//    the complement swap inside and outside).
//  * 6 "rims": a face corner whose two edges are one concave and one convex (A's and C's faces at
//    (1,1,0), D's face y = 1 and B's top at (2,1,1), the two faces y = 1 at (1,1,1)). The points
//    of the r x r corner square at distance >= r from the vertex see the quadrant with a concave
//    flange on one edge and a convex one on the other, which recurs at all six: tile
//    r^2 - pi r^2 / 4. Self-maps: the half-turn about the quadrant's diagonal (it swaps the
//    flanges, and inside and outside): |G| = 2, oriented 1. Chiral: the sign of
//    det(outward normal, concave edge, convex edge) is +1 at four rims of S1 (A's face y = 1 and
//    D's at (1,1,1), C's face at (1,1,0), B's top) and -1 at two; S2 has them the other way.
//  * The 5 other vertices have two octants side by side: a straight edge runs through, nothing.
//  * Faces: 10 maximal planar polygons (the two faces y = 1 touch at (1,1,1) only), each one
//    planar instance; edges: V - E + F = 2 with the 15 vertices above gives 23, each one
//    extrusion instance (the vertical line x = y = 1 and the line y = z = 1 are two edges each,
//    concave on one side of (1,1,1), convex on the other; their two strips touch at one point of
//    the circle around (1,1,1) and are apart, SPEC §1). Per solid 21 discrete + 10 + 23 = 54.
// Classes, with the mirror maps admitted or not:
//  default      8: corners, L-corners, screw x2 (chiral), rims x2 (chiral), planar, extrusion
//                  (a convex and a concave 90 degree edge are congruent by a half-turn);
//  oriented     9: the extrusion class splits, concave edges (2 per solid) apart;
//  reflections  6: the chiral pairs merge (screw vertices, rims);
//  both         7: merged as with reflections, the concave edges apart as when oriented.
// F_o = instances of the class x |G|: corners 24 x 3 (x 6 with mirrors), L-corners 4 x 1 (x 2),
// screw 1 x 4 (oriented x 2; with mirrors 2 x 4, both 2 x 2), rims 6 x 2 (oriented 6 x 1; with
// mirrors 12 x 2, both 12 x 1).
TEST_CASE("mirror pair, r = 1/4: classes in the four conventions", "[engine][mirror][conventions]") {
  const Scene s = Scene::load(data_path("mirror_pair.off"));
  struct Expected {
    bool oriented, reflections;
    int classes, extrusion_classes, convex_edges;
    std::vector<int> discrete_class_sizes;
    std::vector<std::size_t> fo;  // per discrete instance, sorted
  };
  auto fo_of = [](std::initializer_list<std::pair<int, int>> parts) {  // (instances, |F_o|)
    std::vector<std::size_t> fo;
    for (auto [n, size] : parts) fo.insert(fo.end(), n, size);
    std::sort(fo.begin(), fo.end());
    return fo;
  };
  const std::vector<Expected> cases = {
      {false, false, 8, 1, 46, {1, 1, 4, 6, 6, 24}, fo_of({{24, 72}, {4, 4}, {2, 4}, {12, 12}})},
      {true, false, 9, 2, 42, {1, 1, 4, 6, 6, 24}, fo_of({{24, 72}, {4, 4}, {2, 2}, {12, 6}})},
      {false, true, 6, 1, 46, {2, 4, 12, 24}, fo_of({{24, 144}, {4, 8}, {2, 8}, {12, 24}})},
      {true, true, 7, 2, 42, {2, 4, 12, 24}, fo_of({{24, 144}, {4, 8}, {2, 4}, {12, 12}})},
  };
  for (const Expected& e : cases) {
    DYNAMIC_SECTION("oriented " << e.oriented << ", reflections " << e.reflections) {
      Options o = options("1/4", e.oriented);
      o.reflections = e.reflections;
      const Decomposition d = decompose(s, o);
      CHECK(d.complete);
      CHECK(d.classes.size() == static_cast<std::size_t>(e.classes));
      CHECK(d.instances.size() == 108);
      CHECK(total_area(d) == Approx(36).epsilon(1e-12));
      const KindSummary P = summary(d, TileKind::Planar), E = summary(d, TileKind::Extrusion),
                        D = summary(d, TileKind::Discrete);
      CHECK(P.classes == 1);
      CHECK(P.instances == 20);
      CHECK(E.classes == e.extrusion_classes);
      CHECK(E.instances == 46);
      if (e.oriented) CHECK(E.class_sizes == std::vector<int>{4, e.convex_edges});
      CHECK(D.instances == 42);
      CHECK(D.class_sizes == e.discrete_class_sizes);
      CHECK(D.fo_sizes == e.fo);
      const double r2 = 1.0 / 16;
      CHECK(compare_areas(D.areas, join({times(exact(3 * r2), 24), times(arc(5 * kPi / 64), 4),
                                         times(arc(3 * kPi / 32), 2), times(arc(r2 - kPi * r2 / 4), 12)})) == "");
    }
  }
}
