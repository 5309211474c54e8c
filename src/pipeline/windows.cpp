// P_T per motion on a sheet (SPEC §2.5-2.6): window regions, their erosions by Δ ⊕ B_r, and the
// plans that order them.
#include "pipeline/engine.hpp"

namespace microtiles::pipeline {

// The border of S ∩ q as a sorted list of (plane normal, (d, side, 0), a, b): directed edges a -> b
// with S ∩ q on their left seen from the canonical normal, collinear runs merged. Two boxes hold
// congruent pieces of S under T exactly when T maps one list onto the other; it does not depend on
// the triangulation.
const LocalBorder& Engine::local_border(const Box3& q) {
  if (const LocalBorder* known = shapes_.find(q)) return *known;
  std::map<SheetKey, std::vector<std::array<P2, 3>>> by_sheet;
  for (int f : index_.grid->query(q)) {
    const int side = opt_.oriented ? F_.face_side[f] : 0;
    const PlaneChart& ch = sheets_[sheet_of_face(f)].chart;
    by_sheet[{F_.face_plane[f], side}].push_back({ch.to2d(index_.tris[f][0]), ch.to2d(index_.tris[f][1]), ch.to2d(index_.tris[f][2])});
  }
  std::vector<std::array<Vec3, 4>> out;
  for (auto& [key, tris] : by_sheet) {
    const Sheet& sheet = sheets_[index_.sheet_index.at(key)];
    const PlaneChart& ch = sheet.chart;
    const ChartBox b = chart_box(tris);
    const auto qs = box_section(ch, q, b.lo, b.hi);
    if (qs.empty()) continue;
    // Directed border edges in the chart, S ∩ q on their left, straight runs merged: from the
    // faces cut to q where they do not overlap (shared pieces cancel), else by polygon sets.
    std::vector<std::pair<P2, P2>> edges;
    if (!sheet.faces_disjoint || !union_border(pieces_in(qs, tris), &edges)) {
      edges.clear();
      RatPolygonSet reg = RatPolygonSet::from_triangles(tris);
      reg.intersect(RatPolygonSet::from_convex(qs));
      edges = reg.boundary_edges();  // between corners: straight runs are one edge
    }
    const bool flip = sgn(dot(cross(ch.ea, ch.eb), ch.plane.n)) < 0;
    for (const auto& [a2, b2] : edges) {
      Vec3 a = ch.to3d(a2), e = ch.to3d(b2);
      if (flip) std::swap(a, e);
      out.push_back({ch.plane.n, Vec3(ch.plane.d, Rational(key.side), 0), a, e});
    }
  }
  std::sort(out.begin(), out.end());  // lexicographic on (normal, (d, side, 0), a, b)
  return shapes_.insert(q, std::move(out));
}

const LocalBorder* LocalShapes::find(const Box3& q) {
  std::lock_guard<std::mutex> lock(border_mutex_);
  auto hit = borders_.find(q);
  return hit == borders_.end() ? nullptr : &hit->second;
}

const LocalBorder& LocalShapes::insert(const Box3& q, std::vector<std::array<Vec3, 4>> edges) {
  // The shape: the border relative to the box's lower corner, with the box's size.
  std::vector<std::array<Vec3, 4>> rel;
  rel.reserve(edges.size() + 1);
  rel.push_back({q.hi - q.lo, Vec3(), Vec3(), Vec3()});
  append_relative(edges, q.lo, rel);
  std::lock_guard<std::mutex> lock(border_mutex_);
  const int shape = shapes_.emplace(std::move(rel), static_cast<int>(shapes_.size())).first->second;
  return borders_.emplace(q, LocalBorder{std::move(edges), shape}).first->second;
}

int LocalShapes::pullback_id(int rotation, const LocalBorder& dst, const RigidMotion& T, const Vec3& corner) {
  const std::array<int, 2> key{rotation, dst.shape};
  {
    std::lock_guard<std::mutex> lock(pullback_mutex_);
    auto known = pullback_of_.find(key);
    if (known != pullback_of_.end()) return known->second;
  }
  std::vector<std::array<Vec3, 4>> rel;
  append_relative(moved_border(T.inverse(), dst.edges), corner, rel);
  std::lock_guard<std::mutex> lock(pullback_mutex_);
  const int id = pullback_ids_.emplace(std::move(rel), static_cast<int>(pullback_ids_.size())).first->second;
  pullback_of_.emplace(key, id);
  return id;
}

bool LocalShapes::carries_onto(const RigidMotion& T, const std::array<int, 3>& key, const LocalBorder& src,
                               const LocalBorder& dst) {
  {
    std::lock_guard<std::mutex> lock(clean_mutex_);
    auto known = clean_shapes_.find(key);
    if (known != clean_shapes_.end()) return known->second;
  }
  const bool onto = src.edges.size() == dst.edges.size() && moved_border(T, src.edges) == dst.edges;
  std::lock_guard<std::mutex> lock(clean_mutex_);
  clean_shapes_.emplace(key, onto);
  return onto;
}

// Whether Δ ⊕ B_r covers Disc ∩ w, q = w grown by r_up, decided on generators, without conics.
// Disc lies within r of the features of S not parallel to the sheet (else it would be planar) and,
// for each slippage direction d, within r of d's violators (else it would be an extrusion along
// d); slippage() took both sets from S near the sheet. A point x of Disc ∩ w has a witness y in
// such a set with |x - y| < r, and y lies inside q. When the whole set, inside q, lies in the
// closure of Δ, y is a point of Δ and x is eroded. Sufficient only: false means "erode".
bool Engine::delta_covers(const Sheet& sh, const Box3& q, const std::vector<int>& near,
                          const FacesBySheet& by_sheet) const {
  const Vec3& n = sh.chart.plane.n;
  std::vector<int> nonpar, segments;
  for (int f : near) {
    if (!parallel(F_.planes[F_.face_plane[f]].n, n)) nonpar.push_back(f);
    segments.insert(segments.end(), index_.face_edges[f].begin(), index_.face_edges[f].end());
  }
  std::sort(segments.begin(), segments.end());
  segments.erase(std::unique(segments.begin(), segments.end()), segments.end());
  ChartFaces planes(by_sheet);
  // A face f of S lies in Δ inside q when f ∩ q shares no area with T^-1 S on its plane and side
  // (f \ Δ = f ∩ T^-1 S there); where f ∩ q has no area, f misses the inside of q.
  std::map<int, bool> face_known, segment_known;
  auto face_in = [&](int f) {
    auto [known, fresh] = face_known.emplace(f, true);
    if (!fresh) return known->second;
    auto moved = by_sheet.find({F_.planes[F_.face_plane[f]], opt_.oriented ? F_.face_side[f] : 0});
    if (moved == by_sheet.end() || moved->second.second.empty()) return true;
    const PlaneFaces& pf = planes.at(planes.index_of(moved));
    const auto t = in_chart(pf.chart, {index_.tris[f]});
    const ChartBox b = chart_box(t);
    const auto sec = box_section(pf.chart, q, b.lo, b.hi);
    if (sec.empty()) return true;
    return known->second = !triangles_overlap_in(sec, t, pf.moved);
  };
  auto segment_in = [&](int e) {
    auto [known, fresh] = segment_known.emplace(e, true);
    if (fresh) known->second = segment_in_delta(index_.feature_segments[e].first, index_.feature_segments[e].second, q, planes);
    return known->second;
  };
  auto faces_in = [&](const Vec3* d) {
    for (int f : nonpar)
      if ((!d || sgn(dot(F_.planes[F_.face_plane[f]].n, *d)) != 0) && !face_in(f)) return false;
    return true;
  };
  auto segments_in = [&](const Vec3* d) {
    for (int e : segments)
      if ((!d || !parallel(index_.feature_dirs[e], *d)) && !segment_in(e)) return false;
    return true;
  };
  if (faces_in(nullptr) && segments_in(nullptr)) return true;
  // An event point is in the closure of Δ when a feature edge ending there is (inside q).
  auto points_in = [&](const Sheet::SlipDirection& sd) {
    for (const auto& [p, ending] : sd.points)
      if (std::none_of(ending.begin(), ending.end(), segment_in)) return false;
    return true;
  };
  for (const Sheet::SlipDirection& sd : sh.directions)
    if (faces_in(&sd.d) && segments_in(&sd.d) && points_in(sd)) return true;
  return false;
}

// T^-1 S near q as a sorted triangle list, each from its least vertex.
std::vector<std::array<Vec3, 3>> Engine::moved_faces(const RigidMotion& Ti, const RigidMotion& T, const Box3& q) const {
  std::vector<std::array<Vec3, 3>> moved;
  // The winding normal of a moved triangle is det(R) R n, but T carries the outward normal n to
  // R n: an improper T^-1 reverses the winding, so two vertices swap back (SPEC §1, --oriented).
  const bool improper = sgn(Ti.det()) < 0;
  for (int f : index_.grid->query(image_box(q, [&](const Vec3& p) { return T.apply(p); }))) {
    std::array<Vec3, 3> t{Ti.apply(index_.tris[f][0]), Ti.apply(index_.tris[f][1]), Ti.apply(index_.tris[f][2])};
    if (!boxes_meet(triangle_box(t), q)) continue;
    if (improper) std::swap(t[1], t[2]);
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());  // keeps orientation
    moved.push_back(t);
  }
  std::sort(moved.begin(), moved.end());
  return moved;
}

