// The checker of `microtiles verify` (SPEC §1 re-derived pointwise; see analysis/verify.cpp for
// the route). Its per-sample checks, sampling and partition are in analysis/verify_checks.cpp.
#pragma once
#include "analysis/verify_support.hpp"
#include "microtiles/verify.hpp"

namespace microtiles::verify_detail {

// ---------------------------------------------------------------------------------------------
// The checker.

struct NearSet {
  std::vector<int> faces, edges;  // within r (squared distance < r²)
};

// The faces of one plane (and outward side under "oriented") near a point.
struct PlaneGroup {
  int plane = -1, side = 0;
  std::vector<int> faces;
};

// D = Reg(π) \ T⁻¹Reg(Tπ) near a point, in π's chart and in 3D.
struct DiffSet {
  bool empty = true;
  std::vector<std::vector<P2>> loops;
  std::vector<std::pair<Vec3, Vec3>> edges;
};

struct Failure {
  VerifyFailure f;
  Vec3 x;
  int instance = -1;
};

class Verifier {
 public:
  // Takes d's motions into its own table (the castle has 136,345).
  Verifier(const Scene& scene, Decomposition& d, const TriangleSoup& soup, const Rational& margin2,
           bool cross_check, VerifyReport& report)
      : scene_(scene), V_(scene.vertices()), T_(scene.triangles()), d_(d), soup_(soup), report_(report) {
    cross_check_ = cross_check;
    r2_ = d.options.r2;
    r_up_ = sqrt_upper(r2_);
    margin2_ = margin2;
    margin_up_ = sqrt_upper(margin2);
    oriented_ = d.options.oriented;
    reflections_ = d.options.reflections;
    F_ = extract_features(scene);
    if (oriented_ && !F_.consistently_oriented)
      throw InputError("the decomposition is \"oriented\" but the mesh is not consistently oriented");
    prepare_scene();
    prepare_tiles();
    for (const RigidMotion& m : d.motions) claimed_id_.push_back(motions_.intern(m));
    std::vector<RigidMotion>().swap(d.motions);
    for (int id = 0; id < motions_.size(); ++id) {
      perm_.push_back(perm_form(motions_[id]));
      if (perm_.back().ok) perm_index_.emplace(perm_.back(), id);
    }
  }

  void run(long long n_samples, uint64_t seed);
  void partition();
  // Worst first: partition problems, then by distance to another instance (a disagreement far
  // from every tile border is no discretisation effect); distances are display doubles.
  void rank_failures() {
    for (size_t k = 0; k < failures_.size() && k < 10000; ++k)
      if (failures_[k].f.sample >= 0)
        failures_[k].f.other_instance_distance = other_instance_distance(failures_[k].x, failures_[k].instance);
    std::stable_sort(failures_.begin(), failures_.end(), [](const Failure& a, const Failure& b) {
      const bool pa = a.f.sample < 0, pb = b.f.sample < 0;
      if (pa != pb) return pa;
      return a.f.other_instance_distance > b.f.other_instance_distance;
    });
  }
  std::vector<Failure>& failures() { return failures_; }

 private:
  // ---- scene
  void prepare_scene() {
    const int nf = int(T_.size());
    for (size_t i = 0; i < F_.planes.size(); ++i) {
      plane_index_.emplace(F_.planes[i], int(i));
      charts_.emplace_back(F_.planes[i]);
    }
    std::vector<DBox> fb;
    for (int f = 0; f < nf; ++f) {
      face_box_.push_back(box_of({&V_[T_[f][0]], &V_[T_[f][1]], &V_[T_[f][2]]}));
      fb.push_back(dbox(face_box_.back()));
    }
    face_grid_.build(fb, r_up_.get_d());
    std::vector<DBox> eb;
    for (const FeatureEdge& e : F_.edges) {
      edge_box_.push_back(box_of({&V_[e.a], &V_[e.b]}));
      eb.push_back(dbox(edge_box_.back()));
    }
    edge_grid_.build(eb, r_up_.get_d());
    for (const FeatureLine& l : F_.lines) line_keys_.insert(line_key(l.p, l.dir));
    // Where a feature line ends or its adjacent faces change (SPEC §1, extrusion): its two ends and
    // every vertex between consecutive edges with different (plane [, side], in-face direction) sets.
    events_.resize(F_.lines.size());
    for (size_t l = 0; l < F_.lines.size(); ++l) {
      const FeatureLine& L = F_.lines[l];
      auto& ev = events_[l];
      ev = {L.p, L.q};
      struct Span {
        Rational lo, hi;
        Vec3 plo, phi;
        std::set<std::pair<int, Vec3>> adjacent;
      };
      std::vector<Span> spans;
      for (int e : L.edges) {
        const FeatureEdge& E = F_.edges[size_t(e)];
        Span s;
        s.plo = V_[E.a];
        s.phi = V_[E.b];
        s.lo = dot(s.plo, L.dir);
        s.hi = dot(s.phi, L.dir);
        if (s.hi < s.lo) {
          std::swap(s.lo, s.hi);
          std::swap(s.plo, s.phi);
        }
        for (int f : E.faces)
          s.adjacent.insert({oriented_ ? 2 * F_.face_plane[f] + (F_.face_side[f] > 0) : F_.face_plane[f],
                             in_face_direction(scene_, E, f)});
        spans.push_back(std::move(s));
      }
      std::sort(spans.begin(), spans.end(), [](const Span& a, const Span& b) { return a.lo < b.lo; });
      for (size_t k = 1; k < spans.size(); ++k) {
        if (spans[k].lo != spans[k - 1].hi) {  // a gap or an overlap: both places are events
          ev.push_back(spans[k - 1].phi);
          ev.push_back(spans[k].plo);
        } else if (spans[k].adjacent != spans[k - 1].adjacent) {
          ev.push_back(spans[k].plo);
        }
      }
    }
    double area = 0;
    for (int f = 0; f < nf; ++f)
      area += std::sqrt(norm2(cross(V_[T_[f][1]] - V_[T_[f][0]], V_[T_[f][2]] - V_[T_[f][0]])).get_d()) / 2;
    report_.area_scene = area;
  }

