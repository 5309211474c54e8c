// Inside/outside of a constrained triangulation of polygon loops (CGAL's "polygon_triangulation"
// example): flood fill from the infinite face, one nesting level more across each constraint.
// The face info type needs an `int nesting_level` starting at -1; odd levels are inside.
#pragma once
#include <deque>

namespace microtiles {

template <class Cdt>
void mark_domains(Cdt& cdt) {
  for (auto f : cdt.all_face_handles()) f->info().nesting_level = -1;
  std::deque<typename Cdt::Edge> border;
  auto flood = [&](typename Cdt::Face_handle start, int level) {
    std::deque<typename Cdt::Face_handle> queue{start};
    while (!queue.empty()) {
      typename Cdt::Face_handle f = queue.front();
      queue.pop_front();
      if (f->info().nesting_level != -1) continue;
      f->info().nesting_level = level;
      for (int i = 0; i < 3; ++i) {
        typename Cdt::Edge e(f, i);
        typename Cdt::Face_handle n = f->neighbor(i);
        if (n->info().nesting_level != -1) continue;
        if (cdt.is_constrained(e))
          border.push_back(e);
        else
          queue.push_back(n);
      }
    }
  };
  flood(cdt.infinite_face(), 0);
  while (!border.empty()) {
    typename Cdt::Edge e = border.front();
    border.pop_front();
    typename Cdt::Face_handle n = e.first->neighbor(e.second);
    if (n->info().nesting_level == -1) flood(n, e.first->info().nesting_level + 1);
  }
}

}  // namespace microtiles
