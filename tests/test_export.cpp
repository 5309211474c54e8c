// SPEC §4 outputs: decomposition.json, tiles.ply and the summaries, on a hand-built Decomposition.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "microtiles/export.hpp"
#include "json_contract.hpp"
#include "microtiles/decompose.hpp"
#include "scenes.hpp"
#include <set>

using namespace microtiles;
using json = nlohmann::json;
using D3 = std::array<double, 3>;

namespace {

Rational q(long p, long d = 1) {
  Rational r(p, d);
  r.canonicalize();
  return r;
}

// Rotation by the Pythagorean angle (cos 3/5, sin 4/5) about z, then translation by (2, 0, 0).
RigidMotion pythagorean() {
  RigidMotion m = RigidMotion::identity();
  m.R = {q(3, 5), q(-4, 5), q(0), q(4, 5), q(3, 5), q(0), q(0), q(0), q(1)};
  m.t = Vec3(q(2), q(0), q(0));
  return m;
}

D3 move_point(const RigidMotion& m, const D3& p) {
  D3 r{};
  for (int i = 0; i < 3; ++i) {
    r[i] = m.t[i].get_d();
    for (int j = 0; j < 3; ++j) r[i] += m.R[3 * i + j].get_d() * p[j];
  }
  return r;
}

TilePiece square_with_hole() {
  TilePiece p;
  p.plane = 0;
  p.loops = {{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}},
             {{0.25, 0.25, 0}, {0.25, 0.75, 0}, {0.75, 0.75, 0}, {0.75, 0.25, 0}}};
  return p;
}

Decomposition sample() {
  Decomposition d;
  d.input = "tests/data/sample.off";
  d.options.r_text = "0.25";
  d.options.r2 = q(1, 16);
  d.options.oriented = false;
  d.options.reflections = false;
  d.complete = true;
  d.irrational_alignments = 0;
  d.dropped_degenerate = 1;
  d.motions = {RigidMotion::identity(), pythagorean()};

  TileInstance a;  // discrete: unit square with a half-size square hole, area 3/4
  a.id = 0;
  a.cls = 0;
  a.kind = TileKind::Discrete;
  a.motions = {0, 1};
  a.area = 0.75;
  a.pieces = {square_with_hole()};

  TileInstance b = a;  // its image under motion 1: same class
  b.id = 1;
  for (auto& loop : b.pieces[0].loops)
    for (auto& p : loop) p = move_point(d.motions[1], p);

  TileInstance c;  // planar: one triangle in the plane x = 2
  c.id = 2;
  c.cls = 1;
  c.kind = TileKind::Planar;
  c.area = 0.5;
  c.pieces = {TilePiece{1, {{{2, 0, 0}, {2, 1, 0}, {2, 0, 1}}}}};

  TileInstance e;  // extrusion along z: a 1 x 2 rectangle in y = 0, outer loop normal +y
  e.id = 3;
  e.cls = 2;
  e.kind = TileKind::Extrusion;
  e.direction = Vec3(q(0), q(0), q(1));
  e.area = 2;
  e.pieces = {TilePiece{2, {{{0, 0, 0}, {0, 0, 2}, {1, 0, 2}, {1, 0, 0}}}}};

  TileInstance g;  // discrete with degenerate pieces only: must be skipped, never crash
  g.id = 4;
  g.cls = 3;
  g.kind = TileKind::Discrete;
  g.motions = {0};
  g.area = 0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  g.pieces = {TilePiece{3, {}},
              TilePiece{3, {{{0, 0, 5}, {1, 0, 5}}}},
              TilePiece{3, {{{0, 0, 5}, {1, 1, 5}, {2, 2, 5}}}},       // collinear
              TilePiece{3, {{{0, 0, 5}, {1, 0, 5}, {0, nan, 5}}}},     // not finite
              TilePiece{3, {{{0, 0, 5}, {0, 0, 5}, {0, 0, 5}, {0, 0, 5}}}}};

  d.instances = {a, b, c, e, g};
  d.classes = {TileClass{0, TileKind::Discrete, {0, 1}}, TileClass{1, TileKind::Planar, {2}},
               TileClass{2, TileKind::Extrusion, {3}}, TileClass{3, TileKind::Discrete, {4}}};
  d.stats.triangles = 12;
  d.stats.vertices = 8;
  d.stats.planes = 6;
  d.stats.feature_edges = 12;
  d.stats.feature_lines = 12;
  d.stats.frames = 100;
  d.stats.candidates = 96;
  d.stats.motions = 2;
  d.stats.seconds = StageSeconds{0.001, 0.002, 0.01, 0.003, 0.2, 0.1, 0.004, 0.4};
  return d;
}

