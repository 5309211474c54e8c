// The interchange outputs of SPEC §4: decomposition.json, tiles.ply and the summaries.
// Everything here is deterministic: the same Decomposition gives byte-identical text.
#include "microtiles/export.hpp"

#include "io/compact_fo.hpp"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "io/exact_json.hpp"
#include "io/atomic_file.hpp"
#include "geometry/cdt_domains.hpp"
#include "microtiles/queries.hpp"
#include "util/progress.hpp"
#include "util/splitmix64.hpp"

namespace microtiles {

const char* to_string(TileKind k) {
  switch (k) {
    case TileKind::Planar: return "planar";
    case TileKind::Extrusion: return "extrusion";
    case TileKind::Discrete: return "discrete";
    case TileKind::Unassigned: return "unassigned";
  }
  return "discrete";
}

namespace {

using ojson = nlohmann::ordered_json;

// The fields decomposition.json and the --json summary share, in their order: the conventions,
// whether the result is complete, what the input cleaning dropped.
void conventions_and_outcome(const Decomposition& d, ojson& j) {
  j["oriented"] = d.options.oriented;
  j["reflections"] = d.options.reflections;
  j["complete"] = d.complete;
  j["irrational_alignments"] = d.irrational_alignments;
  j["irrational_unresolved"] = d.irrational_unresolved;
  j["dropped_degenerate"] = d.dropped_degenerate;
  j["dropped_duplicate"] = d.dropped_duplicate;
}

ojson pruning_json(const PruningStats& p) {
  return {{"enabled", p.enabled}, {"generated", p.generated}, {"corner", p.corner}, {"line", p.line}};
}

ojson seconds_json(const StageSeconds& s) {
  ojson j;
  j["read"] = s.read;
  j["features"] = s.features;
  j["candidates"] = s.candidates;
  j["slippage"] = s.slippage;
  j["regions"] = s.regions;
  j["overlay"] = s.overlay;
  j["classes"] = s.classes;
  j["adjacency"] = s.adjacency;
  j["total"] = s.total;
  return j;
}

// ---------------------------------------------------------------------------------------------
// Tessellation of one tile piece (display only: doubles are fine here).

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
struct FaceInfo {
  int nesting_level = -1;
  bool in_domain() const { return nesting_level % 2 == 1; }
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;  // index into the piece's 3D points
using Fbb = CGAL::Triangulation_face_base_with_info_2<FaceInfo, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K, Fbb>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;
using P2 = K::Point_2;
using D3 = std::array<double, 3>;

struct Mesh {
  std::vector<D3> vertices;
  std::vector<std::array<int, 3>> faces;
};

bool finite(const D3& p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

// A convex loop (voxel cube cuts) as a fan from its first point; collinear slivers carry no area
// and are skipped.
size_t fan(const std::vector<D3>& loop, Mesh& mesh) {
  size_t added = 0;
  const int base = int(mesh.vertices.size());
  for (const D3& p : loop) mesh.vertices.push_back(p);
  for (size_t i = 1; i + 1 < loop.size(); ++i) {
    const D3 &a = loop[0], &b = loop[i], &c = loop[i + 1];
    const D3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double cx = u[1] * v[2] - u[2] * v[1], cy = u[2] * v[0] - u[0] * v[2], cz = u[0] * v[1] - u[1] * v[0];
    if (!(cx * cx + cy * cy + cz * cz > 0)) continue;
    mesh.faces.push_back({base, base + int(i), base + int(i) + 1});
    ++added;
  }
  return added;
}

// The piece's loops without repeated consecutive points (and a repeated closing point); loops
// with fewer than three distinct points carry no area: a degenerate outer loop drops the piece
// (empty result), a degenerate hole is ignored.
std::vector<std::vector<D3>> distinct_loops(const TilePiece& piece) {
  std::vector<std::vector<D3>> loops;
  for (const auto& loop : piece.loops) {
    std::vector<D3> l;
    for (const auto& p : loop)
      if (l.empty() || l.back() != p) l.push_back(p);
    while (l.size() > 1 && l.back() == l.front()) l.pop_back();
    if (l.size() < 3) {
      if (loops.empty()) return {};
      continue;
    }
    loops.push_back(std::move(l));
  }
  return loops;
}

// The plane of a loop for tessellation: Newell's normal n, the coordinates (u, v) it is projected
// to (dropping the normal's largest coordinate k) and n . x = c through the loop's centroid (to
// lift intersection points back).
struct Projection {
  D3 n{0, 0, 0};
  int k = 0, u = 1, v = 2;
  double c = 0;
};

std::optional<Projection> projection_of(const std::vector<D3>& outer) {
  Projection pr;
  D3& n = pr.n;
  for (size_t i = 0; i < outer.size(); ++i) {
    const D3& a = outer[i];
    const D3& b = outer[(i + 1) % outer.size()];
    n[0] += (a[1] - b[1]) * (a[2] + b[2]);
    n[1] += (a[2] - b[2]) * (a[0] + b[0]);
    n[2] += (a[0] - b[0]) * (a[1] + b[1]);
  }
  for (int i = 1; i < 3; ++i)
    if (std::abs(n[i]) > std::abs(n[pr.k])) pr.k = i;
  if (!(std::abs(n[pr.k]) > 0)) return std::nullopt;
  pr.u = (pr.k + 1) % 3, pr.v = (pr.k + 2) % 3;  // cyclic: keeps orientation when n[k] > 0
  for (const auto& p : outer) pr.c += n[0] * p[0] + n[1] * p[1] + n[2] * p[2];
  pr.c /= double(outer.size());
  return pr;
}

// The loops' points (one per projected position) and their segments with multiplicities; a
// segment present an even number of times cancels (even-odd rule), so the parity flood fill stays
// right where loops share an edge.
std::map<std::pair<int, int>, int> loop_segments(const std::vector<std::vector<D3>>& loops, const Projection& pr,
                                                 std::vector<D3>& pts) {
  std::map<std::pair<double, double>, int> index2d;
  auto point_id = [&](const D3& p) {
    auto key = std::make_pair(p[pr.u], p[pr.v]);
    auto it = index2d.find(key);
    if (it != index2d.end()) return it->second;
    int id = int(pts.size());
    pts.push_back(p);
    index2d.emplace(key, id);
    return id;
  };
  std::map<std::pair<int, int>, int> segments;
  for (const auto& loop : loops) {
    for (size_t i = 0; i < loop.size(); ++i) {
      int a = point_id(loop[i]), b = point_id(loop[(i + 1) % loop.size()]);
      if (a == b) continue;
      ++segments[std::minmax(a, b)];
    }
  }
  return segments;
}

// Appends the triangles of `piece` to `mesh`; returns the number of faces added (0 if degenerate).
size_t tessellate(const TilePiece& piece, Mesh& mesh) {
  if (piece.convex && piece.loops.size() == 1 && piece.loops[0].size() >= 3) {
    for (const auto& p : piece.loops[0])
      if (!finite(p)) return 0;
    return fan(piece.loops[0], mesh);
  }
  if (piece.loops.empty() || piece.loops[0].size() < 3) return 0;
  for (const auto& loop : piece.loops)
    for (const auto& p : loop)
      if (!finite(p)) return 0;
  const std::vector<std::vector<D3>> loops = distinct_loops(piece);
  if (loops.empty()) return 0;
  const std::optional<Projection> proj = projection_of(loops[0]);
  if (!proj) return 0;
  const D3& n = proj->n;
  const int k = proj->k, u = proj->u, v = proj->v;
  std::vector<D3> pts;
  const std::map<std::pair<int, int>, int> segments = loop_segments(loops, *proj, pts);

  Cdt cdt;
  std::vector<Cdt::Vertex_handle> vh(pts.size());
  std::vector<bool> used(pts.size(), false);
  for (const auto& [s, count] : segments)
    if (count % 2 == 1) used[s.first] = used[s.second] = true;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!used[i]) continue;
    const size_t before = cdt.number_of_vertices();
    vh[i] = cdt.insert(P2(pts[i][u], pts[i][v]));
    if (cdt.number_of_vertices() != before) vh[i]->info() = int(i);
  }
  for (const auto& [s, count] : segments)
    if (count % 2 == 1 && vh[s.first] != vh[s.second]) cdt.insert_constraint(vh[s.first], vh[s.second]);
  if (cdt.dimension() < 2) return 0;
  // Vertices created where constraints cross carry no input point.
  std::set<Cdt::Vertex_handle> inserted;
  for (size_t i = 0; i < pts.size(); ++i)
    if (used[i]) inserted.insert(vh[i]);
  for (Cdt::Vertex_handle w : cdt.finite_vertex_handles())
    if (!inserted.count(w)) w->info() = -1;
  mark_domains(cdt);

