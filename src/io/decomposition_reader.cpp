// decomposition.json read back (SPEC §4): every field checked, one-line messages naming the
// file, no nlohmann internals, nesting bounded. The writer is io/export.cpp.

#include "microtiles/queries.hpp"

#include <gmpxx.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <string_view>
#include <functional>
#include <tuple>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "io/compact_fo.hpp"
#include "util/progress.hpp"
#include "microtiles/scene.hpp"

namespace microtiles {

namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  return s;
}

struct Malformed {
  std::string what;
};

[[noreturn]] void bad(const std::string& what) { throw Malformed{what}; }

const json& field(const json& o, const char* key, const std::string& where) {
  if (!o.is_object()) bad(where + " is not an object");
  auto it = o.find(key);
  if (it == o.end()) bad(where + " has no \"" + key + "\"");
  return *it;
}

// Motions derived from coordinates of up to 1000 digits have longer numbers than any coordinate:
// digit counts are bounded only far out, exponents as for any input (RationalLimits).
constexpr RationalLimits kExactLimits{100000, 1000};

Rational exact(const json& v, const std::string& where) {
  if (!v.is_string()) bad(where + " is not an exact \"p/q\" string");
  const std::string& text = v.get_ref<const std::string&>();
  RationalParse why = RationalParse::Ok;
  auto q = parse_rational(text, kExactLimits, &why);
  if (!q)
    bad(where + " is not a rational: \"" + one_line(text.substr(0, 40)) + (text.size() > 40 ? "...\"" : "\"") +
        (why == RationalParse::OutOfRange ? " (" + rational_problem(text, kExactLimits) + ")" : std::string()));
  return *q;
}

int integer(const json& v, const std::string& where) {
  if (!v.is_number_integer()) bad(where + " is not an integer");
  // Range-checked: nlohmann's get<int>() would silently truncate 2^40.
  if (v.is_number_unsigned() ? v.get<std::uint64_t>() > std::uint64_t(std::numeric_limits<int>::max())
                             : (v.get<std::int64_t>() < std::numeric_limits<int>::min() ||
                                v.get<std::int64_t>() > std::numeric_limits<int>::max()))
    bad(where + " is out of range");
  return v.get<int>();
}

long long integer64(const json& v, const std::string& where) {
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > std::uint64_t(std::numeric_limits<long long>::max()))
    bad(where + " is out of range");
  return v.get<long long>();
}

Vec3 exact_vec(const json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 3) bad(where + " is not an array of 3 exact numbers");
  return {exact(v[0], where), exact(v[1], where), exact(v[2], where)};
}

TileKind kind_of(const json& v, const std::string& where) {
  if (!v.is_string()) bad(where + " is not a string");
  const std::string k = v.get<std::string>();
  if (k == "discrete") return TileKind::Discrete;
  if (k == "planar") return TileKind::Planar;
  if (k == "extrusion") return TileKind::Extrusion;
  if (k == "unassigned") return TileKind::Unassigned;
  bad(where + " is not discrete/planar/extrusion/unassigned: \"" + k + "\"");
}

std::vector<int> int_list(const json& v, const std::string& where) {
  if (!v.is_array()) bad(where + " is not an array");
  std::vector<int> out;
  for (const auto& x : v) out.push_back(integer(x, where));
  return out;
}

// 20-digit approximations of algebraic numbers (display and matching only): strings.
std::array<std::string, 2> approximations(const json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 2 || !v[0].is_string() || !v[1].is_string())
    bad(where + " is not two decimal strings");
  return {v[0].get<std::string>(), v[1].get<std::string>()};
}

ExactChart exact_chart(const json& v, const std::string& where) {
  if (!v.is_object()) bad(where + " is not an object");
  return {exact_vec(field(v, "o", where), where + " o"), exact_vec(field(v, "ea", where), where + " ea"),
          exact_vec(field(v, "eb", where), where + " eb")};
}

