// Partial-symmetry queries and permutation groups (issue 5 parts 3-4, paper Sec. 3), and reading
// decomposition.json back. Every expectation is derived by hand in the comments.
//
// Box B = [0,2] x [0,3] x [0,5] at r = 1/4 (see tests/test_engine.cpp for the derivation of its
// decomposition): 8 corner instances, one discrete class; each corner tile is three r x r squares
// at an octant corner c, and its F_o consists of the 3 * 8 = 24 proper alignments of its octant onto
// the 8 octants (3 onto each: the octant's own symmetry group is the 3 rotations about its
// diagonal, the even permutations of its edges).
//
// Query of all 8 corners: a motion in every F_o maps every corner octant onto a corner octant, so
// it maps the corner set onto itself, hence the box (the hull of its corners) onto itself;
// conversely each proper symmetry of B is in every F_o. B's sides 2, 3, 5 are pairwise different,
// so its proper symmetry group is D2: the identity and the half-turns about the three axes
// through the centre c = (1, 3/2, 5/2): x -> R (x - c) + c, i.e. t = c - R c:
//   about x: R = diag(1, -1, -1), t = (0, 3, 5)
//   about y: R = diag(-1, 1, -1), t = (2, 0, 5)
//   about z: R = diag(-1, -1, 1), t = (2, 3, 0)
// Query of one corner: the intersection of one set is that set, its whole F_o (24 motions), and
// each of the 8 corners is hit exactly 3 times (3 alignments per target octant).
//
// Groups of B: the corner class has n = 8. G_τ = the motions of F_o(τ) mapping τ onto itself =
// the alignments of τ's octant onto itself = the identity and the two 120° turns about the
// corner's diagonal (they permute the three r x r squares cyclically): |G_τ| = 3; check
// |F_o(τ)| = n |G_τ| = 24 (orbit-stabiliser). The swap group is G_τ ≀ S_8 (src/analysis/queries.cpp):
// order 3^8 * 8! = 6561 * 40320 = 264539520.
//
// Cube C = [0,1]^3 at r = 1/4 (side 1 > 2r, so each r-ball sees at most one corner, and the same
// analysis applies): 8 corner instances with |F_o| = 24. C's proper symmetry group (the rotation
// group of the cube, order 24) maps each octant onto an octant; |F_o(τ)| = 24 = |Rot(C)| and
// Rot(C) ⊆ F_o(τ), so F_o(τ) = Rot(C) for every corner: the query of all 8 corners gives all 24.
// Groups: n = 8, |G_τ| = 3 (same corner geometry), order 3^8 * 8! = 264539520.
#include <catch2/catch.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "microtiles/decompose.hpp"
#include "microtiles/export.hpp"
#include "microtiles/queries.hpp"
#include "cli_run.hpp"
#include "scenes.hpp"

namespace fs = std::filesystem;
using namespace scenes;
using microtiles::ClassGroup;
using microtiles::InputError;
using microtiles::QueryResult;

