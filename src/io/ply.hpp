// The PLY header and its binary scalars, shared by the two PLY readers: meshes (exact
// coordinates, io/mesh_formats.cpp) and tiles.ply (io/render.cpp). Each reads the values its own
// way (exact text or doubles); the header, its checks and the binary encodings are one code.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace microtiles::ply {

enum class Kind { Int, UInt, Float };
struct Type {
  Kind kind = Kind::Float;
  int size = 4;  // bytes: 1, 2, 4 or 8
};

struct Property {
  std::string name;
  bool is_list = false;
  Type count_type{Kind::UInt, 1};  // lists only; an integer type
  Type type;                       // the scalar, or the list's items
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> props;
};

enum class Format { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct Header {
  Format format = Format::Ascii;
  std::vector<Element> elements;
  std::size_t body = 0;  // byte offset of the data after end_header
  int body_line = 1;     // its line number (ASCII messages)
};

// Parses the header of `data` (after "ply": format, element, property, comment, obj_info,
// end_header). Throws InputError "<label>: <what>" on anything else, unknown types, a list count
// of floating-point type, a missing format or end_header.
Header read_header(std::string_view data, const std::string& label);

// A binary scalar of type t at p (t.size bytes), in the file's byte order.
struct Number {
  bool is_float = false;
  long long i = 0;  // integer types
  double d = 0;     // float types
  double value() const { return is_float ? d : static_cast<double>(i); }
};
Number decode(const unsigned char* p, const Type& t, bool big_endian);

}  // namespace microtiles::ply
