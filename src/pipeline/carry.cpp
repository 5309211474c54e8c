// The one backward flow of the pipeline: whole cells carried from a computed sheet to congruent
// places on sheets not computed yet (F_o(U x) = F_o(x) U⁻¹), and the schedule of sheets in waves
// that makes it deterministic. Only this file writes a sheet's carried cells (Sheet::CarriedIn) and
// CarryState; overlay() reads them through update_remaining().
#include "pipeline/engine.hpp"

#include <atomic>
#include <chrono>
#include <numeric>
#include <thread>

namespace microtiles::pipeline {

// Sheets with fewer motions first, in waves of a fixed size (so the result does not depend on the
// number of threads). Each computed cell is carried to the sheets not started yet: for x in a
// cell with labels L and U in L, F_o(U x) = L U^-1 (V U^-1 maps N_r(U x) = U N_r(x) onto
// V N_r(x) = N_r(V x) for V in L, and W U is in L for W in F_o(U x), by composition), so U maps
// the whole cell onto the whole cell with labels L U^-1 of its image sheet. A repetitive scene
// then computes few cells of each orbit directly (the castle: ~2% of its discrete area). A cell is
// not carried when some V U^-1 is not a candidate: the image sheet computes that part itself.
void Engine::compute_sheets(ProgressStage& sheets_done) {
  const int n = static_cast<int>(sheets_.size());
  UnionFind families(n);
  if (!opt_.carry_congruent_cells) {
    parallel_for(n, opt_.threads, [&](int i) {
      overlay(i);
      sheets_done.advance();
    });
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
            sheets_done.advance();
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
    if (L.size() < 2 || A.carried.labels.count(L)) continue;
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
      if (B.carried.known.count(image)) continue;  // the same cell, from another cell of its orbit
      auto placed = B.carried.known.emplace(std::move(image), region.moved(A.chart, C_.motions[u], B.chart)).first;
      B.carried.known_order.push_back(&placed->first);
      if (families) families->unite(sheet, b);
    }
  }
  // The cells carried into `sheet` were offered to the same targets by their sources.
  if (!A.carried.clash)
    for (int b = 0; b < static_cast<int>(open.size()); ++b)
      if (open[b]) carry_.offered[b][sheet] = 1;
}

// Brings Sheet::CarriedIn::remaining and its box up to date with the cells carried in since the last call.
void Engine::update_remaining(Sheet& sh) {
  bool changed = !sh.carried.has_remaining;
  if (changed) {
    sh.carried.remaining = sh.discrete;
    sh.carried.has_remaining = true;
  }
  if (sh.carried.subtracted < sh.carried.known_order.size()) {
    std::vector<const ConicRegion*> parts;
    for (size_t k = sh.carried.subtracted; k < sh.carried.known_order.size(); ++k) parts.push_back(&sh.carried.known.at(*sh.carried.known_order[k]));
    ConicRegion carried;
    carried.join_all(parts);
    sh.carried.remaining.difference(carried);
    sh.carried.subtracted = sh.carried.known_order.size();
    changed = true;
  }
  if (!changed) return;
  sh.carried.remaining_box.reset();
  ChartBox b;
  if (sh.carried.remaining.outer_box(&b.lo, &b.hi)) sh.carried.remaining_box = space_box(sh.chart, b);
}

}  // namespace microtiles::pipeline
