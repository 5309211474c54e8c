// One stage of the pipeline at a time (SPEC §2): features, candidates and their MotionTable,
// slippage, overlay. The end-to-end tests check the decomposition; these check what each stage
// hands to the next, with counts derived by hand.
#include <catch2/catch.hpp>

#include <algorithm>
#include <map>
#include <set>

#include "microtiles/candidates.hpp"
#include "microtiles/features.hpp"
#include "pipeline/engine.hpp"
#include "pipeline/motion_table.hpp"
#include "scenes.hpp"

using namespace scenes;
using microtiles::CandidateOptions;
using microtiles::RigidMotion;

namespace microtiles::pipeline {
// Runs the stages of an Engine one by one and reads what they leave behind.
struct EngineProbe {
  const Scene scene;  // Engine keeps references to both
  const Options options;
  Engine engine;
  Decomposition D;
  EngineProbe(Scene s, Options o) : scene(std::move(s)), options(std::move(o)), engine(scene, options, Routes{}) {}
  void through_slippage() {
    engine.find_features(D);
    engine.find_candidates(D);
    engine.find_slippage(D);
  }
  void through_overlay() {
    through_slippage();
    engine.regions_and_overlay(D);
  }
  const std::vector<Sheet>& sheets() const { return engine.sheets_; }
  const std::vector<RigidMotion>& motions() const { return engine.C_.motions; }
  const Features& features() const { return engine.F_; }
};
}  // namespace microtiles::pipeline

using microtiles::pipeline::EngineProbe;

namespace {
// The four conventions at r = 1/4: default, --oriented, --reflections, both.
Options convention(int c) {
  Options o = options("1/4", c == 1 || c == 3);
  o.reflections = c >= 2;
  return o;
}
const char* const convention_names[] = {"default", "oriented", "reflections", "oriented+reflections"};

double sheet_area(const microtiles::pipeline::Sheet& sh, const microtiles::ConicRegion& region) {
  return std::fabs(region.chart_area()) * std::sqrt(sh.chart.area_scale2().get_d());
}
}  // namespace

TEST_CASE("features of the L prism", "[stages][features]") {
  // The L-shaped hexagon (0,0) (3,0) (3,1) (1,1) (1,3) (0,3) extruded over 0 <= z <= 2: planes are
  // the two caps and the six sides (8); feature edges the 6 + 6 cap edges and the 6 vertical
  // ones (18), no two collinear (18 lines); one connected closed manifold.
  const microtiles::Features F = microtiles::extract_features(Scene::load(data_path("l_prism.off")));
  CHECK(F.planes.size() == 8);
  CHECK(F.edges.size() == 18);
  CHECK(F.lines.size() == 18);
  CHECK(F.components == 1);
  CHECK(F.closed);
  CHECK(F.consistently_oriented);
  // Every feature edge lies between two faces of different planes.
  for (const auto& e : F.edges) {
    REQUIRE(e.faces.size() == 2);
    CHECK(F.face_plane[e.faces[0]] != F.face_plane[e.faces[1]]);
  }
  CHECK(F.diag2 == 22);  // 3^2 + 3^2 + 2^2
}

TEST_CASE("candidates of the box: the count by hand, closed under inverse, in every convention", "[stages][candidates]") {
  const Scene box = to_scene(box_mesh(2, 3, 5));
  const microtiles::Features F = microtiles::extract_features(box);
  for (int c = 0; c < 4; ++c) {
    DYNAMIC_SECTION(convention_names[c]) {
      const Options o = convention(c);
      const microtiles::CandidateSet C =
          microtiles::generate_candidates(box, F, CandidateOptions{o.r2, o.oriented, o.reflections, 1});
      CHECK(C.motions[0].is_identity());
      // Proper motions between corner frames of the 2x3x5 box (r = 1/4 sees one corner only):
      // 8 x 8 ordered corner pairs x 3 rotations about the corner diagonal = 192 alignments; the
      // 4 symmetries of the box map all 8 corners, the 64 motions that cycle the axes one corner,
      // the 48 that swap two axes two corners: 4 + 64 + 48 = 116 distinct motions. Orientation
      // changes nothing here (a rigid motion maps outside to outside around a corner).
      if (!o.reflections) CHECK(C.motions.size() == 116);
      std::set<RigidMotion> all(C.motions.begin(), C.motions.end());
      CHECK(all.size() == C.motions.size());
      // A frame pair (a, b) gives T, the pair (b, a) gives T^-1.
      for (const RigidMotion& T : C.motions) CHECK(all.count(T.inverse()) == 1);
      for (const RigidMotion& T : C.motions) CHECK((o.reflections || sgn(T.det()) > 0));
    }
  }
}