ExactArc exact_arc(const json& v, const std::string& where) {
  if (!v.is_object()) bad(where + " is not an object");
  ExactArc a;
  const json& conic = field(v, "conic", where);
  if (!conic.is_array() || conic.size() != 6) bad(where + " conic is not 6 exact numbers");
  for (size_t k = 0; k < 6; ++k) a.conic[k] = exact(conic[k], where + " conic");
  if (auto l = v.find("line"); l != v.end()) {
    const std::string w = where + " line";
    if (!l->is_object()) bad(w + " is not an object");
    a.line = ExactLine{exact(field(*l, "a", w), w), exact(field(*l, "b", w), w), exact(field(*l, "c", w), w),
                       exact(field(*l, "sqrt", w), w), integer(field(*l, "sign", w), w + " sign")};
  }
  a.orientation = integer(field(v, "orientation", where), where + " orientation");
  if (a.orientation < -1 || a.orientation > 1) bad(where + " orientation is not -1, 0 or 1");
  a.source = approximations(field(v, "source", where), where + " source");
  a.target = approximations(field(v, "target", where), where + " target");
  return a;
}

std::vector<ExactBorder> exact_borders(const json& v, const std::string& where) {
  if (!v.is_array()) bad(where + " is not an array");
  std::vector<ExactBorder> out;
  for (const json& o : v) {
    if (!o.is_object()) bad(where + " piece is not an object");
    ExactBorder b;
    if (auto l = o.find("line"); l != o.end()) {
      b.on_line = true;
      b.p = exact_vec(field(*l, "p", where), where + " p");
      b.d = exact_vec(field(*l, "d", where), where + " d");
      b.t = approximations(field(o, "t", where), where + " t");
    } else {
      b.chart = exact_chart(field(o, "chart", where), where + " chart");
      const json& arcs = field(o, "arcs", where);
      if (!arcs.is_array()) bad(where + " arcs is not an array");
      for (const json& a : arcs) b.arcs.push_back(exact_arc(a, where + " arc"));
    }
    out.push_back(std::move(b));
  }
  return out;
}

// SPEC §4's scalar fields (those a reader does not need are optional).
void parse_header(const json& j, Decomposition& d) {
  if (!j.is_object()) bad("top level is not an object");
  if (auto it = j.find("format"); it != j.end() && *it != "microtiles/1" && *it != "microtiles/2")
    bad("format is not microtiles/1 or microtiles/2");
  if (auto it = j.find("input"); it != j.end() && it->is_string()) d.input = it->get<std::string>();
  if (auto it = j.find("r"); it != j.end() && it->is_string()) d.options.r_text = it->get<std::string>();
  if (auto it = j.find("r2"); it != j.end()) d.options.r2 = exact(*it, "\"r2\"");
  if (auto it = j.find("oriented"); it != j.end() && it->is_boolean()) d.options.oriented = it->get<bool>();
  if (auto it = j.find("reflections"); it != j.end() && it->is_boolean()) d.options.reflections = it->get<bool>();
  if (auto it = j.find("complete"); it != j.end() && it->is_boolean()) d.complete = it->get<bool>();
  if (auto it = j.find("irrational_alignments"); it != j.end() && it->is_number_integer())
    d.irrational_alignments = integer64(*it, "\"irrational_alignments\"");
  if (auto it = j.find("irrational_unresolved"); it != j.end() && it->is_number_integer())
    d.irrational_unresolved = integer64(*it, "\"irrational_unresolved\"");
  if (auto it = j.find("dropped_degenerate"); it != j.end() && it->is_number_integer())
    d.dropped_degenerate = integer(*it, "\"dropped_degenerate\"");
  if (auto it = j.find("dropped_duplicate"); it != j.end() && it->is_number_integer())
    d.dropped_duplicate = integer(*it, "\"dropped_duplicate\"");
  if (auto it = j.find("method"); it != j.end() && it->is_string()) d.method = it->get<std::string>();
  if (auto it = j.find("h"); it != j.end()) d.h_text = to_string(exact(*it, "\"h\""));

}

