// Input layer (SPEC §2.1): exact rationals and mesh readers.
#include <catch2/catch.hpp>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "fuzz/entry_points.hpp"
#include "microtiles/queries.hpp"
#include "microtiles/rational.hpp"
#include "microtiles/render.hpp"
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

// --------------------------------------------------------------------------------------------
// Hostile input (issue 28): bad input is an InputError of one line, never a crash, a hang, an
// unbounded allocation or an internal error.

namespace {

// The InputError's message, or what happened instead.
std::string input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not an InputError: ") + e.what();
  }
  return "no error";
}

// Runs f(); should it block on the FIFO (opened or read), a writer opens and closes it after 5 s,
// so that the reader sees end of file and the test fails instead of hanging.
std::string input_error_with_fifo(const std::string& fifo, const std::function<void()>& f) {
  std::atomic<bool> done{false};
  std::thread watchdog([&] {
    for (int i = 0; i < 50 && !done; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (done) return;
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
  });
  const std::string msg = input_error(f);
  done = true;
  watchdog.join();
  return msg;
}

std::string make_fifo(const std::string& name) {
  const fs::path p = temp_dir() / name;
  fs::remove(p);
  REQUIRE(::mkfifo(p.c_str(), 0600) == 0);
  return p.string();
}

std::string make_symlink(const std::string& name, const std::string& target) {
  const fs::path p = temp_dir() / name;
  fs::remove(p);
  fs::create_symlink(target, p);
  return p.string();
}

std::string make_dir(const std::string& name) {
  const fs::path p = temp_dir() / name;
  fs::create_directories(p);
  return p.string();
}

// A minimal tiles.ply (SPEC §4): one triangle of instance 0, class 0.
std::string tiles_ply(const std::string& vertex_count = "3", const std::string& face = "3 0 1 2") {
  return "ply\nformat ascii 1.0\nelement vertex " + vertex_count +
         "\nproperty float x\nproperty float y\nproperty float z\n"
         "element face 1\nproperty list uchar int vertex_indices\nproperty int instance\nproperty int class\n"
         "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
         "0 0 0\n1 0 0\n0 1 0\n" + face + " 0 0 10 20 30\n";
}

std::string read_tiles(const std::string& bytes) {
  return input_error([&] {
    TriangleSoup soup;
    read_tiles_ply_bytes(bytes, "t.ply", soup);
  });
}

bool one_line(const std::string& s) { return s.find('\n') == std::string::npos && s.find('\r') == std::string::npos; }

}  // namespace

TEST_CASE("hostile: a directory, FIFO or device is refused before it is read", "[io][hostile]") {
  // Every mesh format goes through the same check, before the format is even looked at.
  for (const std::string ext : {".off", ".obj", ".ply", ".stl"}) {
    INFO(ext);
    const std::string dir = make_dir("a_directory" + ext);
    CHECK_THAT(input_error([&] { Scene::load(dir); }), Catch::Contains("is a directory"));
    const std::string fifo = make_fifo("fifo" + ext);
    const auto t0 = std::chrono::steady_clock::now();
    CHECK_THAT(input_error_with_fifo(fifo, [&] { Scene::load(fifo); }), Catch::Contains("is a FIFO"));
    CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(2));  // refused, not waited on
    // /dev/zero was read for 2.1 GB before "unknown format".
    const std::string zero = make_symlink("zero" + ext, "/dev/zero");
    CHECK_THAT(input_error([&] { Scene::load(zero); }), Catch::Contains("is a device"));
  }
  CHECK_THAT(input_error([] { Scene::load("/dev/null"); }), Catch::Contains("is a device"));
  CHECK_THAT(input_error([] { read_input_file("/dev/zero"); }), Catch::StartsWith("/dev/zero: cannot read: is a device"));
  CHECK_THAT(input_error([] { Scene::load(data_file("does_not_exist.off")); }), Catch::Contains("no such file"));

  // Larger than kMaxInputBytes (a sparse file: no disk used): refused before reading.
  const fs::path big = temp_dir() / "big.off";
  { std::ofstream(big) << "OFF\n"; }
  fs::resize_file(big, kMaxInputBytes + 1);
  CHECK_THAT(input_error([&] { Scene::load(big.string()); }), Catch::Contains("too large") && Catch::Contains("1024 MiB"));
  fs::remove(big);

  if (::geteuid() != 0) {  // root reads anything
    const std::string locked = write_temp("locked.off", "OFF\n");
    fs::permissions(locked, fs::perms::none);
    CHECK_THAT(input_error([&] { Scene::load(locked); }), Catch::Contains("permission denied"));
  }
}

