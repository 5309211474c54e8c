// info, decompose, voxel, compare, validate.
#include "cli.hpp"
#include "microtiles/view.hpp"

namespace microtiles::cli {

int cmd_info(const std::string& path) {
  Scene s = Scene::load(path);
  Features f = extract_features(s);
  auto yn = [](bool b) { return b ? "yes" : "no"; };
  std::cout << "input:              " << path << "\n"
            << "triangles:          " << s.triangles().size() << "\n"
            << "vertices:           " << s.vertices().size() << "\n"
            << "planes:             " << f.planes.size() << "\n"
            << "feature edges:      " << f.edges.size() << "\n"
            << "feature lines:      " << f.lines.size() << "\n"
            << "components:         " << f.components << "\n"
            << "bounding box:       [" << f.bbox_min.x.get_d() << ", " << f.bbox_min.y.get_d() << ", "
            << f.bbox_min.z.get_d() << "] - [" << f.bbox_max.x.get_d() << ", " << f.bbox_max.y.get_d()
            << ", " << f.bbox_max.z.get_d() << "]\n"
            << "diag^2:             " << to_string(f.diag2) << "\n"
            << "manifold:           " << yn(f.manifold) << "\n"
            << "closed:             " << yn(f.closed) << "\n"
            << "consistently oriented: " << yn(f.consistently_oriented) << "\n"
            << "dropped degenerate: " << s.dropped_degenerate() << "\n"
            << "dropped duplicate:  " << s.dropped_duplicate() << "\n"
            << "re-triangulated:    " << s.retriangulated_planes() << " planes\n";
  return 0;
}

// The default of --threads: the cores this process may run on (the results do not depend on it).


// r from --r, or from --r-rel relative to the bounding-box diagonal of `reference` (SPEC §1):
// r^2 exactly and the text the JSON records. (An empty --r was refused at parsing.)
void radius_options(const Scene& reference, const std::string& r, const std::string& r_rel, Rational* r2,
                    std::string* text, const std::string& rel_suffix) {
  if (!r.empty()) {
    *r2 = radius_squared(r);
    *text = r;
  } else {
    *r2 = radius_squared_relative(r_rel, extract_features(reference).diag2);
    *text = "rel:" + r_rel + rel_suffix;
  }
}

void print_summary(const Decomposition& d, bool as_json) {
  if (as_json)
    write_summary_json(d, std::cout);
  else
    write_summary(d, std::cout);
}

RenderOptions iso_view() {
  RenderOptions ro;
  ro.width = 1200;
  ro.height = 900;
  return ro;
}

int cmd_decompose(const DecomposeArgs& a) {
  if (a.tolerance_given && !(std::isfinite(a.tolerance) && a.tolerance > 0))
    throw InputError("--tolerance must be a positive length (default r/100)");
  Options o;
  o.threads = thread_count(a.threads);
  check_output_dir(a.out, "-o");  // a bad -o fails before the work
  Scene s = Scene::load(a.mesh);
  check_stop();
  radius_options(s, a.r, a.r_rel, &o.r2, &o.r_text);
  o.oriented = a.oriented;
  o.reflections = a.reflections;
  o.tolerance = a.tolerance;
  o.exact_boundaries = a.exact_boundaries;
  o.carry_congruent_cells = a.carry;
  o.fo_lists = a.fo_lists || a.view;  // else the compact form only: linear in repetition
  Decomposition d = decompose(s, o);
  check_stop();
  std::vector<std::pair<std::string, std::string>> extra;
  if (a.exact_boundaries) extra.emplace_back("boundaries.json", boundaries_json(d) + "\n");
  if (a.view) extra.emplace_back("view.html", view_html(d, s));
  write_decomposition_files(d, a.out, extra, WriteOptions{a.fo_lists});
  if (a.png) write_folder_png(a.out, iso_view(), a.out + "/tiles.png");  // iso view of the tiles just written
  print_summary(d, a.json);
  return 0;
}

// ---- voxel / compare / validate ----


// --threads, --resolution and --min-class-cubes were checked by the caller.
VoxelOptions voxel_options(const Scene& s, const VoxelArgs& a) {
  VoxelOptions o;
  radius_options(s, a.r, a.r_rel, &o.r2, &o.r_text);
  if (!a.h.empty()) {
    auto h = parse_rational(a.h);
    if (!h) throw InputError("invalid --h '" + a.h + "': expected a decimal or p/q");
    if (sgn(*h) <= 0) throw InputError("invalid --h '" + a.h + "': h must be > 0");
    o.h = *h;
  } else {
    o.h = voxel_side_for_resolution(extract_features(s).diag2, a.resolution == 0 ? 512 : a.resolution);
  }
  o.threads = a.threads;
  o.min_class_cubes = a.min_cubes;
  o.merge_small = !a.no_merge;
  o.oriented = a.oriented;
  o.reflections = a.reflections;
  o.prune = !a.no_prune;
  return o;
}

int cmd_voxel(VoxelArgs a) {
  if (a.resolution_given && a.resolution <= 0) throw InputError("--resolution must be > 0");
  if (a.min_cubes < 0) throw InputError("--min-class-cubes must be >= 0");
  a.threads = thread_count(a.threads);
  check_output_dir(a.out, "-o");
  Scene s = Scene::load(a.mesh);
  check_stop();
  const VoxelOptions o = voxel_options(s, a);
  Decomposition d = voxel_decompose(s, o);
  check_stop();
  std::vector<std::pair<std::string, std::string>> extra;
  if (a.view) extra.emplace_back("view.html", view_html(d, s));
  write_decomposition_files(d, a.out, extra);
  print_summary(d, a.json);
  return 0;
}


int cmd_compare(const CompareArgs& a) {
  if (!(std::isfinite(a.k) && a.k >= 0)) throw InputError("--k must be a finite number >= 0");
  if (!a.csv.empty()) check_output_file(a.csv, "--csv");
  for (const std::string* dir : {&a.exact, &a.other}) {
    require_file_in(*dir, "decomposition.json");
    require_file_in(*dir, "tiles.ply");
  }
  CompareOptions o;
  o.border_k = a.k;
  CompareResult r = compare_decompositions(a.exact, a.other, o);
  check_stop();
  write_compare_table(r, std::cout);
  if (!a.csv.empty()) {
    std::ostringstream csv;
    write_compare_csv({a.other}, {r}, csv);
    write_file_atomically(a.csv, csv.str());
  }
  return 0;
}


// "64,128,256": distinct positive integers.
std::vector<int> parse_resolutions(const std::string& text) {
  std::vector<int> res;
  std::set<int> seen;
  std::istringstream in(text);
  const std::string expected = "bad --resolutions '" + text + "': expected comma-separated positive integers like 64,128,256";
  for (std::string item; std::getline(in, item, ',');) {
    if (item.empty() || item.size() > 9 || item.find_first_not_of("0123456789") != std::string::npos) throw InputError(expected);
    const int n = std::stoi(item);
    if (n <= 0) throw InputError(expected);
    if (!seen.insert(n).second) throw InputError("bad --resolutions '" + text + "': " + item + " is given twice");
    res.push_back(n);
  }
  if (res.empty() || text.back() == ',') throw InputError(expected);
  return res;
}

int cmd_validate(const ValidateArgs& a) {
  const std::vector<int> res = parse_resolutions(a.resolutions);
  const int threads = thread_count(a.threads);
  if (!a.csv.empty()) check_output_file(a.csv, "--csv");
  check_output_dir(a.out, "-o");
  Scene s = Scene::load(a.mesh);
  check_stop();
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  Options o;
  radius_options(s, a.r, a.r_rel, &o.r2, &o.r_text);
  o.threads = threads;
  o.oriented = a.oriented;
  o.reflections = a.reflections;
  auto t = Clock::now();
  Decomposition exact = decompose(s, o);
  const double exact_s = seconds(t);
  check_stop();
  const std::string exact_dir = a.out + "/exact";
  write_decomposition_files(exact, exact_dir);
  std::vector<std::string> names;
  std::vector<CompareResult> rows;
  std::vector<double> voxel_s;
  for (int n : res) {
    VoxelArgs va;
    va.r = a.r;
    va.r_rel = a.r_rel;
    va.resolution = n;
    va.threads = threads;
    va.oriented = a.oriented;
    va.reflections = a.reflections;
    va.no_prune = a.no_prune;
    t = Clock::now();
    Decomposition v = voxel_decompose(s, voxel_options(s, va));
    voxel_s.push_back(seconds(t));
    check_stop();
    const std::string dir = a.out + "/voxel-" + std::to_string(n);
    write_decomposition_files(v, dir);
    names.push_back("voxel-" + std::to_string(n));
    rows.push_back(compare_decompositions(exact_dir, dir));
    check_stop();
  }
  std::printf("exact: %d classes, %d instances, %.3f s\n", rows.empty() ? 0 : rows[0].exact_classes,
              rows.empty() ? 0 : rows[0].exact_instances, exact_s);
  std::printf("%6s %10s %8s %10s %10s %10s %10s %10s %9s %9s %8s\n", "N", "h", "classes", "class_agr", "inst_agr",
              "unassigned", "mis_border", "mis_far", "voxel_s", "exact_s", "ratio");
  for (size_t i = 0; i < rows.size(); ++i) {
    const CompareResult& r = rows[i];
    std::printf("%6d %10.6g %8d %10.6f %10.6f %10.6f %10.6f %10.6f %9.3f %9.3f %8.2f\n", res[i], r.h, r.other_classes,
                r.class_agreement, r.instance_agreement, r.unassigned / r.area, r.misassigned_near / r.area,
                r.misassigned_far / r.area, voxel_s[i], exact_s, exact_s > 0 ? voxel_s[i] / exact_s : 0.0);
  }
  std::fflush(stdout);
  if (!a.csv.empty()) {
    std::ostringstream csv;
    write_compare_csv(names, rows, csv);
    write_file_atomically(a.csv, csv.str());
  }
  return 0;
}

}  // namespace microtiles::cli
