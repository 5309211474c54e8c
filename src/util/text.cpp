#include "util/text.hpp"

#include <cstdio>

namespace microtiles {

std::string printable(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (c == '\n') out += "\\n";
    else if (c == '\t') out += "\\t";
    else if (c == '\r') out += "\\r";
    else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += char(c);
    }
  }
  return out;
}

std::string single_line(const std::string& msg) {
  std::string out;
  bool brk = false;
  for (char c : msg) {
    if (c == '\n' || c == '\r') {
      brk = true;
      continue;
    }
    if (brk && !out.empty()) out += "; ";
    brk = false;
    out += printable(std::string(1, c));
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

}  // namespace microtiles
