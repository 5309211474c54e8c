// `microtiles verify` (src/analysis/verify.cpp): the independent pointwise checker. It must pass on correct
// decompositions, fail (exit 1, naming the check) on corrupted copies of them, honour the
// convention the decomposition records, and reject bad input with exit 2 and one line.
//
// Corrupted copies drop "adjacency" (its docking images are lists parallel to F_o, so editing F_o
// without it would be malformed input, exit 2, not the failing check we want to see).
//
// Sampling is area-weighted, so discrete tiles must cover enough of S to be hit: the box at
// r = 9/10 has 8 corner tiles of 3 r x r squares each (19.44 of its 62 units of area), the L prism
// at r = 0.45 two discrete classes with several instances. A corruption of one instance shows at
// every sample of its class: the classes check compares F_o(T x)'s instance with F_o(x) T^-1 for
// every T in F_o(x), and those T reach every instance of the class.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.hpp"
#include "scenes.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

using namespace cli_test;

int lines_of(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

// `microtiles decompose MESH ARGS -o DIR` into a fresh directory, once per name and process.
std::string decomposed(const std::string& scene, const std::vector<std::string>& args, const std::string& name,
                       const std::string& command = "decompose") {
  static std::map<std::string, std::string> done;
  auto it = done.find(name);
  if (it != done.end()) return it->second;
  const std::string dir = (temp_dir() / ("verify_" + name)).string();
  std::vector<std::string> a = {command, scenes::data_path(scene), "-o", dir, "--threads", "2"};
  a.insert(a.end(), args.begin(), args.end());
  const Run r = run(a);
  INFO(r.err);
  REQUIRE(r.code == 0);
  return done[name] = dir;
}

struct Verified {
  Run run;
  json report;
};

Verified verify(const std::string& scene, const std::string& dir, const std::vector<std::string>& args = {}) {
  std::vector<std::string> a = {"verify", scenes::data_path(scene), dir, "--json"};
  a.insert(a.end(), args.begin(), args.end());
  Verified v;
  v.run = run(a);
  INFO("stderr: " << v.run.err);
  REQUIRE((v.run.code == 0 || v.run.code == 1));
  v.report = json::parse(v.run.out);
  return v;
}

long long failed(const json& report, const char* check) { return report["checks"][check]["failed"].get<long long>(); }
long long checked(const json& report, const char* check) { return report["checks"][check]["checked"].get<long long>(); }

// A copy of `dir` whose decomposition.json is passed through `edit` (without "adjacency").
template <class Edit>
std::string corrupted(const std::string& dir, const std::string& name, Edit edit) {
  const fs::path out = temp_dir() / ("verify_corrupt_" + name);
  fs::remove_all(out);
  fs::create_directories(out);
  fs::copy_file(fs::path(dir) / "tiles.ply", out / "tiles.ply");
  json d = json::parse(slurp(fs::path(dir) / "decomposition.json"));
  d.erase("adjacency");
  // Written with --fo-lists, the file has F_o twice; the compact form is dropped so that an edit
  // of the lists is what verify reads (a class without compact form, as the voxel method writes).
  bool lists = true;
  for (const json& i : d["instances"]) lists = lists && (i["kind"] != "discrete" || i.contains("transforms"));
  if (lists) {
    for (json& i : d["instances"]) i.erase("canonical");
    for (json& c : d["classes"])
      for (const char* k : {"representative", "stabilizer", "docking"}) c.erase(k);
  }
  edit(d);
  std::ofstream(out / "decomposition.json") << d.dump(1);
  return out.string();
}

// The discrete instance of largest area (lowest id on ties).
json& largest_discrete(json& d) {
  json* best = nullptr;
  for (json& i : d["instances"])
    if (i["kind"] == "discrete" && (!best || i["area"].get<double>() > (*best)["area"].get<double>())) best = &i;
  REQUIRE(best);
  return *best;
}

// Removes transforms[k] (and the parallel images[k]).
void erase_motion(json& inst, size_t k) {
  inst["transforms"].erase(k);
  if (inst.contains("images")) inst["images"].erase(k);
}

}  // namespace