void parse_transforms(const json& j, Decomposition& d) {
  const json& tr = field(j, "transforms", "the file");
  if (!tr.is_array()) bad("\"transforms\" is not an array");
  for (size_t i = 0; i < tr.size(); ++i) {
    const std::string where = "transform " + std::to_string(i);
    const json& t = tr[i];
    if (auto it = t.find("id"); it != t.end() && integer(*it, where + " id") != static_cast<int>(i))
      bad(where + " has id " + it->dump() + " (ids must be 0, 1, 2, ...)");
    const json& rot = field(t, "rotation", where);
    if (!rot.is_array() || rot.size() != 3) bad(where + " rotation is not 3 rows");
    RigidMotion m;
    for (int r = 0; r < 3; ++r) {
      Vec3 row = exact_vec(rot[r], where + " rotation row");
      for (int c = 0; c < 3; ++c) m.R[3 * r + c] = row[c];
    }
    m.t = exact_vec(field(t, "translation", where), where + " translation");
    if (!m.is_orthogonal()) bad(where + " rotation is not orthogonal");
    d.motions.push_back(std::move(m));
  }
  if (d.motions.empty() || !d.motions[0].is_identity()) bad("transform 0 is not the identity");
}

void parse_instances(const json& j, Decomposition& d) {
  const int nm = static_cast<int>(d.motions.size());
  const json& in = field(j, "instances", "the file");
  if (!in.is_array()) bad("\"instances\" is not an array");
  const int ni = static_cast<int>(in.size());
  for (int i = 0; i < ni; ++i) {
    const std::string where = "instance " + std::to_string(i);
    const json& o = in[i];
    TileInstance t;
    t.id = integer(field(o, "id", where), where + " id");
    if (t.id != i) bad(where + " has id " + std::to_string(t.id) + " (ids must be 0, 1, 2, ...)");
    t.cls = integer(field(o, "class", where), where + " class");
    t.kind = kind_of(field(o, "kind", where), where + " kind");
    auto motion = [&](int m) {
      if (m < 0 || m >= nm) bad(where + " refers to transform " + std::to_string(m) + " (there are " + std::to_string(nm) + ")");
      return m;
    };
    if (auto it = o.find("canonical"); it != o.end()) {
      if (t.kind != TileKind::Discrete) bad(where + " has a canonical motion but is not discrete");
      t.canonical = motion(integer(*it, where + " canonical"));
    }
    // Discrete instances list F_o (microtiles/1, --fo-lists, classes without compact form) or
    // name their canonical motion (microtiles/2); compact_fo.cpp expands and checks the latter.
    if (t.kind == TileKind::Discrete && (t.canonical < 0 || o.contains("transforms"))) {
      t.motions = int_list(field(o, "transforms", where), where + " transforms");
      for (int m : t.motions) motion(m);
      if (!std::is_sorted(t.motions.begin(), t.motions.end()) ||
          std::adjacent_find(t.motions.begin(), t.motions.end()) != t.motions.end())
        bad(where + " transforms are not sorted and distinct");
      if (auto it = o.find("images"); it != o.end()) {
        t.images = int_list(*it, where + " images");
        if (t.images.size() != t.motions.size()) bad(where + " has " + std::to_string(t.images.size()) + " images for " + std::to_string(t.motions.size()) + " transforms");
        for (int m : t.images)
          if (m < -1 || m >= ni) bad(where + " has image " + std::to_string(m) + " (there are " + std::to_string(ni) + " instances)");
      } else {
        t.images.assign(t.motions.size(), -1);  // written before the "images" extension
      }
    }
    if (auto it = o.find("direction"); it != o.end()) t.direction = exact_vec(*it, where + " direction");
    if (auto it = o.find("area"); it != o.end()) {
      if (!it->is_number()) bad(where + " area is not a number");
      t.area = it->get<double>();
    }
    d.instances.push_back(std::move(t));
  }

}