// The rational half of eroding the window w (Sheet::omegas[omega_id]) by T's Δ: the faces of S
// and of T^-1 S near it, the tests that need no conic, and else the exact Δ ⊕ B_r input. Reads
// only what the sheet's plan no longer changes.
void Engine::prepare_erosion(const Sheet& sh, ErosionJob& job) const {
  const Box3& w = job.w;
  const int omega_id = job.omega_id;
  const Box3 q = inflate(w, r_up_);
  if (!job.have_moved) {
    const RigidMotion& T = C_.motions[job.motion];
    job.moved = moved_faces(T.inverse(), T, q);
  }
  // Faces of S and of T^-1 S near q, grouped by sheet.
  FacesBySheet by_sheet;
  const std::vector<int> near = index_.grid->query(q);
  for (int f : near) {
    int side = opt_.oriented ? F_.face_side[f] : 0;
    by_sheet[{F_.planes[F_.face_plane[f]], side}].first.push_back(index_.tris[f]);
  }
  for (auto& t : job.moved) {
    Vec3 nrm = cross(t[1] - t[0], t[2] - t[0]);
    Vec3 c = canonical_direction(nrm);
    int side = opt_.oriented ? (sgn(dot(c, nrm)) > 0 ? 1 : -1) : 0;
    by_sheet[{Plane{c, dot(c, t[0])}, side}].second.push_back(std::move(t));
  }
  job.moved = {};
  // The usual failed candidate first: Δ covers all of S in the window on the sheet's own plane,
  // so the window region (inside S ∩ w) is eroded away without any conic. S ∩ w \ Δ is
  // S ∩ T^-1 S ∩ w there (w lies in q), empty when no face of S and no face of T^-1 S overlap in w.
  // For the part of a window left to compute, both tests below look only at its box (and the
  // features within r of it): they are then more often conclusive.
  const Box3* part_box = job.part ? &job.part_box : nullptr;
  const std::pair<Plane, int> own{sh.chart.plane, sh.key.side};
  {
    auto it = by_sheet.find(own);
    const std::vector<P2> sec =
        job.part ? box_section(sh.chart, box_meet(w, *part_box), sh.lo, sh.hi) : std::move(job.section);
    if (it != by_sheet.end() && !triangles_overlap_in(sec, in_chart(sh.chart, it->second.first),
                                                      in_chart(sh.chart, it->second.second))) {
      job.nothing_left = true;
      return;
    }
  }
  if (routes_.generator_covering && delta_covers(sh, job.part ? box_meet(q, inflate(*part_box, r_up_)) : q, near, by_sheet)) {
    job.nothing_left = job.covered = true;
    return;
  }
  NearInput& in = job.in;
  for (auto& [key, ab] : by_sheet) {
    // Δ ∩ q = (S ∩ q) Δ (T^-1 S ∩ q): faces of both cancel, and the rest are cut to q first
    // (everything farther than r from w does not matter), which keeps the polygon sets small.
    drop_common(ab.first, ab.second, index_.faces_disjoint);
    if (ab.first.empty() && ab.second.empty()) continue;
    PlaneChart ch(key.first);
    const auto mine = in_chart(ch, ab.first), moved = in_chart(ch, ab.second);
    ChartBox b = chart_box(mine.empty() ? moved : mine);
    if (!mine.empty() && !moved.empty()) b = b.join(chart_box(moved));
    const auto qs = box_section(ch, q, b.lo, b.hi);
    if (qs.empty()) continue;
    auto union_of = [&](const std::vector<std::array<P2, 3>>& tris) {
      return index_.faces_disjoint ? RatPolygonSet::from_disjoint_convex(pieces_in(qs, tris))
                             : RatPolygonSet::from_polygons(pieces_in(qs, tris));
    };
    RatPolygonSet D = union_of(mine.empty() ? moved : mine);
    if (!mine.empty() && !moved.empty()) D.symmetric_difference(union_of(moved));
    if (D.empty()) continue;
    // In a canonical order (each triangle from its least vertex, edges from their least end), so
    // that one Δ gives one cache key however its arrangement was built.
    std::vector<std::array<Vec3, 3>> tris;
    for (const auto& t : D.triangles()) {
      std::array<Vec3, 3> t3{ch.to3d(t[0]), ch.to3d(t[1]), ch.to3d(t[2])};
      std::rotate(t3.begin(), std::min_element(t3.begin(), t3.end()), t3.end());  // keeps orientation
      tris.push_back(std::move(t3));
    }
    std::sort(tris.begin(), tris.end());
    for (auto& t : tris) in.prisms.push_back({key.first, std::move(t)});
    // Border edges on the faces of q come from the clipping; they are at distance >= r_up >= r
    // from w, so their open r-neighbourhoods miss w: skip them.
    const size_t first_segment = in.segments.size();
    for (const auto& [a, b] : D.boundary_edges()) {
      Vec3 A = ch.to3d(a), B = ch.to3d(b);
      bool on_q = false;
      for (int k = 0; k < 3; ++k)
        if ((A[k] == q.lo[k] && B[k] == q.lo[k]) || (A[k] == q.hi[k] && B[k] == q.hi[k])) on_q = true;
      if (B < A) std::swap(A, B);
      if (!on_q) in.segments.emplace_back(std::move(A), std::move(B));
    }
    std::sort(in.segments.begin() + first_segment, in.segments.end());
  }
  if (!in.prisms.empty() || !in.segments.empty())
    job.key = std::to_string(omega_id) + (job.part ? "p#" : "#") + near_key(in);
}

