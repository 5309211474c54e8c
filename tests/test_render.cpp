// The software rasterizer (issue 4, part 1): hand-derived pixels of a unit cube seen from the top,
// determinism of images and PNG files, the legend of a real decomposition, and the CLI's errors.
#include <catch2/catch.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "microtiles/render.hpp"
#include "microtiles/scene.hpp"
#include "cli_run.hpp"

using namespace microtiles;
namespace fs = std::filesystem;

namespace {

using cli_test::slurp;
using cli_test::temp_dir;

int run(const std::string& args) {
  const std::string cmd = std::string("'") + MICROTILES_CLI + "' " + args + " >/dev/null 2>&1 </dev/null";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// Unit cube [0,1]^3, two triangles per face, face f has instance f, class f and its own colour.
const RGB8 kFaceColour[6] = {{200, 100, 50}, {50, 200, 100}, {100, 50, 200},
                             {220, 220, 60}, {60, 220, 220}, {220, 60, 220}};
TriangleSoup unit_cube() {
  TriangleSoup s;
  for (int i = 0; i < 8; ++i) s.vertices.push_back({double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)});
  // faces: 0 top (z=1), 1 bottom, 2 front (y=0), 3 back, 4 left (x=0), 5 right
  const int quads[6][4] = {{4, 5, 7, 6}, {0, 2, 3, 1}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int f = 0; f < 6; ++f) {
    const int* q = quads[f];
    for (auto t : {std::array<int, 3>{q[0], q[1], q[2]}, std::array<int, 3>{q[0], q[2], q[3]}}) {
      s.triangles.push_back(t);
      s.instance.push_back(f);
      s.cls.push_back(f);
      s.rgb.push_back(kFaceColour[f]);
    }
  }
  return s;
}

RenderOptions top_view() {
  RenderOptions o;
  o.views = {"top"};
  o.width = o.height = 200;
  o.supersample = 3;
  return o;
}

bool solid_block(const Image& im, int x0, int y0, int n, RGB8 c) {
  for (int y = y0; y < y0 + n; ++y)
    for (int x = x0; x < x0 + n; ++x)
      if (im.at(x, y) != c) return false;
  return true;
}

bool has_block(const Image& im, int xmin, RGB8 c, int n) {
  for (int y = 0; y + n <= im.height; ++y)
    for (int x = xmin; x + n <= im.width; ++x)
      if (solid_block(im, x, y, n, c)) return true;
  return false;
}

}  // namespace

TEST_CASE("render: unit cube from the top, hand-derived pixels", "[render]") {
  const TriangleSoup cube = unit_cube();
  const Image im = render(cube, top_view());
  REQUIRE(im.width == 200);
  REQUIRE(im.height == 200);
  REQUIRE(im.rgb.size() == 200u * 200u * 3u);
  REQUIRE(im.legend_x == 200);  // the soup has no legend entries

  // Background corners.
  const RGB8 bg{255, 255, 255};
  CHECK(im.at(0, 0) == bg);
  CHECK(im.at(199, 0) == bg);
  CHECK(im.at(0, 199) == bg);
  CHECK(im.at(199, 199) == bg);

  // Centre: the top face. Its normal (0,0,1) faces the camera; in camera coordinates (right, up,
  // towards the viewer) the light is (-2,3,6)/7, so n.l = 6/7 and the Lambert factor is
  // ambient + diffuse * n.l = 0.5 + 0.5 * 6/7 = 13/14 = 0.928571...:
  // (200,100,50) -> (185.71, 92.86, 46.43) -> (186, 93, 46).
  // The two triangles of the face meet on the diagonal through the centre: same instance, same
  // normal, so no line there.
  CHECK(im.at(100, 100) == RGB8{186, 93, 46});
  CHECK(im.at(60, 140) == RGB8{186, 93, 46});

  // Framing: extent 1 x 1, margin 5% per side: 200 * 3 * 0.9 = 540 samples per unit, the cube
  // covers samples [30, 570), i.e. pixels [10, 190). The outline is 2 samples wide on each side of
  // the silhouette (samples 28..31): pixel 10 = samples 30, 31 (dark 35) and 32 (face):
  // red (35 + 35 + 186) / 3 = 85.3, green (35 + 35 + 93) / 3 = 54.3, blue (35 + 35 + 46) / 3 = 38.7.
  CHECK(im.at(10, 100) == RGB8{85, 54, 39});
  CHECK(im.at(100, 10) == RGB8{85, 54, 39});
  // Pixel 9 = samples 27 (background) and 28, 29 (dark): (255 + 35 + 35) / 3 = 108.
  CHECK(im.at(9, 100) == RGB8{108, 108, 108});
  // Just inside, the face again; just outside, the background.
  CHECK(im.at(12, 100) == RGB8{186, 93, 46});
  CHECK(im.at(7, 100) == bg);
  // Border pixels are dark compared with both the face and the background.
  for (const RGB8 c : {im.at(10, 100), im.at(189, 100), im.at(100, 189), im.at(10, 10)})
    CHECK(int(c[0]) + c[1] + c[2] < 330);
}