TEST_CASE("verify: correct decompositions pass in the default convention", "[verify]") {
  struct Case {
    const char* scene;
    std::vector<std::string> r;
    const char* name;
    int min_discrete;  // discrete samples expected at least (150 samples, area-weighted)
  };
  const std::vector<Case> cases = {{"box_2x3x5.off", {}, "box_default", 0},
                                   {"box_2x3x5.off", {"--r", "9/10"}, "box_r09", 20},   // 31 % of S
                                   {"l_prism.off", {}, "l_prism_default", 0},
                                   {"l_prism.off", {"--r", "0.45"}, "l_prism_r045", 15},  // 23 %
                                   {"keep.off", {}, "keep_default", 0},
                                   {"keep.off", {"--r", "1/4"}, "keep_r4", 1}};  // 5 %
  for (const Case& c : cases) {
    DYNAMIC_SECTION(c.name) {
      const std::string dir = decomposed(c.scene, c.r, c.name);
      const Verified v = verify(c.scene, dir, {"--samples", "150"});
      INFO(v.run.out);
      CHECK(v.run.code == 0);
      CHECK(v.report["pass"] == true);
      CHECK(v.report["samples"] == 150);
      CHECK(checked(v.report, "kind") == 150);  // exact decompositions have no "unassigned" tiles
      for (const char* k : {"kind", "soundness", "completeness", "classes", "partition"}) CHECK(failed(v.report, k) == 0);
      CHECK(v.report["not_decidable"] == 0);  // axis-parallel scenes: every alignment is rational
      if (c.min_discrete > 0) {
        CHECK(checked(v.report, "soundness") >= c.min_discrete);
        CHECK(checked(v.report, "completeness") == checked(v.report, "soundness"));
        CHECK(v.report["candidates"].get<long long>() > 0);
      }
    }
  }
}

TEST_CASE("verify: the border route and the polygon-set route agree on every P_T test", "[verify]") {
  // --cross-check decides each x in P_T twice and stops with an internal error (exit 3) on a
  // disagreement; under both conventions and with reflections (improper motions, R n transport).
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"l_prism.off", {"--r", "1/4"}},
      {"l_prism.off", {"--r", "1/4", "--oriented"}},
      {"keep.off", {"--r", "1/4", "--reflections"}},
      {"staircase.off", {"--r", "1/4", "--oriented"}}};
  int n = 0;
  for (const auto& [scene, args] : cases) {
    const std::string dir = decomposed(scene, args, "cross_" + std::to_string(n++));
    const Verified v = verify(scene, dir, {"--samples", "150", "--cross-check"});
    INFO(scene << " " << v.run.out);
    CHECK(v.run.code == 0);
    CHECK(v.report["motions_tested"].get<long long>() > 100);
  }
}