  NearSet near(const Vec3& y) const {
    NearSet s;
    const DBox q = dbox_around(y, r_up_);
    const Box ball{y - Vec3(r_up_, r_up_, r_up_), y + Vec3(r_up_, r_up_, r_up_)};
    face_grid_.query(q, [&](int f) {
      if (!boxes_meet(ball, face_box_[size_t(f)])) return;
      const Plane& P = F_.planes[size_t(F_.face_plane[f])];
      const Rational h = dot(P.n, y) - P.d;
      if (h * h >= r2_ * norm2(P.n)) return;  // the plane alone is too far
      if (dist2_point_triangle(y, V_[T_[f][0]], V_[T_[f][1]], V_[T_[f][2]]) < r2_) s.faces.push_back(f);
    });
    edge_grid_.query(q, [&](int e) {
      if (!boxes_meet(ball, edge_box_[size_t(e)])) return;
      if (dist2_point_segment(y, V_[F_.edges[size_t(e)].a], V_[F_.edges[size_t(e)].b]) < r2_) s.edges.push_back(e);
    });
    std::sort(s.faces.begin(), s.faces.end());
    std::sort(s.edges.begin(), s.edges.end());
    return s;
  }

  int side_key(int f) const { return oriented_ ? F_.face_side[f] : 0; }

  std::vector<PlaneGroup> groups(const std::vector<int>& faces) const {
    std::map<std::pair<int, int>, std::vector<int>> g;
    for (int f : faces) g[{F_.face_plane[f], side_key(f)}].push_back(f);
    std::vector<PlaneGroup> out;
    for (auto& [k, v] : g) out.push_back({k.first, k.second, std::move(v)});
    return out;
  }

  // The face of plane `pl` whose closed triangle holds y (y on the plane), -1 if none.
  int face_at(const Vec3& y, int pl) const {
    const P2 u = charts_[size_t(pl)].to2d(y);
    int found = -1;
    face_grid_.query(dbox_around(y, 0), [&](int f) {
      if (found >= 0 || F_.face_plane[f] != pl) return;
      const PlaneChart& ch = charts_[size_t(pl)];
      if (in_triangle(u, ch.to2d(V_[T_[f][0]]), ch.to2d(V_[T_[f][1]]), ch.to2d(V_[T_[f][2]]))) found = f;
    });
    return found;
  }
  // A face of S holding y, on any plane through y.
  bool on_surface(const Vec3& y) const {
    bool found = false;
    face_grid_.query(dbox_around(y, 0), [&](int f) {
      if (found) return;
      const Plane& pl = F_.planes[size_t(F_.face_plane[f])];
      if (dot(pl.n, y) != pl.d) return;
      const PlaneChart& ch = charts_[size_t(F_.face_plane[f])];
      found = in_triangle(ch.to2d(y), ch.to2d(V_[T_[f][0]]), ch.to2d(V_[T_[f][1]]), ch.to2d(V_[T_[f][2]]));
    });
    return found;
  }

  // T(plane) as an index of S's planes (-1: not a plane of S), memoised per (motion, plane).
  int image_plane(int m, int pl) {
    if (int(image_plane_.size()) <= m) image_plane_.resize(size_t(m) + 1);
    std::vector<int>& row = image_plane_[size_t(m)];
    if (row.empty()) row.assign(F_.planes.size(), -2);
    if (row[size_t(pl)] != -2) return row[size_t(pl)];
    const RigidMotion& T = motions_[m];
    const Plane& p = F_.planes[size_t(pl)];
    const Vec3 n = T.rotate(p.n);
    auto f = plane_index_.find(canonical_plane(n, p.d + dot(n, T.t)));
    const int j = f == plane_index_.end() ? -1 : f->second;
    image_plane_[size_t(m)][size_t(pl)] = j;
    return j;
  }

