// Partial-symmetry queries, permutation groups and assembly rules (paper Sec. 3, Sec. 6).
//
// Why the tile-swap group of a discrete class is the wreath product G_τ ≀ S_n
// ---------------------------------------------------------------------------
// Let the class have instances τ_0 .. τ_{n-1} (τ = τ_0) and let G = G_τ be the motions of F_o(τ)
// that map τ onto itself. F_o is constant on a tile, and r-symmetry makes the partial maps a
// groupoid: T ∈ F_o(x) gives T⁻¹ ∈ F_o(Tx), and T ∈ F_o(x), U ∈ F_o(Tx) give UT ∈ F_o(x). Fix for
// each j one g_j ∈ F_o(τ_0) with g_j(τ_0) = τ_j (a class is exactly such an orbit). Then the motions
// of F_o(τ_i) that map τ_i onto τ_j are exactly g_j h g_i⁻¹, h ∈ G (if f is one, g_j⁻¹ f g_i maps τ_0
// onto itself and lies in F_o(τ_0)). Orbit-stabiliser for the groupoid: |F_o(τ)| = n |G|.
//
// A tile swap (paper: restrict {f, f⁻¹} to the tile τ_i with f ∈ F_o(τ_i)) is the piecewise
// isometry of the class's union that applies f on τ_i, f⁻¹ on τ_j = f(τ_i) and the identity on
// every other tile. Write every piecewise isometry that maps each tile onto a tile by a motion of
// its F_o as (π, h_0..h_{n-1}): tile i goes to tile π(i) by g_{π(i)} h_i g_i⁻¹. These compose as
// the wreath product G ≀ S_n (order |G|^n · n!), and every swap is one of them, so the generated
// group W is a subgroup. Conversely:
//  * f with f(τ_i) = τ_i (f ∈ G_{τ_i} = g_i G g_i⁻¹; its {f, f⁻¹} restricted to τ_i is the
//    self-map f|τ_i) is (id; h at i, 1 elsewhere): the base group G^n is in W — each tile's
//    self-symmetries act independently, because the swap touches no other tile;
//  * f = g_j g_i⁻¹ (i ≠ j) is the transposition (i j) with labels 1, 1; transpositions generate S_n.
// Base group and a complement S_n generate the whole semidirect product: W = G ≀ S_n.
// (If one admitted only swaps of two distinct tiles, every generator (i j; h at i, h⁻¹ at j) has
// trivial label product in the abelianisation G^ab, so W would be the index-|G^ab| subgroup of
// G ≀ S_n with that property; the self-maps are what make it the full wreath product.)
// Generators reported: the transposition (τ_0 τ_1) (a motion f of F_o(τ_0) onto τ_1 on τ_0, f⁻¹ on
// τ_1), the n-cycle τ_0 -> τ_1 -> ... -> τ_{n-1} -> τ_0 (a motion of F_o(τ_i) onto τ_{i+1} on each
// tile) and generators of G acting on τ_0 alone. They generate G ≀ S_n: conjugating "G at tile 0"
// by a power of the cycle gives "G at tile k" for every k (conjugation by a labelled permutation
// maps the base factor at 0 onto the whole factor at π(0)), so G^n ⊆ W; modulo G^n the
// transposition and the n-cycle are (0 1) and (0 1 ... n-1), which generate S_n.
// Different classes act on disjoint tiles, so the permutation group of S is the direct product of
// the per-class groups.
#include "microtiles/queries.hpp"

#include "io/compact_fo.hpp"

#include <gmpxx.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string_view>
#include <functional>
#include <tuple>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "microtiles/scene.hpp"