namespace {

using namespace cli_test;

Options quarter() {
  Options o;
  o.r2 = Q(1, 16);
  o.r_text = "1/4";
  return o;
}

const Decomposition& box() {
  static const Decomposition d =
      microtiles::decompose(Scene::load(std::string(MICROTILES_DATA) + "/box_2x3x5.off"), quarter());
  return d;
}

const Decomposition& cube() {
  static const Decomposition d = microtiles::decompose(to_scene(box_mesh(1, 1, 1)), quarter());
  return d;
}

std::vector<int> discrete_ids(const Decomposition& d) {
  std::vector<int> v;
  for (const auto& i : d.instances)
    if (i.kind == TileKind::Discrete) v.push_back(i.id);
  return v;
}

int first_of_kind(const Decomposition& d, TileKind k) {
  for (const auto& i : d.instances)
    if (i.kind == k) return i.id;
  return -1;
}

// Centre of the bounding box of an instance's pieces (display geometry, doubles).
std::array<double, 3> centre(const TileInstance& inst) {
  std::array<double, 3> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& p : inst.pieces)
    for (const auto& loop : p.loops)
      for (const auto& x : loop)
        for (int k = 0; k < 3; ++k) {
          lo[k] = std::min(lo[k], x[k]);
          hi[k] = std::max(hi[k], x[k]);
        }
  return {(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
}

std::array<double, 3> apply_d(const RigidMotion& m, const std::array<double, 3>& p) {
  std::array<double, 3> q{};
  for (int r = 0; r < 3; ++r)
    q[r] = m.R[3 * r].get_d() * p[0] + m.R[3 * r + 1].get_d() * p[1] + m.R[3 * r + 2].get_d() * p[2] + m.t[r].get_d();
  return q;
}

// The recorded image of instance `from` under motion m is where m sends its geometry.
void check_image_geometry(const Decomposition& d, int from, int m, int to) {
  REQUIRE(to >= 0);
  const auto a = apply_d(d.motions[m], centre(d.instances[from])), b = centre(d.instances[to]);
  for (int k = 0; k < 3; ++k) CHECK(a[k] == Approx(b[k]).margin(1e-6));
}

std::set<RigidMotion> motions_of(const Decomposition& d, const std::vector<int>& ids) {
  std::set<RigidMotion> s;
  for (int m : ids) s.insert(d.motions.at(m));
  return s;
}

std::vector<Vec3> box_corners(const Rational& a, const Rational& b, const Rational& c) {
  std::vector<Vec3> v;
  for (int i = 0; i < 8; ++i) v.emplace_back(i & 1 ? a : Rational(0), i & 2 ? b : Rational(0), i & 4 ? c : Rational(0));
  return v;
}

// The 24 proper rotations of the cube [0,1]^3: signed permutation matrices of det +1 about the
// centre (1/2, 1/2, 1/2).
std::set<RigidMotion> cube_rotations() {
  std::set<RigidMotion> s;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  const Vec3 c(Q(1, 2), Q(1, 2), Q(1, 2));
  for (const auto& p : perms)
    for (int signs = 0; signs < 8; ++signs) {
      RigidMotion m;
      for (int k = 0; k < 9; ++k) m.R[k] = 0;
      for (int r = 0; r < 3; ++r) m.R[3 * r + p[r]] = (signs >> r) & 1 ? -1 : 1;
      if (m.det() != 1) continue;
      m.t = c - m.rotate(c);
      s.insert(m);
    }
  return s;
}

void check_corner_group(const Decomposition& d, const ClassGroup& g) {
  // n = 8, |G_τ| = 3, |F_o(τ)| = n |G_τ| = 24, order 3^8 * 8! = 264539520 (derived at the top).
  CHECK(g.n == 8);
  CHECK(g.instances.size() == 8);
  CHECK(g.unknown_images == 0);
  CHECK(g.consistent);
  CHECK(g.inconsistency == "");
  REQUIRE(g.self_motions.size() == 3);
  CHECK(d.instances[g.representative].motions.size() == std::size_t(g.n) * g.self_motions.size());
  CHECK(g.order == "264539520");
  // G_τ: the identity and two turns of order 3 that fix the corner point of τ (the octant's
  // apex) — for a corner tile at c with bbox centre c ± r/2 on each axis, the turn about the
  // diagonal fixes both, so it fixes the bbox centre.
  CHECK(g.self_motions[0] == 0);
  const auto ctr = centre(d.instances[g.representative]);
  for (int m : g.self_motions) {
    const RigidMotion& T = d.motions[m];
    CHECK((T * T * T).is_identity());
    CHECK(T.det() == 1);
    const auto p = apply_d(T, ctr);
    for (int k = 0; k < 3; ++k) CHECK(p[k] == Approx(ctr[k]).margin(1e-9));
  }
  // C3 is generated by one element.
  CHECK(g.self_generators.size() == 1);

  // Generators: a transposition (τ0 τ1), an 8-cycle, one G_τ generator; every generator's tile
  // motions are in the tile's F_o and send it where the permutation says (images).
  REQUIRE(g.generators.size() == 3);
  REQUIRE(g.generator_motions.size() == 3);
  CHECK(g.generator_kinds == std::vector<std::string>{"transposition", "cycle", "self"});
  std::map<int, int> pos;
  for (int i = 0; i < g.n; ++i) pos[g.instances[i]] = i;
  for (size_t k = 0; k < g.generators.size(); ++k) {
    std::vector<int> sorted = g.generators[k];
    std::sort(sorted.begin(), sorted.end());
    CHECK(sorted == g.instances);  // a permutation of the class
    for (int i = 0; i < g.n; ++i) {
      const TileInstance& t = d.instances[g.instances[i]];
      const int m = g.generator_motions[k][i];
      REQUIRE(m >= 0);
      auto it = std::lower_bound(t.motions.begin(), t.motions.end(), m);
      REQUIRE((it != t.motions.end() && *it == m));
      CHECK(t.images[it - t.motions.begin()] == g.generators[k][i]);
    }
  }
  int moved = 0;
  for (int i = 0; i < g.n; ++i) moved += g.generators[0][i] != g.instances[i];
  CHECK(moved == 2);
  CHECK(g.generators[0][0] == g.instances[1]);
  CHECK(g.generators[0][1] == g.instances[0]);
  // The transposition applies f on τ0 and f⁻¹ on τ1.
  CHECK(d.motions[g.generator_motions[0][1]] == d.motions[g.generator_motions[0][0]].inverse());
  // The cycle has one orbit of length 8.
  int len = 0, x = 0;
  do {
    x = pos.at(g.generators[1][x]);
    ++len;
  } while (x != 0 && len <= 8);
  CHECK(len == 8);

  // The generators act on the 24 motions f of F_o(τ0) (f maps τ0 onto τ_i; the generator's motion
  // m_i on τ_i gives m_i f, again in F_o(τ0) by the groupoid property). The wreath product acts
  // transitively on these 24 "flags" (it moves any tile anywhere, with any self-symmetry): check
  // the generated action is well defined and transitive.
  const TileInstance& tau = d.instances[g.representative];
  std::map<RigidMotion, int> flag;
  for (size_t k = 0; k < tau.motions.size(); ++k) flag.emplace(d.motions[tau.motions[k]], int(k));
  std::vector<std::vector<int>> acts;
  for (size_t k = 0; k < g.generators.size(); ++k) {
    std::vector<int> a(tau.motions.size());
    for (size_t f = 0; f < tau.motions.size(); ++f) {
      const int tile = pos.at(tau.images[f]);
      auto it = flag.find(d.motions[g.generator_motions[k][tile]] * d.motions[tau.motions[f]]);
      REQUIRE(it != flag.end());
      a[f] = it->second;
    }
    acts.push_back(a);
  }
  std::set<int> orbit{0};
  std::vector<int> todo{0};
  while (!todo.empty()) {
    int f = todo.back();
    todo.pop_back();
    for (const auto& a : acts)
      if (orbit.insert(a[f]).second) todo.push_back(a[f]);
  }
  CHECK(orbit.size() == 24);
}

fs::path write_box_dir() {
  static fs::path dir = [] {
    fs::path p = temp_dir() / "box";
    fs::create_directories(p);
    std::ofstream js(p / "decomposition.json");
    microtiles::write_json(box(), js);
    return p;
  }();
  return dir;
}

void check_error(const std::vector<std::string>& args) {
  Run r = run(args);
  INFO("stderr: " << r.err);
  CHECK(r.code == 2);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.err.rfind("error:", 0) == 0);
}

std::string join(const std::vector<int>& v) {
  std::string s;
  for (int x : v) s += (s.empty() ? "" : ",") + std::to_string(x);
  return s;
}

}  // namespace

