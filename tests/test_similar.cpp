// r-similarity (issue 5 part 1), adjacency and assembly rules (part 2), groups in the decompose
// output (part 4). Every expectation is derived by hand in the comments; r = 1/4 throughout.
//
// Tiles used below (derivations in tests/test_engine.cpp):
// * Box [0,a]x[0,b]x[0,c], all sides > 2r: on a face with local coordinates (u, v) >= 0 from a
//   corner, a point is planar iff u >= r and v >= r (no edge within r), extrusion along the edge
//   v = 0 iff v < r <= u (the edge u = 0, not parallel to it, is then >= r away, and so is the
//   corner, the end of the feature line), discrete iff u < r and v < r. So a corner tile is three
//   r x r squares (area 3r^2 = 3/16), an edge tile is two strips r x (L - 2r), a face tile is the
//   face shrunk by r. Classes: one corner class (F_o: the 3 * 8 = 24 alignments of its octant),
//   one extrusion class (plain 90° edge), one planar class.
// * L-prism (data/l_prism.off: footprint (0,0),(3,0),(3,1),(1,1),(1,3),(0,3), z in [0,2]) in the
//   default convention: 10 convex corners (the box's class), 18 edges (one class: the concave
//   vertical edge at (1,1) is congruent to a convex one as a bare point set), 8 planar faces, and
//   at each end of the concave edge (z = 0 and z = 2): the "L-corner" core (points within r of the
//   reflex vertex: 3/4 of a disc on the top face and a quarter disc on each of the two walls, area
//   (3/4 + 2/4) pi r^2 = 5 pi r^2 / 4, F_o = {id, H} with H the half-turn (x,y,z) -> (y,x,2-z)),
//   and on each wall the rest of the r x r square at the vertex ("wing", area r^2 (1 - pi/4)),
//   whose F_o = {id, g, H, Hg} (g the half-turn about the wall's diagonal through the vertex,
//   swapping the top face and the other wall). H maps the x = 1 wing at the top onto the y = 1
//   wing at the bottom; the mirror x <-> y (improper) relates the two, so the four wings form two
//   chiral classes of 2 instances. L-prism classes that the box lacks: core, wing 1, wing 2.
//   Under --oriented the wings' extra motion g flips the outward normal of the top face onto the
//   inside of the wall, so F_o(wing) = {id, H} = F_o(core): core and wings join into one tile
//   (area 5 pi r^2/4 + 2 r^2 (1 - pi/4) = r^2 (3 pi/4 + 2)), and the concave edge becomes an
//   extrusion class of its own (one instance: strips r x (2 - 2r) on two walls, area 3/4).
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "microtiles/decompose.hpp"
#include "microtiles/export.hpp"
#include "microtiles/queries.hpp"
#include "microtiles/similar.hpp"
#include "cli_run.hpp"
#include "scenes.hpp"

namespace fs = std::filesystem;
using namespace scenes;
using microtiles::AssemblyRule;
using microtiles::AssemblyRules;
using microtiles::InputError;
using microtiles::MissingClass;
using microtiles::Similarity;
using microtiles::TileAdjacency;

