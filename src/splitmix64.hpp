#pragma once
// SplitMix64 (Steele, Lea, Flood 2014): the deterministic hash behind the colour palettes of
// tiles.ply (src/export.cpp) and of renders (src/render.cpp), shared so both stay identical.
#include <cstdint>

namespace microtiles {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace microtiles