TEST_CASE("query: all corners of the 2x3x5 box give its 4 global rotations", "[queries]") {
  const Decomposition& d = box();
  const std::vector<int> corners = discrete_ids(d);
  REQUIRE(corners.size() == 8);
  QueryResult q = microtiles::partial_symmetries(d, corners);
  CHECK(q.instances == corners);
  REQUIRE(q.motions.size() == 4);
  REQUIRE(q.images.size() == 4);
  CHECK(q.motions[0] == 0);
  const std::set<RigidMotion> d2{RigidMotion::identity(),
                                 make_motion({1, 0, 0, 0, -1, 0, 0, 0, -1}, Vec3(0, 3, 5)),
                                 make_motion({-1, 0, 0, 0, 1, 0, 0, 0, -1}, Vec3(2, 0, 5)),
                                 make_motion({-1, 0, 0, 0, -1, 0, 0, 0, 1}, Vec3(2, 3, 0))};
  for (int m : q.motions) CHECK(d2.count(d.motions[m]) == 1);
  CHECK(motions_of(d, q.motions) == d2);
  const std::vector<Vec3> pts = box_corners(2, 3, 5);
  for (size_t k = 0; k < q.motions.size(); ++k) {
    CHECK(maps_set_onto_itself(d.motions[q.motions[k]], pts));
    // A global symmetry permutes the 8 corner tiles: the images are the 8 corners again, and the
    // identity (k = 0) fixes each; each half-turn fixes none (no corner is on an axis).
    std::vector<int> img = q.images[k];
    std::sort(img.begin(), img.end());
    CHECK(img == corners);
    for (size_t j = 0; j < corners.size(); ++j) {
      if (k == 0) CHECK(q.images[k][j] == corners[j]);
      if (k != 0) CHECK(q.images[k][j] != corners[j]);
      check_image_geometry(d, corners[j], q.motions[k], q.images[k][j]);
    }
  }
}

