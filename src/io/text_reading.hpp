// Reading text input: lines and quoting for messages, shared by the mesh readers
// (io/mesh_formats.cpp) and the PLY header (io/ply.cpp).
#pragma once
#include <cstddef>
#include <string>
#include <string_view>

namespace microtiles {

// A token for a message: at most 40 characters, control and non-ASCII bytes as '?', in quotes.
inline std::string quote(std::string_view s) {
  std::string t(s.substr(0, 40));
  for (char& c : t)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  if (s.size() > 40) t += "...";
  return "'" + t + "'";
}

// Splits a buffer into lines (\n, \r\n or \r), counting line numbers from 1.
class LineReader {
 public:
  explicit LineReader(std::string_view d, std::size_t start = 0) : d_(d), pos_(start) {}
  bool next(std::string_view& line) {
    if (pos_ >= d_.size()) return false;
    std::size_t b = pos_;
    while (pos_ < d_.size() && d_[pos_] != '\n' && d_[pos_] != '\r') ++pos_;
    line = d_.substr(b, pos_ - b);
    if (pos_ < d_.size()) {
      if (d_[pos_] == '\r' && pos_ + 1 < d_.size() && d_[pos_ + 1] == '\n') ++pos_;
      ++pos_;
    }
    ++lineno_;
    return true;
  }
  int lineno() const { return lineno_; }
  std::size_t pos() const { return pos_; }

 private:
  std::string_view d_;
  std::size_t pos_;
  int lineno_ = 0;
};

}  // namespace microtiles