TEST_CASE("verify: corrupted decompositions fail with the check named", "[verify]") {
  const std::string box = decomposed("box_2x3x5.off", {"--r", "9/10", "--fo-lists"}, "box_r09_lists");
  const std::vector<std::string> samples = {"--samples", "300"};
  {  // the pristine copy passes (so what fails below is the corruption)
    const Verified v = verify("box_2x3x5.off", corrupted(box, "none", [](json&) {}), samples);
    CHECK(v.run.code == 0);
  }

  SECTION("(a) one motion dropped from one instance's F_o") {
    const std::string dir = corrupted(box, "drop", [](json& d) {
      json& inst = largest_discrete(d);
      REQUIRE(inst["transforms"].size() > 1);
      erase_motion(inst, 1);  // transforms[0] is the identity
    });
    const Verified v = verify("box_2x3x5.off", dir, samples);
    INFO(v.run.out);
    CHECK(v.run.code == 1);
    CHECK(v.report["pass"] == false);
    // Completeness at the instance itself, classes at every corner (F_o(Tx) != F_o(x) T^-1).
    CHECK(failed(v.report, "classes") > 0);
    CHECK(failed(v.report, "soundness") == 0);
    CHECK(failed(v.report, "kind") == 0);
    const Run text = run({"verify", scenes::data_path("box_2x3x5.off"), dir, "--samples", "300"});
    CHECK(text.code == 1);
    CHECK(text.out.find("[classes]") != std::string::npos);
    CHECK(text.out.find("result: FAIL") != std::string::npos);
  }

  SECTION("(b) the classes of two instances of two classes swapped") {
    const std::string lp = decomposed("l_prism.off", {"--r", "0.45", "--fo-lists"}, "l_prism_r045_lists");
    const std::string dir = corrupted(lp, "swap", [](json& d) {
      // The two discrete classes of largest area with at least two instances each.
      std::vector<json*> cls;
      for (json& c : d["classes"])
        if (c["kind"] == "discrete" && c["instances"].size() >= 2) cls.push_back(&c);
      REQUIRE(cls.size() >= 2);
      auto area = [&](const json* c) {
        double a = 0;
        for (int i : (*c)["instances"]) a += d["instances"][i]["area"].get<double>();
        return a;
      };
      std::sort(cls.begin(), cls.end(), [&](const json* a, const json* b) { return area(a) > area(b); });
      json &c1 = *cls[0], &c2 = *cls[1];
      const int a = c1["instances"][0], b = c2["instances"][0];
      d["instances"][a]["class"] = c2["id"];
      d["instances"][b]["class"] = c1["id"];
      c1["instances"][0] = b;
      c2["instances"][0] = a;
      for (json* c : {&c1, &c2}) {
        std::vector<int> ids = (*c)["instances"];
        std::sort(ids.begin(), ids.end());
        (*c)["instances"] = ids;
      }
    });
    const Verified v = verify("l_prism.off", dir, samples);
    INFO(v.run.out);
    CHECK(v.run.code == 1);
    CHECK(failed(v.report, "classes") > 0);
    // F_o and kinds are untouched.
    CHECK(failed(v.report, "soundness") == 0);
    CHECK(failed(v.report, "completeness") == 0);
    CHECK(failed(v.report, "kind") == 0);
    bool named = false;
    for (const json& f : v.report["failures"]) named = named || (f["check"] == "classes" && f["detail"].get<std::string>().find("class") != std::string::npos);
    CHECK(named);
  }

  SECTION("(c) a motion that is not in F_o added to one instance") {
    const std::string dir = corrupted(box, "add", [](json& d) {
      json& inst = largest_discrete(d);
      std::vector<int> fo = inst["transforms"];
      // A translation by 1/7 along x: it moves the corner's faces off their own planes' regions
      // near the corner (the face x = 0 onto x = 1/7, where S has nothing).
      json t;
      t["id"] = d["transforms"].size();
      t["rotation"] = json::array({json::array({"1", "0", "0"}), json::array({"0", "1", "0"}), json::array({"0", "0", "1"})});
      t["translation"] = json::array({"1/7", "0", "0"});
      d["transforms"].push_back(t);
      fo.push_back(t["id"]);
      inst["transforms"] = fo;  // still sorted: the new id is the largest
      if (inst.contains("images")) inst["images"].push_back(-1);
    });
    const Verified v = verify("box_2x3x5.off", dir, samples);
    INFO(v.run.out);
    CHECK(v.run.code == 1);
    CHECK(failed(v.report, "soundness") > 0);
    CHECK(failed(v.report, "kind") == 0);
    bool named = false;
    for (const json& f : v.report["failures"])
      if (f["check"] == "soundness") {
        named = true;
        REQUIRE(f["claimed"].size() == 1);  // the offending motion, as an exact matrix
        CHECK(f["claimed"][0] == "R = [[1, 0, 0], [0, 1, 0], [0, 0, 1]], t = [1/7, 0, 0]");
        CHECK(f["point"].size() == 3);
      }
    CHECK(named);
  }

  SECTION("(d) an extrusion direction turned") {
    const std::string dir = corrupted(box, "direction", [](json& d) {
      for (json& i : d["instances"])
        if (i["kind"] == "extrusion") {
          const bool along_x = i["direction"][0] != "0";
          i["direction"] = along_x ? json::array({"0", "1", "0"}) : json::array({"1", "0", "0"});
        }
    });
    const Verified v = verify("box_2x3x5.off", dir, samples);
    CHECK(v.run.code == 1);
    CHECK(failed(v.report, "kind") > 0);
    CHECK(failed(v.report, "soundness") == 0);
  }

  SECTION("(e) an instance area changed") {
    const std::string dir = corrupted(box, "area", [](json& d) {
      json& inst = largest_discrete(d);
      inst["area"] = inst["area"].get<double>() + 0.01;
    });
    const Verified v = verify("box_2x3x5.off", dir, {"--samples", "20"});
    CHECK(v.run.code == 1);
    CHECK(failed(v.report, "partition") == 1);
    CHECK(failed(v.report, "kind") == 0);
  }
}

