// The CLI's error contract (SPEC §2.1, §4): bad input -> exit code 2 and exactly one stderr line
// starting with "error:"; degenerate triangles dropped with a warning and counted; `info` numbers.
#include <catch2/catch.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.hpp"
#include "scenes.hpp"

namespace fs = std::filesystem;

namespace {

using namespace cli_test;

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream is(s);
  for (std::string l; std::getline(is, l);) v.push_back(l);
  return v;
}

std::string engine_data(const std::string& name) { return scenes::test_data_path("engine/" + name); }
std::string box() { return scenes::data_path("box_2x3x5.off"); }

void check_input_error(const std::vector<std::string>& args) {
  Run r = run(args);
  std::string joined;
  for (const auto& a : args) joined += a + " ";
  INFO("microtiles " << joined);
  INFO("stderr: " << r.err);
  CHECK(r.code == 2);
  const auto l = lines(r.err);
  CHECK(l.size() == 1);
  CHECK(r.err.rfind("error:", 0) == 0);
  CHECK((!r.err.empty() && r.err.back() == '\n'));
}

// A binary little-endian PLY whose header announces 8 vertices and 12 faces but holds only 3
// vertices (36 bytes) and no faces.
std::string short_binary_ply() {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
      "property float z\nelement face 12\nproperty list uchar int vertex_indices\nend_header\n";
  const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  s.append(reinterpret_cast<const char*>(v), sizeof v);
  const fs::path p = temp_dir() / "short.ply";
  std::ofstream(p, std::ios::binary) << s;
  return p.string();
}

}  // namespace

TEST_CASE("CLI: bad input exits with code 2 and one 'error:' line", "[cli]") {
  const std::string out = (temp_dir() / "bad_out").string();
  SECTION("truncated OFF") { check_input_error({"decompose", engine_data("truncated.off"), "--r", "0.25", "-o", out}); }
  SECTION("OBJ with nan") { check_input_error({"decompose", engine_data("nan.obj"), "--r", "0.25", "-o", out}); }
  SECTION("face index out of range") {
    check_input_error({"decompose", engine_data("bad_index.off"), "--r", "0.25", "-o", out});
  }
  SECTION("binary PLY shorter than its header") {
    check_input_error({"decompose", short_binary_ply(), "--r", "0.25", "-o", out});
  }
  SECTION("--r 0") { check_input_error({"decompose", box(), "--r", "0", "-o", out}); }
  SECTION("--r -1") { check_input_error({"decompose", box(), "--r", "-1", "-o", out}); }
  SECTION("--r abc") { check_input_error({"decompose", box(), "--r", "abc", "-o", out}); }
  SECTION("missing file") {
    check_input_error({"decompose", (temp_dir() / "does_not_exist.off").string(), "--r", "0.25", "-o", out});
  }
  SECTION("info on a truncated file") { check_input_error({"info", engine_data("truncated.off")}); }
}

// Only zero-area triangles: nothing is left, an error (exit 2). The reader first warns about the
// dropped triangles (like any file with degenerate triangles), so stderr may hold that warning
// line before the error; exactly one line is an "error:" line and it is the last one.
TEST_CASE("CLI: a scene of only degenerate triangles is an error", "[cli]") {
  const std::string out = (temp_dir() / "bad_out").string();
  Run r = run({"decompose", engine_data("only_degenerate.off"), "--r", "0.25", "-o", out});
  INFO("stderr: " << r.err);
  CHECK(r.code == 2);
  const auto l = lines(r.err);
  REQUIRE(!l.empty());
  int errors = 0;
  for (const auto& x : l) errors += x.rfind("error:", 0) == 0;
  CHECK(errors == 1);
  CHECK(l.back().rfind("error:", 0) == 0);
  for (const auto& x : l) CHECK((x.rfind("error:", 0) == 0 || x.rfind("warning:", 0) == 0));
}

