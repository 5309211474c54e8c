// Congruent separated parts (pipeline/parts.hpp): the parts of S and their exact copies, the
// decomposition of one copy of each, and its motion onto the others.
#include "pipeline/parts.hpp"

#include "io/compact_fo.hpp"
#include "pipeline/engine.hpp"

namespace microtiles::pipeline {

namespace {

using Triangle = std::array<Vec3, 3>;

// Anything in the representatives' result that the copy argument does not cover: the whole scene
// is then decomposed instead (the same result, slower).
struct NotCopyable {
  std::string why;
};

Triangle triangle_of(const Scene& s, int t) {
  const auto& V = s.vertices();
  const auto& T = s.triangles()[size_t(t)];
  return {V[size_t(T[0])], V[size_t(T[1])], V[size_t(T[2])]};
}

// A triangle as a set key: from its least vertex keeping the winding (oriented), else sorted.
Triangle triangle_key(Triangle t, bool oriented) {
  if (oriented)
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  else
    std::sort(t.begin(), t.end());
  return t;
}

// Triangles joined when their boxes come within 2 r_up of each other: two parts then have a gap
// above 2 r_up >= 2 r on some axis, and no r-ball meets both. Each part sorted, the parts in
// order of their least triangle.
std::vector<std::vector<int>> separated_parts(const Scene& scene, const Rational& r_up) {
  const int n = static_cast<int>(scene.triangles().size());
  std::vector<Box3> boxes;
  boxes.reserve(size_t(n));
  for (int t = 0; t < n; ++t) boxes.push_back(triangle_box(triangle_of(scene, t)));
  Box3 all = boxes[0];
  for (const Box3& b : boxes) all = merge(all, b);
  const BoxGrid grid(boxes, grid_cell(r_up, all.lo, all.hi));
  UnionFind uf(n);
  const Rational reach = 2 * r_up;
  for (int t = 0; t < n; ++t)
    for (int u : grid.query(inflate(boxes[size_t(t)], reach))) uf.unite(t, u);
  std::map<int, int> part_of_root;
  std::vector<std::vector<int>> parts;
  for (int t = 0; t < n; ++t) {
    const auto it = part_of_root.emplace(uf.find(t), static_cast<int>(parts.size())).first;
    if (it->second == static_cast<int>(parts.size())) parts.emplace_back();
    parts[size_t(it->second)].push_back(t);
  }
  return parts;
}

// What two congruent parts share: their triangle count and squared edge lengths.
std::vector<std::array<Rational, 3>> signature(const Scene& scene, const std::vector<int>& part) {
  std::vector<std::array<Rational, 3>> out;
  for (int t : part) {
    const Triangle x = triangle_of(scene, t);
    std::array<Rational, 3> e{norm2(x[1] - x[0]), norm2(x[2] - x[1]), norm2(x[0] - x[2])};
    std::sort(e.begin(), e.end());
    out.push_back(std::move(e));
  }
  std::sort(out.begin(), out.end());
  return out;
}

// A copy of a part: the motion U onto it, and per triangle of the part (in its order) U's image
// triangle.
struct Copy {
  int part = -1;
  RigidMotion U;
  std::vector<int> triangles;
};

// A rational motion mapping part A's triangles onto part B's: proper, or improper too under
// `reflections` (F_o(U y) = F_o(y) U^-1 needs U in the admitted group), and under `oriented` with
// their windings (an improper U reverses them: the image of (a, b, c) is then (Ua, Uc, Ub)). A's
// first triangle onto each triangle of B in each vertex order, checked on all. A self-similar part
// (a fine grid) could make that quadratic: past a budget of triangle lookups the parts count as
// different (the whole scene's route for them: slower, the same result).
std::optional<Copy> copy_onto(const Scene& scene, const std::vector<int>& A, const std::vector<int>& B, int b_part,
                              bool oriented, bool reflections) {
  if (A.size() != B.size()) return std::nullopt;
  long long budget = 64 * static_cast<long long>(A.size()) + 4096;
  std::map<Triangle, int> index;
  for (int t : B) index.emplace(triangle_key(triangle_of(scene, t), oriented), t);
  const Triangle a = triangle_of(scene, A[0]);
  for (const bool proper : {true, false})  // a proper copy first, when there is one
    for (int t : B) {
      const Triangle b = triangle_of(scene, t);
      for (int first = 0; first < 3; ++first)
        for (int reversed = 0; reversed < 2; ++reversed) {
          if ((!proper && !reflections) || (oriented && reversed == proper)) continue;
          Triangle c{b[size_t(first)], b[size_t((first + 1) % 3)], b[size_t((first + 2) % 3)]};
          if (reversed) std::swap(c[1], c[2]);
          auto R = rotation_mapping(a[1] - a[0], a[2] - a[0], c[1] - c[0], c[2] - c[0], proper);
          if (!R) continue;
          Copy copy{b_part, std::move(*R), {}};
          copy.U.t = c[0] - copy.U.rotate(a[0]);
          for (int k : A) {
            if (--budget < 0) return std::nullopt;
            Triangle x = triangle_of(scene, k);
            for (Vec3& p : x) p = copy.U.apply(p);
            if (!proper && oriented) std::swap(x[1], x[2]);
            const auto hit = index.find(triangle_key(std::move(x), oriented));
            if (hit == index.end()) break;
            copy.triangles.push_back(hit->second);
          }
          if (copy.triangles.size() == A.size()) return copy;
        }
    }
  return std::nullopt;
}

std::array<double, 3> moved_point(const std::array<double, 9>& R, const std::array<double, 3>& t, const std::array<double, 3>& p) {
  std::array<double, 3> out;
  for (int i = 0; i < 3; ++i) out[size_t(i)] = R[size_t(3 * i)] * p[0] + R[size_t(3 * i + 1)] * p[1] + R[size_t(3 * i + 2)] * p[2] + t[size_t(i)];
  return out;
}

// The representatives' decomposition R moved onto the whole scene (see parts.hpp).
class Replication {
 public:
  Replication(const Scene& scene, const Features& F, const std::vector<std::vector<int>>& parts,
              const std::vector<int>& rep_of_part, const std::vector<Copy>& copies, const Scene& rep_scene,
              const std::vector<int>& rep_to_full)
      : scene_(scene), F_(F), parts_(parts), copies_(copies), rep_to_full_(rep_to_full),
        F_rep_(extract_features(rep_scene)) {
    for (const Copy& c : copies) rep_part_of_copy_.push_back(rep_of_part[size_t(c.part)]);
    part_of_triangle_.assign(scene.triangles().size(), -1);
    position_in_part_.assign(scene.triangles().size(), -1);
    for (size_t p = 0; p < parts.size(); ++p)
      for (size_t k = 0; k < parts[p].size(); ++k) {
        part_of_triangle_[size_t(parts[p][k])] = static_cast<int>(p);
        position_in_part_[size_t(parts[p][k])] = static_cast<int>(k);
      }
    for (int f = 0; f < static_cast<int>(rep_scene.triangles().size()); ++f)
      face_on_plane_.emplace(std::make_pair(part_of_triangle_[size_t(rep_to_full[size_t(f)])], F_rep_.face_plane[size_t(f)]), f);
    for (const Copy& c : copies) {
      improper_.push_back(sgn(c.U.det()) < 0);
      std::array<double, 9> R;
      for (int k = 0; k < 9; ++k) R[size_t(k)] = c.U.R[size_t(k)].get_d();
      doubles_.push_back({R, c.U.t.to_double()});
    }
  }