  // ---- tiles.ply
  void prepare_tiles() {
    const size_t nt = soup_.triangles.size();
    std::vector<Vec3> tv;
    tv.reserve(soup_.vertices.size());
    for (const auto& v : soup_.vertices) tv.emplace_back(Rational(v[0]), Rational(v[1]), Rational(v[2]));
    // Unit normals and offsets of S's planes, to pick each tiles.ply triangle's plane (doubles
    // choose, the exact projection and containment tests then decide).
    struct DPlane {
      double n[3], d;
    };
    std::vector<DPlane> dp;
    for (const Plane& p : F_.planes) {
      const double nx = p.n.x.get_d(), ny = p.n.y.get_d(), nz = p.n.z.get_d();
      const double l = std::sqrt(nx * nx + ny * ny + nz * nz);
      dp.push_back({{nx / l, ny / l, nz / l}, p.d.get_d() / l});
    }
    std::vector<DBox> boxes;
    tile_.resize(nt);
    double area = 0;
    for (size_t t = 0; t < nt; ++t) {
      const auto& tri = soup_.triangles[t];
      Tile& T = tile_[t];
      T.instance = soup_.instance[t];
      for (int k = 0; k < 3; ++k) T.v[size_t(k)] = tv[size_t(tri[size_t(k)])];
      const auto &a = soup_.vertices[size_t(tri[0])], &b = soup_.vertices[size_t(tri[1])], &c = soup_.vertices[size_t(tri[2])];
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
      const double nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      T.area = nl / 2;
      area += T.area;
      double best = 1e300;
      for (size_t p = 0; p < dp.size(); ++p) {
        double dev = 0;
        for (const auto* q : {&a, &b, &c})
          dev = std::max(dev, std::abs(dp[p].n[0] * (*q)[0] + dp[p].n[1] * (*q)[1] + dp[p].n[2] * (*q)[2] - dp[p].d));
        if (nl > 0) {
          const double cosang = std::abs(dp[p].n[0] * n[0] + dp[p].n[1] * n[1] + dp[p].n[2] * n[2]) / nl;
          dev += (1 - cosang) * std::sqrt(nl);
        }
        if (dev < best) {
          best = dev;
          T.plane = int(p);
        }
      }
      const PlaneChart& ch = charts_[size_t(T.plane)];
      for (int k = 0; k < 3; ++k) T.uv[size_t(k)] = ch.to2d(T.v[size_t(k)]);
      T.degenerate = sgn(twice_area(T.uv[0], T.uv[1], T.uv[2])) == 0;
      boxes.push_back(dbox(box_of({&T.v[0], &T.v[1], &T.v[2]})));
    }
    tile_grid_.build(boxes, r_up_.get_d());
    report_.area_tiles = area;
    double ia = 0;
    for (const TileInstance& i : d_.instances) ia += i.area;
    report_.area_instances = ia;
  }

  // The instance of the tiles.ply triangles holding y (on plane pl, in its chart): >= 0, -1 none,
  // -2 several instances.
  int locate_instance(const Vec3& y, int pl) const {
    const P2 u = charts_[size_t(pl)].to2d(y);
    int found = -1;
    tile_grid_.query(dbox_around(y, 0), [&](int t) {
      const Tile& T = tile_[size_t(t)];
      if (T.plane != pl || T.degenerate || found == -2 || T.instance == found) return;
      if (in_triangle(u, T.uv[0], T.uv[1], T.uv[2])) found = found == -1 ? T.instance : -2;
    });
    return found;
  }

  // Every tiles.ply triangle of an instance other than `inst` is farther than the margin from y
  // (squared distances, exact).
  bool farther_than_margin(const Vec3& y, int inst) const {
    bool far = true;
    tile_grid_.query(dbox_around(y, margin_up_), [&](int t) {
      const Tile& T = tile_[size_t(t)];
      if (!far || T.instance == inst) return;
      if (dist2_point_triangle(y, T.v[0], T.v[1], T.v[2]) <= margin2_) far = false;
    });
    return far;
  }

  // Display: the distance to the nearest tiles.ply triangle of another instance (doubles).
  double other_instance_distance(const Vec3& y, int inst) const {
    const std::array<double, 3> p{y.x.get_d(), y.y.get_d(), y.z.get_d()};
    double best = std::numeric_limits<double>::infinity();
    for (size_t t = 0; t < tile_.size(); ++t) {
      if (tile_[t].instance == inst) continue;
      const auto& tri = soup_.triangles[t];
      best = std::min(best, microtiles::dist2_point_triangle(p, soup_.vertices[size_t(tri[0])], soup_.vertices[size_t(tri[1])],
                                                  soup_.vertices[size_t(tri[2])]));
    }
    return std::sqrt(best);
  }

