// Exact arithmetic in Q(sqrt a, sqrt b) (src/geometry/biquadratic.hpp), used to test irrational candidate
// alignments: signs against hand-derived ones, and the field laws on the basis.
#include <catch2/catch.hpp>

#include "geometry/biquadratic.hpp"

using microtiles::BiquadraticField;
using microtiles::Rational;
using Number = BiquadraticField::Number;

namespace {
Rational q(long p, long d = 1) {
  Rational r(p, d);
  r.canonicalize();
  return r;
}
}  // namespace

TEST_CASE("Q(sqrt 2, sqrt 3): signs decided exactly", "[numbers]") {
  const BiquadraticField K{2, 3};
  // sqrt 2 + sqrt 3 - sqrt 6 = 0.7671... > 0: (sqrt 2 + sqrt 3)^2 = 5 + 2 sqrt 6 > 6.
  CHECK(K.sign({0, 1, 1, -1}) == 1);
  // 5 - 2 sqrt 6 = (sqrt 3 - sqrt 2)^2 > 0, tiny (0.101...).
  CHECK(K.sign({5, 0, 0, -2}) == 1);
  // sqrt 3 - sqrt 2 - 1/3: 0.3178 - 0.3333 < 0.
  CHECK(K.sign({q(-1, 3), -1, 1, 0}) == -1);
  // (sqrt 2 - 1)(sqrt 2 + 1) - 1 = 0 and 2 sqrt 3 - sqrt 2 sqrt 6 = 0, written with the products.
  const Number a{-1, 1, 0, 0}, b{1, 1, 0, 0};
  CHECK(K.sign(BiquadraticField::sub(K.mul(a, b), BiquadraticField::rational(1))) == 0);
  CHECK(K.sign(BiquadraticField::sub(Number{0, 0, 2, 0}, K.mul(Number{0, 1, 0, 0}, Number{0, 0, 0, 1}))) == 0);
  // 1 - sqrt 2 + sqrt 3 - sqrt 6 = (1 - sqrt 2)(1 + sqrt 3) < 0.
  CHECK(K.sign({1, -1, 1, -1}) == -1);
  CHECK(K.compare({0, 1, 0, 0}, {0, 0, 1, 0}) == -1);  // sqrt 2 < sqrt 3
}

TEST_CASE("Q(sqrt a, sqrt b): the basis multiplies as it should, also for square a, b", "[numbers]") {
  for (const auto& [a, b] : std::vector<std::pair<Rational, Rational>>{{2, 5}, {q(1, 5), q(4, 9)}, {4, 9}, {3, 3}}) {
    const BiquadraticField K{a, b};
    const Number ra{0, 1, 0, 0}, rb{0, 0, 1, 0}, rab{0, 0, 0, 1};
    CHECK(K.sign(BiquadraticField::sub(K.mul(ra, ra), BiquadraticField::rational(a))) == 0);
    CHECK(K.sign(BiquadraticField::sub(K.mul(rb, rb), BiquadraticField::rational(b))) == 0);
    CHECK(K.sign(BiquadraticField::sub(K.mul(ra, rb), rab)) == 0);
    CHECK(K.sign(BiquadraticField::sub(K.mul(rab, rab), BiquadraticField::rational(a * b))) == 0);
    CHECK(K.sign(rab) == 1);
    CHECK(K.sign(BiquadraticField::scale(-1, rab)) == -1);
  }
  // a = b = 3: sqrt a - sqrt b is zero although its coefficients are not.
  const BiquadraticField K{3, 3};
  CHECK(K.sign({0, 1, -1, 0}) == 0);
  CHECK(K.sign({-3, 0, 0, 1}) == 0);  // sqrt(a b) = 3
}