struct Ply {
  std::vector<std::string> header;
  std::vector<D3> vertices;
  struct Face {
    std::vector<int> v;
    int instance, cls, r, g, b;
  };
  std::vector<Face> faces;
};

Ply parse_ply(const std::string& text) {
  std::istringstream in(text);
  Ply ply;
  std::string line;
  size_t nv = 0, nf = 0;
  while (std::getline(in, line)) {
    ply.header.push_back(line);
    std::istringstream ls(line);
    std::string w, what;
    ls >> w;
    if (w == "element") {
      size_t n = 0;
      ls >> what >> n;
      (what == "vertex" ? nv : nf) = n;
    }
    if (line == "end_header") break;
  }
  for (size_t i = 0; i < nv; ++i) {
    D3 p{};
    in >> p[0] >> p[1] >> p[2];
    ply.vertices.push_back(p);
  }
  for (size_t i = 0; i < nf; ++i) {
    Ply::Face f;
    int k = 0;
    in >> k;
    f.v.resize(k);
    for (int& x : f.v) in >> x;
    in >> f.instance >> f.cls >> f.r >> f.g >> f.b;
    ply.faces.push_back(f);
  }
  REQUIRE(in);
  std::string rest;
  in >> rest;
  CHECK(rest.empty());
  return ply;
}

D3 tri_normal(const Ply& ply, const Ply::Face& f) {
  const D3 &a = ply.vertices.at(f.v[0]), &b = ply.vertices.at(f.v[1]), &c = ply.vertices.at(f.v[2]);
  D3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  return {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
}
double norm(const D3& n) { return std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]); }

std::string json_text(const Decomposition& d) {
  std::ostringstream s;
  write_json(d, s);
  return s.str();
}
std::string ply_text(const Decomposition& d) {
  std::ostringstream s;
  write_ply(d, s);
  return s.str();
}

}  // namespace

TEST_CASE("TileKind names", "[export]") {
  CHECK(std::string(to_string(TileKind::Planar)) == "planar");
  CHECK(std::string(to_string(TileKind::Extrusion)) == "extrusion");
  CHECK(std::string(to_string(TileKind::Discrete)) == "discrete");
  CHECK(std::string(to_string(TileKind::Unassigned)) == "unassigned");
}

