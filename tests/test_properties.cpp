// Properties every decomposition must have (SPEC §1), in each of the four conventions (default,
// --oriented, --reflections, both): on the box (three triangulations, two radii), the rotated box,
// and every bundled scene small enough for the checked build.
//
//  1. The instances tessellate |S| up to measure zero: sum of areas = surface area (exact triangle
//     areas |cross|/2, compared with 1e-9 relative; curved borders are shared by two tiles, so
//     their polyline errors cancel to rounding in the sum).
//  2. motions[0] = identity; every motion exactly orthogonal, det +1 unless --reflections;
//     identity in every discrete F_o; slippable instances carry no F_o.
//  3. Group-like structure of F_o (see scenes.hpp check_fo_algebra): for T, U in F_o(tau),
//     U T^-1 is in the motion set, and some instance of tau's class has F_o = F_o(tau) T^-1
//     (in particular T^-1 is a motion and is in that instance's F_o).
//  4. Classes are orbits: instances of one discrete class are congruent (same area, same
//     |F_o|, F_o translates of each other); kinds agree between instances and their classes;
//     every instance in exactly one class; the recorded motion images form a groupoid
//     (permutation_groups' consistency) and every image was found (complete, when no alignment
//     is irrational). (Slippable classes gather non-congruent instances -- edges of different
//     lengths -- so the same-area rule is for discrete classes only.)
//     In compact form (io/compact_fo.hpp: representative τ_0, stabiliser G, canonical C_i, docking
//     tables) every F_o(τ_i) is exactly ⋃_j C_j G C_i⁻¹, C_j g C_i⁻¹ mapping τ_i onto τ_j, and
//     every docking image is its carrier's: microtiles/2 loses nothing, and decomposition.json
//     read back gives the same motion ids, lists and images with and without --fo-lists.
//  5. threads = 1 and threads = 2 give the same decomposition.json except for the timings.
//  6. Two routes to every window erosion: deciding empty windows from their generators
//     (Routes::generator_covering) gives the same decomposition.json as building every one with
//     conics, on scenes where the shortcut decides some windows.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "microtiles/decompose.hpp"
#include "pipeline/routes.hpp"
#include "microtiles/export.hpp"
#include "microtiles/queries.hpp"
#include "io/compact_fo.hpp"
#include "fuzz/entry_points.hpp"  // read_decomposition_text
#include "scenes.hpp"

using namespace scenes;
using microtiles::decompose;
using microtiles::Routes;
using microtiles::TileAdjacency;
using microtiles::TileClass;
using microtiles::TilePiece;