  // Emit vertices lazily (only those used by inside faces), in CDT iteration order.
  std::map<Cdt::Vertex_handle, int> out_index;
  auto out_vertex = [&](Cdt::Vertex_handle w) {
    auto it = out_index.find(w);
    if (it != out_index.end()) return it->second;
    D3 p;
    int info = w->info();
    if (info >= 0 && info < int(pts.size()) && pts[info][u] == w->point().x() &&
        pts[info][v] == w->point().y()) {
      p = pts[info];
    } else {  // a point created at a constraint intersection: lift it onto the plane
      p[u] = w->point().x();
      p[v] = w->point().y();
      p[k] = (proj->c - n[u] * p[u] - n[v] * p[v]) / n[k];
    }
    int id = int(mesh.vertices.size());
    mesh.vertices.push_back(p);
    out_index.emplace(w, id);
    return id;
  };
  size_t added = 0;
  for (Cdt::Face_handle f : cdt.finite_face_handles()) {
    if (!f->info().in_domain()) continue;
    int a = out_vertex(f->vertex(0)), b = out_vertex(f->vertex(1)), cc = out_vertex(f->vertex(2));
    if (n[k] > 0)
      mesh.faces.push_back({a, b, cc});
    else
      mesh.faces.push_back({a, cc, b});
    ++added;
  }
  return added;
}

// ---------------------------------------------------------------------------------------------
// Colours.

using RGB = std::array<int, 3>;
const RGB kPlanarGrey{160, 160, 160};
const RGB kExtrusionYellow{230, 200, 40};
const RGB kUnassignedDark{64, 64, 64};
// Okabe-Ito, without its yellow, grey and black.
const RGB kPalette[] = {{230, 159, 0},  {86, 180, 233},  {0, 158, 115},
                        {0, 114, 178},  {213, 94, 0},    {204, 121, 167}};

RGB discrete_colour(int cls) {
  const size_t np = sizeof(kPalette) / sizeof(kPalette[0]);
  if (cls >= 0 && size_t(cls) < np) return kPalette[cls];
  // Deterministic extension: hash the class id; reject greyish and yellowish colours.
  uint64_t h = splitmix64(uint64_t(int64_t(cls)));
  for (;;) {
    RGB c{int(h & 0xff), int((h >> 8) & 0xff), int((h >> 16) & 0xff)};
    int mx = std::max({c[0], c[1], c[2]}), mn = std::min({c[0], c[1], c[2]});
    bool greyish = mx - mn < 70;
    bool yellowish = c[0] > 170 && c[1] > 150 && c[2] < 110;
    bool too_dark = mx < 60;
    if (!greyish && !yellowish && !too_dark) return c;
    h = splitmix64(h);
  }
}

RGB colour_of(const TileInstance& inst) {
  switch (inst.kind) {
    case TileKind::Planar: return kPlanarGrey;
    case TileKind::Extrusion: return kExtrusionYellow;
    case TileKind::Discrete: return discrete_colour(inst.cls);
    case TileKind::Unassigned: return kUnassignedDark;
  }
  return kPlanarGrey;
}

}  // namespace

std::array<unsigned char, 3> tile_colour(TileKind kind, int cls) {
  TileInstance inst;
  inst.kind = kind;
  inst.cls = cls;
  RGB c = colour_of(inst);
  return {static_cast<unsigned char>(c[0]), static_cast<unsigned char>(c[1]), static_cast<unsigned char>(c[2])};
}

namespace {

void append_double(std::string& s, double x) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, x);  // shortest round-trip form, locale-free
  s.append(buf, r.ptr);
}

