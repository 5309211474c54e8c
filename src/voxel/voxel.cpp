// The voxel method of paper Sec. 8 / App. B, exact at cube level:
//  1. occupancy: cubes [o + h i, o + h (i+1)] (closed) met by a triangle, by an exact separating-
//     axis test in integer grid units (thresholds are floors/ceilings of exact rationals);
//  2. slippage per cube centre by the SPEC §1 rules, with exact rational distances;
//  3. the exact engine's candidate motions, pruned as in App. B (prune_candidates);
//  4. per kept motion T and window W: mismatch cubes b with occ(b) != occ(round(T b)) (both
//     directions of Δ_T at cube level; under --oriented also the outward normals through the
//     cubes), an exact squared Euclidean distance transform over W grown by r, and T annotated on
//     the occupied discrete cubes of W whose squared distance to every mismatch is >= (r/h)^2;
//  5. tiles by region growing (26-neighbours, equal labels), App. B small-tile merge, classes by
//     voting over the cubes a tile's motions carry it onto; tiles of <= 32 cubes are unassigned.
// Each stage's member functions live in the file named beside it in VoxelEngine::run (see
// voxel_engine.hpp); this file holds the driver, its first steps and voxel_decompose().
#include "microtiles/voxel.hpp"

#include "voxel/voxel_engine.hpp"
#include "util/progress.hpp"