TEST_CASE("hostile: tiles.ply that is a directory, FIFO or device", "[io][hostile][render]") {
  const std::string d = make_dir("render_fifo");
  const std::string fifo = make_fifo("render_fifo/tiles.ply");
  CHECK_THAT(input_error_with_fifo(fifo, [&] { load_render_input(d); }), Catch::Contains("is a FIFO"));
  // Given directly, a FIFO is not sniffed as a tiles.ply (that would block): the mesh reader refuses it.
  CHECK_THAT(input_error_with_fifo(fifo, [&] { load_render_input(fifo); }), Catch::Contains("is a FIFO"));
  const std::string d2 = make_dir("render_dir");
  make_dir("render_dir/tiles.ply");
  CHECK_THAT(input_error([&] { load_render_input(d2); }), Catch::Contains("is a directory"));
  // render /dev/zero: exit 3 at 3.1 GB before.
  CHECK_THAT(input_error([] { load_render_input("/dev/zero"); }), Catch::Contains("is a device"));
  // A decomposition.json beside tiles.ply that is a FIFO (the legend) is refused as well.
  const std::string d3 = make_dir("render_legend_fifo");
  { std::ofstream(fs::path(d3) / "tiles.ply") << tiles_ply(); }
  const std::string legend = make_fifo("render_legend_fifo/decomposition.json");
  CHECK_THAT(input_error_with_fifo(legend, [&] { load_render_input(d3); }), Catch::Contains("is a FIFO"));
  fs::remove(legend);
  CHECK(load_render_input(d3).triangles.size() == 1);  // the same folder reads once it is gone
}

TEST_CASE("hostile: decomposition.json missing, not a file, or malformed", "[io][hostile][queries]") {
  const std::string missing = (temp_dir() / "no_such_folder").string();
  std::string m = input_error([&] { read_decomposition(missing); });
  CHECK_THAT(m, Catch::Contains("no such directory") && Catch::Contains("microtiles decompose"));
  const std::string file = write_temp("not_a_folder", "x");
  CHECK_THAT(input_error([&] { read_decomposition(file); }), Catch::Contains("is not a directory"));
  const std::string empty = make_dir("decomp_empty");
  CHECK_THAT(input_error([&] { read_decomposition(empty); }),
             Catch::Contains("decomposition.json: no such file") && Catch::Contains("microtiles decompose"));
  const std::string as_dir = make_dir("decomp_dir");
  make_dir("decomp_dir/decomposition.json");  // exit 3 ("internal") before
  CHECK_THAT(input_error([&] { read_decomposition(as_dir); }), Catch::Contains("is a directory"));
  const std::string as_fifo = make_dir("decomp_fifo");
  const std::string fifo = make_fifo("decomp_fifo/decomposition.json");
  CHECK_THAT(input_error_with_fifo(fifo, [&] { read_decomposition(as_fifo); }), Catch::Contains("is a FIFO"));
  const std::string as_dev = make_dir("decomp_dev");
  make_symlink("decomp_dev/decomposition.json", "/dev/zero");
  CHECK_THAT(input_error([&] { read_decomposition(as_dev); }), Catch::Contains("is a device"));

  // Malformed text: a message of our own, no "[json.exception.parse_error.101]".
  auto text = [](const std::string& t) { return input_error([&] { read_decomposition_text(t, "d.json"); }); };
  m = text("{not json");
  CHECK(m == "d.json: not valid JSON (at byte 3)");
  m = text("");
  CHECK_THAT(m, Catch::StartsWith("d.json: not valid JSON"));
  CHECK_THAT(text(std::string(100000, '[')), Catch::Contains("nested deeper than 64 levels"));
  // Integers beyond int are refused, not truncated (2^32 would have read as 0).
  const std::string id = R"({"id":0,"rotation":[["1","0","0"],["0","1","0"],["0","0","1"]],"translation":["0","0","0"]})";
  m = text(R"({"transforms":[)" + id + R"(],"instances":[{"id":4294967296,"class":0,"kind":"planar"}],"classes":[]})");
  CHECK_THAT(m, Catch::Contains("instance 0 id is out of range"));
  // Exact numbers beyond the limits (RationalLimits) say so.
  m = text(R"({"transforms":[{"id":0,"rotation":[["1","0","0"],["0","1","0"],["0","0","1"]],"translation":["1e5000","0","0"]}]})");
  CHECK_THAT(m, Catch::Contains("out of the supported range"));
  for (const std::string& msg : {m, text("{not json"), text("{\"transforms\": 3}"), text("[1,\n2")}) {
    INFO(msg);
    CHECK(one_line(msg));
    CHECK_THAT(msg, !Catch::Contains("json.exception"));
  }
}