TEST_CASE("decomposition.json follows SPEC section 4", "[export]") {
  const Decomposition d = sample();
  const std::string text = json_text(d);
  const json j = json::parse(text);
  check_json_contract(text);  // keys in SPEC order, exact strings, cross references (json_contract.hpp)

  CHECK(j["format"] == "microtiles/2");
  CHECK(j["input"] == "tests/data/sample.off");
  CHECK(j["r"] == "0.25");
  CHECK(j["r2"] == "1/16");
  CHECK(j["oriented"].is_boolean());
  CHECK(j["oriented"] == false);
  CHECK(j["reflections"].is_boolean());
  CHECK(j["complete"] == true);
  CHECK(j["irrational_alignments"].is_number_integer());
  CHECK(j["irrational_alignments"] == 0);
  CHECK(j["dropped_degenerate"] == 1);
  CHECK(j["method"] == "exact");

  // Transforms: exact strings, id 0 the identity.
  REQUIRE(j["transforms"].is_array());
  REQUIRE(j["transforms"].size() == 2);
  for (size_t i = 0; i < 2; ++i) {
    const json& t = j["transforms"][i];
    CHECK(t["id"] == i);
    REQUIRE(t["rotation"].is_array());
    REQUIRE(t["rotation"].size() == 3);
    for (const json& row : t["rotation"]) {
      REQUIRE(row.size() == 3);
      for (const json& x : row) CHECK(x.is_string());
    }
    REQUIRE(t["translation"].size() == 3);
    for (const json& x : t["translation"]) CHECK(x.is_string());
  }
  CHECK(j["transforms"][0]["rotation"] == json::parse(R"([["1","0","0"],["0","1","0"],["0","0","1"]])"));
  CHECK(j["transforms"][0]["translation"] == json::parse(R"(["0","0","0"])"));
  const json& rot = j["transforms"][1]["rotation"];
  CHECK(rot[0][0] == "3/5");
  CHECK(rot[0][1] == "-4/5");
  CHECK(rot[1][0] == "4/5");
  CHECK(rot[1][1] == "3/5");
  CHECK(rot[2][2] == "1");
  CHECK(j["transforms"][1]["translation"] == json::parse(R"(["2","0","0"])"));

  // Instances.
  REQUIRE(j["instances"].size() == 5);
  for (size_t i = 0; i < 5; ++i) {
    const json& in = j["instances"][i];
    CHECK(in["id"] == i);
    CHECK(in["class"].is_number_integer());
    CHECK(in["kind"].is_string());
    CHECK(in["area"].is_number());
    const bool discrete = in["kind"] == "discrete";
    CHECK(in.contains("transforms") == discrete);
    CHECK(in.contains("direction") == (in["kind"] == "extrusion"));
  }
  CHECK(j["instances"][0]["kind"] == "discrete");
  CHECK(j["instances"][0]["transforms"] == json::parse("[0, 1]"));
  CHECK(j["instances"][0]["area"].get<double>() == 0.75);
  CHECK(j["instances"][2]["kind"] == "planar");
  CHECK(j["instances"][2]["class"] == 1);
  CHECK(j["instances"][3]["kind"] == "extrusion");
  CHECK(j["instances"][3]["direction"] == json::parse(R"(["0","0","1"])"));
  CHECK(j["instances"][4]["transforms"] == json::parse("[0]"));

  // Classes.
  REQUIRE(j["classes"].size() == 4);
  CHECK(j["classes"][0]["id"] == 0);
  CHECK(j["classes"][0]["kind"] == "discrete");
  CHECK(j["classes"][0]["instances"] == json::parse("[0, 1]"));
  CHECK(j["classes"][1]["kind"] == "planar");
  CHECK(j["classes"][2]["kind"] == "extrusion");

  // Stats.
  const json& s = j["stats"];
  for (const char* k : {"triangles", "vertices", "planes", "feature_edges", "feature_lines", "frames",
                        "candidates", "motions", "tiles", "classes"})
    CHECK(s[k].is_number_integer());
  CHECK(s["triangles"] == 12);
  CHECK(s["feature_edges"] == 12);
  CHECK(s["candidates"] == 96);
  CHECK(s["motions"] == 2);
  CHECK(s["tiles"] == 5);
  CHECK(s["classes"] == 4);
  for (const char* k : {"read", "features", "candidates", "slippage", "regions", "overlay", "classes", "total"})
    CHECK(s["seconds"][k].is_number());
  CHECK(s["seconds"]["total"].get<double>() == 0.4);
  CHECK(s["seconds"]["regions"].get<double>() == 0.2);

  // Deterministic.
  CHECK(json_text(d) == text);
}

