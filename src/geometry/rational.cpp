// Exact rational parsing and helpers (SPEC §2.1, §3, §4).
#include "microtiles/rational.hpp"

#include <cctype>
#include <cstdlib>
#include <string>

namespace microtiles {

namespace {

bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

// Exponent literals are accumulated up to this and then only scanned: a longer one is out of any
// range a caller may set (RationalLimits::max_exponent is a long, but limits beyond 10^9 make no
// sense: 10^(10^9) has a billion digits).
constexpr long long kExponentCap = 1000000000LL;

// digits without leading zeros; empty for zero.
std::string_view significant(std::string_view digits) {
  std::size_t k = 0;
  while (k < digits.size() && digits[k] == '0') ++k;
  return digits.substr(k);
}

}  // namespace

std::optional<Rational> parse_rational(std::string_view text, const RationalLimits& limits, RationalParse* status) {
  auto fail = [&](RationalParse why) -> std::optional<Rational> {
    if (status) *status = why;
    return std::nullopt;
  };
  if (status) *status = RationalParse::Ok;
  // Trim surrounding whitespace (tokens from files and command lines).
  std::size_t b = 0, e = text.size();
  while (b < e && is_space(text[b])) ++b;
  while (e > b && is_space(text[e - 1])) --e;
  std::string_view s = text.substr(b, e - b);
  if (s.empty()) return fail(RationalParse::Syntax);

  std::size_t i = 0;
  bool negative = false;
  if (s[i] == '+' || s[i] == '-') {
    negative = s[i] == '-';
    ++i;
  }

  // Integer part.
  const std::size_t int_begin = i;
  while (i < s.size() && is_digit(s[i])) ++i;
  const std::string_view int_digits = s.substr(int_begin, i - int_begin);

  // Fraction "p/q": both integers, q > 0; each at most max_digits digits.
  if (i < s.size() && s[i] == '/') {
    if (int_digits.empty()) return fail(RationalParse::Syntax);
    const std::size_t den_begin = ++i;
    while (i < s.size() && is_digit(s[i])) ++i;
    if (i != s.size() || i == den_begin) return fail(RationalParse::Syntax);
    const std::string_view p = significant(int_digits), q = significant(s.substr(den_begin));
    if (q.empty()) return fail(RationalParse::Syntax);  // division by zero
    if (p.size() > limits.max_digits || q.size() > limits.max_digits) return fail(RationalParse::OutOfRange);
    if (p.empty()) return Rational(0);
    Rational r(mpz_class(std::string(p), 10), mpz_class(std::string(q), 10));
    r.canonicalize();
    if (negative) r = -r;
    return r;
  }

  // Decimal: digits [. digits] [e|E [sign] digits], at least one mantissa digit.
  std::string_view frac_digits;
  if (i < s.size() && s[i] == '.') {
    const std::size_t frac_begin = ++i;
    while (i < s.size() && is_digit(s[i])) ++i;
    frac_digits = s.substr(frac_begin, i - frac_begin);
  }
  if (int_digits.empty() && frac_digits.empty()) return fail(RationalParse::Syntax);

  long long exponent = 0;
  bool exponent_huge = false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    bool exp_negative = false;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) {
      exp_negative = s[i] == '-';
      ++i;
    }
    const std::size_t exp_begin = i;
    while (i < s.size() && is_digit(s[i])) {
      if (exponent < kExponentCap) exponent = exponent * 10 + (s[i] - '0');
      else exponent_huge = true;
      ++i;
    }
    if (i == exp_begin) return fail(RationalParse::Syntax);
    if (exp_negative) exponent = -exponent;
  }
  if (i != s.size()) return fail(RationalParse::Syntax);

  // The mantissa's digits from its first to its last non-zero digit, with the power of ten of the
  // last one: value = m * 10^shift. Counted before any big integer is built.
  std::string digits;
  const std::size_t total = int_digits.size() + frac_digits.size();
  auto digit_at = [&](std::size_t k) { return k < int_digits.size() ? int_digits[k] : frac_digits[k - int_digits.size()]; };
  std::size_t first = 0, last = total;
  while (first < total && digit_at(first) == '0') ++first;
  if (first == total) return Rational(0);  // zero, whatever its exponent
  while (digit_at(last - 1) == '0') --last;
  const std::size_t count = last - first;
  if (count > limits.max_digits || exponent_huge) return fail(RationalParse::OutOfRange);
  // Power of ten of the last significant digit, and of the leading one.
  const long long shift = exponent + static_cast<long long>(int_digits.size()) - static_cast<long long>(last);
  const long long lead = shift + static_cast<long long>(count) - 1;
  if (lead > limits.max_exponent || lead < -limits.max_exponent) return fail(RationalParse::OutOfRange);
  digits.reserve(count);
  for (std::size_t k = first; k < last; ++k) digits.push_back(digit_at(k));

  const mpz_class mantissa(digits, 10);
  mpz_class p10;
  mpz_ui_pow_ui(p10.get_mpz_t(), 10, static_cast<unsigned long>(shift < 0 ? -shift : shift));
  Rational q;
  if (shift >= 0) {
    q = Rational(mantissa * p10);
  } else {
    q = Rational(mantissa, p10);
    q.canonicalize();
  }
  if (negative) q = -q;
  return q;
}

std::string rational_problem(std::string_view text, const RationalLimits& limits) {
  RationalParse why = RationalParse::Ok;
  parse_rational(text, limits, &why);
  switch (why) {
    case RationalParse::Ok: return {};
    case RationalParse::Syntax: return "invalid number";
    case RationalParse::OutOfRange: break;
  }
  return "out of the supported range (at most " + std::to_string(limits.max_digits) +
         " significant digits, magnitude 1e-" + std::to_string(limits.max_exponent) + " to 1e+" +
         std::to_string(limits.max_exponent) + ")";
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
