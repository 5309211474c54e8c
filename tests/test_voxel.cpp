// The voxel baseline and compare/validate (issue 3). Expectations are derived by hand below.
//
// Box 2 x 3 x 5, r = 1/4, exact (SPEC §1): a face point is planar farther than r from every edge,
// extrusion within r of exactly one edge and farther than r from its ends, discrete within r of two
// edges (the r x r squares at the corners, which hold the quarter discs around the vertices). So
//   planar    6 instances, area 2 [(2-1/2)(3-1/2) + (2-1/2)(5-1/2) + (3-1/2)(5-1/2)] = 43.5,
//   extrusion 12 instances, area sum over edges of 2 r (L - 2r) = 4 * (1/2)(3/2 + 5/2 + 9/2) = 17,
//   discrete  8 instances (corners), 3 r^2 = 3/16 each, 1.5 in all;      43.5 + 17 + 1.5 = 62.
// One class each: a single sheet, one 90-degree edge profile, and the corners are congruent by
// signed permutations, each corner's F_o holding the 8 x 3 = 24 proper motions that carry its
// right-angled trihedron onto one of the 8 (3 rotations about the corner's diagonal per target).
//
// App. B pruning prunes nothing on this box: every frame of the generator is anchored at a box
// vertex (the non-parallel edges meet there or are >= 2 > 2r apart; no edge is oblique to a face
// plane; three pairwise near faces with independent normals meet at a vertex), so every motion is
// generated at corners and maps a vertex onto a vertex, trihedron onto trihedron. The r-ball of a
// vertex grown by a cube diagonal still holds only its trihedron (edges >= 2 = 8r), and T carries
// it onto the other trihedron exactly: on the lattice occupancy is mapped cube for cube, off it the
// image of a surface point of a cube lies in the 3x3x3 block around the rounded image (within
// h/2 + sqrt(3) h/2 < 3h/2 per axis), so no mismatch cube lies near the corner: (a) passes. Along
// an edge the extrusion cubes are those within r of it and beyond r of its ends; T maps the
// shorter of two matched edges into the longer from the common vertex, so they land on extrusion
// cubes of the longer ((b) passes, up to the same one-cube tolerance off the lattice).
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "json_contract.hpp"
#include "microtiles/compare.hpp"
#include "microtiles/export.hpp"
#include "microtiles/features.hpp"
#include "microtiles/voxel.hpp"
#include "scenes.hpp"

using namespace microtiles;
using namespace scenes;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::string write_dir(const Decomposition& d, const std::string& name) {
  const fs::path dir = cli_test::temp_dir() / name;
  fs::create_directories(dir);
  std::ofstream js(dir / "decomposition.json");
  write_json(d, js);
  std::ofstream ply(dir / "tiles.ply");
  write_ply(d, ply);
  return dir.string();
}

std::string json_text(const Decomposition& d) {
  std::ostringstream s;
  write_json(d, s);
  return s.str();
}

VoxelOptions voxel_options(const Scene& s, int resolution, int threads = 1) {
  VoxelOptions o;
  o.r2 = Q(1, 16);  // r = 1/4
  o.r_text = "0.25";
  o.h = voxel_side_for_resolution(extract_features(s).diag2, resolution);
  o.threads = threads;
  return o;
}

}  // namespace

TEST_CASE("voxel_side_for_resolution: diag/N <= h < diag/N (1 + 2^-10), exact", "[voxel]") {
  for (const Rational& diag2 : {Q(38), Q(2), Q(1, 3), Q(12345, 7)})
    for (int n : {1, 64, 100, 512}) {
      const Rational h = voxel_side_for_resolution(diag2, n);
      const Rational nh2 = h * h * n * n;
      CHECK(nh2 >= diag2);
      const Rational bound = Rational(1025, 1024) * Rational(1025, 1024) * diag2;
      CHECK(nh2 < bound);
      CHECK(mpz_sizeinbase(h.get_num_mpz_t(), 2) <= 12);  // a short numerator keeps grid arithmetic small
    }
  CHECK_THROWS_AS(voxel_side_for_resolution(Q(38), 0), InputError);
  CHECK_THROWS_AS(voxel_side_for_resolution(Q(38), -5), InputError);
}

