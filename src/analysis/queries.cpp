// Partial-symmetry queries and permutation groups (issue 5 parts 3-4, paper Sec. 3).
//
// Why the tile-swap group of a discrete class is the wreath product G_τ ≀ S_n
// ---------------------------------------------------------------------------
// Let the class have instances τ_0 .. τ_{n-1} (τ = τ_0) and let G = G_τ be the motions of F_o(τ)
// that map τ onto itself. F_o is constant on a tile, and r-symmetry makes the partial maps a
// groupoid: T ∈ F_o(x) gives T⁻¹ ∈ F_o(Tx), and T ∈ F_o(x), U ∈ F_o(Tx) give UT ∈ F_o(x). Fix for
// each j one g_j ∈ F_o(τ_0) with g_j(τ_0) = τ_j (a class is exactly such an orbit). Then the motions
// of F_o(τ_i) that map τ_i onto τ_j are exactly g_j h g_i⁻¹, h ∈ G (if f is one, g_j⁻¹ f g_i maps τ_0
// onto itself and lies in F_o(τ_0)). Orbit-stabiliser for the groupoid: |F_o(τ)| = n |G|.
//
// A tile swap (paper: restrict {f, f⁻¹} to the tile τ_i with f ∈ F_o(τ_i)) is the piecewise
// isometry of the class's union that applies f on τ_i, f⁻¹ on τ_j = f(τ_i) and the identity on
// every other tile. Write every piecewise isometry that maps each tile onto a tile by a motion of
// its F_o as (π, h_0..h_{n-1}): tile i goes to tile π(i) by g_{π(i)} h_i g_i⁻¹. These compose as
// the wreath product G ≀ S_n (order |G|^n · n!), and every swap is one of them, so the generated
// group W is a subgroup. Conversely:
//  * f with f(τ_i) = τ_i (f ∈ G_{τ_i} = g_i G g_i⁻¹; its {f, f⁻¹} restricted to τ_i is the
//    self-map f|τ_i) is (id; h at i, 1 elsewhere): the base group G^n is in W — each tile's
//    self-symmetries act independently, because the swap touches no other tile;
//  * f = g_j g_i⁻¹ (i ≠ j) is the transposition (i j) with labels 1, 1; transpositions generate S_n.
// Base group and a complement S_n generate the whole semidirect product: W = G ≀ S_n.
// (If one admitted only swaps of two distinct tiles, every generator (i j; h at i, h⁻¹ at j) has
// trivial label product in the abelianisation G^ab, so W would be the index-|G^ab| subgroup of
// G ≀ S_n with that property; the self-maps are what make it the full wreath product.)
// Generators reported: the transposition (τ_0 τ_1) (a motion f of F_o(τ_0) onto τ_1 on τ_0, f⁻¹ on
// τ_1), the n-cycle τ_0 -> τ_1 -> ... -> τ_{n-1} -> τ_0 (a motion of F_o(τ_i) onto τ_{i+1} on each
// tile) and generators of G acting on τ_0 alone. They generate G ≀ S_n: conjugating "G at tile 0"
// by a power of the cycle gives "G at tile k" for every k (conjugation by a labelled permutation
// maps the base factor at 0 onto the whole factor at π(0)), so G^n ⊆ W; modulo G^n the
// transposition and the n-cycle are (0 1) and (0 1 ... n-1), which generate S_n.
// Different classes act on disjoint tiles, so the permutation group of S is the direct product of
// the per-class groups.
#include "microtiles/queries.hpp"

#include <gmpxx.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string_view>
#include <functional>
#include <tuple>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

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

