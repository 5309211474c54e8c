// query, groups, rules, similar: what is done with a decomposition.
#include "cli.hpp"

namespace microtiles::cli {

// ---- query / groups ----

nlohmann::ordered_json motion_json(const Decomposition& d, int id) {
  const RigidMotion& m = d.motions.at(id);
  nlohmann::ordered_json j;
  j["id"] = id;
  nlohmann::ordered_json rot = nlohmann::ordered_json::array();
  for (int r = 0; r < 3; ++r)
    rot.push_back({to_string(m.R[3 * r]), to_string(m.R[3 * r + 1]), to_string(m.R[3 * r + 2])});
  j["rotation"] = rot;
  j["translation"] = {to_string(m.t.x), to_string(m.t.y), to_string(m.t.z)};
  return j;
}

std::string image_text(int i) { return i < 0 ? std::string("?") : std::to_string(i); }


int cmd_query(const QueryArgs& a) {
  if (a.cls_given && a.cls < 0) throw InputError("--class must be a class id >= 0");
  if (a.instances.empty() == !a.cls_given) throw InputError("query needs exactly one of --instances LIST and --class K");
  require_file_in(a.dir, "decomposition.json");
  Decomposition d = read_decomposition(a.dir);
  if (a.cls_given) {
    std::vector<int> motions = class_motions(d, a.cls);
    const TileClass& c = d.classes[a.cls];
    if (a.json) {
      nlohmann::ordered_json j;
      j["class"] = c.id;
      j["kind"] = to_string(c.kind);
      j["instances"] = c.instances;
      j["motions"] = nlohmann::ordered_json::array();
      for (int m : motions) j["motions"].push_back(motion_json(d, m));
      if (c.kind != TileKind::Discrete) j["note"] = "slippable class: its F_o are infinite and not enumerated";
      std::cout << dump(j, 1) << "\n";
    } else {
      std::cout << "class " << c.id << " (" << to_string(c.kind) << "), " << c.instances.size() << " instances:";
      for (int i : c.instances) std::cout << " " << i;
      std::cout << "\n";
      if (c.kind != TileKind::Discrete) {
        std::cout << "slippable class: its F_o are infinite (continuous families), not enumerated\n";
      } else {
        std::cout << "motions in the union of F_o over the class: " << motions.size() << "\n";
        for (int m : motions) std::cout << "  motion " << m << ": " << motion_text(d.motions[m]) << "\n";
      }
    }
    return 0;
  }
  QueryResult q = partial_symmetries(d, parse_id_list(a.instances));
  if (a.json) {
    nlohmann::ordered_json j;
    j["instances"] = q.instances;
    j["motions"] = nlohmann::ordered_json::array();
    for (size_t k = 0; k < q.motions.size(); ++k) {
      nlohmann::ordered_json m = motion_json(d, q.motions[k]);
      m["images"] = q.images[k];  // images[j]: where this motion sends instances[j] (-1: unknown)
      j["motions"].push_back(m);
    }
    std::cout << dump(j, 1) << "\n";
  } else {
    std::cout << "instances:";
    for (int i : q.instances) std::cout << " " << i;
    std::cout << "\nmotions in the intersection of their F_o: " << q.motions.size() << "\n";
    for (size_t k = 0; k < q.motions.size(); ++k) {
      std::cout << "  motion " << q.motions[k] << ": " << motion_text(d.motions[q.motions[k]]) << "\n    ";
      for (size_t j = 0; j < q.instances.size(); ++j)
        std::cout << (j ? ", " : "") << q.instances[j] << " -> " << image_text(q.images[k][j]);
      std::cout << "\n";
    }
  }
  return 0;
}

int cmd_groups(const std::string& dir, bool as_json) {
  require_file_in(dir, "decomposition.json");
  Decomposition d = read_decomposition(dir);
  std::vector<ClassGroup> groups = permutation_groups(d);
  if (as_json) {
    nlohmann::ordered_json j = nlohmann::ordered_json::array();
    for (const ClassGroup& g : groups) {
      nlohmann::ordered_json o;
      o["class"] = g.cls;
      o["n"] = g.n;
      o["instances"] = g.instances;
      o["representative"] = g.representative;
      o["self_order"] = g.self_motions.size();
      o["self_motions"] = g.self_motions;
      o["self_generators"] = g.self_generators;
      o["structure"] = "G_tau wr S_n";
      o["order"] = g.order;
      o["unknown_images"] = g.unknown_images;
      o["consistent"] = g.consistent;
      if (!g.consistent) o["inconsistency"] = g.inconsistency;
      nlohmann::ordered_json gens = nlohmann::ordered_json::array();
      for (size_t k = 0; k < g.generators.size(); ++k)
        gens.push_back({{"kind", g.generator_kinds[k]}, {"permutation", g.generators[k]},
                        {"motions", g.generator_motions[k]}});
      o["generators"] = gens;
      j.push_back(o);
    }
    std::cout << dump(nlohmann::ordered_json{{"classes", j}}, 1) << "\n";
    return 0;
  }
  std::cout << "discrete classes: " << groups.size() << "\n";
  for (const ClassGroup& g : groups) {
    std::cout << "class " << g.cls << ": n = " << g.n << ", |G_tau| = " << g.self_motions.size()
              << " (representative instance " << g.representative << "), group G_tau wr S_n of order "
              << g.self_motions.size() << "^" << g.n << " * " << g.n << "! = " << g.order << "\n";
    if (!g.consistent)
      std::cout << "  warning: the recorded instance images are inconsistent (" << g.inconsistency
                << "): the group data of this class is not reliable\n";
    std::cout << "  G_tau motions:";
    for (int m : g.self_motions) std::cout << " " << m;
    std::cout << "\n  generators:\n";
    for (size_t k = 0; k < g.generators.size(); ++k) {
      std::cout << "    " << g.generator_kinds[k] << ":";
      for (size_t i = 0; i < g.instances.size(); ++i)
        if (g.generators[k][i] != g.instances[i] || g.generator_motions[k][i] != 0)
          std::cout << " " << g.instances[i] << "->" << g.generators[k][i] << " by motion "
                    << image_text(g.generator_motions[k][i]) << ";";
      std::cout << "\n";
    }
    for (int m : g.self_generators) std::cout << "    motion " << m << ": " << motion_text(d.motions[m]) << "\n";
  }
  return 0;
}

// ---- rules ----

int cmd_rules(const std::string& dir, std::string out, bool as_json) {
  require_file_in(dir, "decomposition.json");
  if (out.empty()) out = dir + "/rules.json";  // (an empty -o was refused at parsing)
  check_output_file(out, "-o");
  Decomposition d = read_decomposition(dir);
  AssemblyRules ar = assembly_rules(d);
  check_stop();
  write_file_atomically(out, rules_json(d, ar, dir, 1) + "\n");
  if (as_json) {
    std::cout << rules_json(d, ar, dir, -1) << "\n";
    return 0;
  }
  std::cout << "adjacent instance pairs: " << d.adjacency.size() << "\nassembly rules: " << ar.rules.size() << "\n";
  for (size_t k = 0; k < ar.rules.size(); ++k) {
    const AssemblyRule& r = ar.rules[k];
    const TileAdjacency& rep = d.adjacency[r.representative];
    std::cout << "  rule " << k << ": class " << r.class_a << " (" << to_string(r.kind_a) << ") - class " << r.class_b
              << " (" << to_string(r.kind_b) << "), " << r.occurrences.size() << " occurrence(s)"
              << (r.up_to_motions ? "" : " (class pair; slippable F_o not enumerated)") << "; e.g. instances "
              << rep.a << "-" << rep.b << ", border length " << rep.length << "\n";
  }
  for (const SlippableBorders& sb : ar.slippable) {
    std::cout << "  slippable class " << sb.cls << " (" << to_string(sb.kind) << ") borders classes";
    for (int c : sb.bordering_classes) std::cout << " " << c;
    if (sb.bordering_classes.empty()) std::cout << " (none)";
    std::cout << (sb.borders_itself ? "; borders itself (" + std::to_string(sb.self_occurrences) + " pairs): extendable" : "; does not border itself")
              << "\n";
  }
  if (ar.unmatched > 0) std::cout << "warning: " << ar.unmatched << " motion image(s) matched no recorded adjacency\n";
  std::cout << "wrote " << out << "\n";
  return 0;
}

// ---- similar ----


int cmd_similar(const SimilarArgs& a) {
  Options o;
  o.threads = thread_count(a.threads);
  check_output_dir(a.out, "-o");
  Scene A = Scene::load(a.a), B = Scene::load(a.b);
  check_stop();
  // --r-rel is relative to A's bounding-box diagonal: A is the reference shape, both directions use
  // the same r, and the joint scene's diagonal would depend on the arbitrary separating gap.
  radius_options(A, a.r, a.r_rel, &o.r2, &o.r_text, " of A's diagonal");
  o.oriented = a.oriented;
  o.reflections = a.reflections;
  Similarity s = r_similarity(A, B, o);
  check_stop();
  const Decomposition& d = s.joint;
  std::vector<int> highlight;
  for (const auto* v : {&s.missing_in_a, &s.missing_in_b})
    for (const MissingClass& m : *v) highlight.push_back(m.cls);
  const std::string note = kSimilarityNote, moved = similarity_joint_text(s);
  write_decomposition_files(d, a.out, {{"similarity.json", similarity_json(s, a.a, a.b, 1) + "\n"}});
  if (a.png) {
    RenderOptions ro = iso_view();
    ro.highlight_classes = highlight;  // the classes one side lacks; everything else is dimmed
    write_folder_png(a.out, ro, a.out + "/similar.png");
  }
  if (a.json) {
    std::cout << similarity_json(s, a.a, a.b, -1) << "\n";
    return 0;
  }
  auto yn = [](bool b) { return b ? "yes" : "no"; };
  std::cout << "A: " << a.a << " (" << s.triangles_a << " triangles)\nB: " << a.b << " (" << s.triangles_b
            << " triangles)\n"
            << "r: " << o.r_text << "  (r^2 = " << to_string(o.r2) << "), "
            << (o.oriented ? "oriented" : "unoriented (paper)") << " convention\n"
            << "joint decomposition: " << moved << "\n"
            << "  " << d.classes.size() << " classes, " << d.instances.size() << " instances"
            << (d.complete ? "" : " (INCOMPLETE decomposition)") << "\n"
            << "B r-similar to A (B <= A): " << yn(s.b_in_a) << "\n"
            << "A r-similar to B (A <= B): " << yn(s.a_in_b) << "\n";
  auto list = [&](const char* title, const std::vector<MissingClass>& v) {
    if (v.empty()) return;
    std::cout << title << "\n";
    for (const MissingClass& m : v) {
      std::cout << "  class " << m.cls << " (" << to_string(m.kind) << "), " << m.instances.size()
                << " instance(s), area " << m.area << ":";
      for (int i : m.instances) std::cout << " " << i;
      std::cout << "\n";
    }
  };
  list("classes of B that A lacks:", s.missing_in_a);
  list("classes of A that B lacks:", s.missing_in_b);
  std::cout << "note: " << note << "\n"
            << "wrote " << a.out << "/similarity.json, decomposition.json, tiles.ply"
            << (a.png ? ", similar.png (missing classes highlighted)" : "") << "\n";
  return 0;
}

}  // namespace microtiles::cli