TEST_CASE("max_weight_matching beats greedy and handles rectangles", "[compare]") {
  // Greedy takes (0,0) = 10 and then 0 + 1 = 11; the optimum is 9 + 9 + 1 = 19.
  const std::vector<int> m = max_weight_matching({{10, 9, 0}, {9, 0, 0}, {0, 0, 1}});
  CHECK(m == std::vector<int>{1, 0, 2});
  // 2 rows, 3 columns: row 0 -> column 2 (5), row 1 -> column 0 (4); 9 beats 6 + 1.
  CHECK(max_weight_matching({{1, 0, 5}, {4, 0, 6}}) == std::vector<int>{2, 0});
  // 3 rows, 1 column: only the heaviest row is matched; zero-weight pairs stay unmatched.
  CHECK(max_weight_matching({{1}, {3}, {2}}) == std::vector<int>{-1, 0, -1});
  CHECK(max_weight_matching({{0, 0}, {0, 2}}) == std::vector<int>{-1, 1});
}

// The exact box, computed once for the test cases below.
const Decomposition& exact_box() {
  static const Decomposition d = decompose(to_scene(box_mesh(Q(2), Q(3), Q(5))), options("0.25"));
  return d;
}
const std::string& exact_box_dir() {
  static const std::string dir = write_dir(exact_box(), "vox_exact");
  return dir;
}
// Labels are constant on each exact triangle, so exact-vs-exact results do not depend on the
// sample spacing; a coarse one keeps these quick.
CompareOptions coarse() {
  CompareOptions o;
  o.spacing = 6.2 / 256;
  return o;
}

TEST_CASE("box 2x3x5, r = 1/4: voxel at 64, 128, 256 against exact", "[voxel][compare][box]") {
  const Scene s = to_scene(box_mesh(Q(2), Q(3), Q(5)));
  const Decomposition& exact = exact_box();
  const std::string exact_dir = exact_box_dir();
  check_json_contract(json_text(exact));
  REQUIRE(exact.classes.size() == 3);

  std::map<int, double> agreement;
  std::map<int, CompareResult> result;
  for (int n : {64, 128, 256}) {
    INFO("resolution " << n);
    VoxelPruning pruning;
    const Decomposition v = voxel_decompose(s, voxel_options(s, n), &pruning);
    CHECK(v.method == "voxel");
    // Nothing prunable (see the top of this file).
    CHECK(pruning.generated == static_cast<int>(exact.motions.size()));
    CHECK(pruning.corner == 0);
    CHECK(pruning.line == 0);
    CHECK(v.h_text == to_string(voxel_side_for_resolution(Q(38), n)));
    check_json_contract(json_text(v));
    // The pieces are the mesh triangles cut by the occupied cubes: they tessellate |S|.
    CHECK(total_area(v) == Approx(62).epsilon(1e-12));
    // Same candidate generator as the exact engine, and nothing pruned.
    CHECK(v.motions == exact.motions);
    const KindSummary planar = summary(v, TileKind::Planar), extrusion = summary(v, TileKind::Extrusion),
                      discrete = summary(v, TileKind::Discrete), unassigned = summary(v, TileKind::Unassigned);
    CHECK(planar.instances == 6);
    CHECK(extrusion.instances == 12);
    CHECK(planar.classes == 1);
    CHECK(extrusion.classes == 1);
    if (n == 64) {
      // h = 3157/32768 ~ 0.0963: a corner tile (3/16) covers about 0.1875 / h^2 ~ 20 <= 32 cubes,
      // so no corner gets a class: 8 unassigned tiles in one "unassigned" class.
      CHECK(discrete.instances == 0);
      CHECK(unassigned.instances == 8);
      CHECK(unassigned.classes == 1);
    } else {
      // h <= 0.0482: about 81 (128) and 323 (256) cubes per corner, above the threshold.
      CHECK(discrete.instances == 8);
      CHECK(discrete.classes == 1);
      CHECK(unassigned.instances == 0);
      CHECK(v.classes.size() == 3);  // the 3 classes of the exact box
    }
    if (n == 256)
      for (const auto& inst : v.instances)
        if (inst.kind == TileKind::Discrete) CHECK(inst.motions.size() == 24);
    const std::string dir = write_dir(v, "vox_" + std::to_string(n));
    CompareOptions co;
    co.spacing = Rational(voxel_side_for_resolution(Q(38), n)).get_d();  // one sample per h keeps the test quick
    result[n] = compare_decompositions(exact_dir, dir, co);
    agreement[n] = result[n].class_agreement;
    CHECK(result[n].area == Approx(62).epsilon(1e-9));
    CHECK(result[n].misassigned_far == Approx(0).margin(1e-9));
  }
  // Why agreement must increase: the voxel labels differ from the exact ones only in cubes whose
  // r-neighbourhood test is decided differently by the cube rounding, i.e. within a few cubes of an
  // exact tile border (the borders are fixed lines of total length L), plus the tiles below the
  // class threshold. Halving h halves that band's area (~ c L h) and, from 128 on, leaves no tile
  // unassigned (corners 81, 323 cubes > 32), so 1 - agreement roughly halves at each step.
  CHECK(agreement[64] < agreement[128]);
  CHECK(agreement[128] < agreement[256]);
  CHECK(agreement[256] >= 0.98);
  CHECK(result[64].unassigned == Approx(1.5).margin(0.3));  // the 8 corners, about 8 * 3/16
  CHECK(result[256].unassigned == 0);
  CHECK(result[256].fo_agreement == Approx(1));
}