TEST_CASE("render: highlight and colour modes", "[render]") {
  TriangleSoup cube = unit_cube();
  RenderOptions o = top_view();
  o.highlight = 1;  // the bottom face: the top face is dimmed towards light grey
  const RGB8 c = render(cube, o).at(100, 100);
  CHECK(int(c[0]) + c[1] + c[2] > 186 + 93 + 46 + 150);
  o.highlight = 0;
  CHECK(render(cube, o).at(100, 100) == RGB8{186, 93, 46});
  o.highlight = -1;
  o.color = "instance";
  CHECK(render(cube, o).at(100, 100) != RGB8{186, 93, 46});
  o.color = "rainbow";
  CHECK_THROWS_AS(render(cube, o), InputError);
  o.color = "class";
  o.views = {"sideways"};
  CHECK_THROWS_AS(render(cube, o), InputError);
  o.views = {"iso", "top", "front"};
  o.width = 600;
  const Image sheet = render(cube, o);
  CHECK(sheet.width == 600);
  CHECK(sheet.at(300, 100) != RGB8{255, 255, 255});  // the top view in the middle column
}

TEST_CASE("render: determinism of images and PNG files", "[render]") {
  const TriangleSoup cube = unit_cube();
  RenderOptions o;
  o.views = {"iso", "front"};
  o.width = 320;
  o.height = 200;
  const Image a = render(cube, o), b = render(cube, o);
  CHECK(a.rgb == b.rgb);
  const fs::path p1 = temp_dir() / "a.png", p2 = temp_dir() / "b.png";
  write_png(a, p1.string());
  write_png(b, p2.string());
  const std::string s1 = slurp(p1), s2 = slurp(p2);
  REQUIRE(s1.size() > 8);
  CHECK(s1.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0);
  CHECK(s1 == s2);
}