// microtiles/2's compact form read back: a damaged one is a one-line error naming what is wrong,
// and one that would expand beyond the reader's limit is refused before the expansion starts.
TEST_CASE("decomposition.json: damaged or hostile compact F_o is refused", "[io][hostile]") {
  auto text = [](const std::string& t) { return input_error([&] { read_decomposition_text(t, "d.json"); }); };
  const std::string id = R"({"id":0,"rotation":[["1","0","0"],["0","1","0"],["0","0","1"]],"translation":["0","0","0"]})";
  const std::string shift = R"({"id":1,"rotation":[["1","0","0"],["0","1","0"],["0","0","1"]],"translation":["2","0","0"]})";
  // Two unit translates: τ_0 = instance 0, G = {id}, C_1 = the shift by 2. Expanded: F_o(0) =
  // {id, +2}, F_o(1) = {id, -2} (a motion the file does not hold, appended in sorted order).
  auto file = [&](const std::string& inst0, const std::string& cls, const std::string& adjacency = "[]") {
    return R"({"format":"microtiles/2","transforms":[)" + id + "," + shift + R"(],"instances":[{"id":0,"class":0,"kind":"discrete",)" +
           inst0 + R"(},{"id":1,"class":0,"kind":"discrete","canonical":1},{"id":2,"class":1,"kind":"planar"}],"classes":[{"id":0,"kind":"discrete","instances":[0,1],)" +
           cls + R"(},{"id":1,"kind":"planar","instances":[2]}],"adjacency":)" + adjacency + "}";
  };
  const std::string good_class = R"("representative":0,"stabilizer":[0],"docking":[[2,-1]])";
  const Decomposition d = microtiles::read_decomposition_text(file(R"("canonical":0)", good_class,
                                                                  R"([{"instances":[0,2],"carrier":0}])"), "d.json");
  REQUIRE(d.motions.size() == 3);  // identity, then by value: t = (-2, 0, 0) before (2, 0, 0)
  CHECK(d.motions[1].t.x == -2);
  CHECK(d.motions[2].t.x == 2);
  CHECK(d.instances[0].motions == std::vector<int>{0, 2});
  CHECK(d.instances[0].images == std::vector<int>{0, 1});
  CHECK(d.instances[1].motions == std::vector<int>{0, 1});
  CHECK(d.instances[1].images == std::vector<int>{1, 0});
  CHECK(d.instances[1].canonical == 2);
  // The site of (0, 2): the identity docks at 2 itself, the shift (slot j = 1) says -1.
  CHECK(d.adjacency[0].images == std::vector<int>{2, -1});

  CHECK_THAT(text(file(R"("canonical":1)", good_class)), Catch::Contains("canonical motion of its representative is not the identity"));
  CHECK_THAT(text(file(R"("canonical":7)", good_class)), Catch::Contains("instance 0 refers to transform 7"));
  CHECK_THAT(text(file(R"("canonical":0)", R"("representative":1,"stabilizer":[0])")), Catch::Contains("not its first instance"));
  CHECK_THAT(text(file(R"("canonical":0)", R"("representative":0,"stabilizer":[1])")), Catch::Contains("stabilizer lacks the identity"));
  CHECK_THAT(text(file(R"("canonical":0)", R"("representative":0,"stabilizer":[0],"docking":[[2]])")),
             Catch::Contains("docking table of 1 entries for 2 motions"));
  CHECK_THAT(text(file(R"("canonical":0)", good_class, R"([{"instances":[0,2],"carrier":3}])")),
             Catch::Contains("names carrier 3 of class 0 (it has 1)"));
  CHECK_THAT(text(file(R"("canonical":0,"transforms":[0,1],"images":[1,0])", good_class)),
             Catch::Contains("its transforms and images differ from its compact form"));
  CHECK_THAT(text(file(R"("transforms":[0])", R"("representative":0,"stabilizer":[0])")),
             Catch::Contains("instance 0 has no canonical motion"));

  // 20000 instances of one class: 4e8 list entries from a 1 MB file, refused at once.
  std::string many = R"({"format":"microtiles/2","transforms":[)" + id + R"(],"instances":[)";
  std::string ids;
  for (int i = 0; i < 20000; ++i) {
    many += (i ? "," : "") + std::string(R"({"id":)") + std::to_string(i) + R"(,"class":0,"kind":"discrete","canonical":0})";
    ids += (i ? "," : "") + std::to_string(i);
  }
  many += R"(],"classes":[{"id":0,"kind":"discrete","instances":[)" + ids + R"(],"representative":0,"stabilizer":[0]}]})";
  CHECK_THAT(text(many), Catch::Contains("expands to 400000000 list entries, more than the reader's limit"));
}

