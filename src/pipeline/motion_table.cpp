// See motion_table.hpp.
#include "pipeline/motion_table.hpp"

#include <map>
#include <optional>

#include "util/splitmix64.hpp"

namespace microtiles {

namespace {
uint64_t lattice_hash(int rotation, const std::array<int64_t, 3>& t) {
  uint64_t h = splitmix64(static_cast<uint64_t>(rotation));
  for (int64_t c : t) h = splitmix64(h ^ static_cast<uint64_t>(c));
  return h;
}
}  // namespace

std::optional<IntegerRotation> integer_rotation(const std::array<Rational, 9>& R) {
  mpz_class q = 1;
  for (const Rational& e : R) mpz_lcm(q.get_mpz_t(), q.get_mpz_t(), e.get_den_mpz_t());
  if (mpz_sizeinbase(q.get_mpz_t(), 2) > 40) return std::nullopt;
  IntegerRotation out{{}, q.get_si()};
  for (int k = 0; k < 9; ++k) out.N[k] = mpz_class(R[k] * q).get_si();  // |R_k| <= 1
  return out;
}

std::optional<IntegerLattice> integer_lattice(const std::vector<const Vec3*>& points) {
  auto fits = [](const mpz_class& z) { return mpz_sizeinbase(z.get_mpz_t(), 2) <= 62; };
  IntegerLattice out{1, {}};
  for (const Vec3* p : points)
    for (int c = 0; c < 3; ++c) {
      mpz_lcm(out.D.get_mpz_t(), out.D.get_mpz_t(), (*p)[c].get_den_mpz_t());
      if (!fits(out.D)) return std::nullopt;
    }
  out.scaled.reserve(points.size());
  for (const Vec3* p : points) {
    std::array<int64_t, 3> x{};
    for (int c = 0; c < 3; ++c) {
      const mpz_class v((*p)[c] * out.D);
      if (!fits(v)) return std::nullopt;
      x[c] = v.get_si();
    }
    out.scaled.push_back(x);
  }
  return out;
}

size_t MotionTable::ByRotationHash::operator()(const ByRotation& k) const {
  uint64_t h = splitmix64(static_cast<uint64_t>(k.rotation));
  for (int c = 0; c < 3; ++c) h = mix_rational(h, (*k.t)[c]);
  return static_cast<size_t>(h);
}

void MotionTable::LatticeIndex::insert(int rotation, const std::array<int64_t, 3>& t, int motion) {
  size_t i = lattice_hash(rotation, t) & mask;
  for (; slots[i].motion >= 0; i = (i + 1) & mask)
    if (slots[i].rotation == rotation && slots[i].t == t) return;
  slots[i] = {rotation, motion, t};
}

int MotionTable::LatticeIndex::find(int rotation, const std::array<int64_t, 3>& t) const {
  for (size_t i = lattice_hash(rotation, t) & mask; slots[i].motion >= 0; i = (i + 1) & mask)
    if (slots[i].rotation == rotation && slots[i].t == t) return slots[i].motion;
  return -1;
}

MotionTable::MotionTable(const std::vector<RigidMotion>& motions, bool integer_products) : motions_(motions) {
  intern_rotations();
  if (rotation_product_.empty()) {  // too many rotations for tables: whole motions are multiplied
    motion_index_.reserve(motions_.size());
    for (int i = 0; i < static_cast<int>(motions_.size()); ++i) motion_index_.emplace(motions_[i], i);
    return;
  }
  intern_lattice(integer_products);
  if (!lattice_t_.empty()) return;
  motion_by_rotation_.reserve(motions_.size());
  for (size_t m = 0; m < motions_.size(); ++m)
    motion_by_rotation_.emplace(ByRotation{rotation_id_[m], &motions_[m].t}, static_cast<int>(m));
}

void MotionTable::intern_rotations() {
  // The motions come sorted by rotation (the identity first): most share the previous one's.
  std::map<std::array<Rational, 9>, int> index;
  for (size_t m = 0; m < motions_.size(); ++m) {
    if (m == 0 || motions_[m].R != motions_[m - 1].R) {
      auto [it, fresh] = index.emplace(motions_[m].R, static_cast<int>(rotations_.size()));
      if (fresh) {
        rotations_.push_back(RigidMotion::identity());
        rotations_.back().R = motions_[m].R;
      }
      rotation_id_.push_back(it->second);
    } else {
      rotation_id_.push_back(rotation_id_.back());
    }
  }
  const int n = static_cast<int>(rotations_.size());
  constexpr int kMaxTable = 256;
  if (n > kMaxTable) return;
  rotation_product_.assign(n * n, -1);
  rotation_times_transpose_.assign(n * n, -1);
  auto id_of = [&](const RigidMotion& P) {
    auto it = index.find(P.R);
    return it == index.end() ? -1 : it->second;
  };
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) {
      rotation_product_[a * n + b] = id_of(rotations_[a] * rotations_[b]);
      rotation_times_transpose_[a * n + b] = id_of(rotations_[a] * rotations_[b].inverse());
    }
}