TEST_CASE("render: parse_size and bad inputs", "[render]") {
  CHECK(parse_size("1600x1200") == std::array<int, 2>{1600, 1200});
  CHECK_THROWS_AS(parse_size("1600"), InputError);
  CHECK_THROWS_AS(parse_size("x1200"), InputError);
  CHECK_THROWS_AS(parse_size("-5x10"), InputError);
  CHECK_THROWS_AS(parse_size("8x8"), InputError);
  CHECK_THROWS_AS(load_render_input((temp_dir() / "missing").string()), InputError);
  const fs::path empty_dir = temp_dir() / "empty_dir";
  fs::create_directories(empty_dir);
  CHECK_THROWS_AS(load_render_input(empty_dir.string()), InputError);
  const fs::path bad = temp_dir() / "bad_dir";
  fs::create_directories(bad);
  std::ofstream(bad / "tiles.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\n"
                                      "property double y\nproperty double z\nelement face 1\n"
                                      "property list uchar int vertex_indices\nproperty int class\n"
                                      "end_header\n0 0 0\n1 0 0\n0 1\n";
  CHECK_THROWS_AS(load_render_input(bad.string()), InputError);
}

TEST_CASE("render: a plain mesh renders grey", "[render]") {
  const TriangleSoup s = load_render_input(std::string(MICROTILES_DATA) + "/box_2x3x5.off");
  CHECK(s.legend.empty());
  RenderOptions o;
  o.width = 300;
  o.height = 200;
  const Image im = render(s, o);
  const RGB8 c = im.at(150, 100);
  CHECK(c[0] == c[1]);
  CHECK(c[1] == c[2]);
  CHECK(c[0] < 255);
}

TEST_CASE("render: the legend lists the classes of a decomposition, and the CLI", "[render][cli]") {
  const fs::path dir = temp_dir() / "box";
  REQUIRE(run("decompose '" + std::string(MICROTILES_DATA) + "/box_2x3x5.off' --r 1/4 --png -o '" +
              dir.string() + "'") == 0);
  REQUIRE(fs::exists(dir / "tiles.png"));
  CHECK(slurp(dir / "tiles.png").compare(0, 4, "\x89PNG") == 0);

  const nlohmann::json j = nlohmann::json::parse(slurp(dir / "decomposition.json"));
  const TriangleSoup soup = load_render_input(dir.string());
  REQUIRE(soup.legend.size() == j["classes"].size());
  REQUIRE(!soup.legend.empty());
  for (size_t i = 0; i < soup.legend.size(); ++i) {
    CHECK(soup.legend[i].cls == j["classes"][i]["id"].get<int>());
    CHECK(soup.legend[i].kind == j["classes"][i]["kind"].get<std::string>());
    CHECK(soup.legend[i].instances == int(j["classes"][i]["instances"].size()));
  }
  RenderOptions o;
  o.width = 800;
  o.height = 600;
  const Image im = render(soup, o);
  REQUIRE(im.legend_x < im.width);
  // Every class's colour (as carried by tiles.ply) has its solid swatch in the legend strip.
  for (const LegendEntry& e : soup.legend) {
    bool in_ply = false;
    for (size_t t = 0; t < soup.cls.size(); ++t) in_ply = in_ply || (soup.cls[t] == e.cls && soup.rgb[t] == e.rgb);
    CHECK(in_ply);
    CHECK(has_block(im, im.legend_x, e.rgb, 5));
  }

  // CLI: render twice -> byte-identical PNGs; bad arguments -> exit code 2.
  const fs::path p1 = temp_dir() / "r1.png", p2 = temp_dir() / "r2.png";
  REQUIRE(run("render '" + dir.string() + "' -o '" + p1.string() + "' --views iso,top --size 640x300") == 0);
  REQUIRE(run("render '" + dir.string() + "' -o '" + p2.string() + "' --views iso,top --size 640x300") == 0);
  CHECK(slurp(p1) == slurp(p2));
  CHECK(run("render '" + dir.string() + "' -o '" + p1.string() + "' --size 64") == 2);
  CHECK(run("render '" + dir.string() + "' -o '" + p1.string() + "' --view sideways") == 2);
  CHECK(run("render '" + (temp_dir() / "nope").string() + "' -o '" + p1.string() + "'") == 2);
  CHECK(run("render '" + (dir / "tiles.ply").string() + "' -o '" + p1.string() + "' --color kind") == 0);
}

namespace {

// Appends the n low bytes of u, little or big endian.
void put(std::string& s, uint64_t u, int n, bool little) {
  for (int i = 0; i < n; ++i) s += char((u >> (8 * (little ? i : n - 1 - i))) & 0xff);
}
void put_float(std::string& s, float f, bool little) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  put(s, u, 4, little);
}
void put_double(std::string& s, double d, bool little) {
  uint64_t u;
  std::memcpy(&u, &d, 8);
  put(s, u, 8, little);
}

// A tiles.ply with 4 vertices (x, y, z and an ignored list), an unknown element with a list
// property, and 2 faces: a triangle (instance 7, class 2, rgb 10 20 30) and a quad
// (instance -3 written as a signed short, class 300, rgb 250 128 1) that becomes 2 fan triangles.
std::string test_ply(const std::string& format) {
  const bool ascii = format == "ascii", little = format == "binary_little_endian";
  std::string s = "ply\nformat " + format + " 1.0\ncomment hand-made\n";
  s += "element vertex 4\nproperty float x\nproperty double y\nproperty float z\n";
  s += "property list uchar ushort extra\n";
  s += "element junk 1\nproperty list ushort int stuff\nproperty char tag\n";
  s += "element face 2\nproperty list uchar int vertex_indices\nproperty short instance\n";
  s += "property int class\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n";
  s += "end_header\n";
  const double V[4][3] = {{0, 0, 0}, {1.5, 0, 0}, {0, 2.25, 0}, {1.5, 2.25, -0.5}};
  if (ascii) {
    for (auto& v : V) s += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + " 2 9 9\n";
    s += "3 1 2 3 -4\n";
    s += "3 0 1 2 7 2 10 20 30\n4 1 3 2 0 -3 300 250 128 1\n";
    return s;
  }
  for (auto& v : V) {
    put_float(s, float(v[0]), little);
    put_double(s, v[1], little);
    put_float(s, float(v[2]), little);
    put(s, 2, 1, little);
    put(s, 9, 2, little);
    put(s, 9, 2, little);
  }
  put(s, 3, 2, little);
  for (int k : {1, 2, 3}) put(s, uint64_t(k), 4, little);
  put(s, uint64_t(int64_t(-4)), 1, little);
  const int faces[2][4] = {{0, 1, 2, -1}, {1, 3, 2, 0}};
  const int inst[2] = {7, -3}, cls[2] = {2, 300};
  const int rgb[2][3] = {{10, 20, 30}, {250, 128, 1}};
  for (int f = 0; f < 2; ++f) {
    const int n = f == 0 ? 3 : 4;
    put(s, uint64_t(n), 1, little);
    for (int k = 0; k < n; ++k) put(s, uint64_t(faces[f][k]), 4, little);
    put(s, uint64_t(int64_t(inst[f])), 2, little);
    put(s, uint64_t(int64_t(cls[f])), 4, little);
    for (int c : rgb[f]) put(s, uint64_t(c), 1, little);
  }
  return s;
}

}  // namespace