// Disc ∩ W \ (Δ ⊕ B_r) for a prepared job: kCleanWindow when S and T^-1 S agree near the window,
// -1 when nothing is left, else an id into Sheet::eroded (shared by every motion with the same
// exact Δ).
int Engine::finish_erosion(Sheet& sh, ErosionJob& job) {
  const int omega_id = job.omega_id;
  if (job.nothing_left) {
    sh.covered_windows += job.covered;
    return -1;
  }
  if (job.key.empty()) return kCleanWindow;
  auto known = sh.windows.eroded_ids.find(job.key);
  if (known != sh.windows.eroded_ids.end()) return known->second;
  ++sh.eroded_windows;
  if (!sh.windows.whole[omega_id] && !job.part && !sh.windows.full_omegas.count(omega_id)) {
    ConicRegion full = ConicRegion::from_rational(RatPolygonSet::from_convex(sh.windows.sections[omega_id]));
    full.intersect(sh.discrete);
    sh.windows.full_omegas.emplace(omega_id, std::move(full));
  }
  ConicRegion omega = sh.windows.whole[omega_id] || job.part ? sh.windows.omegas[omega_id] : sh.windows.full_omegas.at(omega_id);
  {
    ChartBox b = chart_box(sh.windows.sections[omega_id]);
    if (job.part) omega.outer_box(&b.lo, &b.hi);  // a smaller box
    omega.subtract_near(sh.chart, job.in, opt_.r2, b.lo, b.hi, &job.w);
  }
  int id = -1;
  if (!omega.empty()) {
    id = static_cast<int>(sh.windows.eroded.size());
    sh.windows.eroded.push_back(std::move(omega));
    sh.windows.eroded_omega.push_back(omega_id);
  }
  sh.windows.eroded_ids.emplace(std::move(job.key), id);
  return id;
}