struct KindCounts {
  int planar = 0, extrusion = 0, discrete = 0, unassigned = 0;
  void add(TileKind k) {
    if (k == TileKind::Planar) ++planar;
    else if (k == TileKind::Extrusion) ++extrusion;
    else if (k == TileKind::Unassigned) ++unassigned;
    else ++discrete;
  }
};

}  // namespace

// -----------------------------------------------------------------------------------------------

namespace {
// The identity and every motion of some F_o (exact engine; the voxel method: its motions): all of
// d.motions while the lists are held, else counted by the engine.
long long fo_motion_count(const Decomposition& d) {
  return d.options.fo_lists ? static_cast<long long>(d.motions.size()) : d.stats.fo_motions;
}

ojson group_json(const ClassGroup& g) {
  ojson o;
  o["self_order"] = g.self_motions.size();
  o["n"] = g.n;
  o["structure"] = "G_tau wr S_n";
  o["order"] = g.order;  // |G_tau|^n * n!, exact decimal
  o["consistent"] = g.consistent;
  return o;
}
}  // namespace

void write_json(const Decomposition& d, std::ostream& out, const WriteOptions& w) {
  if (w.fo_lists) require_fo_lists(d, "--fo-lists");
  ojson j;
  j["format"] = "microtiles/2";
  j["input"] = d.input;
  j["r"] = d.options.r_text;
  j["r2"] = to_string(d.options.r2);
  conventions_and_outcome(d, j);
  j["method"] = d.method;
  if (!d.h_text.empty()) j["h"] = d.h_text;  // voxel only: the cube side, exact

  // Instances of a class in compact form carry their canonical motion; the lists are written
  // for the others and, with --fo-lists, for every instance. With a compact form "transforms"
  // holds only the motions written, renumbered in their order (so every list stays sorted);
  // without one (the voxel method: its generated motions) and with --fo-lists, every motion.
  auto compact = [&](const TileInstance& inst) { return inst.canonical >= 0; };
  auto lists = [&](const TileInstance& inst) { return inst.kind == TileKind::Discrete && (w.fo_lists || !compact(inst)); };
  const bool every_motion = w.fo_lists || std::none_of(d.instances.begin(), d.instances.end(), compact);
  std::vector<int> id_of(d.motions.size(), every_motion ? 0 : -1);
  if (!d.motions.empty()) id_of[0] = 0;
  for (const TileInstance& inst : d.instances) {
    if (compact(inst)) id_of[size_t(inst.canonical)] = 0;
    if (lists(inst))
      for (int m : inst.motions) id_of[size_t(m)] = 0;
  }
  for (const TileClass& c : d.classes)
    for (int m : c.stabilizer) id_of[size_t(m)] = 0;
  ojson transforms = ojson::array();
  for (size_t i = 0; i < d.motions.size(); ++i) {
    if (id_of[i] < 0) continue;
    id_of[i] = static_cast<int>(transforms.size());
    const RigidMotion& m = d.motions[i];
    ojson t;
    t["id"] = id_of[i];
    ojson rot = ojson::array();
    for (int r = 0; r < 3; ++r)
      rot.push_back(ojson::array({to_string(m.R[3 * r]), to_string(m.R[3 * r + 1]), to_string(m.R[3 * r + 2])}));
    t["rotation"] = std::move(rot);
    t["translation"] = exact_json::vec(m.t);
    transforms.push_back(std::move(t));
  }
  j["transforms"] = std::move(transforms);
  auto ids = [&](const std::vector<int>& motions) {
    ojson a = ojson::array();
    for (int m : motions) a.push_back(id_of[size_t(m)]);
    return a;
  };

  ojson instances = ojson::array();
  for (const TileInstance& inst : d.instances) {
    ojson i;
    i["id"] = inst.id;
    i["class"] = inst.cls;
    i["kind"] = to_string(inst.kind);
    if (compact(inst)) i["canonical"] = id_of[size_t(inst.canonical)];
    if (lists(inst)) {
      i["transforms"] = ids(inst.motions);
      i["images"] = inst.images;  // extension of SPEC §4: the instance each transform maps this onto
    }
    if (inst.kind == TileKind::Extrusion && inst.direction) i["direction"] = exact_json::vec(*inst.direction);
    i["area"] = inst.area;
    instances.push_back(std::move(i));
  }
  j["instances"] = std::move(instances);

  // Extension of SPEC §4: per discrete class its permutation group G_tau wr S_n (queries.hpp).
  std::map<int, const ClassGroup*> group_of;
  const std::vector<ClassGroup> groups = permutation_groups(d);
  for (const ClassGroup& g : groups) group_of[g.cls] = &g;
  ojson classes = ojson::array();
  for (const TileClass& c : d.classes) {
    ojson o;
    o["id"] = c.id;
    o["kind"] = to_string(c.kind);
    o["instances"] = c.instances;
    if (c.representative >= 0) {
      o["representative"] = c.representative;
      o["stabilizer"] = ids(c.stabilizer);
      o["docking"] = c.docking;
    }
    if (auto it = group_of.find(c.id); it != group_of.end()) o["group"] = group_json(*it->second);
    classes.push_back(std::move(o));
  }
  j["classes"] = std::move(classes);

  const Stats& s = d.stats;
  ojson st;
  st["triangles"] = s.triangles;
  st["vertices"] = s.vertices;
  st["planes"] = s.planes;
  st["feature_edges"] = s.feature_edges;
  st["feature_lines"] = s.feature_lines;
  st["frames"] = s.frames;
  st["candidates"] = s.candidates;
  st["motions"] = s.motions;
  st["fo_motions"] = fo_motion_count(d);
  st["tiles"] = d.instances.size();
  st["classes"] = d.classes.size();
  if (d.method == "voxel") st["cubes"] = s.cubes;
  if (s.copied_parts > 0) st["copied_parts"] = s.copied_parts;
  if (d.method == "exact") {
    st["windows"] = {{"eroded", s.windows_eroded}, {"covered", s.windows_covered}};
    st["cells"] = {{"computed", s.cells_computed}, {"carried", s.cells_carried}};
  }
  if (s.pruning) st["pruning"] = pruning_json(*s.pruning);
  st["seconds"] = seconds_json(s.seconds);
  j["stats"] = std::move(st);

  // Extension of SPEC §4, after its keys: pairs of instances sharing a border of positive length (exact decision),
  // with its length and polylines (display), docking images and, with --exact-boundaries, its exact
  // pieces.
  ojson adjacency = ojson::array();
  for (const TileAdjacency& a : d.adjacency) {
    ojson o;
    o["instances"] = {a.a, a.b};
    o["length"] = a.length;
    o["polylines"] = a.polylines;
    if (a.carrier >= 0) o["carrier"] = a.carrier;
    if (!a.images.empty() && (w.fo_lists || a.carrier < 0)) o["images"] = a.images;
    if (!a.exact.empty()) o["exact"] = exact_json::borders(a.exact);
    adjacency.push_back(std::move(o));
  }
  j["adjacency"] = std::move(adjacency);

  out << j.dump(1, ' ', false, ojson::error_handler_t::replace) << '\n';  // a path need not be UTF-8
}