TEST_CASE("candidates: translations on integers and on rationals give the same set, in every convention", "[stages][candidates]") {
  // The keep (repetition: many pairs per motion), the L prism, the mirror pair and the staircase;
  // motions, their windows and the alignment counts must agree exactly.
  for (const char* name : {"keep.off", "l_prism.off", "mirror_pair.off", "staircase.off"}) {
    const Scene s = Scene::load(data_path(name));
    const microtiles::Features F = microtiles::extract_features(s);
    for (int c = 0; c < 4; ++c) {
      DYNAMIC_SECTION(name << ", " << convention_names[c]) {
        const Options o = convention(c);
        CandidateOptions integer{o.r2, o.oriented, o.reflections, 2}, rational = integer;
        rational.integer_translations = false;
        const microtiles::CandidateSet a = microtiles::generate_candidates(s, F, integer);
        const microtiles::CandidateSet b = microtiles::generate_candidates(s, F, rational);
        CHECK(a.motions.size() > 1);
        CHECK(a.motions == b.motions);
        CHECK(a.windows == b.windows);
        CHECK(a.window_boxes == b.window_boxes);
        CHECK(a.alignments == b.alignments);
      }
    }
  }
}

TEST_CASE("the MotionTable agrees with multiplying motions, on both routes", "[stages][candidates]") {
  // Products and inverses by table lookup (rotation tables; translations on the integer lattice
  // or in an exact hash) against the product computed whole and found in a set.
  for (const char* name : {"l_prism.off", "keep.off"}) {
    DYNAMIC_SECTION(name) {
      const Scene s = Scene::load(data_path(name));
      const microtiles::Features F = microtiles::extract_features(s);
      Options o = options("1/4");
      o.reflections = true;
      const auto C = microtiles::generate_candidates(s, F, CandidateOptions{o.r2, false, true, 1});
      std::map<RigidMotion, int> id;
      for (int i = 0; i < static_cast<int>(C.motions.size()); ++i) id.emplace(C.motions[i], i);
      auto find = [&](const RigidMotion& T) {
        auto it = id.find(T);
        return it == id.end() ? -1 : it->second;
      };
      for (bool lattice : {true, false}) {
        const microtiles::MotionTable table(C.motions, lattice);
        const int n = std::min<int>(static_cast<int>(C.motions.size()), 60);
        int found = 0;
        for (int a = 0; a < n; ++a) {
          std::vector<int> as;
          for (int b = 0; b < n; ++b) {
            const int p = table.product(a, b), q = table.times_inverse(a, b);
            CHECK(p == find(C.motions[a] * C.motions[b]));
            CHECK(q == find(C.motions[a] * C.motions[b].inverse()));
            found += p >= 0;
            as.push_back(b);
          }
          CHECK(table.each_times_inverse(as, a) == [&] {
            std::vector<int> one;
            for (int b : as) one.push_back(table.times_inverse(b, a));
            return one;
          }());
        }
        CHECK(found > n);  // the identity row alone gives n; the comparison saw real products
      }
    }
  }
}