// The outcome `src` of a window with corner src_o, moved to the congruent window omega_id with
// corner o (the in-plane shift o - src_o): a new eroded region when src is one.
int Engine::translated_outcome(Sheet& sh, int src, const Vec3& src_o, const Vec3& o, int omega_id) {
  ++sh.translated;
  if (src < 0) return src;
  const P2 a = sh.chart.to2d(src_o), b = sh.chart.to2d(o);
  return add_outcome(sh, sh.windows.eroded[src].translated(b.u - a.u, b.v - a.v), omega_id);
}

// A new eroded region, an outcome of the whole window omega_id, cut to the part of it left when
// that is not all of it (Sheet::WindowCaches::omegas); -1 when nothing is left.
int Engine::add_outcome(Sheet& sh, ConicRegion region, int omega_id) {
  if (!sh.windows.whole[omega_id]) {
    region.intersect(sh.windows.omegas[omega_id]);
    if (region.empty()) return -1;
  }
  sh.windows.eroded.push_back(std::move(region));
  sh.windows.eroded_omega.push_back(omega_id);
  return static_cast<int>(sh.windows.eroded.size()) - 1;
}

// The sheet that motion m carries `sheet` onto, -1 when its image plane holds no sheet. The
// image plane is c . x = c . R o + c . t: all but the last term depend on the rotation only.
int Engine::image_sheet(int sheet, int m) {
  Sheet::RotatedPlane& rp = sheets_[sheet].rotated[table_->rotation_id(m)];
  if (!rp.known) rp = rotated_plane(sheets_[sheet], C_.motions[m]);
  return image_sheet(sheet, m, rp);
}