Decomposition parse(const json& j) {
  Decomposition d;
  if (!j.is_object()) bad("top level is not an object");
  if (auto it = j.find("format"); it != j.end() && *it != "microtiles/1") bad("format is not microtiles/1");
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
    if (t.kind == TileKind::Discrete) {
      t.motions = int_list(field(o, "transforms", where), where + " transforms");
      for (int m : t.motions)
        if (m < 0 || m >= nm) bad(where + " refers to transform " + std::to_string(m) + " (there are " + std::to_string(nm) + ")");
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
    for (int i : k.instances) {
      if (i < 0 || i >= ni) bad(where + " refers to instance " + std::to_string(i));
      if (d.instances[i].cls != c) bad(where + " lists instance " + std::to_string(i) + " of class " + std::to_string(d.instances[i].cls));
      if (d.instances[i].kind != k.kind) bad(where + " lists instance " + std::to_string(i) + " of another kind");
    }
    d.classes.push_back(std::move(k));
  }
  for (const auto& t : d.instances)
    if (t.cls < 0 || t.cls >= nc) bad("instance " + std::to_string(t.id) + " has class " + std::to_string(t.cls) + " (there are " + std::to_string(nc) + ")");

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
        const TileInstance &A = d.instances[adj.a], &B = d.instances[adj.b];
        if ((A.kind == TileKind::Discrete) == (B.kind == TileKind::Discrete))
          bad(where + " has docking images but not exactly one discrete instance");
        const TileInstance& tau = A.kind == TileKind::Discrete ? A : B;
        if (adj.images.size() != tau.motions.size()) bad(where + " has " + std::to_string(adj.images.size()) + " images for " + std::to_string(tau.motions.size()) + " transforms");
        for (int m : adj.images)
          if (m < -1 || m >= ni) bad(where + " has image " + std::to_string(m));
      }
      if (auto f = o.find("exact"); f != o.end()) adj.exact = f->dump();
      if (!d.adjacency.empty() && std::make_pair(d.adjacency.back().a, d.adjacency.back().b) >= std::make_pair(adj.a, adj.b))
        bad(where + " is not sorted by (a, b) or repeats a pair");
      d.adjacency.push_back(std::move(adj));
    }
  }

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
  }
  return d;
}

// The image of `inst` under motion index m, -1 if m is not in its F_o or the image is unknown.
int image_of(const TileInstance& inst, int m) {
  auto it = std::lower_bound(inst.motions.begin(), inst.motions.end(), m);
  if (it == inst.motions.end() || *it != m) return -1;
  const size_t k = static_cast<size_t>(it - inst.motions.begin());
  return k < inst.images.size() ? inst.images[k] : -1;
}

// The first motion of F_o(from) that maps `from` onto `to`, -1 if none is recorded.
int motion_onto(const TileInstance& from, int to) {
  for (size_t k = 0; k < from.motions.size() && k < from.images.size(); ++k)
    if (from.images[k] == to) return from.motions[k];
  return -1;
}

const TileInstance& checked_discrete(const Decomposition& d, int id) {
  if (id < 0 || id >= static_cast<int>(d.instances.size()))
    throw InputError("unknown instance id " + std::to_string(id) + " (the decomposition has " +
                     std::to_string(d.instances.size()) + " instances, ids 0.." +
                     std::to_string(static_cast<long>(d.instances.size()) - 1) + ")");
  const TileInstance& t = d.instances[id];
  if (t.kind != TileKind::Discrete)
    throw InputError("instance " + std::to_string(id) + " is " + to_string(t.kind) +
                     ": its F_o is infinite (a continuous family of motions), only discrete instances can be queried");
  return t;
}

}  // namespace