namespace {

struct Case {
  std::string name;
  Scene scene;
  Options opt;
  double class_area_tol;  // kExactTol for polygonal tiles, kArcTol when tiles have arc borders
};

// The four conventions of SPEC §1.
struct Convention {
  const char* name;
  bool oriented, reflections;
};
constexpr Convention kConventions[] = {
    {"default", false, false}, {"oriented", true, false}, {"reflections", false, true}, {"oriented reflections", true, true}};

Options in_convention(Options o, const Convention& c) {
  o.oriented = c.oriented;
  o.reflections = c.reflections;
  return o;
}

std::vector<Case> cases() {
  std::vector<Case> c;
  c.push_back({"box 2x3x5", to_scene(box_mesh(2, 3, 5)), options("1/4"), kExactTol});
  c.push_back({"box 2x3x5 fan", to_scene(box_mesh(2, 3, 5, QuadSplit::Fan)), options("1/4"), kExactTol});
  c.push_back({"box 2x3x5 rotated 3-4-5",
               to_scene(transformed(box_mesh(2, 3, 5, QuadSplit::Flipped), rot_z_345(Vec3(Q(1, 3), 0, Q(-1, 2))))),
               options("1/4"), kExactTol});
  c.push_back({"box 2x3x5 r = 0.3", to_scene(box_mesh(2, 3, 5)), options("0.3"), kExactTol});
  // Bundled scenes (data/generate.py); the larger ones are in bench/verify.sh.
  for (const char* name : {"l_prism", "wedge", "exemplar", "keep", "staircase", "spiral_staircase", "sculptures",
                           "cascade1", "cascade2", "cascade3", "seven_boxes", "mirror_pair", "castle_wing",
                           "courthouse", "spaceship"})
    c.push_back({name, Scene::load(data_path(std::string(name) + ".off")), options("1/4"), kArcTol});
  return c;
}

void check_properties(const Case& c) {
  const Decomposition d = decompose(c.scene, c.opt);
  INFO(c.name);
  // 1.
  CHECK(total_area(d) == Approx(surface_area(c.scene)).epsilon(1e-9));
  for (const auto& i : d.instances) CHECK(i.area > 0);
  // 2.
  REQUIRE(!d.motions.empty());
  CHECK(d.motions[0].is_identity());
  for (const RigidMotion& T : d.motions) {
    CHECK(T.is_orthogonal());
    if (c.opt.reflections)
      CHECK((T.det() == 1 || T.det() == -1));
    else
      CHECK(T.det() == 1);
  }
  for (const auto& i : d.instances) {
    if (i.kind != TileKind::Discrete) {
      CHECK(i.motions.empty());
      continue;
    }
    REQUIRE(!i.motions.empty());
    CHECK(std::is_sorted(i.motions.begin(), i.motions.end()));
    CHECK(std::adjacent_find(i.motions.begin(), i.motions.end()) == i.motions.end());
    CHECK(i.motions.front() == 0);
    for (int m : i.motions) {
      CHECK(m >= 0);
      CHECK(m < static_cast<int>(d.motions.size()));
    }
  }
  // 3.
  CHECK(check_fo_algebra(d) == "");
  // 4.
  CHECK(check_discrete_classes(d, c.class_area_tol) == "");
  std::vector<int> seen(d.instances.size(), 0);
  for (std::size_t k = 0; k < d.classes.size(); ++k) {
    const auto& cl = d.classes[k];
    CHECK(cl.id == static_cast<int>(k));
    CHECK(!cl.instances.empty());
    for (int i : cl.instances) {
      REQUIRE(i >= 0);
      REQUIRE(i < static_cast<int>(d.instances.size()));
      ++seen[i];
      CHECK(d.instances[i].cls == cl.id);
      CHECK(d.instances[i].kind == cl.kind);
    }
  }
  for (std::size_t i = 0; i < seen.size(); ++i) {
    CHECK(d.instances[i].id == static_cast<int>(i));
    CHECK(seen[i] == 1);
  }
  for (const auto& g : microtiles::permutation_groups(d)) {
    INFO("class " << g.cls << ": " << g.inconsistency);
    CHECK(g.consistent);
    CHECK(g.unknown_images == 0);
  }
  // 4'. F_o in compact form (microtiles/2): every discrete class of the exact engine has one, and
  // F_o(τ_i) = ⋃_j C_j G C_i⁻¹ gives every list, image and docking image.
  for (const auto& cl : d.classes) CHECK((cl.representative >= 0) == (cl.kind == TileKind::Discrete));
  CHECK(microtiles::check_compact_fo(d) == "");
  // ... and the check sees a wrong image (two images of an instance swapped), a lost motion and
  // a wrong docking table entry.
  for (const auto& i : d.instances) {
    const auto k = std::adjacent_find(i.images.begin(), i.images.end(), std::not_equal_to<int>());
    if (i.kind != TileKind::Discrete || k == i.images.end()) continue;
    Decomposition swapped = d;
    auto& images = swapped.instances[size_t(i.id)].images;
    std::iter_swap(images.begin() + (k - i.images.begin()), images.begin() + (k - i.images.begin()) + 1);
    CHECK(microtiles::check_compact_fo(swapped) != "");
    Decomposition lost = d;
    lost.instances[size_t(i.id)].motions.pop_back();
    lost.instances[size_t(i.id)].images.pop_back();
    CHECK(microtiles::check_compact_fo(lost) != "");
    break;
  }
  for (const auto& a : d.adjacency) {
    if (a.carrier < 0) continue;
    const TileInstance& tau = d.instances[size_t(d.instances[size_t(a.a)].kind == TileKind::Discrete ? a.a : a.b)];
    const size_t m = tau.motions.size() > 1 ? 1 : 0;  // motions[0] is the identity: it docks by definition
    if (m == 0) continue;
    Decomposition wrong = d;
    const auto& e = microtiles::expanded_fo(d, tau.id);
    const auto it = std::find_if(e.begin(), e.end(), [&](const auto& x) { return x.motion == d.motions[size_t(tau.motions[m])]; });
    REQUIRE(it != e.end());
    int& entry = wrong.classes[size_t(tau.cls)].docking[size_t(a.carrier)][size_t(it->slot)];
    entry = entry == -1 ? tau.id : -1;
    CHECK(microtiles::check_compact_fo(wrong) != "");
    break;
  }
  // 4''. decomposition.json read back gives the same lists, ids and docking images from the
  // compact form (the default) and from the lists (--fo-lists).
  for (const bool lists : {false, true}) {
    INFO((lists ? "--fo-lists" : "compact"));
    std::ostringstream os;
    microtiles::write_json(d, os, microtiles::WriteOptions{lists});
    const Decomposition back = microtiles::read_decomposition_text(os.str(), "decomposition.json");
    CHECK(back.motions == d.motions);
    REQUIRE(back.instances.size() == d.instances.size());
    for (size_t i = 0; i < d.instances.size(); ++i) {
      CHECK(back.instances[i].motions == d.instances[i].motions);
      CHECK(back.instances[i].images == d.instances[i].images);
      CHECK(back.instances[i].canonical == d.instances[i].canonical);
    }
    REQUIRE(back.adjacency.size() == d.adjacency.size());
    for (size_t a = 0; a < d.adjacency.size(); ++a) CHECK(back.adjacency[a].images == d.adjacency[a].images);
    for (size_t c = 0; c < d.classes.size(); ++c) {
      CHECK(back.classes[c].stabilizer == d.classes[c].stabilizer);
      CHECK(back.classes[c].docking == d.classes[c].docking);
    }
  }
  if (d.irrational_unresolved == 0) CHECK(d.complete);
}

std::string json_without_seconds(const Decomposition& d, bool fo_lists = false) {
  std::ostringstream os;
  microtiles::write_json(d, os, microtiles::WriteOptions{fo_lists});
  nlohmann::json j = nlohmann::json::parse(os.str());
  REQUIRE(j.contains("stats"));
  REQUIRE(j["stats"].contains("seconds"));
  j["stats"].erase("seconds");
  return j.dump();
}

}  // namespace