void write_ply(const Decomposition& d, std::ostream& out) {
  Mesh mesh;
  struct FaceTag {
    int instance, cls;
    RGB rgb;
  };
  std::vector<FaceTag> tags;
  for (const TileInstance& inst : d.instances) {
    const RGB rgb = colour_of(inst);
    for (const TilePiece& piece : inst.pieces) {
      size_t added = 0;
      try {
        added = tessellate(piece, mesh);
      } catch (const std::exception&) {
        added = 0;  // a piece CGAL refuses (should not happen) is skipped, never fatal
      }
      tags.insert(tags.end(), added, FaceTag{inst.id, inst.cls, rgb});
    }
  }
  // A piece that threw may have left vertices behind; they are harmless (unreferenced).
  std::string s;
  s += "ply\nformat ascii 1.0\ncomment microtiles/1 tiles\n";
  s += "element vertex " + std::to_string(mesh.vertices.size()) + "\n";
  s += "property double x\nproperty double y\nproperty double z\n";
  s += "element face " + std::to_string(mesh.faces.size()) + "\n";
  s += "property list uchar int vertex_indices\n";
  s += "property int instance\nproperty int class\n";
  s += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  s += "end_header\n";
  for (const D3& p : mesh.vertices) {
    append_double(s, p[0]);
    s += ' ';
    append_double(s, p[1]);
    s += ' ';
    append_double(s, p[2]);
    s += '\n';
  }
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    const FaceTag& g = tags[f];
    s += "3 " + std::to_string(t[0]) + ' ' + std::to_string(t[1]) + ' ' + std::to_string(t[2]) + ' ' +
         std::to_string(g.instance) + ' ' + std::to_string(g.cls) + ' ' + std::to_string(g.rgb[0]) + ' ' +
         std::to_string(g.rgb[1]) + ' ' + std::to_string(g.rgb[2]) + '\n';
  }
  out << s;
}

