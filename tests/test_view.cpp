// view.html without a browser (issue 27 part 3; the browser test is tests/viewer/check_view.mjs):
// the two routes give the same page, its data decode back to decomposition.json's, feature lines
// only from the mesh decomposed, and the CLI's errors.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_run.hpp"
#include "microtiles/view.hpp"

namespace fs = std::filesystem;
using cli_test::run;
using cli_test::slurp;
using cli_test::temp_dir;
using nlohmann::json;

namespace {

const std::string kCube = std::string(MICROTILES_TEST_DATA) + "/cube_quads.off";
const std::string kOpen = "<script type=\"application/json\" id=\"microtiles-data\">";

std::string unbase64(const std::string& s) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  std::string out;
  uint32_t bits = 0;
  int n = 0;
  for (char c : s) {
    const int v = value(c);
    if (v < 0) break;  // '=' padding
    bits = bits << 6 | uint32_t(v);
    if ((n += 6) >= 8) out += char(bits >> (n -= 8) & 0xff);
  }
  return out;
}

std::vector<uint64_t> varints(const std::string& b64) {
  std::vector<uint64_t> out;
  uint64_t v = 0;
  int shift = 0;
  for (unsigned char c : unbase64(b64)) {
    v |= uint64_t(c & 0x7f) << shift;
    shift += 7;
    if (!(c & 0x80)) out.push_back(v), v = 0, shift = 0;
  }
  return out;
}

// The page's data element, which must hold no "</" (it would close the script early).
json page_data(const std::string& html) {
  const size_t a = html.find(kOpen);
  REQUIRE(a != std::string::npos);
  const size_t b = html.find("</script>", a);
  REQUIRE(b != std::string::npos);
  const std::string text = html.substr(a + kOpen.size(), b - a - kOpen.size());
  CHECK(text.find("</") == std::string::npos);
  return json::parse(text);
}

fs::path cube_folder() {
  static const fs::path dir = [] {
    const fs::path d = temp_dir() / "view_cube";
    // --fo-lists: the page's F_o data is compared with the lists below.
    const auto r = run({"decompose", kCube, "--r", "1/4", "-o", d.string(), "--view", "--fo-lists"});
    REQUIRE(r.code == 0);
    return d;
  }();
  return dir;
}

}  // namespace

TEST_CASE("view: decompose --view and view DIR write the same page, with the decomposition's data", "[view]") {
  const fs::path dir = cube_folder();
  const std::string page = slurp(dir / "view.html");
  const fs::path again = temp_dir() / "view_cube_again.html";
  const auto r = run({"view", dir.string(), "-o", again.string()});
  REQUIRE(r.code == 0);
  CHECK(r.err.empty());
  CHECK(slurp(again) == page);
  // three.js embedded whole: the revision the library reports is the one in the page's copy.
  const size_t rev = page.find("REVISION=\"");
  REQUIRE(rev != std::string::npos);
  CHECK("r" + page.substr(rev + 10, page.find('"', rev + 10) - rev - 10) == microtiles::view_three_version());
  CHECK(page.find("OrbitControls") != std::string::npos);

  const json d = json::parse(slurp(dir / "decomposition.json"));
  const json v = page_data(page);
  CHECK(v["format"] == "microtiles-view/1");
  CHECK(v["mesh"]["triangles"] == 108);  // tiles.ply's faces
  CHECK(unbase64(v["mesh"]["triangleInstance"]).size() == 108 * 4);
  CHECK(unbase64(v["mesh"]["indices"]).size() == 108 * 3 * 4);
  CHECK(v["instances"].size() == d["instances"].size());
  CHECK(v["classes"].size() == 3);
  CHECK(v["featureNote"] == "");
  CHECK(unbase64(v["featureLines"]).size() == 12 * 6 * 4);  // the cube's 12 edges, two float32 points each

  // F_o: zigzag deltas of the motion ids and images + 1, in instance order.
  std::vector<int64_t> motions, images;
  for (const json& i : d["instances"])
    if (i["kind"] == "discrete") {
      for (int m : i["transforms"]) motions.push_back(m);
      for (int im : i["images"]) images.push_back(im);
    }
  REQUIRE(motions.size() == 8 * 24);
  const std::vector<uint64_t> z = varints(v["fo"]["motions"]), im1 = varints(v["fo"]["images"]);
  REQUIRE(z.size() == motions.size());
  REQUIRE(im1.size() == images.size());
  int64_t previous = 0;
  size_t k = 0;
  for (const json& i : v["instances"])
    for (int j = 0; j < i.value("fo", 0); ++j, ++k) {
      previous = j == 0 ? 0 : previous;
      previous += z[k] % 2 == 0 ? int64_t(z[k] / 2) : -int64_t((z[k] + 1) / 2);
      CHECK(previous == motions[k]);
      CHECK(int64_t(im1[k]) - 1 == images[k]);
    }
  CHECK(k == motions.size());
  // Motions: exact translations as text, rotations by index into the distinct ones.
  CHECK(v["motions"]["count"] == d["transforms"].size());
  const std::vector<uint64_t> rot = varints(v["motions"]["rotationOf"]);
  REQUIRE(rot.size() == d["transforms"].size());
  for (size_t m = 0; m < rot.size(); ++m) {
    const json& R = v["motions"]["rotations"][rot[m]];
    const json& expected = d["transforms"][m]["rotation"];
    for (int e = 0; e < 9; ++e) CHECK(R[e] == expected[e / 3][e % 3]);
  }
  const std::string t1 = d["transforms"][1]["translation"][0].get<std::string>() + " " +
                         d["transforms"][1]["translation"][1].get<std::string>() + " " +
                         d["transforms"][1]["translation"][2].get<std::string>();
  CHECK(v["motions"]["translations"].get<std::string>().find("0 0 0 " + t1) == 0);
}

