// compare: a decomposition against the exact one (see compare.hpp). Sample points are the centroids
// of the n^2 congruent sub-triangles of each exact tiles.ply triangle (n = ceil(longest edge /
// spacing)), each weighted by area / n^2, so per-triangle weights add up to the triangle's area.
#include "microtiles/compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <unordered_map>

#include "microtiles/queries.hpp"
#include "microtiles/render.hpp"
#include "microtiles/scene.hpp"
#include "util/cancel.hpp"
#include "geometry/point_triangle_distance.hpp"

namespace microtiles {

std::vector<int> max_weight_matching(const std::vector<std::vector<double>>& weight) {
  const int rows = static_cast<int>(weight.size());
  if (rows == 0) return {};
  const int cols = static_cast<int>(weight[0].size());
  const int n = std::max(rows, cols);
  double wmax = 0;
  for (const auto& r : weight)
    for (double w : r) wmax = std::max(wmax, w);
  // Minimum-cost assignment on cost = wmax - w over the square n x n matrix (padding costs wmax:
  // weight 0), with row/column potentials (the classical O(n^3) Hungarian method).
  auto cost = [&](int i, int j) { return (i < rows && j < cols) ? wmax - weight[i][j] : wmax; };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0), v(n + 1, 0);
  std::vector<int> p(n + 1, 0), way(n + 1, 0);  // p[j]: row assigned to column j (1-based)
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(n + 1, inf);
    std::vector<char> used(n + 1, 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j)
        if (!used[j]) {
          const double cur = cost(i0 - 1, j - 1) - u[i0] - v[j];
          if (cur < minv[j]) minv[j] = cur, way[j] = j0;
          if (minv[j] < delta) delta = minv[j], j1 = j;
        }
      for (int j = 0; j <= n; ++j)
        if (used[j])
          u[p[j]] += delta, v[j] -= delta;
        else
          minv[j] -= delta;
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0);
  }
  std::vector<int> match(rows, -1);
  for (int j = 1; j <= n; ++j)
    if (p[j] >= 1 && p[j] <= rows && j <= cols && weight[p[j] - 1][j - 1] > 0) match[p[j] - 1] = j - 1;
  return match;
}