  // ---- check 1: kind (SPEC §1 slippage)
  struct Kind {
    TileKind kind = TileKind::Discrete;
    Vec3 dir;
  };
  Kind kind_at(const Vec3& x, int pl, const NearSet& nx) const {
    const Vec3& n0 = F_.planes[size_t(pl)].n;
    bool all_parallel = true;
    for (int f : nx.faces)
      if (F_.planes[size_t(F_.face_plane[f])].n != n0) all_parallel = false;  // canonical normals
    if (all_parallel && nx.edges.empty()) return {TileKind::Planar, Vec3()};
    Vec3 d;
    if (!nx.edges.empty()) {
      d = F_.lines[size_t(F_.edges[size_t(nx.edges[0])].line)].dir;
      for (int e : nx.edges)
        if (F_.lines[size_t(F_.edges[size_t(e)].line)].dir != d) return {};
    } else {
      for (int f : nx.faces) {
        const Vec3& n = F_.planes[size_t(F_.face_plane[f])].n;
        if (n != n0) {
          d = canonical_direction(cross(n0, n));
          break;
        }
      }
    }
    for (int f : nx.faces)
      if (sgn(dot(F_.planes[size_t(F_.face_plane[f])].n, d)) != 0) return {};
    std::set<int> lines;
    for (int e : nx.edges) lines.insert(F_.edges[size_t(e)].line);
    for (int l : lines)
      for (const Vec3& p : events_[size_t(l)])
        if (norm2(p - x) < r2_) return {};
    return {TileKind::Extrusion, d};
  }

  // ---- check 2: x ∈ P_T
  // dist(y, D) < r for the plane pl's D (y within r of the plane's faces).
  bool closer_than_r(const Vec3& y, int pl, const DiffSet& D) const {
    const Plane& P = F_.planes[size_t(pl)];
    const Rational s = (P.d - dot(P.n, y)) / norm2(P.n);
    const Vec3 foot = y + s * P.n;
    const P2 u = charts_[size_t(pl)].to2d(foot);
    bool inside = false;  // crossing parity; points on a border are caught by the edges below
    for (const auto& loop : D.loops)
      for (size_t i = 0; i < loop.size(); ++i) {
        const P2 &a = loop[i], &b = loop[(i + 1) % loop.size()];
        if ((a.v > u.v) != (b.v > u.v)) {
          const Rational t = (u.v - a.v) / (b.v - a.v);
          if (u.u < a.u + t * (b.u - a.u)) inside = !inside;
        }
      }
    if (inside) return true;  // the distance is that to the plane, and a face of it is within r
    for (const auto& [a, b] : D.edges)
      if (dist2_point_segment(y, a, b) < r2_) return true;
    return false;
  }

  const DiffSet& difference(const PlaneGroup& A, int m, const std::vector<int>& B) {
    std::vector<int> key = {A.plane, A.side, m, int(A.faces.size())};
    key.insert(key.end(), A.faces.begin(), A.faces.end());
    key.insert(key.end(), B.begin(), B.end());
    std::string k(reinterpret_cast<const char*>(key.data()), key.size() * sizeof(int));
    auto it = diff_cache_.find(k);
    if (it != diff_cache_.end()) return it->second;
    const PlaneChart& ch = charts_[size_t(A.plane)];
    const RigidMotion& Tinv = motions_[motions_.inverse(m)];
    std::vector<std::array<P2, 3>> ta, tb;
    for (int f : A.faces) ta.push_back({ch.to2d(V_[T_[f][0]]), ch.to2d(V_[T_[f][1]]), ch.to2d(V_[T_[f][2]])});
    for (int g : B)
      tb.push_back({ch.to2d(Tinv.apply(V_[T_[g][0]])), ch.to2d(Tinv.apply(V_[T_[g][1]])),
                    ch.to2d(Tinv.apply(V_[T_[g][2]]))});
    DiffSet D;
    // Every face of A is a face of T⁻¹B (as a vertex set): nothing is left, no polygon operation.
    auto sorted = [](std::array<P2, 3> t) {
      std::sort(t.begin(), t.end());
      return t;
    };
    std::set<std::array<P2, 3>> bset;
    for (const auto& t : tb) bset.insert(sorted(t));
    bool covered = true;
    for (const auto& t : ta)
      if (!bset.count(sorted(t))) covered = false;
    if (!covered) {
      RatPolygonSet a = RatPolygonSet::from_triangles(ta);
      a.difference(RatPolygonSet::from_triangles(tb));
      if (!a.empty()) {
        D.empty = false;
        for (const auto& poly : a.polygons())
          for (const auto& loop : poly) {
            D.loops.push_back(loop);
            for (size_t i = 0; i < loop.size(); ++i)
              D.edges.push_back({ch.to3d(loop[i]), ch.to3d(loop[(i + 1) % loop.size()])});
          }
      }
    }
    return diff_cache_.emplace(std::move(k), std::move(D)).first->second;
  }

  // The directed border of Reg(plane, side) (the region on its left in the plane's chart), with
  // each edge's 3D box; built once per plane and side.
  struct Border {
    std::vector<std::pair<P2, P2>> edges;
    std::vector<Box> boxes;
    Grid grid;  // over the edges' 3D boxes
  };
  const Border& border(int pl, int side) {
    auto it = borders_.find({pl, side});
    if (it != borders_.end()) return it->second;
    const PlaneChart& ch = charts_[size_t(pl)];
    std::vector<std::array<P2, 3>> tris;
    for (int f : F_.plane_faces[size_t(pl)])
      if (side_key(f) == side) tris.push_back({ch.to2d(V_[T_[f][0]]), ch.to2d(V_[T_[f][1]]), ch.to2d(V_[T_[f][2]])});
    Border b;
    b.edges = RatPolygonSet::from_triangles(tris).boundary_edges();
    std::vector<DBox> db;
    for (const auto& [p, q] : b.edges) {
      const Vec3 a = ch.to3d(p), c = ch.to3d(q);
      b.boxes.push_back(box_of({&a, &c}));
      db.push_back(dbox(b.boxes.back()));
    }
    b.grid.build(db, r_up_.get_d());
    return borders_.emplace(std::make_pair(pl, side), std::move(b)).first->second;
  }