namespace microtiles {

Rational voxel_side_for_resolution(const Rational& diag2, int resolution) {
  if (resolution <= 0) throw InputError("--resolution must be > 0");
  const Rational x = sqrt_upper(diag2) / resolution;
  if (sgn(x) <= 0) throw InputError("the scene has an empty bounding box");
  // Smallest k with x * 2^k >= 2^11, then h = ceil(x * 2^k) / 2^k.
  int k = 0;
  Rational s = x;
  while (s < 2048) s *= 2, ++k;
  while (s >= 4096) s /= 2, --k;
  mpz_class m;
  mpz_cdiv_q(m.get_mpz_t(), s.get_num_mpz_t(), s.get_den_mpz_t());
  Rational h = k >= 0 ? Rational(m, mpz_class(1) << k) : Rational(m * (mpz_class(1) << -k), 1);
  h.canonicalize();
  return h;
}

void check_voxel_budget(const Rational& diag2, const Rational& r2, const Rational& h) {
  // The work is (surface cubes) x (cubes within r of each): about (diag/h)^2 (r/h)^3. The paper
  // used diag/h = 512 and r/h = 8; beyond diag/h = kMaxResolution or r/h = kMaxRadiusCubes a run
  // takes minutes to hours and gigabytes (the box at --resolution 10^6: no end; at --r 100
  // --resolution 8: 3 GB), so it is refused up front.
  constexpr int kMaxResolution = 2048, kMaxRadiusCubes = 64;
  const Rational h2 = h * h;
  if (diag2 > h2 * kMaxResolution * kMaxResolution)
    throw InputError("voxel: the cube side is below 1/" + std::to_string(kMaxResolution) +
                     " of the bounding-box diagonal (--resolution at most " + std::to_string(kMaxResolution) + ")");
  if (r2 > h2 * kMaxRadiusCubes * kMaxRadiusCubes)
    throw InputError("voxel: r is more than " + std::to_string(kMaxRadiusCubes) +
                     " cube sides (use a smaller r or larger cubes)");
}

namespace voxel {

Decomposition VoxelEngine::run(VoxelPruning* pruning) {
  const auto t_start = Clock::now();
  check_options();
  Decomposition D = start_decomposition();
  find_features(D);    // features of S, input checks, feature-line events
  set_up_grid();       // cube origin, (r / h)^2, reach
  find_candidates(D);  // the exact engine's candidate motions (SPEC §2.3)

  auto t = Clock::now();
  {
    ProgressStage stage("cubes", 0);
    occupancy();  // cubes.cpp: occupied cubes, their triangles and normals
  }
  D.stats.seconds.regions = since(t);
  t = Clock::now();
  {
    ProgressStage stage("slippage", 0);
    slippage();  // slippage.cpp: planar / extrusion / discrete per cube
  }
  D.stats.seconds.slippage = since(t);
  {
    ProgressStage stage("pruning", 0);
    prune(D, pruning);  // pruning.cpp: App. B pruning of the candidates
  }
  {
    ProgressStage stage("F_o per cube", 0);
    annotate_all(D);  // annotate.cpp: F_o per discrete cube
  }

  t = Clock::now();
  ProgressStage stage("tiles and classes", 0);
  Tiling tiling = grow_tiles();                     // tiles.cpp: labels, region growing
  if (opt_.merge_small) merge_small_tiles(tiling);  // tiles.cpp: App. B small-tile merge
  build_instances(tiling, D);                       // tiles.cpp: instances and their pieces
  UnionFind cuf(static_cast<int>(D.instances.size()));
  discrete_classes(tiling, cuf, D);                 // tiles.cpp: voting
  slippable_classes(tiling, cuf, D);                // tiles.cpp: configurations, profiles
  number_classes(D, cuf);
  D.stats.seconds.classes = since(t);

  const int n = static_cast<int>(keys_.size());
  fill_scene_stats(D, scene_, F_, std::move(C_));
  D.stats.cubes = n;
  D.stats.seconds.total = since(t_start);
  return D;
}

void VoxelEngine::check_options() const {
  if (sgn(opt_.r2) <= 0) throw InputError("r must be > 0");
  if (sgn(opt_.h) <= 0) throw InputError("h must be > 0");
  if (opt_.threads < 1) throw InputError("--threads must be >= 1");
}

Decomposition VoxelEngine::start_decomposition() const {
  Decomposition D;
  D.input = scene_.path();
  D.method = "voxel";
  D.h_text = to_string(opt_.h);
  D.options.r2 = opt_.r2;
  D.options.r_text = opt_.r_text;
  D.options.threads = opt_.threads;
  D.options.oriented = opt_.oriented;
  D.options.reflections = opt_.reflections;
  D.dropped_degenerate = scene_.dropped_degenerate();
  D.dropped_duplicate = scene_.dropped_duplicate();
  return D;
}

void VoxelEngine::find_features(Decomposition& D) {
  const auto t = Clock::now();
  F_ = extract_features(scene_);
  if (opt_.oriented) check_orientable(scene_, F_);
  check_precision(scene_, F_, opt_.r2);
  check_voxel_budget(F_.diag2, opt_.r2, opt_.h);
  events_ = feature_line_events(scene_, F_, opt_.oriented);
  D.stats.seconds.features = since(t);
}

// The cube grid: origin, squared radius and reach in cube units.
void VoxelEngine::set_up_grid() {
  const Rational half_h = opt_.h / 2;
  origin_ = F_.bbox_min - Vec3(half_h, half_h, half_h);  // faces on bbox planes cut cube centres
  for (int k = 0; k < 3; ++k)
    if ((F_.bbox_max[k] - origin_[k]) / opt_.h >= kBias - 2)
      throw InputError("h is too small for this scene (more than 2^20 cubes along an axis)");
  rho2_ = opt_.r2 / (opt_.h * opt_.h);
  {
    const mpz_class rc = ceil_q(rho2_);
    if (rc > mpz_class(1) << 40) throw InputError("r / h is too large for the voxel grid (more than 2^20 cubes)");
    rho2_ceil_ = rc.get_si();
    mpz_class s;
    mpz_sqrt(s.get_mpz_t(), rc.get_mpz_t());
    if (s * s < rc) s += 1;
    reach_ = int(s.get_si());
  }
}

void VoxelEngine::find_candidates(Decomposition& D) {
  const auto t = Clock::now();
  ProgressStage stage("candidates", 0);
  C_ = generate_candidates(scene_, F_, {opt_.r2, opt_.oriented, opt_.reflections, opt_.threads});
  D.stats.seconds.candidates = since(t);
  record_irrational_alignments(D, C_);
}

void VoxelEngine::prune(Decomposition& D, VoxelPruning* pruning) {
  const auto t = Clock::now();
  VoxelPruning pruned;
  pruned.generated = static_cast<int>(C_.motions.size());
  if (opt_.prune) pruned = prune_candidates();
  pruned.enabled = opt_.prune;
  D.stats.pruning = pruned;
  if (pruning) *pruning = pruned;
  D.stats.seconds.candidates += since(t);
}

}  // namespace voxel

Decomposition voxel_decompose(const Scene& scene, const VoxelOptions& options, VoxelPruning* pruning) {
  voxel::VoxelEngine e(scene, options);
  return e.run(pruning);
}

}  // namespace microtiles