TEST_CASE("tiles.ply: header, tessellation, areas, colours", "[export]") {
  const Decomposition d = sample();
  const std::string text = ply_text(d);
  const Ply ply = parse_ply(text);

  std::vector<std::string> header;
  for (const auto& l : ply.header)
    if (l.rfind("comment", 0) != 0) header.push_back(l);
  const std::vector<std::string> expected = {"ply",
                                             "format ascii 1.0",
                                             "element vertex " + std::to_string(ply.vertices.size()),
                                             "property double x",
                                             "property double y",
                                             "property double z",
                                             "element face " + std::to_string(ply.faces.size()),
                                             "property list uchar int vertex_indices",
                                             "property int instance",
                                             "property int class",
                                             "property uchar red",
                                             "property uchar green",
                                             "property uchar blue",
                                             "end_header"};
  CHECK(header == expected);

  std::map<int, int> faces_of;
  std::map<int, double> area_of;
  std::map<int, std::array<int, 3>> colour_of;
  for (const auto& f : ply.faces) {
    REQUIRE(f.v.size() == 3);
    for (int v : f.v) REQUIRE((v >= 0 && v < int(ply.vertices.size())));
    ++faces_of[f.instance];
    area_of[f.instance] += 0.5 * norm(tri_normal(ply, f));
    const std::array<int, 3> rgb{f.r, f.g, f.b};
    if (colour_of.count(f.instance)) CHECK(colour_of[f.instance] == rgb);  // one colour per instance
    colour_of[f.instance] = rgb;
    CHECK(f.cls == d.instances.at(f.instance).cls);
  }

  // A square with a square hole: V = 8 vertices, polygon with h = 1 hole, so a triangulation
  // without Steiner points has n + 2h - 2 = 8 + 2 - 2 = 8 triangles.
  CHECK(faces_of[0] == 8);
  CHECK(faces_of[1] == 8);
  CHECK(faces_of[2] == 1);
  CHECK(faces_of[3] == 2);
  CHECK(faces_of.count(4) == 0);  // only degenerate pieces: nothing written
  for (int i = 0; i < 4; ++i) CHECK(std::abs(area_of[i] - d.instances[i].area) <= 1e-12);
  CHECK(std::abs(area_of[0] - (1.0 - 0.25)) <= 1e-12);

  // Colours: one per class; planar grey, extrusion yellow, discrete neither.
  CHECK(colour_of[0] == colour_of[1]);
  CHECK(colour_of[2] == (std::array<int, 3>{160, 160, 160}));
  CHECK(colour_of[3] == (std::array<int, 3>{230, 200, 40}));
  CHECK(colour_of[0] != colour_of[2]);
  CHECK(colour_of[0] != colour_of[3]);

  // Orientation follows the outer loop (Newell normal): +z for instance 0, +x for 2, +y for 3.
  for (const auto& f : ply.faces) {
    const D3 n = tri_normal(ply, f);
    if (f.instance == 0) CHECK(n[2] > 0);
    if (f.instance == 2) CHECK(n[0] > 0);
    if (f.instance == 3) CHECK(n[1] > 0);
  }
  // Vertices of the untransformed pieces are the input points, exactly.
  for (const auto& f : ply.faces)
    if (f.instance == 0)
      for (int v : f.v) {
        const D3& p = ply.vertices[v];
        CHECK(p[2] == 0.0);
        for (int a = 0; a < 2; ++a)
          CHECK((p[a] == 0.0 || p[a] == 0.25 || p[a] == 0.75 || p[a] == 1.0));
      }

  // Deterministic.
  CHECK(ply_text(d) == text);
}