void MotionTable::intern_lattice(bool integer_products) {
  if (!integer_products) return;
  std::vector<const Vec3*> translations;
  translations.reserve(motions_.size());
  for (const RigidMotion& T : motions_) translations.push_back(&T.t);
  std::optional<IntegerLattice> lattice = integer_lattice(translations);
  if (!lattice) return;
  std::vector<std::array<int64_t, 9>> num;
  std::vector<int64_t> den;
  for (const RigidMotion& R : rotations_) {
    const std::optional<IntegerRotation> r = integer_rotation(R.R);
    if (!r) return;
    num.push_back(r->N);
    den.push_back(r->q);
  }
  lattice_t_ = std::move(lattice->scaled);
  rotation_num_ = std::move(num);
  rotation_den_ = std::move(den);
  size_t slots = 2;  // at most half full
  while (slots < 2 * motions_.size()) slots *= 2;
  motion_by_lattice_.slots.assign(slots, {});
  motion_by_lattice_.mask = slots - 1;
  for (size_t m = 0; m < motions_.size(); ++m) motion_by_lattice_.insert(rotation_id_[m], lattice_t_[m], static_cast<int>(m));
}

int MotionTable::motion_with(int rotation, const Vec3& t) const {
  auto it = motion_by_rotation_.find({rotation, &t});
  return it == motion_by_rotation_.end() ? -1 : it->second;
}

int MotionTable::lattice_motion(int r, int by, const std::array<int64_t, 3>& x, const std::array<__int128, 3>& Ny) const {
  const __int128 q = rotation_den_[by];
  std::array<int64_t, 3> t{};
  for (int i = 0; i < 3; ++i) {
    const __int128 num = q * x[i] + Ny[i];
    if (num % q != 0) return -1;
    const __int128 v = num / q;
    if (v > INT64_MAX || v < INT64_MIN) return -1;
    t[i] = static_cast<int64_t>(v);
  }
  return motion_by_lattice_.find(r, t);
}

std::array<__int128, 3> MotionTable::lattice_rotate(int rotation, const std::array<int64_t, 3>& y, int sign) const {
  const auto& N = rotation_num_[rotation];
  std::array<__int128, 3> out{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[i] += static_cast<__int128>(N[3 * i + j]) * y[j];
  if (sign < 0)
    for (auto& v : out) v = -v;
  return out;
}

int MotionTable::product(int a, int b) const {
  if (rotation_product_.empty()) {
    auto it = motion_index_.find(motions_[a] * motions_[b]);
    return it == motion_index_.end() ? -1 : it->second;
  }
  // (R_a, t_a)(R_b, t_b) = (R_a R_b, R_a t_b + t_a)
  const int r = rotation_product_[rotation_id_[a] * rotations_.size() + rotation_id_[b]];
  if (r < 0) return -1;
  if (!lattice_t_.empty())
    return lattice_motion(r, rotation_id_[a], lattice_t_[a], lattice_rotate(rotation_id_[a], lattice_t_[b], 1));
  return motion_with(r, motions_[a].rotate(motions_[b].t) + motions_[a].t);
}

int MotionTable::times_inverse(int a, int b) const {
  if (rotation_times_transpose_.empty()) {
    auto it = motion_index_.find(motions_[a] * motions_[b].inverse());
    return it == motion_index_.end() ? -1 : it->second;
  }
  // (R_a, t_a)(R_b, t_b)^-1 = (R_a R_b^T, t_a - R_a R_b^T t_b)
  const int r = rotation_times_transpose_[rotation_id_[a] * rotations_.size() + rotation_id_[b]];
  if (r < 0) return -1;
  if (!lattice_t_.empty()) return lattice_motion(r, r, lattice_t_[a], lattice_rotate(r, lattice_t_[b], -1));
  return motion_with(r, motions_[a].t - rotations_[r].rotate(motions_[b].t));
}

std::vector<int> MotionTable::each_times_inverse(const std::vector<int>& as, int b) const {
  std::vector<int> out;
  out.reserve(as.size());
  if (rotation_times_transpose_.empty()) {
    for (int a : as) out.push_back(times_inverse(a, b));
    return out;
  }
  const size_t n = rotations_.size();
  if (!lattice_t_.empty()) {
    std::vector<std::optional<std::array<__int128, 3>>> shifted(n);  // per product rotation R: -N D t_b
    for (int a : as) {
      const int r = rotation_times_transpose_[rotation_id_[a] * n + rotation_id_[b]];
      if (r < 0) {
        out.push_back(-1);
        continue;
      }
      if (!shifted[r]) shifted[r] = lattice_rotate(r, lattice_t_[b], -1);
      out.push_back(lattice_motion(r, r, lattice_t_[a], *shifted[r]));
    }
    return out;
  }
  std::vector<std::optional<Vec3>> shifted(n);  // per product rotation R: R t_b
  for (int a : as) {
    const int r = rotation_times_transpose_[rotation_id_[a] * n + rotation_id_[b]];
    if (r < 0) {
      out.push_back(-1);
      continue;
    }
    if (!shifted[r]) shifted[r] = rotations_[r].rotate(motions_[b].t);
    out.push_back(motion_with(r, motions_[a].t - *shifted[r]));
  }
  return out;
}

}  // namespace microtiles