TEST_CASE("decomposition properties on the small scenes, in every convention", "[properties]") {
  for (const Case& c : cases())
    for (const Convention& conv : kConventions) {
      DYNAMIC_SECTION(c.name << ", " << conv.name) {
        Case in = c;
        in.opt = in_convention(c.opt, conv);
        check_properties(in);
      }
    }
}

TEST_CASE("threads = 1 and threads = 2 give identical decomposition.json (timings aside)", "[properties][threads]") {
  const Scene s = to_scene(box_mesh(2, 3, 5));
  const std::string a = json_without_seconds(decompose(s, options("1/4", false, 1)));
  const std::string b = json_without_seconds(decompose(s, options("1/4", false, 2)));
  CHECK(a == b);
  const Scene l = Scene::load(data_path("l_prism.off"));
  CHECK(json_without_seconds(decompose(l, options("1/4", false, 1))) ==
        json_without_seconds(decompose(l, options("1/4", false, 2))));
}

namespace {
// A scene and options for a two-route comparison.
struct Route {
  const char* name;
  Scene scene;
  Options opt;
};

// The L prism under the rotation of the quaternion (1, 2, 2, 4) and a translation: charts mapped
// by non-signed-permutation matrices, arcs split again.
Scene rotated_l_prism() {
  const Scene l = Scene::load(data_path("l_prism.off"));
  const RigidMotion rq = quaternion_rotation(1, 2, 2, 4, Vec3(Q(1, 3), Q(-2, 7), Q(5, 2)));
  std::vector<Vec3> moved;
  for (const Vec3& p : l.vertices()) moved.push_back(rq.apply(p));
  return Scene::from_triangles(moved, l.triangles());
}

// Repeated parts under both conventions and under a general rational rotation.
std::vector<Route> repetitive_routes() {
  return {
      {"keep", Scene::load(data_path("keep.off")), options("1/4")},
      {"keep oriented", Scene::load(data_path("keep.off")), options("1/4", true)},
      {"castle wing", Scene::load(data_path("castle_wing.off")), options("1/4")},
      {"L-prism rotated", rotated_l_prism(), options("1/4")},
  };
}
}  // namespace

