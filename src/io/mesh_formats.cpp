// Mesh file formats (SPEC §2.1): OFF, OBJ, PLY (ASCII / binary LE / binary BE), STL (ASCII /
// binary), read into a RawMesh. Decimal text goes straight into rationals (parse_rational),
// binary floats are converted exactly (mpq_set_d). Hostile input: counts are checked
// against what the bytes can hold before anything is allocated.
#include "io/mesh_formats.hpp"

#include "io/ply.hpp"
#include "io/text_reading.hpp"

#include "microtiles/scene.hpp"  // InputError



#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string_view>


namespace microtiles {

namespace {

// ---------------------------------------------------------------------------------------------
// Small helpers

[[noreturn]] void fail(const std::string& label, const std::string& msg) {
  throw InputError(label + ": " + msg);
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }


// Integer token: optional sign and decimal digits, must fit in long long.
bool parse_ll(std::string_view s, long long& out) {
  if (s.empty()) return false;
  std::size_t i = 0;
  bool neg = false;
  if (s[0] == '+' || s[0] == '-') {
    neg = s[0] == '-';
    i = 1;
  }
  if (i == s.size()) return false;
  unsigned long long v = 0;
  for (; i < s.size(); ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    if (v > (std::numeric_limits<unsigned long long>::max() - 9) / 10) return false;
    v = v * 10 + static_cast<unsigned>(s[i] - '0');
    if (v > static_cast<unsigned long long>(std::numeric_limits<long long>::max())) return false;
  }
  out = neg ? -static_cast<long long>(v) : static_cast<long long>(v);
  return true;
}

void split_tokens(std::string_view line, std::vector<std::string_view>& toks) {
  toks.clear();
  std::size_t i = 0, n = line.size();
  while (i < n) {
    while (i < n && is_space(line[i])) ++i;
    if (i >= n) break;
    std::size_t b = i;
    while (i < n && !is_space(line[i])) ++i;
    toks.push_back(line.substr(b, i - b));
  }
}

std::string_view strip_comment(std::string_view line) {
  std::size_t h = line.find('#');
  return h == std::string_view::npos ? line : line.substr(0, h);
}


// Whitespace token stream over a buffer, tracking line numbers.
class TokenReader {
 public:
  explicit TokenReader(std::string_view d, std::size_t start = 0, int line = 1)
      : d_(d), pos_(start), line_(line) {}
  bool next(std::string_view& tok) {
    while (pos_ < d_.size() && is_space(d_[pos_])) {
      if (d_[pos_] == '\n' || (d_[pos_] == '\r' && (pos_ + 1 >= d_.size() || d_[pos_ + 1] != '\n')))
        ++line_;
      ++pos_;
    }
    if (pos_ >= d_.size()) return false;
    std::size_t b = pos_;
    while (pos_ < d_.size() && !is_space(d_[pos_])) ++pos_;
    tok = d_.substr(b, pos_ - b);
    return true;
  }
  void skip_line() {
    while (pos_ < d_.size() && d_[pos_] != '\n' && d_[pos_] != '\r') ++pos_;
  }
  int line() const { return line_; }