// box_with_degenerate.off = the 2x3x5 box (12 triangles) + one zero-area triangle. It is dropped
// with a warning and counted; the rest is the box of test_engine.cpp at r = 1/4: 3 classes,
// 6 + 12 + 8 instances, 12 triangles left.
TEST_CASE("CLI: a zero-area triangle is dropped with a warning and counted", "[cli]") {
  const fs::path out = temp_dir() / "degenerate_out";
  Run r = run({"decompose", engine_data("box_with_degenerate.off"), "--r", "0.25", "-o", out.string()});
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.err.find("warning") != std::string::npos);
  CHECK(r.err.find("error:") == std::string::npos);
  REQUIRE(fs::exists(out / "decomposition.json"));
  nlohmann::json j = nlohmann::json::parse(slurp(out / "decomposition.json"));
  CHECK(j["dropped_degenerate"] == 1);
  CHECK(j["r"] == "0.25");
  CHECK(j["r2"] == "1/16");
  CHECK(j["stats"]["triangles"] == 12);
  CHECK(j["classes"].size() == 3);
  CHECK(j["instances"].size() == 26);
  CHECK(fs::exists(out / "tiles.ply"));
}

// --no-carry computes every cell of the keep instead of carrying the congruent ones: no cell is
// carried then, the two routes have as many cells in all, and the same classes and instances.
TEST_CASE("CLI: decompose --no-carry computes every cell, with the same result", "[cli]") {
  auto decomposed = [](const std::string& name, const std::vector<std::string>& extra) {
    const fs::path out = temp_dir() / name;
    std::vector<std::string> args{"decompose", scenes::data_path("keep.off"), "--r", "1/4", "-o", out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    Run r = run(args);
    INFO("stderr: " << r.err);
    REQUIRE(r.code == 0);
    return nlohmann::json::parse(slurp(out / "decomposition.json"));
  };
  const nlohmann::json carried = decomposed("carry_out", {}), direct = decomposed("no_carry_out", {"--no-carry"});
  CHECK(carried["stats"]["cells"]["carried"].get<int>() > 0);
  CHECK(direct["stats"]["cells"]["carried"] == 0);
  CHECK(carried["stats"]["cells"]["computed"].get<int>() + carried["stats"]["cells"]["carried"].get<int>() ==
        direct["stats"]["cells"]["computed"].get<int>());
  CHECK(carried["classes"].size() == direct["classes"].size());
  CHECK(carried["instances"].size() == direct["instances"].size());
}

// data/box_2x3x5.off: 8 vertices, 2 triangles per face = 12, 6 planes, 12 feature edges (the box
// edges; the face diagonals join coplanar faces), one connected component.
TEST_CASE("CLI: the engine runs in a private directory, relative paths still work", "[cli]") {
  // decompose runs the engine in a fresh directory under TMPDIR (CORE writes its diagnostics file
  // into the working directory): the relative input and output paths must still mean the caller's
  // directory, and the private directory must be gone afterwards.
  const fs::path home = temp_dir() / "sandbox_home", tmp = temp_dir() / "sandbox_tmp";
  fs::remove_all(home);
  fs::remove_all(tmp);
  fs::create_directories(home);
  fs::create_directories(tmp);
  fs::copy_file(box(), home / "box.off");
  const Run r = run_in(home, "TMPDIR=" + quote(tmp.string()), {"decompose", "box.off", "--r", "1/4", "-o", "rel_out"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(fs::exists(home / "rel_out" / "decomposition.json"));
  CHECK(fs::exists(home / "rel_out" / "tiles.ply"));
  CHECK(fs::is_empty(tmp));
}

TEST_CASE("CLI: info on the bundled box", "[cli]") {
  Run r = run({"info", box()});
  INFO("stdout: " << r.out << "\nstderr: " << r.err);
  REQUIRE(r.code == 0);
  std::map<std::string, std::string> kv;
  for (const auto& l : lines(r.out)) {
    auto c = l.find(':');
    if (c == std::string::npos) continue;
    std::string k = l.substr(0, c), v = l.substr(c + 1);
    v.erase(0, v.find_first_not_of(' '));
    kv[k] = v;
  }
  CHECK(kv["triangles"] == "12");
  CHECK(kv["vertices"] == "8");
  CHECK(kv["planes"] == "6");
  CHECK(kv["feature edges"] == "12");
  CHECK(kv["components"] == "1");
}
