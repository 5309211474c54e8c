// A uniform grid over axis boxes (internal, light): which boxes meet a query box, decided exactly.
// The cell size only decides speed.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <vector>

#include "microtiles/candidates.hpp"

namespace microtiles {

inline Box3 triangle_box(const std::array<Vec3, 3>& t) { return merge(merge(box_of(t[0]), box_of(t[1])), box_of(t[2])); }
// The common part of two boxes that meet.
inline Box3 box_meet(const Box3& a, const Box3& b) {
  Box3 c = a;
  for (int k = 0; k < 3; ++k) {
    if (b.lo[k] > c.lo[k]) c.lo[k] = b.lo[k];
    if (b.hi[k] < c.hi[k]) c.hi[k] = b.hi[k];
  }
  return c;
}
// The box of the images of b's eight corners under the affine map f: it holds f(b).
template <class F>
Box3 image_box(const Box3& b, const F& f) {
  Box3 out = box_of(f(b.lo));
  for (int c = 1; c < 8; ++c)
    out = merge(out, box_of(f(Vec3((c & 1) ? b.hi.x : b.lo.x, (c & 2) ? b.hi.y : b.lo.y, (c & 4) ? b.hi.z : b.lo.z))));
  return out;
}

// A box in doubles holding an exact one (each end rounded outwards by one ulp: mpq's conversion
// is within one ulp), for filters in front of exact box tests.
struct OuterBox {
  std::array<double, 3> lo, hi;
  explicit OuterBox(const Box3& b) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::nextafter(b.lo[k].get_d(), -HUGE_VAL);
      hi[k] = std::nextafter(b.hi[k].get_d(), HUGE_VAL);
    }
  }
  // Certainly apart: then the exact boxes share no point.
  bool apart(const OuterBox& o) const {
    for (int k = 0; k < 3; ++k)
      if (hi[k] < o.lo[k] || o.hi[k] < lo[k]) return true;
    return false;
  }
};

// The cell of the scene's grids: 4 r (so a query grown by 2 r spans few cells), but at most 64
// cells along the bounding box's longest side (bounded cell count). Speed only.
inline Rational grid_cell(const Rational& r_up, const Vec3& bbox_min, const Vec3& bbox_max) {
  Rational cell = 4 * r_up, ext = bbox_max.x - bbox_min.x;
  for (int k = 1; k < 3; ++k)
    if (bbox_max[k] - bbox_min[k] > ext) ext = bbox_max[k] - bbox_min[k];
  if (cell * 64 < ext) cell = ext / 64;
  return cell;
}

class BoxGrid {
 public:
  // boxes must outlive the grid.
  BoxGrid(const std::vector<Box3>& boxes, const Rational& cell) : boxes_(boxes), inv_cell_(1 / cell.get_d()) {
    if (!std::isfinite(inv_cell_) || !(inv_cell_ > 0)) inv_cell_ = 1;  // any positive scale is right
    outer_.reserve(boxes.size());
    for (int i = 0; i < static_cast<int>(boxes.size()); ++i) {
      outer_.emplace_back(boxes[i]);
      const auto range = keys(outer_.back());
      if (cell_count(range) > kSpread)
        spread_.push_back(i);
      else
        for_cells(range, [&](const Key& k) { cells_[k].push_back(i); });
    }
  }
  std::vector<int> query(const Box3& q) const {
    std::vector<int> out;
    const OuterBox oq(q);
    const auto range = keys(oq);
    auto test = [&](int i) {
      if (!outer_[i].apart(oq) && boxes_meet(boxes_[i], q)) out.push_back(i);
    };
    if (cell_count(range) > static_cast<double>(cells_.size())) {  // cells to visit: only the route
      for (int i = 0; i < static_cast<int>(boxes_.size()); ++i) test(i);
      return out;
    }
    for (int i : spread_) test(i);
    for_cells(range, [&](const Key& k) {
      auto it = cells_.find(k);
      if (it == cells_.end()) return;
      for (int i : it->second) test(i);
    });
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

 private:
  using Key = std::array<long, 3>;
  // Cells from a non-decreasing map of the coordinate (outer ends, a positive scale, floor): two
  // boxes that share a point x share the cell of x, so the exact test below sees every pair that
  // meets. Doubles only decide which boxes are tested.
  long index(double x) const {
    const double c = std::floor(x * inv_cell_);
    return c < -kFar ? -kFar : (c > kFar ? kFar : static_cast<long>(c));
  }
  std::pair<Key, Key> keys(const OuterBox& b) const {
    return {Key{index(b.lo[0]), index(b.lo[1]), index(b.lo[2])}, Key{index(b.hi[0]), index(b.hi[1]), index(b.hi[2])}};
  }
  static double cell_count(const std::pair<Key, Key>& range) {
    double count = 1;
    for (int k = 0; k < 3; ++k) count *= static_cast<double>(range.second[k] - range.first[k] + 1);
    return count;
  }
  template <class F>
  void for_cells(const std::pair<Key, Key>& range, F f) const {
    const auto& [lo, hi] = range;
    for (long i = lo[0]; i <= hi[0]; ++i)
      for (long j = lo[1]; j <= hi[1]; ++j)
        for (long k = lo[2]; k <= hi[2]; ++k) f(Key{i, j, k});
  }
  static constexpr long kFar = 1L << 40;
  // A box over more cells than this is kept apart and tested on every query: memory follows the
  // number of boxes, not their extent over the cell size (a needle triangle 10^7 cells long).
  static constexpr double kSpread = 512;
  const std::vector<Box3>& boxes_;
  double inv_cell_;
  std::vector<OuterBox> outer_;
  std::map<Key, std::vector<int>> cells_;
  std::vector<int> spread_;
};

}  // namespace microtiles