TEST_CASE("compare: exact with itself, and with a corrupted copy", "[compare][box]") {
  const std::string exact_dir = exact_box_dir();
  SECTION("compare of the exact result with itself") {
    const CompareResult r = compare_decompositions(exact_dir, exact_dir, coarse());
    CHECK(r.class_agreement == Approx(1).epsilon(1e-9));  // sums of ~10^5 doubles in two orders
    CHECK(r.instance_agreement == Approx(1).epsilon(1e-9));
    CHECK(r.unassigned == 0);
    CHECK(r.misassigned_near == 0);
    CHECK(r.misassigned_far == 0);
    CHECK(r.fo_agreement == Approx(1));
    CHECK(r.exact_classes == r.other_classes);
    CHECK(r.exact_instances == r.other_instances);
  }

  SECTION("a corrupted copy: a 2x3 planar face and a length-5 edge swap classes") {
    // The planar instance of a 2 x 3 face has area (2 - 1/2)(3 - 1/2) = 15/4, the extrusion
    // instance of an edge of length 5 has 2 (1/4)(5 - 1/2) = 9/4. Relabelled, the maximum-weight
    // matching still pairs planar with planar and extrusion with extrusion (43.5 - 15/4 and
    // 17 - 9/4 against 15/4 and 9/4), so class agreement drops by exactly (15/4 + 9/4) / 62 = 3/31;
    // the instance labels are untouched, so instance agreement stays 1.
    json j = json::parse(cli_test::slurp(fs::path(exact_dir) / "decomposition.json"));
    int P = -1, E = -1;
    for (const auto& in : j["instances"]) {
      if (in["kind"] == "planar" && std::abs(in["area"].get<double>() - 3.75) < 1e-9 && P < 0) P = in["id"];
      if (in["kind"] == "extrusion" && std::abs(in["area"].get<double>() - 2.25) < 1e-9 && E < 0) E = in["id"];
    }
    REQUIRE(P >= 0);
    REQUIRE(E >= 0);
    const int cp = j["instances"][P]["class"], ce = j["instances"][E]["class"];
    j["instances"][P]["class"] = ce;
    j["instances"][P]["kind"] = "extrusion";
    j["instances"][P]["direction"] = j["instances"][E]["direction"];
    j["instances"][E]["class"] = cp;
    j["instances"][E]["kind"] = "planar";
    j["instances"][E].erase("direction");
    for (auto& c : j["classes"]) {
      std::vector<int> ids = c["instances"];
      for (int& i : ids)
        if (i == P) i = E;
        else if (i == E) i = P;
      std::sort(ids.begin(), ids.end());
      c["instances"] = ids;
    }
    const fs::path bad = cli_test::temp_dir() / "vox_corrupted";
    fs::create_directories(bad);
    std::ofstream(bad / "decomposition.json") << j.dump(1) << "\n";
    // tiles.ply: the class column of the faces of P and E.
    std::istringstream ply(cli_test::slurp(fs::path(exact_dir) / "tiles.ply"));
    std::ofstream out(bad / "tiles.ply");
    std::string line;
    bool body = false;
    while (std::getline(ply, line)) {
      if (body && line.rfind("3 ", 0) == 0) {
        std::istringstream ls(line);
        int k, a, b, c, inst, cls, r, g, bl;
        ls >> k >> a >> b >> c >> inst >> cls >> r >> g >> bl;
        if (inst == P) cls = ce;
        if (inst == E) cls = cp;
        out << "3 " << a << ' ' << b << ' ' << c << ' ' << inst << ' ' << cls << ' ' << r << ' ' << g << ' ' << bl << "\n";
        continue;
      }
      out << line << "\n";
      if (line == "end_header") body = true;
    }
    out.close();
    const CompareResult r = compare_decompositions(exact_dir, bad.string(), coarse());
    CHECK(r.class_agreement == Approx(28.0 / 31).epsilon(1e-9));
    CHECK(r.instance_agreement == Approx(1).epsilon(1e-9));
    CHECK(r.misassigned_near + r.misassigned_far == Approx(6).epsilon(1e-9));
    CHECK(r.unassigned == 0);
  }
}