  Decomposition run(Decomposition R) {
    // Which part each representative instance lies on (its face), and the copies of that part.
    std::vector<int> part_of(R.instances.size());
    for (const TileInstance& t : R.instances) {
      if (t.face < 0) throw NotCopyable{"an instance without a face"};
      part_of[size_t(t.id)] = part_of_triangle_[size_t(rep_to_full_[size_t(t.face)])];
    }
    std::vector<std::vector<int>> copies_of_part(parts_.size());
    for (size_t c = 0; c < copies_.size(); ++c) copies_of_part[size_t(rep_part(c))].push_back(static_cast<int>(c));
    std::vector<std::vector<int>> on_part(parts_.size());
    index_on_part_.assign(R.instances.size(), -1);
    for (const TileInstance& t : R.instances) {
      std::vector<int>& on = on_part[size_t(part_of[size_t(t.id)])];
      index_on_part_[size_t(t.id)] = static_cast<int>(on.size());
      on.push_back(t.id);
    }

    // Ids: R's instances keep theirs (each class's representative stays first), then each copy's
    // instances in copy order, in R's order within a copy (so adjacency pairs keep a < b).
    Decomposition D;
    full_of_.assign(copies_.size(), {});
    int next = static_cast<int>(R.instances.size());
    for (size_t c = 0; c < copies_.size(); ++c)
      for (size_t k = 0; k < on_part[size_t(rep_part(c))].size(); ++k) full_of_[c].push_back(next++);
    D.instances.resize(size_t(next));

    // Motions: R's (their ids kept), then the canonical motions of the copies.
    D.motions = R.motions;
    std::map<RigidMotion, int> motion_id;
    for (size_t m = 0; m < D.motions.size(); ++m) motion_id.emplace(D.motions[m], static_cast<int>(m));
    auto intern = [&](RigidMotion m) {
      const auto [it, added] = motion_id.emplace(std::move(m), static_cast<int>(D.motions.size()));
      if (added) D.motions.push_back(it->first);
      return it->second;
    };

    for (const TileInstance& t : R.instances) {
      TileInstance& own = D.instances[size_t(t.id)] = moved_instance(t, -1, t.id, part_of[size_t(t.id)]);
      own.canonical = t.canonical;
      for (int c : copies_of_part[size_t(part_of[size_t(t.id)])]) {
        const int id = full_id(c, t.id);
        TileInstance& copy = D.instances[size_t(id)] = moved_instance(t, c, id, part_of[size_t(t.id)]);
        if (t.canonical >= 0) copy.canonical = intern(copies_[size_t(c)].U * R.motions[size_t(t.canonical)]);
      }
    }

    for (const TileClass& k : R.classes) {
      if (k.kind == TileKind::Discrete && k.representative < 0) throw NotCopyable{"a class without compact form"};
      TileClass out = k;
      std::vector<std::pair<int, int>> members;  // (copy or -1, R's instance)
      for (int i : k.instances) {
        members.emplace_back(-1, i);
        for (int c : copies_of_part[size_t(part_of[size_t(i)])]) members.emplace_back(c, i);
      }
      out.instances.clear();
      for (const auto& [c, i] : members) out.instances.push_back(full_id(c, i));
      std::sort(out.instances.begin(), out.instances.end());
      // Docking tables: slot j |G| + g of the copy c of R's τ_j' is the copy of R's entry (a
      // neighbour on τ_j''s part).
      if (!k.docking.empty()) {
        std::map<int, size_t> index_in_class;
        for (size_t j = 0; j < k.instances.size(); ++j) index_in_class.emplace(k.instances[j], j);
        std::map<int, std::pair<int, int>> member_of;
        for (const auto& [c, i] : members) member_of.emplace(full_id(c, i), std::make_pair(c, i));
        const size_t order = k.stabilizer.size();
        for (size_t d = 0; d < k.docking.size(); ++d) {
          std::vector<int> table(out.instances.size() * order, -1);
          for (size_t j = 0; j < out.instances.size(); ++j) {
            const auto [c, i] = member_of.at(out.instances[j]);
            const size_t jr = index_in_class.at(i);
            for (size_t g = 0; g < order; ++g) {
              const int e = k.docking[d][jr * order + g];
              if (e < 0) continue;
              if (part_of[size_t(e)] != part_of[size_t(i)]) throw NotCopyable{"a docking image on another part"};
              table[j * order + g] = full_id(c, e);
            }
          }
          out.docking[d] = std::move(table);
        }
      }
      D.classes.push_back(std::move(out));
    }

    std::vector<std::vector<int>> adjacency_on(parts_.size());
    for (size_t e = 0; e < R.adjacency.size(); ++e) {
      const TileAdjacency& a = R.adjacency[e];
      if (part_of[size_t(a.a)] != part_of[size_t(a.b)]) throw NotCopyable{"an adjacency across parts"};
      if (!a.images.empty() && a.carrier < 0) throw NotCopyable{"docking images without a carrier"};
      adjacency_on[size_t(part_of[size_t(a.a)])].push_back(static_cast<int>(e));
      D.adjacency.push_back(a);
      D.adjacency.back().images.clear();  // expand_compact_fo() makes them, for every copy alike
    }
    for (size_t c = 0; c < copies_.size(); ++c)
      for (int e : adjacency_on[size_t(rep_part(c))]) {
        const TileAdjacency& a = R.adjacency[size_t(e)];
        TileAdjacency m;
        m.a = full_id(static_cast<int>(c), a.a);
        m.b = full_id(static_cast<int>(c), a.b);
        m.length = a.length;
        m.carrier = a.carrier;
        for (const auto& line : a.polylines) m.polylines.push_back(moved_points(line, static_cast<int>(c)));
        for (const ExactBorder& x : a.exact) m.exact.push_back(moved_border(x, copies_[c].U));
        D.adjacency.push_back(std::move(m));
      }
    std::sort(D.adjacency.begin(), D.adjacency.end(),
              [](const TileAdjacency& x, const TileAdjacency& y) { return std::tie(x.a, x.b) < std::tie(y.a, y.b); });

    std::vector<std::vector<int>> boundaries_on(parts_.size());
    for (size_t b = 0; b < R.boundaries.size(); ++b) {
      const ExactPiece& p = R.boundaries[b];
      const int part = part_of[size_t(p.instance)];
      boundaries_on[size_t(part)].push_back(static_cast<int>(b));
      ExactPiece own = p;
      own.plane = full_plane(-1, p.plane, part);
      D.boundaries.push_back(std::move(own));
    }
    for (size_t c = 0; c < copies_.size(); ++c)
      for (int b : boundaries_on[size_t(rep_part(c))]) {
        const ExactPiece& p = R.boundaries[size_t(b)];
        const int part = rep_part(c);
        ExactPiece m = p;
        m.instance = full_id(static_cast<int>(c), p.instance);
        m.plane = full_plane(static_cast<int>(c), p.plane, part);
        m.chart = moved_chart(p.chart, copies_[c].U);
        D.boundaries.push_back(std::move(m));
      }

    D.input = scene_.path();
    D.options = R.options;
    D.complete = R.complete;
    D.irrational_alignments = R.irrational_alignments;
    D.irrational_unresolved = R.irrational_unresolved;
    D.dropped_degenerate = scene_.dropped_degenerate();
    D.dropped_duplicate = scene_.dropped_duplicate();
    D.stats = R.stats;
    D.stats.triangles = static_cast<int>(scene_.triangles().size());
    D.stats.vertices = static_cast<int>(scene_.vertices().size());
    D.stats.planes = static_cast<int>(F_.planes.size());
    D.stats.feature_edges = static_cast<int>(F_.edges.size());
    D.stats.feature_lines = static_cast<int>(F_.lines.size());
    D.stats.copied_parts = static_cast<int>(copies_.size());
    try {
      if (D.options.fo_lists) {
        expand_compact_fo(D, kUnboundedFoEntries);  // the lists and docking images of every copy
        D.stats.fo_motions = static_cast<long long>(D.motions.size());
      } else {
        // decompose() keeps the compact form only; the count from R's lists and the copies' motions.
        std::vector<std::vector<RigidMotion>> moves(parts_.size());
        for (int p : part_of)
          if (moves[size_t(p)].empty()) {
            moves[size_t(p)].push_back(RigidMotion::identity());
            for (int c : copies_of_part[size_t(p)]) moves[size_t(p)].push_back(copies_[size_t(c)].U);
          }
        D.stats.fo_motions = count_copied_fo_motions(R, moves, part_of);
      }
    } catch (const std::invalid_argument& e) {
      throw NotCopyable{e.what()};
    }
    return D;
  }