  // Directed border pieces inside an open chart box, merged per supporting line and direction:
  // (vertical, slope, offset, direction) -> disjoint parameter intervals.
  using Pieces = std::map<std::tuple<bool, Rational, Rational, int>, std::vector<std::pair<Rational, Rational>>>;
  static void add_piece(Pieces& out, const P2& a, const P2& b, const P2& lo, const P2& hi) {
    Rational t0 = 0, t1 = 1;
    const Rational wu = b.u - a.u, wv = b.v - a.v;
    auto cut = [&](const Rational& a0, const Rational& w, const Rational& l, const Rational& h) {
      if (sgn(w) == 0) return l < a0 && a0 < h;
      Rational s0 = (l - a0) / w, s1 = (h - a0) / w;
      if (s1 < s0) std::swap(s0, s1);
      if (s0 > t0) t0 = s0;
      if (s1 < t1) t1 = s1;
      return t0 < t1;
    };
    if (!cut(a.u, wu, lo.u, hi.u) || !cut(a.v, wv, lo.v, hi.v) || !(t0 < t1)) return;
    const P2 p{a.u + t0 * wu, a.v + t0 * wv}, q{a.u + t1 * wu, a.v + t1 * wv};
    if (sgn(wu) != 0) {
      const Rational slope = wv / wu;
      out[{false, slope, p.v - slope * p.u, sgn(wu)}].push_back(p.u < q.u ? std::make_pair(p.u, q.u) : std::make_pair(q.u, p.u));
    } else {
      out[{true, Rational(0), p.u, sgn(wv)}].push_back(p.v < q.v ? std::make_pair(p.v, q.v) : std::make_pair(q.v, p.v));
    }
  }
  static void merge(Pieces& pieces) {
    for (auto& [key, iv] : pieces) {
      std::sort(iv.begin(), iv.end());
      std::vector<std::pair<Rational, Rational>> out;
      for (auto& i : iv)
        if (!out.empty() && i.first <= out.back().second) {
          if (i.second > out.back().second) out.back().second = i.second;
        } else {
          out.push_back(i);
        }
      iv = std::move(out);
    }
  }

  // Route 1 (the decision). For a plane π with faces within r of y, Reg(π) and B = T⁻¹Reg(Tπ)
  // (the faces of Tπ with the matching outward side under "oriented") agree on the open disc
  // B(y, r) ∩ π iff their directed borders (region on the left) coincide inside it: equal sets
  // have equal borders, and with equal borders every component of the disc minus the border
  // touches a border piece whose direction says whether both sets hold it (with no piece inside,
  // both fill the disc, each having a face within r of y). So the pieces inside an open chart box
  // Q holding the disc are compared, and where they differ, whether the difference comes within
  // r of y is decided by exact point-segment distances in 3D. The caller has checked that both
  // sets have faces within r of y. This is SPEC §1's dist(y, Δ_T) ≥ r for the plane.
  bool agree_on_disc(const Vec3& y, int pl, int side, int m, int j, int j_side) {
    const PlaneChart& ch = charts_[size_t(pl)];
    const int iu = (ch.drop + 1) % 3, iv = (ch.drop + 2) % 3;
    // Chart coordinates are two of the 3D coordinates: |p_k - y_k| < r on the disc.
    const P2 lo{y[iu] - r_up_, y[iv] - r_up_}, hi{y[iu] + r_up_, y[iv] + r_up_};
    // Only the border within r of y decides (below), and each point of it lies on an edge whose
    // box meets the ball's box; B's such points are images of points within r of Ty.
    Pieces pa, pb;
    const Box ball{y - Vec3(r_up_, r_up_, r_up_), y + Vec3(r_up_, r_up_, r_up_)};
    const Border& ba = border(pl, side);
    ba.grid.query(dbox(ball), [&](int k) {
      if (boxes_meet(ball, ba.boxes[size_t(k)])) add_piece(pa, ba.edges[size_t(k)].first, ba.edges[size_t(k)].second, lo, hi);
    });
    const Vec3 ty = motions_[m].apply(y);
    const Box image_ball{ty - Vec3(r_up_, r_up_, r_up_), ty + Vec3(r_up_, r_up_, r_up_)};
    const RigidMotion& Tinv = motions_[motions_.inverse(m)];
    const PlaneChart& cj = charts_[size_t(j)];
    const Border& bb = border(j, j_side);
    // The affine map chart_j -> chart_π; where it reverses orientation, so do the borders.
    auto map = [&](const P2& p) { return ch.to2d(Tinv.apply(cj.to3d(p))); };
    const bool flip = sgn(twice_area(map({0, 0}), map({1, 0}), map({0, 1}))) < 0;
    bb.grid.query(dbox(image_ball), [&](int k) {
      if (!boxes_meet(image_ball, bb.boxes[size_t(k)])) return;
      const P2 a = map(bb.edges[size_t(k)].first), b = map(bb.edges[size_t(k)].second);
      if (flip) add_piece(pb, b, a, lo, hi);
      else add_piece(pb, a, b, lo, hi);
    });
    merge(pa);
    merge(pb);
    if (pa == pb) return true;
    // Where the pieces differ: elementary intervals between all endpoints of one line's pieces
    // held by exactly one of the two.
    auto differs_near = [&](const std::tuple<bool, Rational, Rational, int>& key,
                            const std::vector<std::pair<Rational, Rational>>& ia,
                            const std::vector<std::pair<Rational, Rational>>& ib) {
      std::vector<Rational> ends;
      for (const auto* iv2 : {&ia, &ib})
        for (const auto& [s0, s1] : *iv2) {
          ends.push_back(s0);
          ends.push_back(s1);
        }
      std::sort(ends.begin(), ends.end());
      ends.erase(std::unique(ends.begin(), ends.end()), ends.end());
      auto holds = [](const std::vector<std::pair<Rational, Rational>>& iv2, const Rational& t) {
        for (const auto& [s0, s1] : iv2)
          if (s0 < t && t < s1) return true;
        return false;
      };
      auto at = [&](const Rational& t) {
        const auto& [vertical, slope, offset, dir] = key;
        (void)dir;
        return ch.to3d(vertical ? P2{offset, t} : P2{t, slope * t + offset});
      };
      for (size_t k = 0; k + 1 < ends.size(); ++k) {
        const Rational mid = (ends[k] + ends[k + 1]) / 2;
        if (holds(ia, mid) != holds(ib, mid) && dist2_point_segment(y, at(ends[k]), at(ends[k + 1])) < r2_) return true;
      }
      return false;
    };
    static const std::vector<std::pair<Rational, Rational>> none;
    for (const auto& [key, iv2] : pa) {
      auto f = pb.find(key);
      if (differs_near(key, iv2, f == pb.end() ? none : f->second)) return false;
    }
    for (const auto& [key, iv2] : pb)
      if (!pa.count(key) && differs_near(key, none, iv2)) return false;
    return true;
  }

