#pragma once
// SplitMix64 (Steele, Lea, Flood 2014): the deterministic hash behind the colour palettes of
// tiles.ply (src/io/export.cpp) and of renders (src/io/render.cpp), shared so both stay identical, and
// behind the hashes of exact numbers.
#include <gmpxx.h>

#include <cstdint>

namespace microtiles {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// h mixed with a rational. GMP keeps rationals canonical (coprime, positive denominator): equal
// values have equal lowest limbs and sizes, so equal values hash alike.
inline uint64_t mix_rational(uint64_t h, const mpq_class& q) {
  const mpz_srcptr n = q.get_num_mpz_t(), d = q.get_den_mpz_t();
  h = splitmix64(h ^ static_cast<uint64_t>(n->_mp_size) ^ (n->_mp_size ? static_cast<uint64_t>(mpz_getlimbn(n, 0)) << 8 : 0));
  return splitmix64(h ^ static_cast<uint64_t>(mpz_getlimbn(d, 0)));
}

}  // namespace microtiles