 private:
  int rep_part(size_t c) const { return rep_part_of_copy_[c]; }
  int full_id(int c, int i) const { return c < 0 ? i : full_of_[size_t(c)][size_t(index_on_part_[size_t(i)])]; }

  // The whole scene's triangle for R's triangle f (on copy c, or where it is for c = -1).
  int full_face(int c, int f) const {
    const int t = rep_to_full_[size_t(f)];
    return c < 0 ? t : copies_[size_t(c)].triangles[size_t(position_in_part_[size_t(t)])];
  }
  // The whole scene's plane of R's plane p on `part`, on copy c.
  int full_plane(int c, int p, int part) const {
    const auto it = face_on_plane_.find({part, p});
    if (it == face_on_plane_.end()) throw NotCopyable{"a piece on a plane without a face of its part"};
    return F_.face_plane[size_t(full_face(c, it->second))];
  }

  std::vector<std::array<double, 3>> moved_points(const std::vector<std::array<double, 3>>& line, int c) const {
    std::vector<std::array<double, 3>> out;
    out.reserve(line.size());
    for (const auto& p : line) out.push_back(moved_point(doubles_[size_t(c)].first, doubles_[size_t(c)].second, p));
    return out;
  }

  static ExactChart moved_chart(const ExactChart& ch, const RigidMotion& U) {
    return {U.apply(ch.o), U.rotate(ch.ea), U.rotate(ch.eb)};
  }
  // A border on a line p + t d keeps its parameters t under U (|R d| = |d|); in a chart, its arcs.
  static ExactBorder moved_border(ExactBorder b, const RigidMotion& U) {
    if (b.on_line) {
      b.p = U.apply(b.p);
      b.d = U.rotate(b.d);
    } else {
      b.chart = moved_chart(b.chart, U);
    }
    return b;
  }