Sheet::RotatedPlane Engine::rotated_plane(const Sheet& sh, const RigidMotion& T) {
  Sheet::RotatedPlane rp;
  const Vec3 n2 = T.rotate(sh.chart.plane.n);
  rp.c = canonical_direction(n2);
  rp.sign = sgn(dot(rp.c, n2));  // n2 = s c with s of this sign
  rp.offset = dot(rp.c, T.rotate(sh.chart.o));
  rp.known = true;
  return rp;
}

int Engine::image_sheet(int sheet, int m, const Sheet::RotatedPlane& rp) const {
  const Sheet& sh = sheets_[sheet];
  const RigidMotion& T = C_.motions[m];
  auto it = index_.plane_index.find(Plane{rp.c, rp.offset + dot(rp.c, T.t)});
  if (it == index_.plane_index.end()) return -1;
  auto image = index_.sheet_index.find({it->second, opt_.oriented ? (rp.sign * sh.key.side) : 0});
  return image == index_.sheet_index.end() ? -1 : image->second;
}

// P_T restricted to the discrete region of a sheet and to the windows of T; `target` is
// image_sheet(sheet, m). With `landing`, T x for x in the part left lies in that box whenever
// T is in F_o(x) (see overlay()): windows whose image misses it are skipped.
void Engine::collect_windows(int m, int sheet, int target, const Box3* landing, SheetPlan& plan) {
  if (target < 0) return;  // T must carry the sheet onto a sheet of S
  Sheet& sh = sheets_[sheet];
  const RigidMotion& T = C_.motions[m];
  // Cluster overlapping windows.
  std::vector<Box3> boxes;
  for (int w : C_.windows[m])
    if (boxes_meet(C_.window_boxes[w], sh.box)) boxes.push_back(C_.window_boxes[w]);
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t i = 0; i < boxes.size() && !changed; ++i)
      for (size_t j = i + 1; j < boxes.size(); ++j)
        if (boxes_meet(boxes[i], boxes[j])) {
          boxes[i] = merge(boxes[i], boxes[j]);
          boxes.erase(boxes.begin() + j);
          changed = true;
          break;
        }
  }
  const bool permutes_axes = T.is_signed_permutation();
  for (const Box3& w : boxes) {
    if (landing) {
      // Only the part of w in the box of the part left matters.
      if (!sh.carried.remaining_box || !boxes_meet(w, *sh.carried.remaining_box)) continue;
      const Box3 part = box_meet(w, *sh.carried.remaining_box);
      if (!boxes_meet(image_box(part, [&](const Vec3& p) { return T.apply(p); }), *landing)) continue;
    }
    auto cached = sh.windows.omega_ids.find(w);
    if (cached == sh.windows.omega_ids.end()) {
      auto section = box_section(sh.chart, w, sh.lo, sh.hi);
      ConicRegion omega;
      bool whole = true;
      if (!section.empty()) {
        // The part left to compute (all of Disc without carried cells) in the window, cut from the
        // connected parts that meet it (far cheaper than one cut of the whole region); whether
        // it is all of Disc ∩ W (only those outcomes move to congruent windows).
        const ConicRegion square = ConicRegion::from_rational(RatPolygonSet::from_convex(section));
        const ChartBox sb = chart_box(section);
        std::vector<ConicRegion> bits;
        for (const auto& [box, part] : sh.windows.parts)
          if (box.interiors_meet(sb)) {
            bits.push_back(square);
            bits.back().intersect(part);
            if (bits.back().empty()) bits.pop_back();
          }
        if (bits.size() == 1) {
          omega = std::move(bits[0]);
        } else if (!bits.empty()) {
          std::vector<const ConicRegion*> ptrs;
          for (const ConicRegion& b : bits) ptrs.push_back(&b);
          omega.join_all(ptrs);
        }
        for (const auto& [box, cell] : sh.windows.known_boxes)
          if (whole && !omega.empty() && box.interiors_meet(sb) && square.do_intersect(*cell)) whole = false;
        if (ChartBox pb; !whole && omega.outer_box(&pb.lo, &pb.hi))
          sh.windows.part_boxes.emplace(static_cast<int>(sh.windows.omegas.size()), space_box(sh.chart, pb));
      }
      sh.windows.live.push_back(!omega.empty());
      sh.windows.whole.push_back(whole);
      cached = sh.windows.omega_ids.emplace(w, static_cast<int>(sh.windows.omegas.size())).first;
      sh.windows.omegas.push_back(std::move(omega));
      sh.windows.sections.push_back(std::move(section));
      sh.windows.reaches.push_back(inflate(w, r_up_));
    }
    const int omega_id = cached->second;
    if (!sh.windows.live[omega_id]) continue;
    plan.queries.push_back({m, omega_id, w, sh.windows.reaches[omega_id], permutes_axes});
  }
}