TEST_CASE("tiles.ply: distinct discrete classes get distinct stable colours", "[export]") {
  Decomposition d;
  for (int c = 0; c < 40; ++c) {
    TileInstance t;
    t.id = c;
    t.cls = c;
    t.kind = TileKind::Discrete;
    t.area = 0.5;
    t.pieces = {TilePiece{0, {{{double(c), 0, 0}, {c + 1.0, 0, 0}, {double(c), 1, 0}}}}};
    d.instances.push_back(t);
    d.classes.push_back(TileClass{c, TileKind::Discrete, {c}});
  }
  const Ply ply = parse_ply(ply_text(d));
  REQUIRE(ply.faces.size() == 40);
  std::map<std::array<int, 3>, int> seen;
  for (const auto& f : ply.faces) {
    const std::array<int, 3> rgb{f.r, f.g, f.b};
    for (int x : rgb) CHECK((x >= 0 && x <= 255));
    CHECK(rgb != (std::array<int, 3>{160, 160, 160}));
    CHECK(rgb != (std::array<int, 3>{230, 200, 40}));
    ++seen[rgb];
  }
  CHECK(seen.size() == 40);
  CHECK(ply_text(d) == ply_text(d));
}

TEST_CASE("tiles.ply: loops that touch or share an edge", "[export]") {
  Decomposition d;
  TileInstance t;
  t.id = 0;
  t.cls = 0;
  t.kind = TileKind::Discrete;
  // A 2 x 2 square with a triangular hole touching the outer loop at the corner (0,0).
  t.pieces.push_back(TilePiece{0, {{{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}},
                                   {{0, 0, 0}, {0.5, 1, 0}, {1, 0.5, 0}}}});
  // A unit square (at z = 1) with a triangular hole sharing its bottom edge.
  t.pieces.push_back(TilePiece{0, {{{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}},
                                   {{0, 0, 1}, {0.5, 0.5, 1}, {1, 0, 1}}}});
  // Two holes touching each other at a vertex, in a 4 x 1 rectangle (at z = 2).
  t.pieces.push_back(TilePiece{0, {{{0, 0, 2}, {4, 0, 2}, {4, 1, 2}, {0, 1, 2}},
                                   {{1, 0.25, 2}, {1, 0.75, 2}, {2, 0.5, 2}},
                                   {{2, 0.5, 2}, {3, 0.75, 2}, {3, 0.25, 2}}}});
  d.instances.push_back(t);
  const Ply ply = parse_ply(ply_text(d));
  std::array<double, 3> area{0, 0, 0};
  for (const auto& f : ply.faces) {
    const double z = ply.vertices[f.v[0]][2];
    area.at(int(z)) += 0.5 * norm(tri_normal(ply, f));
  }
  CHECK(std::abs(area[0] - (4.0 - 0.375)) <= 1e-12);
  CHECK(std::abs(area[1] - (1.0 - 0.25)) <= 1e-12);
  CHECK(std::abs(area[2] - (4.0 - 2 * 0.25)) <= 1e-12);
}

TEST_CASE("summaries", "[export]") {
  Decomposition d = sample();
  std::ostringstream s1, s2;
  write_summary(d, s1);
  write_summary(d, s2);
  CHECK(s1.str() == s2.str());
  const std::string text = s1.str();
  CHECK(text.find("tests/data/sample.off") != std::string::npos);
  CHECK(text.find("0.25") != std::string::npos);
  CHECK(text.find("unoriented") != std::string::npos);
  CHECK(text.find("INCOMPLETE") == std::string::npos);

  d.complete = false;
  d.irrational_alignments = 5;
  d.irrational_unresolved = 3;
  d.options.oriented = true;
  std::ostringstream s3;
  write_summary(d, s3);
  CHECK(s3.str().find("INCOMPLETE: 3 irrational alignments not excluded (of 5)") != std::string::npos);
  CHECK(s3.str().find("convention:  oriented") != std::string::npos);

  std::ostringstream js;
  write_summary_json(d, js);
  const std::string line = js.str();
  REQUIRE(!line.empty());
  CHECK(line.find('\n') == line.size() - 1);  // one line
  const json j = json::parse(line);
  for (const char* k : {"input", "r", "oriented", "complete", "irrational_alignments", "triangles",
                        "feature_edges", "frames", "candidates", "motions", "tiles", "classes",
                        "classes_by_kind", "instances_by_kind", "seconds"})
    CHECK(j.contains(k));
  CHECK(j["oriented"] == true);
  CHECK(j["complete"] == false);
  CHECK(j["irrational_alignments"] == 5);
  CHECK(j["irrational_unresolved"] == 3);
  CHECK(j["motions"] == 2);
  CHECK(j["transforms"] == d.motions.size());
  CHECK(j["tiles"] == 5);
  CHECK(j["classes"] == 4);
  CHECK(j["classes_by_kind"] == json::parse(R"({"planar":1,"extrusion":1,"discrete":2})"));
  CHECK(j["instances_by_kind"] == json::parse(R"({"planar":1,"extrusion":1,"discrete":3})"));
  for (const char* k : {"read", "features", "candidates", "slippage", "regions", "overlay", "classes", "total"})
    CHECK(j["seconds"][k].is_number());
  CHECK(j["seconds"]["total"].get<double>() == 0.4);
}