TEST_CASE("query: one corner instance returns its whole F_o", "[queries]") {
  const Decomposition& d = box();
  for (int id : discrete_ids(d)) {
    const TileInstance& t = d.instances[id];
    QueryResult q = microtiles::partial_symmetries(d, {id});
    CHECK(q.motions == t.motions);
    CHECK(q.motions.size() == 24);
    std::map<int, int> hits;
    for (size_t k = 0; k < q.motions.size(); ++k) {
      REQUIRE(q.images[k].size() == 1);
      CHECK(q.images[k][0] == t.images[k]);
      ++hits[q.images[k][0]];
      check_image_geometry(d, id, q.motions[k], q.images[k][0]);
    }
    // 3 alignments onto each of the 8 octants.
    CHECK(hits.size() == 8);
    for (const auto& [to, count] : hits) {
      CHECK(d.instances[to].kind == TileKind::Discrete);
      CHECK(count == 3);
    }
  }
}

TEST_CASE("query: errors for unknown ids, slippable instances and an empty list", "[queries]") {
  const Decomposition& d = box();
  CHECK_THROWS_AS(microtiles::partial_symmetries(d, {}), InputError);
  CHECK_THROWS_AS(microtiles::partial_symmetries(d, {26}), InputError);
  CHECK_THROWS_AS(microtiles::partial_symmetries(d, {-1}), InputError);
  const int planar = first_of_kind(d, TileKind::Planar), edge = first_of_kind(d, TileKind::Extrusion);
  REQUIRE(planar >= 0);
  REQUIRE(edge >= 0);
  CHECK_THROWS_WITH(microtiles::partial_symmetries(d, {discrete_ids(d)[0], planar}),
                    Catch::Contains("infinite"));
  CHECK_THROWS_WITH(microtiles::partial_symmetries(d, {edge}), Catch::Contains("extrusion"));
  CHECK_THROWS_AS(microtiles::class_motions(d, 3), InputError);
  CHECK(microtiles::parse_id_list("3,5, 9") == std::vector<int>{3, 5, 9});
  CHECK_THROWS_AS(microtiles::parse_id_list("3,,5"), InputError);
  CHECK_THROWS_AS(microtiles::parse_id_list("3,x"), InputError);
  CHECK_THROWS_AS(microtiles::parse_id_list("3,"), InputError);
  CHECK_THROWS_AS(microtiles::parse_id_list(""), InputError);
}