namespace microtiles {

namespace {

// The image of `inst` under motion index m, -1 if m is not in its F_o or the image is unknown.
int image_of(const TileInstance& inst, int m) {
  auto it = std::lower_bound(inst.motions.begin(), inst.motions.end(), m);
  if (it == inst.motions.end() || *it != m) return -1;
  const size_t k = static_cast<size_t>(it - inst.motions.begin());
  return k < inst.images.size() ? inst.images[k] : -1;
}

// The first motion of F_o(from) that maps `from` onto `to`, -1 if none is recorded.
int motion_onto(const TileInstance& from, int to) {
  for (size_t k = 0; k < from.motions.size() && k < from.images.size(); ++k)
    if (from.images[k] == to) return from.motions[k];
  return -1;
}

const TileInstance& checked_discrete(const Decomposition& d, int id) {
  if (id < 0 || id >= static_cast<int>(d.instances.size()))
    throw InputError("unknown instance id " + std::to_string(id) + " (the decomposition has " +
                     std::to_string(d.instances.size()) + " instances, ids 0.." +
                     std::to_string(static_cast<long>(d.instances.size()) - 1) + ")");
  const TileInstance& t = d.instances[id];
  if (t.kind != TileKind::Discrete)
    throw InputError("instance " + std::to_string(id) + " is " + to_string(t.kind) +
                     ": its F_o is infinite (a continuous family of motions), only discrete instances can be queried");
  return t;
}

}  // namespace

QueryResult partial_symmetries(const Decomposition& d, const std::vector<int>& instances) {
  require_fo_lists(d, "partial_symmetries");
  if (instances.empty()) throw InputError("no instances given");
  QueryResult q;
  q.instances = instances;
  std::vector<int> common;
  for (size_t j = 0; j < instances.size(); ++j) {
    const TileInstance& t = checked_discrete(d, instances[j]);
    if (j == 0) {
      common = t.motions;
    } else {
      std::vector<int> next;
      std::set_intersection(common.begin(), common.end(), t.motions.begin(), t.motions.end(),
                            std::back_inserter(next));
      common.swap(next);
    }
  }
  q.motions = common;
  for (int m : q.motions) {
    std::vector<int> row;
    for (int id : instances) row.push_back(image_of(d.instances[id], m));
    q.images.push_back(std::move(row));
  }
  return q;
}

std::vector<int> class_motions(const Decomposition& d, int cls) {
  require_fo_lists(d, "class_motions");
  if (cls < 0 || cls >= static_cast<int>(d.classes.size()))
    throw InputError("unknown class id " + std::to_string(cls) + " (the decomposition has " +
                     std::to_string(d.classes.size()) + " classes)");
  std::set<int> all;
  for (int i : d.classes[cls].instances)
    if (d.instances[i].kind == TileKind::Discrete) all.insert(d.instances[i].motions.begin(), d.instances[i].motions.end());
  return {all.begin(), all.end()};
}

namespace {

// Motions of a decomposition by value (keys point into d.motions: no copies), with inverses looked
// up once.
class MotionLookup {
 public:
  explicit MotionLookup(const Decomposition& d) : d_(d), inverses_(d.motions.size(), -2) {
    index_.reserve(d.motions.size());
    for (int i = 0; i < static_cast<int>(d.motions.size()); ++i) index_.emplace(&d.motions[i], i);
  }
  int index_of(const RigidMotion& m) const {
    auto it = index_.find(&m);
    return it == index_.end() ? -1 : it->second;
  }
  int inverse_of(int m) {
    if (inverses_[m] == -2) {  // -2: not yet known
      inverses_[m] = index_of(d_.motions[m].inverse());
      // (m is the inverse's inverse as the index names it unless d.motions repeats a motion)
      if (inverses_[m] >= 0 && index_of(d_.motions[m]) == m) inverses_[inverses_[m]] = m;
    }
    return inverses_[m];
  }