// Two routes to the cells: computed on every sheet, or computed once per orbit and carried to the
// congruent places by the motions of their labels (Options::carry_congruent_cells). On scenes with
// repeated parts, under both conventions and under a general rational rotation (charts mapped by
// non-signed-permutation matrices, arcs split again), the classes and F_o sets must agree exactly.
TEST_CASE("cells carried to congruent places agree with cells computed everywhere", "[properties][carry]") {
  std::vector<Route> routes = repetitive_routes();
  routes.push_back({"sculptures", Scene::load(data_path("sculptures.off")), options("1/4")});
  // A global mirror (x -> 7 - x) under --reflections.
  routes.push_back({"courthouse reflections", Scene::load(data_path("courthouse.off")),
                    in_convention(options("1/4"), kConventions[2])});
  for (const Route& r : routes) {
    DYNAMIC_SECTION(r.name) {
      Options everywhere = r.opt;
      everywhere.carry_congruent_cells = false;
      const Decomposition carried = decompose(r.scene, r.opt), direct = decompose(r.scene, everywhere);
      // Cells must have been carried, or the comparison says nothing; without carrying none is.
      CHECK(carried.stats.cells_carried > 0);
      CHECK(direct.stats.cells_carried == 0);
      CHECK(carried.stats.cells_computed + carried.stats.cells_carried == direct.stats.cells_computed);
      check_same_classes(direct, carried);
      CHECK(check_fo_algebra(carried) == "");
      CHECK(carried.complete == direct.complete);
    }
  }
}

namespace {
// A route decomposed as given and with one option switched off.
std::pair<Decomposition, Decomposition> with_and_without(const Route& r, bool Routes::*route) {
  Routes off;
  off.*route = false;
  return {decompose(r.scene, r.opt), decompose(r.scene, r.opt, off)};
}

// The same instances with the same F_o sets and motion images; returns how many images (instance,
// label) are defined.
long long check_same_instances(const Decomposition& a, const Decomposition& b) {
  REQUIRE(a.instances.size() == b.instances.size());
  long long images = 0;
  for (size_t i = 0; i < a.instances.size(); ++i) {
    CHECK(a.instances[i].motions == b.instances[i].motions);
    CHECK(a.instances[i].images == b.instances[i].images);
    for (int j : a.instances[i].images) images += j >= 0;
  }
  return images;
}
}  // namespace

// Motion images derived along orbits (Routes::orbit_images: the first instance of each orbit by
// narrowing, the others by T'(U tau) = (T'U)(tau)) against narrowing for every instance: the
// same image for every (instance, label). Each scene has a discrete class of two or more
// instances, so images were derived.
TEST_CASE("motion images derived along orbits agree with images found for every instance", "[properties][images]") {
  for (const Route& r : repetitive_routes()) {
    DYNAMIC_SECTION(r.name) {
      const auto [derived, direct] = with_and_without(r, &Routes::orbit_images);
      bool repeated = false;
      for (const auto& c : derived.classes) repeated |= c.kind == TileKind::Discrete && c.instances.size() >= 2;
      CHECK(repeated);
      CHECK(check_same_instances(derived, direct) > 0);
      check_same_classes(direct, derived);
    }
  }
}

