// Text for one-line messages (SPEC §4: an error is one stderr line).
#pragma once
#include <string>

namespace microtiles {

// Control characters escaped ("\\n", "\\t", "\\r", "\\x1b"), the rest as is: a path or a token
// shown in a message stays on its line.
std::string printable(const std::string& s);

// A message on one line: line breaks (multi-line library texts) as "; ", other control
// characters escaped, trailing blanks removed.
std::string single_line(const std::string& msg);

}  // namespace microtiles