 private:
  struct ByValue {
    size_t operator()(const RigidMotion* m) const { return RigidMotionHash()(*m); }
    bool operator()(const RigidMotion* a, const RigidMotion* b) const { return *a == *b; }
  };
  const Decomposition& d_;
  std::unordered_map<const RigidMotion*, int, ByValue, ByValue> index_;
  std::vector<int> inverses_;
};

void fail(ClassGroup& g, const std::string& why) {
  if (g.consistent) g.inconsistency = why;
  g.consistent = false;
}

// Consistency of the recorded images with the groupoid structure (see the top comment).
void check_images(const Decomposition& d, const TileClass& c, MotionLookup& motions, ClassGroup& g) {
  const TileInstance& tau = d.instances[g.representative];
  auto inverse_of = [&](int m) { return motions.inverse_of(m); };
  if (g.unknown_images > 0) fail(g, std::to_string(g.unknown_images) + " images of F_o(τ) are unknown");
  {
    std::map<int, int> hits;
    for (size_t k = 0; k < tau.motions.size() && k < tau.images.size(); ++k)
      if (tau.images[k] >= 0) ++hits[tau.images[k]];
    for (const auto& [to, count] : hits)
      if (d.instances[to].cls != c.id)
        fail(g, "F_o(" + std::to_string(tau.id) + ") maps it onto instance " + std::to_string(to) + " of another class");
    for (int i : c.instances)
      if (hits[i] != static_cast<int>(g.self_motions.size()))
        fail(g, "F_o(" + std::to_string(tau.id) + ") maps it onto instance " + std::to_string(i) + " " +
             std::to_string(hits[i]) + " times, not |G_tau| = " + std::to_string(g.self_motions.size()));
  }
  for (int i : c.instances) {
    const TileInstance& t = d.instances[i];
    int self = 0;
    for (size_t k = 0; k < t.motions.size() && k < t.images.size(); ++k) {
      const int to = t.images[k];
      if (to == i) ++self;
      if (to < 0) continue;
      const int inv = inverse_of(t.motions[k]);
      if (inv < 0 || image_of(d.instances[to], inv) != i)
        fail(g, "motion " + std::to_string(t.motions[k]) + " maps instance " + std::to_string(i) + " onto " +
             std::to_string(to) + " but its inverse does not map " + std::to_string(to) + " back");
    }
    if (self != static_cast<int>(g.self_motions.size()))
      fail(g, "instance " + std::to_string(i) + " has " + std::to_string(self) + " self-motions, instance " +
           std::to_string(tau.id) + " has " + std::to_string(g.self_motions.size()));
  }
}

// A small generating set of G_τ: greedily add elements not yet in the generated subgroup.
// Products stay inside the recorded G_τ (a finite group when the images are consistent; if
// they are not, a product may fall outside it, and the closure of arbitrary motions can be
// infinite, e.g. rotations about parallel axes generate translations): products outside it
// are reported and not followed.
void find_self_generators(const Decomposition& d, ClassGroup& g) {
  std::set<RigidMotion> self_set;
  for (int m : g.self_motions) self_set.insert(d.motions[m]);
  std::set<RigidMotion> sub{RigidMotion::identity()};
  for (int m : g.self_motions) {
    const RigidMotion& e = d.motions[m];
    if (sub.count(e)) continue;
    g.self_generators.push_back(m);
    std::vector<RigidMotion> frontier(sub.begin(), sub.end());
    while (!frontier.empty()) {  // close under multiplication by the generators
      std::vector<RigidMotion> next;
      for (const RigidMotion& x : frontier)
        for (int gm : g.self_generators) {
          RigidMotion y = d.motions[gm] * x;
          if (!self_set.count(y)) {
            fail(g, "G_tau is not closed under composition");
            continue;
          }
          if (sub.insert(y).second) next.push_back(y);
        }
      frontier.swap(next);
    }
  }
}

// Generators of G_τ ≀ S_n as permutations of the instances with one motion per instance: the
// transposition (τ_0 τ_1), the cycle (τ_0 … τ_{n-1}) and the self-motions of τ_0.
void find_generators(const Decomposition& d, MotionLookup& motions, ClassGroup& g) {
  const TileInstance& tau = d.instances[g.representative];
  auto inverse_of = [&](int m) { return motions.inverse_of(m); };
  auto index_of = [&](const RigidMotion& m) { return motions.index_of(m); };
  const int n = g.n;
  auto identity_perm = [&] {
    std::vector<int> p = g.instances;
    return p;
  };
  // The motion of F_o(τ_i) onto τ_j: recorded directly, else composed through τ_0 (g_j g_i⁻¹).
  auto transport = [&](int i, int j) {
    const TileInstance& from = d.instances[g.instances[i]];
    int m = motion_onto(from, g.instances[j]);
    if (m >= 0) return m;
    const int gi = motion_onto(tau, g.instances[i]), gj = motion_onto(tau, g.instances[j]);
    if (gi < 0 || gj < 0) return -1;
    m = index_of(d.motions[gj] * d.motions[gi].inverse());
    if (m >= 0 && !std::binary_search(from.motions.begin(), from.motions.end(), m)) m = -1;
    return m;
  };
  if (n >= 2) {
    // Transposition (τ_0 τ_1): f on τ_0, f⁻¹ on τ_1.
    std::vector<int> perm = identity_perm(), mot(n, 0);
    std::swap(perm[0], perm[1]);
    mot[0] = transport(0, 1);
    mot[1] = mot[0] >= 0 ? inverse_of(mot[0]) : transport(1, 0);
    g.generators.push_back(perm);
    g.generator_motions.push_back(mot);
    g.generator_kinds.push_back("transposition");
  }
  if (n >= 3) {
    std::vector<int> perm(n), mot(n);
    for (int i = 0; i < n; ++i) {
      perm[i] = g.instances[(i + 1) % n];
      mot[i] = transport(i, (i + 1) % n);
    }
    g.generators.push_back(perm);
    g.generator_motions.push_back(mot);
    g.generator_kinds.push_back("cycle");
  }
  for (int m : g.self_generators) {
    std::vector<int> mot(n, 0);
    mot[0] = m;
    g.generators.push_back(identity_perm());
    g.generator_motions.push_back(mot);
    g.generator_kinds.push_back("self");
  }
}

}  // namespace

std::vector<ClassGroup> permutation_groups(const Decomposition& d) {
  MotionLookup motions(d);
  std::vector<ClassGroup> out;
  for (const TileClass& c : d.classes) {
    if (c.kind != TileKind::Discrete || c.instances.empty()) continue;
    ClassGroup g;
    g.cls = c.id;
    g.instances = c.instances;
    g.n = static_cast<int>(c.instances.size());
    g.representative = c.instances[0];
    const TileInstance& tau = d.instances[g.representative];
    // The compact form only (Options::fo_lists off): G_τ is the stabiliser, the images are
    // consistent by construction; the tile-swap generators need motions not held.
    const bool compact_only = tau.motions.empty() && c.representative >= 0;
    if (compact_only) g.self_motions = c.stabilizer;
    for (size_t k = 0; k < tau.motions.size(); ++k) {
      const int img = k < tau.images.size() ? tau.images[k] : -1;
      if (img == tau.id) g.self_motions.push_back(tau.motions[k]);
      if (img < 0) ++g.unknown_images;
    }
    if (!compact_only) check_images(d, c, motions, g);
    find_self_generators(d, g);
    // |G_τ|^n · n!
    mpz_class order = 1, base = static_cast<unsigned long>(g.self_motions.size());
    for (int i = 0; i < g.n; ++i) order *= base;
    for (int i = 2; i <= g.n; ++i) order *= i;
    g.order = order.get_str();
    if (!compact_only) find_generators(d, motions, g);
    out.push_back(std::move(g));
  }
  return out;
}

// Assembly rules. Occurrences (τ1, τ2) and (τ1', τ2') (adjacent instances, classes c1 < c2) are
// one rule when a motion identifies them:
//  * both discrete: T ∈ F_o(τ1) ∩ F_o(τ2) with T(τ1) = τ1' and T(τ2) = τ2' (the issue's
//    definition, read off the recorded F_o and images);
//  * one discrete τ, one slippable σ: T ∈ F_o(τ) with T(τ) = τ' that maps the docking site (an
//    interior point p of the shared border) onto the border of τ' with σ' (the engine's docking
//    images: σ' is the tile across T(p)), and σ' in σ's class. T is an r-symmetry on the closure
//    of τ, so it carries the border and τ's side of it; F_o(σ) is a continuous family that is not
//    enumerated, and T need not map the component σ onto σ' (a short and a long edge strip of a
//    box are one class), so only the slippable side's class is required to agree;
//  * both slippable: no motions are enumerated; the rule is the class pair.
// The relation is closed under composition and inverses of such motions in exact arithmetic;
// union-find over the occurrences gives the rules.
AssemblyRules assembly_rules(const Decomposition& d) {
  require_fo_lists(d, "assembly_rules");
  if (!d.adjacency_known)
    throw InputError("the decomposition has no \"adjacency\" (written by an older microtiles): run 'microtiles decompose' again");
  AssemblyRules out;
  const int ne = static_cast<int>(d.adjacency.size());
  std::map<std::pair<int, int>, int> index;
  for (int e = 0; e < ne; ++e) index[{d.adjacency[e].a, d.adjacency[e].b}] = e;
  auto find_occurrence = [&](int x, int y) {
    if (x < 0 || y < 0 || x == y) return -1;
    auto it = index.find({std::min(x, y), std::max(x, y)});
    return it == index.end() ? -1 : it->second;
  };
  std::vector<int> parent(ne);
  for (int e = 0; e < ne; ++e) parent[e] = e;
  std::function<int(int)> root = [&](int e) { return parent[e] == e ? e : parent[e] = root(parent[e]); };
  auto unite = [&](int x, int y) {
    x = root(x);
    y = root(y);
    if (x != y) parent[std::max(x, y)] = std::min(x, y);
  };

  std::map<int, std::set<int>> borders;  // slippable class -> bordering classes
  std::map<int, int> self;               // slippable class -> same-class occurrences
  for (int e = 0; e < ne; ++e) {
    const TileAdjacency& adj = d.adjacency[e];
    const TileInstance &A = d.instances[adj.a], &B = d.instances[adj.b];
    for (const auto& [x, y] : {std::make_pair(&A, &B), std::make_pair(&B, &A)})
      if (x->kind != TileKind::Discrete) {
        if (x->cls == y->cls) continue;
        borders[x->cls].insert(y->cls);
      }
    if (A.cls == B.cls) {
      if (A.kind == TileKind::Discrete) ++out.same_class_discrete;
      else ++self[A.cls];
      continue;
    }
    const bool da = A.kind == TileKind::Discrete, db = B.kind == TileKind::Discrete;
    if (da && db) {
      for (size_t k = 0; k < A.motions.size(); ++k) {
        const int m = A.motions[k];
        if (m == 0) continue;
        const int ib = image_of(B, m);
        if (!std::binary_search(B.motions.begin(), B.motions.end(), m)) continue;
        const int ia = k < A.images.size() ? A.images[k] : -1;
        const int f = find_occurrence(ia, ib);
        if (f < 0) ++out.unmatched;
        else unite(e, f);
      }
    } else if (da || db) {
      const TileInstance& tau = da ? A : B;
      const TileInstance& sigma = da ? B : A;
      for (size_t k = 0; k < tau.motions.size() && k < adj.images.size(); ++k) {
        if (tau.motions[k] == 0) continue;
        const int it = k < tau.images.size() ? tau.images[k] : -1, is = adj.images[k];
        if (it < 0 || is < 0) {
          ++out.unmatched;
          continue;
        }
        if (d.instances[is].cls != sigma.cls) continue;  // T carries the border to another class's tile
        const int f = find_occurrence(it, is);
        if (f < 0) ++out.unmatched;
        else unite(e, f);
      }
    }
  }
  // Both slippable: one rule per class pair.
  std::map<std::pair<int, int>, int> slip_rep;
  for (int e = 0; e < ne; ++e) {
    const TileAdjacency& adj = d.adjacency[e];
    const TileInstance &A = d.instances[adj.a], &B = d.instances[adj.b];
    if (A.cls == B.cls || A.kind == TileKind::Discrete || B.kind == TileKind::Discrete) continue;
    auto key = std::make_pair(std::min(A.cls, B.cls), std::max(A.cls, B.cls));
    auto ins = slip_rep.emplace(key, e);
    if (!ins.second) unite(e, ins.first->second);
  }

  std::map<int, AssemblyRule> by_root;
  for (int e = 0; e < ne; ++e) {
    const TileAdjacency& adj = d.adjacency[e];
    const TileInstance &A = d.instances[adj.a], &B = d.instances[adj.b];
    if (A.cls == B.cls) continue;
    AssemblyRule& r = by_root[root(e)];
    if (r.occurrences.empty()) {
      const bool a_first = A.cls < B.cls;
      r.class_a = a_first ? A.cls : B.cls;
      r.class_b = a_first ? B.cls : A.cls;
      r.kind_a = a_first ? A.kind : B.kind;
      r.kind_b = a_first ? B.kind : A.kind;
      r.up_to_motions = A.kind == TileKind::Discrete || B.kind == TileKind::Discrete;
    }
    r.occurrences.push_back(e);
  }
  for (auto& [rt, r] : by_root) {
    r.representative = r.occurrences.front();
    out.rules.push_back(std::move(r));
  }
  std::sort(out.rules.begin(), out.rules.end(), [](const AssemblyRule& x, const AssemblyRule& y) {
    return std::make_tuple(x.class_a, x.class_b, x.representative) < std::make_tuple(y.class_a, y.class_b, y.representative);
  });
  for (const TileClass& c : d.classes) {
    if (c.kind == TileKind::Discrete) continue;
    SlippableBorders sb;
    sb.cls = c.id;
    sb.kind = c.kind;
    if (auto it = borders.find(c.id); it != borders.end()) sb.bordering_classes.assign(it->second.begin(), it->second.end());
    if (auto it = self.find(c.id); it != self.end()) {
      sb.borders_itself = true;
      sb.self_occurrences = it->second;
    }
    out.slippable.push_back(std::move(sb));
  }
  return out;
}

std::vector<int> parse_id_list(const std::string& text) {
  std::vector<int> ids;
  std::string item;
  std::istringstream is(text);
  while (std::getline(is, item, ',')) {
    size_t a = item.find_first_not_of(" \t"), b = item.find_last_not_of(" \t");
    if (a == std::string::npos) throw InputError("empty entry in id list \"" + text + "\"");
    item = item.substr(a, b - a + 1);
    if (item.size() > 9 || item.find_first_not_of("0123456789") != std::string::npos)
      throw InputError("not an instance id: \"" + item + "\" (expected comma-separated integers like 3,5,9)");
    ids.push_back(std::stoi(item));
  }
  if (ids.empty() || (!text.empty() && text.back() == ','))
    throw InputError("bad id list \"" + text + "\" (expected comma-separated integers like 3,5,9)");
  return ids;
}

}  // namespace microtiles
