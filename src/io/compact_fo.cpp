#include "io/compact_fo.hpp"

#include "pipeline/motion_table.hpp"  // the integer lattice of translations

#include <algorithm>
#include <array>
#include <map>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <unordered_map>

namespace microtiles {

namespace {

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument(what); }

// A translation on the lattice route of expand_compact_fo: D t in 128-bit integers.
struct LatticeVector {
  std::array<__int128, 3> x;
};
LatticeVector operator+(LatticeVector a, const LatticeVector& b) {
  for (int c = 0; c < 3; ++c) a.x[size_t(c)] += b.x[size_t(c)];
  return a;
}
LatticeVector operator-(LatticeVector a) {
  for (__int128& c : a.x) c = -c;
  return a;
}

// The compact fields of every class that has them, checked against each other (not against
// geometry): representative first, stabiliser sorted and holding the identity, one canonical
// motion per instance (the identity for τ_0), docking tables of n |G| slots.
void check_structure(const Decomposition& d) {
  const int nm = static_cast<int>(d.motions.size()), ni = static_cast<int>(d.instances.size());
  auto motion = [&](int m, const std::string& where) {
    if (m < 0 || m >= nm) bad(where + " refers to transform " + std::to_string(m) + " (there are " + std::to_string(nm) + ")");
    return m;
  };
  for (const TileClass& k : d.classes) {
    const std::string where = "class " + std::to_string(k.id);
    if (k.representative < 0) {
      if (!k.stabilizer.empty() || !k.docking.empty()) bad(where + " has a stabilizer or docking tables but no representative");
      for (int i : k.instances)
        if (d.instances[size_t(i)].canonical >= 0) bad("instance " + std::to_string(i) + " has a canonical motion but its class no representative");
      continue;
    }
    if (k.kind != TileKind::Discrete || k.instances.empty() || k.representative != k.instances[0])
      bad(where + " has a representative that is not its first instance (or is not discrete)");
    if (k.stabilizer.empty()) bad(where + " has an empty stabilizer");
    for (size_t g = 0; g < k.stabilizer.size(); ++g)
      if (motion(k.stabilizer[g], where + " stabilizer") <= (g ? k.stabilizer[g - 1] : -1))
        bad(where + " stabilizer is not sorted and distinct");
    if (std::none_of(k.stabilizer.begin(), k.stabilizer.end(), [&](int m) { return d.motions[size_t(m)].is_identity(); }))
      bad(where + " stabilizer lacks the identity");
    for (int i : k.instances) {
      const std::string w = "instance " + std::to_string(i);
      if (d.instances[size_t(i)].canonical < 0) bad(w + " has no canonical motion (its class is compact)");
      motion(d.instances[size_t(i)].canonical, w + " canonical");
    }
    if (!d.motions[size_t(d.instances[size_t(k.representative)].canonical)].is_identity())
      bad(where + ": the canonical motion of its representative is not the identity");
    const size_t slots = k.instances.size() * k.stabilizer.size();
    for (const auto& table : k.docking) {
      if (table.size() != slots)
        bad(where + " has a docking table of " + std::to_string(table.size()) + " entries for " + std::to_string(slots) + " motions");
      for (int x : table)
        if (x < -1 || x >= ni) bad(where + " has docking image " + std::to_string(x));
    }
  }
}

const TileInstance* discrete_end(const Decomposition& d, const TileAdjacency& adj) {
  const TileInstance &A = d.instances[size_t(adj.a)], &B = d.instances[size_t(adj.b)];
  if ((A.kind == TileKind::Discrete) == (B.kind == TileKind::Discrete)) return nullptr;
  return A.kind == TileKind::Discrete ? &A : &B;
}

}  // namespace

std::vector<ExpandedMotion> expanded_fo(const Decomposition& d, int instance) {
  std::vector<ExpandedMotion> out;
  const TileInstance& ti = d.instances[size_t(instance)];
  if (ti.kind != TileKind::Discrete || ti.cls < 0 || d.classes[size_t(ti.cls)].representative < 0) return out;
  const TileClass& k = d.classes[size_t(ti.cls)];
  const RigidMotion Ci_inverse = d.motions[size_t(ti.canonical)].inverse();
  const int order = static_cast<int>(k.stabilizer.size());
  for (size_t j = 0; j < k.instances.size(); ++j) {
    const RigidMotion& Cj = d.motions[size_t(d.instances[size_t(k.instances[j])].canonical)];
    for (int g = 0; g < order; ++g)
      out.push_back({Cj * d.motions[size_t(k.stabilizer[size_t(g)])] * Ci_inverse, k.instances[j], static_cast<int>(j) * order + g});
  }
  std::sort(out.begin(), out.end(), [](const ExpandedMotion& a, const ExpandedMotion& b) { return a.motion < b.motion; });
  return out;
}