TEST_CASE("voxel: the result does not depend on the number of threads", "[voxel][threads]") {
  const Scene s = to_scene(box_mesh(Q(2), Q(3), Q(5)));
  Decomposition a = voxel_decompose(s, voxel_options(s, 64, 1));
  Decomposition b = voxel_decompose(s, voxel_options(s, 64, 2));
  a.stats.seconds = b.stats.seconds = StageSeconds{};
  a.options.threads = b.options.threads = 1;
  CHECK(json_text(a) == json_text(b));
  std::ostringstream pa, pb;
  write_ply(a, pa);
  write_ply(b, pb);
  CHECK(pa.str() == pb.str());
}

TEST_CASE("voxel: sparse mismatch enumeration equals the dense scan", "[voxel][differential]") {
  // Signed-permutation motions map the grid bijectively, so visiting only occupied cubes of a
  // window and of its image finds exactly the cubes b with occ(b) != occ(T b) that the scan of
  // every cube finds.
  const Scene s = to_scene(merged({box_mesh(Q(2), Q(3), Q(5)), box_mesh(Q(1), Q(1), Q(1), QuadSplit::Diagonal, 4, Vec3(Q(3), Q(0), Q(0)))}));
  for (bool oriented : {false, true}) {  // under --oriented the normal sets decide as well
    INFO("oriented " << oriented);
    VoxelOptions o = voxel_options(s, 64);
    o.oriented = oriented;
    Decomposition a = voxel_decompose(s, o);
    o.dense_scan = true;
    Decomposition b = voxel_decompose(s, o);
    a.stats.seconds = b.stats.seconds = StageSeconds{};
    CHECK(json_text(a) == json_text(b));
  }
}

TEST_CASE("voxel: box 2x3x5 turned about z by (3/5, 4/5): off-lattice motions", "[voxel][rotated]") {
  // The box's symmetries conjugated by the turn are rational but no longer signed permutations,
  // so nearest-cube rounding takes the one-cube tolerance path (see annotate). The decomposition
  // is the box's: 6 planar, 12 extrusion, 8 corner instances in 3 classes, each corner's F_o the
  // 24 conjugated corner motions (derived at the top of this file), already at resolution 128
  // (h ~ 0.055, about 62 cubes per corner).
  const Scene s = to_scene(transformed(box_mesh(Q(2), Q(3), Q(5)), rot_z_345(Vec3(Q(1, 3), Q(0), Q(0)))));
  const Decomposition v = voxel_decompose(s, voxel_options(s, 128));
  CHECK(summary(v, TileKind::Planar).instances == 6);
  CHECK(summary(v, TileKind::Extrusion).instances == 12);
  CHECK(summary(v, TileKind::Discrete).instances == 8);
  CHECK(summary(v, TileKind::Unassigned).instances == 0);
  CHECK(v.classes.size() == 3);
  for (const auto& inst : v.instances)
    if (inst.kind == TileKind::Discrete) {
      CHECK(inst.motions.size() == 24);
      for (int m : inst.motions) CHECK(v.motions[m].det() == 1);
    }
  CHECK(total_area(v) == Approx(62).epsilon(1e-12));
}

TEST_CASE("voxel: bad input", "[voxel]") {
  const Scene s = to_scene(box_mesh(Q(2), Q(3), Q(5)));
  VoxelOptions o = voxel_options(s, 64);
  o.h = 0;
  CHECK_THROWS_AS(voxel_decompose(s, o), InputError);
  o.h = Q(-1, 4);
  CHECK_THROWS_AS(voxel_decompose(s, o), InputError);
  o = voxel_options(s, 64);
  o.r2 = 0;
  CHECK_THROWS_AS(voxel_decompose(s, o), InputError);
}