namespace {
// A long exact decimal for a one-line summary: "1234...789 (412 digits)".
std::string short_integer(const std::string& digits) {
  if (digits.size() <= 30) return digits;
  return digits.substr(0, 12) + "..." + digits.substr(digits.size() - 6) + " (" + std::to_string(digits.size()) + " digits)";
}
}  // namespace

void write_summary(const Decomposition& d, std::ostream& out) {
  KindCounts ci, cc;
  for (const auto& i : d.instances) ci.add(i.kind);
  for (const auto& c : d.classes) cc.add(c.kind);
  std::string s;
  s += "input:       " + d.input + "\n";
  if (d.method != "exact") s += "method:      " + d.method + "  (h = " + d.h_text + ")\n";
  s += "r:           " + d.options.r_text + "  (r^2 = " + to_string(d.options.r2) + ")\n";
  s += std::string("convention:  ") + (d.options.oriented ? "oriented" : "unoriented (paper)") +
       (d.options.reflections ? ", reflections admitted" : ", proper motions only") + "\n";
  s += "motions:     " + std::to_string(fo_motion_count(d)) +
       (d.stats.motions > fo_motion_count(d) ? "  (of " + std::to_string(d.stats.motions) + " tested)" : "") + "\n";
  s += "classes:     " + std::to_string(d.classes.size()) + "  (planar " + std::to_string(cc.planar) +
       ", extrusion " + std::to_string(cc.extrusion) + ", discrete " + std::to_string(cc.discrete) +
       (cc.unassigned ? ", unassigned " + std::to_string(cc.unassigned) : std::string()) + ")\n";
  s += "instances:   " + std::to_string(d.instances.size()) + "  (planar " + std::to_string(ci.planar) +
       ", extrusion " + std::to_string(ci.extrusion) + ", discrete " + std::to_string(ci.discrete) +
       (ci.unassigned ? ", unassigned " + std::to_string(ci.unassigned) : std::string()) + ")\n";
  s += std::string("complete:    ") + (d.complete ? "yes" : "no") + "\n";
  if (!d.complete)
    s += "INCOMPLETE: " + std::to_string(d.irrational_unresolved) + " irrational alignments not excluded (of " +
         std::to_string(d.irrational_alignments) + ")\n";
  s += "dropped:     " + std::to_string(d.dropped_degenerate) + " degenerate triangles" +
       (d.dropped_duplicate > 0 ? ", " + std::to_string(d.dropped_duplicate) + " duplicate" : "") + "\n";
  {
    const std::vector<ClassGroup> groups = permutation_groups(d);
    const size_t shown = std::min<size_t>(groups.size(), 12);
    if (!groups.empty()) s += "groups:      G_tau wr S_n per discrete class (order |G_tau|^n * n!)\n";
    for (size_t k = 0; k < shown; ++k) {
      const ClassGroup& g = groups[k];
      s += "  class " + std::to_string(g.cls) + ": |G_tau| = " + std::to_string(g.self_motions.size()) +
           ", n = " + std::to_string(g.n) + ", order " + short_integer(g.order) + (g.consistent ? "" : " (inconsistent images)") + "\n";
    }
    if (groups.size() > shown)
      s += "  ... " + std::to_string(groups.size() - shown) + " more in decomposition.json\n";
  }
  if (const auto& p = d.stats.pruning)
    s += std::string("pruning:     ") + (p->enabled ? "App. B" : "off") + ", " + std::to_string(p->generated) +
         " generated, " + std::to_string(p->corner) + " at corners, " + std::to_string(p->line) + " along lines\n";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", d.stats.seconds.total);
  s += std::string("time:        ") + buf + " s\n";
  out << s;
}