TEST_CASE("hostile: header counts are checked against the file before allocating", "[io][hostile]") {
  // tiles.ply: `element vertex 2147483648` was reserved as is (bad_alloc, exit 3).
  CHECK(read_tiles(tiles_ply()) == "no error");
  CHECK_THAT(read_tiles(tiles_ply("2147483648")),
             Catch::Contains("the header claims 2147483648 'vertex' elements, the file has room for at most"));
  CHECK_THAT(read_tiles(tiles_ply("99999999999999999999")), Catch::Contains("malformed element line"));
  // ... the same through the render input (sniffed as a tiles.ply by its `class` property).
  const std::string lying = write_temp("lying_tiles.ply", tiles_ply("2147483648"));
  CHECK_THAT(input_error([&] { load_render_input(lying); }), Catch::Contains("header claims 2147483648"));
  // Binary: 3 floats per vertex, 4 bytes each.
  std::string bin =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2147483648\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nproperty int class\nend_header\n";
  bin += std::string(36, '\0');
  CHECK_THAT(read_tiles(bin), Catch::Contains("room for at most 3"));
  // A list length beyond what is left, and an element with no data at all (skipped, whatever its count).
  CHECK_THAT(read_tiles(tiles_ply("3", "4000000000 0 1 2")), Catch::Contains("bad list length"));
  std::string empty_elements = tiles_ply();
  empty_elements.insert(empty_elements.find("end_header"), "element nothing 9999999999999999999\n");
  CHECK(read_tiles(empty_elements) == "no error");

  // Mesh readers: OFF reserves no more vertices than the bytes left can hold (6 per vertex).
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_THAT(input_error([] { Scene::parse("OFF\n2000000000 2000000000 0\n0 0 0\n", "l.off"); }),
             Catch::Contains("truncated file: expected 2000000000 vertices, got 1"));
  CHECK_THAT(input_error([] { Scene::parse("OFF\n3 1000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "l.off"); }),
             Catch::Contains("expected 1000 faces, got 1"));
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(1));
  // Binary PLY: a vertex element with a list property was only bounded by the bytes left (96
  // bytes of Vec3 reserved per byte of file); now by the list's count (1 byte) + x, y, z (12).
  std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\n"
                    "property float y\nproperty float z\nproperty list uchar float extra\n"
                    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  ply += std::string(130, '\0');
  CHECK_THAT(input_error([&] { Scene::parse(ply, "l.ply"); }),
             Catch::Contains("expected 2000000000 vertices, got 10"));
}

TEST_CASE("hostile: numbers have bounded digits and exponents", "[io][rational][hostile]") {
  auto range = [](const std::string& t) {
    RationalParse why = RationalParse::Ok;
    const bool parsed = parse_rational(t, {}, &why).has_value();
    return !parsed && why == RationalParse::OutOfRange;
  };
  mpz_class p;
  mpz_ui_pow_ui(p.get_mpz_t(), 10, 1000);
  CHECK(parse_rational("1e1000") == Rational(p));
  CHECK(parse_rational("-1e-1000") == Rational(mpz_class(-1), p));
  CHECK(parse_rational("9.99e1000") == Rational(p * 999) / 100);
  CHECK(range("1e1001"));
  CHECK(range("10e1000"));
  CHECK(range("0.1e-1000"));
  CHECK(range("1e5000"));
  CHECK(range("1e-5000"));
  CHECK(range("1e99999999999999999999999"));  // no overflow, no 10^(10^23)
  CHECK(range("1e-99999999999999999999999"));
  // Values inside the range, whatever the spelling: the limits are on the value.
  CHECK(parse_rational("1e-400") == Rational(1) / Rational(mpz_class("1" + std::string(400, '0'))));
  CHECK(parse_rational("1e308") == Rational(mpz_class("1" + std::string(308, '0'))));
  CHECK(parse_rational("9223372036854775808") == Rational(mpz_class("9223372036854775808")));  // 2^63
  CHECK(parse_rational("0.0001e1004") == Rational(p));
  CHECK(parse_rational("1." + std::string(5000, '0')) == Q(1));  // trailing zeros are not significant
  CHECK(parse_rational(std::string(5000, '0') + "7") == Q(7));  // nor leading ones
  CHECK(parse_rational("0e99999999999999") == Q(0));  // zero is zero
  CHECK(parse_rational("-0.000e-99999") == Q(0));
  // Significant digits: 1000 fine, 1001 (or 10,000) not.
  const std::string d1000 = "1" + std::string(998, '0') + "1";
  CHECK(parse_rational(d1000) == Rational(mpz_class(d1000)));
  CHECK(parse_rational("0." + d1000) == Rational(mpz_class(d1000)) / Rational(p));
  CHECK(range(d1000 + "1"));
  CHECK(range(std::string(10000, '7')));
  CHECK(range("0." + std::string(10000, '3')));
  // p/q: each at most 1000 digits.
  CHECK(parse_rational("1/" + d1000) == Rational(mpz_class(1), mpz_class(d1000)));
  CHECK(range("1/" + d1000 + "3"));
  CHECK(range(std::string(5000, '9') + "/7"));
  // Wider limits on request (decomposition.json's motions), exponents still bounded.
  CHECK(parse_rational(std::string(5000, '9') + "/7", RationalLimits{100000, 1000}).has_value());
  CHECK(range("1e1001"));
  // Syntax errors stay syntax errors.
  CHECK(rational_problem("1e") == "invalid number");
  CHECK(rational_problem("12") == "");
  CHECK(rational_problem("1e5000") ==
        "out of the supported range (at most 1000 significant digits, magnitude 1e-1000 to 1e+1000)");
  // Quick even for 10^6 characters (the cost is linear in the text, never in the exponent).
  const auto t0 = std::chrono::steady_clock::now();
  CHECK(range(std::string(1000000, '5')));
  CHECK(range("1e" + std::string(1000000, '9')));
  CHECK(parse_rational("0." + std::string(1000000, '0')) == Q(0));
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(1));

  // Mesh coordinates and ASCII STL say what is wrong, and where.
  CHECK_THAT(input_error([] { Scene::parse("OFF\n3 1 0\n0 0 0\n1e5000 0 0\n0 1 0\n3 0 1 2\n", "c.off"); }),
             Catch::Contains("c.off: line 4: coordinate '1e5000' out of the supported range"));
  CHECK_THAT(input_error([&] { Scene::parse("v 0 0 0\nv " + std::string(2000, '1') + " 0 0\nv 0 1 0\nf 1 2 3\n", "c.obj"); }),
             Catch::Contains("line 2: coordinate '1111") && Catch::Contains("...' out of the supported range"));
  CHECK_THAT(input_error([] {
               Scene::parse("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1e-1001 0 0\nvertex 0 1 0\n"
                            "endloop\nendfacet\nendsolid s\n", "c.stl");
             }),
             Catch::Contains("line 5: vertex coordinate '1e-1001' out of the supported range"));
  // Inside the range they are exact: 1e-320 is 10^-320, not a double.
  const Scene tiny = Scene::parse("OFF\n3 1 0\n0 0 0\n1 1e-320 0\n0 1 0\n3 0 1 2\n", "t.off");
  CHECK(tiny.vertices()[1].y == Rational(1) / Rational(mpz_class("1" + std::string(320, '0'))));
}

TEST_CASE("hostile: binary floats: NaN/inf refused, subnormals exact", "[io][hostile]") {
  // Every finite double is a rational; subnormals (1e-320 = k 2^-1074) are accepted exactly, as
  // their exact decimal expansions (under 770 significant digits) are in parse_rational's range.
  auto ply_with_x = [](double x) {
    std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
                      "property double z\nelement face 1\nproperty list uint8 uint32 vertex_indices\nend_header\n";
    const double v[3][3] = {{x, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (const auto& row : v)
      for (double c : row) put<double>(ply, c);
    put<uint8_t>(ply, 3);
    for (uint32_t i = 0; i < 3; ++i) put<uint32_t>(ply, i);
    return ply;
  };
  const double sub = 1e-320;
  REQUIRE(std::fpclassify(sub) == FP_SUBNORMAL);
  const Scene s = Scene::parse(ply_with_x(sub), "sub.ply");
  const Rational x = s.vertices()[0].x;
  CHECK(sgn(x) > 0);
  mpz_class two1074;
  mpz_ui_pow_ui(two1074.get_mpz_t(), 2, 1074);
  CHECK(x * Rational(two1074) == Rational(mpz_class(2024)));  // 1e-320 rounds to 2024 * 2^-1074
  CHECK(x == Rational(sub));
  CHECK(Scene::parse(ply_with_x(std::numeric_limits<double>::max()), "max.ply").vertices().size() == 3);
  for (double bad : {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::quiet_NaN()}) {
    INFO(bad);
    CHECK_THAT(input_error([&] { Scene::parse(ply_with_x(bad), "bad.ply"); }), Catch::Contains("non-finite"));
  }
  // A subnormal float in binary STL: 1e-40f = 71362 * 2^-149.
  std::string stl(80, '\0');
  put<uint32_t>(stl, 1);
  for (int k = 0; k < 3; ++k) put<float>(stl, 0.0f);
  const float tri[3][3] = {{1e-40f, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (const auto& v : tri)
    for (float c : v) put<float>(stl, c);
  put<uint16_t>(stl, 0);
  mpz_class two149;
  mpz_ui_pow_ui(two149.get_mpz_t(), 2, 149);
  CHECK(Scene::parse(stl, "sub.stl").vertices()[0].x * Rational(two149) == Rational(71362));
}

TEST_CASE("hostile: faces with fewer than 3 indices are refused", "[io][hostile]") {
  const std::string v = "0 0 0\n1 0 0\n0 1 0\n";
  CHECK_THAT(input_error([&] { Scene::parse("OFF\n3 2 0\n" + v + "3 0 1 2\n2 0 1\n", "f.off"); }),
             Catch::Contains("line 7: face 1: has 2 vertex indices (a face needs at least 3)"));
  CHECK_THAT(input_error([&] { Scene::parse("OFF\n3 2 0\n" + v + "0\n3 0 1 2\n", "f.off"); }),
             Catch::Contains("face 0: has 0 vertex indices"));
  CHECK_THAT(input_error([] { Scene::parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n", "f.obj"); }),
             Catch::Contains("line 5: face has 2 vertex indices (a face needs at least 3)"));
  CHECK_THAT(input_error([] { Scene::parse("v 0 0 0\nf 1\n", "f.obj"); }), Catch::Contains("face has 1 vertex indices"));
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 2\nproperty list uchar int vertex_indices\nend_header\n";
  CHECK_THAT(input_error([&] { Scene::parse(head + v + "3 0 1 2\n2 0 1\n", "f.ply"); }),
             Catch::Contains("face 1 has 2 vertex indices (a face needs at least 3)"));
  CHECK_THAT(input_error([&] { Scene::parse(head + v + "0\n3 0 1 2\n", "f.ply"); }),
             Catch::Contains("face 0 has 0 vertex indices"));
  // Binary PLY: the count byte says 1.
  std::string bin = binary_ply_cube(false, false);
  const std::size_t faces = bin.find("end_header\n") + 11 + 8 * 13;  // 8 vertices of 13 bytes
  REQUIRE(static_cast<unsigned char>(bin[faces]) == 4);
  bin[faces] = 1;
  CHECK_THAT(input_error([&] { Scene::parse(bin, "f.ply"); }), Catch::Contains("face 0 has 1 vertex indices"));
  CHECK_THAT(input_error([] {
               Scene::parse("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\n"
                            "endsolid s\n", "f.stl");
             }),
             Catch::Contains("facet has 2 vertices (a facet needs at least 3)"));
  // tiles.ply: the same (the render silently drew nothing for them).
  CHECK_THAT(read_tiles(tiles_ply("3", "2 0 1")), Catch::Contains("face 0 has 2 vertex indices (a face needs at least 3)"));
  CHECK_THAT(read_tiles(tiles_ply("3", "3 0 1 1.5")), Catch::Contains("face 0: vertex index 1.5"));
  CHECK_THAT(read_tiles(tiles_ply("3", "3 0 1 3")), Catch::Contains("out of range (3 vertices)"));
  // A degenerate triangle is still dropped and counted (SPEC §2.1), not refused.
  CHECK(Scene::parse("OFF\n3 2 0\n" + v + "3 0 1 2\n3 0 1 1\n", "d.off").dropped_degenerate() == 1);
}

// Every input a fuzz target ever failed on (tests/fuzz/regressions/TARGET/) and every seed
// (tests/fuzz/corpus/TARGET/) goes through the same entry point again: read, or refused with an
// InputError; files named error_* must be refused, ok_* read.
TEST_CASE("fuzz regressions and seeds: read or refused, never an internal error", "[io][hostile][fuzz]") {
  std::size_t regressions = 0;
  for (const char* kind : {"regressions", "corpus"}) {
    for (const std::string& target : microtiles_fuzz::targets()) {
      const fs::path dir = fs::path(MICROTILES_FUZZ_DIR) / kind / target;
      if (!fs::is_directory(dir)) continue;
      for (const auto& entry : fs::directory_iterator(dir)) {
        if (!entry.is_regular_file()) continue;
        const std::string name = entry.path().filename().string();
        INFO(target << ": " << entry.path().string());
        const std::string bytes = read_input_file(entry.path().string());
        std::string message;
        const auto outcome = microtiles_fuzz::run(target, bytes, &message);
        INFO(message);
        CHECK(outcome != microtiles_fuzz::Outcome::Internal);
        if (name.rfind("error_", 0) == 0) CHECK(outcome == microtiles_fuzz::Outcome::Refused);
        if (name.rfind("ok_", 0) == 0) CHECK(outcome == microtiles_fuzz::Outcome::Accepted);
        if (outcome == microtiles_fuzz::Outcome::Refused) CHECK(one_line(message));
        if (std::string(kind) == "regressions") ++regressions;
      }
    }
  }
  CHECK(regressions >= 7);  // at least one per target
}