TEST_CASE("CLI voxel / compare / validate", "[voxel][cli]") {
  using cli_test::run;
  const std::string box = data_path("box_2x3x5.off");
  const std::string out = (cli_test::temp_dir() / "cli_vox").string();
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"voxel", box, "--resolution", "0"},
           {"voxel", box, "--resolution", "-3"},
           {"voxel", box, "--h", "-1"},
           {"voxel", box, "--h", "0"},
           {"voxel", box, "--h", "abc"},
           {"voxel", box, "--r", "0"},
           {"voxel", box, "--threads", "0"},
           {"compare", out + "/nope", out + "/nope2"},
           {"validate", box, "--resolutions", "64,0"},
           {"validate", box, "--resolutions", "x"}}) {
    const auto r = run(args);
    INFO(args[0] << " " << args.back());
    CHECK(r.code == 2);
    CHECK(r.err.rfind("error: ", 0) == 0);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  }

  const auto v = run({"voxel", box, "--r", "0.25", "--resolution", "64", "-o", out + "/v64"});
  REQUIRE(v.code == 0);
  CHECK(v.out.find("method:      voxel") != std::string::npos);
  const std::string text = cli_test::slurp(out + "/v64/decomposition.json");
  check_json_contract(text);
  CHECK(json::parse(text)["h"] == "3157/32768");  // diag/64 = sqrt(38)/64 = 0.09632..., 12 bits up
  // The App. B pruning is recorded in the stats: the box's 116 motions, none pruned (see the top).
  const json pruning = json::parse(text)["stats"]["pruning"];
  CHECK(pruning == json::parse(R"({"enabled": true, "generated": 116, "corner": 0, "line": 0})"));
  const auto np = run({"voxel", box, "--r", "0.25", "--resolution", "64", "--no-prune", "--json", "-o", out + "/v64np"});
  REQUIRE(np.code == 0);
  CHECK(json::parse(np.out)["pruning"]["enabled"] == false);
  CHECK(json::parse(cli_test::slurp(out + "/v64np/decomposition.json"))["stats"]["pruning"]["enabled"] == false);

  // validate: exact once, voxel at 64 and 128 (2 and 3 classes, see the box case above).
  const auto val = run({"validate", box, "--r", "0.25", "--resolutions", "64,128", "-o", out + "/val"});
  REQUIRE(val.code == 0);
  std::istringstream lines(val.out);
  std::string line;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(lines, line)) {
    std::istringstream ls(line);
    std::vector<std::string> f;
    for (std::string w; ls >> w;) f.push_back(w);
    if (f.size() == 11 && (f[0] == "64" || f[0] == "128")) rows.push_back(f);
  }
  REQUIRE(rows.size() == 2);
  CHECK(rows[0][2] == "2");
  CHECK(rows[1][2] == "3");
  for (const auto& f : rows) {
    const double vs = std::stod(f[8]), es = std::stod(f[9]), ratio = std::stod(f[10]);
    CHECK(ratio == Approx(vs / es).margin(0.02 + 0.01 * ratio));  // printed with 3 and 2 decimals
  }
  CHECK(std::stod(rows[0][3]) < std::stod(rows[1][3]));  // agreement grows with resolution
  const auto cmp = run({"compare", out + "/val/exact", out + "/val/voxel-128", "--csv", out + "/cmp.csv"});
  REQUIRE(cmp.code == 0);
  CHECK(cmp.out.find("class agreement") != std::string::npos);
  const std::string csv = cli_test::slurp(out + "/cmp.csv");
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 2);

  // validate passes the convention to both methods: with --reflections the box's exact motion set
  // doubles (116 proper + 116 improper, see "--reflections on the box") and both outputs say so.
  const auto valr = run({"validate", box, "--r", "0.25", "--resolutions", "64", "--reflections", "-o", out + "/valr"});
  REQUIRE(valr.code == 0);
  const json ex = json::parse(cli_test::slurp(out + "/valr/exact/decomposition.json"));
  const json vx = json::parse(cli_test::slurp(out + "/valr/voxel-64/decomposition.json"));
  CHECK(ex["reflections"] == true);
  CHECK(vx["reflections"] == true);
  CHECK(ex["stats"]["fo_motions"] == 232);
}