void Engine::query_window(SheetPlan::Query& query) {
  const RigidMotion& T = C_.motions[query.m];
  const Box3& q = query.reach;
  // Fast exact test: when T carries S ∩ q onto S ∩ T(q) (T(q) is a box for axis-permuting T),
  // S and T^-1 S agree near w and P_T ∩ w is the whole window region. Whether it does depends
  // only on the rotation and the two shapes; T^-1 S ∩ q, hence the window's outcome, only on
  // the window and the pull-back of S ∩ T(q).
  if (query.permutes_axes) {
    const Vec3 a = T.apply(q.lo), b = T.apply(q.hi);
    const LocalBorder& src = local_border(q);
    const LocalBorder& dst = local_border(merge(Box3{a, a}, Box3{b, b}));
    const int rotation = table_->rotation_id(query.m);
    if (shapes_.carries_onto(T, {rotation, src.shape, dst.shape}, src, dst)) {
      query.clean = true;
      return;
    }
    query.pullback = shapes_.pullback_id(rotation, dst, T, q.lo);
    query.around = local_border(inflate(query.w, 2 * r_up_)).shape;
    return;
  }
  // T^-1 S near q as a sorted triangle list: a sound key for any other T, cheaper than Δ (and
  // the erosion needs these faces anyway).
  query.moved = moved_faces(T.inverse(), T, q);
  query.key = std::to_string(query.omega_id) + "@";
  for (const auto& t : query.moved)
    for (const Vec3& v : t) append(query.key, v);
}

