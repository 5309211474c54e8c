// microtiles verify: an independent, pointwise and exact check of a decomposition (see verify.hpp).
//
// Route. Points x are sampled on tiles.ply (area-weighted, barycentric denominators 2^16), moved
// exactly onto the supporting plane of S they belong to, and kept when they lie in a face of S and
// farther than the margin from every tiles.ply triangle of another instance. At each x, SPEC §1 is
// re-derived from the faces and feature edges of S within r (squared distances, exact):
//   kind          the slippage definitions of §1, read off those faces and edges;
//   soundness     x ∈ P_T ⟺ dist(x, Δ_T) ≥ r: for every plane π with faces within r of x or Tx,
//                 Reg(π) and T⁻¹Reg(Tπ) (only 2D coincidence agrees; under "oriented" per outward
//                 side, normals carried by R) agree on the disc B(x, r) ∩ π, decided by comparing
//                 their directed borders there (agree_on_disc); --cross-check also decides it the
//                 brief's way, D = Reg(π) \ T⁻¹Reg(Tπ) as polygon sets and dist(x, D)² ≥ r², on both
//                 sides (x with T, Tx with T⁻¹), and stops if the two routes ever disagree;
//   completeness  one frame at x (§2.3: two lines, a line and a plane, three planes) aligned in
//                 every admitted way with every congruent frame of S; the rational alignments
//                 that pass the soundness test must be exactly the claimed F_o;
//   classes       Tx located in tiles.ply: its instance J is in x's class and F_o(J) = F_o(I) T⁻¹;
//   partition     areas add up (doubles, display) and every tiles.ply triangle lies on S.
// Nothing here comes from the engine's regions, erosion, overlay, carrying or candidates: only the
// readers (Scene, read_decomposition, the tiles.ply reader of render.cpp), extract_features, the
// exact number and motion types and RatPolygonSet / PlaneChart as generic exact 2D geometry.
// Doubles are used for display, for area sums, for choosing which triangle to sample and which
// plane a tiles.ply triangle lies on, and in a grid index whose boxes are rounded outwards (it
// only narrows what the exact tests look at, it never decides).
#include "microtiles/verify.hpp"

#include "analysis/verifier.hpp"