// microtiles/2 on the 2 x 3 x 5 box at r = 1/4 (proper motions), derived by hand: the 8 corner
// tiles are the one discrete class, |F_o| = 24 (any corner onto any of the 8 in the 3 proper
// ways that map its trihedron onto the other's), so G = the identity and the two turns about
// τ_0's diagonal, |G| = 3. Canonical motions: the identity for τ_0 and 7 distinct others (each
// maps τ_0 onto another corner), so "transforms" holds 1 + 7 + 2 = 10 motions instead of every
// motion of some F_o. Each corner borders its 3 edge tiles (faces touch it in points only): 24
// docking sites, each pulled back by C_σ⁻¹ onto one of τ_0's 3 borders; sites on different
// borders of τ_0 dock on different edge tiles under the identity, so 3 carriers of 8 x 3 slots.
TEST_CASE("microtiles/2: F_o of the box's corners in compact form, counted by hand", "[export]") {
  const Decomposition d = decompose(scenes::to_scene(scenes::box_mesh(2, 3, 5)), scenes::options("1/4", false, 1));
  std::ostringstream compact, lists;
  write_json(d, compact);
  write_json(d, lists, WriteOptions{true});
  check_json_contract(compact.str());
  check_json_contract(lists.str());
  const json j = json::parse(compact.str()), l = json::parse(lists.str());
  std::vector<json> discrete;
  for (const json& c : j["classes"])
    if (c["kind"] == "discrete") discrete.push_back(c);
  REQUIRE(discrete.size() == 1);
  const json& corners = discrete[0];
  CHECK(corners["instances"].size() == 8);
  CHECK(corners["representative"] == corners["instances"][0]);
  CHECK(corners["stabilizer"].size() == 3);
  CHECK(corners["stabilizer"][0] == 0);  // the identity
  CHECK(j["transforms"].size() == 10);
  CHECK(j["stats"]["fo_motions"] == d.motions.size());
  std::set<int> canonical;
  for (const json& i : corners["instances"]) {
    const json& inst = j["instances"][i.get<size_t>()];
    CHECK(!inst.contains("transforms"));
    canonical.insert(inst["canonical"].get<int>());
  }
  CHECK(canonical.size() == 8);
  CHECK(j["instances"][corners["representative"].get<size_t>()]["canonical"] == 0);
  REQUIRE(corners["docking"].size() == 3);
  for (const json& table : corners["docking"]) CHECK(table.size() == 24);
  int sites = 0;
  for (const json& a : j["adjacency"]) {
    CHECK(!a.contains("images"));
    if (a.contains("carrier")) ++sites;
  }
  CHECK(sites == 24);
  // --fo-lists: the same file plus every list (24 motions per corner) and docking images.
  CHECK(l["transforms"].size() == d.motions.size());
  for (const json& i : corners["instances"]) {
    const json& inst = l["instances"][i.get<size_t>()];
    CHECK(inst["transforms"].size() == 24);
    CHECK(inst["images"].size() == 24);
  }
  int listed = 0;
  for (const json& a : l["adjacency"]) listed += a.contains("images") && a.contains("carrier");
  CHECK(listed == 24);
}