// data/l_prism.off at r = 1/4: the exact counts and their derivations are in tests/test_engine.cpp
// (default: 6 classes, 42 instances, the wings gaining the half-turns G1..G4; --oriented: 5
// classes, 38 instances, the concave edge an extrusion class of its own).
namespace {

VoxelOptions l_prism_options(const Scene& s, int resolution) {
  VoxelOptions o = voxel_options(s, resolution, 2);
  return o;
}
// The half-turns of the L-corner wings (tests/test_engine.cpp): G1 (x,y,z) -> (3-z, 2-y, 3-x),
// G2 = sigma G1 sigma (sigma: x <-> y), G3 = H G2 H, G4 = H G1 H, H (x,y,z) -> (y, x, 2-z).
std::vector<RigidMotion> wing_half_turns() {
  const RigidMotion H = make_motion({0, 1, 0, 1, 0, 0, 0, 0, -1}, Vec3(0, 0, 2));
  const RigidMotion G1 = make_motion({0, 0, -1, 0, -1, 0, -1, 0, 0}, Vec3(3, 2, 3));
  const RigidMotion G2 = make_motion({-1, 0, 0, 0, 0, -1, 0, -1, 0}, Vec3(2, 3, 3));
  return {G1, G2, H * G2 * H, H * G1 * H};
}
bool has_motion(const Decomposition& d, const RigidMotion& m) {
  return std::find(d.motions.begin(), d.motions.end(), m) != d.motions.end();
}

}  // namespace

// App. B pruning on the L prism. G1 fixes C_t and maps corners onto corners only at C_t -> C_t,
// (3,1,2) -> C_b, C_b -> (3,1,2) and (3,1,0) -> (3,1,0) (the other vertices map off the vertex set;
// the prism has no skew line pairs within 2r and no line oblique to a plane, so every anchor is a
// vertex). None of these corners is r-symmetric under G1: Delta_G1 passes through C_t and through
// (3,1,0) (G1 swaps the bottom face there with the plane x = 3 beyond the face's edge), and an
// octant and an L-corner are not congruent. So G1 is pruned at corners although it is in F_o of
// the Q1 wing (farther than r from C_t) -- the paper's pruning is not sound there. G2..G4 are its
// conjugates by symmetries of the prism, which map corners onto corners: pruned as well. The
// wings then keep F_o = {id, H}, the cores' set, and merge with them: the L-corner tile is the
// whole 3/4 disc + 2 squares as under --oriented, and
//   planar 1 class (8), extrusion 1 class (18, convex and concave edges congruent), discrete 2
//   classes (10 octants, 2 L-corners): 4 classes, 38 instances.
// H and the octant motions stay (corners that do not interact: every edge is >= 4r long).
// Without pruning at resolution 256 the voxel result is the exact one (6 classes, 42 instances;
// the wings, 1/16 - pi/64 ~ 0.0134 each, cover ~ 0.0134 / h^2 ~ 40 > 32 cubes, h ~ 0.0183).
TEST_CASE("voxel: App. B pruning on the L prism drops the wing half-turns", "[voxel][prune][lprism]") {
  const Scene s = Scene::load(data_path("l_prism.off"));
  VoxelPruning pruning;
  const Decomposition v = voxel_decompose(s, l_prism_options(s, 128), &pruning);
  VoxelOptions keep_all = l_prism_options(s, 128);
  keep_all.prune = false;
  VoxelPruning none;
  const Decomposition u = voxel_decompose(s, keep_all, &none);
  CHECK(none.generated == static_cast<int>(u.motions.size()));
  CHECK(none.corner + none.line == 0);
  CHECK(pruning.generated == none.generated);
  CHECK(static_cast<int>(v.motions.size()) == pruning.generated - pruning.corner - pruning.line);
  for (const RigidMotion& g : wing_half_turns()) {
    CHECK(has_motion(u, g));
    CHECK(!has_motion(v, g));
  }
  CHECK(pruning.corner >= 4);
  CHECK(has_motion(v, make_motion({0, 1, 0, 1, 0, 0, 0, 0, -1}, Vec3(0, 0, 2))));  // H
  CHECK(v.classes.size() == 4);
  CHECK(v.instances.size() == 38);
  const KindSummary E = summary(v, TileKind::Extrusion), D = summary(v, TileKind::Discrete);
  CHECK(E.classes == 1);
  CHECK(D.class_sizes == std::vector<int>{2, 10});
  CHECK(summary(v, TileKind::Unassigned).instances == 0);

  const Decomposition w = voxel_decompose(s, [&] {
    VoxelOptions o = l_prism_options(s, 256);
    o.prune = false;
    return o;
  }());
  CHECK(w.classes.size() == 6);
  CHECK(w.instances.size() == 42);
  CHECK(summary(w, TileKind::Discrete).class_sizes == std::vector<int>{2, 2, 2, 10});
}

