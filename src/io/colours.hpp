// The colours of pictures and of tiles.ply faces read back (io/render.cpp, io/render_input.cpp).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "microtiles/export.hpp"
#include "microtiles/render.hpp"

namespace microtiles::colours {

// Colours (planar grey and extrusion yellow as in src/io/export.cpp).

const RGB8 kPlanarGrey{160, 160, 160};
const RGB8 kExtrusionYellow{230, 200, 40};
const RGB8 kDiscreteBlue{0, 114, 178};
const RGB8 kUnassignedGrey{85, 85, 85};
const RGB8 kMeshGrey{185, 185, 185};
const RGB8 kBorder{35, 35, 35};
const RGB8 kText{30, 30, 30};
// Okabe-Ito, without its grey and black, then a few of Paul Tol's colours (for --color instance).
const RGB8 kInstancePalette[] = {{230, 159, 0},  {86, 180, 233}, {0, 158, 115},  {240, 228, 66},
                                 {0, 114, 178},  {213, 94, 0},   {204, 121, 167}, {170, 68, 153},
                                 {68, 170, 153}, {136, 34, 85}};
// The colour tiles.ply uses (only needed when a class has no face in tiles.ply).
inline RGB8 discrete_colour(int cls) { return tile_colour(TileKind::Discrete, cls); }

inline RGB8 kind_colour(const std::string& kind, int cls) {
  if (kind == "planar") return kPlanarGrey;
  if (kind == "extrusion") return kExtrusionYellow;
  if (kind == "unassigned") return kUnassignedGrey;
  return discrete_colour(cls);
}

inline uint8_t clamp8(double v) { return uint8_t(std::lround(std::min(255.0, std::max(0.0, v)))); }

}  // namespace microtiles::colours
