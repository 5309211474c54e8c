// The overlay of a sheet's P_T into cells (SPEC §2.7) and the carrying of whole cells to
// congruent places on later sheets.
#include "pipeline/engine.hpp"

namespace microtiles::pipeline {

// Brings Sheet::remaining and its box up to date with the cells carried in since the last call.
void Engine::update_remaining(Sheet& sh) {
  bool changed = !sh.has_remaining;
  if (changed) {
    sh.remaining = sh.discrete;
    sh.has_remaining = true;
  }
  if (sh.subtracted < sh.known_order.size()) {
    std::vector<const ConicRegion*> parts;
    for (size_t k = sh.subtracted; k < sh.known_order.size(); ++k) parts.push_back(&sh.known.at(*sh.known_order[k]));
    ConicRegion carried;
    carried.join_all(parts);
    sh.remaining.difference(carried);
    sh.subtracted = sh.known_order.size();
    changed = true;
  }
  if (!changed) return;
  sh.remaining_box.reset();
  ChartBox b;
  if (sh.remaining.outer_box(&b.lo, &b.hi)) sh.remaining_box = space_box(sh.chart, b);
}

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
  if (!sh.remaining.empty()) atoms.push_back({sh.remaining, ChartBox{sh.lo, sh.hi}, {}});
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
  const size_t carried = sh.known.size();
  for (auto& [labels, region] : sh.known) {
    auto it = cell_of.emplace(labels, sh.cells.size());
    if (it.second) {
      sh.cells.push_back({std::move(region), labels});
    } else {
      sh.cells[it.first->second].first.join(region);
      sh.carry_clash = true;  // cannot happen with a complete candidate set
    }
    sh.carried_labels.insert(labels);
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
  for (ConicRegion& part : sh.remaining.components()) {
    ChartBox box;
    if (part.outer_box(&box.lo, &box.hi)) sh.windows.parts.emplace_back(box, std::move(part));
  }
  for (const auto& [labels, cell] : sh.known) {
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
  } timer{sheet_seconds_[sheet], Clock::now()};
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
  if (!sh.remaining.empty())
    for (int m : sheet_motions_[sheet]) bound += C_.windows[m].size();
  plan.queries = StableVector<SheetPlan::Query>(bound);
  plan.jobs = StableVector<ErosionJob>(bound);
  TaskBatch prepare(bound, [&](size_t k) { prepare_erosion(sh, plan.jobs[k]); }, TaskBatch::kAll, 0);
  HelpBoard::Posted posted(help_, &prepare);
  const long long pruned = sh.remaining.empty() ? 0 : plan_windows(sheet, plan, prepare);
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
  sh.known.clear();
  sh.known_order.clear();
  sh.remaining = ConicRegion();
  sh.remaining_box.reset();
  sh.computed = true;
  overlay_seconds_[sheet] += since(t_split);
  progress("sheet " + std::to_string(sheet) + ": " + std::to_string(sheet_motions_[sheet].size()) +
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

// Sheets with fewer motions first, in waves of a fixed size (so the result does not depend on the
// number of threads). Each computed cell is carried to the sheets not started yet: for x in a
// cell with labels L and U in L, F_o(U x) = L U^-1 (V U^-1 maps N_r(U x) = U N_r(x) onto
// V N_r(x) = N_r(V x) for V in L, and W U is in L for W in F_o(U x), by composition), so U maps
// the whole cell onto the whole cell with labels L U^-1 of its image sheet. A repetitive scene
// then computes few cells of each orbit directly (the castle: ~2% of its discrete area). A cell is
// not carried when some V U^-1 is not a candidate: the image sheet computes that part itself.
void Engine::compute_sheets() {
  const int n = static_cast<int>(sheets_.size());
  UnionFind families(n);
  if (!opt_.carry_congruent_cells) {
    parallel_for(n, opt_.threads, [&](int i) { overlay(i); });
  } else {
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return sheet_motions_[a].size() < sheet_motions_[b].size(); });
    // A wave takes the next sheets in that order, but not two with the same number of motions or
    // the same discrete area to 1e-6 (likely congruent: the second one is then mostly carried in),
    // looking a few sheets ahead. Doubles only order the work here.
    constexpr size_t kWave = 4, kLookahead = 8;
    std::vector<long long> area_key(n);
    for (int s = 0; s < n; ++s)
      area_key[s] = std::llround(std::fabs(sheets_[s].discrete.chart_area()) *
                                 std::sqrt(sheets_[s].chart.area_scale2().get_d()) * 1e6);
    carry_.offered.assign(n, std::vector<char>(n, 0));
    carry_.offer_incomplete.assign(n, 0);
    std::vector<char> started(n, 0);
    std::vector<int> pending = order;
    while (!pending.empty()) {
      std::vector<int> wave;
      std::set<size_t> counts;
      std::set<long long> areas;
      for (size_t k = 0; k < pending.size() && k < kLookahead && wave.size() < kWave;)
        if (!counts.count(sheet_motions_[pending[k]].size()) && !areas.count(area_key[pending[k]])) {
          counts.insert(sheet_motions_[pending[k]].size());
          areas.insert(area_key[pending[k]]);
          wave.push_back(pending[k]);
          pending.erase(pending.begin() + k);
        } else {
          ++k;
        }
      for (int s : wave) started[s] = 1;
      carry_.family_root.resize(n);
      for (int s = 0; s < n; ++s) carry_.family_root[s] = families.find(s);
      // Sheets holding cells carried from one family run on one thread, one after the other,
      // each carrying its cells to the next ones of its job at once.
      std::map<int, std::vector<int>> jobs;
      for (int s : wave) jobs[families.find(s)].push_back(s);
      std::vector<std::vector<int>> list;
      for (auto& [root, sheets] : jobs) list.push_back(std::move(sheets));
      // A thread without a job of its own helps with the others' erosions (HelpBoard).
      std::atomic<size_t> next_job{0}, jobs_left{list.size()};
      parallel_for(opt_.threads, opt_.threads, [&](int) {
        for (size_t j; (j = next_job++) < list.size();) {
          struct Done {
            std::atomic<size_t>& left;
            ~Done() { --left; }  // also when the job throws: the helpers must stop
          } done{jobs_left};
          const std::vector<int>& job = list[j];
          for (size_t k = 0; k < job.size(); ++k) {
            overlay(job[k]);
            if (k + 1 == job.size()) break;
            std::vector<char> next(n, 0);
            for (size_t l = k + 1; l < job.size(); ++l) next[job[l]] = 1;
            carry_cells(job[k], next, nullptr);
          }
        }
        while (jobs_left > 0)
          if (!help_.help()) std::this_thread::sleep_for(std::chrono::microseconds(100));
      });
      // Then to the later waves, in order (so the result does not depend on the threads).
      std::vector<char> later(n, 0), to_carry(n, 0);
      for (int s = 0; s < n; ++s) later[s] = !started[s];
      for (int s : wave) to_carry[s] = 1;
      std::set<std::pair<int, std::vector<int>>> covered;
      for (int s : wave) {
        to_carry[s] = 0;
        carry_cells(s, later, &families, &to_carry, &covered);
      }
    }
  }
  std::map<int, std::vector<int>> by_root;
  for (int s = 0; s < n; ++s) by_root[families.find(s)].push_back(s);
  carry_.families.clear();
  for (auto& [root, sheets] : by_root) carry_.families.push_back(std::move(sheets));
  std::sort(carry_.families.begin(), carry_.families.end());
}

// The cells computed on `sheet` (not those carried in) moved onto the sheets b with open[b];
// `families` joins the source's and the targets' (null: they are one family already). With
// `pending` (the sheets of this wave still to carry from), a cell there that is the image of one
// carried now is marked in `covered` and not carried again: its orbit is the same.
void Engine::carry_cells(int sheet, const std::vector<char>& open, UnionFind* families,
                         const std::vector<char>* pending, std::set<std::pair<int, std::vector<int>>>* covered) {
  const Sheet& A = sheets_[sheet];
  // L U^-1, sorted; empty when some V U^-1 is not a candidate.
  auto labels_moved = [&](const std::vector<int>& L, int u) {
    std::vector<int> image = table_->each_times_inverse(L, u);
    if (std::find(image.begin(), image.end(), -1) != image.end()) return std::vector<int>{};
    std::sort(image.begin(), image.end());
    return image;
  };
  for (const auto& [region, L] : A.cells) {
    if (L.size() < 2 || A.carried_labels.count(L)) continue;
    if (covered && covered->count({sheet, L})) continue;
    // The stabiliser of the cell, {W in L : L W^-1 = L}: U and U W carry it to the same place.
    // Other W onto this sheet or a pending one name cells of the same orbit (covered).
    std::vector<int> stabiliser;
    for (int w : L) {
      if (w == 0) continue;
      const int t = image_sheet(sheet, w);
      const bool pending_target = t >= 0 && pending && (*pending)[t];
      if (t != sheet && !pending_target) continue;
      std::vector<int> image = labels_moved(L, w);
      if (image == L)
        stabiliser.push_back(w);
      else if (covered && !image.empty())
        covered->emplace(t, std::move(image));
    }
    std::set<int> cosets;
    for (int u : L) {
      if (u == 0) continue;
      const int b = image_sheet(sheet, u);
      if (b < 0 || !open[b]) continue;
      if (!stabiliser.empty()) {
        int first = u;
        for (int w : stabiliser) {
          const int uw = table_->product(u, w);  // in L: L W = L
          if (uw < 0) throw std::logic_error("internal error: a label times a stabiliser element is not a candidate");
          first = std::min(first, uw);
        }
        if (!cosets.insert(first).second) continue;
      }
      std::vector<int> image = labels_moved(L, u);
      if (image.empty()) {
        carry_.offer_incomplete[b] = 1;
        continue;
      }
      Sheet& B = sheets_[b];
      if (B.known.count(image)) continue;  // the same cell, from another cell of its orbit
      auto placed = B.known.emplace(std::move(image), region.moved(A.chart, C_.motions[u], B.chart)).first;
      B.known_order.push_back(&placed->first);
      if (families) families->unite(sheet, b);
    }
  }
  // The cells carried into `sheet` were offered to the same targets by their sources.
  if (!A.carry_clash)
    for (int b = 0; b < static_cast<int>(open.size()); ++b)
      if (open[b]) carry_.offered[b][sheet] = 1;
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
  overlay_seconds_.assign(sheets_.size(), 0);
  sheet_seconds_.assign(sheets_.size(), 0);
  // Sheets are independent here; each is computed sequentially, so the result does not depend
  // on the number of threads.
  progress("regions and overlay on " + std::to_string(sheets_.size()) + " sheets...");
  const auto t_sheets = Clock::now();
  compute_sheets();
  // Wall time of the parallel stage, split between regions and overlay in proportion to the
  // per-sheet times (their sums exceed the wall time with several threads).
  double split = 0, all = 0;
  for (size_t i = 0; i < sheets_.size(); ++i) {
    split += overlay_seconds_[i];
    all += sheet_seconds_[i];
  }
  D.stats.seconds.overlay = all > 0 ? since(t_sheets) * split / all : 0;
  for (const Sheet& sh : sheets_) {
    D.stats.windows_eroded += sh.eroded_windows;
    D.stats.windows_covered += sh.covered_windows;
    D.stats.cells_carried += static_cast<long long>(sh.carried_labels.size());
    D.stats.cells_computed += static_cast<long long>(sh.cells.size() - sh.carried_labels.size());
  }
  D.stats.seconds.regions = since(t) - D.stats.seconds.overlay;
}

}  // namespace microtiles::pipeline
