#include "microtiles/candidates.hpp"

#include <algorithm>
#include <atomic>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <tuple>
#include <unordered_map>

#include "geometry/biquadratic.hpp"
#include "geometry/box_grid.hpp"
#include "util/cancel.hpp"
#include "util/parallel.hpp"
#include "util/splitmix64.hpp"
#include "pipeline/frames.hpp"

namespace microtiles {

bool operator==(const Box3& a, const Box3& b) { return a.lo == b.lo && a.hi == b.hi; }
bool operator<(const Box3& a, const Box3& b) {
  if (a.lo != b.lo) return a.lo < b.lo;
  return a.hi < b.hi;
}

Rational sqrt_upper(const Rational& q) {
  if (sgn(q) <= 0) return 0;
  // floor(sqrt(num * den * 2^40)) / (den * 2^20), rounded up.
  mpz_class scale = mpz_class(1) << 40;
  mpz_class n = q.get_num() * q.get_den() * scale;
  mpz_class s;
  mpz_sqrt(s.get_mpz_t(), n.get_mpz_t());
  Rational r(s + 1, q.get_den() * (mpz_class(1) << 20));
  r.canonicalize();
  return r;
}

Box3 box_of(const Vec3& p) { return {p, p}; }
Box3 merge(const Box3& a, const Box3& b) {
  Box3 c = a;
  for (int k = 0; k < 3; ++k) {
    if (b.lo[k] < c.lo[k]) c.lo[k] = b.lo[k];
    if (b.hi[k] > c.hi[k]) c.hi[k] = b.hi[k];
  }
  return c;
}
Box3 inflate(const Box3& b, const Rational& e) { return {b.lo - Vec3(e, e, e), b.hi + Vec3(e, e, e)}; }
bool boxes_meet(const Box3& a, const Box3& b) {
  for (int k = 0; k < 3; ++k)
    if (a.hi[k] < b.lo[k] || b.hi[k] < a.lo[k]) return false;
  return true;
}


namespace {

using namespace candidates_detail;

// A motion found by the alignments: its rotation (an index into rotation_of), translation and
// source frames.
struct FoundMotion {
  int rotation;
  const Vec3* t;
  std::vector<int>* sources;  // the first worker's; the others' appended
};

// out.motions (the identity first) and out.windows from the found motions in their order, and
// out.window_boxes: the distinct windows of the frames.
void fill_motions(const std::vector<FoundMotion>& order, const std::vector<const std::array<Rational, 9>*>& rotation_of,
                  const std::vector<Frame>& frames, int threads, CandidateSet& out) {
  // The distinct windows in their order, and each frame's.
  std::vector<int> by_window(frames.size()), window_id(frames.size());
  std::iota(by_window.begin(), by_window.end(), 0);
  std::sort(by_window.begin(), by_window.end(), [&](int a, int b) { return frames[a].window < frames[b].window; });
  for (int a : by_window) {
    if (out.window_boxes.empty() || out.window_boxes.back() < frames[a].window) out.window_boxes.push_back(frames[a].window);
    window_id[a] = static_cast<int>(out.window_boxes.size()) - 1;
  }
  // Sized first and filled in place (a growing vector would copy every rational: mpq_class's
  // move may throw), on the threads: each motion is independent.
  const RigidMotion id = RigidMotion::identity();
  const int n = static_cast<int>(order.size());
  out.motions.resize(n + 1);
  out.windows.resize(n + 1);
  out.motions[0] = id;
  std::vector<char> is_identity(n + 1, 0);
  const int chunks = std::max(1, std::min(n, 16 * threads));
  parallel_for(chunks, threads, [&](int c) {
    for (int k = static_cast<int>(static_cast<long long>(n) * c / chunks);
         k < static_cast<int>(static_cast<long long>(n) * (c + 1) / chunks); ++k) {
      const FoundMotion& found = order[k];
      RigidMotion& m = out.motions[k + 1];
      m.R = *rotation_of[found.rotation];
      m.t = *found.t;
      if (m == id) {
        is_identity[k + 1] = 1;
        continue;
      }
      std::vector<int>& w = out.windows[k + 1];
      w.reserve(found.sources->size());
      for (int a : *found.sources) w.push_back(window_id[a]);
      std::sort(w.begin(), w.end());
      w.erase(std::unique(w.begin(), w.end()), w.end());
    }
  });
  // The identity, when some frames align with themselves, stays only at the front.
  for (int k = 1; k <= n; ++k)
    if (is_identity[k]) {
      out.motions.erase(out.motions.begin() + k);
      out.windows.erase(out.windows.begin() + k);
      break;
    }
}

// The frames of S (SPEC §2.3): line-line, line-plane and plane-triple, for feature elements
// within 2r of each other; each with its direction id (frames with one id share their aligning
// rotations).
std::vector<Frame> build_frames(const Features& f, const std::vector<PlanePatch>& patches, const CandidateOptions& opt,
                                const Rational& r_up) {
  const Rational four_r2 = 4 * opt.r2;
  std::vector<Frame> frames;
  const auto& L = f.lines;
  // Boxes of lines and patches, and the same grown by r and 2r (computed once: GMP allocates).
  std::vector<Box3> line_box(L.size()), line_r(L.size()), line_2r(L.size());
  for (size_t i = 0; i < L.size(); ++i) {
    line_box[i] = segment_box(L[i].p, L[i].q);
    line_r[i] = inflate(line_box[i], r_up);
    line_2r[i] = inflate(line_box[i], 2 * r_up);
  }
  const auto& P = patches;
  std::vector<Box3> patch_box(P.size()), patch_r(P.size()), patch_2r(P.size());
  for (size_t k = 0; k < P.size(); ++k) {
    patch_box[k] = P[k].box;
    patch_r[k] = inflate(P[k].box, r_up);
    patch_2r[k] = inflate(P[k].box, 2 * r_up);
  }

  // The pairs of elements within 2 r_up (boxes) from grids, in index order (n copies of a part:
  // n times one copy's pairs, not n² times).
  const Rational cell = grid_cell(r_up, f.bbox_min, f.bbox_max);
  const BoxGrid line_grid(line_box, cell);

  // Line-line frames.
  for (size_t i = 0; i < L.size(); ++i)
    for (const int jj : line_grid.query(line_2r[i])) {
      const size_t j = static_cast<size_t>(jj);
      if (i == j) continue;
      if (parallel(L[i].dir, L[j].dir)) continue;
      if (segment_distance2(L[i].p, L[i].q, L[j].p, L[j].q) > four_r2) continue;
      Frame fr;
      fr.kind = 0;
      const Vec3 &u = L[i].dir, &v = L[j].dir;
      Vec3 w = L[i].p - L[j].p;
      Rational a = dot(u, u), b = dot(u, v), c = dot(v, v), d = dot(u, w), e = dot(v, w);
      Rational den = a * c - b * b;
      Rational s = (b * e - c * d) / den, t = (a * e - b * d) / den;
      Vec3 f0 = L[i].p + s * u, f1 = L[j].p + t * v;
      fr.anchor = Rational(1, 2) * (f0 + f1);
      fr.foot = f1 - f0;
      fr.u[0] = u;
      fr.u[1] = v;
      if (!intersect(line_r[i], line_r[j], &fr.window)) continue;
      if (!clip_to_reach(fr.window, fr.anchor, line_line_reach(u, v, r_up))) continue;
      fr.key = {0, cos2(u, v), norm2(fr.foot)};
      fr.line[0] = static_cast<int>(i);
      fr.line[1] = static_cast<int>(j);
      fr.source = i < j;
      fr.rays[0] = ray_mask(L[i], u, fr.anchor);
      fr.rays[1] = ray_mask(L[j], v, fr.anchor);
      frames.push_back(fr);
    }

  const BoxGrid patch_grid(patch_box, cell);

  // Line-plane frames.
  for (size_t i = 0; i < L.size(); ++i)
    for (const int kk : patch_grid.query(line_2r[i])) {
      const size_t k = static_cast<size_t>(kk);
      const Plane& pl = f.planes[P[k].plane];
      // Parallel (no anchor) or perpendicular (rotation about the line left free) pairs do not
      // pin a motion down.
      if (sgn(dot(L[i].dir, pl.n)) == 0 || parallel(L[i].dir, pl.n)) continue;
      Frame fr;
      fr.kind = 1;
      fr.u[0] = L[i].dir;
      fr.u[1] = P[k].side < 0 ? -pl.n : pl.n;
      fr.oriented_normal[1] = opt.oriented;
      fr.anchor = line_plane(L[i].p, L[i].dir, pl.n, pl.d);
      if (!intersect(line_r[i], patch_r[k], &fr.window)) continue;
      if (!clip_to_reach(fr.window, fr.anchor, line_plane_reach(L[i].dir, pl.n, r_up))) continue;
      fr.key = {1, cos2(fr.u[0], fr.u[1])};
      fr.line[0] = static_cast<int>(i);
      fr.patch[1] = static_cast<int>(k);
      fr.rays[0] = ray_mask(L[i], fr.u[0], fr.anchor);
      frames.push_back(fr);
    }

  // Plane triples with independent normals, pairwise within 2r (by boxes: a superset).
  std::vector<std::vector<int>> near(P.size());
  for (size_t a = 0; a < P.size(); ++a)
    for (const int b : patch_grid.query(patch_2r[a]))
      if (static_cast<int>(a) != b && !parallel(f.planes[P[a].plane].n, f.planes[P[b].plane].n)) near[a].push_back(b);
  for (size_t a = 0; a < P.size(); ++a)
    for (int b : near[a])
      for (int c : near[a]) {
        if (b == c) continue;
        if (!std::binary_search(near[b].begin(), near[b].end(), c)) continue;
        const Plane &pa = f.planes[P[a].plane], &pb = f.planes[P[b].plane], &pc = f.planes[P[c].plane];
        Rational det = dot(pa.n, cross(pb.n, pc.n));
        if (sgn(det) == 0) continue;
        Frame fr;
        fr.kind = 2;
        fr.u[0] = P[a].side < 0 ? -pa.n : pa.n;
        fr.u[1] = P[b].side < 0 ? -pb.n : pb.n;
        fr.u[2] = P[c].side < 0 ? -pc.n : pc.n;
        for (int q = 0; q < 3; ++q) fr.oriented_normal[q] = opt.oriented;
        // Common point: (d_a (n_b x n_c) + d_b (n_c x n_a) + d_c (n_a x n_b)) / det.
        fr.anchor = (1 / det) * (pa.d * cross(pb.n, pc.n) + pb.d * cross(pc.n, pa.n) +
                                 pc.d * cross(pa.n, pb.n));
        Box3 w;
        if (!intersect(patch_r[a], patch_r[b], &w)) continue;
        if (!intersect(w, patch_r[c], &fr.window)) continue;
        if (!clip_to_reach(fr.window, fr.anchor, plane_triple_reach(pa.n, pb.n, pc.n, r_up))) continue;
        fr.key = {2, cos2(fr.u[0], fr.u[1]), cos2(fr.u[0], fr.u[2]), cos2(fr.u[1], fr.u[2])};
        fr.patch[0] = static_cast<int>(a);
        fr.patch[1] = b;
        fr.patch[2] = c;
        fr.source = static_cast<int>(a) < b && b < c;
        frames.push_back(fr);
      }

  {
    std::map<std::tuple<int, Vec3, Vec3, Vec3, int>, int> ids;
    for (Frame& fr : frames) {
      int flags = fr.oriented_normal[0] | fr.oriented_normal[1] << 1 | fr.oriented_normal[2] << 2;
      fr.direction = ids.emplace(std::make_tuple(fr.kind, fr.u[0], fr.u[1], fr.u[2], flags), static_cast<int>(ids.size())).first->second;
    }
  }
  return frames;
}

}  // namespace

CandidateSet generate_candidates(const Scene& scene, const Features& f, const CandidateOptions& opt) {
  CandidateSet out;
  out.patches = plane_patches(scene, f, opt.oriented);
  const Rational r_up = sqrt_upper(opt.r2);
  std::vector<Frame> frames = build_frames(f, out.patches, opt, r_up);
  out.frames = static_cast<long long>(frames.size());
  std::map<std::vector<Rational>, std::vector<int>> buckets;
  for (int i = 0; i < static_cast<int>(frames.size()); ++i) buckets[frames[i].key].push_back(i);
  Builder builder{opt, scene, f, out.patches, line_halfplanes(scene, f), r_up};
  builder.all_frames = &frames;
  if (opt.integer_translations) builder.scale_anchors(frames);
  for (const Frame& fr : frames) builder.targets.push_back(builder.target_data(fr));
  // The source frames and their target groups (by direction id: one set of aligning rotations
  // each), claimed by one Builder per thread (GMP numbers only, no CORE: each copy owns its
  // caches); the found motions are merged by value, so the result depends neither on the number
  // of threads nor on which thread aligned what.
  std::vector<std::pair<int, const std::vector<int>*>> jobs;
  std::vector<size_t> unit_start;  // jobs of one source frame are one unit (its rotated elements are cached)
  std::vector<std::map<int, std::vector<int>>> groups;
  groups.reserve(buckets.size());
  for (auto& [key, ids] : buckets) {
    groups.emplace_back();
    for (int b : ids) groups.back()[frames[b].direction].push_back(b);
    for (int a : ids)
      if (frames[a].source) {
        unit_start.push_back(jobs.size());
        for (const auto& [direction, group] : groups.back()) jobs.emplace_back(a, &group);
      }
  }
  unit_start.push_back(jobs.size());
  const int parts = std::max(1, std::min(opt.threads, static_cast<int>(jobs.size())));
  std::vector<Builder> workers;
  workers.reserve(parts);
  for (int w = 1; w < parts; ++w) workers.push_back(builder);
  workers.push_back(std::move(builder));
  // Units are claimed one at a time: their costs differ by orders of magnitude.
  std::atomic<size_t> next_unit{0};
  parallel_for(parts, parts, [&](int w) {
    for (size_t u; (u = next_unit++) + 1 < unit_start.size();) {
      check_stop();  // Ctrl-C (src/util/cancel.hpp): parallel_for rethrows on the caller's thread
      for (size_t j = unit_start[u]; j < unit_start[u + 1]; ++j) workers[w].align(jobs[j].first, *jobs[j].second);
    }
  });

  // Merged by value: each worker's rotations renumbered in their sorted order, so that
  // (rotation, translation) sorts like the motion itself and a motion's rotation is copied once.
  std::map<std::array<Rational, 9>, int> rotation_order;
  for (const Builder& b : workers)
    for (const RigidMotion& m : b.rotation_table) rotation_order.emplace(m.R, 0);
  std::vector<const std::array<Rational, 9>*> rotation_of;
  for (auto& [R, k] : rotation_order) {
    k = static_cast<int>(rotation_of.size());
    rotation_of.push_back(&R);
  }
  // Each worker's (rotation, translation) -> source frames sorted by the global key, on the
  // threads; then merged in that order, the source frames of a motion found twice joined.
  using Found = std::pair<const std::pair<int, Vec3>, std::vector<int>>;
  struct Sorted {
    std::vector<int> global;  // local rotation id -> global
    std::vector<Found*> entries;
    int rotation(const Found* e) const { return global[e->first.first]; }
  };
  auto found_less = [](const Sorted& s, const Found* a, const Sorted& z, const Found* b) {
    const int ra = s.rotation(a), rb = z.rotation(b);
    return ra != rb ? ra < rb : a->first.second < b->first.second;
  };
  std::vector<Sorted> sorted(workers.size());
  parallel_for(parts, parts, [&](int w) {
    Builder& b = workers[w];
    b.settle_found();
    Sorted& s = sorted[w];
    for (const RigidMotion& m : b.rotation_table) s.global.push_back(rotation_order.at(m.R));
    s.entries.reserve(b.found.size());
    for (Found& e : b.found) s.entries.push_back(&e);
    std::sort(s.entries.begin(), s.entries.end(), [&](const Found* x, const Found* y) { return found_less(s, x, s, y); });
  });
  std::vector<FoundMotion> order;
  {
    std::vector<size_t> at(sorted.size(), 0);
    for (;;) {
      int w = -1;  // the worker with the least next key
      for (int v = 0; v < static_cast<int>(sorted.size()); ++v)
        if (at[v] < sorted[v].entries.size() &&
            (w < 0 || found_less(sorted[v], sorted[v].entries[at[v]], sorted[w], sorted[w].entries[at[w]])))
          w = v;
      if (w < 0) break;
      Found* e = sorted[w].entries[at[w]++];
      const int rotation = sorted[w].rotation(e);
      if (!order.empty() && order.back().rotation == rotation && *order.back().t == e->first.second)
        order.back().sources->insert(order.back().sources->end(), e->second.begin(), e->second.end());
      else
        order.push_back({rotation, &e->first.second, &e->second});
    }
  }
  for (const Builder& b : workers) {
    out.alignments += b.alignments;
    out.irrational_alignments += b.irrational;
    out.irrational_unresolved += b.unresolved;
  }
  fill_motions(order, rotation_of, frames, opt.threads, out);
  return out;
}

}  // namespace microtiles
