// rules.json and similarity.json (SPEC §4's companions of decomposition.json): written by the
// library, so that C++ callers get the same files the CLI writes.
#include <nlohmann/json.hpp>

#include "microtiles/queries.hpp"
#include "microtiles/similar.hpp"
#include "io/exact_json.hpp"

namespace microtiles {

namespace {
using ojson = nlohmann::ordered_json;

std::string text_of(const ojson& j, int indent) {
  return j.dump(indent, ' ', false, ojson::error_handler_t::replace);  // a path need not be UTF-8
}

ojson missing_json(const Similarity& s, const std::vector<MissingClass>& v) {
  ojson arr = ojson::array();
  for (const MissingClass& m : v) {
    ojson o;
    o["class"] = m.cls;
    o["kind"] = to_string(m.kind);
    o["instances"] = m.instances;
    ojson areas = ojson::array();
    for (int i : m.instances) areas.push_back(s.joint.instances[i].area);
    o["instance_areas"] = areas;
    o["area"] = m.area;
    arr.push_back(o);
  }
  return arr;
}
}  // namespace

std::string rules_json(const Decomposition& d, const AssemblyRules& ar, const std::string& dir, int indent) {
  ojson j;
  j["format"] = "microtiles-rules/1";
  j["decomposition"] = dir;
  j["rules"] = ojson::array();
  for (size_t k = 0; k < ar.rules.size(); ++k) {
    const AssemblyRule& r = ar.rules[k];
    const TileAdjacency& rep = d.adjacency[r.representative];
    ojson o;
    o["id"] = k;
    o["classes"] = {r.class_a, r.class_b};
    o["kinds"] = {to_string(r.kind_a), to_string(r.kind_b)};
    o["count"] = r.occurrences.size();
    o["up_to_motions"] = r.up_to_motions;
    ojson occ = ojson::array();
    for (int e : r.occurrences) occ.push_back({d.adjacency[e].a, d.adjacency[e].b});
    o["occurrences"] = occ;
    ojson b;
    b["instances"] = {rep.a, rep.b};
    b["length"] = rep.length;
    b["polylines"] = rep.polylines;
    if (!rep.exact.empty()) b["exact"] = exact_json::borders(rep.exact);
    o["border"] = b;
    j["rules"].push_back(o);
  }
  j["slippable"] = ojson::array();
  for (const SlippableBorders& sb : ar.slippable)
    j["slippable"].push_back({{"class", sb.cls}, {"kind", to_string(sb.kind)}, {"bordering_classes", sb.bordering_classes},
                              {"borders_itself", sb.borders_itself}, {"self_occurrences", sb.self_occurrences}});
  j["same_class_discrete_pairs"] = ar.same_class_discrete;
  j["unmatched_images"] = ar.unmatched;
  j["note"] = "rules with a discrete class are reduced up to motions of its F_o; rules between two slippable "
              "classes are class pairs (their F_o are continuous families, not enumerated)";
  return text_of(j, indent);
}

std::string similarity_joint_text(const Similarity& s) {
  return "B was moved by the exact translation [" + to_string(s.offset.x) + ", " + to_string(s.offset.y) + ", " +
         to_string(s.offset.z) + "]: its bounding box starts " + to_string(s.gap) +
         " > 2r beyond A's along x, so no r-ball meets both parts";
}

const char* const kSimilarityNote =
    "the theorem (paper Sec. 5) is stated for (r+eps)-neighbourhoods; this test is exact for r itself";

std::string similarity_json(const Similarity& s, const std::string& a, const std::string& b, int indent) {
  const Options& o = s.joint.options;
  ojson j;
  j["format"] = "microtiles-similarity/1";
  j["a"] = a;
  j["b"] = b;
  j["r"] = o.r_text;
  j["r2"] = to_string(o.r2);
  j["oriented"] = o.oriented;
  j["reflections"] = o.reflections;
  j["complete"] = s.joint.complete;
  j["offset"] = {to_string(s.offset.x), to_string(s.offset.y), to_string(s.offset.z)};
  j["gap"] = to_string(s.gap);
  j["joint"] = similarity_joint_text(s);
  j["B_similar_to_A"] = s.b_in_a;                        // B ≼ A
  j["A_similar_to_B"] = s.a_in_b;                        // A ≼ B
  j["missing_in_A"] = missing_json(s, s.missing_in_a);  // classes of B that A lacks
  j["missing_in_B"] = missing_json(s, s.missing_in_b);  // classes of A that B lacks
  std::vector<int> ia, ib;
  for (size_t i = 0; i < s.side.size(); ++i) (s.side[i] == 0 ? ia : ib).push_back(static_cast<int>(i));
  j["instances_of_A"] = ia;
  j["instances_of_B"] = ib;
  j["note"] = kSimilarityNote;
  return text_of(j, indent);
}

}  // namespace microtiles