std::string check_compact_fo(const Decomposition& d) {
  try {
    check_structure(d);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  std::vector<std::vector<ExpandedMotion>> expanded(d.instances.size());
  for (const TileInstance& ti : d.instances) {
    if (ti.kind != TileKind::Discrete) continue;
    const std::string where = "instance " + std::to_string(ti.id) + ": ";
    if (d.classes[size_t(ti.cls)].representative < 0) return where + "its class has no compact form";
    std::vector<ExpandedMotion> listed;
    for (size_t m = 0; m < ti.motions.size(); ++m)
      listed.push_back({d.motions[size_t(ti.motions[m])], m < ti.images.size() ? ti.images[m] : -1});
    std::sort(listed.begin(), listed.end(), [](const ExpandedMotion& a, const ExpandedMotion& b) { return a.motion < b.motion; });
    expanded[size_t(ti.id)] = expanded_fo(d, ti.id);
    const std::vector<ExpandedMotion>& e = expanded[size_t(ti.id)];
    if (e.size() != listed.size())
      return where + std::to_string(e.size()) + " motions from the compact form, " + std::to_string(listed.size()) + " listed";
    for (size_t k = 0; k < listed.size(); ++k) {
      if (e[k].motion != listed[k].motion) return where + "a motion of the compact form is not listed";
      if (e[k].image != listed[k].image)
        return where + "motion " + motion_text(listed[k].motion) + " maps it onto " + std::to_string(listed[k].image) +
               ", the compact form says " + std::to_string(e[k].image);
    }
  }
  // Docking images: the listed ones are in F_o's id order, which is its order by value here
  // only when ids are; compared by motion.
  for (size_t a = 0; a < d.adjacency.size(); ++a) {
    const TileAdjacency& adj = d.adjacency[a];
    const TileInstance* tau = discrete_end(d, adj);
    const std::string where = "adjacency " + std::to_string(a) + ": ";
    if (!tau || adj.images.empty()) {
      if (adj.carrier >= 0) return where + "a carrier without docking images";
      continue;
    }
    const TileClass& k = d.classes[size_t(tau->cls)];
    if (adj.carrier < 0 || adj.carrier >= static_cast<int>(k.docking.size())) return where + "no carrier";
    const auto& table = k.docking[size_t(adj.carrier)];
    const std::vector<ExpandedMotion>& e = expanded[size_t(tau->id)];
    for (size_t m = 0; m < tau->motions.size(); ++m) {
      const RigidMotion& T = d.motions[size_t(tau->motions[m])];
      const auto it = std::lower_bound(e.begin(), e.end(), T, [](const ExpandedMotion& x, const RigidMotion& y) { return x.motion < y; });
      const int other = adj.a == tau->id ? adj.b : adj.a;
      const int compact = T.is_identity() ? other : table[size_t(it->slot)];
      if (compact != adj.images[m])
        return where + "motion " + motion_text(T) + " docks it at " + std::to_string(adj.images[m]) + ", the compact form says " +
               std::to_string(compact);
    }
  }
  return "";
}

namespace {

// The compact classes whose lists are to be made (an instance or a docking site lacks them), and
// per discrete instance the adjacencies naming a carrier of its class.
struct MissingLists {
  std::vector<char> expand;               // per class
  std::vector<std::vector<int>> docked;   // per instance
  bool any() const { return std::find(expand.begin(), expand.end(), 1) != expand.end(); }
};

MissingLists missing_lists(const Decomposition& d) {
  MissingLists out{std::vector<char>(d.classes.size(), 0), std::vector<std::vector<int>>(d.instances.size())};
  for (const TileClass& k : d.classes)
    if (k.representative >= 0)
      for (int i : k.instances)
        if (d.instances[size_t(i)].motions.empty()) out.expand[size_t(k.id)] = 1;
  for (size_t a = 0; a < d.adjacency.size(); ++a) {
    const TileAdjacency& adj = d.adjacency[a];
    if (adj.carrier < 0) continue;
    const TileInstance* tau = discrete_end(d, adj);
    if (!tau) bad("adjacency " + std::to_string(a) + " names a carrier but has not exactly one discrete instance");
    const TileClass& k = d.classes[size_t(tau->cls)];
    if (adj.carrier >= static_cast<int>(k.docking.size()))
      bad("adjacency " + std::to_string(a) + " names carrier " + std::to_string(adj.carrier) + " of class " + std::to_string(k.id) +
          " (it has " + std::to_string(k.docking.size()) + ")");
    out.docked[size_t(tau->id)].push_back(static_cast<int>(a));
    if (adj.images.empty()) out.expand[size_t(k.id)] = 1;
  }
  return out;
}

// Every motion once, as a value (rotation, translation): d.motions' first, then the products
// C_j g C_i⁻¹ of compact classes. Rotations are few (interned, their products tabled); a product
// is then R_a t_b + t_a, without GMP for signed permutations: when every rotation is one
// (axis-parallel scenes) and the translations lie on Z^3 / D with 62-bit numerators (decimal
// input), every product stays on that lattice and is found as a 128-bit vector D t (GMP only for
// the distinct ones, at the end).
class MotionProducts {
 public:
  explicit MotionProducts(const std::vector<RigidMotion>& motions) {
    for (const RigidMotion& m : motions) intern_rotation(m.R);
    if (std::all_of(rotations_.begin(), rotations_.end(), [](const Rotation& r) { return r.permutation; })) {
      std::vector<const Vec3*> points;
      for (const RigidMotion& m : motions) points.push_back(&m.t);
      lattice_ = integer_lattice(points);
    }
    for (size_t m = 0; m < motions.size(); ++m) {
      const int r = intern_rotation(motions[m].R);
      if (lattice_) {
        const auto& x = lattice_->scaled[m];
        of_motion_.push_back(intern_on_lattice(r, {{x[0], x[1], x[2]}}));
      } else {
        of_motion_.push_back(intern(r, motions[m].t));
      }
    }
  }
  size_t size() const { return lattice_ ? lattice_index_.keys().size() : values_.size(); }
  int of_motion(int m) const { return of_motion_[size_t(m)]; }  // motions[m]'s value

  // f(i, s, v) for every instance τ_i of k (a class of d, whose motions these are), in k's
  // order, and slot s = j |G| + g: v is the value of (C_j g) C_i⁻¹. C_j g and C_i⁻¹ are such
  // products themselves (i = 0, and j = 0 with g = 1: check_structure), so no other value arises.
  template <class F>
  void for_each_product(const Decomposition& d, const TileClass& k, F&& f) {
    std::vector<int> Cg;  // by slot
    for (int j : k.instances)
      for (int g : k.stabilizer) Cg.push_back(compose(of_motion(d.instances[size_t(j)].canonical), of_motion(g)));
    for (int i : k.instances) {
      const int C_inverse = inverse(of_motion(d.instances[size_t(i)].canonical));
      for (size_t s = 0; s < Cg.size(); ++s) f(i, static_cast<int>(s), compose(Cg[s], C_inverse));
    }
  }

  // The values of a b and of a⁻¹ = (R^T, -R^T t).
  int compose(int a, int b) {
    const int ra = rotation_of(a), r = times(ra, rotation_of(b));
    if (lattice_) return intern_on_lattice(r, rotate_on_lattice(ra, lattice_t(b)) + lattice_t(a));
    return intern(r, rotate(ra, values_[size_t(b)].t) + values_[size_t(a)].t);
  }
  int inverse(int a) {
    const int r = intern_rotation(rotations_[size_t(rotation_of(a))].M.inverse().R);
    if (lattice_) return intern_on_lattice(r, rotate_on_lattice(r, -lattice_t(a)));
    return intern(r, rotate(r, -values_[size_t(a)].t));
  }

  // The values as motions, the identity first, then in RigidMotion's order (by R, then t);
  // rank[v] is value v's place. Ends the interning (its index is freed first).
  std::vector<RigidMotion> ordered(std::vector<int>& rank) {
    std::vector<LatticeMotionKey> lattice_keys = lattice_index_.release_keys();
    temp_of_ = {};
    if (lattice_) values_.resize(lattice_keys.size());
    for (size_t v = 0; v < lattice_keys.size(); ++v) values_[v].rotation = lattice_keys[v].rotation;
    std::vector<int> by_value(values_.size());
    std::iota(by_value.begin(), by_value.end(), 0);
    const int identity = of_motion_.empty() ? -1 : of_motion_[0];
    std::vector<int> rotation_rank(rotations_.size());  // rotations ranked once
    {
      std::vector<int> by_R(rotations_.size());
      std::iota(by_R.begin(), by_R.end(), 0);
      std::sort(by_R.begin(), by_R.end(), [&](int a, int b) { return rotations_[size_t(a)].M.R < rotations_[size_t(b)].M.R; });
      for (size_t r = 0; r < by_R.size(); ++r) rotation_rank[size_t(by_R[r])] = static_cast<int>(r);
    }
    std::sort(by_value.begin(), by_value.end(), [&](int a, int b) {
      if ((a == identity) != (b == identity)) return a == identity;
      const Value &x = values_[size_t(a)], &y = values_[size_t(b)];
      if (x.rotation != y.rotation) return rotation_rank[size_t(x.rotation)] < rotation_rank[size_t(y.rotation)];
      if (lattice_) return lattice_keys[size_t(a)].t < lattice_keys[size_t(b)].t;  // D > 0: the order of t
      return x.t < y.t;
    });
    if (lattice_)
      for (size_t v = 0; v < values_.size(); ++v)
        for (int c = 0; c < 3; ++c) {
          values_[v].t[c] = Rational(int128_to_mpz(lattice_keys[v].t[size_t(c)]), lattice_->D);
          values_[v].t[c].canonicalize();
        }
    rank.assign(values_.size(), 0);
    for (size_t r = 0; r < by_value.size(); ++r) rank[size_t(by_value[r])] = static_cast<int>(r);
    std::vector<RigidMotion> motions(values_.size());  // sized first: mpq_class's move may throw
    for (size_t r = 0; r < by_value.size(); ++r) {
      Value& v = values_[size_t(by_value[r])];
      motions[r].R = rotations_[size_t(v.rotation)].M.R;
      motions[r].t = std::move(v.t);
    }
    return motions;
  }

 private:
  struct Rotation {
    RigidMotion M;              // the rotation (t = 0)
    std::array<int, 3> axis{};  // a signed permutation: (R v)_i = sign_i v_axis_i
    std::array<int, 3> sign{};
    bool permutation = false;
  };
  struct Value {
    int rotation;
    Vec3 t;
  };
  struct ValueHash {
    size_t operator()(const std::pair<int, Vec3>& k) const {
      RigidMotion m;  // the hash of the translation, salted by the rotation
      m.t = k.second;
      return RigidMotionHash{}(m) ^ (static_cast<size_t>(k.first) * 0x9e3779b97f4a7c15ULL);
    }
  };

  LatticeVector lattice_t(int v) const { return LatticeVector{lattice_index_.keys()[size_t(v)].t}; }
  int rotation_of(int v) const { return lattice_ ? lattice_index_.keys()[size_t(v)].rotation : values_[size_t(v)].rotation; }
  int intern_rotation(const std::array<Rational, 9>& R) {
    const auto [it, added] = rotation_id_.emplace(R, static_cast<int>(rotations_.size()));
    if (added) {
      Rotation r{RigidMotion::identity(), {}, {}, true};
      r.M.R = R;
      for (int i = 0; i < 3; ++i) {
        int nonzero = 0;
        for (int j = 0; j < 3; ++j)
          if (sgn(R[3 * i + j]) != 0) {
            ++nonzero;
            r.axis[i] = j;
            r.sign[i] = sgn(R[3 * i + j]);
            if (abs(R[3 * i + j]) != 1) r.permutation = false;
          }
        if (nonzero != 1) r.permutation = false;
      }
      rotations_.push_back(std::move(r));
    }
    return it->second;
  }
  int times(int a, int b) {  // R_a R_b, interned
    const auto it = rotation_product_.find({a, b});
    if (it != rotation_product_.end()) return it->second;
    const int id = intern_rotation((rotations_[size_t(a)].M * rotations_[size_t(b)].M).R);
    rotation_product_.emplace(std::make_pair(a, b), id);
    return id;
  }
  Vec3 rotate(int r, const Vec3& v) const {
    const Rotation& rot = rotations_[size_t(r)];
    if (!rot.permutation) return rot.M.rotate(v);
    Vec3 out;
    for (int i = 0; i < 3; ++i) out[i] = rot.sign[i] > 0 ? v[rot.axis[i]] : Rational(-v[rot.axis[i]]);
    return out;
  }
  LatticeVector rotate_on_lattice(int r, const LatticeVector& v) const {
    const Rotation& rot = rotations_[size_t(r)];
    LatticeVector out;
    for (int i = 0; i < 3; ++i) out.x[size_t(i)] = rot.sign[size_t(i)] > 0 ? v.x[size_t(rot.axis[size_t(i)])] : -v.x[size_t(rot.axis[size_t(i)])];
    return out;
  }
  int intern(int rotation, const Vec3& t) {
    const auto [it, added] = temp_of_.emplace(std::make_pair(rotation, t), static_cast<int>(values_.size()));
    if (added) values_.push_back({rotation, t});
    return it->second;
  }
  int intern_on_lattice(int rotation, const LatticeVector& t) {
    return lattice_index_.insert(LatticeMotionKey{rotation, t.x}).first;
  }

  std::vector<Rotation> rotations_;
  std::map<std::array<Rational, 9>, int> rotation_id_;
  std::map<std::pair<int, int>, int> rotation_product_;
  std::optional<IntegerLattice> lattice_;
  std::vector<Value> values_;  // off the lattice route; on it, made by ordered()
  std::unordered_map<std::pair<int, Vec3>, int, ValueHash> temp_of_;
  LatticeMotionIndex lattice_index_;  // the values on the lattice route
  std::vector<int> of_motion_;
};

}  // namespace

void expand_compact_fo(Decomposition& d, long double max_entries) {
  check_structure(d);
  const MissingLists missing = missing_lists(d);
  if (!missing.any()) return;
  const std::vector<char>& expand = missing.expand;
  // A few bytes of file stand for n |G| entries per instance: the expansion is bounded before
  // it starts (a hostile file must not make the reader run for hours).
  long double entries_total = 0;
  for (const TileClass& k : d.classes)
    if (expand[size_t(k.id)]) entries_total += static_cast<long double>(k.instances.size()) * k.instances.size() * k.stabilizer.size();
  for (size_t i = 0; i < missing.docked.size(); ++i)
    if (!missing.docked[i].empty() && expand[size_t(d.instances[i].cls)]) {
      const TileClass& k = d.classes[size_t(d.instances[i].cls)];
      entries_total += static_cast<long double>(missing.docked[i].size()) * k.instances.size() * k.stabilizer.size();
    }
  if (entries_total > max_entries)
    bad("its compact F_o expands to " + std::to_string(static_cast<long long>(entries_total)) +
        " list entries, more than the reader's limit of " + std::to_string(static_cast<long long>(max_entries)));

  struct Entry {
    int motion;  // a value of `products`, then a final id
    int image, slot;
  };
  std::vector<std::vector<Entry>> entries(d.instances.size());
  MotionProducts products(d.motions);
  for (const TileClass& k : d.classes) {
    if (!expand[size_t(k.id)]) continue;
    const size_t order = k.stabilizer.size();
    for (int i : k.instances) entries[size_t(i)].reserve(k.instances.size() * order);
    products.for_each_product(d, k, [&](int i, int s, int v) {
      entries[size_t(i)].push_back({v, k.instances[size_t(s) / order], s});
    });
  }
  std::vector<int> final_of;
  std::vector<RigidMotion> motions = products.ordered(final_of);
  auto renumbered = [&](int file_id) { return final_of[size_t(products.of_motion(file_id))]; };

  for (TileClass& k : d.classes) {
    if (k.representative < 0) continue;
    // The stabiliser sorted again in final ids; the docking tables' g follow.
    const size_t order = k.stabilizer.size();
    std::vector<int> g_rank(order);
    std::iota(g_rank.begin(), g_rank.end(), 0);
    std::sort(g_rank.begin(), g_rank.end(), [&](int a, int b) { return renumbered(k.stabilizer[size_t(a)]) < renumbered(k.stabilizer[size_t(b)]); });
    std::vector<int> new_g(order);  // file g -> final g
    for (size_t r = 0; r < order; ++r) new_g[size_t(g_rank[r])] = static_cast<int>(r);
    std::vector<int> stabilizer(order);
    for (size_t g = 0; g < order; ++g) stabilizer[size_t(new_g[g])] = renumbered(k.stabilizer[g]);
    k.stabilizer = std::move(stabilizer);
    auto new_slot = [&](int s) { return s - s % static_cast<int>(order) + new_g[size_t(s % static_cast<int>(order))]; };
    for (auto& table : k.docking) {
      std::vector<int> t(table.size());
      for (size_t s = 0; s < table.size(); ++s) t[size_t(new_slot(static_cast<int>(s)))] = table[s];
      table = std::move(t);
    }
    for (int i : k.instances)
      for (Entry& e : entries[size_t(i)]) e.slot = new_slot(e.slot);
  }
  auto sorted_lists = [&](const TileInstance& t) {  // its own lists in final ids, pairs re-sorted
    std::vector<Entry> e;
    for (size_t m = 0; m < t.motions.size(); ++m) e.push_back({renumbered(t.motions[m]), m < t.images.size() ? t.images[m] : -1, -1});
    std::sort(e.begin(), e.end(), [](const Entry& a, const Entry& b) { return a.motion < b.motion; });
    return e;
  };
  for (TileInstance& t : d.instances) {
    if (t.canonical >= 0) t.canonical = renumbered(t.canonical);
    auto& e = entries[size_t(t.id)];
    const std::string where = "instance " + std::to_string(t.id);
    if (t.kind == TileKind::Discrete && expand[size_t(t.cls)]) {
      for (Entry& x : e) x.motion = final_of[size_t(x.motion)];
      std::sort(e.begin(), e.end(), [](const Entry& a, const Entry& b) { return a.motion < b.motion; });
      for (size_t m = 1; m < e.size(); ++m)
        if (e[m].motion == e[m - 1].motion) bad(where + ": its compact form gives one motion twice");
      if (!t.motions.empty()) {
        const std::vector<Entry> listed = sorted_lists(t);
        bool same = listed.size() == e.size();
        for (size_t m = 0; same && m < e.size(); ++m) same = listed[m].motion == e[m].motion && listed[m].image == e[m].image;
        if (!same) bad(where + ": its transforms and images differ from its compact form");
      }
    } else {
      e = sorted_lists(t);
    }
    t.motions.clear();
    t.images.clear();
    for (const Entry& x : e) {
      t.motions.push_back(x.motion);
      t.images.push_back(x.image);
    }
  }
  d.motions = std::move(motions);
  // Docking images from the tables (the identity docks at the other end).
  for (const TileInstance& t : d.instances) {
    if (missing.docked[size_t(t.id)].empty() || !expand[size_t(t.cls)]) continue;
    const auto& e = entries[size_t(t.id)];
    for (int a : missing.docked[size_t(t.id)]) {
      TileAdjacency& adj = d.adjacency[size_t(a)];
      const auto& table = d.classes[size_t(t.cls)].docking[size_t(adj.carrier)];
      std::vector<int> images;
      for (const Entry& x : e) images.push_back(x.motion == 0 ? (adj.a == t.id ? adj.b : adj.a) : table[size_t(x.slot)]);
      if (!adj.images.empty() && adj.images != images)
        bad("adjacency " + std::to_string(a) + ": its docking images differ from its carrier's");
      adj.images = std::move(images);
    }
  }
}


long long count_copied_fo_motions(const Decomposition& R, const std::vector<std::vector<RigidMotion>>& moves,
                                  const std::vector<int>& part_of) {
  // R's motions from an instance on part b onto one on part a, once per (a, b).
  std::map<std::pair<int, int>, std::vector<int>> landing;
  for (const TileInstance& t : R.instances) {
    if (t.kind != TileKind::Discrete) continue;
    if (t.images.size() != t.motions.size()) bad("instance " + std::to_string(t.id) + " has no images");
    for (size_t k = 0; k < t.motions.size(); ++k) {
      const int a = t.images[k];
      if (a < 0) bad("instance " + std::to_string(t.id) + " has an unknown image");
      landing[{part_of[size_t(a)], part_of[size_t(t.id)]}].push_back(t.motions[k]);
    }
  }
  std::vector<RigidMotion> motions = R.motions;
  std::vector<size_t> first_move;
  for (const auto& U : moves) {
    first_move.push_back(motions.size());
    motions.insert(motions.end(), U.begin(), U.end());
  }
  MotionProducts products(motions);
  std::vector<std::vector<int>> inverse(moves.size());
  for (size_t p = 0; p < moves.size(); ++p)
    for (size_t c = 0; c < moves[p].size(); ++c) inverse[p].push_back(products.inverse(products.of_motion(static_cast<int>(first_move[p] + c))));
  for (auto& [parts, ms] : landing) {
    std::sort(ms.begin(), ms.end());
    ms.erase(std::unique(ms.begin(), ms.end()), ms.end());
    const auto [a, b] = parts;
    for (size_t c = 0; c < moves[size_t(a)].size(); ++c) {
      const int U = products.of_motion(static_cast<int>(first_move[size_t(a)] + c));
      for (int m : ms) {
        const int UM = products.compose(U, products.of_motion(m));
        for (int V_inverse : inverse[size_t(b)]) products.compose(UM, V_inverse);
      }
    }
  }
  return static_cast<long long>(products.size());
}

void keep_named_motions(Decomposition& d) {
  std::vector<char> named(d.motions.size(), 0);
  if (!d.motions.empty()) named[0] = 1;
  for (const TileInstance& t : d.instances) {
    for (int m : t.motions) named[size_t(m)] = 1;
    if (t.canonical >= 0) named[size_t(t.canonical)] = 1;
  }
  for (const TileClass& k : d.classes)
    for (int m : k.stabilizer) named[size_t(m)] = 1;
  std::vector<int> kept;  // old ids, the identity first, then by value (as the engine numbers)
  for (size_t m = 0; m < d.motions.size(); ++m)
    if (named[m]) kept.push_back(static_cast<int>(m));
  auto before = [&](int a, int b) { return a != b && (a == 0 || (b != 0 && d.motions[size_t(a)] < d.motions[size_t(b)])); };
  if (!std::is_sorted(kept.begin(), kept.end(), before)) std::sort(kept.begin(), kept.end(), before);
  std::vector<int> renumber(d.motions.size(), -1);
  for (size_t r = 0; r < kept.size(); ++r) renumber[size_t(kept[r])] = static_cast<int>(r);
  std::vector<RigidMotion> motions(kept.size());  // sized first: mpq_class's move may throw
  for (size_t r = 0; r < kept.size(); ++r) motions[r] = std::move(d.motions[size_t(kept[r])]);
  // Lists and stabilisers come sorted by value (the engine's, and a copy's canonical motions added
  // to them), so the map keeps them sorted and the docking slots in place: checked.
  auto renumbered_sorted = [&](std::vector<int>& ids, const char* what) {
    for (int& m : ids) m = renumber[size_t(m)];
    if (!std::is_sorted(ids.begin(), ids.end())) throw std::logic_error(std::string("keep_named_motions: a ") + what + " not in motion order");
  };
  for (TileInstance& t : d.instances) {
    renumbered_sorted(t.motions, "list");
    if (t.canonical >= 0) t.canonical = renumber[size_t(t.canonical)];
  }
  for (TileClass& k : d.classes) renumbered_sorted(k.stabilizer, "stabilizer");
  d.motions = std::move(motions);
}

void keep_compact_form_only(Decomposition& d) {
  check_structure(d);
  for (TileInstance& t : d.instances)
    if (t.canonical >= 0) {
      std::vector<int>().swap(t.motions);
      std::vector<int>().swap(t.images);
    }
  for (TileAdjacency& a : d.adjacency)
    if (a.carrier >= 0) std::vector<int>().swap(a.images);
  keep_named_motions(d);
  d.options.fo_lists = false;
}

void require_fo_lists(const Decomposition& d, const std::string& what) {
  if (!d.options.fo_lists)
    throw InputError(what + " needs every F_o listed, and the decomposition holds the compact form only (expand_fo_lists)");
}

}  // namespace microtiles