namespace {

constexpr double kR = 0.25;
const double kPiD = std::acos(-1.0);

Options quarter(bool oriented = false) {
  Options o;
  o.r2 = Q(1, 16);
  o.r_text = "1/4";
  o.oriented = oriented;
  return o;
}

Scene box_scene() { return Scene::load(data_path("box_2x3x5.off")); }

const Decomposition& box() {
  static const Decomposition d = microtiles::decompose(box_scene(), quarter());
  return d;
}

// Box 2x3x5 vs the L-prism, both conventions (each computed once).
const Similarity& box_vs_l(bool oriented) {
  static const Similarity u = microtiles::r_similarity(box_scene(), Scene::load(data_path("l_prism.off")), quarter(false));
  static const Similarity o = microtiles::r_similarity(box_scene(), Scene::load(data_path("l_prism.off")), quarter(true));
  return oriented ? o : u;
}

std::vector<double> sorted_areas(const std::vector<MissingClass>& v) {
  std::vector<double> a;
  for (const MissingClass& m : v)
    for (int i : m.instances) a.push_back(m.area / m.instances.size());
  std::sort(a.begin(), a.end());
  return a;
}

// The prism over a polygon that is star-shaped from its first vertex (fan triangulation of the
// caps, one quad per wall), z in [0, h]; the polygon counter-clockwise seen from +z.
Mesh prism_mesh(const std::vector<std::pair<long, long>>& poly, long h) {
  Mesh m;
  auto P = [&](size_t i, long z) { return Vec3(Q(poly[i].first), Q(poly[i].second), Q(z)); };
  const size_t n = poly.size();
  for (size_t i = 1; i + 1 < n; ++i) {
    m.tri(P(0, h), P(i, h), P(i + 1, h));  // top, normal +z
    m.tri(P(0, 0), P(i + 1, 0), P(i, 0));  // bottom, normal -z
  }
  for (size_t i = 0; i < n; ++i) {
    const size_t j = (i + 1) % n;
    m.tri(P(i, 0), P(j, 0), P(j, h));
    m.tri(P(i, 0), P(j, h), P(i, h));
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// similar

// A box and the same box moved by T: every neighbourhood of B is a moved copy of one of A's, so
// the joint decomposition has A's three classes, each with instances on both sides, and nothing
// is missing either way.
void check_box_and_moved_box(const RigidMotion& T) {
  const Mesh m = box_mesh(2, 3, 5);
  const Scene A = to_scene(m), B = to_scene(transformed(m, T));
  const Similarity s = microtiles::r_similarity(A, B, quarter());
  CHECK(s.b_in_a);
  CHECK(s.a_in_b);
  CHECK(s.missing_in_a.empty());
  CHECK(s.missing_in_b.empty());
  // The separating translation: gap = 2 max(1, r^2) + 1 = 3 > 2r, exact.
  CHECK(s.gap == 3);
  REQUIRE(s.joint.classes.size() == 3);
  // Each box contributes 26 instances (8 corners, 12 edges, 6 faces) and every class has both sides.
  CHECK(std::count(s.side.begin(), s.side.end(), 0) == 26);
  CHECK(std::count(s.side.begin(), s.side.end(), 1) == 26);
  for (const auto& c : s.joint.classes) {
    std::set<int> sides;
    for (int i : c.instances) sides.insert(s.side[i]);
    CHECK(sides.size() == 2);
  }
  // A corner's F_o in the joint scene: its octant onto each of the 16 corner octants, 3 ways each.
  for (const auto& i : s.joint.instances)
    if (i.kind == TileKind::Discrete) CHECK(i.motions.size() == 48);
}

}  // namespace

TEST_CASE("similar: a box and the same box turned and moved by a rational motion: similar both ways", "[similar]") {
  // A quarter turn about z and the translation (1/3, -2/7, 5/2).
  check_box_and_moved_box(make_motion({Q(0), Q(-1), Q(0), Q(1), Q(0), Q(0), Q(0), Q(0), Q(1)}, Vec3(Q(1, 3), Q(-2, 7), Q(5, 2))));
}

// The rotation with cos 3/5, sin 4/5 about z: the same statement. Hidden (about 30 s in Release:
// the engine's regions stage is slow for faces that are not axis-aligned, 20 s for this box alone).
TEST_CASE("similar: a box and the box turned by (3/5, 4/5) and moved: similar both ways", "[.][slow][similar]") {
  check_box_and_moved_box(rot_z_345(Vec3(Q(1, 3), Q(-2, 7), Q(5, 2))));
}

TEST_CASE("similar: the box is r-similar to the L-prism, not the other way round", "[similar][lprism]") {
  const double r2 = kR * kR;
  SECTION("default convention: the L-corner core and the two chiral wing classes are missing in the box") {
    const Similarity& s = box_vs_l(false);
    CHECK(s.a_in_b);   // box ≼ L: corners, edges and faces all occur in the L-prism
    CHECK(!s.b_in_a);  // L ⋠ box
    CHECK(s.missing_in_b.empty());
    REQUIRE(s.missing_in_a.size() == 3);
    for (const MissingClass& m : s.missing_in_a) {
      CHECK(m.kind == TileKind::Discrete);
      CHECK(m.instances.size() == 2);  // one at each end of the concave edge
      for (int i : m.instances) CHECK(s.side[i] == 1);
    }
    const std::vector<double> a = sorted_areas(s.missing_in_a);
    REQUIRE(a.size() == 6);
    for (int k = 0; k < 4; ++k) CHECK(a[k] == Approx(r2 * (1 - kPiD / 4)).margin(kArcTol));
    for (int k = 4; k < 6; ++k) CHECK(a[k] == Approx(5 * kPiD * r2 / 4).margin(kArcTol));
    // The joint scene has the box's 3 classes plus these 3 (the concave edge is the box's edge class).
    CHECK(s.joint.classes.size() == 6);
  }
  SECTION("oriented: core and wings are one tile; the concave edge is a class of its own") {
    const Similarity& s = box_vs_l(true);
    CHECK(s.a_in_b);
    CHECK(!s.b_in_a);
    CHECK(s.missing_in_b.empty());
    REQUIRE(s.missing_in_a.size() == 2);
    std::map<TileKind, const MissingClass*> by_kind;
    for (const MissingClass& m : s.missing_in_a) by_kind[m.kind] = &m;
    REQUIRE(by_kind.count(TileKind::Discrete));
    REQUIRE(by_kind.count(TileKind::Extrusion));
    CHECK(by_kind[TileKind::Discrete]->instances.size() == 2);
    CHECK(by_kind[TileKind::Discrete]->area == Approx(2 * r2 * (3 * kPiD / 4 + 2)).margin(kArcTol));
    CHECK(by_kind[TileKind::Extrusion]->instances.size() == 1);
    CHECK(by_kind[TileKind::Extrusion]->area == Approx(0.75).epsilon(1e-9));
    CHECK(s.joint.classes.size() == 5);
  }
}

TEST_CASE("similar: three unit-cube sculptures, the first with a feature the others lack (Fig. 6)", "[similar]") {
  // S1: three unit cubes in an L (footprint (0,0),(2,0),(2,1),(1,1),(1,2),(0,2), height 1);
  // S2: two cubes stacked (1x1x2); S3: three in a row (3x1x1). All features of S1 are >= 1 = 4r
  // apart, so S1 has the L-prism's tiles (see the top): convex corners, edges, faces and, at both
  // ends of its concave edge, the core and the two chiral wings. S2 and S3 are boxes: corners,
  // edges, faces only. Decomposing A = S1 and B = S2 ∪ S3 jointly, the classes found only in S1
  // are exactly its concave corner's: the core (2 instances of area 5 pi r^2/4) and the two wing
  // classes (2 instances each, area r^2 (1 - pi/4)); B ≼ A holds.
  const Scene S1 = to_scene(prism_mesh({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}, 1));
  const Scene S23 = to_scene(merged({box_mesh(1, 1, 2), box_mesh(3, 1, 1, QuadSplit::Diagonal, 4, Vec3(Q(3), Q(0), Q(0)))}));
  const Similarity s = microtiles::r_similarity(S1, S23, quarter());
  CHECK(s.b_in_a);
  CHECK(!s.a_in_b);
  CHECK(s.missing_in_a.empty());
  REQUIRE(s.missing_in_b.size() == 3);
  for (const MissingClass& m : s.missing_in_b) {
    CHECK(m.kind == TileKind::Discrete);
    CHECK(m.instances.size() == 2);
    for (int i : m.instances) CHECK(s.side[i] == 0);
  }
  const std::vector<double> a = sorted_areas(s.missing_in_b);
  REQUIRE(a.size() == 6);
  for (int k = 0; k < 4; ++k) CHECK(a[k] == Approx(kR * kR * (1 - kPiD / 4)).margin(kArcTol));
  for (int k = 4; k < 6; ++k) CHECK(a[k] == Approx(5 * kPiD * kR * kR / 4).margin(kArcTol));
  // Sides: S1 has 10 + 2 + 4 discrete, 18 extrusion, 8 planar = 42 instances; S2 and S3 26 each.
  CHECK(std::count(s.side.begin(), s.side.end(), 0) == 42);
  CHECK(std::count(s.side.begin(), s.side.end(), 1) == 52);
}

// ---------------------------------------------------------------------------------------------
// adjacency and rules

TEST_CASE("adjacency of the 2x3x5 box: 24 corner-edge and 24 face-edge borders, nothing else", "[rules]") {
  // From the tile shapes at the top: a corner's r x r square on a face borders the two edge strips
  // of that face along segments of length r (the strips start at distance r from the corner), so
  // each corner borders its 3 edges, each along 2 segments: length 2r = 1/2; 8 * 3 = 24 pairs. A
  // face's shrunk rectangle borders each of its 4 edge strips along L - 2r: each edge borders
  // its 2 faces, 12 * 2 = 24 pairs, lengths 2 - 1/2, 3 - 1/2, 5 - 1/2 for 8 pairs each. The face
  // rectangle meets a corner square only at the point (r, r) and two edge strips of a face meet
  // only there too: no other pairs (a positive-length test, so these points do not count).
  const Decomposition& d = box();
  REQUIRE(d.adjacency.size() == 48);
  std::map<std::pair<TileKind, TileKind>, int> kinds;
  std::map<long, int> face_edge_lengths;  // length * 4, rounded
  for (const TileAdjacency& a : d.adjacency) {
    TileKind x = d.instances[a.a].kind, y = d.instances[a.b].kind;
    if (x > y) std::swap(x, y);
    ++kinds[{x, y}];
    if (x == TileKind::Discrete || y == TileKind::Discrete) {
      CHECK(a.length == Approx(0.5).epsilon(1e-9));
      CHECK(a.polylines.size() == 2);
      // Docking images: recorded for all 24 motions of the corner's F_o, none unknown.
      CHECK(a.images.size() == 24);
      CHECK(std::count(a.images.begin(), a.images.end(), -1) == 0);
    } else {
      ++face_edge_lengths[std::lround(a.length * 4)];
      CHECK(a.images.empty());
    }
  }
  CHECK(kinds[{TileKind::Planar, TileKind::Extrusion}] == 24);
  CHECK(kinds[{TileKind::Extrusion, TileKind::Discrete}] == 24);
  CHECK(kinds.size() == 2);
  CHECK(face_edge_lengths == std::map<long, int>{{6, 8}, {10, 8}, {18, 8}});
}

TEST_CASE("rules of the 2x3x5 box: corner-edge (24) and face-edge (24), faces do not touch corners", "[rules]") {
  // Corner-edge: a corner τ's G_τ (the 3 turns about its diagonal) permutes its 3 edge borders
  // cyclically and F_o(τ) reaches every corner, so all 24 occurrences are one rule. (The 3 edges at
  // a corner have lengths 2, 3, 5, but they are one extrusion class and the turn maps the docking
  // site near the corner onto the other's.) Face-edge: both slippable, one rule for the class
  // pair, 24 occurrences. Planar-discrete: no rule (they meet at points only). Neither slippable
  // class borders itself.
  const Decomposition& d = box();
  const AssemblyRules ar = microtiles::assembly_rules(d);
  REQUIRE(ar.rules.size() == 2);
  CHECK(ar.unmatched == 0);
  CHECK(ar.same_class_discrete == 0);
  std::map<std::pair<TileKind, TileKind>, const AssemblyRule*> by;
  for (const AssemblyRule& r : ar.rules) {
    TileKind x = r.kind_a, y = r.kind_b;
    if (x > y) std::swap(x, y);
    by[{x, y}] = &r;
  }
  REQUIRE(by.count({TileKind::Extrusion, TileKind::Discrete}));
  REQUIRE(by.count({TileKind::Planar, TileKind::Extrusion}));
  CHECK(by[{TileKind::Extrusion, TileKind::Discrete}]->occurrences.size() == 24);
  CHECK(by[{TileKind::Extrusion, TileKind::Discrete}]->up_to_motions);
  CHECK(by[{TileKind::Planar, TileKind::Extrusion}]->occurrences.size() == 24);
  CHECK(!by[{TileKind::Planar, TileKind::Extrusion}]->up_to_motions);
  REQUIRE(ar.slippable.size() == 2);
  for (const auto& sb : ar.slippable) {
    CHECK(!sb.borders_itself);
    if (sb.kind == TileKind::Planar) CHECK(sb.bordering_classes.size() == 1);      // the edges only
    if (sb.kind == TileKind::Extrusion) CHECK(sb.bordering_classes.size() == 2);   // corners and faces
  }
}

TEST_CASE("rules of the L-prism (joint with the box): chirality splits the core-edge docking sites", "[rules][lprism]") {
  // The joint decomposition box ∪ L-prism (default convention), L-prism tiles as at the top.
  // Occurrences by hand:
  //  * convex corner - edge: 3 per corner, 8 box + 10 L corners: 54, one rule (as for the box);
  //  * face - edge: 2 per edge, 12 box + 18 L edges: 60, one class-pair rule;
  //  * core - face: the 3/4 disc's arc in the quadrant x < 1, y < 1 of the top (bottom) face
  //    borders the face tile (points there outside the disc see nothing but the face): 2
  //    occurrences, one rule (H maps the top pair onto the bottom pair);
  //  * core - edge: the disc's arcs in the other two quadrants border the strips of the top edges
  //    x = 1 (y > 1) and y = 1 (x > 1); F_o(core) = {id, H} and H maps the x = 1 top site onto the
  //    y = 1 bottom site: two rules of 2 occurrences (they are mirror images; no proper motion
  //    relates them);
  //  * core - wing: the quarter disc on a wall borders that wall's wing along its arc: per wing
  //    class 2 occurrences, one rule each;
  //  * wing - edge: a wing {b < r, c < r, b^2 + c^2 >= r^2} on the wall borders the concave
  //    vertical strip (c = r) and the top-edge strip (b = r); g ∈ G(wing) swaps the two sites, H
  //    maps to the other wing of the class: per wing class one rule of 4 occurrences.
  // Total 9 rules, 54 + 60 + 2 + 4 + 4 + 8 = 132 occurrences = all adjacencies (none within a class).
  const Decomposition& d = box_vs_l(false).joint;
  const AssemblyRules ar = microtiles::assembly_rules(d);
  CHECK(ar.unmatched == 0);
  CHECK(d.adjacency.size() == 132);
  std::multiset<std::string> got;
  auto label = [&](int cls) {
    const auto& c = d.classes[cls];
    if (c.kind != TileKind::Discrete) return std::string(microtiles::to_string(c.kind));
    if (c.instances.size() == 18) return std::string("corner");
    const double area = d.instances[c.instances[0]].area;
    return std::string(area > 0.1 ? "core" : "wing");
  };
  for (const AssemblyRule& r : ar.rules) {
    std::string x = label(r.class_a), y = label(r.class_b);
    if (x > y) std::swap(x, y);
    got.insert(x + "-" + y + ":" + std::to_string(r.occurrences.size()));
  }
  const std::multiset<std::string> want = {"corner-extrusion:54", "extrusion-planar:60", "core-planar:2",
                                           "core-extrusion:2",   "core-extrusion:2",    "core-wing:2",
                                           "core-wing:2",        "extrusion-wing:4",    "extrusion-wing:4"};
  CHECK(got == want);
}

TEST_CASE("adjacency and groups survive decomposition.json, rules need the adjacency", "[rules]") {
  const Decomposition& d = box();
  const fs::path dir = cli_test::temp_dir() / "similar_roundtrip";
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "decomposition.json");
    microtiles::write_json(d, f);
  }
  const Decomposition r = microtiles::read_decomposition(dir.string());
  REQUIRE(r.adjacency.size() == d.adjacency.size());
  for (size_t e = 0; e < d.adjacency.size(); ++e) {
    CHECK(r.adjacency[e].a == d.adjacency[e].a);
    CHECK(r.adjacency[e].b == d.adjacency[e].b);
    CHECK(r.adjacency[e].images == d.adjacency[e].images);
    CHECK(r.adjacency[e].length == Approx(d.adjacency[e].length));
  }
  CHECK(microtiles::assembly_rules(r).rules.size() == 2);
  // The class's group in the file: |G_tau| = 3, n = 8, order 3^8 * 8! = 264539520.
  const auto j = nlohmann::json::parse(cli_test::slurp(dir / "decomposition.json"));
  bool found = false;
  for (const auto& c : j["classes"])
    if (c["kind"] == "discrete") {
      found = true;
      CHECK(c["group"]["self_order"] == 3);
      CHECK(c["group"]["n"] == 8);
      CHECK(c["group"]["order"] == "264539520");
    } else {
      CHECK(!c.contains("group"));
    }
  CHECK(found);
  // Without "adjacency" (a file written before it), rules refuse with an InputError.
  auto j2 = j;
  j2.erase("adjacency");
  {
    std::ofstream f(dir / "decomposition.json");
    f << j2.dump();
  }
  const Decomposition old = microtiles::read_decomposition(dir.string());
  CHECK(!old.adjacency_known);
  CHECK_THROWS_AS(microtiles::assembly_rules(old), InputError);
}

