// JSON of the exact borders (include/microtiles/boundaries.hpp): boundaries.json's pieces and the
// "exact" pieces of decomposition.json's and rules.json's shared borders. Read back by
// io/decomposition_reader.cpp.
#pragma once
#include <nlohmann/json.hpp>

#include "microtiles/boundaries.hpp"

namespace microtiles::exact_json {

using ojson = nlohmann::ordered_json;

ojson vec(const Vec3& v);  // ["x", "y", "z"], exact
ojson arc(const ExactArc& a);
ojson border(const ExactBorder& b);
ojson borders(const std::vector<ExactBorder>& bs);  // an array
ojson piece(const ExactPiece& p);

}  // namespace microtiles::exact_json