TEST_CASE("class_motions: the union of F_o over the corner class", "[queries]") {
  // ∪ F_o over the 8 corners is, by definition, the set union of their (sorted, exactly
  // deduplicated) motion indices; it contains the 24 motions of each corner, so at least 24. A
  // slippable class has no enumerated F_o: empty.
  const Decomposition& d = box();
  const int cls = d.instances[discrete_ids(d)[0]].cls;
  std::vector<int> u = microtiles::class_motions(d, cls);
  std::set<int> want;
  for (int id : discrete_ids(d)) want.insert(d.instances[id].motions.begin(), d.instances[id].motions.end());
  CHECK(u == std::vector<int>(want.begin(), want.end()));
  CHECK(u.size() >= 24);
  const int planar_cls = d.instances[first_of_kind(d, TileKind::Planar)].cls;
  CHECK(microtiles::class_motions(d, planar_cls).empty());
}

TEST_CASE("groups: the 2x3x5 box's corner class is C3 wr S8 of order 3^8 * 8!", "[queries]") {
  const Decomposition& d = box();
  std::vector<ClassGroup> g = microtiles::permutation_groups(d);
  REQUIRE(g.size() == 1);  // one discrete class; planar and extrusion classes are not listed
  CHECK(d.classes[g[0].cls].kind == TileKind::Discrete);
  check_corner_group(d, g[0]);
}

TEST_CASE("query on the unit cube: all corners give the 24 rotations", "[queries]") {
  const Decomposition& d = cube();
  const std::vector<int> corners = discrete_ids(d);
  REQUIRE(corners.size() == 8);
  QueryResult q = microtiles::partial_symmetries(d, corners);
  REQUIRE(q.motions.size() == 24);
  const std::set<RigidMotion> rot = cube_rotations();
  REQUIRE(rot.size() == 24);
  CHECK(motions_of(d, q.motions) == rot);
  for (int id : corners) CHECK(motions_of(d, d.instances[id].motions) == rot);  // F_o(τ) = Rot(C)
}

// On the cube all 8 corners have the same F_o, so the engine tells the image T(τ) apart
// geometrically (ConicRegion::maps_into, which must first check that T(vertex) lies on the target
// plane -- it once did not, and recorded 12 "self" motions here). The expectations below are the
// hand-derived ones.
TEST_CASE("groups on the unit cube: C3 wr S8 of order 3^8 * 8!", "[queries]") {
  const Decomposition& d = cube();
  std::vector<ClassGroup> g = microtiles::permutation_groups(d);
  REQUIRE(g.size() == 1);
  check_corner_group(d, g[0]);
}

TEST_CASE("groups: corrupted images are reported as inconsistent", "[queries]") {
  // Redirect one non-identity image of the representative to the representative itself: it then
  // has 4 self-motions while the other instances keep 3, and its inverse motion no longer maps
  // back, so the groupoid checks fail.
  Decomposition d = box();
  std::vector<ClassGroup> ok = microtiles::permutation_groups(d);
  REQUIRE(ok.size() == 1);
  REQUIRE(ok[0].consistent);
  TileInstance& t = d.instances[ok[0].representative];
  for (size_t k = 1; k < t.images.size(); ++k)
    if (t.images[k] != t.id) {
      t.images[k] = t.id;
      break;
    }
  std::vector<ClassGroup> bad = microtiles::permutation_groups(d);
  REQUIRE(bad.size() == 1);
  CHECK_FALSE(bad[0].consistent);
  CHECK(bad[0].inconsistency != "");
}

TEST_CASE("read_decomposition: round trip through decomposition.json", "[queries]") {
  const Decomposition& d = box();
  const Decomposition e = microtiles::read_decomposition(write_box_dir().string());
  CHECK(e.motions == d.motions);
  REQUIRE(e.instances.size() == d.instances.size());
  for (size_t i = 0; i < d.instances.size(); ++i) {
    const TileInstance &a = d.instances[i], &b = e.instances[i];
    CHECK(a.id == b.id);
    CHECK(a.cls == b.cls);
    CHECK(a.kind == b.kind);
    CHECK(a.motions == b.motions);
    CHECK(a.images == b.images);
    CHECK(a.direction.has_value() == b.direction.has_value());
    if (a.direction && b.direction) CHECK(*a.direction == *b.direction);
    CHECK(a.area == Approx(b.area).epsilon(1e-12));
  }
  REQUIRE(e.classes.size() == d.classes.size());
  for (size_t c = 0; c < d.classes.size(); ++c) {
    CHECK(e.classes[c].id == d.classes[c].id);
    CHECK(e.classes[c].kind == d.classes[c].kind);
    CHECK(e.classes[c].instances == d.classes[c].instances);
  }
  CHECK(e.options.r2 == Q(1, 16));
  CHECK(e.options.r_text == "1/4");
  CHECK(e.complete == d.complete);
  // Same answers from the file as from memory.
  const std::vector<int> corners = discrete_ids(d);
  CHECK(microtiles::partial_symmetries(e, corners).motions == microtiles::partial_symmetries(d, corners).motions);
  CHECK(microtiles::permutation_groups(e)[0].order == "264539520");
}

