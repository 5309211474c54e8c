// The overlay of a sheet's P_T into cells (SPEC §2.7), on the part of its discrete region that no
// carried cell covers (pipeline/carry.cpp).
#include "pipeline/engine.hpp"

namespace microtiles::pipeline {

namespace {

struct Atom {
  ConicRegion region;
  ChartBox box;             // a chart box holding it
  std::vector<int> inside;  // the regions holding it
};

// The atoms of the overlay of the sheet's rest with the used regions (region k: omega k, or
// eroded k - n_omega; users[k] the groups using it): each region cuts every atom it meets once.
std::vector<Atom> overlay_atoms(const Sheet& sh, const std::vector<std::vector<int>>& users, int n_omega) {
  std::vector<Atom> atoms;
  if (!sh.carried.remaining.empty()) atoms.push_back({sh.carried.remaining, ChartBox{sh.lo, sh.hi}, {}});
  for (int k = 0; k < static_cast<int>(users.size()); ++k) {
    if (users[k].empty()) continue;
    const ConicRegion& P = k < n_omega ? sh.windows.omegas[k] : sh.windows.eroded[k - n_omega];
    if (P.empty()) continue;
    const ChartBox pbox = chart_box(sh.windows.sections[k < n_omega ? k : sh.windows.eroded_omega[k - n_omega]]);
    std::vector<Atom> next;
    next.reserve(2 * atoms.size());  // Atom's move may throw (mpq_class), so growth would copy regions
    for (Atom& a : atoms) {
      if (!a.box.interiors_meet(pbox) || !a.region.do_intersect(P)) {
        next.push_back(std::move(a));
        continue;
      }
      Atom in{a.region, a.box.meet(pbox), a.inside};
      in.region.intersect(P);
      in.inside.push_back(k);
      a.region.difference(P);
      if (!a.region.empty()) next.push_back(std::move(a));
      if (!in.region.empty()) next.push_back(std::move(in));
    }
    atoms = std::move(next);
  }
  return atoms;
}

// Sheet::cells from the atoms: an atom's labels are the identity and the motions of the groups
// using a region holding it; atoms with equal labels are joined. Then the carried cells, each a
// whole cell (a clash means the candidate set was incomplete). Returns how many were carried in.
size_t assign_cells(Sheet& sh, std::vector<Atom>& atoms, const std::vector<std::vector<int>>& users,
                    const std::vector<const std::vector<int>*>& group_motions) {
  std::vector<size_t> seen(group_motions.size(), atoms.size());
  std::map<std::vector<int>, size_t> cell_of;
  for (size_t a = 0; a < atoms.size(); ++a) {
    std::vector<int> labels{0};
    for (int k : atoms[a].inside)
      for (int g : users[k])
        if (seen[g] != a) {
          seen[g] = a;
          labels.insert(labels.end(), group_motions[g]->begin(), group_motions[g]->end());
        }
    std::sort(labels.begin(), labels.end());
    auto it = cell_of.emplace(std::move(labels), sh.cells.size());
    if (it.second)
      sh.cells.push_back({std::move(atoms[a].region), it.first->first});
    else
      sh.cells[it.first->second].first.join(atoms[a].region);
  }
  for (auto& cell : sh.cells) cell.first.compact_lines();  // before they are carried and joined
  const size_t carried = sh.carried.known.size();
  for (auto& [labels, region] : sh.carried.known) {
    auto it = cell_of.emplace(labels, sh.cells.size());
    if (it.second) {
      sh.cells.push_back({std::move(region), labels});
    } else {
      sh.cells[it.first->second].first.join(region);
      sh.carried.clash = true;  // cannot happen with a complete candidate set
    }
    sh.carried.labels.insert(labels);
  }
  // A canonical order (by labels), whatever order the regions cut in.
  std::sort(sh.cells.begin(), sh.cells.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  return carried;
}

}  // namespace

// Splits the sheet's rest (its discrete region less the cells carried in) into components and
// boxes the carried cells, for collect_windows().
void Engine::prepare_rest(Sheet& sh) {
  update_remaining(sh);
  for (ConicRegion& part : sh.carried.remaining.components()) {
    ChartBox box;
    if (part.outer_box(&box.lo, &box.hi)) sh.windows.parts.emplace_back(box, std::move(part));
  }
  for (const auto& [labels, cell] : sh.carried.known) {
    ChartBox box;
    if (cell.outer_box(&box.lo, &box.hi)) sh.windows.known_boxes.emplace_back(box, &cell);
  }
}

// The cells of a sheet: its discrete region split by label set, T being a label where x ∈ P_T.
// Every P_T is a union of cached window regions (Sheet::omegas, Sheet::eroded), so the sheet is
// first cut into the atoms of the overlay of the distinct regions (each region cuts once, however
// many motions use it; SPEC §2.7), an atom's labels are the motions using one of its regions, and
// atoms with equal labels are joined.
void Engine::overlay(int sheet) {
  struct Timer {
    double& total;
    Clock::time_point start;
    ~Timer() { total += since(start); }
  } timer{sheet_times_.all[sheet], Clock::now()};
  Sheet& sh = sheets_[sheet];
  if (sh.discrete.empty()) return;
  // Carried cells are whole cells: only the rest of the discrete region is computed, and only
  // windows meeting it are eroded (in that part, see collect_windows()).
  prepare_rest(sh);
  // Let x be in the rest, T in F_o(x) and T x on sheet b. Then T x lies in no cell that was carried
  // into b before this sheet started: that cell's source also offered its image by T^-1 (a label
  // of it) here, and x would lie in a carried cell. So a motion onto a sheet whose every cell was
  // offered here is skipped; onto this sheet, or one of its family not computed yet (they run on
  // this thread), T must land in that sheet's rest as it stands now: a motion onto an empty rest
  // is skipped (plan_windows()), and a window whose image misses the rest's box (collect_windows()).
  SheetPlan plan;
  // At most one query per window of a motion, and one erosion per query: at stable addresses, so
  // that helpers read them while more are added.
  size_t bound = 0;
  if (!sh.carried.remaining.empty())
    for (int m : sheet_motions_[sheet]) bound += C_.windows[m].size();
  plan.queries = StableVector<SheetPlan::Query>(bound);
  plan.jobs = StableVector<ErosionJob>(bound);
  TaskBatch prepare(bound, [&](size_t k) { prepare_erosion(sh, plan.jobs[k]); }, TaskBatch::kAll, 0);
  HelpBoard::Posted posted(help_, &prepare);
  const long long pruned = sh.carried.remaining.empty() ? 0 : plan_windows(sheet, plan, prepare);
  const double plan_seconds = since(timer.start);
  const std::map<MotionRegion, std::vector<int>> groups = run_plan(sh, plan, prepare);  // P_T by window ids -> motions
  // Region k: omega k, or eroded k - omegas.size(); the groups (by index) using it.
  const int n_omega = static_cast<int>(sh.windows.omegas.size());
  std::vector<std::vector<int>> users(n_omega + sh.windows.eroded.size());
  std::vector<const std::vector<int>*> group_motions;
  int eroded_groups = 0;
  for (const auto& [ids, motions] : groups) {
    const int g = static_cast<int>(group_motions.size());
    for (int id : ids.clean) users[id].push_back(g);
    for (int id : ids.eroded) users[n_omega + id].push_back(g);
    group_motions.push_back(&motions);
    eroded_groups += !ids.eroded.empty();
  }
  auto t_split = Clock::now();
  std::vector<Atom> atoms = overlay_atoms(sh, users, n_omega);
  const size_t n_atoms = atoms.size();
  const size_t carried = assign_cells(sh, atoms, users, group_motions);
  sh.carried.known.clear();
  sh.carried.known_order.clear();
  sh.carried.remaining = ConicRegion();
  sh.carried.remaining_box.reset();
  sh.computed = true;
  sheet_times_.overlay[sheet] += since(t_split);
  progress_detail("sheet " + std::to_string(sheet) + ": " + std::to_string(sheet_motions_[sheet].size()) +
           " motions, " + std::to_string(groups.size()) + " groups (" + std::to_string(eroded_groups) +
           " with eroded windows, " + std::to_string(sh.windows.eroded.size()) + " distinct, " + std::to_string(sh.translated) + " as translates), " +
           std::to_string(n_atoms) + " atoms, " + std::to_string(sh.cells.size()) + " cells (" + std::to_string(carried) +
           " carried in, " + std::to_string(pruned) + " motions onto done sheets); windows " +
           std::to_string(sh.eroded_windows) + " eroded, " + std::to_string(sh.covered_windows) + " covered, " +
           std::to_string(since(timer.start)) + " s (planned in " + std::to_string(plan_seconds) + " s; " +
           std::to_string(plan.jobs.size()) + " erosions: " + std::to_string(plan.waited_seconds) + " s for their rational halves, " +
           std::to_string(plan.conic_seconds) + " s conic)");
  sh.windows = {};  // nothing reads them after the cells
}

// Per-motion regions and the per-sheet overlay (cells split by each P_T).
void Engine::regions_and_overlay(Decomposition& D) {
  const auto t = Clock::now();
  for (int i = 0; i < static_cast<int>(F_.planes.size()); ++i) index_.plane_index[F_.planes[i]] = i;
  sheet_motions_.assign(sheets_.size(), {});
  {
    std::vector<Box3> sheet_boxes;
    for (const Sheet& sh : sheets_) sheet_boxes.push_back(sh.box);
    BoxGrid sheet_grid(sheet_boxes, 4 * r_up_ + 1);
    // The sheets each distinct window meets, then per motion the union of its windows', on
    // contiguous ranges of the thread pool, merged in order.
    std::vector<std::vector<int>> window_sheets(C_.window_boxes.size());
    parallel_for(static_cast<int>(window_sheets.size()), opt_.threads,
                 [&](int w) { window_sheets[w] = sheet_grid.query(C_.window_boxes[w]); });
    const int nm = static_cast<int>(C_.motions.size()), parts = std::max(1, std::min(nm - 1, 16 * opt_.threads));
    std::vector<std::vector<std::pair<int, int>>> found(parts);  // (sheet, motion)
    parallel_for(parts, opt_.threads, [&](int c) {
      const int lo = 1 + static_cast<int>(static_cast<long long>(nm - 1) * c / parts);
      const int hi = 1 + static_cast<int>(static_cast<long long>(nm - 1) * (c + 1) / parts);
      for (int m = lo; m < hi; ++m) {
        std::vector<int> hit;
        for (int w : C_.windows[m]) hit.insert(hit.end(), window_sheets[w].begin(), window_sheets[w].end());
        std::sort(hit.begin(), hit.end());
        hit.erase(std::unique(hit.begin(), hit.end()), hit.end());
        for (int s : hit) found[c].emplace_back(s, m);
      }
    });
    for (const auto& part : found)
      for (const auto& [s, m] : part) sheet_motions_[s].push_back(m);
  }
  {
    for (Sheet& sh : sheets_) sh.rotated.resize(table_->rotation_count());
  }
  sheet_times_.overlay.assign(sheets_.size(), 0);
  sheet_times_.all.assign(sheets_.size(), 0);
  // Sheets are independent here; each is computed sequentially, so the result does not depend
  // on the number of threads.
  const auto t_sheets = Clock::now();
  {
    ProgressStage stage("regions and overlay", static_cast<long long>(sheets_.size()));
    compute_sheets(stage);
  }
  // Wall time of the parallel stage, split between regions and overlay in proportion to the
  // per-sheet times (their sums exceed the wall time with several threads).
  double split = 0, all = 0;
  for (size_t i = 0; i < sheets_.size(); ++i) {
    split += sheet_times_.overlay[i];
    all += sheet_times_.all[i];
  }
  D.stats.seconds.overlay = all > 0 ? since(t_sheets) * split / all : 0;
  for (const Sheet& sh : sheets_) {
    D.stats.windows_eroded += sh.eroded_windows;
    D.stats.windows_covered += sh.covered_windows;
    D.stats.cells_carried += static_cast<long long>(sh.carried.labels.size());
    D.stats.cells_computed += static_cast<long long>(sh.cells.size() - sh.carried.labels.size());
  }
  D.stats.seconds.regions = since(t) - D.stats.seconds.overlay;
}

}  // namespace microtiles::pipeline