// The parse of decomposition.json's text, with one-line messages naming `label` (no nlohmann
// internals). Nesting is bounded first: the writer nests 6 levels, and json::dump recurses.
Decomposition read_decomposition_text(std::string_view text, const std::string& label) {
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
    return parse(j);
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

QueryResult partial_symmetries(const Decomposition& d, const std::vector<int>& instances) {
  if (instances.empty()) throw InputError("no instances given");
  QueryResult q;
  q.instances = instances;
  std::vector<int> common;
  for (size_t j = 0; j < instances.size(); ++j) {
    const TileInstance& t = checked_discrete(d, instances[j]);
    if (j == 0) {
      common = t.motions;
    } else {
      std::vector<int> next;
      std::set_intersection(common.begin(), common.end(), t.motions.begin(), t.motions.end(),
                            std::back_inserter(next));
      common.swap(next);
    }
  }
  q.motions = common;
  for (int m : q.motions) {
    std::vector<int> row;
    for (int id : instances) row.push_back(image_of(d.instances[id], m));
    q.images.push_back(std::move(row));
  }
  return q;
}

std::vector<int> class_motions(const Decomposition& d, int cls) {
  if (cls < 0 || cls >= static_cast<int>(d.classes.size()))
    throw InputError("unknown class id " + std::to_string(cls) + " (the decomposition has " +
                     std::to_string(d.classes.size()) + " classes)");
  std::set<int> all;
  for (int i : d.classes[cls].instances)
    if (d.instances[i].kind == TileKind::Discrete) all.insert(d.instances[i].motions.begin(), d.instances[i].motions.end());
  return {all.begin(), all.end()};
}

std::vector<ClassGroup> permutation_groups(const Decomposition& d) {
  // Motions by value (keys point into d.motions: no copies).
  struct ByValue {
    size_t operator()(const RigidMotion* m) const { return RigidMotionHash()(*m); }
    bool operator()(const RigidMotion* a, const RigidMotion* b) const { return *a == *b; }
  };
  std::unordered_map<const RigidMotion*, int, ByValue, ByValue> index;
  index.reserve(d.motions.size());
  for (int i = 0; i < static_cast<int>(d.motions.size()); ++i) index.emplace(&d.motions[i], i);
  auto index_of = [&](const RigidMotion& m) {
    auto it = index.find(&m);
    return it == index.end() ? -1 : it->second;
  };
  std::vector<int> inverses(d.motions.size(), -2);  // -2: not yet known
  auto inverse_of = [&](int m) {
    if (inverses[m] == -2) {
      inverses[m] = index_of(d.motions[m].inverse());
      // (m is the inverse's inverse as the index names it unless d.motions repeats a motion)
      if (inverses[m] >= 0 && index_of(d.motions[m]) == m) inverses[inverses[m]] = m;
    }
    return inverses[m];
  };

  std::vector<ClassGroup> out;
  for (const TileClass& c : d.classes) {
    if (c.kind != TileKind::Discrete || c.instances.empty()) continue;
    ClassGroup g;
    g.cls = c.id;
    g.instances = c.instances;
    g.n = static_cast<int>(c.instances.size());
    g.representative = c.instances[0];
    const TileInstance& tau = d.instances[g.representative];
    for (size_t k = 0; k < tau.motions.size(); ++k) {
      const int img = k < tau.images.size() ? tau.images[k] : -1;
      if (img == tau.id) g.self_motions.push_back(tau.motions[k]);
      if (img < 0) ++g.unknown_images;
    }

    // Consistency of the recorded images with the groupoid structure (see the top comment).
    auto fail = [&](const std::string& why) {
      if (g.consistent) g.inconsistency = why;
      g.consistent = false;
    };
    if (g.unknown_images > 0) fail(std::to_string(g.unknown_images) + " images of F_o(τ) are unknown");
    {
      std::map<int, int> hits;
      for (size_t k = 0; k < tau.motions.size() && k < tau.images.size(); ++k)
        if (tau.images[k] >= 0) ++hits[tau.images[k]];
      for (const auto& [to, count] : hits)
        if (d.instances[to].cls != c.id)
          fail("F_o(" + std::to_string(tau.id) + ") maps it onto instance " + std::to_string(to) + " of another class");
      for (int i : c.instances)
        if (hits[i] != static_cast<int>(g.self_motions.size()))
          fail("F_o(" + std::to_string(tau.id) + ") maps it onto instance " + std::to_string(i) + " " +
               std::to_string(hits[i]) + " times, not |G_tau| = " + std::to_string(g.self_motions.size()));
    }
    for (int i : c.instances) {
      const TileInstance& t = d.instances[i];
      int self = 0;
      for (size_t k = 0; k < t.motions.size() && k < t.images.size(); ++k) {
        const int to = t.images[k];
        if (to == i) ++self;
        if (to < 0) continue;
        const int inv = inverse_of(t.motions[k]);
        if (inv < 0 || image_of(d.instances[to], inv) != i)
          fail("motion " + std::to_string(t.motions[k]) + " maps instance " + std::to_string(i) + " onto " +
               std::to_string(to) + " but its inverse does not map " + std::to_string(to) + " back");
      }
      if (self != static_cast<int>(g.self_motions.size()))
        fail("instance " + std::to_string(i) + " has " + std::to_string(self) + " self-motions, instance " +
             std::to_string(tau.id) + " has " + std::to_string(g.self_motions.size()));
    }

    // A small generating set of G_τ: greedily add elements not yet in the generated subgroup.
    // Products stay inside the recorded G_τ (a finite group when the images are consistent; if
    // they are not, a product may fall outside it, and the closure of arbitrary motions can be
    // infinite, e.g. rotations about parallel axes generate translations): products outside it
    // are reported and not followed.
    {
      std::set<RigidMotion> self_set;
      for (int m : g.self_motions) self_set.insert(d.motions[m]);
      std::set<RigidMotion> sub{RigidMotion::identity()};
      for (int m : g.self_motions) {
        const RigidMotion& e = d.motions[m];
        if (sub.count(e)) continue;
        g.self_generators.push_back(m);
        std::vector<RigidMotion> frontier(sub.begin(), sub.end());
        while (!frontier.empty()) {  // close under multiplication by the generators
          std::vector<RigidMotion> next;
          for (const RigidMotion& x : frontier)
            for (int gm : g.self_generators) {
              RigidMotion y = d.motions[gm] * x;
              if (!self_set.count(y)) {
                fail("G_tau is not closed under composition");
                continue;
              }
              if (sub.insert(y).second) next.push_back(y);
            }
          frontier.swap(next);
        }
      }
    }

    // |G_τ|^n · n!
    mpz_class order = 1, base = static_cast<unsigned long>(g.self_motions.size());
    for (int i = 0; i < g.n; ++i) order *= base;
    for (int i = 2; i <= g.n; ++i) order *= i;
    g.order = order.get_str();

    const int n = g.n;
    auto identity_perm = [&] {
      std::vector<int> p = g.instances;
      return p;
    };
    // The motion of F_o(τ_i) onto τ_j: recorded directly, else composed through τ_0 (g_j g_i⁻¹).
    auto transport = [&](int i, int j) {
      const TileInstance& from = d.instances[g.instances[i]];
      int m = motion_onto(from, g.instances[j]);
      if (m >= 0) return m;
      const int gi = motion_onto(tau, g.instances[i]), gj = motion_onto(tau, g.instances[j]);
      if (gi < 0 || gj < 0) return -1;
      m = index_of(d.motions[gj] * d.motions[gi].inverse());
      if (m >= 0 && !std::binary_search(from.motions.begin(), from.motions.end(), m)) m = -1;
      return m;
    };
    if (n >= 2) {
      // Transposition (τ_0 τ_1): f on τ_0, f⁻¹ on τ_1.
      std::vector<int> perm = identity_perm(), mot(n, 0);
      std::swap(perm[0], perm[1]);
      mot[0] = transport(0, 1);
      mot[1] = mot[0] >= 0 ? inverse_of(mot[0]) : transport(1, 0);
      g.generators.push_back(perm);
      g.generator_motions.push_back(mot);
      g.generator_kinds.push_back("transposition");
    }
    if (n >= 3) {
      std::vector<int> perm(n), mot(n);
      for (int i = 0; i < n; ++i) {
        perm[i] = g.instances[(i + 1) % n];
        mot[i] = transport(i, (i + 1) % n);
      }
      g.generators.push_back(perm);
      g.generator_motions.push_back(mot);
      g.generator_kinds.push_back("cycle");
    }
    for (int m : g.self_generators) {
      std::vector<int> mot(n, 0);
      mot[0] = m;
      g.generators.push_back(identity_perm());
      g.generator_motions.push_back(mot);
      g.generator_kinds.push_back("self");
    }
    out.push_back(std::move(g));
  }
  return out;
}

// Assembly rules. Occurrences (τ1, τ2) and (τ1', τ2') (adjacent instances, classes c1 < c2) are
// one rule when a motion identifies them:
//  * both discrete: T ∈ F_o(τ1) ∩ F_o(τ2) with T(τ1) = τ1' and T(τ2) = τ2' (the issue's
//    definition, read off the recorded F_o and images);
//  * one discrete τ, one slippable σ: T ∈ F_o(τ) with T(τ) = τ' that maps the docking site (an
//    interior point p of the shared border) onto the border of τ' with σ' (the engine's docking
//    images: σ' is the tile across T(p)), and σ' in σ's class. T is an r-symmetry on the closure
//    of τ, so it carries the border and τ's side of it; F_o(σ) is a continuous family that is not
//    enumerated, and T need not map the component σ onto σ' (a short and a long edge strip of a
//    box are one class), so only the slippable side's class is required to agree;
//  * both slippable: no motions are enumerated; the rule is the class pair.
// The relation is closed under composition and inverses of such motions in exact arithmetic;
// union-find over the occurrences gives the rules.
AssemblyRules assembly_rules(const Decomposition& d) {
  if (!d.adjacency_known)
    throw InputError("the decomposition has no \"adjacency\" (written by an older microtiles): run 'microtiles decompose' again");
  AssemblyRules out;
  const int ne = static_cast<int>(d.adjacency.size());
  std::map<std::pair<int, int>, int> index;
  for (int e = 0; e < ne; ++e) index[{d.adjacency[e].a, d.adjacency[e].b}] = e;
  auto find_occurrence = [&](int x, int y) {
    if (x < 0 || y < 0 || x == y) return -1;
    auto it = index.find({std::min(x, y), std::max(x, y)});
    return it == index.end() ? -1 : it->second;
  };
  std::vector<int> parent(ne);
  for (int e = 0; e < ne; ++e) parent[e] = e;
  std::function<int(int)> root = [&](int e) { return parent[e] == e ? e : parent[e] = root(parent[e]); };
  auto unite = [&](int x, int y) {
    x = root(x);
    y = root(y);
    if (x != y) parent[std::max(x, y)] = std::min(x, y);
  };

  std::map<int, std::set<int>> borders;  // slippable class -> bordering classes
  std::map<int, int> self;               // slippable class -> same-class occurrences
  for (int e = 0; e < ne; ++e) {
    const TileAdjacency& adj = d.adjacency[e];
    const TileInstance &A = d.instances[adj.a], &B = d.instances[adj.b];
    for (const auto& [x, y] : {std::make_pair(&A, &B), std::make_pair(&B, &A)})
      if (x->kind != TileKind::Discrete) {
        if (x->cls == y->cls) continue;
        borders[x->cls].insert(y->cls);
      }
    if (A.cls == B.cls) {
      if (A.kind == TileKind::Discrete) ++out.same_class_discrete;
      else ++self[A.cls];
      continue;
    }
    const bool da = A.kind == TileKind::Discrete, db = B.kind == TileKind::Discrete;
    if (da && db) {
      for (size_t k = 0; k < A.motions.size(); ++k) {
        const int m = A.motions[k];
        if (m == 0) continue;
        const int ib = image_of(B, m);
        if (!std::binary_search(B.motions.begin(), B.motions.end(), m)) continue;
        const int ia = k < A.images.size() ? A.images[k] : -1;
        const int f = find_occurrence(ia, ib);
        if (f < 0) ++out.unmatched;
        else unite(e, f);
      }
    } else if (da || db) {
      const TileInstance& tau = da ? A : B;
      const TileInstance& sigma = da ? B : A;
      for (size_t k = 0; k < tau.motions.size() && k < adj.images.size(); ++k) {
        if (tau.motions[k] == 0) continue;
        const int it = k < tau.images.size() ? tau.images[k] : -1, is = adj.images[k];
        if (it < 0 || is < 0) {
          ++out.unmatched;
          continue;
        }
        if (d.instances[is].cls != sigma.cls) continue;  // T carries the border to another class's tile
        const int f = find_occurrence(it, is);
        if (f < 0) ++out.unmatched;
        else unite(e, f);
      }
    }
  }
  // Both slippable: one rule per class pair.
  std::map<std::pair<int, int>, int> slip_rep;
  for (int e = 0; e < ne; ++e) {
    const TileAdjacency& adj = d.adjacency[e];
    const TileInstance &A = d.instances[adj.a], &B = d.instances[adj.b];
    if (A.cls == B.cls || A.kind == TileKind::Discrete || B.kind == TileKind::Discrete) continue;
    auto key = std::make_pair(std::min(A.cls, B.cls), std::max(A.cls, B.cls));
    auto ins = slip_rep.emplace(key, e);
    if (!ins.second) unite(e, ins.first->second);
  }

  std::map<int, AssemblyRule> by_root;
  for (int e = 0; e < ne; ++e) {
    const TileAdjacency& adj = d.adjacency[e];
    const TileInstance &A = d.instances[adj.a], &B = d.instances[adj.b];
    if (A.cls == B.cls) continue;
    AssemblyRule& r = by_root[root(e)];
    if (r.occurrences.empty()) {
      const bool a_first = A.cls < B.cls;
      r.class_a = a_first ? A.cls : B.cls;
      r.class_b = a_first ? B.cls : A.cls;
      r.kind_a = a_first ? A.kind : B.kind;
      r.kind_b = a_first ? B.kind : A.kind;
      r.up_to_motions = A.kind == TileKind::Discrete || B.kind == TileKind::Discrete;
    }
    r.occurrences.push_back(e);
  }
  for (auto& [rt, r] : by_root) {
    r.representative = r.occurrences.front();
    out.rules.push_back(std::move(r));
  }
  std::sort(out.rules.begin(), out.rules.end(), [](const AssemblyRule& x, const AssemblyRule& y) {
    return std::make_tuple(x.class_a, x.class_b, x.representative) < std::make_tuple(y.class_a, y.class_b, y.representative);
  });
  for (const TileClass& c : d.classes) {
    if (c.kind == TileKind::Discrete) continue;
    SlippableBorders sb;
    sb.cls = c.id;
    sb.kind = c.kind;
    if (auto it = borders.find(c.id); it != borders.end()) sb.bordering_classes.assign(it->second.begin(), it->second.end());
    if (auto it = self.find(c.id); it != self.end()) {
      sb.borders_itself = true;
      sb.self_occurrences = it->second;
    }
    out.slippable.push_back(std::move(sb));
  }
  return out;
}

std::vector<int> parse_id_list(const std::string& text) {
  std::vector<int> ids;
  std::string item;
  std::istringstream is(text);
  while (std::getline(is, item, ',')) {
    size_t a = item.find_first_not_of(" \t"), b = item.find_last_not_of(" \t");
    if (a == std::string::npos) throw InputError("empty entry in id list \"" + text + "\"");
    item = item.substr(a, b - a + 1);
    if (item.size() > 9 || item.find_first_not_of("0123456789") != std::string::npos)
      throw InputError("not an instance id: \"" + item + "\" (expected comma-separated integers like 3,5,9)");
    ids.push_back(std::stoi(item));
  }
  if (ids.empty() || (!text.empty() && text.back() == ','))
    throw InputError("bad id list \"" + text + "\" (expected comma-separated integers like 3,5,9)");
  return ids;
}

}  // namespace microtiles
