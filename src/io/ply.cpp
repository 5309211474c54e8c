// See ply.hpp.
#include "io/ply.hpp"

#include <algorithm>
#include <cstring>

#include "io/text_reading.hpp"
#include "microtiles/scene.hpp"  // InputError

namespace microtiles::ply {

namespace {

[[noreturn]] void fail(const std::string& label, const std::string& msg) { throw InputError(label + ": " + msg); }


bool parse_type(std::string_view s, Type& t) {
  static const struct {
    const char* name;
    Kind kind;
    int size;
  } table[] = {{"char", Kind::Int, 1},     {"int8", Kind::Int, 1},      {"uchar", Kind::UInt, 1},
               {"uint8", Kind::UInt, 1},   {"short", Kind::Int, 2},     {"int16", Kind::Int, 2},
               {"ushort", Kind::UInt, 2},  {"uint16", Kind::UInt, 2},   {"int", Kind::Int, 4},
               {"int32", Kind::Int, 4},    {"uint", Kind::UInt, 4},     {"uint32", Kind::UInt, 4},
               {"float", Kind::Float, 4},  {"float32", Kind::Float, 4}, {"double", Kind::Float, 8},
               {"float64", Kind::Float, 8}};
  for (const auto& e : table)
    if (s == e.name) {
      t = {e.kind, e.size};
      return true;
    }
  return false;
}

// A header count: decimal digits only, at most 19 (below 2^63).
bool parse_count(std::string_view s, uint64_t& out) {
  if (s.empty() || s.size() > 19 || s.find_first_not_of("0123456789") != std::string_view::npos) return false;
  out = 0;
  for (char c : s) out = out * 10 + static_cast<uint64_t>(c - '0');
  return true;
}

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> w;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t b = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > b) w.push_back(line.substr(b, i - b));
  }
  return w;
}

}  // namespace

Header read_header(std::string_view data, const std::string& label) {
  Header h;
  LineReader lines(data);
  auto next_line = [&](std::string_view& line) { return lines.next(line); };
  std::string_view line;
  if (!next_line(line) || line != "ply") fail(label, "missing 'ply' magic line");
  bool format_seen = false, ended = false;
  while (next_line(line)) {
    const auto toks = words(line);
    const std::string where = "header line " + std::to_string(lines.lineno());
    if (toks.empty() || toks[0] == "comment" || toks[0] == "obj_info") continue;
    if (toks[0] == "end_header") {
      ended = true;
      break;
    }
    if (toks[0] == "format") {
      if (toks.size() < 2) fail(label, where + ": incomplete format line");
      if (toks[1] == "ascii") h.format = Format::Ascii;
      else if (toks[1] == "binary_little_endian") h.format = Format::BinaryLittleEndian;
      else if (toks[1] == "binary_big_endian") h.format = Format::BinaryBigEndian;
      else fail(label, where + ": unknown PLY format " + quote(toks[1]));
      format_seen = true;
    } else if (toks[0] == "element") {
      Element el;
      if (toks.size() < 3 || !parse_count(toks[2], el.count)) fail(label, where + ": malformed element line");
      el.name = std::string(toks[1]);
      h.elements.push_back(std::move(el));
    } else if (toks[0] == "property") {
      if (h.elements.empty()) fail(label, where + ": property before any element");
      Property p;
      if (toks.size() >= 2 && toks[1] == "list") {
        if (toks.size() < 5) fail(label, where + ": malformed list property");
        p.is_list = true;
        if (!parse_type(toks[2], p.count_type) || !parse_type(toks[3], p.type))
          fail(label, where + ": unknown PLY type in " + quote(line));
        if (p.count_type.kind == Kind::Float) fail(label, where + ": list count type must be an integer type");
        p.name = std::string(toks[4]);
      } else {
        if (toks.size() < 3) fail(label, where + ": malformed property line");
        if (!parse_type(toks[1], p.type)) fail(label, where + ": unknown PLY type " + quote(toks[1]));
        p.name = std::string(toks[2]);
      }
      h.elements.back().props.push_back(std::move(p));
    } else {
      fail(label, where + ": unexpected header line " + quote(line));
    }
  }
  if (!ended) fail(label, "truncated file: PLY header has no 'end_header'");
  if (!format_seen) fail(label, "PLY header has no 'format' line");
  h.body = lines.pos();
  h.body_line = lines.lineno() + 1;
  return h;
}

Number decode(const unsigned char* p, const Type& t, bool big_endian) {
  unsigned char b[8];
  std::memcpy(b, p, static_cast<std::size_t>(t.size));
  if (big_endian) std::reverse(b, b + t.size);  // to little endian
  uint64_t u = 0;
  for (int k = t.size - 1; k >= 0; --k) u = (u << 8) | b[k];
  Number n;
  if (t.kind == Kind::Float) {
    n.is_float = true;
    if (t.size == 4) {
      const uint32_t u32 = static_cast<uint32_t>(u);
      float f;
      std::memcpy(&f, &u32, 4);
      n.d = f;
    } else {
      std::memcpy(&n.d, &u, 8);
    }
  } else if (t.kind == Kind::UInt) {
    n.i = static_cast<long long>(u);  // at most 2^32 - 1: PLY has no 64-bit integer types
  } else {
    const int bits = 8 * t.size;
    if (bits < 64 && ((u >> (bits - 1)) & 1u)) u |= ~((uint64_t(1) << bits) - 1);  // sign-extend
    n.i = static_cast<long long>(u);
  }
  return n;
}

}  // namespace microtiles::ply
