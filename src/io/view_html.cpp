// view.html (include/microtiles/view.hpp): the page template, three.js and the viewer's own code
// (embedded at build time, io/view_assets.hpp) with the decomposition's display data as JSON.
// Geometry goes as base64 typed arrays (float32 positions, shared vertices): the page holds the
// castle in a few MB and the browser decodes it in milliseconds. Display only: the exact data stay
// in decomposition.json.
#include "microtiles/view.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string_view>
#include <unordered_map>

#include "io/colours.hpp"
#include "io/compact_fo.hpp"
#include "io/view_assets.hpp"
#include "microtiles/export.hpp"
#include "microtiles/features.hpp"
#include "microtiles/queries.hpp"
#include "microtiles/render.hpp"
#include "util/splitmix64.hpp"

namespace microtiles {

namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;
using Segment = std::array<std::array<double, 3>, 2>;

std::string base64(const void* data, size_t bytes) {
  static const char* const abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(data);
  std::string s;
  s.reserve((bytes + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes; i += 3) {
    const uint32_t v = uint32_t(p[i]) << 16 | uint32_t(p[i + 1]) << 8 | p[i + 2];
    s += abc[v >> 18], s += abc[v >> 12 & 63], s += abc[v >> 6 & 63], s += abc[v & 63];
  }
  if (i + 1 == bytes) {
    const uint32_t v = uint32_t(p[i]) << 16;
    s += abc[v >> 18], s += abc[v >> 12 & 63], s += "==";
  } else if (i + 2 == bytes) {
    const uint32_t v = uint32_t(p[i]) << 16 | uint32_t(p[i + 1]) << 8;
    s += abc[v >> 18], s += abc[v >> 12 & 63], s += abc[v >> 6 & 63], s += '=';
  }
  return s;
}

// Typed arrays travel little-endian (what every browser's Float32Array reads on x86 and ARM).
template <class T>
std::string base64_of(const std::vector<T>& v) {
  static_assert(sizeof(T) == 4);
  return base64(v.data(), v.size() * sizeof(T));
}

// Unsigned LEB128, then base64 (src/io/view/viewer.js decodeVarints).
std::string varints_base64(const std::vector<uint64_t>& values) {
  std::string bytes;
  for (uint64_t v : values) {
    for (; v >= 0x80; v >>= 7) bytes += char(0x80 | (v & 0x7f));
    bytes += char(v);
  }
  return base64(bytes.data(), bytes.size());
}

ojson rgb_json(const RGB8& c) { return ojson::array({c[0], c[1], c[2]}); }

void add_segments(std::vector<float>& out, const Segment& s) {
  for (const auto& p : s)
    for (double x : p) out.push_back(float(x));
}

// The page's data (read by src/io/view/viewer.js as window data "microtiles-data").
ojson page_data(const Decomposition& d, const TriangleSoup& soup, const std::vector<Segment>* feature_lines,
                const std::string& feature_note) {
  using namespace colours;
  const size_t n_inst = d.instances.size();
  // The page indexes instances and classes by id.
  for (size_t c = 0; c < d.classes.size(); ++c)
    if (d.classes[c].id != int(c)) throw InputError("decomposition: class ids are not 0, 1, 2, ...");
  for (size_t i = 0; i < n_inst; ++i) {
    if (d.instances[i].id != int(i)) throw InputError("decomposition: instance ids are not 0, 1, 2, ...");
    if (d.instances[i].cls < 0 || size_t(d.instances[i].cls) >= d.classes.size())
      throw InputError("decomposition: instance " + std::to_string(i) + " has no class");
  }
  for (size_t t = 0; t < soup.triangles.size(); ++t)
    if (soup.instance[t] < 0 || size_t(soup.instance[t]) >= n_inst)
      throw InputError("tiles.ply: face " + std::to_string(t) + " has instance " + std::to_string(soup.instance[t]) +
                       ", not one of the decomposition's " + std::to_string(n_inst));

  // Vertices shared where tiles.ply repeats them (each piece has its own): same float32 triple, one vertex.
  std::vector<float> positions;
  std::vector<uint32_t> indices;
  std::vector<int32_t> tri_instance;
  {
    struct Key {
      uint32_t x, y, z;
      bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
    };
    struct Hash {
      size_t operator()(const Key& k) const { return splitmix64(uint64_t(k.x) << 32 ^ k.y ^ uint64_t(k.z) << 16); }
    };
    std::unordered_map<Key, uint32_t, Hash> index_of;
    std::vector<uint32_t> remap(soup.vertices.size());
    for (size_t v = 0; v < soup.vertices.size(); ++v) {
      const float f[3] = {float(soup.vertices[v][0]), float(soup.vertices[v][1]), float(soup.vertices[v][2])};
      Key k;
      std::memcpy(&k.x, &f[0], 4), std::memcpy(&k.y, &f[1], 4), std::memcpy(&k.z, &f[2], 4);
      auto [it, fresh] = index_of.emplace(k, uint32_t(positions.size() / 3));
      if (fresh) positions.insert(positions.end(), f, f + 3);
      remap[v] = it->second;
    }
    indices.reserve(3 * soup.triangles.size());
    for (size_t t = 0; t < soup.triangles.size(); ++t) {
      for (int i : soup.triangles[t]) indices.push_back(remap[size_t(i)]);
      tri_instance.push_back(soup.instance[t]);
    }
  }

  ojson j;
  j["format"] = "microtiles-view/1";
  j["input"] = d.input;
  j["r"] = d.options.r_text;
  j["method"] = d.method;
  j["complete"] = d.complete;
  j["oriented"] = d.options.oriented;
  j["reflections"] = d.options.reflections;
  j["three"] = view_three_version();
  ojson palette = ojson::array();
  for (const RGB8& c : kInstancePalette) palette.push_back(rgb_json(c));
  j["colours"] = {{"planar", rgb_json(kPlanarGrey)},           {"extrusion", rgb_json(kExtrusionYellow)},
                  {"discrete", rgb_json(kDiscreteBlue)},       {"unassigned", rgb_json(kUnassignedGrey)},
                  {"instancePalette", std::move(palette)}};
  j["mesh"] = {{"vertices", positions.size() / 3},
               {"triangles", tri_instance.size()},
               {"positions", base64_of(positions)},
               {"indices", base64_of(indices)},
               {"triangleInstance", base64_of(tri_instance)}};

  // Motions: the distinct rotations once (a scene has few: the castle 24 for 136345 motions), then
  // per motion its rotation's index and its translation, exact, as text.
  std::map<std::vector<std::string>, uint64_t> rotation_index;
  ojson rotations = ojson::array();
  std::vector<uint64_t> rotation_of;
  std::string translations;
  for (const RigidMotion& m : d.motions) {
    std::vector<std::string> R;
    for (const Rational& q : m.R) R.push_back(to_string(q));
    auto [it, fresh] = rotation_index.emplace(R, rotation_index.size());
    if (fresh) rotations.push_back(R);
    rotation_of.push_back(it->second);
    for (int k = 0; k < 3; ++k) (translations += to_string(m.t[k])) += ' ';
  }
  if (!translations.empty()) translations.pop_back();
  j["motions"] = {{"count", d.motions.size()},
                  {"rotations", std::move(rotations)},
                  {"rotationOf", varints_base64(rotation_of)},
                  {"translations", std::move(translations)}};

  // F_o of the discrete instances, concatenated in instance order: motion ids as zigzag deltas
  // (they come sorted: mostly one byte each), images + 1 (-1: not recorded).
  std::vector<uint64_t> fo_deltas, fo_images;
  const size_t np = sizeof(kInstancePalette) / sizeof(kInstancePalette[0]);
  ojson instances = ojson::array();
  for (const TileInstance& in : d.instances) {
    ojson o{{"class", in.cls}, {"kind", to_string(in.kind)}, {"area", in.area},
            {"palette", splitmix64(uint64_t(int64_t(in.id))) % np}};  // as render --color instance
    if (in.kind == TileKind::Discrete) {
      int64_t previous = 0;
      for (size_t k = 0; k < in.motions.size(); ++k) {
        const int64_t delta = int64_t(in.motions[k]) - previous;
        previous = in.motions[k];
        fo_deltas.push_back(delta >= 0 ? uint64_t(delta) << 1 : (uint64_t(-delta) << 1) - 1);
        const int image = k < in.images.size() ? in.images[k] : -1;  // a file may lack images
        fo_images.push_back(uint64_t(int64_t(image) + 1));
      }
      o["fo"] = in.motions.size();
    }
    if (in.direction) o["direction"] = in.direction->to_double();
    instances.push_back(std::move(o));
  }
  j["fo"] = {{"count", fo_deltas.size()}, {"motions", varints_base64(fo_deltas)}, {"images", varints_base64(fo_images)}};
  j["instances"] = std::move(instances);

  // Class colours as tiles.ply carries them (render's legend does the same).
  std::map<int, RGB8> ply_colour;
  for (size_t t = 0; t < soup.triangles.size(); ++t) ply_colour.emplace(soup.cls[t], soup.rgb[t]);
  std::map<int, const ClassGroup*> group_of;
  const std::vector<ClassGroup> groups = permutation_groups(d);
  for (const ClassGroup& g : groups) group_of[g.cls] = &g;
  ojson classes = ojson::array();
  for (const TileClass& c : d.classes) {
    const auto it = ply_colour.find(c.id);
    const RGB8 rgb = c.kind == TileKind::Unassigned ? kUnassignedGrey
                     : it != ply_colour.end()      ? it->second
                                                   : RGB8(tile_colour(c.kind, c.id));
    ojson o{{"id", c.id}, {"kind", to_string(c.kind)}, {"instances", c.instances}, {"rgb", rgb_json(rgb)}};
    if (auto g = group_of.find(c.id); g != group_of.end())
      o["group"] = {{"selfOrder", g->second->self_motions.size()},
                    {"order", g->second->order},
                    {"consistent", g->second->consistent}};
    classes.push_back(std::move(o));
  }
  j["classes"] = std::move(classes);

  std::vector<float> borders;
  for (const TileAdjacency& a : d.adjacency)
    for (const auto& line : a.polylines)
      for (size_t k = 1; k < line.size(); ++k) add_segments(borders, {line[k - 1], line[k]});
  j["borders"] = base64_of(borders);
  std::vector<float> features;
  if (feature_lines)
    for (const Segment& s : *feature_lines) add_segments(features, s);
  j["featureLines"] = base64_of(features);
  j["featureNote"] = feature_note;
  return j;
}

std::vector<Segment> feature_segments(const Features& f) {
  std::vector<Segment> out;
  for (const FeatureLine& l : f.lines) out.push_back({l.p.to_double(), l.q.to_double()});
  return out;
}

// template with each "@@NAME@@" replaced once by its part; the parts are not scanned again.
std::string fill_template(std::string_view tpl, const std::map<std::string, std::string_view>& parts) {
  std::string out;
  size_t pos = 0;
  std::set<std::string> used;
  for (;;) {
    const size_t at = tpl.find("@@", pos);
    if (at == std::string_view::npos) break;
    const size_t end = tpl.find("@@", at + 2);
    if (end == std::string_view::npos) break;
    const std::string name(tpl.substr(at + 2, end - at - 2));
    const auto it = parts.find(name);
    if (it == parts.end() || !used.insert(name).second) throw std::logic_error("view template: bad slot @@" + name + "@@");
    out.append(tpl.substr(pos, at - pos));
    out.append(it->second);
    pos = end + 2;
  }
  out.append(tpl.substr(pos));
  if (used.size() != parts.size()) throw std::logic_error("view template: a slot is missing");
  return out;
}

std::string page(const ojson& data) {
  // Inside <script>, "</" could end the element early; "<\/" is the same JSON string.
  std::string json = data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string safe;
  safe.reserve(json.size());
  for (size_t i = 0; i < json.size(); ++i) {
    safe += json[i];
    if (json[i] == '<' && i + 1 < json.size() && json[i + 1] == '/') safe += '\\';
  }
  return fill_template(view_assets::viewer_html, {{"CSS", view_assets::viewer_css},
                                                  {"THREE", view_assets::three_js},
                                                  {"ORBIT_CONTROLS", view_assets::orbit_controls_js},
                                                  {"DATA", safe},
                                                  {"VIEWER", view_assets::viewer_js}});
}

}  // namespace

std::string view_three_version() { return "r" + std::string(view_assets::three_revision); }

std::string view_html(const Decomposition& d, const Scene& scene) {
  require_fo_lists(d, "view_html");
  const TriangleSoup soup = tile_soup(d);  // the triangles of tiles.ply
  const std::vector<Segment> lines = feature_segments(extract_features(scene));
  return page(page_data(d, soup, &lines, ""));
}

std::string view_html_of_folder(const std::string& dir, const std::string& mesh, std::string* note) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir + " is not a decomposition folder (no such directory)");
  for (const char* name : {"decomposition.json", "tiles.ply"})
    if (!fs::exists(fs::path(dir) / name, ec)) throw InputError("no " + std::string(name) + " in " + dir);
  const Decomposition d = read_decomposition(dir);
  const TriangleSoup soup = load_render_input(dir);
  // The mesh must be the one decomposed: the same counts as decomposition.json's stats.
  const std::string source = mesh.empty() ? d.input : mesh;
  std::string why;
  std::vector<Segment> lines;
  bool have_lines = false;
  if (source.empty()) {
    why = "decomposition.json names no input mesh";
  } else if (mesh.empty() && !fs::is_regular_file(source, ec)) {
    why = "the input " + source + " is not there";
  } else {
    const Scene s = Scene::load(source);
    const Features f = extract_features(s);
    const bool same = int(s.triangles().size()) == d.stats.triangles && int(f.planes.size()) == d.stats.planes &&
                      int(f.lines.size()) == d.stats.feature_lines;
    if (same) {
      lines = feature_segments(f);
      have_lines = true;
    } else {
      why = source + " is not the mesh decomposed (" + std::to_string(s.triangles().size()) + " triangles, " +
            std::to_string(f.lines.size()) + " feature lines; the decomposition has " +
            std::to_string(d.stats.triangles) + " and " + std::to_string(d.stats.feature_lines) + ")";
      if (!mesh.empty()) throw InputError("--mesh: " + why);
    }
  }
  if (!have_lines) why = "feature lines not drawn, only tile borders: " + why;
  if (note) *note = why;
  return page(page_data(d, soup, have_lines ? &lines : nullptr, why));
}

}  // namespace microtiles
