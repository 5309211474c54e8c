// The software rasterizer (issue 4, part 1): hand-derived pixels of a unit cube seen from the top,
// determinism of images and PNG files, the legend of a real decomposition, and the CLI's errors.
#include <catch2/catch.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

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