  // The outward side of Tπ's faces that agrees with side `side` of π: under "oriented" a face of
  // Tπ agrees when its outward normal, carried back by R⁻¹ (not by the winding, which a
  // reflection reverses), is π's; sigma says whether R n_π and n_Tπ point the same way.
  int image_side(int m, int pl, int j, int side) const {
    if (!oriented_) return 0;
    const int sigma = sgn(dot(motions_[m].rotate(F_.planes[size_t(pl)].n), F_.planes[size_t(j)].n));
    return side * sigma;
  }
  static bool has_group(const std::vector<PlaneGroup>& g, int pl, int side) {
    for (const PlaneGroup& G : g)
      if (G.plane == pl && G.side == side) return true;
    return false;
  }

  // x ∈ P_T by route 1: every plane (and side) with faces within r of x or of Tx has a partner
  // under T with faces within r of the other point, and the two agree on the disc.
  bool in_PT_borders(const Vec3& x, const std::vector<PlaneGroup>& gx, int m, const std::vector<PlaneGroup>& gtx) {
    for (const PlaneGroup& A : gx) {
      const int j = image_plane(m, A.plane);
      if (j < 0) return false;
      const int js = image_side(m, A.plane, j, A.side);
      if (!has_group(gtx, j, js) || !agree_on_disc(x, A.plane, A.side, m, j, js)) return false;
    }
    const int inv = motions_.inverse(m);
    for (const PlaneGroup& A : gtx) {  // partners were compared above when they exist
      const int j = image_plane(inv, A.plane);
      if (j < 0 || !has_group(gx, j, image_side(inv, A.plane, j, A.side))) return false;
    }
    return true;
  }

  // Route 2 (--cross-check only; the brief's route): per plane near y,
  // D = Reg(π) \ T⁻¹Reg(Tπ) as polygon sets from the faces within r of y and Ty (D ∩ B(y, r) is
  // the same), and dist(y, D)² ≥ r².
  bool one_side(const Vec3& y, const std::vector<PlaneGroup>& ny, int m, const std::vector<PlaneGroup>& nty) {
    for (const PlaneGroup& A : ny) {
      const int j = image_plane(m, A.plane);
      if (j < 0) return false;  // A's faces within r have no partner at all
      const int js = image_side(m, A.plane, j, A.side);
      std::vector<int> B;
      for (const PlaneGroup& G : nty)
        if (G.plane == j && G.side == js) B.insert(B.end(), G.faces.begin(), G.faces.end());
      if (B.empty()) return false;
      std::sort(B.begin(), B.end());
      const DiffSet& D = difference(A, m, B);
      if (!D.empty && closer_than_r(y, A.plane, D)) return false;
    }
    return true;
  }