// Products of candidate motions (carried cells, motion images) composed on integers against
// composed on rationals (Routes::integer_products). Every coordinate of these scenes is a short
// decimal, and the rotated L prism's rotation has denominator 25, so the integer route is taken;
// a wrong product there would change a carried label set or an image.
TEST_CASE("motion products on the translation lattice agree with rational products", "[properties][products]") {
  for (const Route& r : repetitive_routes()) {
    DYNAMIC_SECTION(r.name) {
      const auto [lattice, exact] = with_and_without(r, &Routes::integer_products);
      CHECK(lattice.stats.cells_carried > 0);
      CHECK(lattice.stats.cells_carried == exact.stats.cells_carried);
      CHECK(lattice.stats.cells_computed == exact.stats.cells_computed);
      CHECK(check_same_instances(lattice, exact) > 0);
      check_same_classes(exact, lattice);
    }
  }
}

namespace {
// Where an instance lies: the area-weighted centroid of its pieces' display loops (holes
// subtracted). Only to pair the instances of two routes, which sample curved borders in
// different charts (within the tolerance r/100).
std::array<double, 3> centroid(const TileInstance& t) {
  std::array<double, 3> sum{0, 0, 0};
  double weight = 0;
  for (const TilePiece& p : t.pieces)
    for (size_t l = 0; l < p.loops.size(); ++l) {
      const auto& L = p.loops[l];
      std::array<double, 3> c{0, 0, 0}, n{0, 0, 0};
      double area2 = 0;  // |fan normal sum|, the loop's doubled area
      for (size_t i = 1; i + 1 < L.size(); ++i) {
        std::array<double, 3> u, v;
        for (int k = 0; k < 3; ++k) {
          u[size_t(k)] = L[i][size_t(k)] - L[0][size_t(k)];
          v[size_t(k)] = L[i + 1][size_t(k)] - L[0][size_t(k)];
        }
        const std::array<double, 3> x{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
        for (int k = 0; k < 3; ++k) n[size_t(k)] += x[size_t(k)];
      }
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (len == 0) continue;
      for (size_t i = 1; i + 1 < L.size(); ++i) {
        std::array<double, 3> u, v;
        for (int k = 0; k < 3; ++k) {
          u[size_t(k)] = L[i][size_t(k)] - L[0][size_t(k)];
          v[size_t(k)] = L[i + 1][size_t(k)] - L[0][size_t(k)];
        }
        const double a = ((u[1] * v[2] - u[2] * v[1]) * n[0] + (u[2] * v[0] - u[0] * v[2]) * n[1] + (u[0] * v[1] - u[1] * v[0]) * n[2]) / len;
        area2 += a;
        for (int k = 0; k < 3; ++k) c[size_t(k)] += a * (L[0][size_t(k)] + L[i][size_t(k)] + L[i + 1][size_t(k)]) / 3;
      }
      const double w = l == 0 ? 1.0 : -1.0;  // loops[0] outer, then holes
      for (int k = 0; k < 3; ++k) sum[size_t(k)] += w * c[size_t(k)];
      weight += w * area2;
    }
  for (double& x : sum) x = weight != 0 ? x / weight : 0;
  return sum;
}

// match[i]: the instance of `ref` that is instance i of `d`: same kind, direction, F_o set (exact)
// and area, and the only such one whose centroid lies within 1e-2.
std::vector<int> match_instances(const Decomposition& d, const Decomposition& ref) {
  REQUIRE(d.instances.size() == ref.instances.size());
  std::vector<std::array<double, 3>> at;
  std::vector<std::set<RigidMotion>> fo;
  for (const TileInstance& t : ref.instances) {
    at.push_back(centroid(t));
    fo.push_back(fo_set(ref, t));
  }
  std::vector<int> match;
  std::set<int> used;
  for (const TileInstance& t : d.instances) {
    const auto c = centroid(t);
    const std::set<RigidMotion> f = fo_set(d, t);
    std::vector<int> found;
    for (const TileInstance& u : ref.instances) {
      const size_t j = size_t(u.id);
      if (u.kind != t.kind || u.direction != t.direction || std::fabs(u.area - t.area) > 1e-9 || fo[j] != f) continue;
      double dist = 0;
      for (int k = 0; k < 3; ++k) dist = std::max(dist, std::fabs(at[j][size_t(k)] - c[size_t(k)]));
      if (dist < 1e-2) found.push_back(u.id);
    }
    INFO("instance " << t.id);
    REQUIRE(found.size() == 1);
    REQUIRE(used.insert(found[0]).second);
    match.push_back(found[0]);
  }
  return match;
}

// The same decomposition up to numbering: instances paired by match_instances(), then the
// classes as partitions, every F_o with its images, the adjacency pairs with their docking
// images, the union of F_o and completeness.
void check_same_as_sets(const Decomposition& ref, const Decomposition& d) {
  const std::vector<int> m = match_instances(d, ref);
  auto mapped = [&](int i) { return i < 0 ? -1 : m[size_t(i)]; };
  std::set<std::set<int>> classes, ref_classes;
  for (const TileClass& k : d.classes) {
    std::set<int> c;
    for (int i : k.instances) c.insert(m[size_t(i)]);
    classes.insert(c);
  }
  for (const TileClass& k : ref.classes) ref_classes.insert(std::set<int>(k.instances.begin(), k.instances.end()));
  CHECK(classes == ref_classes);
  auto images_by_motion = [](const Decomposition& x, const TileInstance& t, const std::vector<int>& images, auto map) {
    std::map<RigidMotion, int> out;
    for (size_t k = 0; k < t.motions.size(); ++k) out.emplace(x.motions[size_t(t.motions[k])], map(images[k]));
    return out;
  };
  auto same = [](int i) { return i; };
  for (const TileInstance& t : d.instances) {
    const TileInstance& u = ref.instances[size_t(m[size_t(t.id)])];
    CHECK(images_by_motion(d, t, t.images, mapped) == images_by_motion(ref, u, u.images, same));
  }
  std::map<std::pair<int, int>, const TileAdjacency*> ref_adjacency;
  for (const TileAdjacency& a : ref.adjacency) ref_adjacency.emplace(std::make_pair(a.a, a.b), &a);
  REQUIRE(d.adjacency.size() == ref.adjacency.size());
  for (const TileAdjacency& a : d.adjacency) {
    const auto key = std::minmax(m[size_t(a.a)], m[size_t(a.b)]);
    const auto it = ref_adjacency.find(key);
    REQUIRE(it != ref_adjacency.end());
    const TileAdjacency& b = *it->second;
    CHECK(std::fabs(a.length - b.length) < 1e-9);
    REQUIRE(a.images.size() == b.images.size());
    if (a.images.empty()) continue;
    const TileInstance& tau = d.instances[size_t(d.instances[size_t(a.a)].kind == TileKind::Discrete ? a.a : a.b)];
    const TileInstance& ref_tau = ref.instances[size_t(m[size_t(tau.id)])];
    CHECK(images_by_motion(d, tau, a.images, mapped) == images_by_motion(ref, ref_tau, b.images, same));
  }
  CHECK(std::set<RigidMotion>(d.motions.begin(), d.motions.end()) == std::set<RigidMotion>(ref.motions.begin(), ref.motions.end()));
  CHECK(d.motions.size() == ref.motions.size());
  CHECK(d.complete == ref.complete);
}

// A mesh of a loaded scene, for moving and merging copies.
Mesh mesh_of(const Scene& s) { return {s.vertices(), s.triangles()}; }
}  // namespace

namespace {
// Two routes to a scene of separated copies of parts (Routes::congruent_parts): one copy of each
// part decomposed and the result moved to the others, against the whole scene at once, in every
// convention; `copies` counted by hand, `mirrored` more of them where reflections are admitted.
void check_parts_route(const Mesh& mesh, int copies, int mirrored = 0) {
  const Scene scene = to_scene(mesh);
  Routes whole;
  whole.congruent_parts = false;
  for (const Convention& conv : kConventions) {
    DYNAMIC_SECTION(conv.name) {
      const Options opt = in_convention(options("1/4"), conv);
      const Decomposition by_parts = decompose(scene, opt), at_once = decompose(scene, opt, whole);
      CHECK(by_parts.stats.copied_parts == copies + (conv.reflections ? mirrored : 0));
      CHECK(at_once.stats.copied_parts == 0);
      check_same_as_sets(at_once, by_parts);
      CHECK(check_compact_fo(by_parts) == "");
      CHECK(check_fo_algebra(by_parts) == "");
      // The compact form alone counts the motions from the representatives' lists and the copies.
      Options lean = opt;
      lean.fo_lists = false;
      CHECK(decompose(scene, lean).stats.fo_motions == static_cast<long long>(at_once.motions.size()));
    }
  }
}

Mesh shifted(const Mesh& m, const Vec3& t) { return transformed(m, make_motion({1, 0, 0, 0, 1, 0, 0, 0, 1}, t)); }
}  // namespace

// A 2 x 2 grid of keeps (keep.off spans [0, 4] x [0, 4] in x and y; 6 apart leaves gaps of
// 2 > 2 r): 3 copies of the first keep.
TEST_CASE("parts moved to their copies agree with the whole scene: 2 x 2 keeps", "[properties][parts]") {
  const Mesh keep = mesh_of(Scene::load(data_path("keep.off")));
  check_parts_route(merged({keep, shifted(keep, Vec3(6, 0, 0)), shifted(keep, Vec3(0, 6, 0)), shifted(keep, Vec3(6, 6, 0))}), 3);
}

// An L prism and a copy turned by 90° about z, two boxes 2 x 3 x 5 and a third split along the
// other diagonals (the same shape, not the same triangles: a part of its own), 20 apart: 2 copies.
TEST_CASE("parts moved to their copies agree with the whole scene: turned and re-triangulated parts", "[properties][parts]") {
  const Mesh l_prism = mesh_of(Scene::load(data_path("l_prism.off")));
  const RigidMotion quarter_z = make_motion({0, -1, 0, 1, 0, 0, 0, 0, 1}, Vec3(20, 0, 0));
  check_parts_route(merged({l_prism, transformed(l_prism, quarter_z), box_mesh(2, 3, 5, QuadSplit::Diagonal, 4, Vec3(0, -20, 0)),
                            box_mesh(2, 3, 5, QuadSplit::Diagonal, 4, Vec3(20, -20, 0)),
                            box_mesh(2, 3, 5, QuadSplit::Flipped, 4, Vec3(40, -20, 0))}),
                    2);
}

// Options::fo_lists off against on, both routes, every convention: the compact form alone
// writes the same decomposition.json, counts the same |{id} ∪ ⋃ F_o|, and expand_fo_lists()
// gives back the same lists (the --fo-lists output byte for byte). Queries that need the lists
// refuse the compact form instead of answering from empty lists.
TEST_CASE("the compact form alone is the decomposition with lists", "[properties][parts][compact]") {
  const Mesh keep = mesh_of(Scene::load(data_path("keep.off")));
  const std::vector<std::pair<std::string, Scene>> scenes = {
      {"2 keeps (copies)", to_scene(merged({keep, shifted(keep, Vec3(6, 0, 0))}))},
      {"L prism (whole)", Scene::load(data_path("l_prism.off"))},
      {"mirror pair (a copy under --reflections)", Scene::load(data_path("mirror_pair.off"))},
  };
  for (const auto& [name, scene] : scenes)
    for (const Convention& conv : kConventions) {
      DYNAMIC_SECTION(name << ", " << conv.name) {
        const Options opt = in_convention(options("1/4"), conv);
        Options lean = opt;
        lean.fo_lists = false;
        const Decomposition listed = decompose(scene, opt);
        Decomposition compact = decompose(scene, lean);
        CHECK(compact.stats.copied_parts == listed.stats.copied_parts);
        CHECK(compact.stats.fo_motions == static_cast<long long>(listed.motions.size()));
        CHECK(compact.motions.size() < listed.motions.size());  // some F_o has more than its named motions
        for (const TileInstance& t : compact.instances) CHECK(t.motions.empty());
        CHECK(json_without_seconds(compact) == json_without_seconds(listed));
        CHECK_THROWS_AS(class_motions(compact, 0), microtiles::InputError);
        CHECK_THROWS_AS(assembly_rules(compact), microtiles::InputError);
        std::ostringstream os;
        CHECK_THROWS_AS(microtiles::write_json(compact, os, microtiles::WriteOptions{true}), microtiles::InputError);
        const std::vector<microtiles::ClassGroup> lean_groups = permutation_groups(compact), groups = permutation_groups(listed);
        REQUIRE(lean_groups.size() == groups.size());
        for (size_t g = 0; g < groups.size(); ++g) {
          CHECK(lean_groups[g].order == groups[g].order);
          CHECK(lean_groups[g].self_generators.size() == groups[g].self_generators.size());
        }
        expand_fo_lists(compact);
        CHECK(compact.stats.fo_motions == static_cast<long long>(compact.motions.size()));
        CHECK(json_without_seconds(compact, true) == json_without_seconds(listed, true));
      }
    }
}

// The mirror pair's chiral tetracube S1 (test_engine.cpp) and its exact mirror image under
// x -> 5 - x, windings reversed so that outward stays outward: a copy only where reflections are
// admitted. (The bundled file triangulates its mirror image on its own: not the same triangles.)
TEST_CASE("parts moved to their copies agree with the whole scene: a mirror image", "[properties][parts]") {
  const Mesh pair = mesh_of(Scene::load(data_path("mirror_pair.off")));
  Mesh s1;
  std::map<int, int> kept;
  for (const auto& t : pair.t) {
    if (std::any_of(t.begin(), t.end(), [&](int v) { return pair.v[size_t(v)][0] > 2; })) continue;
    std::array<int, 3> u;
    for (int k = 0; k < 3; ++k) {
      const auto it = kept.emplace(t[size_t(k)], static_cast<int>(s1.v.size())).first;
      if (it->second == static_cast<int>(s1.v.size())) s1.v.push_back(pair.v[size_t(t[size_t(k)])]);
      u[size_t(k)] = it->second;
    }
    s1.t.push_back(u);
  }
  REQUIRE(s1.t.size() == 36);  // 18 unit squares
  Mesh s2 = transformed(s1, make_motion({-1, 0, 0, 0, 1, 0, 0, 0, 1}, Vec3(5, 0, 0)));
  for (auto& t : s2.t) std::swap(t[1], t[2]);
  check_parts_route(merged({s1, s2}), 0, 1);
}

// Bundled scenes of several parts, none a proper copy of another: the whole-scene route.
TEST_CASE("scenes without separated copies are decomposed whole", "[properties][parts]") {
  for (const char* name : {"sculptures.off", "seven_boxes.off", "mirror_pair.off"})
    CHECK(decompose(Scene::load(data_path(name)), options("1/4")).stats.copied_parts == 0);
}

TEST_CASE("window erosions decided from generators agree with the conic erosion", "[properties][covering]") {
  const std::vector<Route> routes = {
      {"L-prism", Scene::load(data_path("l_prism.off")), options("1/4")},
      {"keep oriented", Scene::load(data_path("keep.off")), options("1/4", true)},
      {"staircase", Scene::load(data_path("staircase.off")), options("1/4")},
  };
  for (const Route& r : routes) {
    DYNAMIC_SECTION(r.name) {
      Routes conics;
      conics.generator_covering = false;
      const Decomposition fast = decompose(r.scene, r.opt), slow = decompose(r.scene, r.opt, conics);
      // The shortcut must have decided windows here, or the comparison says nothing. Without it
      // those windows are built with conics, except repeats of one exact Δ that the erosion
      // cache answers: more built, at most as many more as were decided.
      CHECK(fast.stats.windows_covered > 0);
      CHECK(slow.stats.windows_covered == 0);
      CHECK(slow.stats.windows_eroded > fast.stats.windows_eroded);
      CHECK(slow.stats.windows_eroded <= fast.stats.windows_eroded + fast.stats.windows_covered);
      auto without_windows = [](const Decomposition& d) {
        nlohmann::json j = nlohmann::json::parse(json_without_seconds(d));
        j["stats"].erase("windows");
        return j.dump();
      };
      CHECK(without_windows(fast) == without_windows(slow));
    }
  }
}