TEST_CASE("read_decomposition: missing and malformed files are InputErrors", "[queries]") {
  CHECK_THROWS_AS(microtiles::read_decomposition((temp_dir() / "nonexistent").string()), InputError);
  auto write = [](const std::string& name, const std::string& text) {
    fs::path p = temp_dir() / name;
    fs::create_directories(p);
    std::ofstream(p / "decomposition.json") << text;
    return p.string();
  };
  CHECK_THROWS_AS(microtiles::read_decomposition(write("garbage", "{not json")), InputError);
  CHECK_THROWS_AS(microtiles::read_decomposition(write("empty_obj", "{}")), InputError);
  const std::string id = R"({"id":0,"rotation":[["1","0","0"],["0","1","0"],["0","0","1"]],"translation":["0","0","0"]})";
  CHECK_THROWS_AS(microtiles::read_decomposition(write("bad_ref", R"({"transforms":[)" + id +
                    R"(],"instances":[{"id":0,"class":0,"kind":"discrete","transforms":[0,7]}],"classes":[{"id":0,"kind":"discrete","instances":[0]}]})")),
                  InputError);
  CHECK_THROWS_AS(microtiles::read_decomposition(write("bad_num", R"({"transforms":[{"id":0,"rotation":[["1","0","0"],["0","x","0"],["0","0","1"]],"translation":["0","0","0"]}],"instances":[],"classes":[]})")),
                  InputError);
  // A minimal valid file (no "images": written before that extension) reads fine.
  Decomposition m = microtiles::read_decomposition(write("minimal", R"({"transforms":[)" + id +
      R"(],"instances":[{"id":0,"class":0,"kind":"discrete","transforms":[0]}],"classes":[{"id":0,"kind":"discrete","instances":[0]}]})"));
  REQUIRE(m.instances.size() == 1);
  CHECK(m.instances[0].images == std::vector<int>{-1});
  // n = 1, but the identity's image is unknown: G_τ is empty here, reported via unknown_images.
  CHECK(microtiles::permutation_groups(m)[0].unknown_images == 1);
  CHECK_FALSE(microtiles::permutation_groups(m)[0].consistent);
}

TEST_CASE("CLI query and groups on the box", "[queries][cli]") {
  const std::string dir = write_box_dir().string();
  const std::vector<int> corners = discrete_ids(box());

  Run r = run({"query", dir, "--instances", join(corners)});
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("motions in the intersection of their F_o: 4") != std::string::npos);

  r = run({"query", dir, "--instances", join(corners), "--json"});
  REQUIRE(r.code == 0);
  auto j = nlohmann::json::parse(r.out);
  REQUIRE(j["motions"].size() == 4);
  CHECK(j["motions"][0]["id"] == 0);
  CHECK(j["motions"][0]["images"].get<std::vector<int>>() == corners);
  CHECK(j["instances"].get<std::vector<int>>() == corners);

  const int cls = box().instances[corners[0]].cls;
  r = run({"query", dir, "--class", std::to_string(cls), "--json"});
  REQUIRE(r.code == 0);
  j = nlohmann::json::parse(r.out);
  CHECK(j["instances"].get<std::vector<int>>() == corners);
  CHECK(j["motions"].size() == microtiles::class_motions(box(), cls).size());

  r = run({"groups", dir});
  REQUIRE(r.code == 0);
  CHECK(r.out.find("264539520") != std::string::npos);
  r = run({"groups", dir, "--json"});
  REQUIRE(r.code == 0);
  j = nlohmann::json::parse(r.out);
  REQUIRE(j["classes"].size() == 1);
  CHECK(j["classes"][0]["n"] == 8);
  CHECK(j["classes"][0]["self_order"] == 3);
  CHECK(j["classes"][0]["order"] == "264539520");
  CHECK(j["classes"][0]["consistent"] == true);
}