  // x ∈ P_T (SPEC §1), memoised per sample in `memo`.
  bool in_PT(const Vec3& x, const std::vector<PlaneGroup>& gx, int m, std::map<int, bool>& memo) {
    auto it = memo.find(m);
    if (it != memo.end()) return it->second;
    ++report_.motions_tested;
    const RigidMotion& T = motions_[m];
    bool ok = true;
    if (!reflections_ && T.det() < 0) ok = false;
    if (ok) {
      const Vec3 tx = T.apply(x);
      const std::vector<PlaneGroup> gtx = groups(near(tx).faces);
      ok = in_PT_borders(x, gx, m, gtx);
      if (cross_check_) {
        const bool ok2 = one_side(x, gx, m, gtx) && one_side(tx, gtx, motions_.inverse(m), gx);
        if (ok != ok2)
          throw std::logic_error("verify: the border and polygon-set routes disagree on x in P_T at x = (" +
                                 to_string(x.x) + ", " + to_string(x.y) + ", " + to_string(x.z) + ") for " +
                                 motion_text(T));
      }
    }
    memo.emplace(m, ok);
    return ok;
  }

  // ---- check 3: frames
  Element line_element(int l) const {
    Element e;
    e.line = true;
    e.id = l;
    e.v = F_.lines[size_t(l)].dir;
    e.p = F_.lines[size_t(l)].p;
    return e;
  }
  Element plane_element(int pl, int side) const {
    Element e;
    e.id = pl;
    e.side = side;
    e.v = side < 0 ? -F_.planes[size_t(pl)].n : F_.planes[size_t(pl)].n;
    e.fixed_sign = oriented_;
    return e;
  }

  // Frames of S whose elements lie within 2r of each other (conservatively: their faces' and
  // edges' boxes do), of one kind, bucketed by their exact invariants; built on first use.
  const std::map<std::vector<Rational>, std::vector<Frame>>& global_frames(int kind) {
    auto& buckets = buckets_[kind];
    if (built_[kind]) return buckets;
    built_[kind] = true;
    const Rational four_r2 = 4 * r2_;
    const Rational two_r = 2 * r_up_;
    auto inflate = [&](const Box& b) { return dbox(Box{b.lo - Vec3(two_r, two_r, two_r), b.hi + Vec3(two_r, two_r, two_r)}); };
    if (kind == 0) {
      std::set<std::pair<int, int>> pairs;
      for (size_t e = 0; e < F_.edges.size(); ++e)
        edge_grid_.query(inflate(edge_box_[e]), [&](int g) {
          const int a = F_.edges[e].line, b = F_.edges[size_t(g)].line;
          if (a < b && !pairs.count({a, b}) && box_dist2(edge_box_[e], edge_box_[size_t(g)]) < four_r2) pairs.insert({a, b});
        });
      for (const auto& [a, b] : pairs)
        if (auto f = frame_ll(line_element(a), line_element(b))) buckets[f->key].push_back(std::move(*f));
    } else if (kind == 1) {
      std::set<std::tuple<int, int, int>> pairs;  // line, plane, side
      for (size_t e = 0; e < F_.edges.size(); ++e)
        face_grid_.query(inflate(edge_box_[e]), [&](int f) {
          const auto key = std::make_tuple(F_.edges[e].line, F_.face_plane[f], side_key(f));
          if (!pairs.count(key) && box_dist2(edge_box_[e], face_box_[size_t(f)]) < four_r2) pairs.insert(key);
        });
      for (const auto& [l, pl, s] : pairs)
        if (auto f = frame_lp(line_element(l), plane_element(pl, s), F_.planes[size_t(pl)]))
          buckets[f->key].push_back(std::move(*f));
    } else {
      std::map<std::pair<int, int>, std::set<std::pair<int, int>>> adj;  // plane-side graph
      for (size_t f = 0; f < T_.size(); ++f)
        face_grid_.query(inflate(face_box_[f]), [&](int g) {
          const std::pair<int, int> a{F_.face_plane[f], side_key(int(f))}, b{F_.face_plane[size_t(g)], side_key(g)};
          if (a < b && !adj[a].count(b) && box_dist2(face_box_[f], face_box_[size_t(g)]) < four_r2) {
            adj[a].insert(b);
            adj[b];
          }
        });
      for (const auto& [a, na] : adj)
        for (const auto& b : na) {
          auto ib = adj.find(b);
          if (ib == adj.end()) continue;
          for (const auto& c : ib->second) {
            if (!na.count(c)) continue;
            if (auto f = frame_ppp(plane_element(a.first, a.second), plane_element(b.first, b.second),
                                   plane_element(c.first, c.second), F_.planes[size_t(a.first)],
                                   F_.planes[size_t(b.first)], F_.planes[size_t(c.first)]))
              buckets[f->key].push_back(std::move(*f));
          }
        }
    }
    return buckets;
  }