// The voxel method's folders too: voxel --view writes the page that view DIR writes of its folder,
// with its unassigned class (the cube at r = 1/4, h = 1/8: corners of 2 x 2 cubes are below the
// --min-class-cubes threshold of 32 cubes and stay unassigned).
TEST_CASE("view: voxel --view and view DIR write the same page", "[view]") {
  const fs::path dir = temp_dir() / "view_voxel_cube";
  auto r = run({"voxel", kCube, "--r", "1/4", "--h", "1/8", "-o", dir.string(), "--view"});
  REQUIRE(r.code == 0);
  const fs::path again = temp_dir() / "view_voxel_cube_again.html";
  r = run({"view", dir.string(), "-o", again.string()});
  REQUIRE(r.code == 0);
  const std::string page = slurp(dir / "view.html");
  CHECK(slurp(again) == page);
  const json d = json::parse(slurp(dir / "decomposition.json"));
  const json v = page_data(page);
  CHECK(v["instances"].size() == d["instances"].size());
  CHECK(v["classes"].size() == d["classes"].size());
  bool unassigned = false;
  for (const json& c : d["classes"]) unassigned = unassigned || c["kind"] == "unassigned";
  CHECK(unassigned);
}

TEST_CASE("view: feature lines only from the mesh decomposed", "[view]") {
  const fs::path dir = cube_folder();
  const fs::path moved = temp_dir() / "view_moved";
  fs::remove_all(moved);
  fs::create_directories(moved);
  fs::copy_file(dir / "tiles.ply", moved / "tiles.ply");
  json d = json::parse(slurp(dir / "decomposition.json"));
  d["input"] = (temp_dir() / "no_such_mesh.off").string();
  std::ofstream(moved / "decomposition.json") << d.dump(1);

  const fs::path out = temp_dir() / "view_moved.html";
  auto r = run({"view", moved.string(), "-o", out.string()});
  REQUIRE(r.code == 0);
  CHECK(r.err.find("note: feature lines not drawn, only tile borders: the input") != std::string::npos);
  json v = page_data(slurp(out));
  CHECK(v["featureLines"] == "");
  CHECK(v["featureNote"].get<std::string>().find("not there") != std::string::npos);
  CHECK(!v["borders"].get<std::string>().empty());

  r = run({"view", moved.string(), "-o", out.string(), "--mesh", kCube});
  REQUIRE(r.code == 0);
  CHECK(r.err.empty());
  CHECK(unbase64(page_data(slurp(out))["featureLines"]).size() == 12 * 6 * 4);

  r = run({"view", moved.string(), "-o", out.string(), "--mesh", std::string(MICROTILES_DATA) + "/keep.off"});
  CHECK(r.code == 2);
  CHECK(r.err.rfind("error: --mesh: ", 0) == 0);
  CHECK(r.err.find("is not the mesh decomposed") != std::string::npos);
}

TEST_CASE("view: a missing or damaged folder is a one-line error, exit 2", "[view]") {
  const fs::path out = temp_dir() / "view_bad.html";
  auto one_error_line = [](const cli_test::Run& r) {
    CHECK(r.code == 2);
    CHECK(r.err.rfind("error: ", 0) == 0);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  };
  one_error_line(run({"view", (temp_dir() / "view_nothing_here").string(), "-o", out.string()}));
  const fs::path half = temp_dir() / "view_half";
  fs::create_directories(half);
  fs::copy_file(cube_folder() / "decomposition.json", half / "decomposition.json", fs::copy_options::overwrite_existing);
  auto r = run({"view", half.string(), "-o", out.string()});
  one_error_line(r);
  CHECK(r.err.find("has no tiles.ply") != std::string::npos);
  std::ofstream(half / "tiles.ply") << "ply\nformat ascii 1.0\nelement vertex 3\n";
  one_error_line(run({"view", half.string(), "-o", out.string()}));
  std::ofstream(half / "decomposition.json") << "{\"format\": \"microtiles/1\", \"transforms\": [";
  one_error_line(run({"view", half.string(), "-o", out.string()}));
  CHECK(!fs::exists(out));
}