void write_summary_json(const Decomposition& d, std::ostream& out) {
  KindCounts ci, cc;
  for (const auto& i : d.instances) ci.add(i.kind);
  for (const auto& c : d.classes) cc.add(c.kind);
  ojson j;
  j["input"] = d.input;
  j["r"] = d.options.r_text;
  conventions_and_outcome(d, j);
  j["triangles"] = d.stats.triangles;
  j["feature_edges"] = d.stats.feature_edges;
  j["frames"] = d.stats.frames;
  j["candidates"] = d.stats.candidates;
  j["motions"] = d.stats.motions;
  j["transforms"] = fo_motion_count(d);
  j["tiles"] = d.instances.size();
  j["classes"] = d.classes.size();
  j["classes_by_kind"] = ojson{{"planar", cc.planar}, {"extrusion", cc.extrusion}, {"discrete", cc.discrete}};
  j["instances_by_kind"] = ojson{{"planar", ci.planar}, {"extrusion", ci.extrusion}, {"discrete", ci.discrete}};
  if (d.method != "exact") {
    j["method"] = d.method;
    j["h"] = d.h_text;
    j["classes_by_kind"]["unassigned"] = cc.unassigned;
    j["instances_by_kind"]["unassigned"] = ci.unassigned;
  }
  if (d.stats.pruning) j["pruning"] = pruning_json(*d.stats.pruning);
  j["seconds"] = seconds_json(d.stats.seconds);
  out << j.dump(-1, ' ', false, ojson::error_handler_t::replace) << '\n';
}

void write_decomposition_files(const Decomposition& d, const std::string& dir,
                               const std::vector<std::pair<std::string, std::string>>& extra,
                               const WriteOptions& options) {
  ProgressStage stage("writing " + dir, 0);
  make_output_dir(dir, "the output folder");
  OutputSet set;
  write_ply(d, set.add(dir + "/tiles.ply"));
  for (const auto& [name, text] : extra) set.add(dir + "/" + name) << text;
  write_json(d, set.add(dir + "/decomposition.json"), options);  // last: readers look for it first
  set.commit();
}

}  // namespace microtiles
