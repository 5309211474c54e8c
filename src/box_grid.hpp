// A uniform grid over axis boxes (internal, light): which boxes meet a query box. Cell indices
// come from exact rational floor division; the cell size only decides speed.
#pragma once
#include <algorithm>
#include <array>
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

class BoxGrid {
 public:
  // boxes must outlive the grid.
  BoxGrid(const std::vector<Box3>& boxes, const Rational& cell) : boxes_(boxes), cell_(cell) {
    for (int i = 0; i < static_cast<int>(boxes.size()); ++i)
      for_cells(boxes[i], [&](const Key& k) { cells_[k].push_back(i); });
  }
  std::vector<int> query(const Box3& q) const {
    std::vector<int> out;
    long long count = 1;
    for (int k = 0; k < 3; ++k) count *= (index(q.hi[k]) - index(q.lo[k]) + 1);
    if (count > static_cast<long long>(cells_.size())) {
      for (int i = 0; i < static_cast<int>(boxes_.size()); ++i)
        if (boxes_meet(boxes_[i], q)) out.push_back(i);
      return out;
    }
    for_cells(q, [&](const Key& k) {
      auto it = cells_.find(k);
      if (it == cells_.end()) return;
      for (int i : it->second)
        if (boxes_meet(boxes_[i], q)) out.push_back(i);
    });
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

 private:
  using Key = std::array<long, 3>;
  long index(const Rational& x) const {
    Rational y = x / cell_;
    mpz_class f;
    mpz_fdiv_q(f.get_mpz_t(), y.get_num_mpz_t(), y.get_den_mpz_t());
    return f.get_si();
  }
  template <class F>
  void for_cells(const Box3& b, F f) const {
    Key lo{index(b.lo.x), index(b.lo.y), index(b.lo.z)}, hi{index(b.hi.x), index(b.hi.y), index(b.hi.z)};
    for (long i = lo[0]; i <= hi[0]; ++i)
      for (long j = lo[1]; j <= hi[1]; ++j)
        for (long k = lo[2]; k <= hi[2]; ++k) f(Key{i, j, k});
  }
  const std::vector<Box3>& boxes_;
  Rational cell_;
  std::map<Key, std::vector<int>> cells_;
};

}  // namespace microtiles
