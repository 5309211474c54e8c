// Stage 3 of the voxel method (voxel.cpp): the exact engine's candidate motions, pruned as in
// App. B (see prune_candidates).
#include "voxel/voxel_engine.hpp"

namespace microtiles::voxel {

namespace {

// Exact squared distance between segments [p0,p1] and [q0,q1] (as the candidate generator's).
Rational clamp01(const Rational& x) { return x < 0 ? Rational(0) : (x > 1 ? Rational(1) : x); }
Rational segment_distance2(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const Vec3 u = p1 - p0, v = q1 - q0, w = p0 - q0;
  const Rational a = dot(u, u), b = dot(u, v), c = dot(v, v), d = dot(u, w), e = dot(v, w);
  const Rational den = a * c - b * b;
  auto at = [&](const Rational& s, const Rational& t) { return norm2((p0 + s * u) - (q0 + t * v)); };
  if (sgn(den) != 0) {
    const Rational s = (b * e - c * d) / den, t = (a * e - b * d) / den;
    if (s >= 0 && s <= 1 && t >= 0 && t <= 1) return at(s, t);
  }
  Rational best = -1;
  for (int k = 0; k < 2; ++k) {  // otherwise the minimum lies on the border of the parameter square
    const Rational x(k);
    for (const Rational& dd : {at(x, clamp01((b * x + e) / c)), at(clamp01((b * x - d) / a), x)})
      if (best < 0 || dd < best) best = dd;
  }
  return best;
}

bool on_triangle(const Vec3& x, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = cross(b - a, c - a);
  if (sgn(dot(n, x - a)) != 0) return false;
  return sgn(dot(cross(b - a, x - a), n)) >= 0 && sgn(dot(cross(c - b, x - b), n)) >= 0 &&
         sgn(dot(cross(a - c, x - c), n)) >= 0;
}

enum Verdict : uint8_t { Keep, CornerFails, LineFails };

}  // namespace

// A frame of the candidate generator (SPEC §2.3), rebuilt for the App. B pruning: the generator
// reports motions, not the frames that produced them. kind 0: two lines (anchor: the midpoint of
// their common perpendicular), 1: a line and a plane patch (their intersection), 2: three patches
// (their common point); u: the ordered directions (lines, then normals, signed under --oriented).
struct CandidateFrame {
  int kind = 0;
  Vec3 anchor;
  std::array<Vec3, 3> u;
  int dirs = 2;
  std::array<int, 2> line{-1, -1};
};

// An anchor of frames, with those of its frames that are sources (one ordering of each element
// set) and whether it is a corner (a point of |S|).
struct Source {
  Vec3 anchor;
  Idx cube;
  bool corner = false;
  std::vector<int> frames;
};

struct PruneContext {
  std::vector<CandidateFrame> frames;
  std::vector<char> source;  // one ordering of each element set (every target ordering is tried)
  std::map<Vec3, std::vector<int>> at;  // anchor -> frames there
  std::vector<Rational> anchor_x;  // a cheap first filter before the exact lookup of T(a)
  std::vector<Source> sources;
  std::vector<Idx> ball;  // cube offsets at squared distance < (r/h)^2
  // Frames by kind and directions up to sign: A and B can be aligned by R only if R carries A's
  // class onto B's.
  std::map<std::array<Vec3, 4>, int> direction_class;
  std::vector<int> frame_class;
  static std::array<Vec3, 4> class_key(int kind, const std::array<Vec3, 3>& u, int dirs) {
    std::array<Vec3, 4> key{Vec3(kind, 0, 0), Vec3(), Vec3(), Vec3()};
    for (int k = 0; k < dirs; ++k) key[k + 1] = canonical_direction(u[k]);
    return key;
  }
  int add_class(int kind, const std::array<Vec3, 3>& u, int dirs) {
    const std::array<Vec3, 4> key = class_key(kind, u, dirs);
    auto it = direction_class.find(key);
    if (it == direction_class.end())
      it = direction_class.emplace(key, static_cast<int>(direction_class.size())).first;
    return it->second;
  }
  int class_of(int kind, const std::array<Vec3, 3>& u, int dirs) const {
    auto it = direction_class.find(class_key(kind, u, dirs));
    return it == direction_class.end() ? -1 : it->second;
  }
};

// What depends on the rotation R of a chunk of motions alone: rotated anchors and frame directions.
struct RotatedFrames {
  std::vector<Vec3> rotated_anchor;
  std::vector<int> rotated_class;
  std::vector<std::array<Vec3, 3>> rotated_u;
};

// App. B: "We discard duplicate transformations, and those that map corner points that are not
// r-symmetric. If a transformation matches two line features, we only consider it as a valid
// candidate if all 1-slippable voxels along the shorter feature are mapped to symmetric
// (1-slippable) voxels along the longer feature." A motion T is attributed the frame pairs (A, B)
// it aligns: T maps A's anchor onto B's, A's ordered directions onto B's (normals with their sign
// under --oriented), and each line of A onto B's partner line with a piece of positive length.
// A pair is valid when
//  (a) A's anchor, if it is a corner (a point of |S|), has its cube r-symmetric under T: no
//      mismatch cube (the annotation's own test) at squared cube distance < (r/h)^2; and
//  (b) for each line pair (L, L') of the frames, with S the shorter and G the longer (S = L when
//      equally long), every extrusion cube along S is carried by T (by T^-1 when S = L') onto an
//      extrusion cube along G; off the lattice onto one in the 3x3x3 block around the rounded
//      image, the annotation's tolerance. "Along" a line: the cube's centre is within r of it,
//      i.e. the line is one of those its slippage was decided by, so the test reads the same
//      neighbourhoods as the extrusion classes.
// T is kept when some pair is valid (a duplicate is one motion: any of its frames may vouch for
// it), and when no pair is found (nothing to judge). An anchor off the surface (skew lines, a line
// meeting a plane outside its faces) is no corner point, so only (b) applies to its frames.
// Not sound in general, like the paper: a corner's r-ball may see features that the points T
// serves do not, and then T is lost there; --no-prune keeps every motion.
VoxelPruning VoxelEngine::prune_candidates() {
  VoxelPruning out;
  out.generated = static_cast<int>(C_.motions.size());
  const auto& L = F_.lines;
  PruneContext ctx;
  candidate_frames(ctx);
  frame_sources(ctx);
  line_cubes_.assign(L.size(), {});
  for (int ci = 0; ci < static_cast<int>(slip_.size()); ++ci)
    if (slip_[ci].kind == CubeKind::Extrusion)
      for (int l : slip_[ci].lines) line_cubes_[l].push_back(ci);
  for (const CandidateFrame& f : ctx.frames) ctx.frame_class.push_back(ctx.add_class(f.kind, f.u, f.dirs));

  const int nm = static_cast<int>(C_.motions.size());
  std::vector<uint8_t> verdict(nm, Keep);
  // The generator's motions come sorted by rotation: what depends on R alone (rotated anchors and
  // frame directions) is computed once per chunk of motions with one R.
  std::vector<std::pair<int, int>> chunks;
  for (int m = 1; m < nm; ++m)
    if (chunks.empty() || C_.motions[m].R != C_.motions[m - 1].R || m - chunks.back().first >= 64)
      chunks.emplace_back(m, m + 1);
    else
      chunks.back().second = m + 1;
  parallel_for(static_cast<int>(chunks.size()), opt_.threads, [&](int chunk) {
    prune_chunk(ctx, chunks[chunk].first, chunks[chunk].second, verdict);
  });
  CandidateSet kept;
  for (int m = 0; m < nm; ++m) {
    if (verdict[m] == CornerFails) ++out.corner;
    if (verdict[m] == LineFails) ++out.line;
    if (verdict[m] != Keep) continue;
    kept.motions.push_back(C_.motions[m]);
    kept.windows.push_back(C_.windows[m]);
  }
  C_.motions.swap(kept.motions);
  C_.windows.swap(kept.windows);
  return out;
}

// The frames of the candidate generator: two lines, a line and a plane patch, three patches.
void VoxelEngine::candidate_frames(PruneContext& ctx) const {
  const auto& L = F_.lines;
  const auto& P = C_.patches;
  const Rational two_r_up = 2 * sqrt_upper(opt_.r2), four_r2 = 4 * opt_.r2;
  auto& frames = ctx.frames;
  auto& source = ctx.source;
  std::vector<Box3> line_box, line_2r;  // a line's box, and grown by 2r: a cheap filter first
  for (const FeatureLine& l : L) {
    line_box.push_back(merge(box_of(l.p), box_of(l.q)));
    line_2r.push_back(inflate(line_box.back(), two_r_up));
  }
  for (int i = 0; i < static_cast<int>(L.size()); ++i)
    for (int j = 0; j < static_cast<int>(L.size()); ++j) {
      if (i == j || !boxes_meet(line_2r[i], line_box[j]) || parallel(L[i].dir, L[j].dir) ||
          segment_distance2(L[i].p, L[i].q, L[j].p, L[j].q) > four_r2)
        continue;
      const Vec3 &u = L[i].dir, &v = L[j].dir, w = L[i].p - L[j].p;
      const Rational a = dot(u, u), b = dot(u, v), c = dot(v, v), d = dot(u, w), e = dot(v, w), den = a * c - b * b;
      CandidateFrame f;
      f.anchor = Rational(1, 2) * ((L[i].p + ((b * e - c * d) / den) * u) + (L[j].p + ((a * e - b * d) / den) * v));
      f.u = {u, v, Vec3()};
      f.line = {i, j};
      frames.push_back(f);
      source.push_back(i < j);
    }
  for (int i = 0; i < static_cast<int>(L.size()); ++i)
    for (const PlanePatch& pp : P) {
      const Plane& pl = F_.planes[pp.plane];
      if (!boxes_meet(line_2r[i], pp.box) || sgn(dot(L[i].dir, pl.n)) == 0 || parallel(L[i].dir, pl.n)) continue;
      CandidateFrame f;
      f.kind = 1;
      f.anchor = L[i].p + ((pl.d - dot(pl.n, L[i].p)) / dot(pl.n, L[i].dir)) * L[i].dir;
      f.u = {L[i].dir, pp.side < 0 ? -pl.n : pl.n, Vec3()};
      f.line = {i, -1};
      frames.push_back(f);
      source.push_back(1);
    }
  std::vector<std::vector<int>> near(P.size());
  for (size_t a = 0; a < P.size(); ++a)
    for (size_t b = 0; b < P.size(); ++b)
      if (a != b && boxes_meet(inflate(P[a].box, two_r_up), P[b].box) &&
          !parallel(F_.planes[P[a].plane].n, F_.planes[P[b].plane].n))
        near[a].push_back(static_cast<int>(b));
  auto normal = [&](int k) { return P[k].side < 0 ? -F_.planes[P[k].plane].n : F_.planes[P[k].plane].n; };
  for (int a = 0; a < static_cast<int>(P.size()); ++a)
    for (int b : near[a])
      for (int c : near[a]) {
        if (b == c || !std::binary_search(near[b].begin(), near[b].end(), c)) continue;
        const Plane &pa = F_.planes[P[a].plane], &pb = F_.planes[P[b].plane], &pc = F_.planes[P[c].plane];
        const Rational det = dot(pa.n, cross(pb.n, pc.n));
        if (sgn(det) == 0) continue;
        CandidateFrame f;
        f.kind = 2;
        f.dirs = 3;
        f.anchor = (1 / det) * (pa.d * cross(pb.n, pc.n) + pb.d * cross(pc.n, pa.n) + pc.d * cross(pa.n, pb.n));
        f.u = {normal(a), normal(b), normal(c)};
        frames.push_back(f);
        source.push_back(a < b && b < c);
      }
}

// The frames by anchor, the sources among them, and the ball of cube offsets within r.
void VoxelEngine::frame_sources(PruneContext& ctx) const {
  const auto& V = scene_.vertices();
  const auto& frames = ctx.frames;
  const auto& source = ctx.source;
  auto& at = ctx.at;
  auto& anchor_x = ctx.anchor_x;
  auto& sources = ctx.sources;
  auto& ball = ctx.ball;
  for (int f = 0; f < static_cast<int>(frames.size()); ++f) at[frames[f].anchor].push_back(f);
  for (const auto& [a, fs] : at) anchor_x.push_back(a.x);
  anchor_x.erase(std::unique(anchor_x.begin(), anchor_x.end()), anchor_x.end());
  for (const auto& [a, fs] : at) {
    Source s;
    s.anchor = a;
    for (int k = 0; k < 3; ++k) s.cube[k] = int(floor_q(grid(a[k], k)).get_si());
    for (int f : fs)
      if (source[f]) s.frames.push_back(f);
    if (s.frames.empty()) continue;
    const int ci = table_.find(s.cube);
    for (int j = ci < 0 ? 0 : tri_start_[ci]; ci >= 0 && j < tri_start_[ci + 1] && !s.corner; ++j) {
      const auto& tr = scene_.triangles()[tri_list_[j]];
      s.corner = on_triangle(a, V[tr[0]], V[tr[1]], V[tr[2]]);
    }
    sources.push_back(std::move(s));
  }
  for (int i = -reach_; i <= reach_; ++i)
    for (int j = -reach_; j <= reach_; ++j)
      for (int k = -reach_; k <= reach_; ++k)
        if (int64_t(i) * i + int64_t(j) * j + int64_t(k) * k < rho2_ceil_) ball.push_back({i, j, k});
  std::stable_sort(ball.begin(), ball.end(), [](const Idx& a, const Idx& b) {  // a mismatch shows early
    return a[0] * a[0] + a[1] * a[1] + a[2] * a[2] < b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
  });
}

// The verdicts of the motions [first, last), which share one rotation.
void VoxelEngine::prune_chunk(const PruneContext& ctx, int first, int last, std::vector<uint8_t>& verdict) const {
  const auto& frames = ctx.frames;
  const auto& sources = ctx.sources;
  RotatedFrames rot;
  auto& rotated_anchor = rot.rotated_anchor;
  auto& rotated_class = rot.rotated_class;
  auto& rotated_u = rot.rotated_u;
  const RigidMotion rotation{C_.motions[first].R, Vec3()};
  for (const Source& s : sources) rotated_anchor.push_back(rotation.rotate(s.anchor));
  rotated_class.assign(frames.size(), -1);
  rotated_u.resize(frames.size());
  for (const Source& s : sources)
    for (int fa : s.frames) {
      for (int k = 0; k < frames[fa].dirs; ++k) rotated_u[fa][k] = rotation.rotate(frames[fa].u[k]);
      rotated_class[fa] = ctx.class_of(frames[fa].kind, rotated_u[fa], frames[fa].dirs);
    }
  for (int m = first; m < last; ++m) {
    const uint8_t v = prune_verdict(ctx, rot, m);
    if (v != Keep) verdict[m] = v;
  }
}

// Keep, or why motion m fails: no frame pair it aligns is valid.
uint8_t VoxelEngine::prune_verdict(const PruneContext& ctx, const RotatedFrames& rot, int m) const {
  const auto& L = F_.lines;
  const auto& frames = ctx.frames;
  const auto& at = ctx.at;
  const auto& anchor_x = ctx.anchor_x;
  const auto& sources = ctx.sources;
  const auto& ball = ctx.ball;
  const auto& frame_class = ctx.frame_class;
  const auto& rotated_anchor = rot.rotated_anchor;
  const auto& rotated_class = rot.rotated_class;
  const auto& rotated_u = rot.rotated_u;
  const RigidMotion& T = C_.motions[m];
  const CubeMap fwd = cube_map(T);
  std::optional<CubeMap> bwd;
  auto corner_symmetric = [&](const Source& s) {
    for (const Idx& d : ball)
      if (mismatch(fwd, {s.cube[0] + d[0], s.cube[1] + d[1], s.cube[2] + d[2]})) return false;
    return true;
  };
  auto lines_match = [&](int la, int lb) {
    const bool forward = norm2(L[la].q - L[la].p) <= norm2(L[lb].q - L[lb].p);
    if (!forward && !bwd) bwd = cube_map(T.inverse());
    const CubeMap& U = forward ? fwd : *bwd;
    const int S = forward ? la : lb, G = forward ? lb : la;
    for (int ci : line_cubes_[S]) {
      const Idx img = U(unpack(keys_[ci]));
      bool ok = along(img, G);
      for (int a = -1; a <= 1 && !ok && !U.lattice; ++a)
        for (int b = -1; b <= 1 && !ok; ++b)
          for (int e = -1; e <= 1 && !ok; ++e) ok = along({img[0] + a, img[1] + b, img[2] + e}, G);
      if (!ok) return false;
    }
    return true;
  };
  // T maps line la onto line lb (same supporting line, overlap of positive length).
  auto onto = [&](int la, int lb) {
    const Vec3 p = T.apply(L[la].p), q = T.apply(L[la].q), &d = L[lb].dir;
    if (!cross(p - L[lb].p, d).is_zero()) return false;
    Rational a0 = dot(p, d), a1 = dot(q, d), b0 = dot(L[lb].p, d), b1 = dot(L[lb].q, d);
    if (a1 < a0) std::swap(a0, a1);
    if (b1 < b0) std::swap(b0, b1);
    return std::max(a0, b0) < std::min(a1, b1);
  };
  // Whether some frame pair T aligns at source si is valid; `aligned`: whether T aligns any.
  bool aligned = false, some_corner_passes = false;
  auto valid_at = [&](size_t si) {
    const Source& s = sources[si];
    if (!std::binary_search(anchor_x.begin(), anchor_x.end(), Rational(rotated_anchor[si].x + T.t.x))) return false;
    auto targets = at.find(rotated_anchor[si] + T.t);
    if (targets == at.end()) return false;
    int corner = -1;  // unknown, 0 fails, 1 passes
    for (int fa : s.frames) {
      const CandidateFrame& A = frames[fa];
      if (rotated_class[fa] < 0) continue;
      for (int fb : targets->second) {
        const CandidateFrame& B = frames[fb];
        if (frame_class[fb] != rotated_class[fa]) continue;
        bool ok = true;
        for (int k = 0; k < A.dirs && ok && opt_.oriented; ++k)
          if (A.kind == 2 || (A.kind == 1 && k == 1)) ok = sgn(dot(rotated_u[fa][k], B.u[k])) > 0;
        for (int k = 0; k < 2 && ok; ++k)
          if (A.line[k] >= 0) ok = onto(A.line[k], B.line[k]);
        if (!ok) continue;
        aligned = true;
        if (s.corner && corner < 0) corner = corner_symmetric(s) ? 1 : 0;
        if (corner == 0) return false;
        some_corner_passes = true;
        bool lines_ok = true;
        for (int k = 0; k < 2 && lines_ok; ++k)
          if (A.line[k] >= 0) lines_ok = lines_match(A.line[k], B.line[k]);
        if (lines_ok) return true;
      }
    }
    return false;
  };
  // Sources in T's windows first (the generating corners lie there; sources are sorted by
  // anchor, so a window's x range is one run), then the rest: the order only saves time.
  auto valid_pair = [&]() {
    std::vector<char> tried(sources.size(), 0);
    for (int wid : C_.windows[m]) {
      const Box3& w = C_.window_boxes[wid];
      auto first = std::lower_bound(sources.begin(), sources.end(), w.lo.x,
                                    [](const Source& s, const Rational& x) { return s.anchor.x < x; });
      for (auto it = first; it != sources.end() && it->anchor.x <= w.hi.x; ++it) {
        const size_t si = it - sources.begin();
        if (tried[si] || it->anchor.y < w.lo.y || it->anchor.y > w.hi.y || it->anchor.z < w.lo.z || it->anchor.z > w.hi.z)
          continue;
        tried[si] = 1;
        if (valid_at(si)) return true;
      }
    }
    for (size_t si = 0; si < sources.size(); ++si)
      if (!tried[si] && valid_at(si)) return true;
    return false;
  };
  if (!valid_pair() && aligned) return some_corner_passes ? LineFails : CornerFails;
  return Keep;
}

}  // namespace microtiles::voxel