void Engine::plan_window(Sheet& sh, SheetPlan::Query& query, SheetPlan& plan) {
  const int m = query.m, omega_id = query.omega_id;
  const Box3& w = query.w;
  const Box3& q = sh.windows.reaches[omega_id];
  SheetPlan::Motion& result = plan.motions.back();
  if (query.clean) {
    result.clean.push_back(omega_id);
    return;
  }
  // Otherwise the exact T^-1 S ∩ q names the outcome: many motions bring the same faces here.
  if (query.pullback >= 0) {
    const std::array<int, 2> window_key{omega_id, query.pullback};
    auto known = sh.windows.pullback_outcomes.find(window_key);
    if (known == sh.windows.pullback_outcomes.end()) {
      // The outcome depends on the window only through S near it (within 2 r_up), the sheet's
      // offset and the pull-back, all relative to q's corner: congruent windows get translates
      // of the whole window's outcome. A window of which only a part is left is eroded in that
      // part alone, unless its shape was seen before (then it repeats: erode it whole once) or
      // shapes have kept repeating on this sheet.
      const Sheet::WindowCaches::WindowShape shape{w.hi - w.lo, sh.chart.plane.d - dot(sh.chart.plane.n, q.lo),
                                                   query.around, query.pullback};
      auto seen = sh.windows.window_shapes.find(shape);
      const bool whole = sh.windows.whole[omega_id];
      int step;
      const bool repeated = seen != sh.windows.window_shapes.end();
      if (repeated && seen->second.first == kSeenInPart) ++sh.windows.repeats_in_part;
      const bool part_first = sh.windows.repeats_in_part < 4 || 4 * sh.windows.repeats_in_part <= sh.windows.seen_in_part;
      if (repeated && seen->second.first != kSeenInPart) {
        step = plan.translate(seen->second.first, seen->second.second, q.lo, omega_id);
      } else if (whole || repeated || !part_first) {
        const int eroded = plan.erode(sh.windows, omega_id, w, false, m);  // the whole window
        sh.windows.window_shapes.insert_or_assign(shape, std::make_pair(eroded, q.lo));
        step = whole ? eroded : plan.cut(eroded, omega_id);
      } else {
        step = plan.erode(sh.windows, omega_id, w, true, m);
        sh.windows.window_shapes.emplace(shape, std::make_pair(kSeenInPart, q.lo));
        ++sh.windows.seen_in_part;
      }
      known = sh.windows.pullback_outcomes.emplace(window_key, step).first;
    }
    result.windows.emplace_back(omega_id, known->second);
    return;
  }
  auto known = sh.windows.window_outcomes.find(query.key);
  if (known == sh.windows.window_outcomes.end())
    known = sh.windows.window_outcomes.emplace(std::move(query.key), plan.erode(sh.windows, omega_id, w, !sh.windows.whole[omega_id], m, &query.moved)).first;
  result.windows.emplace_back(omega_id, known->second);
}