void parse_classes(const json& j, Decomposition& d) {
  const int ni = static_cast<int>(d.instances.size());
  const json& cl = field(j, "classes", "the file");
  if (!cl.is_array()) bad("\"classes\" is not an array");
  const int nc = static_cast<int>(cl.size());
  for (int c = 0; c < nc; ++c) {
    const std::string where = "class " + std::to_string(c);
    TileClass k;
    k.id = integer(field(cl[c], "id", where), where + " id");
    if (k.id != c) bad(where + " has id " + std::to_string(k.id) + " (ids must be 0, 1, 2, ...)");
    k.kind = kind_of(field(cl[c], "kind", where), where + " kind");
    k.instances = int_list(field(cl[c], "instances", where), where + " instances");
    if (auto it = cl[c].find("representative"); it != cl[c].end()) {
      k.representative = integer(*it, where + " representative");
      k.stabilizer = int_list(field(cl[c], "stabilizer", where), where + " stabilizer");
      if (auto dk = cl[c].find("docking"); dk != cl[c].end()) {
        if (!dk->is_array()) bad(where + " docking is not an array");
        for (const json& table : *dk) k.docking.push_back(int_list(table, where + " docking table"));
      }
    }
    for (int i : k.instances) {
      if (i < 0 || i >= ni) bad(where + " refers to instance " + std::to_string(i));
      if (d.instances[i].cls != c) bad(where + " lists instance " + std::to_string(i) + " of class " + std::to_string(d.instances[i].cls));
      if (d.instances[i].kind != k.kind) bad(where + " lists instance " + std::to_string(i) + " of another kind");
    }
    d.classes.push_back(std::move(k));
  }
  for (const auto& t : d.instances)
    if (t.cls < 0 || t.cls >= nc) bad("instance " + std::to_string(t.id) + " has class " + std::to_string(t.cls) + " (there are " + std::to_string(nc) + ")");

}

void parse_adjacency(const json& j, Decomposition& d) {
  const int ni = static_cast<int>(d.instances.size());
  d.adjacency_known = j.contains("adjacency");
  if (auto it = j.find("adjacency"); it != j.end()) {  // extension; files written before it lack it
    if (!it->is_array()) bad("\"adjacency\" is not an array");
    for (size_t e = 0; e < it->size(); ++e) {
      const std::string where = "adjacency " + std::to_string(e);
      const json& o = (*it)[e];
      TileAdjacency adj;
      const std::vector<int> ab = int_list(field(o, "instances", where), where + " instances");
      if (ab.size() != 2) bad(where + " does not name two instances");
      adj.a = ab[0];
      adj.b = ab[1];
      if (adj.a < 0 || adj.b >= ni || adj.a >= adj.b) bad(where + " names instances " + std::to_string(adj.a) + ", " + std::to_string(adj.b));
      if (auto f = o.find("length"); f != o.end()) {
        if (!f->is_number()) bad(where + " length is not a number");
        adj.length = f->get<double>();
      }
      if (auto f = o.find("polylines"); f != o.end()) {
        if (!f->is_array()) bad(where + " polylines is not an array");
        for (const json& line : *f) {
          if (!line.is_array()) bad(where + " polyline is not an array");
          std::vector<std::array<double, 3>> pts;
          for (const json& x : line) {
            if (!x.is_array() || x.size() != 3 || !x[0].is_number() || !x[1].is_number() || !x[2].is_number())
              bad(where + " polyline point is not 3 numbers");
            pts.push_back({x[0].get<double>(), x[1].get<double>(), x[2].get<double>()});
          }
          adj.polylines.push_back(std::move(pts));
        }
      }
      if (auto f = o.find("images"); f != o.end()) {
        adj.images = int_list(*f, where + " images");
        for (int m : adj.images)
          if (m < -1 || m >= ni) bad(where + " has image " + std::to_string(m));
      }
      if (auto f = o.find("carrier"); f != o.end()) adj.carrier = integer(*f, where + " carrier");
      if (auto f = o.find("exact"); f != o.end()) adj.exact = exact_borders(*f, where + " exact");
      if (!d.adjacency.empty() && std::make_pair(d.adjacency.back().a, d.adjacency.back().b) >= std::make_pair(adj.a, adj.b))
        bad(where + " is not sorted by (a, b) or repeats a pair");
      d.adjacency.push_back(std::move(adj));
    }
  }

}

void parse_stats(const json& j, Decomposition& d) {
  if (auto it = j.find("stats"); it != j.end() && it->is_object()) {
    auto get = [&](const char* k, auto& out) {
      auto f = it->find(k);
      if (f == it->end() || !f->is_number_integer()) return;
      if constexpr (sizeof(out) <= sizeof(int)) out = integer(*f, std::string("stats ") + k);
      else out = integer64(*f, std::string("stats ") + k);
    };
    get("triangles", d.stats.triangles);
    get("vertices", d.stats.vertices);
    get("planes", d.stats.planes);
    get("feature_edges", d.stats.feature_edges);
    get("feature_lines", d.stats.feature_lines);
    get("frames", d.stats.frames);
    get("candidates", d.stats.candidates);
    get("motions", d.stats.motions);
    get("copied_parts", d.stats.copied_parts);
  }
}