TEST_CASE("verify: the decomposition's own convention is honoured", "[verify]") {
  // The keep at r = 1/4: its oriented F_o are smaller (a convex and a concave corner differ), so
  // reading an oriented decomposition as unoriented misses r-symmetries, and the converse claims
  // motions that are not symmetries once outward sides count.
  const std::string oriented = decomposed("keep.off", {"--r", "1/4", "--oriented"}, "keep_r4_oriented");
  const std::string plain = decomposed("keep.off", {"--r", "1/4"}, "keep_r4");
  auto flipped = [](const std::string& dir, const std::string& name, const char* key) {
    return corrupted(dir, name, [key](json& d) { d[key] = !d[key].get<bool>(); });
  };
  const std::vector<std::string> samples = {"--samples", "300"};
  CHECK(verify("keep.off", oriented, samples).run.code == 0);
  {
    const Verified v = verify("keep.off", flipped(oriented, "keep_or_as_plain", "oriented"), samples);
    CHECK(v.run.code == 1);
    CHECK(v.report["oriented"] == false);
    CHECK(failed(v.report, "completeness") > 0);
    CHECK(failed(v.report, "soundness") == 0);
  }
  {
    const Verified v = verify("keep.off", flipped(plain, "keep_plain_as_or", "oriented"), samples);
    CHECK(v.run.code == 1);
    CHECK(failed(v.report, "soundness") > 0);
  }
  // Reflections: the box's corner tiles under --reflections claim improper motions, which
  // "reflections": false does not admit; without them the mirror symmetries go missing.
  const std::string refl = decomposed("box_2x3x5.off", {"--r", "9/10", "--reflections"}, "box_r09_refl");
  CHECK(verify("box_2x3x5.off", refl, samples).run.code == 0);
  {
    const Verified v = verify("box_2x3x5.off", flipped(refl, "box_refl_as_proper", "reflections"), samples);
    CHECK(v.run.code == 1);
    CHECK(failed(v.report, "soundness") > 0);
  }
  {
    const std::string box = decomposed("box_2x3x5.off", {"--r", "9/10"}, "box_r09");
    const Verified v = verify("box_2x3x5.off", flipped(box, "box_proper_as_refl", "reflections"), samples);
    CHECK(v.run.code == 1);
    CHECK(failed(v.report, "completeness") > 0);
    CHECK(failed(v.report, "soundness") == 0);
  }
}

TEST_CASE("verify: irrational alignments are counted as not decidable, not failed", "[verify]") {
  // The wedge's sloped edge has direction (0, 1, 2): aligning it with an axis-parallel edge of
  // the same frame invariants needs the scale sqrt(5) (README: the engine reports 24 such).
  const std::string dir = decomposed("wedge.off", {"--r", "1/4"}, "wedge_r4");
  const Verified v = verify("wedge.off", dir, {"--samples", "1000"});
  INFO(v.run.out);
  CHECK(v.run.code == 0);
  CHECK(v.report["not_decidable"].get<long long>() > 0);
  CHECK(failed(v.report, "completeness") == 0);
}

TEST_CASE("verify: voxel decompositions are judged by the same rule, disagreements with their distance", "[verify][voxel]") {
  // At resolution 128 (h = diag/128) the keep's voxel tiles put some points near the exact
  // borders into the neighbouring kind; each disagreement carries its distance to the nearest
  // triangle of another instance, and at this resolution they all lie within 2h of one.
  const std::string dir = decomposed("keep.off", {"--resolution", "128"}, "keep_voxel128", "voxel");
  const Verified v = verify("keep.off", dir, {"--samples", "400"});
  INFO(v.run.out);
  CHECK(v.report["method"] == "voxel");
  CHECK(v.report["unassigned"].get<long long>() > 0);
  CHECK(checked(v.report, "kind") + v.report["unassigned"].get<long long>() == 400);
  CHECK(failed(v.report, "partition") == 0);  // its pieces still tessellate S
  CHECK(v.run.code == (v.report["pass"] == true ? 0 : 1));
  const double h = std::sqrt(16.0 + 16.0 + 25.0) / 128;
  for (const json& f : v.report["failures"]) {
    REQUIRE(f.contains("other_instance_distance"));
    CHECK(f["other_instance_distance"].get<double>() < 2 * h);
  }
}

TEST_CASE("verify: the same seed gives the same report", "[verify]") {
  const std::string dir = decomposed("l_prism.off", {"--r", "0.45"}, "l_prism_r045");
  auto report = [&](const char* seed) {
    json j = verify("l_prism.off", dir, {"--samples", "100", "--seed", seed}).report;
    j.erase("seconds");
    return j;
  };
  const json a = report("5"), b = report("5");
  CHECK(a == b);
  CHECK(a["samples"] == 100);
}

