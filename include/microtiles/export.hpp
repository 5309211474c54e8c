// The interchange outputs of SPEC §4: decomposition.json, tiles.ply, summaries.
#pragma once
#include <array>
#include <ostream>
#include <string>

#include "microtiles/decompose.hpp"

namespace microtiles {

void write_json(const Decomposition& d, std::ostream& out);
// Tessellates every tile piece (constrained triangulation of its polyline loops) and writes a
// binary-free ASCII PLY with face properties instance, class, red, green, blue.
void write_ply(const Decomposition& d, std::ostream& out);
// The colour of a tile in tiles.ply (and in renders): planar grey, extrusion yellow, discrete
// classes from a fixed colour-blind-safe palette, extended deterministically by a hash.
std::array<unsigned char, 3> tile_colour(TileKind kind, int cls);
// The human summary printed on stdout (and its JSON form for --json).
void write_summary(const Decomposition& d, std::ostream& out);
void write_summary_json(const Decomposition& d, std::ostream& out);

}  // namespace microtiles