// Docking images name F_o(τ) of their discrete end, known once the compact form is expanded.
void check_docking_images(const Decomposition& d) {
  for (size_t e = 0; e < d.adjacency.size(); ++e) {
    const TileAdjacency& adj = d.adjacency[e];
    if (adj.images.empty()) continue;
    const std::string where = "adjacency " + std::to_string(e);
    const TileInstance &A = d.instances[size_t(adj.a)], &B = d.instances[size_t(adj.b)];
    if ((A.kind == TileKind::Discrete) == (B.kind == TileKind::Discrete))
      bad(where + " has docking images but not exactly one discrete instance");
    const TileInstance& tau = A.kind == TileKind::Discrete ? A : B;
    if (adj.images.size() != tau.motions.size())
      bad(where + " has " + std::to_string(adj.images.size()) + " images for " + std::to_string(tau.motions.size()) + " transforms");
  }
}

Decomposition parse(const json& j) {
  Decomposition d;
  parse_header(j, d);
  parse_transforms(j, d);
  parse_instances(j, d);
  parse_classes(j, d);
  parse_adjacency(j, d);
  parse_stats(j, d);
  return d;
}

// The lists the compact form stands for: a stage of its own, as it is quadratic in repetition
// (64 keeps: 12 s).
void expand(Decomposition& d) {
  ProgressStage stage("F_o from the compact form", 0);
  try {
    expand_compact_fo(d);
  } catch (const std::invalid_argument& e) {
    bad(e.what());
  }
  check_docking_images(d);
  d.stats.fo_motions = static_cast<long long>(d.motions.size());
}

}  // namespace

// The parse of decomposition.json's text, with one-line messages naming `label` (no nlohmann
// internals). Nesting is bounded first: the writer nests 6 levels, and json::dump recurses.
Decomposition read_decomposition_text(std::string_view text, const std::string& label) {
  std::optional<ProgressStage> reading(std::in_place, "reading " + label, 0);
  constexpr int kMaxDepth = 64;
  {
    int depth = 0;
    bool in_string = false;
    for (size_t i = 0; i < text.size(); ++i) {
      const char c = text[i];
      if (in_string) {
        if (c == '\\') ++i;
        else if (c == '"') in_string = false;
      } else if (c == '"') {
        in_string = true;
      } else if (c == '[' || c == '{') {
        if (++depth > kMaxDepth)
          throw InputError(label + ": malformed: nested deeper than " + std::to_string(kMaxDepth) + " levels");
      } else if (c == ']' || c == '}') {
        --depth;
      }
    }
  }
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    throw InputError(label + ": not valid JSON (at byte " + std::to_string(e.byte) + ")");
  } catch (const json::exception&) {
    throw InputError(label + ": not valid JSON");
  }
  try {
    Decomposition d = parse(j);
    j = json();  // its memory back before the lists are made
    reading.reset();
    expand(d);
    return d;
  } catch (const Malformed& m) {
    throw InputError(one_line(label + ": malformed: " + m.what));
  } catch (const json::exception& e) {
    // nlohmann's text without its "[json.exception.type_error.302] " prefix.
    std::string what = e.what();
    if (const size_t k = what.find("] "); what.rfind("[json.exception.", 0) == 0 && k != std::string::npos)
      what = what.substr(k + 2);
    throw InputError(one_line(label + ": malformed: " + what));
  }
}

Decomposition read_decomposition(const std::string& dir) {
  const std::string hint = " (run 'microtiles decompose MESH -o " + dir + "' first)";
  std::error_code ec;
  const fs::file_status st = fs::status(dir, ec);
  if (!fs::exists(st)) throw InputError("cannot read " + dir + ": no such directory" + hint);
  if (!fs::is_directory(st))
    throw InputError(dir + " is not a directory (expected the folder that 'microtiles decompose MESH -o DIR' writes)");
  const std::string path = dir + "/decomposition.json";
  if (!fs::exists(fs::status(path, ec))) throw InputError("cannot read " + path + ": no such file" + hint);
  return read_decomposition_text(read_input_file(path), path);
}

}  // namespace microtiles