// --oriented: the exact engine's 5 classes and 38 instances (1 planar, 2 extrusion of 17 convex
// edges and the concave one, 2 discrete of 10 octants and 2 L-corners with F_o = {id, H}); the
// side-flipping G1..G4 are no candidates at all. Resolution 128 suffices: the smallest tiles are
// the octants' 3/16 (~ 140 cubes of h ~ 0.0366).
TEST_CASE("voxel --oriented on the L prism: the exact oriented classes", "[voxel][oriented][lprism]") {
  const Scene s = Scene::load(data_path("l_prism.off"));
  VoxelOptions o = l_prism_options(s, 128);
  o.oriented = true;
  const Decomposition v = voxel_decompose(s, o);
  CHECK(v.options.oriented);
  CHECK(json::parse(json_text(v))["oriented"] == true);
  check_json_contract(json_text(v));
  CHECK(v.classes.size() == 5);
  CHECK(v.instances.size() == 38);
  const KindSummary E = summary(v, TileKind::Extrusion), D = summary(v, TileKind::Discrete);
  CHECK(E.class_sizes == std::vector<int>{1, 17});
  CHECK(D.class_sizes == std::vector<int>{2, 10});
  for (const RigidMotion& g : wing_half_turns()) CHECK(!has_motion(v, g));
  for (const auto& inst : v.instances)
    if (inst.kind == TileKind::Discrete) CHECK((inst.motions.size() == 2 || inst.motions.size() == 30));
  // The default convention at the same resolution: convex and concave edges in one class.
  o.oriented = false;
  CHECK(summary(voxel_decompose(s, o), TileKind::Extrusion).classes == 1);
}

TEST_CASE("voxel --oriented rejects an inconsistently oriented mesh", "[voxel][oriented]") {
  scenes::Mesh m = box_mesh(Q(2), Q(3), Q(5));
  std::swap(m.t[0][1], m.t[0][2]);  // one triangle turned over
  const Scene s = to_scene(m);
  VoxelOptions o = voxel_options(s, 32);
  CHECK_NOTHROW(voxel_decompose(s, o));
  o.oriented = true;
  CHECK_THROWS_AS(voxel_decompose(s, o), InputError);

  const fs::path path = cli_test::temp_dir() / "vox_flipped.off";
  {
    std::ofstream f(path);
    f << "OFF\n" << m.v.size() << " " << m.t.size() << " 0\n";
    for (const Vec3& p : m.v) f << p.x << " " << p.y << " " << p.z << "\n";
    for (const auto& t : m.t) f << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  }
  const auto r = cli_test::run({"voxel", path.string(), "--oriented", "--resolution", "32", "-o",
                                (cli_test::temp_dir() / "vox_flipped").string()});
  CHECK(r.code == 2);
  CHECK(r.err.rfind("error: ", 0) == 0);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.err.find("consistently oriented") != std::string::npos);
}

// --reflections on the box: the generator adds the improper alignments (the exact engine's motion
// list, 232 against 116), and each corner's F_o doubles to 8 x 6 = 48 (the 6 isometries of a
// right-angled trihedron per target corner), 24 of them improper; still 3 classes. Nothing is
// pruned (the argument at the top of this file holds for improper motions word for word).
TEST_CASE("voxel --reflections on the box: improper motions join F_o", "[voxel][reflections][box]") {
  const Scene s = to_scene(box_mesh(Q(2), Q(3), Q(5)));
  Options eo = options("0.25");
  eo.reflections = true;
  const Decomposition exact = decompose(s, eo);
  VoxelOptions o = voxel_options(s, 128, 2);
  o.reflections = true;
  VoxelPruning pruning;
  const Decomposition v = voxel_decompose(s, o, &pruning);
  CHECK(v.options.reflections);
  CHECK(json::parse(json_text(v))["reflections"] == true);
  CHECK(v.motions == exact.motions);
  CHECK(v.motions.size() == 2 * exact_box().motions.size());
  CHECK(pruning.corner + pruning.line == 0);
  CHECK(v.classes.size() == 3);
  int corners = 0;
  for (const auto& inst : v.instances)
    if (inst.kind == TileKind::Discrete) {
      ++corners;
      CHECK(inst.motions.size() == 48);
      int improper = 0;
      for (int m : inst.motions) improper += v.motions[m].det() == -1;
      CHECK(improper == 24);
    }
  CHECK(corners == 8);
}