TEST_CASE("verify: bad input exits with code 2 and one 'error:' line", "[verify][cli]") {
  const std::string box = decomposed("box_2x3x5.off", {"--r", "9/10"}, "box_r09");
  const std::string mesh = scenes::data_path("box_2x3x5.off");
  auto check_error = [](const std::vector<std::string>& args) {
    std::vector<std::string> a = {"verify"};
    a.insert(a.end(), args.begin(), args.end());
    const Run r = run(a);
    std::string joined;
    for (const auto& s : args) joined += s + " ";
    INFO("microtiles verify " << joined << "\nstderr: " << r.err);
    CHECK(r.code == 2);
    CHECK(lines_of(r.err) == 1);
    CHECK(r.err.rfind("error:", 0) == 0);
    CHECK(r.out.empty());
  };
  SECTION("missing directory") { check_error({mesh, (temp_dir() / "no_such_dir").string()}); }
  SECTION("missing mesh") { check_error({(temp_dir() / "no_such.off").string(), box}); }
  SECTION("missing tiles.ply") {
    const fs::path d = temp_dir() / "verify_no_ply";
    fs::create_directories(d);
    fs::copy_file(fs::path(box) / "decomposition.json", d / "decomposition.json", fs::copy_options::overwrite_existing);
    check_error({mesh, d.string()});
  }
  SECTION("malformed JSON") {
    const fs::path d = temp_dir() / "verify_bad_json";
    fs::create_directories(d);
    fs::copy_file(fs::path(box) / "tiles.ply", d / "tiles.ply", fs::copy_options::overwrite_existing);
    std::ofstream(d / "decomposition.json") << "{\"format\": \"microtiles/1\", \"transforms\": [";
    check_error({mesh, d.string()});
  }
  SECTION("a tiles.ply whose header announces more faces than it holds") {
    const fs::path d = temp_dir() / "verify_lying_ply";
    fs::create_directories(d);
    fs::copy_file(fs::path(box) / "decomposition.json", d / "decomposition.json", fs::copy_options::overwrite_existing);
    std::string ply = slurp(fs::path(box) / "tiles.ply");
    const size_t at = ply.find("element face ");
    REQUIRE(at != std::string::npos);
    const size_t end = ply.find('\n', at);
    const long faces = std::stol(ply.substr(at + 13, end - at - 13));
    ply.replace(at, end - at, "element face " + std::to_string(faces + 10));
    std::ofstream(d / "tiles.ply", std::ios::binary) << ply;
    check_error({mesh, d.string()});
  }
  SECTION("a tiles.ply instance that decomposition.json does not have") {
    const fs::path d = temp_dir() / "verify_bad_instance";
    fs::create_directories(d);
    fs::copy_file(fs::path(box) / "decomposition.json", d / "decomposition.json", fs::copy_options::overwrite_existing);
    std::string ply = slurp(fs::path(box) / "tiles.ply");
    // The last face line: "3 a b c instance class r g b" -> instance 99999.
    const size_t last = ply.rfind('\n', ply.size() - 2) + 1;
    std::istringstream fields(ply.substr(last));
    std::vector<std::string> f;
    for (std::string w; fields >> w;) f.push_back(w);
    REQUIRE(f.size() == 9);
    f[4] = "99999";
    std::string line;
    for (const auto& w : f) line += (line.empty() ? "" : " ") + w;
    ply = ply.substr(0, last) + line + "\n";
    std::ofstream(d / "tiles.ply", std::ios::binary) << ply;
    check_error({mesh, d.string()});
  }
  SECTION("--samples 0") { check_error({mesh, box, "--samples", "0"}); }
  SECTION("--samples -3") { check_error({mesh, box, "--samples", "-3"}); }
  SECTION("--samples too large") { check_error({mesh, box, "--samples", "1000001"}); }
  SECTION("--samples abc") { check_error({mesh, box, "--samples", "abc"}); }
  SECTION("--margin -1") { check_error({mesh, box, "--margin", "-1"}); }
  SECTION("--margin abc") { check_error({mesh, box, "--margin", "abc"}); }
  SECTION("--margin not below r") { check_error({mesh, box, "--margin", "9/10"}); }
  SECTION("--seed -1") { check_error({mesh, box, "--seed", "-1"}); }
}
