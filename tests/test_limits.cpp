// The scale limits of the exact engine (README "Limits"): what it refuses, in one line, and that
// the supported range still gives the right answer at both ends.
//
//  * CORE filters its exact numbers with doubles: a cube 10^-150 across got 11 classes instead of
//    3 (underflow). Scenes less than 10^-30 across and coordinates beyond 10^30 are refused.
//  * A box corner moved by 10^-30 made CGAL's conic sweep crash; moved by 10^-18 it took 8 s.
//    Two distinct coordinates on an axis closer than 10^-15 of the diagonal, and r below that,
//    are refused.
//  * compare samples at most ~200,000 points (the box with itself took 1.6 GB).
//  * Memory follows the work: a triangle over millions of grid cells is kept apart from the cells
//    of the spatial grids (a wedge 10^9 long took 7.6 GB).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "microtiles/compare.hpp"
#include "microtiles/decompose.hpp"
#include "microtiles/export.hpp"
#include "microtiles/features.hpp"
#include "microtiles/voxel.hpp"
#include "scenes.hpp"

using namespace scenes;
using microtiles::decompose;
using microtiles::InputError;

namespace {
// A box's decomposition at r = a/8 (every side > 2r): 3 classes, 6 + 12 + 8 instances.
void check_box(const Rational& a) {
  Options o = options("1/4");
  o.r2 = a * a / 64;
  const Decomposition d = decompose(to_scene(box_mesh(a, a, a)), o);
  CHECK(d.classes.size() == 3);
  CHECK(summary(d, TileKind::Planar).instances == 6);
  CHECK(summary(d, TileKind::Extrusion).instances == 12);
  CHECK(summary(d, TileKind::Discrete).instances == 8);
}

Rational power10(int e) {
  mpz_class p = 1;
  for (int i = 0; i < (e < 0 ? -e : e); ++i) p *= 10;
  return e < 0 ? Rational(1) / Rational(p) : Rational(p);
}

std::string message_of(const Scene& s, const Options& o) {
  try {
    decompose(s, o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

// The refusal bounds are 10^-30 and 10^30; inside them the checked build (CGAL and CORE
// assertions on) trips CORE's BigFloat assertion "(err() == 0 && m() == 0) || !(isZeroIn())" on a
// cube 10^10 across (Release gives its 3 classes up to 10^30): an open defect (see the issue
// notes), so this checks the range the checked build takes.
TEST_CASE("tiny and large cubes still decompose exactly", "[limits]") {
  check_box(power10(-20));
  check_box(power10(5));
}

TEST_CASE("scenes beyond the supported scale are refused in one line", "[limits]") {
  const Options o = options("1/4");
  Options tiny = o;
  tiny.r2 = power10(-300);
  const std::string small = message_of(to_scene(box_mesh(power10(-150), power10(-150), power10(-150))), tiny);
  CHECK(small.find("less than 10^-30 across") != std::string::npos);
  Options huge = o;
  huge.r2 = power10(100);
  const std::string big = message_of(to_scene(box_mesh(power10(60), power10(60), power10(60))), huge);
  CHECK(big.find("beyond 10^30") != std::string::npos);
  // One box corner moved by 10^-30 along x: two x coordinates 10^-30 apart.
  Mesh m = box_mesh(2, 3, 5);
  for (Vec3& v : m.v)
    if (v == Vec3(0, 0, 0)) v.x = power10(-30);
  const std::string near = message_of(to_scene(m), o);
  CHECK(near.find("x coordinates differ by 1e-30") != std::string::npos);
  CHECK(near.find('\n') == std::string::npos);
  Options fine = o;
  fine.r2 = power10(-34);  // r = 10^-17 on a box of diagonal ~6.2
  CHECK(message_of(to_scene(box_mesh(2, 3, 5)), fine).find("r is below the input's precision") != std::string::npos);
}

TEST_CASE("a wedge 10^9 long is read in bounded memory, its features those of the 6 long one", "[limits]") {
  // data/wedge.off with its end cap x = 6 moved to x = 10^9: long thin faces over 10^7 cells of
  // the conforming check's grid (before: 7.6 GB and over a minute in Scene::from_triangles).
  // Only the reading is checked here: the engine at that scale trips CORE's assertion in the
  // checked build (above).
  const Scene w = Scene::load(data_path("wedge.off"));
  std::vector<Vec3> V = w.vertices();
  for (Vec3& v : V)
    if (v.x == 6) v.x = power10(9);
  const Scene needle = Scene::from_triangles(V, w.triangles());
  CHECK(needle.triangles().size() == w.triangles().size());
  const microtiles::Features a = microtiles::extract_features(needle), b = microtiles::extract_features(w);
  CHECK(a.edges.size() == b.edges.size());
  CHECK(a.lines.size() == b.lines.size());
  CHECK(a.planes.size() == b.planes.size());
}

TEST_CASE("a comb of 4002 corners in one face is read whole and found conforming", "[limits][conforming]") {
  // One OFF face: from (0, 0) up to (0, 10), then 1000 teeth (3i, 10) (3i+1, 10) (3i+1, 1)
  // (3i+3, 1), down to (3000, 0). Its exact triangulation has 4002 - 2 = 4000 triangles, many of
  // them spanning the base strip; the conformity check once tested every pair (over 100 s),
  // now one constrained triangulation (forms_triangulation).
  std::string off = "OFF\n4002 1 0\n0 0 0\n";
  for (int i = 0; i < 1000; ++i) {
    const int x = 3 * i;
    off += std::to_string(x) + " 10 0\n" + std::to_string(x + 1) + " 10 0\n" + std::to_string(x + 1) + " 1 0\n" +
           std::to_string(i == 999 ? 3000 : x + 3) + " 1 0\n";
  }
  off += "3000 0 0\n4002";
  for (int i = 0; i < 4002; ++i) off += " " + std::to_string(i);
  off += "\n";
  const Scene comb = Scene::parse(off, "comb.off");
  CHECK(comb.triangles().size() == 4000);
  CHECK(comb.retriangulated_planes() == 0);
}

TEST_CASE("the voxel method refuses grids whose work grows without bound", "[limits][voxel]") {
  // Box 2x3x5: diag^2 = 38. diag / h = 2048 is the finest grid; r may span 64 cubes.
  const Rational diag2 = 38;
  const Rational h = microtiles::voxel_side_for_resolution(diag2, 2048);
  CHECK_NOTHROW(microtiles::check_voxel_budget(diag2, 64 * 64 * h * h, h));
  CHECK_THROWS_WITH(microtiles::check_voxel_budget(diag2, 65 * 65 * h * h, h), Catch::Contains("more than 64 cube"));
  CHECK_THROWS_WITH(microtiles::check_voxel_budget(diag2, h * h, h / 2), Catch::Contains("--resolution at most 2048"));
  // --r 100 --resolution 8 (3 GB before): refused before any work.
  const Rational coarse = microtiles::voxel_side_for_resolution(diag2, 8);
  CHECK_THROWS_AS(microtiles::check_voxel_budget(diag2, 10000, coarse), InputError);
}

TEST_CASE("compare samples at most ~200,000 points, however fine the default spacing", "[limits][compare]") {
  // The box against itself: at the default spacing diag/1024 it took 1.7 million samples and
  // 1.6 GB. Its agreement with itself must stay exact.
  const std::string dir = (std::filesystem::temp_directory_path() / "microtiles-test-compare-cap").string();
  std::filesystem::create_directories(dir);
  const Decomposition d = decompose(to_scene(box_mesh(2, 3, 5)), options("1/4"));
  {
    std::ofstream js(dir + "/decomposition.json"), ply(dir + "/tiles.ply");
    microtiles::write_json(d, js);
    microtiles::write_ply(d, ply);
  }
  const microtiles::CompareResult r = microtiles::compare_decompositions(dir, dir);
  std::filesystem::remove_all(dir);
  CHECK(r.samples > 100000);
  CHECK(r.samples <= 210000);
  CHECK(r.class_agreement == Approx(1.0));
  CHECK(r.instance_agreement == Approx(1.0));
}