namespace {

// A prism over a polygon in the (x, z) plane, y in [0, length], moved by dx along x: the outline
// (with every vertex the caps use, so no T-junctions) and the caps as convex quads of it.
Mesh extruded(const std::vector<std::array<Rational, 2>>& outline, const std::vector<std::array<int, 4>>& caps,
              const Rational& length, const Rational& dx) {
  Mesh m;
  const int n = static_cast<int>(outline.size());
  auto at = [&](int i, const Rational& y) { return Vec3(outline[i][0] + dx, y, outline[i][1]); };
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.tri(at(i, 0), at(j, 0), at(j, length));
    m.tri(at(i, 0), at(j, length), at(i, length));
  }
  for (const auto& q : caps) {
    m.tri(at(q[0], 0), at(q[2], 0), at(q[1], 0));
    m.tri(at(q[0], 0), at(q[3], 0), at(q[2], 0));
    m.tri(at(q[0], length), at(q[1], length), at(q[2], length));
    m.tri(at(q[0], length), at(q[2], length), at(q[3], length));
  }
  return m;
}

}  // namespace

// Extrusion classes by exact profile congruence, not by the key alone. Two prisms along y, r = 1/4:
// a step (cross-section [0,4]x[0,1] with [2,4]x[1,9/8] on top) and a fin ([0,4]x[0,1] with a wall
// [2,17/8]x[1,2], moved by 10 along x). Near the step the profile is a "Z": a concave and a convex
// 90-degree line 1/8 apart, sharing the riser, their other faces going opposite ways. Near the fin
// top it is a cap: two convex lines 1/8 apart sharing the top, both walls going the same way (so
// are the fin's two vertical cap edge pairs at y = 0 and y = 4). At the fin base each side sees
// both concave lines, its floor going away from the other one. All of them have the same key (two
// 90-degree lines at squared distance 1/64), but no motion maps one kind onto another (the face
// shared by the two lines, or its absence, and the sides the other faces go to are kept by
// motions), so the exact engine has 4 extrusion classes, of 1 (step), 2 (fin base), 3 (fin top and
// cap edges) and 28 instances (the plain convex edges; computed once with `decompose`, 47 s, too
// slow for this suite). The key alone put the 6 into one class. Resolution 256 gives the exact
// classes (at 128 short edges fall below the class threshold).
TEST_CASE("voxel: extrusion classes by profile congruence (step and fin)", "[voxel][extrusion]") {
  const Rational e = Q(9, 8), w = Q(17, 8);
  const Mesh step = extruded({{Q(0), Q(0)}, {Q(2), Q(0)}, {Q(4), Q(0)}, {Q(4), Q(1)}, {Q(4), e}, {Q(2), e}, {Q(2), Q(1)}, {Q(0), Q(1)}},
                             {{{0, 1, 6, 7}}, {{1, 2, 3, 6}}, {{6, 3, 4, 5}}}, Q(4), Q(0));
  const Mesh fin = extruded({{Q(0), Q(0)}, {Q(2), Q(0)}, {w, Q(0)}, {Q(4), Q(0)}, {Q(4), Q(1)}, {w, Q(1)}, {w, Q(2)}, {Q(2), Q(2)},
                             {Q(2), Q(1)}, {Q(0), Q(1)}},
                            {{{0, 1, 8, 9}}, {{1, 2, 5, 8}}, {{2, 3, 4, 5}}, {{8, 5, 6, 7}}}, Q(4), Q(10));
  const Scene s = to_scene(merged({step, fin}));
  const Features f = extract_features(s);
  REQUIRE(f.closed);
  REQUIRE(f.components == 2);
  const Decomposition v = voxel_decompose(s, voxel_options(s, 256, 2));
  const KindSummary E = summary(v, TileKind::Extrusion);
  CHECK(E.instances == 34);
  CHECK(E.class_sizes == std::vector<int>{1, 2, 3, 28});
}