TEST_CASE("slippage of the 2x3x5 box: planar, extrusion and discrete areas by hand", "[stages][slippage]") {
  // r = 1/4. Discrete: an r x r square at each corner of each face, 8 x 3 r^2 = 3/2. Extrusion:
  // strips of width r along each edge on both faces, without the corner squares,
  // sum 2 r (L - 2 r) over the 12 edges = 2 r (40 - 24 r) = 17. Planar: the rest, 62 - 17 - 3/2.
  for (int c = 0; c < 4; ++c) {
    DYNAMIC_SECTION(convention_names[c]) {
      EngineProbe probe(to_scene(box_mesh(2, 3, 5)), convention(c));
      probe.through_slippage();
      double planar = 0, extrusion = 0, discrete = 0;
      for (const auto& sh : probe.sheets()) {
        planar += sheet_area(sh, sh.planar);
        discrete += sheet_area(sh, sh.discrete);
        for (const auto& [d, region] : sh.extrusion) extrusion += sheet_area(sh, region);
      }
      CHECK(probe.sheets().size() == 6);
      CHECK(planar == Approx(43.5).epsilon(1e-12));
      CHECK(extrusion == Approx(17).epsilon(1e-12));
      CHECK(discrete == Approx(1.5).epsilon(1e-12));
    }
  }
}

// Slippage is local (a point's kind depends on S within r): three 2x3x5 boxes in a row along x
// with gaps 1 and 1/3, both more than r = 1/4 (no neighbourhood reaches another box), have exactly
// three times one box's areas (slippage of the 2x3x5 box above), although their coplanar faces
// share sheets. The sheet computes its faces in clusters (Engine::face_clusters): the gap 1 > 2 r
// separates the first box, the gap 1/3 < 2 r puts the other two in one cluster.
TEST_CASE("slippage of three boxes on one floor: three times one box, in every convention", "[stages][slippage]") {
  RigidMotion shift = RigidMotion::identity();
  std::vector<scenes::Mesh> parts{box_mesh(2, 3, 5)};
  for (const Rational& x : {Rational(3), Rational(16, 3)}) {  // gaps 1 and 1/3
    shift.t = Vec3(x, 0, 0);
    parts.push_back(scenes::transformed(box_mesh(2, 3, 5), shift));
  }
  for (int c = 0; c < 4; ++c) {
    DYNAMIC_SECTION(convention_names[c]) {
      EngineProbe probe(to_scene(scenes::merged(parts)), convention(c));
      probe.through_slippage();
      double planar = 0, extrusion = 0, discrete = 0;
      size_t floor_faces = 0;
      for (const auto& sh : probe.sheets()) {
        planar += sheet_area(sh, sh.planar);
        discrete += sheet_area(sh, sh.discrete);
        for (const auto& [d, region] : sh.extrusion) extrusion += sheet_area(sh, region);
        floor_faces = std::max(floor_faces, sh.faces.size());
      }
      CHECK(floor_faces == 6);  // z = 0 (and z = 5): the three bottoms, two triangles each
      CHECK(planar == Approx(3 * 43.5).epsilon(1e-12));
      CHECK(extrusion == Approx(3 * 17).epsilon(1e-12));
      CHECK(discrete == Approx(3 * 1.5).epsilon(1e-12));
    }
  }
}

TEST_CASE("overlay of one sheet of the box: four corner cells of 24 labels", "[stages][overlay]") {
  // The sheet z = 0 (2 x 3) has a discrete region of four r x r corner squares. A point of a
  // corner square is r-similar to the matching point of every corner by the 3 rotations about the
  // corner diagonal that carry frames onto frames: F_o = 8 x 3 = 24 motions on each square, the
  // same set on the whole square, so the overlay leaves one cell per square.
  EngineProbe probe(to_scene(box_mesh(2, 3, 5)), options("1/4"));
  probe.through_overlay();
  const auto& sheets = probe.sheets();
  const auto bottom = std::find_if(sheets.begin(), sheets.end(), [&](const auto& sh) {
    const microtiles::Plane& pl = probe.features().planes[sh.key.plane];
    return pl.n == Vec3(0, 0, 1) && pl.d == 0;
  });
  REQUIRE(bottom != sheets.end());
  REQUIRE(bottom->cells.size() == 4);
  for (const auto& [region, labels] : bottom->cells) {
    CHECK(labels.size() == 24);
    CHECK(std::is_sorted(labels.begin(), labels.end()));
    CHECK(labels.front() == 0);  // the identity
    CHECK(sheet_area(*bottom, region) == Approx(1.0 / 16).epsilon(1e-12));
  }
}