TEST_CASE("CLI query and groups: errors exit 2 with one 'error:' line", "[queries][cli]") {
  const std::string dir = write_box_dir().string();
  const Decomposition& d = box();
  check_error({"query", dir, "--instances", "999"});
  check_error({"query", dir, "--instances", std::to_string(discrete_ids(d)[0]) + "," +
                                               std::to_string(first_of_kind(d, TileKind::Planar))});
  check_error({"query", dir, "--instances", std::to_string(first_of_kind(d, TileKind::Extrusion))});
  check_error({"query", dir, "--instances", "1,a"});
  check_error({"query", dir});  // neither --instances nor --class
  check_error({"query", dir, "--class", "99"});
  check_error({"query", (temp_dir() / "missing_dir").string(), "--instances", "0"});
  check_error({"groups", (temp_dir() / "missing_dir").string()});
  check_error({"query", dir, "--instances", "0", "--class", "0"});
}

// The exact shared borders (ExactBorder) survive decomposition.json: written, read back and written
// again the adjacency is the same, and the values read are the engine's. The keep's borders have
// conic arcs (circles around its corners) and straight arcs on lines kept with a root,
// a u + b v + c ± sqrt(q) = 0 (the r-offsets of feature lines).
TEST_CASE("read_decomposition: exact borders round trip (keep, --exact-boundaries)", "[queries][boundaries]") {
  microtiles::Options o;
  o.r2 = Q(1, 16);
  o.r_text = "1/4";
  o.exact_boundaries = true;
  const Decomposition d = microtiles::decompose(microtiles::Scene::load(data_path("keep.off")), o);
  const fs::path dir = temp_dir() / "keep_exact";
  microtiles::write_decomposition_files(d, dir.string());
  const Decomposition e = microtiles::read_decomposition(dir.string());
  REQUIRE(e.adjacency.size() == d.adjacency.size());
  int arcs = 0, rooted_lines = 0, conics = 0;
  for (size_t k = 0; k < d.adjacency.size(); ++k) {
    const auto &a = d.adjacency[k].exact, &b = e.adjacency[k].exact;
    REQUIRE(a.size() == b.size());
    REQUIRE(!a.empty());
    for (size_t p = 0; p < a.size(); ++p) {
      CHECK(a[p].on_line == b[p].on_line);
      CHECK(a[p].p == b[p].p);
      CHECK(a[p].d == b[p].d);
      CHECK(a[p].t == b[p].t);
      CHECK(a[p].chart.o == b[p].chart.o);
      CHECK(a[p].chart.eb == b[p].chart.eb);
      REQUIRE(a[p].arcs.size() == b[p].arcs.size());
      for (size_t q = 0; q < a[p].arcs.size(); ++q) {
        const auto &x = a[p].arcs[q], &y = b[p].arcs[q];
        ++arcs;
        CHECK(x.conic == y.conic);
        CHECK(x.orientation == y.orientation);
        CHECK(x.source == y.source);
        CHECK(x.target == y.target);
        REQUIRE(x.line.has_value() == y.line.has_value());
        if (x.line) {
          CHECK(x.line->root == y.line->root);
          CHECK(x.line->sign == y.line->sign);
          rooted_lines += x.line->sign != 0;
        } else {
          ++conics;
        }
      }
    }
  }
  CHECK(arcs > 0);
  CHECK(rooted_lines > 0);
  CHECK(conics > 0);
  std::ostringstream first, second;
  microtiles::write_json(d, first);
  microtiles::write_json(e, second);
  CHECK(nlohmann::json::parse(first.str())["adjacency"] == nlohmann::json::parse(second.str())["adjacency"]);
}
