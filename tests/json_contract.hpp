// The SPEC §4 decomposition.json contract, checked the same way for every producer (the exact
// engine, the voxel method, hand-built decompositions): keys and their order, exact strings for
// motions, instance/class cross references, integer stats.
#pragma once
#include <catch2/catch.hpp>

#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "microtiles/rational.hpp"

inline void check_json_contract(const std::string& text) {
  using json = nlohmann::json;
  const json j = json::parse(text);
  const nlohmann::ordered_json oj = nlohmann::ordered_json::parse(text);
  std::vector<std::string> keys = {"format", "input", "r", "r2", "oriented", "reflections", "complete",
                                   "irrational_alignments", "irrational_unresolved", "dropped_degenerate", "dropped_duplicate",
                                   "method"};
  const bool voxel = j.value("method", "") == "voxel";
  if (voxel) keys.push_back("h");  // voxel only: the cube side, right after "method"
  // Then the one top-level extension (issue 5), always present so that files written before it
  // can be told apart.
  for (const char* k : {"transforms", "instances", "classes", "stats", "adjacency"}) keys.push_back(k);
  std::vector<std::string> got;
  for (auto it = oj.begin(); it != oj.end(); ++it) got.push_back(it.key());
  CHECK(got == keys);

  CHECK(j["format"] == "microtiles/2");
  CHECK(j["input"].is_string());
  CHECK(j["r"].is_string());
  REQUIRE(j["r2"].is_string());
  CHECK(microtiles::parse_rational(j["r2"].get<std::string>()));
  CHECK(j["oriented"].is_boolean());
  CHECK(j["reflections"].is_boolean());
  CHECK(j["complete"].is_boolean());
  CHECK(j["irrational_alignments"].is_number_integer());
  REQUIRE(j["irrational_unresolved"].is_number_integer());
  CHECK(j["irrational_unresolved"] <= j["irrational_alignments"]);
  // Only alignments no exact test excludes can make a result incomplete (SPEC §3).
  if (j["irrational_unresolved"] == 0 && j["method"] == "exact") CHECK(j["complete"] == true);
  CHECK(j["dropped_degenerate"].is_number_integer());
  CHECK(j["dropped_duplicate"].is_number_integer());
  CHECK((j["method"] == "exact" || j["method"] == "voxel"));
  if (voxel) {
    REQUIRE(j["h"].is_string());
    auto h = microtiles::parse_rational(j["h"].get<std::string>());
    REQUIRE(h);
    CHECK(sgn(*h) > 0);
  }

  REQUIRE(j["transforms"].is_array());
  REQUIRE(!j["transforms"].empty());
  for (size_t i = 0; i < j["transforms"].size(); ++i) {
    const json& t = j["transforms"][i];
    CHECK(t["id"] == i);
    REQUIRE(t["rotation"].size() == 3);
    for (const json& row : t["rotation"]) {
      REQUIRE(row.size() == 3);
      for (const json& x : row) CHECK((x.is_string() && microtiles::parse_rational(x.get<std::string>())));
    }
    REQUIRE(t["translation"].size() == 3);
    for (const json& x : t["translation"]) CHECK((x.is_string() && microtiles::parse_rational(x.get<std::string>())));
  }
  CHECK(j["transforms"][0]["rotation"] == json::parse(R"([["1","0","0"],["0","1","0"],["0","0","1"]])"));
  CHECK(j["transforms"][0]["translation"] == json::parse(R"(["0","0","0"])"));

  const size_t nt = j["transforms"].size(), ni = j["instances"].size(), nc = j["classes"].size();
  const std::set<std::string> kinds = {"planar", "extrusion", "discrete", "unassigned"};
  for (size_t i = 0; i < ni; ++i) {
    const json& in = j["instances"][i];
    CHECK(in["id"] == i);
    REQUIRE(in["class"].is_number_integer());
    CHECK(in["class"].get<size_t>() < nc);
    REQUIRE(in["kind"].is_string());
    CHECK(kinds.count(in["kind"].get<std::string>()) == 1);
    CHECK(in["area"].is_number());
    const bool discrete = in["kind"] == "discrete";
    // F_o: a canonical motion (microtiles/2's compact form), the full list, or both (--fo-lists).
    CHECK((discrete ? in.contains("transforms") || in.contains("canonical") : !in.contains("transforms") && !in.contains("canonical")));
    CHECK(in.contains("direction") == (in["kind"] == "extrusion"));
    if (in.contains("canonical")) CHECK(in["canonical"].get<size_t>() < nt);
    if (discrete && in.contains("transforms")) {
      for (const json& m : in["transforms"]) CHECK(m.get<size_t>() < nt);
      if (in.contains("images") && !in["images"].empty()) CHECK(in["images"].size() == in["transforms"].size());
    }
  }
  std::set<size_t> listed;
  for (size_t c = 0; c < nc; ++c) {
    const json& cl = j["classes"][c];
    CHECK(cl["id"] == c);
    if (cl.contains("representative")) {  // compact form: τ_0 first, G sorted, tables of n |G| slots
      CHECK(cl["kind"] == "discrete");
      CHECK(cl["representative"] == cl["instances"][0]);
      REQUIRE(cl["stabilizer"].is_array());
      CHECK(!cl["stabilizer"].empty());
      for (const json& m : cl["stabilizer"]) CHECK(m.get<size_t>() < nt);
      for (const json& table : cl["docking"]) CHECK(table.size() == cl["instances"].size() * cl["stabilizer"].size());
    }
    for (const json& i : cl["instances"]) {
      REQUIRE(i.get<size_t>() < ni);
      CHECK(j["instances"][i.get<size_t>()]["class"] == c);
      CHECK(j["instances"][i.get<size_t>()]["kind"] == cl["kind"]);
      listed.insert(i.get<size_t>());
    }
  }
  CHECK(listed.size() == ni);  // every instance in exactly one class

  const json& s = j["stats"];
  for (const char* k : {"triangles", "vertices", "planes", "feature_edges", "feature_lines", "frames",
                        "candidates", "motions", "fo_motions", "tiles", "classes"})
    CHECK(s[k].is_number_integer());
  CHECK(s["tiles"] == ni);
  CHECK(s["classes"] == nc);
  for (const char* k : {"read", "features", "candidates", "slippage", "regions", "overlay", "classes", "total"})
    CHECK(s["seconds"][k].is_number());
}