// The sheet's motions in order (overlay() says which are skipped): their live windows
// (collect_windows), what each needs from S (query_window, on any idle thread as soon as it is
// collected) and the erosions they need (plan_window, in order), published to `prepare` as they
// are planned. Returns the skipped count.
long long Engine::plan_windows(int sheet, SheetPlan& plan, TaskBatch& prepare) {
  Sheet& sh = sheets_[sheet];
  long long pruned = 0;
  {
    constexpr size_t kAhead = 4096;  // queries of other motions hold faces and keys: bound them
    StableVector<SheetPlan::Query>& queries = plan.queries;
    TaskBatch batch(queries.capacity(), [&](size_t k) { query_window(queries[k]); }, kAhead, 0);
    HelpBoard::Posted posted(help_, &batch);
    size_t planned = 0;
    auto plan_next = [&] {
      batch.wait_for(planned);
      SheetPlan::Query& query = queries[planned++];
      if (plan.motions.empty() || plan.motions.back().m != query.m) plan.motions.push_back({query.m, {}, {}});
      plan_window(sh, query, plan);
      query = {};
      prepare.publish(plan.jobs.size());
    };
    // Under --reflections the prune drops motions of F_o on the courthouse (its L-corners lose a
    // quarter disc to a piece with 8 of their 32 motions; the carried cells alone are right):
    // its invariant is not shown for improper motions, so they are all tested there.
    const bool prune = !opt_.reflections && !carry_.offered.empty() && !carry_.offer_incomplete[sheet];
    for (int m : sheet_motions_[sheet]) {
      check_stop();  // on the sheet's own thread; Posted retires the batch before it unwinds
      const int target = image_sheet(sheet, m);
      if (prune && target >= 0 && carry_.offered[sheet][target]) {
        ++pruned;
        continue;
      }
      const Box3* landing = nullptr;
      // (The family first: sheets of other families may be written on other threads.)
      if (prune && target >= 0 &&
          (target == sheet || (carry_.family_root[target] == carry_.family_root[sheet] && !sheets_[target].computed))) {
        Sheet& tb = sheets_[target];
        update_remaining(tb);
        if (!tb.carried.remaining_box) {
          ++pruned;
          continue;
        }
        landing = &*tb.carried.remaining_box;
      }
      collect_windows(m, sheet, target, landing, plan);
      batch.publish(plan.queries.size());
      // Plan what the helpers have done; with too many waiting (they hold memory), catch up.
      while (planned < plan.queries.size() && (batch.done(planned) || plan.queries.size() - planned > kAhead))
        plan_next();
    }
    while (planned < plan.queries.size()) plan_next();
  }
  plan.queries = StableVector<SheetPlan::Query>();
  return pruned;
}

// The plan's steps in order: the rational halves of its erosions (`prepare`, on any idle thread
// ahead of this one), the conic halves, translates and cuts here. P_T of each motion, by its
// window ids -> the motions with that P_T.
std::map<MotionRegion, std::vector<int>> Engine::run_plan(Sheet& sh, SheetPlan& plan, TaskBatch& batch) {
  std::vector<int> outcome(plan.steps.size());
  for (size_t k = 0; k < plan.steps.size(); ++k) {
    check_stop();
    const SheetPlan::Step& step = plan.steps[k];
    switch (step.kind) {
      case SheetPlan::Kind::Erode: {
        const auto asked = Clock::now();
        batch.wait_for(step.arg);
        const auto ready = Clock::now();
        plan.waited_seconds += std::chrono::duration<double>(ready - asked).count();
        outcome[k] = finish_erosion(sh, plan.jobs[step.arg]);
        plan.conic_seconds += since(ready);
        plan.jobs[step.arg] = {};
        break;
      }
      case SheetPlan::Kind::Translate:
        outcome[k] = translated_outcome(sh, outcome[step.arg], step.src_o, step.o, step.omega_id);
        break;
      case SheetPlan::Kind::Cut: {
        const int src = outcome[step.arg];
        outcome[k] = src >= 0 ? add_outcome(sh, sh.windows.eroded[src], step.omega_id) : src;
        break;
      }
    }
  }
  std::map<MotionRegion, std::vector<int>> groups;
  for (const SheetPlan::Motion& pm : plan.motions) {
    MotionRegion mr{pm.clean, {}};
    for (const auto& [omega_id, step] : pm.windows) {
      if (outcome[step] == kCleanWindow) mr.clean.push_back(omega_id);
      if (outcome[step] >= 0) mr.eroded.push_back(outcome[step]);
    }
    for (auto* ids : {&mr.clean, &mr.eroded}) {
      std::sort(ids->begin(), ids->end());
      ids->erase(std::unique(ids->begin(), ids->end()), ids->end());
    }
    if (!mr.clean.empty() || !mr.eroded.empty()) groups[mr].push_back(pm.m);
  }
  return groups;
}

}  // namespace microtiles::pipeline