namespace {

using D3 = std::array<double, 3>;
D3 sub(const D3& a, const D3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dotd(const D3& a, const D3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
D3 crossd(const D3& a, const D3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// Uniform hash grid of points or triangle boxes.
struct CellGrid {
  double cell = 1;
  std::unordered_map<uint64_t, std::vector<int>> cells;
  static uint64_t key(long i, long j, long k) {
    return (uint64_t(i + (1 << 20)) << 42) | (uint64_t(j + (1 << 20)) << 21) | uint64_t(k + (1 << 20));
  }
  long idx(double x) const { return long(std::floor(x / cell)); }
  void add_box(int id, const D3& lo, const D3& hi) {
    for (long i = idx(lo[0]); i <= idx(hi[0]); ++i)
      for (long j = idx(lo[1]); j <= idx(hi[1]); ++j)
        for (long k = idx(lo[2]); k <= idx(hi[2]); ++k) cells[key(i, j, k)].push_back(id);
  }
  const std::vector<int>* at(long i, long j, long k) const {
    auto it = cells.find(key(i, j, k));
    return it == cells.end() ? nullptr : &it->second;
  }
};

struct Sample {
  D3 p;
  double w;
  int exact_tri;
};

bool is_unassigned(const Decomposition& d, int instance) {
  return instance < 0 || instance >= static_cast<int>(d.instances.size()) ||
         d.instances[instance].kind == TileKind::Unassigned;
}

// Agreement of two labelings under a maximum-weight matching; overlap[(a, b)] = area.
double matched_area(const std::map<std::pair<int, int>, double>& overlap, std::map<int, int>* match_out) {
  // Connected components of the bipartite overlap graph are matched independently.
  std::map<int, int> ra, rb;
  for (const auto& [ab, w] : overlap) ra.emplace(ab.first, 0), rb.emplace(ab.second, 0);
  std::vector<int> parent;
  auto node = [&](std::map<int, int>& m, int id) -> int& { return m[id]; };
  int next = 0;
  for (auto& [a, x] : ra) x = next++;
  for (auto& [b, x] : rb) x = next++;
  parent.resize(next);
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  for (const auto& [ab, w] : overlap) parent[find(node(ra, ab.first))] = find(node(rb, ab.second));
  std::map<int, std::pair<std::vector<int>, std::vector<int>>> comps;
  for (const auto& [a, x] : ra) comps[find(x)].first.push_back(a);
  for (const auto& [b, x] : rb) comps[find(x)].second.push_back(b);
  double total = 0;
  for (const auto& [root, ab] : comps) {
    const auto& [as, bs] = ab;
    std::vector<std::vector<double>> w(as.size(), std::vector<double>(bs.size(), 0));
    for (size_t i = 0; i < as.size(); ++i)
      for (size_t j = 0; j < bs.size(); ++j) {
        auto it = overlap.find({as[i], bs[j]});
        if (it != overlap.end()) w[i][j] = it->second;
      }
    const std::vector<int> m = max_weight_matching(w);
    for (size_t i = 0; i < as.size(); ++i)
      if (m[i] >= 0) {
        total += w[i][m[i]];
        if (match_out) (*match_out)[as[i]] = bs[m[i]];
      }
  }
  return total;
}

}  // namespace

CompareResult compare_decompositions(const std::string& exact_dir, const std::string& other_dir,
                                     const CompareOptions& opt) {
  const Decomposition E = read_decomposition(exact_dir);
  const Decomposition O = read_decomposition(other_dir);
  const TriangleSoup se = load_render_input(exact_dir);
  const TriangleSoup so = load_render_input(other_dir);
  if (se.triangles.empty()) throw InputError(exact_dir + ": tiles.ply has no triangles");
  if (so.triangles.empty()) throw InputError(other_dir + ": tiles.ply has no triangles");
  CompareResult R;
  R.method = O.method;

  D3 lo = se.vertices[0], hi = se.vertices[0];
  for (const D3& p : se.vertices)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  const double diag = std::sqrt(dotd(sub(hi, lo), sub(hi, lo)));
  if (!(diag > 0)) throw InputError(exact_dir + ": tiles.ply is degenerate");
  const double other_h = O.h_text.empty() ? 0.0 : parse_rational(O.h_text).value_or(0).get_d();
  R.h = opt.h > 0 ? opt.h : (other_h > 0 ? other_h : diag / 512);
  R.spacing = opt.spacing > 0 ? opt.spacing : (other_h > 0 ? other_h / 2 : diag / 1024);
  if (!(R.spacing > 0) || !(R.h > 0) || !(opt.border_k >= 0)) throw InputError("compare: spacing, h and k must be positive");
  // At most ~kMaxSamples samples (n^2 per triangle, n = its longest side over the spacing): at
  // diag/1024 even a box needs millions. Doubles: sampling only.
  constexpr double kMaxSamples = 200000;
  double longest2 = 0;  // the sum of the triangles' squared longest sides
  for (const auto& t : se.triangles) {
    const D3 &a = se.vertices[t[0]], &b = se.vertices[t[1]], &c = se.vertices[t[2]];
    longest2 += std::max({dotd(sub(b, a), sub(b, a)), dotd(sub(c, b), sub(c, b)), dotd(sub(a, c), sub(a, c))});
  }
  if (longest2 / (R.spacing * R.spacing) > kMaxSamples) R.spacing = std::sqrt(longest2 / kMaxSamples);

  // Samples on the exact triangles.
  std::vector<Sample> samples;
  for (int t = 0; t < static_cast<int>(se.triangles.size()); ++t) {
    const D3 &a = se.vertices[se.triangles[t][0]], &b = se.vertices[se.triangles[t][1]], &c = se.vertices[se.triangles[t][2]];
    const double area = 0.5 * std::sqrt(dotd(crossd(sub(b, a), sub(c, a)), crossd(sub(b, a), sub(c, a))));
    if (!(area > 0)) continue;
    const double longest = std::sqrt(std::max({dotd(sub(b, a), sub(b, a)), dotd(sub(c, b), sub(c, b)), dotd(sub(a, c), sub(a, c))}));
    const long n = std::max(1L, long(std::ceil(longest / R.spacing)));
    const double w = area / double(n * n);
    auto emit = [&](double s, double r) {  // barycentric (1 - s - r, s, r) scaled by 1/n
      s /= double(n);
      r /= double(n);
      const double q = 1 - s - r;
      samples.push_back({{q * a[0] + s * b[0] + r * c[0], q * a[1] + s * b[1] + r * c[1], q * a[2] + s * b[2] + r * c[2]}, w, t});
    };
    for (long i = 0; i < n; ++i)
      for (long j = 0; i + j < n; ++j) {
        emit(i + 1.0 / 3, j + 1.0 / 3);
        if (i + j + 1 < n) emit(i + 2.0 / 3, j + 2.0 / 3);
      }
  }
  R.samples = static_cast<long long>(samples.size());

  // The other tessellation, indexed by triangle boxes.
  CellGrid og;
  og.cell = std::max(4 * R.spacing, diag / 256);
  for (int t = 0; t < static_cast<int>(so.triangles.size()); ++t) {
    D3 l = so.vertices[so.triangles[t][0]], h = l;
    for (int m = 1; m < 3; ++m)
      for (int k = 0; k < 3; ++k)
        l[k] = std::min(l[k], so.vertices[so.triangles[t][m]][k]), h[k] = std::max(h[k], so.vertices[so.triangles[t][m]][k]);
    og.add_box(t, l, h);
  }
  const double tol2 = std::pow(1e-6 * diag, 2);
  std::vector<int> other_tri(samples.size(), -1);
  for (size_t s = 0; s < samples.size(); ++s) {
    if (s % 1024 == 0) check_stop();
    const D3& p = samples[s].p;
    const auto* list = og.at(og.idx(p[0]), og.idx(p[1]), og.idx(p[2]));
    if (!list) continue;
    double best = tol2;
    for (int t : *list) {
      const double d2 = dist2_point_triangle(p, so.vertices[so.triangles[t][0]], so.vertices[so.triangles[t][1]],
                                             so.vertices[so.triangles[t][2]]);
      if (d2 <= best) best = d2, other_tri[s] = t;
    }
  }

  // Overlaps of classes and instances (the other's unassigned surface excluded).
  std::map<std::pair<int, int>, double> cls_overlap, inst_overlap;
  for (size_t s = 0; s < samples.size(); ++s) {
    R.area += samples[s].w;
    const int t = other_tri[s];
    const int oi = t < 0 ? -1 : so.instance[t];
    if (is_unassigned(O, oi)) {
      R.unassigned += samples[s].w;
      continue;
    }
    const int et = samples[s].exact_tri;
    cls_overlap[{se.cls[et], so.cls[t]}] += samples[s].w;
    inst_overlap[{se.instance[et], oi}] += samples[s].w;
  }
  std::map<int, int> cls_match;
  R.class_agreement = matched_area(cls_overlap, &cls_match) / R.area;
  R.instance_agreement = matched_area(inst_overlap, nullptr) / R.area;

  // Misassigned samples: near when an exact sample of another instance lies within k h.
  const double reach = opt.border_k * R.h;
  R.border = reach;
  CellGrid sg;
  sg.cell = std::max(reach, R.spacing);
  for (size_t s = 0; s < samples.size(); ++s) sg.add_box(static_cast<int>(s), samples[s].p, samples[s].p);
  for (size_t s = 0; s < samples.size(); ++s) {
    if (s % 1024 == 0) check_stop();
    const int t = other_tri[s];
    if (t < 0 || is_unassigned(O, so.instance[t])) continue;
    const int et = samples[s].exact_tri;
    auto it = cls_match.find(se.cls[et]);
    if (it != cls_match.end() && it->second == so.cls[t]) continue;
    bool near = false;
    const D3& p = samples[s].p;
    const long ci = sg.idx(p[0]), cj = sg.idx(p[1]), ck = sg.idx(p[2]);
    for (long i = ci - 1; i <= ci + 1 && !near; ++i)
      for (long j = cj - 1; j <= cj + 1 && !near; ++j)
        for (long k = ck - 1; k <= ck + 1 && !near; ++k) {
          const auto* list = sg.at(i, j, k);
          if (!list) continue;
          for (int q : *list)
            if (se.instance[samples[q].exact_tri] != se.instance[et] &&
                dotd(sub(samples[q].p, p), sub(samples[q].p, p)) <= reach * reach) {
              near = true;
              break;
            }
        }
    (near ? R.misassigned_near : R.misassigned_far) += samples[s].w;
  }

  // F_o agreement where both sides give motions (discrete in both), motions compared exactly.
  std::map<RigidMotion, int> exact_motion;
  for (size_t m = 0; m < E.motions.size(); ++m) exact_motion.emplace(E.motions[m], static_cast<int>(m));
  std::vector<std::vector<int>> other_fo(O.instances.size());
  for (size_t i = 0; i < O.instances.size(); ++i) {
    for (int m : O.instances[i].motions) {
      auto it = exact_motion.find(O.motions[m]);
      other_fo[i].push_back(it == exact_motion.end() ? -1 - m : it->second);
    }
    std::sort(other_fo[i].begin(), other_fo[i].end());
  }
  double both = 0, equal = 0;
  for (size_t s = 0; s < samples.size(); ++s) {
    const int t = other_tri[s];
    if (t < 0) continue;
    const int ei = se.instance[samples[s].exact_tri], oi = so.instance[t];
    if (ei < 0 || ei >= static_cast<int>(E.instances.size()) || oi < 0 || oi >= static_cast<int>(O.instances.size())) continue;
    if (E.instances[ei].kind != TileKind::Discrete || O.instances[oi].kind != TileKind::Discrete) continue;
    both += samples[s].w;
    if (E.instances[ei].motions == other_fo[oi]) equal += samples[s].w;
  }
  if (both > 0) R.fo_agreement = equal / both;

  for (const auto& c : E.classes) R.exact_classes += c.kind != TileKind::Unassigned;
  for (const auto& c : O.classes) R.other_classes += c.kind != TileKind::Unassigned;
  for (const auto& i : E.instances) R.exact_instances += i.kind != TileKind::Unassigned;
  for (const auto& i : O.instances) R.other_instances += i.kind != TileKind::Unassigned;
  return R;
}

void write_compare_table(const CompareResult& r, std::ostream& out) {
  char buf[256];
  auto line = [&](const char* fmt, auto... a) {
    std::snprintf(buf, sizeof buf, fmt, a...);
    out << buf;
  };
  line("%-22s %10s %10s %8s\n", "", "exact", r.method.c_str(), "diff");
  line("%-22s %10d %10d %+8d\n", "classes", r.exact_classes, r.other_classes, r.other_classes - r.exact_classes);
  line("%-22s %10d %10d %+8d\n", "instances", r.exact_instances, r.other_instances, r.other_instances - r.exact_instances);
  line("%-22s %10.6f\n", "surface area", r.area);
  line("%-22s %10.6f\n", "class agreement", r.class_agreement);
  line("%-22s %10.6f\n", "instance agreement", r.instance_agreement);
  line("%-22s %10.6f  (%.4f%%)\n", "unassigned area", r.unassigned, 100 * r.unassigned / r.area);
  line("%-22s %10.6f  (within k*h = %.6g of an exact border)\n", "misassigned, border", r.misassigned_near, r.border);
  line("%-22s %10.6f\n", "misassigned, far", r.misassigned_far);
  if (r.fo_agreement >= 0)
    line("%-22s %10.6f\n", "F_o agreement", r.fo_agreement);
  else
    line("%-22s %10s\n", "F_o agreement", "n/a");
  line("%-22s %10lld  (spacing %.6g, h %.6g)\n", "samples", r.samples, r.spacing, r.h);
  const bool ok = r.misassigned_far <= 1e-9 * r.area;
  out << "verdict: " << (ok ? "agrees up to discretisation" : "real differences (misassigned far from borders)") << "\n";
}

void write_compare_csv(const std::vector<std::string>& names, const std::vector<CompareResult>& rows, std::ostream& out) {
  out << "name,method,h,exact_classes,other_classes,exact_instances,other_instances,area,class_agreement,"
         "instance_agreement,unassigned,misassigned_near,misassigned_far,fo_agreement,samples\n";
  char buf[512];
  for (size_t i = 0; i < rows.size(); ++i) {
    const CompareResult& r = rows[i];
    std::snprintf(buf, sizeof buf, "%s,%s,%.9g,%d,%d,%d,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%lld\n",
                  names[i].c_str(), r.method.c_str(), r.h, r.exact_classes, r.other_classes, r.exact_instances,
                  r.other_instances, r.area, r.class_agreement, r.instance_agreement, r.unassigned,
                  r.misassigned_near, r.misassigned_far, r.fo_agreement, r.samples);
    out << buf;
  }
}

}  // namespace microtiles