  TileInstance moved_instance(const TileInstance& t, int c, int id, int part) const {
    TileInstance out;
    out.id = id;
    out.cls = t.cls;
    out.kind = t.kind;
    out.area = t.area;
    out.face = full_face(c, t.face);
    if (t.direction) out.direction = c < 0 ? *t.direction : canonical_direction(copies_[size_t(c)].U.rotate(*t.direction));
    for (const TilePiece& p : t.pieces) {
      TilePiece m;
      m.plane = full_plane(c, p.plane, part);
      m.convex = p.convex;
      for (const auto& loop : p.loops) {
        m.loops.push_back(c < 0 ? loop : moved_points(loop, c));
        // A mirror image reverses the loops' sense about the moved normal: reversed back.
        if (c >= 0 && improper_[size_t(c)]) std::reverse(m.loops.back().begin(), m.loops.back().end());
      }
      out.pieces.push_back(std::move(m));
    }
    return out;
  }

  const Scene& scene_;
  const Features& F_;
  const std::vector<std::vector<int>>& parts_;
  const std::vector<Copy>& copies_;
  const std::vector<int>& rep_to_full_;  // R's triangle -> the whole scene's
  const Features F_rep_;
  std::vector<int> rep_part_of_copy_;  // per copy: the part it copies
  std::vector<int> part_of_triangle_, position_in_part_;
  std::map<std::pair<int, int>, int> face_on_plane_;  // (part, R's plane) -> a face of R there
  std::vector<std::pair<std::array<double, 9>, std::array<double, 3>>> doubles_;  // U per copy, for display
  std::vector<char> improper_;  // per copy: U reflects
  std::vector<int> index_on_part_;         // R's instance -> its index among the instances of its part
  std::vector<std::vector<int>> full_of_;  // per copy: that index -> the copy's instance id
};

}  // namespace

std::optional<Decomposition> decompose_by_parts(const Scene& scene, const Options& options, const Routes& routes) {
  const auto t_start = Clock::now();
  if (sgn(options.r2) <= 0 || scene.triangles().empty()) return std::nullopt;  // the engine says why
  std::vector<std::vector<int>> parts;
  std::vector<int> rep_of_part;
  std::vector<Copy> copies;
  {
    ProgressStage stage("congruent parts", 0);
    parts = separated_parts(scene, sqrt_upper(options.r2));
    if (parts.size() < 2) return std::nullopt;
    std::map<std::vector<std::array<Rational, 3>>, std::vector<int>> reps_by_signature;
    rep_of_part.assign(parts.size(), -1);
    for (int p = 0; p < static_cast<int>(parts.size()); ++p) {
      std::vector<int>& reps = reps_by_signature[signature(scene, parts[size_t(p)])];
      // A few representatives per signature are tried (more would be quadratic in the parts).
      constexpr size_t kTried = 8;
      for (size_t r = 0; r < reps.size() && r < kTried; ++r)
        if (const int q = reps[r]; auto c = copy_onto(scene, parts[size_t(q)], parts[size_t(p)], p, options.oriented, options.reflections)) {
          rep_of_part[size_t(p)] = q;
          copies.push_back(std::move(*c));
          break;
        }
      if (rep_of_part[size_t(p)] < 0) {
        rep_of_part[size_t(p)] = p;
        reps.push_back(p);
      }
    }
  }
  if (copies.empty()) return std::nullopt;  // the engine on the whole scene, features and checks included
  progress_detail(std::to_string(parts.size()) + " parts, " + std::to_string(copies.size()) + " of them copies");
  // The whole scene's input checks, as the engine makes them (a part of a valid scene passes them).
  const Features F = extract_features(scene);
  if (options.oriented) check_orientable(scene, F);
  check_precision(scene, F, options.r2);

  // The representatives' scene: their triangles in the whole scene's order.
  std::vector<int> rep_triangles;
  for (size_t p = 0; p < parts.size(); ++p)
    if (rep_of_part[p] == static_cast<int>(p)) rep_triangles.insert(rep_triangles.end(), parts[p].begin(), parts[p].end());
  std::sort(rep_triangles.begin(), rep_triangles.end());
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
  {
    std::map<int, int> vertex_id;
    for (int t : rep_triangles) {
      std::array<int, 3> tri;
      for (int k = 0; k < 3; ++k) {
        const int v = scene.triangles()[size_t(t)][size_t(k)];
        const auto it = vertex_id.emplace(v, static_cast<int>(vertices.size())).first;
        if (it->second == static_cast<int>(vertices.size())) vertices.push_back(scene.vertices()[size_t(v)]);
        tri[size_t(k)] = it->second;
      }
      triangles.push_back(tri);
    }
  }
  const Scene rep_scene = Scene::from_triangles(std::move(vertices), std::move(triangles));
  // Its triangles back to the whole scene's (the cleaning of a clean scene changes nothing, checked).
  std::vector<int> rep_to_full;
  {
    std::map<Triangle, int> full_of;
    for (int t : rep_triangles) full_of.emplace(triangle_key(triangle_of(scene, t), true), t);
    for (int t = 0; t < static_cast<int>(rep_scene.triangles().size()); ++t) {
      const auto it = full_of.find(triangle_key(triangle_of(rep_scene, t), true));
      if (it == full_of.end()) return std::nullopt;
      rep_to_full.push_back(it->second);
    }
    if (rep_to_full.size() != rep_triangles.size()) return std::nullopt;
  }

  Engine engine(rep_scene, options, routes);
  Decomposition R = engine.run();
  const auto t_copies = Clock::now();
  try {
    ProgressStage stage("copies", 0);
    Replication replication(scene, F, parts, rep_of_part, copies, rep_scene, rep_to_full);
    Decomposition D = replication.run(std::move(R));
    D.stats.seconds.classes += since(t_copies);
    D.stats.seconds.total = since(t_start);
    return D;
  } catch (const NotCopyable& e) {
    progress_detail("congruent parts: " + e.why + "; the whole scene instead");
    return std::nullopt;
  }
}

}  // namespace microtiles::pipeline