TEST_CASE("render: tiles.ply in ASCII, binary little and big endian read alike", "[render]") {
  std::vector<TriangleSoup> soups;
  for (const std::string f : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    const fs::path p = temp_dir() / ("t_" + f + ".ply");
    std::ofstream(p, std::ios::binary) << test_ply(f);
    soups.push_back(load_render_input(p.string()));
  }
  for (const TriangleSoup& s : soups) {
    REQUIRE(s.vertices.size() == 4);
    CHECK(s.vertices[3] == std::array<double, 3>{1.5, 2.25, -0.5});
    REQUIRE(s.triangles.size() == 3);  // the quad is fanned from its first vertex
    CHECK(s.triangles[0] == std::array<int, 3>{0, 1, 2});
    CHECK(s.triangles[1] == std::array<int, 3>{1, 3, 2});
    CHECK(s.triangles[2] == std::array<int, 3>{1, 2, 0});
    CHECK(s.instance == std::vector<int>{7, -3, -3});
    CHECK(s.cls == std::vector<int>{2, 300, 300});
    CHECK(s.rgb[0] == RGB8{10, 20, 30});
    CHECK(s.rgb[2] == RGB8{250, 128, 1});
  }
  // Truncated binary data and unknown types are input errors.
  const fs::path cut = temp_dir() / "t_cut.ply";
  const std::string full = test_ply("binary_little_endian");
  std::ofstream(cut, std::ios::binary) << full.substr(0, full.size() - 3);
  CHECK_THROWS_AS(load_render_input(cut.string()), InputError);
  const fs::path odd = temp_dir() / "t_odd.ply";
  std::string bad = full;
  bad.replace(bad.find("property float z"), 16, "property quad  z");
  std::ofstream(odd, std::ios::binary) << bad;
  CHECK_THROWS_AS(load_render_input(odd.string()), InputError);
}