// ---------------------------------------------------------------------------------------------
// CLI

TEST_CASE("CLI similar and rules", "[similar][rules][cli]") {
  using namespace cli_test;
  const fs::path sim = temp_dir() / "sim_box_box";
  const auto r = run({"similar", data_path("box_2x3x5.off"), data_path("box_2x3x5.off"), "--r", "1/4", "-o", sim.string()});
  REQUIRE(r.code == 0);
  CHECK(r.out.find("B r-similar to A (B <= A): yes") != std::string::npos);
  CHECK(r.out.find("A r-similar to B (A <= B): yes") != std::string::npos);
  CHECK(r.out.find("(r+eps)") != std::string::npos);
  CHECK(r.out.find("exact translation") != std::string::npos);
  for (const char* f : {"similarity.json", "decomposition.json", "tiles.ply", "similar.png"}) CHECK(fs::exists(sim / f));
  const auto j = nlohmann::json::parse(slurp(sim / "similarity.json"));
  CHECK(j["B_similar_to_A"] == true);
  CHECK(j["A_similar_to_B"] == true);
  CHECK(j["missing_in_A"].empty());
  CHECK(j["offset"] == nlohmann::json::array({"5", "0", "0"}));  // A's max x 2, gap 3, B's min x 0

  const fs::path dec = temp_dir() / "rules_box";
  REQUIRE(run({"decompose", data_path("box_2x3x5.off"), "--r", "1/4", "-o", dec.string(), "--exact-boundaries"}).code == 0);
  const auto rr = run({"rules", dec.string()});
  REQUIRE(rr.code == 0);
  CHECK(rr.out.find("assembly rules: 2") != std::string::npos);
  const auto rj = nlohmann::json::parse(slurp(dec / "rules.json"));
  REQUIRE(rj["rules"].size() == 2);
  for (const auto& rule : rj["rules"]) {
    CHECK(rule["count"] == 24);
    CHECK(rule["border"].contains("exact"));  // --exact-boundaries: exact pieces of the border
    CHECK(!rule["border"]["polylines"].empty());
  }
  // Errors: one line on stderr, exit 2.
  const auto e1 = run({"similar", data_path("box_2x3x5.off"), (temp_dir() / "missing.off").string(), "--r", "1/4"});
  CHECK(e1.code == 2);
  CHECK(e1.err.rfind("error: ", 0) == 0);
  const auto e2 = run({"rules", (temp_dir() / "no_such_dir").string()});
  CHECK(e2.code == 2);
  CHECK(e2.err.rfind("error: ", 0) == 0);
  CHECK(std::count(e2.err.begin(), e2.err.end(), '\n') == 1);
}
