// Input layer (SPEC §2.1): exact rationals and mesh readers.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "microtiles/rational.hpp"
#include "microtiles/scene.hpp"

using namespace microtiles;
namespace fs = std::filesystem;

namespace {

std::string data_file(const std::string& name) { return std::string(MICROTILES_TEST_DATA) + "/" + name; }

struct TempDir {
  fs::path path;
  TempDir() : path(fs::temp_directory_path() / ("microtiles_test_io_" + std::to_string(::getpid()))) {
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

fs::path temp_dir() {
  static TempDir dir;
  return dir.path;
}

std::string write_temp(const std::string& name, const std::string& bytes) {
  fs::path p = temp_dir() / name;
  std::ofstream out(p, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return p.string();
}

Rational Q(long p, long q = 1) {
  Rational r(p, q);
  r.canonicalize();
  return r;
}

// Little/big endian writers.
template <class T>
void put(std::string& s, T v, bool big = false) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  s.append(reinterpret_cast<const char*>(b), sizeof(T));
}

// The cube [0.5, 2]^3: vertex i has x = bit 0, y = bit 1, z = bit 2; outward quads.
const int kCubeQuads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
float cube_coord(int i, int axis) { return (i >> axis) & 1 ? 2.0f : 0.5f; }

std::set<Vec3> expected_cube_vertices() {
  std::set<Vec3> s;
  for (int i = 0; i < 8; ++i)
    s.insert(Vec3(i & 1 ? Q(2) : Q(1, 2), i & 2 ? Q(2) : Q(1, 2), i & 4 ? Q(2) : Q(1, 2)));
  return s;
}

std::set<Vec3> vertex_set(const Scene& s) { return std::set<Vec3>(s.vertices().begin(), s.vertices().end()); }

// 6 * signed volume = sum a . (b x c); the cube has volume (3/2)^3 = 27/8.
Rational six_volume(const Scene& s) {
  Rational v = 0;
  for (const auto& t : s.triangles()) {
    const auto& V = s.vertices();
    v += dot(V[t[0]], cross(V[t[1]], V[t[2]]));
  }
  return v;
}

void check_cube(const Scene& s) {
  CHECK(s.vertices().size() == 8);
  CHECK(s.triangles().size() == 12);
  CHECK(vertex_set(s) == expected_cube_vertices());
  CHECK(s.dropped_degenerate() == 0);
  CHECK(six_volume(s) == Q(6 * 27, 8));  // faces keep their outward orientation
  for (const auto& t : s.triangles())
    CHECK_FALSE(cross(s.vertices()[t[1]] - s.vertices()[t[0]], s.vertices()[t[2]] - s.vertices()[t[0]]).is_zero());
}

std::string binary_stl_cube() {
  std::string s(80, ' ');
  s.replace(0, 10, "solid cube");  // a binary header may start with "solid" too
  put<uint32_t>(s, 12);
  for (const auto& q : kCubeQuads) {
    const int tri[2][3] = {{q[0], q[1], q[2]}, {q[0], q[2], q[3]}};
    for (const auto& t : tri) {
      for (int k = 0; k < 3; ++k) put<float>(s, 0.0f);  // normal
      for (int v : t)
        for (int a = 0; a < 3; ++a) put<float>(s, cube_coord(v, a));
      put<uint16_t>(s, 0);
    }
  }
  return s;
}

std::string binary_ply_cube(bool big, bool doubles, int claimed_vertices = 8) {
  std::string s = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\ncomment test cube\nelement vertex " + std::to_string(claimed_vertices) + "\n";
  const char* t = doubles ? "double" : "float";
  s += std::string("property ") + t + " x\nproperty " + t + " y\nproperty uchar red\nproperty " + t + " z\n";
  s += "element face 6\nproperty list uchar int vertex_index\nproperty list uchar float texcoord\n";
  s += "property short flags\nend_header\n";
  for (int i = 0; i < 8; ++i) {
    for (int a = 0; a < 3; ++a) {
      if (a == 2) put<uint8_t>(s, 200, big);
      if (doubles) put<double>(s, cube_coord(i, a), big);
      else put<float>(s, cube_coord(i, a), big);
    }
  }
  for (const auto& q : kCubeQuads) {
    put<uint8_t>(s, 4, big);
    for (int v : q) put<int32_t>(s, v, big);
    put<uint8_t>(s, 2, big);
    put<float>(s, 0.25f, big);
    put<float>(s, 0.75f, big);
    put<int16_t>(s, -3, big);
  }
  return s;
}

}  // namespace

// --------------------------------------------------------------------------------------------
TEST_CASE("parse_rational is exact", "[io][rational]") {
  CHECK(parse_rational("0.6") == Q(3, 5));
  CHECK(parse_rational("1e-3") == Q(1, 1000));
  CHECK(parse_rational("12") == Q(12));
  CHECK(parse_rational("-0.25") == Q(-1, 4));
  CHECK(parse_rational("3/4") == Q(3, 4));
  CHECK(parse_rational("-6/8") == Q(-3, 4));
  CHECK(parse_rational("+.5E2") == Q(50));
  CHECK(parse_rational("1.5e+2") == Q(150));
  CHECK(parse_rational("2.") == Q(2));
  CHECK(parse_rational("0.1") == Q(1, 10));
  CHECK(parse_rational("-0") == Q(0));
  CHECK(parse_rational("1.25E-1") == Q(1, 8));
  CHECK(parse_rational("0.016") == Q(2, 125));
  // 0.1 as a double is not 1/10: the parser never goes through double.
  CHECK(parse_rational("0.1") != Rational(0.1));
  CHECK(parse_rational("123456789012345678901234567890") ==
        Rational(mpz_class("123456789012345678901234567890")));

  for (const char* bad : {"", " ", "nan", "NaN", "inf", "-inf", "Infinity", "abc", "1/0", "1e", ".", "-",
                          "1.2.3", "--1", "0x10", "1/2/3", "1.5/2", "3/-4", "1e5.5", "1,5", "e5", "/3"}) {
    INFO("input: '" << bad << "'");
    CHECK_FALSE(parse_rational(bad).has_value());
  }
}

TEST_CASE("to_string, exact_sqrt, canonical_direction", "[io][rational]") {
  CHECK(to_string(Rational(6, 4)) == "3/2");
  CHECK(to_string(Q(5)) == "5");
  CHECK(to_string(Q(-1, 2)) == "-1/2");
  CHECK(to_string(Q(0)) == "0");
  CHECK(to_string(Rational(10, 5)) == "2");

  CHECK(exact_sqrt(Q(9, 4)) == Q(3, 2));
  CHECK(exact_sqrt(Rational(18, 8)) == Q(3, 2));  // not canonical on input
  CHECK(exact_sqrt(Q(0)) == Q(0));
  CHECK(exact_sqrt(Q(1, 10000)) == Q(1, 100));
  CHECK_FALSE(exact_sqrt(Q(2)).has_value());
  CHECK_FALSE(exact_sqrt(Q(1, 2)).has_value());
  CHECK_FALSE(exact_sqrt(Q(-4)).has_value());

  CHECK(canonical_direction(Vec3(Q(1, 2), Q(-1, 3), Q(0))) == Vec3(Q(3), Q(-2), Q(0)));
  CHECK(canonical_direction(Vec3(Q(-2), Q(4), Q(-6))) == Vec3(Q(1), Q(-2), Q(3)));
  CHECK(canonical_direction(Vec3(Q(0), Q(-3, 4), Q(3, 2))) == Vec3(Q(0), Q(1), Q(-2)));
  CHECK(canonical_direction(Vec3(Q(0), Q(0), Q(-5, 7))) == Vec3(Q(0), Q(0), Q(1)));
  CHECK(canonical_direction(Vec3()).is_zero());
}

// --------------------------------------------------------------------------------------------
TEST_CASE("unit cube in every format gives the same scene", "[io][formats]") {
  SECTION("OFF with quads") { check_cube(Scene::load(data_file("cube_quads.off"))); }
  SECTION("OBJ with v/vt/vn forms and negative indices") { check_cube(Scene::load(data_file("cube.obj"))); }
  SECTION("ASCII PLY with extra properties") { check_cube(Scene::load(data_file("cube_ascii.ply"))); }
  SECTION("ASCII STL") { check_cube(Scene::load(data_file("cube_ascii.stl"))); }
  SECTION("binary STL (header starting with 'solid')") {
    std::string bytes = binary_stl_cube();
    REQUIRE(bytes.size() == 84 + 50 * 12);
    check_cube(Scene::load(write_temp("cube_bin.stl", bytes)));
    // Content detection without the extension.
    check_cube(Scene::load(write_temp("cube_bin_noext", bytes)));
  }
  SECTION("binary little-endian PLY, float") {
    check_cube(Scene::load(write_temp("cube_le.ply", binary_ply_cube(false, false))));
  }
  SECTION("binary big-endian PLY, double") {
    check_cube(Scene::load(write_temp("cube_be.ply", binary_ply_cube(true, true))));
  }
  SECTION("path() is the path given") {
    const std::string p = data_file("cube_quads.off");
    CHECK(Scene::load(p).path() == p);
  }
}

TEST_CASE("decimal text is exact, binary floats are their exact values", "[io][exact]") {
  Scene off = Scene::load(data_file("tenth.off"));
  REQUIRE(off.vertices().size() == 3);
  CHECK(off.vertices()[0].x == Q(1, 10));

  // Binary STL float 0.1f = 13421773 * 2^-27.
  std::string stl(80, '\0');
  put<uint32_t>(stl, 1);
  for (int k = 0; k < 3; ++k) put<float>(stl, 0.0f);
  const float tri[3][3] = {{0.1f, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (const auto& v : tri)
    for (float c : v) put<float>(stl, c);
  put<uint16_t>(stl, 0);
  Scene s = Scene::load(write_temp("tenth.stl", stl));
  REQUIRE(s.vertices().size() == 3);
  const Rational x = s.vertices()[0].x;
  CHECK(x == Rational(mpz_class(13421773), mpz_class("134217728")));
  CHECK(x != Q(1, 10));

  // Binary PLY double 0.1 = 3602879701896397 * 2^-55.
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
      "property double z\nelement face 1\nproperty list uint8 uint32 vertex_indices\nend_header\n";
  const double dv[3][3] = {{0.1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (const auto& v : dv)
    for (double c : v) put<double>(ply, c);
  put<uint8_t>(ply, 3);
  for (uint32_t i = 0; i < 3; ++i) put<uint32_t>(ply, i);
  Scene p = Scene::load(write_temp("tenth.ply", ply));
  REQUIRE(p.vertices().size() == 3);
  CHECK(p.vertices()[0].x == Rational(mpz_class("3602879701896397"), mpz_class("36028797018963968")));
  CHECK(p.vertices()[0].x != Q(1, 10));
}

TEST_CASE("non-convex polygons are triangulated exactly", "[io][triangulation]") {
  SECTION("L-shaped hexagon in a tilted plane") {
    Scene s = Scene::load(data_file("l_hexagon.off"));
    REQUIRE(s.triangles().size() == 4);
    CHECK(s.vertices().size() == 6);
    // Twice the area vector of the hexagon (plane z = y, xy-projection of area 3): (0, -6, 6).
    Vec3 sum;
    for (const auto& t : s.triangles()) {
      const auto& V = s.vertices();
      Vec3 c = cross(V[t[1]] - V[t[0]], V[t[2]] - V[t[0]]);
      CHECK(sgn(c.z) > 0);  // every triangle keeps the polygon's orientation (no overlap/fold)
      CHECK(c.x == 0);
      CHECK(c.y == -c.z);
      sum = sum + c;
    }
    CHECK(sum == Vec3(Q(0), Q(-6), Q(6)));
    // No triangle contains the reflex corner (1,1,1) in its interior: all triangles lie in the L.
    for (const auto& t : s.triangles()) {
      Rational cx = 0, cy = 0;
      for (int v : t) {
        cx += s.vertices()[v].x / 3;
        cy += s.vertices()[v].y / 3;
      }
      CHECK_FALSE((cx > 1 && cy > 1));  // centroid outside the missing square
    }
  }
  SECTION("square with 180-degree vertices") {
    Scene s = Scene::load(data_file("collinear_square.off"));
    CHECK(s.vertices().size() == 6);  // every vertex is used
    REQUIRE(s.triangles().size() == 4);
    Rational area2 = 0;
    for (const auto& t : s.triangles()) {
      const auto& V = s.vertices();
      Rational z = cross(V[t[1]] - V[t[0]], V[t[2]] - V[t[0]]).z;
      CHECK(sgn(z) > 0);
      area2 += z;
    }
    CHECK(area2 == Q(8));
    CHECK(s.dropped_degenerate() == 0);
  }
  SECTION("non-planar polygon is rejected") {
    CHECK_THROWS_AS(Scene::load(data_file("nonplanar.off")), InputError);
    CHECK_THROWS_WITH(Scene::load(data_file("nonplanar.off")), Catch::Contains("non-planar"));
  }
  SECTION("self-intersecting polygon is rejected") {
    CHECK_THROWS_AS(Scene::load(data_file("bowtie.off")), InputError);
  }
}

TEST_CASE("cleaning: merge duplicates, drop degenerate triangles", "[io][cleaning]") {
  Scene d = Scene::load(data_file("duplicates.off"));
  CHECK(d.vertices().size() == 4);
  CHECK(d.triangles().size() == 2);
  CHECK(d.dropped_degenerate() == 0);

  Scene g = Scene::load(data_file("degenerate.off"));
  CHECK(g.triangles().size() == 1);
  CHECK(g.dropped_degenerate() == 2);
  CHECK(g.vertices().size() == 3);  // unreferenced vertices are not kept
  CHECK(vertex_set(g) == std::set<Vec3>{Vec3(Q(0), Q(0), Q(0)), Vec3(Q(1), Q(0), Q(0)), Vec3(Q(0), Q(1), Q(0))});

  // from_triangles applies the same cleaning.
  std::vector<Vec3> V = {Vec3(Q(0), Q(0), Q(0)), Vec3(Q(1), Q(0), Q(0)), Vec3(Q(0), Q(1), Q(0)),
                         Vec3(Q(1), Q(0), Q(0)), Vec3(Q(2), Q(0), Q(0))};
  // {2, 3, 0} is {2, 1, 0} after the merge: {0, 1, 2} reversed, a repeat.
  Scene f = Scene::from_triangles(V, {{0, 1, 2}, {2, 3, 0}, {0, 1, 4}, {0, 1, 3}});
  CHECK(f.vertices().size() == 3);
  CHECK(f.triangles().size() == 1);
  CHECK(f.dropped_degenerate() == 2);
  CHECK(f.dropped_duplicate() == 1);
  CHECK_THROWS_AS(Scene::from_triangles(V, {{0, 1, 5}}), InputError);
  CHECK_THROWS_AS(Scene::from_triangles(V, {{0, -1, 2}}), InputError);
  CHECK_THROWS_AS(Scene::from_triangles(V, {{0, 1, 4}}), InputError);  // nothing left
  CHECK_THROWS_AS(Scene::from_triangles({}, {}), InputError);
}

// S is a set of triangles: a repeat, in any vertex order or orientation and after the vertex
// merge, is dropped and counted apart from the degenerate ones.
TEST_CASE("cleaning: repeated triangles are dropped and counted", "[io][cleaning]") {
  std::vector<Vec3> V = {Vec3(Q(0), Q(0), Q(0)), Vec3(Q(1), Q(0), Q(0)), Vec3(Q(1), Q(1), Q(0)),
                         Vec3(Q(0), Q(1), Q(0)), Vec3(Q(1), Q(0), Q(0))};  // 4 repeats vertex 1
  // {0,1,2} four times: as is, rotated, reversed, and through the merged copy 4 of vertex 1.
  Scene s = Scene::from_triangles(V, {{0, 1, 2}, {0, 2, 3}, {1, 2, 0}, {2, 1, 0}, {0, 4, 2}});
  CHECK(s.triangles().size() == 2);
  CHECK(s.dropped_duplicate() == 3);
  CHECK(s.dropped_degenerate() == 0);
  CHECK(s.vertices().size() == 4);
  // The first occurrence is kept, with its orientation.
  CHECK(s.triangles()[0] == std::array<int, 3>{0, 1, 2});
  Scene d = Scene::load(data_file("duplicates.off"));  // merged vertices, distinct triangles
  CHECK(d.dropped_duplicate() == 0);
}

TEST_CASE("bad input throws InputError with a specific message", "[io][errors]") {
  CHECK_THROWS_WITH(Scene::load(data_file("truncated.off")),
                    Catch::Contains("truncated.off") && Catch::Contains("expected 8 vertices, got 5"));
  CHECK_THROWS_AS(Scene::load(data_file("nan.obj")), InputError);
  CHECK_THROWS_WITH(Scene::load(data_file("nan.obj")), Catch::Contains("line 2"));
  CHECK_THROWS_WITH(Scene::load(data_file("bad_index.off")), Catch::Contains("out of range"));
  CHECK_THROWS_WITH(Scene::load(data_file("bad_index.obj")), Catch::Contains("out of range"));
  CHECK_THROWS_AS(Scene::load(data_file("does_not_exist.off")), InputError);
  CHECK_THROWS_WITH(Scene::load(data_file("only_degenerate.off")), Catch::Contains("no non-degenerate triangles"));
  CHECK_THROWS_AS(Scene::load(data_file("unknown.txt")), InputError);
  CHECK_THROWS_AS(Scene::load(write_temp("empty.off", "")), InputError);
  CHECK_THROWS_AS(Scene::load(write_temp("nofaces.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n")), InputError);
  CHECK_THROWS_AS(Scene::load(write_temp("inf.off", "OFF\n3 1 0\n0 0 0\ninf 0 0\n0 1 0\n3 0 1 2\n")),
                  InputError);
  CHECK_THROWS_AS(Scene::load(temp_dir().string()), InputError);  // a directory

  // Binary PLY whose header claims more vertices than the data holds.
  std::string lying = binary_ply_cube(false, false, 100);
  CHECK_THROWS_WITH(Scene::load(write_temp("lying.ply", lying)),
                    Catch::Contains("truncated") && Catch::Contains("expected 100 vertices"));
  // ... and one cut short in the face list.
  std::string cut = binary_ply_cube(false, false);
  cut.resize(cut.size() - 7);
  CHECK_THROWS_WITH(Scene::load(write_temp("cut.ply", cut)), Catch::Contains("expected 6 faces, got 5"));

  // Binary STL whose count is larger than the data.
  std::string stl = binary_stl_cube();
  const uint32_t lie = 13;
  std::memcpy(&stl[80], &lie, 4);
  CHECK_THROWS_WITH(Scene::load(write_temp("lying.stl", stl)), Catch::Contains("13 triangles"));
  // ... and a NaN coordinate in binary STL.
  std::string nan_stl = binary_stl_cube();
  const float qnan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan_stl[84 + 12], &qnan, 4);
  CHECK_THROWS_WITH(Scene::load(write_temp("nan.stl", nan_stl)), Catch::Contains("NaN"));
  // Truncated ASCII STL.
  CHECK_THROWS_AS(Scene::load(write_temp("cut_ascii.stl", "solid x\nfacet normal 0 0 1\n outer loop\n"
                                                            "  vertex 0 0 0\n  vertex 1 0 0\n")),
                  InputError);
  // PLY index out of range.
  CHECK_THROWS_WITH(
      Scene::load(write_temp("badidx.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                           "property float y\nproperty float z\nelement face 1\n"
                                           "property list uchar int vertex_indices\nend_header\n"
                                           "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n")),
      Catch::Contains("out of range"));
}

TEST_CASE("tolerated format variants", "[io][formats]") {
  const Vec3 a(Q(0), Q(0), Q(0)), b(Q(1), Q(0), Q(0)), c(Q(0), Q(1, 3), Q(0));
  const std::set<Vec3> tri{a, b, c};
  auto check = [&](const std::string& name, const std::string& text) {
    INFO(name);
    Scene s = Scene::load(write_temp(name, text));
    CHECK(s.triangles().size() == 1);
    CHECK(vertex_set(s) == tri);
  };
  check("coff.off", "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1/3 0 0 0 255 255\n3 0 1 2 9 9 9\n");
  check("noff.off", "# leading comment\nNOFF 4 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 0.333333333333333333 0 0 0 1\n"
                    "0 1/3 0 0 0 1\n3 0 1 3\n");  // the decimal vertex is not 1/3; it stays unreferenced
  check("crlf.off", "OFF\r\n3 1 0\r\n0 0 0\r\n1 0 0\r\n0 1/3 0\r\n3 0 1 2\r\n");
  check("color.obj", "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1/3 0 0 0 1\nf 1 2 3\n");
  check("weight.obj", "v 0 0 0 2\nv 2 0 0 2\nv 0 2/3 0 2\nf 1 2 \\\n 3\n");
  check("crlf.ply", "ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty double x\r\nproperty double y\r\n"
                    "property double z\r\nelement face 1\r\nproperty list uchar uint vertex_index\r\n"
                    "end_header\r\n0 0 0\r\n1 0 0\r\n0 1/3 0\r\n3 0 1 2\r\n");
  check("multi.stl", "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1/3 0\n"
                     "endloop\nendfacet\nendsolid a\n");
}
