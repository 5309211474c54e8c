// The pipeline of SPEC §2: features -> candidates -> slippage -> per-motion regions -> per-plane
// overlay -> instances -> classes. Geometry lives in conic_regions / polygon_sets.
#include "microtiles/decompose.hpp"

#include "io/compact_fo.hpp"
#include "pipeline/engine.hpp"
#include "pipeline/parts.hpp"

#include "util/core_sandbox.hpp"

namespace microtiles {


Rational radius_squared(const std::string& r_text) {
  auto r = parse_rational(r_text);
  if (!r && rational_problem(r_text) != "invalid number")
    throw InputError("invalid radius '" + r_text + "': " + rational_problem(r_text));
  if (!r) throw InputError("invalid radius '" + r_text + "': expected a decimal or p/q");
  if (sgn(*r) <= 0) throw InputError("invalid radius '" + r_text + "': r must be > 0");
  return *r * *r;
}

Rational radius_squared_relative(const std::string& factor_text, const Rational& diag2) {
  auto f = parse_rational(factor_text);
  if (!f && rational_problem(factor_text) != "invalid number")
    throw InputError("invalid --r-rel '" + factor_text + "': " + rational_problem(factor_text));
  if (!f) throw InputError("invalid --r-rel '" + factor_text + "': expected a decimal or p/q");
  if (sgn(*f) <= 0) throw InputError("invalid --r-rel '" + factor_text + "': must be > 0");
  return *f * *f * diag2;
}

namespace pipeline {

// The pipeline of SPEC §2, one stage after the other; each stage's member functions live in the
// file named beside it (see engine.hpp).
Decomposition Engine::run() {
  const auto t_start = Clock::now();
  Decomposition D;
  D.input = scene_.path();
  D.options = opt_;
  D.dropped_degenerate = scene_.dropped_degenerate();
  D.dropped_duplicate = scene_.dropped_duplicate();
  if (sgn(opt_.r2) <= 0) throw InputError("r must be > 0");

  find_features(D);        // decompose.cpp: features of S, input checks
  find_candidates(D);      // decompose.cpp: candidate motions (SPEC §2.3), their MotionTable
  find_slippage(D);        // sheets.cpp: sheets, planar / extrusion / discrete regions (§2.4)
  regions_and_overlay(D);  // overlay.cpp, windows.cpp, carry.cpp: P_T per motion, cells per sheet (§2.5-2.7)

  const auto t_instances = Clock::now();
  const Tiling tiling = build_instances(D);                      // instances.cpp (§2.8)
  const SharedBorders borders = find_adjacency(tiling, D);       // adjacency.cpp (Sec. 6)
  if (opt_.exact_boundaries) D.boundaries = exact_boundaries(tiling);
  UnionFind classes = discrete_classes(tiling, D);               // classes.cpp (§2.9)
  docking_images(tiling, borders, classes, D);                   // adjacency.cpp (Sec. 6)
  slippable_classes(tiling, classes, D);                         // classes.cpp (§1)
  number_classes(D, classes);
  compact_form(D);                                               // classes.cpp (SPEC §4, microtiles/2)
  D.stats.seconds.classes = since(t_instances);

  fill_scene_stats(D, scene_, F_, std::move(C_));
  // Only the identity and the motions of some F_o stay (D.stats.motions still counts every one
  // tested): the others passed the candidates' box filters, which depend on the scene's
  // orientation, but carve no tile.
  keep_named_motions(D);
  D.stats.fo_motions = static_cast<long long>(D.motions.size());
  D.stats.seconds.total = since(t_start);
  return D;
}

void Engine::find_features(Decomposition& D) {
  const auto t = Clock::now();
  F_ = extract_features(scene_);
  if (opt_.oriented) check_orientable(scene_, F_);
  check_precision(scene_, F_, opt_.r2);
  D.stats.seconds.features = since(t);
  r_up_ = sqrt_upper(opt_.r2);
}

void Engine::find_candidates(Decomposition& D) {
  const auto t = Clock::now();
  {
    ProgressStage stage("candidates", 0);
    C_ = generate_candidates(scene_, F_, {opt_.r2, opt_.oriented, opt_.reflections, opt_.threads});
    table_ = std::make_unique<MotionTable>(C_.motions, routes_.integer_products);
  }
  progress_detail(std::to_string(C_.frames) + " frames, " + std::to_string(C_.motions.size()) + " motions");
  D.stats.seconds.candidates = since(t);
  record_irrational_alignments(D, C_);
}

}  // namespace pipeline

Decomposition decompose(const Scene& scene, const Options& options, const Routes& routes) {
  CoreSandbox sandbox;  // CORE's diagnostics file, for library callers too
  std::optional<Decomposition> d;
  if (routes.congruent_parts) d = pipeline::decompose_by_parts(scene, options, routes);
  if (!d) d = pipeline::Engine(scene, options, routes).run();
  if (!options.fo_lists) keep_compact_form_only(*d);
  return std::move(*d);
}

Decomposition decompose(const Scene& scene, const Options& options) { return decompose(scene, options, Routes{}); }

void expand_fo_lists(Decomposition& d) {
  if (d.options.fo_lists) return;
  expand_compact_fo(d, kUnboundedFoEntries);
  d.options.fo_lists = true;
  d.stats.fo_motions = static_cast<long long>(d.motions.size());  // as the engine counted it
}

}  // namespace microtiles
