// Stage 4 of the voxel method (voxel.cpp): per kept motion T and window W, the mismatch cubes of
// Δ_T, an exact squared Euclidean distance transform over W grown by r, and T annotated on the
// occupied discrete cubes of W whose squared distance to every mismatch is >= (r/h)^2.
#include "voxel/voxel_engine.hpp"

namespace microtiles::voxel {

namespace {

// Exact squared Euclidean distance transform along one axis (Felzenszwalb-Huttenlocher lower
// envelope), in integers: parabola intersections are compared by cross-multiplication.
constexpr int64_t kFar = std::numeric_limits<int64_t>::max() / 4;
void edt_line(const int64_t* f, int64_t* d, int n, int stride, std::vector<int>& v, std::vector<int64_t>& out) {
  v.clear();
  auto F = [&](int q) { return f[int64_t(q) * stride] + int64_t(q) * q; };
  for (int q = 0; q < n; ++q) {
    if (f[int64_t(q) * stride] >= kFar) continue;
    while (v.size() >= 2) {
      const int a = v[v.size() - 2], b = v.back();
      // b is hidden when s(b, q) <= s(a, b), s(x, y) = (F(y) - F(x)) / (2 (y - x)).
      if (i128(F(q) - F(b)) * (b - a) <= i128(F(b) - F(a)) * (q - b))
        v.pop_back();
      else
        break;
    }
    v.push_back(q);
  }
  out.assign(n, kFar);
  if (!v.empty()) {
    size_t j = 0;
    for (int x = 0; x < n; ++x) {
      while (j + 1 < v.size() && i128(F(v[j + 1]) - F(v[j])) <= i128(2) * x * (v[j + 1] - v[j])) ++j;
      const int64_t dx = x - v[j];
      out[x] = dx * dx + f[int64_t(v[j]) * stride];
    }
  }
  for (int x = 0; x < n; ++x) d[int64_t(x) * stride] = out[x];
}

// The squared distances to the cells of f at 0, in place over the index box of size dim.
void distance_transform(std::vector<int64_t>& f, const Idx& dim, std::vector<int>& env, std::vector<int64_t>& line) {
  const int64_t vol = static_cast<int64_t>(f.size());
  std::vector<int64_t> g(vol);
  for (int i = 0; i < dim[0]; ++i)
    for (int j = 0; j < dim[1]; ++j) {
      const int64_t base = (int64_t(i) * dim[1] + j) * dim[2];
      edt_line(&f[base], &g[base], dim[2], 1, env, line);
    }
  for (int i = 0; i < dim[0]; ++i)
    for (int k = 0; k < dim[2]; ++k) {
      const int64_t base = int64_t(i) * dim[1] * dim[2] + k;
      edt_line(&g[base], &f[base], dim[1], dim[2], env, line);
    }
  for (int j = 0; j < dim[1]; ++j)
    for (int k = 0; k < dim[2]; ++k) {
      const int64_t base = int64_t(j) * dim[2] + k;
      edt_line(&f[base], &g[base], dim[0], dim[1] * dim[2], env, line);
    }
  f.swap(g);
}

}  // namespace

// Per-motion annotation, in parallel; merged in motion order so F_o lists come out sorted.
void VoxelEngine::annotate_all(Decomposition& D) {
  const auto t = Clock::now();
  const int n = static_cast<int>(keys_.size());
  const int nm = static_cast<int>(C_.motions.size());
  std::vector<std::vector<int>> annotated(nm);
  parallel_for(nm - 1, opt_.threads, [&](int i) {
    check_stop();  // Ctrl-C (src/util/cancel.hpp), rethrown by parallel_for
    annotated[i + 1] = annotate(i + 1);
  });
  fo_.assign(n, {0});
  for (int m = 1; m < nm; ++m)
    for (int ci : annotated[m]) fo_[ci].push_back(m);
  annotated.clear();
  D.stats.seconds.overlay = since(t);
}

std::vector<int> VoxelEngine::annotate(int m) const {
  const CubeMap T = cube_map(C_.motions[m]);
  std::vector<int> out;
  std::vector<int> env;
  std::vector<int64_t> line;
  for (const auto& [lo, hi] : window_boxes(m)) {
    Idx blo, dim;
    int64_t vol = 1;
    for (int k = 0; k < 3; ++k) {
      blo[k] = lo[k] - reach_;
      dim[k] = hi[k] - lo[k] + 1 + 2 * reach_;
      vol *= dim[k];
    }
    std::vector<int64_t> f(vol, kFar);
    const bool any = mark_mismatches(T, blo, dim, f);
    Idx c;
    if (any) distance_transform(f, dim, env, line);
    for (c[0] = lo[0]; c[0] <= hi[0]; ++c[0])
      for (c[1] = lo[1]; c[1] <= hi[1]; ++c[1])
        for (c[2] = lo[2]; c[2] <= hi[2]; ++c[2]) {
          const int ci = table_.find(c);
          if (ci < 0 || slip_[ci].kind != CubeKind::Discrete) continue;
          const int64_t d2 = f[(int64_t(c[0] - blo[0]) * dim[1] + (c[1] - blo[1])) * dim[2] + (c[2] - blo[2])];
          if (!any || d2 >= rho2_ceil_) out.push_back(ci);
        }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Cube boxes meeting the windows of motion m; overlapping boxes merge when their union is no
// larger than the two apart (the distance transform then runs once over the shared part).
std::vector<std::pair<Idx, Idx>> VoxelEngine::window_boxes(int m) const {
  std::vector<std::pair<Idx, Idx>> boxes;
  for (int wid : C_.windows[m]) {
    const Box3& w = C_.window_boxes[wid];
    Idx lo, hi;
    for (int k = 0; k < 3; ++k) {
      lo[k] = int(ceil_q(grid(w.lo[k], k)).get_si()) - 1;
      hi[k] = int(floor_q(grid(w.hi[k], k)).get_si());
    }
    boxes.emplace_back(lo, hi);
  }
  auto volume = [&](const Idx& lo, const Idx& hi) {
    int64_t v = 1;
    for (int k = 0; k < 3; ++k) v *= int64_t(hi[k] - lo[k] + 1 + 2 * reach_);
    return v;
  };
  for (bool merged = true; merged;) {
    merged = false;
    for (size_t a = 0; a < boxes.size() && !merged; ++a)
      for (size_t b = a + 1; b < boxes.size() && !merged; ++b) {
        Idx lo, hi;
        for (int k = 0; k < 3; ++k) {
          lo[k] = std::min(boxes[a].first[k], boxes[b].first[k]);
          hi[k] = std::max(boxes[a].second[k], boxes[b].second[k]);
        }
        if (volume(lo, hi) <= volume(boxes[a].first, boxes[a].second) + volume(boxes[b].first, boxes[b].second)) {
          boxes[a] = {lo, hi};
          boxes.erase(boxes.begin() + b);
          merged = true;
        }
      }
  }
  return boxes;
}

bool VoxelEngine::mark_mismatches(const CubeMap& T, const Idx& blo, const Idx& dim, std::vector<int64_t>& f) const {
  bool any = false;
  Idx c;
  auto cell = [&](const Idx& b) { return (int64_t(b[0] - blo[0]) * dim[1] + (b[1] - blo[1])) * dim[2] + (b[2] - blo[2]); };
  auto inside = [&](const Idx& b) {
    for (int k = 0; k < 3; ++k)
      if (b[k] < blo[k] || b[k] >= blo[k] + dim[k]) return false;
    return true;
  };
  if (T.permutation && !opt_.dense_scan) {
    // T b = P b + s is a bijection of the grid, and a mismatch has b or T b occupied: visit only
    // occupied cubes of B and occupied cubes of T(B) (through their preimages).
    for_occupied(blo, dim, [&](const Idx& b) {
      if (mismatch(T, b)) f[cell(b)] = 0, any = true;
    });
    Idx ilo, idim;
    for (int r = 0; r < 3; ++r) {
      int k = 0;
      while (T.M[3 * r + k] == 0) ++k;
      ilo[r] = T.M[3 * r + k] > 0 ? blo[k] + int(T.shift[r]) : -(blo[k] + dim[k] - 1) + int(T.shift[r]);
      idim[r] = dim[k];
    }
    for_occupied(ilo, idim, [&](const Idx& img) {
      const Idx b = T.preimage(img);
      if (inside(b) && mismatch(T, b)) f[cell(b)] = 0, any = true;
    });
  } else {
    for (c[0] = blo[0]; c[0] < blo[0] + dim[0]; ++c[0])
      for (c[1] = blo[1]; c[1] < blo[1] + dim[1]; ++c[1])
        for (c[2] = blo[2]; c[2] < blo[2] + dim[2]; ++c[2])
          if (mismatch(T, c)) f[cell(c)] = 0, any = true;
  }
  return any;
}

}  // namespace microtiles::voxel