  // The frames at x (elements within r of x), preferred kind first.
  std::vector<Frame> frames_at(const NearSet& nx) const {
    std::vector<int> lines;
    for (int e : nx.edges) lines.push_back(F_.edges[size_t(e)].line);
    std::sort(lines.begin(), lines.end());
    lines.erase(std::unique(lines.begin(), lines.end()), lines.end());
    std::set<std::pair<int, int>> ps;
    for (int f : nx.faces) ps.insert({F_.face_plane[f], side_key(f)});
    const std::vector<std::pair<int, int>> planes(ps.begin(), ps.end());
    std::vector<Frame> out;
    for (size_t i = 0; i < lines.size(); ++i)
      for (size_t j = i + 1; j < lines.size(); ++j)
        if (auto f = frame_ll(line_element(lines[i]), line_element(lines[j]))) out.push_back(std::move(*f));
    for (int l : lines)
      for (const auto& [pl, s] : planes)
        if (auto f = frame_lp(line_element(l), plane_element(pl, s), F_.planes[size_t(pl)])) out.push_back(std::move(*f));
    for (size_t i = 0; i < planes.size(); ++i)
      for (size_t j = i + 1; j < planes.size(); ++j)
        for (size_t k = j + 1; k < planes.size(); ++k) {
          const auto &a = planes[i], &b = planes[j], &c = planes[k];
          if (auto f = frame_ppp(plane_element(a.first, a.second), plane_element(b.first, b.second),
                                 plane_element(c.first, c.second), F_.planes[size_t(a.first)],
                                 F_.planes[size_t(b.first)], F_.planes[size_t(c.first)]))
            out.push_back(std::move(*f));
        }
    return out;
  }

  // Cheap exact necessary conditions for T ∈ F_o(x): Tx on S, the lines and planes near x onto
  // lines and planes of S.
  bool plausible(const Vec3& x, const NearSet& nx, int m) {
    const RigidMotion& T = motions_[m];
    if (!on_surface(T.apply(x))) return false;
    std::set<int> lines;
    for (int e : nx.edges) lines.insert(F_.edges[size_t(e)].line);
    for (int l : lines) {
      const FeatureLine& L = F_.lines[size_t(l)];
      if (!line_keys_.count(line_key(T.apply(L.p), T.rotate(L.dir)))) return false;
    }
    std::set<int> planes;
    for (int f : nx.faces) planes.insert(F_.face_plane[f]);
    for (int pl : planes)
      if (image_plane(m, pl) < 0) return false;
    return true;
  }

  void record(const std::string& check, long long sample, const Vec3& x, int inst, const std::string& detail,
              const std::vector<int>& claimed = {}, const std::vector<int>& found = {}) {
    Failure f;
    f.f.check = check;
    f.f.sample = sample;
    f.f.point = point_text(x);
    f.f.instance = inst;
    f.f.detail = detail;
    for (int m : claimed) f.f.claimed.push_back(motion_text(motions_[m]));
    for (int m : found) f.f.found.push_back(motion_text(motions_[m]));
    f.x = x;
    f.instance = inst;
    failures_.push_back(std::move(f));
  }

  void check_sample(long long index, const Vec3& x, int pl, int inst);
  void check_kind(long long index, const Vec3& x, int inst, const Kind& found);
  void check_soundness(long long index, const Vec3& x, int inst, const std::vector<PlaneGroup>& gx,
                       const std::vector<int>& claimed, std::map<int, bool>& memo);
  std::vector<RigidMotion> alignments_at(const NearSet& nx, long long& irrational);
  void check_completeness(long long index, const Vec3& x, int inst, const NearSet& nx,
                          const std::vector<PlaneGroup>& gx, const std::vector<int>& claimed,
                          std::map<int, bool>& memo);
  std::string class_problem(int inst, int J, int m, const std::vector<int>& claimed);
  void check_classes(long long index, const Vec3& x, int pl, int inst, const std::vector<int>& claimed);

  struct Tile {
    std::array<Vec3, 3> v;
    std::array<P2, 3> uv;  // in the chart of `plane`
    int plane = -1, instance = -1;
    bool degenerate = false;
    double area = 0;
  };

  const Scene& scene_;
  const std::vector<Vec3>& V_;
  const std::vector<std::array<int, 3>>& T_;
  const Decomposition& d_;
  const TriangleSoup& soup_;
  VerifyReport& report_;
  Features F_;
  Rational r2_, r_up_, margin2_, margin_up_;
  bool oriented_ = false, reflections_ = false, cross_check_ = false;
  std::map<Plane, int> plane_index_;
  std::vector<PlaneChart> charts_;
  std::vector<Box> face_box_, edge_box_;
  Grid face_grid_, edge_grid_, tile_grid_;
  std::set<std::pair<Vec3, Vec3>> line_keys_;
  std::vector<std::vector<Vec3>> events_;
  std::vector<Tile> tile_;
  MotionTable motions_;
  std::vector<int> claimed_id_;  // decomposition motion index -> table id
  std::vector<PermMotion> perm_;  // per claimed table id
  std::unordered_map<PermMotion, int, PermKeyHash, PermKeyEq> perm_index_;  // claimed signed permutations
  std::vector<std::vector<int>> image_plane_;  // per motion id, per plane (-2: not yet known)
  std::unordered_map<std::string, DiffSet> diff_cache_;
  std::map<std::pair<int, int>, Border> borders_;
  std::map<std::vector<Rational>, std::vector<Frame>> buckets_[3];
  bool built_[3] = {false, false, false};
  std::map<std::pair<int, int>, std::string> class_memo_;  // (instance, motion) -> "J=<J>:<problem or empty>"
  std::vector<Failure> failures_;
};


}  // namespace microtiles::verify_detail