namespace microtiles {

using verify_detail::Failure;
using verify_detail::Verifier;


VerifyReport verify_decomposition(const std::string& mesh, const std::string& dir, const VerifyOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (options.samples <= 0 || options.samples > kMaxVerifySamples)
    throw InputError("--samples must be between 1 and " + std::to_string(kMaxVerifySamples) + " (got " +
                     std::to_string(options.samples) + ")");
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError("no decomposition directory " + dir);
  const Scene scene = Scene::load(mesh);
  Decomposition d = read_decomposition(dir);
  if (!(sgn(d.options.r2) > 0)) throw InputError(dir + "/decomposition.json: \"r2\" must be a positive rational");
  const std::string ply = (fs::path(dir) / "tiles.ply").string();
  if (!fs::exists(ply, ec)) throw InputError("cannot read " + ply);
  const TriangleSoup soup = load_render_input(dir);
  for (size_t t = 0; t < soup.triangles.size(); ++t)
    if (soup.instance[t] < 0 || soup.instance[t] >= int(d.instances.size()))
      throw InputError(ply + ": face " + std::to_string(t) + " has instance " + std::to_string(soup.instance[t]) +
                       " (decomposition.json has " + std::to_string(d.instances.size()) + " instances)");
  Rational margin2 = d.options.r2 / 400;  // (r/20)²
  if (!options.margin.empty()) {
    auto m = parse_rational(options.margin);
    if (!m || sgn(*m) < 0) throw InputError("bad --margin '" + options.margin + "': expected a decimal or p/q >= 0");
    margin2 = *m * *m;
    if (margin2 >= d.options.r2) throw InputError("bad --margin '" + options.margin + "': it must be smaller than r");
  }

  VerifyReport report;
  report.mesh = mesh;
  report.dir = dir;
  report.method = d.method;
  report.r2 = to_string(d.options.r2);
  report.margin2 = to_string(margin2);
  report.oriented = d.options.oriented;
  report.reflections = d.options.reflections;
  report.samples_requested = options.samples;
  Verifier v(scene, d, soup, margin2, options.cross_check, report);
  v.run(options.samples, options.seed);
  if (report.samples == 0)
    throw InputError("no sample point found on S farther than the margin from other instances (" +
                     std::to_string(report.attempts) + " attempts)");
  v.partition();

  v.rank_failures();
  report.failures_total = (long long)v.failures().size();
  for (Failure& f : v.failures()) report.failures.push_back(std::move(f.f));
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

void write_verify_report(const VerifyReport& r, std::ostream& out, bool json) {
  const std::pair<const char*, const VerifyCount*> checks[] = {{"kind", &r.kind},
                                                               {"soundness", &r.soundness},
                                                               {"completeness", &r.completeness},
                                                               {"classes", &r.classes},
                                                               {"partition", &r.partition}};
  if (json) {
    nlohmann::ordered_json j;
    j["format"] = "microtiles-verify/1";
    j["mesh"] = r.mesh;
    j["dir"] = r.dir;
    j["method"] = r.method;
    j["oriented"] = r.oriented;
    j["reflections"] = r.reflections;
    j["r2"] = r.r2;
    j["margin2"] = r.margin2;
    j["samples"] = r.samples;
    j["samples_requested"] = r.samples_requested;
    j["attempts"] = r.attempts;
    j["rejected_outside"] = r.rejected_outside;
    j["rejected_margin"] = r.rejected_margin;
    nlohmann::ordered_json c;
    for (const auto& [name, k] : checks)
      c[name] = {{"checked", k->checked}, {"passed", k->passed}, {"failed", k->failed()}};
    j["checks"] = c;
    j["not_decidable"] = r.not_decidable;
    j["unassigned"] = r.unassigned;
    j["candidates"] = r.candidates;
    j["motions_tested"] = r.motions_tested;
    j["areas"] = {{"scene", r.area_scene}, {"instances", r.area_instances}, {"tiles", r.area_tiles}};
    j["pass"] = r.passed();
    j["failures_total"] = r.failures_total;
    nlohmann::ordered_json fl = nlohmann::ordered_json::array();
    for (const VerifyFailure& f : r.failures) {
      nlohmann::ordered_json o;
      o["check"] = f.check;
      o["sample"] = f.sample;
      o["point"] = f.point;
      o["instance"] = f.instance;
      o["detail"] = f.detail;
      o["claimed"] = f.claimed;
      o["found"] = f.found;
      if (f.other_instance_distance >= 0) o["other_instance_distance"] = f.other_instance_distance;
      fl.push_back(o);
    }
    j["failures"] = fl;
    j["seconds"] = r.seconds;
    out << j.dump() << '\n';
    return;
  }
  char buf[256];
  out << "verify: " << r.mesh << " against " << r.dir << " (method " << r.method << ", "
      << (r.oriented ? "oriented" : "unoriented") << ", "
      << (r.reflections ? "reflections admitted" : "proper motions only") << ")\n";
  out << "r^2 = " << r.r2 << ", margin^2 = " << r.margin2 << "\n";
  out << "samples: " << r.samples << " of " << r.samples_requested << " (" << r.attempts << " drawn; "
      << r.rejected_outside << " off S, " << r.rejected_margin << " within the margin of another instance)\n";
  std::snprintf(buf, sizeof buf, "%-14s %9s %9s %9s %9s\n", "check", "checked", "passed", "failed", "rate");
  out << buf;
  for (const auto& [name, k] : checks) {
    std::snprintf(buf, sizeof buf, "%-14s %9lld %9lld %9lld %8.2f%%\n", name, k->checked, k->passed, k->failed(),
                  k->checked ? 100.0 * double(k->passed) / double(k->checked) : 100.0);
    out << buf;
  }
  out << "not decidable (completeness needs an irrational rotation or no frame pins x): " << r.not_decidable << "\n";
  if (r.unassigned) out << "samples on unassigned tiles (kind not checked): " << r.unassigned << "\n";
  std::snprintf(buf, sizeof buf, "areas: S %.12g, instances %.12g, tiles.ply %.12g\n", r.area_scene, r.area_instances,
                r.area_tiles);
  out << buf;
  std::snprintf(buf, sizeof buf, "candidate motions %lld, P_T tests %lld, %.2f s\n", r.candidates, r.motions_tested,
                r.seconds);
  out << buf;
  if (!r.failures.empty()) {
    out << "worst offenders (" << r.failures_total << " failures):\n";
    std::map<std::string, int> shown;
    for (const VerifyFailure& f : r.failures) {
      if (shown[f.check]++ >= 5) continue;
      out << "  [" << f.check << "]";
      if (f.sample >= 0) out << " sample " << f.sample;
      if (!f.point.empty() && f.sample >= 0)
        out << " x = (" << f.point[0] << ", " << f.point[1] << ", " << f.point[2] << ")";
      if (f.instance >= 0) out << " instance " << f.instance;
      if (f.other_instance_distance >= 0) {
        std::snprintf(buf, sizeof buf, " (%.3g from another instance)", f.other_instance_distance);
        out << buf;
      }
      out << ": " << f.detail << "\n";
      const size_t cap = 6;
      for (size_t k = 0; k < f.claimed.size() && k < cap; ++k) out << "      claimed " << f.claimed[k] << "\n";
      if (f.claimed.size() > cap) out << "      ... " << f.claimed.size() - cap << " more claimed\n";
      for (size_t k = 0; k < f.found.size() && k < cap; ++k) out << "      found   " << f.found[k] << "\n";
      if (f.found.size() > cap) out << "      ... " << f.found.size() - cap << " more found\n";
    }
  }
  out << "result: " << (r.passed() ? "PASS" : "FAIL") << "\n";
}

}  // namespace microtiles

