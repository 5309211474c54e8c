// Entry points shared by the libFuzzer targets (tests/fuzz/fuzz_target.cpp, -DMICROTILES_FUZZ=ON)
// and the regression replay in tests/test_io.cpp (issue 28): each feeds bytes to one reader.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "microtiles/decompose.hpp"
#include "microtiles/render.hpp"

namespace microtiles {
// In-memory readers defined in src/io/render.cpp and src/analysis/queries.cpp (not in their public headers).
void read_tiles_ply_bytes(std::string_view bytes, const std::string& label, TriangleSoup& soup);
Decomposition read_decomposition_text(std::string_view text, const std::string& label);
}  // namespace microtiles

namespace microtiles_fuzz {

// The targets: off, obj, ply, stl (Scene::parse, cleaning included), features (Scene::parse and
// extract_features), decomposition (decomposition.json), tiles_ply (the render/compare reader)
// and rational (parse_rational).
const std::vector<std::string>& targets();

enum class Outcome { Accepted, Refused, Internal };

// Runs one target on `bytes`: Accepted (read fine), Refused (an InputError: what bad input must
// give) or Internal (any other exception: a finding). `message` gets the exception's text.
Outcome run(const std::string& target, std::string_view bytes, std::string* message = nullptr);

}  // namespace microtiles_fuzz
