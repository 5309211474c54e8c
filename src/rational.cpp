// Exact rational parsing and helpers (SPEC §2.1, §3, §4).
#include "microtiles/rational.hpp"

#include <cctype>
#include <cstdlib>

namespace microtiles {

namespace {

bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

// Largest decimal exponent accepted; beyond it the number is rejected rather than expanded
// into a gigantic integer (10^100000 already has 100001 digits).
constexpr long kMaxExponent = 100000;

}  // namespace

std::optional<Rational> parse_rational(std::string_view text) {
  // Trim surrounding whitespace (tokens from files and command lines).
  std::size_t b = 0, e = text.size();
  while (b < e && is_space(text[b])) ++b;
  while (e > b && is_space(text[e - 1])) --e;
  std::string_view s = text.substr(b, e - b);
  if (s.empty()) return std::nullopt;

  std::size_t i = 0;
  bool negative = false;
  if (s[i] == '+' || s[i] == '-') {
    negative = s[i] == '-';
    ++i;
  }

  // Integer part.
  std::size_t int_begin = i;
  while (i < s.size() && is_digit(s[i])) ++i;
  std::string digits(s.substr(int_begin, i - int_begin));
  const bool have_int = !digits.empty();

  // Fraction "p/q": both integers, q > 0.
  if (i < s.size() && s[i] == '/') {
    if (!have_int) return std::nullopt;
    std::size_t den_begin = ++i;
    while (i < s.size() && is_digit(s[i])) ++i;
    if (i != s.size() || i == den_begin) return std::nullopt;
    mpz_class num(digits, 10);
    mpz_class den(std::string(s.substr(den_begin)), 10);
    if (den == 0) return std::nullopt;
    Rational q(num, den);
    q.canonicalize();
    if (negative) q = -q;
    return q;
  }

  // Decimal: digits [. digits] [e|E [sign] digits], at least one mantissa digit.
  std::size_t frac_digits = 0;
  if (i < s.size() && s[i] == '.') {
    ++i;
    std::size_t frac_begin = i;
    while (i < s.size() && is_digit(s[i])) ++i;
    frac_digits = i - frac_begin;
    digits.append(s.substr(frac_begin, frac_digits));
  }
  if (digits.empty()) return std::nullopt;

  long exponent = 0;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    bool exp_negative = false;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) {
      exp_negative = s[i] == '-';
      ++i;
    }
    std::size_t exp_begin = i;
    while (i < s.size() && is_digit(s[i])) {
      if (exponent <= kMaxExponent) exponent = exponent * 10 + (s[i] - '0');
      ++i;
    }
    if (i == exp_begin) return std::nullopt;
    if (exponent > kMaxExponent) return std::nullopt;
    if (exp_negative) exponent = -exponent;
  }
  if (i != s.size()) return std::nullopt;

  // value = digits * 10^(exponent - frac_digits)
  long shift = exponent - static_cast<long>(frac_digits);
  mpz_class mantissa(digits, 10);
  Rational q;
  if (mantissa == 0) {
    q = 0;
  } else {
    mpz_class p10;
    unsigned long k = static_cast<unsigned long>(shift < 0 ? -shift : shift);
    mpz_ui_pow_ui(p10.get_mpz_t(), 10, k);
    if (shift >= 0) {
      q = Rational(mantissa * p10);
    } else {
      q = Rational(mantissa, p10);
      q.canonicalize();
    }
  }
  if (negative) q = -q;
  return q;
}

std::string to_string(const Rational& q) {
  Rational c(q);
  c.canonicalize();
  return c.get_str(10);  // "p" when the denominator is 1, "p/q" otherwise
}

std::optional<Rational> exact_sqrt(const Rational& q) {
  Rational c(q);
  c.canonicalize();
  if (sgn(c) < 0) return std::nullopt;
  if (sgn(c) == 0) return Rational(0);
  const mpz_class& num = c.get_num();
  const mpz_class& den = c.get_den();
  if (!mpz_perfect_square_p(num.get_mpz_t()) || !mpz_perfect_square_p(den.get_mpz_t()))
    return std::nullopt;
  mpz_class rn, rd;
  mpz_sqrt(rn.get_mpz_t(), num.get_mpz_t());
  mpz_sqrt(rd.get_mpz_t(), den.get_mpz_t());
  Rational r(rn, rd);
  r.canonicalize();
  return r;
}

Vec3 canonical_direction(const Vec3& d) {
  if (d.is_zero()) return Vec3();
  // Multiply by the lcm of the denominators -> integer vector.
  mpz_class l = 1;
  for (int i = 0; i < 3; ++i) {
    Rational c(d[i]);
    c.canonicalize();
    mpz_lcm(l.get_mpz_t(), l.get_mpz_t(), c.get_den().get_mpz_t());
  }
  mpz_class n[3];
  for (int i = 0; i < 3; ++i) {
    Rational c(d[i] * Rational(l));
    c.canonicalize();
    n[i] = c.get_num();  // denominator is 1 now
  }
  // Divide by the gcd of the numerators -> primitive.
  mpz_class g = 0;
  for (int i = 0; i < 3; ++i) mpz_gcd(g.get_mpz_t(), g.get_mpz_t(), n[i].get_mpz_t());
  for (int i = 0; i < 3; ++i) mpz_divexact(n[i].get_mpz_t(), n[i].get_mpz_t(), g.get_mpz_t());
  // First non-zero entry positive.
  for (int i = 0; i < 3; ++i) {
    if (sgn(n[i]) != 0) {
      if (sgn(n[i]) < 0)
        for (int j = 0; j < 3; ++j) n[j] = -n[j];
      break;
    }
  }
  return Vec3(Rational(n[0]), Rational(n[1]), Rational(n[2]));
}

}  // namespace microtiles
