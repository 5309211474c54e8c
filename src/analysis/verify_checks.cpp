// The per-sample checks (kind, soundness, completeness, classes), the sampling loop and the
// partition check of `microtiles verify` (analysis/verifier.hpp).
#include "analysis/verifier.hpp"
#include "util/progress.hpp"

namespace microtiles::verify_detail {

void Verifier::check_sample(long long index, const Vec3& x, int pl, int inst) {
  // What this sample adds to the motion table is forgotten afterwards (failures keep their text).
  struct Forget {
    Verifier& v;
    int mark;
    ~Forget() {
      v.motions_.truncate(mark);
      if (v.image_plane_.size() > size_t(mark)) v.image_plane_.resize(size_t(mark));
      v.diff_cache_.clear();  // keyed by motion ids, which are reused
    }
  } forget{*this, motions_.size()};
  const TileInstance& I = d_.instances[size_t(inst)];
  const NearSet nx = near(x);
  const std::vector<PlaneGroup> gx = groups(nx.faces);

  const Kind found = I.kind == TileKind::Unassigned ? Kind{} : kind_at(x, pl, nx);
  if (I.kind == TileKind::Unassigned) ++report_.unassigned;
  else check_kind(index, x, inst, found);
  if (I.kind != TileKind::Discrete) return;

  std::vector<int> claimed;
  for (int m : I.motions) claimed.push_back(claimed_id_[size_t(m)]);
  std::sort(claimed.begin(), claimed.end());
  claimed.erase(std::unique(claimed.begin(), claimed.end()), claimed.end());
  std::map<int, bool> memo;
  check_soundness(index, x, inst, gx, claimed, memo);
  if (found.kind == TileKind::Discrete) check_completeness(index, x, inst, nx, gx, claimed, memo);
  check_classes(index, x, pl, inst, claimed);
}

namespace {
std::string kind_text(TileKind kind, const Vec3* dir) {
  std::string s = to_string(kind);
  if (kind == TileKind::Extrusion && dir)
    s += " along (" + to_string(dir->x) + ", " + to_string(dir->y) + ", " + to_string(dir->z) + ")";
  return s;
}
}  // namespace

// 1. kind: slippage at x as the claimed tile kind says (SPEC §1).
void Verifier::check_kind(long long index, const Vec3& x, int inst, const Kind& found) {
  const TileInstance& I = d_.instances[size_t(inst)];
  ++report_.kind.checked;
  bool ok = found.kind == I.kind;
  if (ok && found.kind == TileKind::Extrusion) ok = I.direction && !I.direction->is_zero() && parallel(*I.direction, found.dir);
  if (ok) {
    ++report_.kind.passed;
    return;
  }
  record("kind", index, x, inst,
         "claimed " + kind_text(I.kind, I.direction ? &*I.direction : nullptr) + ", found " +
             kind_text(found.kind, &found.dir));
}

// 2. soundness: every claimed T has x ∈ P_T.
void Verifier::check_soundness(long long index, const Vec3& x, int inst, const std::vector<PlaneGroup>& gx,
                               const std::vector<int>& claimed, std::map<int, bool>& memo) {
  ++report_.soundness.checked;
  std::vector<int> bad;
  for (int m : claimed)
    if (!in_PT(x, gx, m, memo)) bad.push_back(m);
  if (bad.empty()) {
    ++report_.soundness.passed;
    return;
  }
  std::string why = std::to_string(bad.size()) + " of " + std::to_string(claimed.size()) +
                    " claimed motions do not have x in P_T";
  if (!reflections_)
    for (int m : bad)
      if (motions_[m].det() < 0) {
        why += " (improper motions claimed under \"reflections\": false)";
        break;
      }
  record("soundness", index, x, inst, why, bad);
}

// The rational alignments of the frame at x with the fewest irrational ones (zero ends the
// search): preferred kind first (two lines, then line-plane, then three planes), then fewest
// partners. `irrational` is left at that count, or -1 when x has no frame.
std::vector<RigidMotion> Verifier::alignments_at(const NearSet& nx, long long& irrational) {
  std::vector<Frame> frames = frames_at(nx);
  std::vector<std::pair<std::pair<int, size_t>, size_t>> order;
  for (size_t k = 0; k < frames.size(); ++k) {
    const auto& b = global_frames(frames[k].kind);
    auto it = b.find(frames[k].key);
    order.push_back({{frames[k].kind, it == b.end() ? 0 : it->second.size()}, k});
  }
  std::sort(order.begin(), order.end());
  std::vector<RigidMotion> cands;
  irrational = -1;
  for (const auto& o : order) {
    const Frame& f = frames[o.second];
    const auto& b = global_frames(f.kind);
    auto it = b.find(f.key);
    std::vector<RigidMotion> c;
    long long irr = 0;
    if (it != b.end())
      for (const Frame& g : it->second) align(f, g, reflections_, c, irr);
    if (irrational < 0 || irr < irrational) {
      irrational = irr;
      cands = std::move(c);
    }
    if (irrational == 0) break;
  }
  return cands;
}

// 3. completeness: the rational alignments of one frame at x that pass are exactly F_o(I).
void Verifier::check_completeness(long long index, const Vec3& x, int inst, const NearSet& nx,
                                  const std::vector<PlaneGroup>& gx, const std::vector<int>& claimed,
                                  std::map<int, bool>& memo) {
  long long irrational = -1;
  const std::vector<RigidMotion> cands = alignments_at(nx, irrational);
  if (irrational < 0) {
    ++report_.not_decidable;  // no frame pins x down (SPEC §2.3 names no other)
    return;
  }
  const bool decidable = irrational == 0;
  std::set<int> ids;
  for (const RigidMotion& T : cands) ids.insert(motions_.intern(T));
  report_.candidates += (long long)ids.size();
  std::vector<int> passing;
  for (int m : ids)
    if (plausible(x, nx, m) && in_PT(x, gx, m, memo)) passing.push_back(m);
  std::vector<int> missing, extra;
  std::set_difference(passing.begin(), passing.end(), claimed.begin(), claimed.end(), std::back_inserter(missing));
  std::set_difference(claimed.begin(), claimed.end(), passing.begin(), passing.end(), std::back_inserter(extra));
  if (!decidable && missing.empty()) {
    ++report_.not_decidable;
    return;
  }
  ++report_.completeness.checked;
  if (missing.empty() && extra.empty()) {
    ++report_.completeness.passed;
    return;
  }
  std::string why;
  if (!missing.empty()) why += std::to_string(missing.size()) + " r-symmetries at x are not claimed";
  if (!extra.empty())
    why += std::string(why.empty() ? "" : "; ") + std::to_string(extra.size()) +
           " claimed motions are not r-symmetries at x";
  if (!decidable) why += " (other alignments need irrational rotations)";
  why += " (claimed: claimed but not found; found: found but not claimed)";
  record("completeness", index, x, inst, why, extra, missing);
}

// Why instance J (holding Tx, T = motion m) breaks "J in I's class with F_o(J) = F_o(I) T⁻¹";
// "" when it does not.
std::string Verifier::class_problem(int inst, int J, int m, const std::vector<int>& claimed) {
  const TileInstance& I = d_.instances[size_t(inst)];
  const TileInstance& TJ = d_.instances[size_t(J)];
  if (TJ.cls != I.cls)
    return "Tx is in instance " + std::to_string(J) + " of class " + std::to_string(TJ.cls) + ", x in class " +
           std::to_string(I.cls);
  if (TJ.kind != TileKind::Discrete) return "Tx is in instance " + std::to_string(J) + " of kind " + to_string(TJ.kind);
  std::vector<int> fj;
  for (int u : TJ.motions) fj.push_back(claimed_id_[size_t(u)]);
  std::sort(fj.begin(), fj.end());
  fj.erase(std::unique(fj.begin(), fj.end()), fj.end());
  const RigidMotion& Tinv = motions_[motions_.inverse(m)];
  const PermMotion pinv = perm_form(Tinv);
  std::vector<int> prod;
  bool unknown = false;
  for (int u : claimed) {
    int p;
    if (pinv.ok && perm_[size_t(u)].ok) {  // a product of signed permutations is one
      auto f = perm_index_.find(perm_product(perm_[size_t(u)], pinv));
      p = f == perm_index_.end() ? -1 : f->second;
    } else {
      p = motions_.find(motions_[u] * Tinv);
    }
    if (p < 0) unknown = true;
    else prod.push_back(p);
  }
  std::sort(prod.begin(), prod.end());
  prod.erase(std::unique(prod.begin(), prod.end()), prod.end());
  if (unknown || prod != fj)
    return "F_o(" + std::to_string(J) + ") != F_o(" + std::to_string(inst) + ") T^-1 (" + std::to_string(fj.size()) +
           " motions against " + std::to_string(claimed.size()) + ")";
  return "";
}

// 4. classes: Tx in an instance J of I's class with F_o(J) = F_o(I) T⁻¹ (classes as orbits).
void Verifier::check_classes(long long index, const Vec3& x, int pl, int inst, const std::vector<int>& claimed) {
  ++report_.classes.checked;
  std::string why;
  std::vector<int> bad;
  for (int m : claimed) {
    const int j_pl = image_plane(m, pl);
    const Vec3 tx = motions_[m].apply(x);
    const int J = j_pl < 0 ? -1 : locate_instance(tx, j_pl);
    std::string problem;
    if (J == -1) {
      problem = "Tx lies on no tiles.ply triangle";
    } else if (J == -2) {
      problem = "Tx lies on tiles.ply triangles of several instances";
    } else {
      const std::string tag = "J=" + std::to_string(J) + ":";
      auto it = class_memo_.find({inst, m});
      if (it != class_memo_.end() && it->second.rfind(tag, 0) == 0) {
        problem = it->second.substr(tag.size());
      } else {
        problem = class_problem(inst, J, m, claimed);
        class_memo_[{inst, m}] = tag + problem;
      }
    }
    if (!problem.empty()) {
      if (why.empty()) why = problem;
      bad.push_back(m);
    }
  }
  if (bad.empty()) {
    ++report_.classes.passed;
    return;
  }
  record("classes", index, x, inst,
         why + (bad.size() > 1 ? " (and " + std::to_string(bad.size() - 1) + " more motions)" : ""), bad);
}

void Verifier::run(long long n_samples, uint64_t seed) {
  std::vector<double> prefix;
  double total = 0;
  for (const Tile& t : tile_) {
    total += t.degenerate ? 0 : t.area;
    prefix.push_back(total);
  }
  if (!(total > 0)) throw InputError("tiles.ply has no triangle with area");
  uint64_t state = seed;
  auto next = [&] {
    const uint64_t r = splitmix64(state);
    state += 0x9E3779B97F4A7C15ull;
    return r;
  };
  const uint64_t den = uint64_t(1) << 16;
  const long long max_attempts = std::max<long long>(10000, 100 * n_samples);
  ProgressStage stage("samples", n_samples);
  while (report_.samples < n_samples && report_.attempts < max_attempts) {
    check_stop();
    ++report_.attempts;
    const double u = double(next() >> 11) * (1.0 / 9007199254740992.0) * total;
    size_t t = size_t(std::upper_bound(prefix.begin(), prefix.end(), u) - prefix.begin());
    if (t >= tile_.size()) t = tile_.size() - 1;
    const Tile& tile = tile_[t];
    if (tile.degenerate) continue;
    // Barycentric coordinates a, b, c >= 1 over 2^16 (strictly inside the triangle).
    uint64_t a = 1 + next() % (den - 1), b = 1 + next() % (den - 1);
    if (a + b > den) {
      a = den - a;
      b = den - b;
    }
    if (a + b >= den) continue;
    const uint64_t c = den - a - b;
    // (mpq_class(p, q) is not reduced, and GMP needs canonical operands.)
    Rational qa(static_cast<unsigned long>(a), static_cast<unsigned long>(den)),
        qb(static_cast<unsigned long>(b), static_cast<unsigned long>(den)),
        qc(static_cast<unsigned long>(c), static_cast<unsigned long>(den));
    qa.canonicalize();
    qb.canonicalize();
    qc.canonicalize();
    const Vec3 p = qa * tile.v[0] + qb * tile.v[1] + qc * tile.v[2];
    // Exactly onto the scene plane along its normal, and into a face of S.
    const Plane& P = F_.planes[size_t(tile.plane)];
    const Vec3 x = p + ((P.d - dot(P.n, p)) / norm2(P.n)) * P.n;
    if (face_at(x, tile.plane) < 0) {
      ++report_.rejected_outside;
      continue;
    }
    if (!farther_than_margin(x, tile.instance)) {
      ++report_.rejected_margin;
      continue;
    }
    check_sample(report_.samples, x, tile.plane, tile.instance);
    ++report_.samples;
    stage.advance();
  }
}

void Verifier::partition() {
  const double tol = 1e-9 * report_.area_scene;
  ++report_.partition.checked;
  if (std::abs(report_.area_instances - report_.area_scene) <= tol) {
    ++report_.partition.passed;
  } else {
    std::ostringstream os;
    os.precision(12);
    os << "instance areas sum to " << report_.area_instances << ", the surface area of S is " << report_.area_scene;
    record("partition", -1, Vec3(), -1, os.str());
  }
  ++report_.partition.checked;
  if (std::abs(report_.area_tiles - report_.area_scene) <= tol) {
    ++report_.partition.passed;
  } else {
    std::ostringstream os;
    os.precision(12);
    os << "tiles.ply triangles' areas sum to " << report_.area_tiles << ", the surface area of S is "
       << report_.area_scene;
    // Where: the planes whose tiles.ply area differs from their region's (display doubles).
    std::vector<double> scene_area(F_.planes.size(), 0), tile_area(F_.planes.size(), 0);
    for (size_t f = 0; f < T_.size(); ++f)
      scene_area[size_t(F_.face_plane[f])] +=
          std::sqrt(norm2(cross(V_[T_[f][1]] - V_[T_[f][0]], V_[T_[f][2]] - V_[T_[f][0]])).get_d()) / 2;
    for (const Tile& t : tile_) tile_area[size_t(t.plane)] += t.area;
    std::vector<std::pair<double, size_t>> off_planes;
    for (size_t p = 0; p < F_.planes.size(); ++p)
      if (std::abs(tile_area[p] - scene_area[p]) > tol) off_planes.push_back({-std::abs(tile_area[p] - scene_area[p]), p});
    std::sort(off_planes.begin(), off_planes.end());
    os << "; " << off_planes.size() << " planes differ";
    for (size_t k = 0; k < off_planes.size() && k < 3; ++k) {
      const size_t p = off_planes[k].second;
      const Plane& P = F_.planes[p];
      std::set<int> insts;
      for (const Tile& t : tile_)
        if (t.plane == int(p)) insts.insert(t.instance);
      os << (k ? "; " : ": ") << "(" << to_string(P.n.x) << ", " << to_string(P.n.y) << ", " << to_string(P.n.z)
         << ") . x = " << to_string(P.d) << " has tiles " << tile_area[p] << " against " << scene_area[p] << " ("
         << insts.size() << " instances)";
    }
    record("partition", -1, Vec3(), -1, os.str());
  }
  // Every tiles.ply triangle on S: its centroid, projected exactly onto its plane, in a face.
  long long off = 0;
  Vec3 first;
  int first_inst = -1;
  for (const Tile& t : tile_) {
    if (t.degenerate) continue;
    ++report_.partition.checked;
    const Vec3 c = Rational(1, 3) * (t.v[0] + t.v[1] + t.v[2]);
    const Plane& P = F_.planes[size_t(t.plane)];
    const Vec3 x = c + ((P.d - dot(P.n, c)) / norm2(P.n)) * P.n;
    if (face_at(x, t.plane) >= 0) {
      ++report_.partition.passed;
    } else if (off++ == 0) {
      first = x;
      first_inst = t.instance;
    }
  }
  if (off > 0)
    record("partition", -1, first, first_inst,
           std::to_string(off) + " tiles.ply triangles have their centroid off S (this is the first)");
}


}  // namespace microtiles::verify_detail
