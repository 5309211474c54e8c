// What `render`, `compare` and `verify` read: tiles.ply (any PLY with instance/class face
// properties; the header and binary numbers by io/ply.cpp), the legend from decomposition.json,
// or a plain mesh. Hostile input: counts checked before allocation, values finite.
#include "microtiles/render.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string_view>

#include "microtiles/export.hpp"
#include "microtiles/scene.hpp"
#include "io/ply.hpp"
#include "util/splitmix64.hpp"
#include "io/colours.hpp"

namespace microtiles {

namespace {

namespace fs = std::filesystem;
using namespace colours;


// A regular file of at most kMaxInputBytes (src/io/scene.cpp): a FIFO or a device is refused unread.
std::string slurp(const std::string& path) { return read_input_file(path); }

// True when the file's PLY header declares a face property named `class` (a tiles.ply). Reads
// only the start of a regular file (a FIFO or /dev/zero is not a tiles.ply; Scene::load says why).
bool is_tiles_ply(const std::string& path) {
  const std::string head = read_input_prefix(path, 65536);
  ply::Header header;
  try {
    header = ply::read_header(head, path);
  } catch (const InputError&) {
    return false;  // not a PLY, or a damaged one: the mesh reader reports it
  }
  for (const ply::Element& el : header.elements)
    if (el.name == "face")
      for (const ply::Property& pr : el.props)
        if (!pr.is_list && pr.name == "class") return true;
  return false;
}

// A number for messages ("1.5", "3", "1e+300").
std::string ply_number(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

// tiles.ply's data after its header (parse_tiles_ply below).
class TilesPlyReader {
 public:
  TilesPlyReader(std::string_view text, const std::string& label)
      : where_(label + ": "),
        header_(ply::read_header(text, label)),
        p_(text.data() + std::min(header_.body, text.size())),
        end_(text.data() + text.size()),
        ascii_(header_.format == ply::Format::Ascii) {}

  void read(TriangleSoup& soup) {
    bool have_vertices = false, have_faces = false;
    for (const ply::Element& el : header_.elements) {
      if (el.props.empty()) continue;  // no data at all, however many items
      check_count(el);
      if (el.name == "vertex") {
        read_vertices(el, soup);
        have_vertices = true;
      } else if (el.name == "face") {
        read_faces(el, soup);
        have_faces = true;
      } else {
        skip(el);
      }
    }
    if (!have_vertices || !have_faces) throw InputError(where_ + "needs vertex and face elements");
  }

 private:
  static bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
  uint64_t remaining() const { return uint64_t(end_ - p_); }

  // One value of the given PLY type (ASCII: the next number, whatever the type). Always finite.
  double value(const ply::Type& type) {
    double v;
    if (ascii_) {
      while (p_ < end_ && is_blank(*p_)) ++p_;
      if (p_ >= end_) throw InputError(where_ + "truncated data");
      const char* b = p_;
      while (p_ < end_ && !is_blank(*p_)) ++p_;
      token_.assign(b, p_);
      char* q = nullptr;
      v = std::strtod(token_.c_str(), &q);
      if (token_.empty() || q != token_.c_str() + token_.size())
        throw InputError(where_ + "unparsable number '" + token_.substr(0, 40) + "'");
    } else {
      if (end_ - p_ < type.size) throw InputError(where_ + "truncated data");
      v = ply::decode(reinterpret_cast<const unsigned char*>(p_), type,
                      header_.format == ply::Format::BinaryBigEndian).value();
      p_ += type.size;
    }
    if (!std::isfinite(v)) throw InputError(where_ + "non-finite number (NaN/inf)");
    return v;
  }

  // A list's length: an integer that the remaining bytes can hold (ASCII: a digit and a blank each).
  uint64_t list_length(const ply::Property& pr, const std::string& what) {
    const double c = value(pr.count_type);
    const uint64_t item = ascii_ ? 2 : uint64_t(pr.type.size);
    if (c < 0 || c != std::floor(c) || c > double(remaining() / item + 1))
      throw InputError(where_ + what + ": bad list length " + ply_number(c) + " (the file holds at most " +
                       std::to_string(remaining() / item + 1) + " more values)");
    return uint64_t(c);
  }

  int integer(double v, const std::string& what) const {
    if (v != std::floor(v) || v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      throw InputError(where_ + what + " is not an integer: " + ply_number(v));
    return int(v);
  }

  // The header's count against what the rest of the file can hold, before anything is allocated
  // (binary: an item takes at least its scalars and its lists' counts; ASCII: a character and a
  // blank per value).
  void check_count(const ply::Element& el) const {
    uint64_t item_bytes = 0;
    for (const ply::Property& pr : el.props)
      item_bytes += ascii_ ? 2 : uint64_t(pr.is_list ? pr.count_type.size : pr.type.size);
    if (el.count > (remaining() + 1) / item_bytes)
      throw InputError(where_ + "truncated data: the header claims " + std::to_string(el.count) + " '" + el.name +
                       "' elements, the file has room for at most " + std::to_string((remaining() + 1) / item_bytes));
  }

  static int scalar_index(const ply::Element& el, const char* name) {
    for (size_t i = 0; i < el.props.size(); ++i)
      if (!el.props[i].is_list && el.props[i].name == name) return int(i);
    return -1;
  }

  void skip_list(const ply::Property& pr, const std::string& what) {
    const uint64_t cnt = list_length(pr, what);
    for (uint64_t j = 0; j < cnt; ++j) value(pr.type);
  }

  void read_vertices(const ply::Element& el, TriangleSoup& soup) {
    const int ix = scalar_index(el, "x"), iy = scalar_index(el, "y"), iz = scalar_index(el, "z");
    if (ix < 0 || iy < 0 || iz < 0) throw InputError(where_ + "vertex without x, y, z");
    soup.vertices.reserve(soup.vertices.size() + size_t(el.count));
    std::vector<double> vals(el.props.size());
    for (uint64_t n = 0; n < el.count; ++n) {
      for (size_t i = 0; i < el.props.size(); ++i) {
        if (el.props[i].is_list) skip_list(el.props[i], "vertex " + std::to_string(n));
        else vals[i] = value(el.props[i].type);
      }
      soup.vertices.push_back({vals[size_t(ix)], vals[size_t(iy)], vals[size_t(iz)]});
    }
  }

  // A face's vertex indices (SPEC §4: tiles.ply is a triangle mesh; a face of 0-2 indices is no
  // polygon).
  void read_polygon(const ply::Property& pr, const std::string& face, size_t vertices, std::vector<int>& poly) {
    const uint64_t cnt = list_length(pr, face);
    if (cnt < 3)
      throw InputError(where_ + face + " has " + std::to_string(cnt) + " vertex indices (a face needs at least 3)");
    poly.clear();
    for (uint64_t j = 0; j < cnt; ++j) {
      const double v = value(pr.type);
      if (v != std::floor(v)) throw InputError(where_ + face + ": vertex index " + ply_number(v) + " is not an integer");
      if (!(v >= 0 && v < double(vertices)))
        throw InputError(where_ + face + ": vertex index " + ply_number(v) + " out of range (" +
                         std::to_string(vertices) + " vertices)");
      poly.push_back(int(v));
    }
  }

  void read_faces(const ply::Element& el, TriangleSoup& soup) {
    int il = -1;
    for (size_t i = 0; i < el.props.size(); ++i)
      if (el.props[i].is_list && (el.props[i].name == "vertex_indices" || el.props[i].name == "vertex_index"))
        il = int(i);
    if (il < 0) throw InputError(where_ + "face without vertex_indices");
    const int iinst = scalar_index(el, "instance"), icls = scalar_index(el, "class"), ir = scalar_index(el, "red"),
              ig = scalar_index(el, "green"), ib = scalar_index(el, "blue");
    std::vector<double> vals(el.props.size(), -1.0);
    std::vector<int> poly;
    for (uint64_t n = 0; n < el.count; ++n) {
      const std::string face = "face " + std::to_string(n);
      for (size_t i = 0; i < el.props.size(); ++i) {
        if (!el.props[i].is_list) vals[i] = value(el.props[i].type);
        else if (int(i) != il) skip_list(el.props[i], face);
        else read_polygon(el.props[i], face, soup.vertices.size(), poly);
      }
      const int inst = iinst < 0 ? -1 : integer(vals[size_t(iinst)], face + " instance");
      const int cls = icls < 0 ? -1 : integer(vals[size_t(icls)], face + " class");
      const RGB8 rgb = ir < 0 || ig < 0 || ib < 0
                           ? kMeshGrey
                           : RGB8{clamp8(vals[size_t(ir)]), clamp8(vals[size_t(ig)]), clamp8(vals[size_t(ib)])};
      for (size_t k = 2; k < poly.size(); ++k) {  // fan
        soup.triangles.push_back({poly[0], poly[k - 1], poly[k]});
        soup.instance.push_back(inst);
        soup.cls.push_back(cls);
        soup.rgb.push_back(rgb);
      }
    }
  }

  void skip(const ply::Element& el) {
    for (uint64_t n = 0; n < el.count; ++n)
      for (const ply::Property& pr : el.props) {
        if (pr.is_list) skip_list(pr, "'" + el.name + "' " + std::to_string(n));
        else value(pr.type);
      }
  }

  const std::string where_;
  const ply::Header header_;
  const char* p_;
  const char* const end_;
  const bool ascii_;
  std::string token_;
};

// Reads a PLY (ASCII, binary_little_endian or binary_big_endian) with face properties
// instance/class/red/green/blue (src/io/export.cpp write_ply writes ASCII; other tools may re-save it
// in binary); properties are located by name, unknown elements and properties are skipped.
// Hostile input: every count is checked against what the remaining bytes can hold
// before anything is allocated; faces need 3 or more indices; values must be finite, indices and
// ids integers.
void parse_tiles_ply(std::string_view text, const std::string& label, TriangleSoup& soup) {
  TilesPlyReader(text, label).read(soup);
}

void read_tiles_ply(const std::string& path, TriangleSoup& soup) { parse_tiles_ply(read_input_file(path), path, soup); }

// Legend from decomposition.json (classes: id, kind, instances), colours from the soup.
void read_legend(const std::string& json_path, TriangleSoup& soup) {
  std::map<int, RGB8> colour;
  std::map<int, std::set<int>> instances;
  for (size_t t = 0; t < soup.triangles.size(); ++t) {
    colour.emplace(soup.cls[t], soup.rgb[t]);
    instances[soup.cls[t]].insert(soup.instance[t]);
  }
  if (!fs::exists(json_path)) {  // no JSON: classes as found in the PLY, kind unknown
    for (const auto& [cls, rgb] : colour)
      if (cls >= 0) soup.legend.push_back({cls, "", int(instances[cls].size()), rgb});
    return;
  }
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(slurp(json_path));
  } catch (const nlohmann::json::exception&) {
    throw InputError(json_path + ": unparsable JSON");
  }
  if (!j.is_object() || !j.contains("classes") || !j["classes"].is_array())
    throw InputError(json_path + ": no classes array");
  try {
    for (const auto& c : j["classes"]) {
      LegendEntry e;
      e.cls = c.at("id").get<int>();
      e.kind = c.value("kind", std::string());
      const auto& in = c.contains("instances") ? c["instances"] : nlohmann::json();
      e.instances = in.is_array() ? int(in.size()) : in.is_number_integer() ? in.get<int>() : 0;
      auto it = colour.find(e.cls);
      e.rgb = e.kind == "unassigned" ? kUnassignedGrey
              : it != colour.end()   ? it->second
                                     : kind_colour(e.kind, e.cls);
      soup.legend.push_back(e);
    }
  } catch (const nlohmann::json::exception&) {
    throw InputError(json_path + ": bad classes entry");
  }
}


}  // namespace

// In-memory entry point of the tiles.ply reader, for the fuzz targets (tests/fuzz/entry_points.hpp).
void read_tiles_ply_bytes(std::string_view bytes, const std::string& label, TriangleSoup& soup) {
  parse_tiles_ply(bytes, label, soup);
}

TriangleSoup tile_soup(const Decomposition& d) {
  std::ostringstream ply;  // shortest round-trip doubles: the soup holds tiles.ply's numbers exactly
  write_ply(d, ply);
  TriangleSoup soup;
  parse_tiles_ply(ply.str(), "tiles.ply", soup);
  std::map<int, RGB8> colour;
  for (size_t t = 0; t < soup.triangles.size(); ++t) colour.emplace(soup.cls[t], soup.rgb[t]);
  for (const TileClass& c : d.classes) {
    const auto it = colour.find(c.id);
    const RGB8 rgb = c.kind == TileKind::Unassigned ? kUnassignedGrey
                     : it != colour.end()           ? it->second
                                                    : tile_colour(c.kind, c.id);
    soup.legend.push_back({c.id, to_string(c.kind), int(c.instances.size()), rgb});
  }
  return soup;
}

TriangleSoup load_render_input(const std::string& input) {
  TriangleSoup soup;
  std::error_code ec;
  if (fs::is_directory(input, ec)) {
    const std::string ply = (fs::path(input) / "tiles.ply").string();
    if (!fs::exists(ply)) throw InputError("no tiles.ply in " + input);
    read_tiles_ply(ply, soup);
    read_legend((fs::path(input) / "decomposition.json").string(), soup);
  } else if (!fs::exists(input, ec)) {
    throw InputError("cannot open " + input);
  } else if (is_tiles_ply(input)) {
    read_tiles_ply(input, soup);
    read_legend((fs::path(input).parent_path() / "decomposition.json").string(), soup);
  } else {
    const Scene s = Scene::load(input);
    for (const Vec3& v : s.vertices()) soup.vertices.push_back({v.x.get_d(), v.y.get_d(), v.z.get_d()});
    soup.triangles = s.triangles();
    soup.instance.assign(soup.triangles.size(), -1);
    soup.cls.assign(soup.triangles.size(), -1);
    soup.rgb.assign(soup.triangles.size(), kMeshGrey);
  }
  if (soup.triangles.empty()) throw InputError(input + ": nothing to render (no faces)");
  return soup;
}


}  // namespace microtiles