 private:
  std::string_view d_;
  std::size_t pos_;
  int line_;
};

Rational exact_from_double(double d, const std::string& label, const std::string& what) {
  if (!std::isfinite(d)) fail(label, "non-finite value (NaN/inf) in " + what);
  return Rational(d);  // mpq_set_d: exact
}

// "coordinate 'TOKEN' out of the supported range (...)" for numbers beyond RationalLimits.
std::string out_of_range(const char* what, std::string_view tok) {
  return std::string(what) + " " + quote(tok) + " " + rational_problem(tok);
}

Rational parse_coord(std::string_view tok, const std::string& label, int line) {
  RationalParse why = RationalParse::Ok;
  auto q = parse_rational(tok, {}, &why);
  if (why == RationalParse::OutOfRange)
    fail(label, "line " + std::to_string(line) + ": " + out_of_range("coordinate", tok));
  if (!q) {
    std::string lower(tok.substr(0, 8));
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    bool nonfinite = lower.find("nan") != std::string::npos || lower.find("inf") != std::string::npos;
    fail(label, "line " + std::to_string(line) + ": " +
                    (nonfinite ? "non-finite coordinate " : "invalid number ") + quote(tok));
  }
  return *q;
}

// ---------------------------------------------------------------------------------------------
// OFF

bool is_off_header(std::string_view tok) {
  if (tok.size() < 3 || tok.substr(tok.size() - 3) != "OFF") return false;
  for (char c : tok.substr(0, tok.size() - 3))
    if (c == '\0' || std::strchr("STCN4n", c) == nullptr) return false;
  return true;
}

RawMesh read_off(const std::string& label, std::string_view data) {
  RawMesh m;
  LineReader lr(data);
  std::string_view line;
  std::vector<std::string_view> toks;

  // Header keyword (comments and blank lines may precede it); counts may follow on the same line.
  bool have_header = false;
  std::vector<long long> counts;
  while (counts.size() < 2 && lr.next(line)) {
    split_tokens(strip_comment(line), toks);
    if (toks.empty()) continue;
    std::size_t k = 0;
    if (!have_header) {
      if (!is_off_header(toks[0])) fail(label, "missing OFF header (first token is " + quote(toks[0]) + ")");
      std::string_view h = toks[0];
      if (h.find('4') != std::string_view::npos || h.find('n') != std::string_view::npos)
        fail(label, "unsupported OFF variant " + quote(h) + " (only 3D OFF is supported)");
      have_header = true;
      k = 1;
      if (toks.size() > 1 && toks[1] == "BINARY") fail(label, "binary OFF is not supported");
    }
    for (; k < toks.size(); ++k) {
      long long v;
      if (!parse_ll(toks[k], v) || v < 0)
        fail(label, "line " + std::to_string(lr.lineno()) + ": invalid OFF count " + quote(toks[k]));
      counts.push_back(v);
    }
  }
  if (!have_header) fail(label, "empty file");
  if (counts.size() < 2) fail(label, "truncated file: missing vertex/face counts after OFF header");
  const long long nv = counts[0], nf = counts[1];
  if (nv > std::numeric_limits<int>::max()) fail(label, "too many vertices (" + std::to_string(nv) + ")");
  // Nothing is allocated beyond what the rest of the file can hold: a vertex line takes at least
  // 6 bytes ("0 0 0\n"). A lying count is then reported by the reading below, in linear time.
  const std::size_t room = data.size() - std::min(data.size(), lr.pos()) + 1;
  m.verts.reserve(static_cast<std::size_t>(std::min<unsigned long long>(static_cast<unsigned long long>(nv), room / 6)));
  while (static_cast<long long>(m.verts.size()) < nv) {
    if (!lr.next(line))
      fail(label, "truncated file: expected " + std::to_string(nv) + " vertices, got " +
                      std::to_string(m.verts.size()));
    split_tokens(strip_comment(line), toks);
    if (toks.empty()) continue;
    if (toks.size() < 3)
      fail(label, "line " + std::to_string(lr.lineno()) + ": vertex " + std::to_string(m.verts.size()) +
                      " has " + std::to_string(toks.size()) + " coordinate(s), expected 3");
    m.verts.emplace_back(parse_coord(toks[0], label, lr.lineno()), parse_coord(toks[1], label, lr.lineno()),
                         parse_coord(toks[2], label, lr.lineno()));
  }
  long long faces = 0;
  while (faces < nf) {
    if (!lr.next(line))
      fail(label, "truncated file: expected " + std::to_string(nf) + " faces, got " + std::to_string(faces));
    split_tokens(strip_comment(line), toks);
    if (toks.empty()) continue;
    const std::string where = "line " + std::to_string(lr.lineno()) + ": face " + std::to_string(faces);
    long long n;
    if (!parse_ll(toks[0], n) || n < 0) fail(label, where + ": invalid vertex count " + quote(toks[0]));
    // SPEC §2.1 bad indices: a face of 0-2 vertices is no polygon (not silently dropped).
    if (n < 3) fail(label, where + ": has " + std::to_string(n) + " vertex indices (a face needs at least 3)");
    if (static_cast<long long>(toks.size()) - 1 < n)
      fail(label, where + ": lists " + std::to_string(n) + " vertices but has only " +
                      std::to_string(toks.size() - 1) + " indices");
    for (long long j = 1; j <= n; ++j) {
      long long v;
      if (!parse_ll(toks[static_cast<std::size_t>(j)], v))
        fail(label, where + ": invalid vertex index " + quote(toks[static_cast<std::size_t>(j)]));
      if (v < 0 || v >= nv)
        fail(label, where + ": vertex index " + std::to_string(v) + " out of range (" + std::to_string(nv) +
                        " vertices)");
      m.add_index(v);
    }
    m.end_face();
    ++faces;
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// OBJ

const char* const kObjKeywords[] = {"v",  "vt", "vn",     "vp",     "f",      "g",     "o",
                                    "s",  "l",  "p",      "usemtl", "mtllib", "cstype", "deg",
                                    "curv", "surf", "parm", "end",   "usemap", "maplib"};

bool looks_like_obj(std::string_view data) {
  LineReader lr(data);
  std::string_view line;
  std::vector<std::string_view> toks;
  int seen = 0;
  while (lr.next(line) && seen < 1000) {
    ++seen;
    split_tokens(strip_comment(line), toks);
    if (toks.empty()) continue;
    for (const char* k : kObjKeywords)
      if (toks[0] == k) return true;
    return false;
  }
  return false;
}

RawMesh read_obj(const std::string& label, std::string_view data) {
  RawMesh m;
  LineReader lr(data);
  std::string_view line;
  std::vector<std::string_view> toks;
  std::string joined;
  struct Pending {
    int line;
    long long value;
  };
  std::vector<Pending> pending;  // positive indices that referred forward at parse time
  while (lr.next(line)) {
    const int lineno = lr.lineno();
    // Backslash continuation.
    std::string_view content = line;
    {
      std::string_view t = content;
      while (!t.empty() && is_space(t.back())) t.remove_suffix(1);
      if (!t.empty() && t.back() == '\\') {
        joined.assign(t.substr(0, t.size() - 1));
        std::string_view more;
        while (lr.next(more)) {
          std::string_view u = more;
          while (!u.empty() && is_space(u.back())) u.remove_suffix(1);
          joined.push_back(' ');
          if (!u.empty() && u.back() == '\\') {
            joined.append(u.substr(0, u.size() - 1));
            continue;
          }
          joined.append(u);
          break;
        }
        content = joined;
      }
    }
    split_tokens(strip_comment(content), toks);
    if (toks.empty()) continue;
    if (toks[0] == "v") {
      if (toks.size() < 4)
        fail(label, "line " + std::to_string(lineno) + ": vertex has " + std::to_string(toks.size() - 1) +
                        " coordinate(s), expected 3");
      Vec3 p(parse_coord(toks[1], label, lineno), parse_coord(toks[2], label, lineno),
             parse_coord(toks[3], label, lineno));
      if (toks.size() == 5) {  // homogeneous weight
        Rational w = parse_coord(toks[4], label, lineno);
        if (sgn(w) == 0) fail(label, "line " + std::to_string(lineno) + ": vertex weight w = 0");
        if (w != 1) p = Vec3(p.x / w, p.y / w, p.z / w);
      }
      m.verts.push_back(std::move(p));
    } else if (toks[0] == "f") {
      if (toks.size() < 4)
        fail(label, "line " + std::to_string(lineno) + ": face has " + std::to_string(toks.size() - 1) +
                        " vertex indices (a face needs at least 3)");
      for (std::size_t j = 1; j < toks.size(); ++j) {
        std::string_view t = toks[j];
        std::string_view head = t.substr(0, t.find('/'));
        long long v;
        if (!parse_ll(head, v))
          fail(label, "line " + std::to_string(lineno) + ": invalid face index " + quote(t));
        const long long count = static_cast<long long>(m.verts.size());
        long long z;
        if (v == 0) {
          fail(label, "line " + std::to_string(lineno) + ": face index 0 is invalid (OBJ indices start at 1)");
        } else if (v < 0) {
          z = count + v;
          if (z < 0)
            fail(label, "line " + std::to_string(lineno) + ": relative face index " + std::to_string(v) +
                            " out of range (" + std::to_string(count) + " vertices so far)");
        } else {
          z = v - 1;
          if (z >= count) pending.push_back({lineno, v});
        }
        m.add_index(z);
      }
      m.end_face();
    }
    // Everything else (vt, vn, g, o, s, usemtl, l, ...) is ignored.
  }
  const long long count = static_cast<long long>(m.verts.size());
  for (const Pending& p : pending)
    if (p.value > count)
      fail(label, "line " + std::to_string(p.line) + ": face index " + std::to_string(p.value) +
                      " out of range (" + std::to_string(count) + " vertices)");
  return m;
}

// ---------------------------------------------------------------------------------------------
// STL

struct AsciiStlError {
  std::string msg;
};

RawMesh read_stl_ascii(std::string_view data) {
  RawMesh m;
  TokenReader tr(data);
  std::string_view tok;
  auto err = [&](const std::string& what) -> AsciiStlError {
    return AsciiStlError{"line " + std::to_string(tr.line()) + ": " + what};
  };
  auto expect = [&](const char* word) {
    if (!tr.next(tok)) throw err(std::string("truncated file: expected '") + word + "'");
    if (tok != word) throw err(std::string("expected '") + word + "', found " + quote(tok));
  };
  auto number = [&](const char* what) -> Rational {
    if (!tr.next(tok)) throw err(std::string("truncated file: expected ") + what);
    RationalParse why = RationalParse::Ok;
    auto q = parse_rational(tok, {}, &why);
    if (why == RationalParse::OutOfRange) throw err(out_of_range(what, tok));
    if (!q) throw err(std::string("invalid ") + what + " " + quote(tok));
    return *q;
  };
  expect("solid");
  tr.skip_line();  // solid name
  for (;;) {
    if (!tr.next(tok)) throw err("truncated file: missing 'endsolid'");
    if (tok == "endsolid") {
      tr.skip_line();
      if (!tr.next(tok)) break;  // end of file
      if (tok != "solid") throw err("unexpected " + quote(tok) + " after 'endsolid'");
      tr.skip_line();
      continue;
    }
    if (tok != "facet") throw err("expected 'facet' or 'endsolid', found " + quote(tok));
    expect("normal");
    for (int k = 0; k < 3; ++k) number("normal component");
    expect("outer");
    expect("loop");
    const std::size_t loop_begin = m.verts.size();
    for (;;) {
      if (!tr.next(tok)) throw err("truncated file: unterminated facet");
      if (tok == "endloop") break;
      if (tok != "vertex") throw err("expected 'vertex' or 'endloop', found " + quote(tok));
      Rational x = number("vertex coordinate");
      Rational y = number("vertex coordinate");
      Rational z = number("vertex coordinate");
      m.add_index(static_cast<long long>(m.verts.size()));
      m.verts.emplace_back(std::move(x), std::move(y), std::move(z));
    }
    if (m.verts.size() - loop_begin < 3)
      throw err("facet has " + std::to_string(m.verts.size() - loop_begin) + " vertices (a facet needs at least 3)");
    expect("endfacet");
    m.end_face();
  }
  return m;
}

uint32_t load_u32_le(const unsigned char* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}

float load_f32_le(const unsigned char* p) {
  uint32_t u = load_u32_le(p);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

bool binary_stl_size_matches(std::string_view data) {
  if (data.size() < 84) return false;
  uint64_t n = load_u32_le(reinterpret_cast<const unsigned char*>(data.data()) + 80);
  return data.size() == 84 + 50 * n;
}

RawMesh read_stl_binary(const std::string& label, std::string_view data) {
  if (data.size() < 84)
    fail(label, "truncated binary STL: " + std::to_string(data.size()) + " bytes, the header alone needs 84");
  const auto* b = reinterpret_cast<const unsigned char*>(data.data());
  const uint64_t n = load_u32_le(b + 80);
  const uint64_t need = 84 + 50 * n;
  if (data.size() < need)
    fail(label, "truncated binary STL: header claims " + std::to_string(n) + " triangles (" + std::to_string(need) +
                    " bytes) but the file has " + std::to_string(data.size()) + " bytes (room for " +
                    std::to_string((data.size() - 84) / 50) + " triangles)");
  if (data.size() > need)
    fail(label, "binary STL size mismatch: header claims " + std::to_string(n) + " triangles (" +
                    std::to_string(need) + " bytes) but the file has " + std::to_string(data.size()) + " bytes");
  RawMesh m;
  m.verts.reserve(static_cast<std::size_t>(3 * n));
  for (uint64_t t = 0; t < n; ++t) {
    const unsigned char* f = b + 84 + 50 * t;
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(load_f32_le(f + 4 * k)))
        fail(label, "non-finite value (NaN/inf) in the normal of triangle " + std::to_string(t));
    for (int v = 0; v < 3; ++v) {
      const unsigned char* q = f + 12 + 12 * v;
      const std::string what = "vertex " + std::to_string(v) + " of triangle " + std::to_string(t);
      Rational x = exact_from_double(load_f32_le(q), label, what);
      Rational y = exact_from_double(load_f32_le(q + 4), label, what);
      Rational z = exact_from_double(load_f32_le(q + 8), label, what);
      m.add_index(static_cast<long long>(m.verts.size()));
      m.verts.emplace_back(std::move(x), std::move(y), std::move(z));
    }
    m.end_face();
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// PLY

using PlyKind = ply::Kind;
using PlyType = ply::Type;
using PlyProperty = ply::Property;
using PlyElement = ply::Element;

struct PlyNum {
  bool is_float = false;
  long long i = 0;
  double d = 0;
};

struct PlyTruncated {};

class PlyBinaryReader {
 public:
  PlyBinaryReader(std::string_view d, std::size_t pos, bool big) : d_(d), pos_(pos), big_(big) {}
  PlyNum read(const PlyType& t) {
    if (pos_ + static_cast<std::size_t>(t.size) > d_.size()) throw PlyTruncated{};
    const ply::Number x = ply::decode(reinterpret_cast<const unsigned char*>(d_.data()) + pos_, t, big_);
    pos_ += static_cast<std::size_t>(t.size);
    PlyNum n;
    n.is_float = x.is_float;
    n.i = x.i;
    n.d = x.d;
    return n;
  }
  void skip(uint64_t bytes) {
    if (bytes > d_.size() - pos_) throw PlyTruncated{};
    pos_ += static_cast<std::size_t>(bytes);
  }
  bool fits(uint64_t bytes) const { return bytes <= d_.size() - pos_; }
  uint64_t remaining() const { return d_.size() - pos_; }

 private:
  std::string_view d_;
  std::size_t pos_;
  bool big_;
};

std::string plural_of(const std::string& element) {
  if (element == "vertex") return "vertices";
  if (element == "face") return "faces";
  return "'" + element + "' elements";
}

// Where a PLY keeps the mesh: the vertex and face elements and the x, y, z and index properties.
struct PlyMeshLayout {
  int vi = -1, fi = -1;                   // element indices
  int px = -1, py = -1, pz = -1, pf = -1;  // property indices
};

PlyMeshLayout locate_mesh(const std::vector<PlyElement>& elems, const std::string& label) {
  PlyMeshLayout L;
  for (std::size_t e = 0; e < elems.size(); ++e) {
    if (elems[e].name == "vertex" && L.vi < 0) {
      L.vi = static_cast<int>(e);
      for (std::size_t k = 0; k < elems[e].props.size(); ++k) {
        const auto& p = elems[e].props[k];
        int* slot = p.name == "x" ? &L.px : p.name == "y" ? &L.py : p.name == "z" ? &L.pz : nullptr;
        if (slot) {
          if (p.is_list) fail(label, "vertex property '" + p.name + "' is a list");
          *slot = static_cast<int>(k);
        }
      }
    } else if (elems[e].name == "face" && L.fi < 0) {
      L.fi = static_cast<int>(e);
      for (std::size_t k = 0; k < elems[e].props.size(); ++k) {
        const auto& p = elems[e].props[k];
        if ((p.name == "vertex_indices" || p.name == "vertex_index") && p.is_list && L.pf < 0) {
          if (p.type.kind == PlyKind::Float) fail(label, "face vertex indices have a floating-point type");
          L.pf = static_cast<int>(k);
        }
      }
    }
  }
  if (L.vi < 0) fail(label, "PLY has no 'vertex' element");
  if (L.px < 0 || L.py < 0 || L.pz < 0) fail(label, "PLY vertex element lacks x, y or z");
  if (L.fi < 0) fail(label, "PLY has no 'face' element (no triangles)");
  if (L.pf < 0) fail(label, "PLY face element has no 'vertex_indices' list");
  if (elems[static_cast<std::size_t>(L.vi)].count > static_cast<uint64_t>(std::numeric_limits<int>::max()))
    fail(label, "too many vertices");
  return L;
}

[[noreturn]] void ply_truncated(const std::string& label, const PlyElement& el, uint64_t got) {
  fail(label, "truncated file: expected " + std::to_string(el.count) + " " + plural_of(el.name) + ", got " +
                  std::to_string(got));
}

// SPEC §2.1 bad indices: a face of 0-2 vertices is no polygon (not silently dropped).
[[noreturn]] void ply_short_face(const std::string& label, uint64_t item, long long n) {
  fail(label, "face " + std::to_string(item) + " has " + std::to_string(n) +
                  " vertex indices (a face needs at least 3)");
}

void read_ply_ascii(const std::string& label, std::string_view data, const ply::Header& header,
                    const PlyMeshLayout& L, RawMesh& m) {
  const std::vector<PlyElement>& elems = header.elements;
  TokenReader tr(data, header.body, header.body_line);
  std::string_view tok;
  for (std::size_t e = 0; e < elems.size(); ++e) {
    const PlyElement& el = elems[e];
    const bool is_v = static_cast<int>(e) == L.vi, is_f = static_cast<int>(e) == L.fi;
    if (el.props.empty() && !is_v) continue;  // no data at all
    for (uint64_t item = 0; item < el.count; ++item) {
      Rational xyz[3];
      for (std::size_t k = 0; k < el.props.size(); ++k) {
        const PlyProperty& p = el.props[k];
        if (!tr.next(tok)) ply_truncated(label, el, item);
        if (p.is_list) {
          long long n;
          if (!parse_ll(tok, n) || n < 0)
            fail(label, "line " + std::to_string(tr.line()) + ": invalid list count " + quote(tok));
          const bool indices = is_f && static_cast<int>(k) == L.pf;
          if (indices && n < 3) ply_short_face(label, item, n);
          for (long long j = 0; j < n; ++j) {
            if (!tr.next(tok)) ply_truncated(label, el, item);
            if (indices) {
              long long v;
              if (!parse_ll(tok, v))
                fail(label, "line " + std::to_string(tr.line()) + ": invalid vertex index " + quote(tok));
              m.add_index(v);
            }
          }
          if (indices) m.end_face();
        } else if (is_v && (static_cast<int>(k) == L.px || static_cast<int>(k) == L.py || static_cast<int>(k) == L.pz)) {
          int c = static_cast<int>(k) == L.px ? 0 : static_cast<int>(k) == L.py ? 1 : 2;
          xyz[c] = parse_coord(tok, label, tr.line());
        } else {
          // Ignored value: still reject NaN/inf spelled out.
          std::string_view t = tok;
          if (!t.empty() && (t[0] == '+' || t[0] == '-')) t.remove_prefix(1);
          if (!t.empty() && t[0] != '\0' && std::strchr("nNiI", t[0]) != nullptr)
            fail(label, "line " + std::to_string(tr.line()) + ": non-finite value " + quote(tok));
        }
      }
      if (is_v) m.verts.emplace_back(std::move(xyz[0]), std::move(xyz[1]), std::move(xyz[2]));
    }
  }
}

void read_ply_binary(const std::string& label, std::string_view data, const ply::Header& header,
                     const PlyMeshLayout& L, RawMesh& m) {
  const std::vector<PlyElement>& elems = header.elements;
  PlyBinaryReader rd(data, header.body, header.format == ply::Format::BinaryBigEndian);
  for (std::size_t e = 0; e < elems.size(); ++e) {
    const PlyElement& el = elems[e];
    const bool is_v = static_cast<int>(e) == L.vi, is_f = static_cast<int>(e) == L.fi;
    // The header's count against what the rest of the file can hold, before anything is
    // allocated: an item takes at least its scalars and its lists' counts.
    uint64_t item_bytes = 0;
    for (const auto& p : el.props)
      item_bytes += static_cast<uint64_t>(p.is_list ? p.count_type.size : p.type.size);
    if (item_bytes > 0 && el.count > rd.remaining() / item_bytes) ply_truncated(label, el, rd.remaining() / item_bytes);
    if (el.props.empty() && !is_v) continue;  // no data at all
    if (is_v) m.verts.reserve(static_cast<std::size_t>(el.count));
    uint64_t item = 0;
    try {
      for (; item < el.count; ++item) {
        Rational xyz[3];
        for (std::size_t k = 0; k < el.props.size(); ++k) {
          const PlyProperty& p = el.props[k];
          if (p.is_list) {
            PlyNum c = rd.read(p.count_type);
            if (c.i < 0) fail(label, plural_of(el.name) + " item " + std::to_string(item) + ": negative list count");
            const uint64_t n = static_cast<uint64_t>(c.i);
            if (!rd.fits(n * static_cast<uint64_t>(p.type.size))) throw PlyTruncated{};
            const bool indices = is_f && static_cast<int>(k) == L.pf;
            if (indices && n < 3) ply_short_face(label, item, static_cast<long long>(n));
            for (uint64_t j = 0; j < n; ++j) {
              PlyNum v = rd.read(p.type);
              if (indices) m.add_index(v.i);
              else if (v.is_float && !std::isfinite(v.d))
                fail(label, "non-finite value (NaN/inf) in property '" + p.name + "'");
            }
            if (indices) m.end_face();
          } else {
            PlyNum v = rd.read(p.type);
            int c = !is_v ? -1
                    : static_cast<int>(k) == L.px ? 0
                    : static_cast<int>(k) == L.py ? 1
                    : static_cast<int>(k) == L.pz ? 2
                                                : -1;
            if (c >= 0) {
              xyz[c] = v.is_float ? exact_from_double(v.d, label, "vertex " + std::to_string(item))
                                  : Rational(static_cast<long>(v.i));
            } else if (v.is_float && !std::isfinite(v.d)) {
              fail(label, "non-finite value (NaN/inf) in property '" + p.name + "'");
            }
          }
        }
        if (is_v) m.verts.emplace_back(std::move(xyz[0]), std::move(xyz[1]), std::move(xyz[2]));
      }
    } catch (const PlyTruncated&) {
      ply_truncated(label, el, item);
    }
  }
}

RawMesh read_ply(const std::string& label, std::string_view data) {
  const ply::Header header = ply::read_header(data, label);
  const PlyMeshLayout layout = locate_mesh(header.elements, label);
  RawMesh m;
  if (header.format == ply::Format::Ascii) read_ply_ascii(label, data, header, layout, m);
  else read_ply_binary(label, data, header, layout, m);
  const long long nv = static_cast<long long>(m.verts.size());
  for (std::size_t f = 0; f < m.num_faces(); ++f)
    for (std::size_t j = m.start[f]; j < m.start[f + 1]; ++j)
      if (m.idx[j] < 0 || m.idx[j] >= nv)
        fail(label, "face " + std::to_string(f) + ": vertex index " + std::to_string(m.idx[j]) +
                        " out of range (" + std::to_string(nv) + " vertices)");
  return m;
}

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::string first_token(std::string_view data) {
  LineReader lr(data);
  std::string_view line;
  std::vector<std::string_view> toks;
  while (lr.next(line)) {
    split_tokens(strip_comment(line), toks);
    if (!toks.empty()) return std::string(toks[0]);
  }
  return {};
}
}  // namespace

RawMesh read_mesh(std::string_view data, const std::string& path) {
  const std::string ext = lower_extension(path);
  RawMesh raw;
  auto starts_with_line = [&](std::string_view word) {
    return data.substr(0, word.size()) == word &&
           (data.size() == word.size() || data[word.size()] == '\n' || data[word.size()] == '\r');
  };
  // Leading word of the file (no comment stripping: STL names may contain '#').
  std::string_view lead;
  {
    TokenReader tr(data);
    if (!tr.next(lead)) lead = {};
  }

  if (starts_with_line("ply")) {
    raw = read_ply(path, data);
  } else if (lead == "solid") {
    try {
      raw = read_stl_ascii(data);
    } catch (const AsciiStlError& e) {
      // A binary STL header may begin with "solid" as well: binary if the size fits, or if the
      // content is not text (then the binary reader reports what is wrong with the size).
      bool text = true;
      for (unsigned char c : data)
        if (c == 0 || (c < 32 && !is_space(static_cast<char>(c))) || c == 127) {
          text = false;
          break;
        }
      if (binary_stl_size_matches(data) || !text) raw = read_stl_binary(path, data);
      else fail(path, "ASCII STL " + e.msg);
    }
  } else if (is_off_header(first_token(data))) {
    raw = read_off(path, data);
  } else if (ext == ".stl") {
    raw = read_stl_binary(path, data);
  } else if (ext == ".obj") {
    raw = read_obj(path, data);
  } else if (ext == ".off") {
    raw = read_off(path, data);  // reports the missing header
  } else if (ext == ".ply") {
    fail(path, "missing 'ply' magic line");
  } else if (binary_stl_size_matches(data)) {
    raw = read_stl_binary(path, data);
  } else if (looks_like_obj(data)) {
    raw = read_obj(path, data);
  } else {
    fail(path, "unknown mesh format (expected OFF, OBJ, PLY or STL)");
  }

  return raw;
}

}  // namespace microtiles
