// The microtiles command line: a thin layer over the library (SPEC §4, §5).
//
// Exit codes (issue 28): 0 success; 1 `verify` found a violation; 2 a user error (bad input, option
// or output target); 3 an internal error (a bug); 4 the system failed us (a write failed: disk full,
// I/O error, file too large; out of memory; worker threads could not be started); 130 / 143
// interrupted by SIGINT / SIGTERM. An error is one stderr line "error: ...", never preceded by
// warnings. Outputs are replaced only when complete (src/io/atomic_file.hpp).
#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

// PNGs are encoded in memory and written by AtomicFile (stbi_write_png ignores fwrite errors).
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <system_error>
#include <thread>
#include <fstream>
#include <iostream>

#include "microtiles/compare.hpp"
#include "microtiles/decompose.hpp"
#include "microtiles/export.hpp"
#include "microtiles/features.hpp"
#include "microtiles/render.hpp"
#include "microtiles/queries.hpp"
#include "microtiles/voxel.hpp"
#include "microtiles/similar.hpp"
#include "microtiles/verify.hpp"
#include <nlohmann/json.hpp>

#include "io/atomic_file.hpp"
#include "util/cancel.hpp"
#include "util/core_sandbox.hpp"

using namespace microtiles;

namespace {

// ---- one-line messages (issue 28) ----

std::vector<std::string> g_args;  // the command line: its paths are escaped wherever they appear

bool has_control(const std::string& s) {
  for (unsigned char c : s)
    if (c < 0x20 || c == 0x7f) return true;
  return false;
}

std::string escape_args(std::string text) {
  for (const std::string& a : g_args) {
    if (!has_control(a)) continue;
    const std::string to = printable(a);
    for (size_t at = text.find(a); at != std::string::npos; at = text.find(a, at + to.size()))
      text.replace(at, a.size(), to);
  }
  return text;
}

// One line: paths from the command line escaped, other line breaks (multi-line library texts) as
// "; ", any other control character escaped.
std::string one_line(const std::string& msg) {
  const std::string in = escape_args(msg);
  std::string out;
  bool brk = false;
  for (char c : in) {
    if (c == '\n' || c == '\r') {
      brk = true;
      continue;
    }
    if (brk && !out.empty()) out += "; ";
    brk = false;
    out += has_control(std::string(1, c)) ? printable(std::string(1, c)) : std::string(1, c);
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

void write_stderr(const std::string& s) {
  for (size_t done = 0; done < s.size();) {
    const ssize_t w = ::write(2, s.data() + done, s.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return;
    done += size_t(w);
  }
}

// The library reports warnings on std::cerr as it goes; they are held until the command has
// succeeded, so that an error is the only line on stderr. Progress ("[microtiles] ...", shown on a
// terminal) passes at once.
class HeldStderr : public std::streambuf {
 public:
  void install() { std::cerr.rdbuf(this); }
  void release() {
    std::string t;
    {
      std::lock_guard<std::mutex> lock(m_);
      t.swap(held_);
      t += line_;
      line_.clear();
    }
    write_stderr(escape_args(t));
  }
  void drop() {
    std::lock_guard<std::mutex> lock(m_);
    held_.clear();
    line_.clear();
  }
  // CORE reports a fatal error as "CORE ERROR (file F, line L):MESSAGE" and calls exit(1).
  std::string core_error() {
    std::lock_guard<std::mutex> lock(m_);
    const std::string all = held_ + line_;
    const size_t at = all.find("CORE ERROR");
    if (at == std::string::npos) return "";
    const size_t colon = all.find("):", at);
    const size_t from = colon == std::string::npos ? at : colon + 2;
    return all.substr(from, all.find('\n', from) - from);
  }

 protected:
  int overflow(int c) override {
    if (c != traits_type::eof()) {
      std::lock_guard<std::mutex> lock(m_);
      put(char(c));
    }
    return traits_type::not_eof(c);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    std::lock_guard<std::mutex> lock(m_);
    for (std::streamsize i = 0; i < n; ++i) put(s[i]);
    return n;
  }

 private:
  void put(char c) {
    line_ += c;
    if (c != '\n') return;
    if (line_.rfind("[microtiles] ", 0) == 0)
      write_stderr(line_);
    else
      held_ += line_;
    line_.clear();
  }
  std::mutex m_;
  std::string line_, held_;
};

HeldStderr* g_stderr = nullptr;  // never destroyed: std::cerr may be used during static destruction

// CORE ends the process with exit(1) on a fatal error (CoreAux_impl.h, core_error): one line and
// the internal-error code instead of its text and 1 (which means "verify failed").
void on_exit() {
  if (!g_stderr) return;
  const std::string msg = g_stderr->core_error();
  if (msg.empty()) return;
  write_stderr("error: internal: CGAL's exact number type CORE failed: " + one_line(msg) + "\n");
  ::_exit(3);
}

// ---- Ctrl-C and SIGTERM ----

volatile std::sig_atomic_t g_signal = 0;

void on_stop_signal(int sig) {
  g_signal = sig;
  request_stop();  // the engine polls check_stop() (src/util/cancel.hpp) and unwinds: nothing replaced
}

// For the commands whose engine polls check_stop() (decompose, voxel, validate, similar, compare,
// verify); the others die at once, which is safe too since outputs are replaced only when complete.
// A second signal kills at once (SA_RESETHAND). Signals ignored at startup (a background job of a
// non-interactive shell) stay ignored.
void install_stop_handlers() {
  for (int sig : {SIGINT, SIGTERM}) {
    struct sigaction old {};
    if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART | SA_RESETHAND;
    sigaction(sig, &sa, nullptr);
  }
}

void install_signal_handlers() {
  // Beyond a file-size limit (ulimit -f) a write then fails with EFBIG, reported, instead of
  // SIGXFSZ killing the process.
  std::signal(SIGXFSZ, SIG_IGN);
}

// ---- inputs and outputs ----

std::string reason(int e) { return std::system_category().message(e); }

// query, groups, rules, compare and render read DIR/NAME: say what is wrong in the user's terms
// before a reader meets a missing file, a folder or a FIFO.
void require_file_in(const std::string& dir, const std::string& name) {
  const std::string shown = printable(dir), f = dir + "/" + name;
  struct stat st;
  if (::stat(dir.c_str(), &st) != 0)
    throw InputError(errno == ENOENT ? shown + ": no such folder (expected the output folder of 'microtiles decompose')"
                                     : "cannot read " + shown + ": " + reason(errno));
  if (!S_ISDIR(st.st_mode)) throw InputError(shown + " is not a folder (expected the output folder of 'microtiles decompose')");
  if (::stat(f.c_str(), &st) != 0)
    throw InputError(errno == ENOENT ? shown + " has no " + name + " (run 'microtiles decompose MESH -o " + shown + "' first)"
                                     : "cannot read " + printable(f) + ": " + reason(errno));
  if (!S_ISREG(st.st_mode)) throw InputError(printable(f) + " is not a regular file");
  const int fd = ::open(f.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw InputError("cannot read " + printable(f) + ": " + reason(errno));
  ::close(fd);
}

std::string png_bytes(const Image& im) {
  std::string out;
  auto sink = [](void* ctx, void* data, int size) {
    static_cast<std::string*>(ctx)->append(static_cast<const char*>(data), size_t(size));
  };
  if (!stbi_write_png_to_func(sink, &out, im.width, im.height, 3, im.rgb.data(), im.width * 3))
    throw std::runtime_error("PNG encoding failed");
  return out;
}

// A picture of a decomposition folder just written, replaced as a whole. The decomposition itself
// is already in place, so a failure here says so.
void write_folder_png(const std::string& dir, const RenderOptions& ro, const std::string& png) {
  check_stop();
  try {
    write_file_atomically(png, png_bytes(render(load_render_input(dir), ro)));
  } catch (const OutputError& e) {
    throw OutputError(std::string(e.what()) + " (the decomposition itself was written)");
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + " (the decomposition itself was written)");
  }
}

// JSON text; invalid UTF-8 (a file name need not be UTF-8) is replaced instead of thrown on.
std::string dump(const nlohmann::ordered_json& j, int indent = -1) {
  return j.dump(indent, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

// f() inside a CoreSandbox (src/util/core_sandbox.hpp): paths must have been resolved (files read) before.
template <class F>
auto in_sandbox(F&& f) {
  CoreSandbox sandbox;
  return f();
}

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
int all_cores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
  const unsigned n = std::thread::hardware_concurrency();
  return n > 0 ? static_cast<int>(n) : 1;
}

// --threads beyond the cores is clamped with a warning: the work is CPU-bound, so more threads are
// not faster, and each costs a stack (100000 cannot even be started).
int thread_count(int requested) {
  if (requested < 1) throw InputError("--threads must be >= 1");
  const int cores = all_cores();
  if (requested <= cores) return requested;
  std::cerr << "warning: --threads " << requested << ": using " << cores << ", the number of cores\n";
  return cores;
}

struct DecomposeArgs {
  std::string mesh, r, r_rel = "0.016", out = "out";
  bool oriented = false, reflections = false, exact_boundaries = false, json = false, png = false;
  bool carry = true;
  double tolerance = 0;
  bool tolerance_given = false;
  int threads = all_cores();
};

// r from --r, or from --r-rel relative to the bounding-box diagonal of `reference` (SPEC §1):
// r^2 exactly and the text the JSON records. (An empty --r was refused at parsing.)
void radius_options(const Scene& reference, const std::string& r, const std::string& r_rel, Rational* r2,
                    std::string* text, const std::string& rel_suffix = "") {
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
  Decomposition d = in_sandbox([&] { return decompose(s, o); });
  check_stop();
  std::vector<std::pair<std::string, std::string>> extra;
  if (a.exact_boundaries) extra.emplace_back("boundaries.json", d.boundaries_json + "\n");
  write_decomposition_files(d, a.out, extra);
  if (a.png) write_folder_png(a.out, iso_view(), a.out + "/tiles.png");  // iso view of the tiles just written
  print_summary(d, a.json);
  return 0;
}

// ---- voxel / compare / validate (issue 3) ----

struct VoxelArgs {
  std::string mesh, r, r_rel = "0.016", out = "out-voxel", h;
  int resolution = 0, threads = all_cores(), min_cubes = 32;
  bool resolution_given = false;
  bool no_merge = false, json = false, oriented = false, reflections = false, no_prune = false;
};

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
  Decomposition d = in_sandbox([&] { return voxel_decompose(s, o); });
  check_stop();
  write_decomposition_files(d, a.out);
  print_summary(d, a.json);
  return 0;
}

struct CompareArgs {
  std::string exact, other, csv;
  double k = 2;
};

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

struct ValidateArgs {
  std::string mesh, r, r_rel = "0.016", out = "out-validate", resolutions = "64,128,256,512", csv;
  int threads = all_cores();
  bool oriented = false, reflections = false, no_prune = false;  // both methods (pruning: voxel)
};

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
  Decomposition exact = in_sandbox([&] { return decompose(s, o); });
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
    Decomposition v = in_sandbox([&] { return voxel_decompose(s, voxel_options(s, va)); });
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

// ---- query / groups (issue 5 parts 3-4) ----

nlohmann::ordered_json motion_json(const Decomposition& d, int id) {
  const RigidMotion& m = d.motions.at(id);
  nlohmann::ordered_json j;
  j["id"] = id;
  nlohmann::ordered_json rot = nlohmann::ordered_json::array();
  for (int r = 0; r < 3; ++r)
    rot.push_back({to_string(m.R[3 * r]), to_string(m.R[3 * r + 1]), to_string(m.R[3 * r + 2])});
  j["rotation"] = rot;
  j["translation"] = {to_string(m.t.x), to_string(m.t.y), to_string(m.t.z)};
  return j;
}

std::string image_text(int i) { return i < 0 ? std::string("?") : std::to_string(i); }

struct QueryArgs {
  std::string dir, instances;
  int cls = -1;
  bool cls_given = false, json = false;
};

int cmd_query(const QueryArgs& a) {
  if (a.cls_given && a.cls < 0) throw InputError("--class must be a class id >= 0");
  if (a.instances.empty() == !a.cls_given) throw InputError("query needs exactly one of --instances LIST and --class K");
  require_file_in(a.dir, "decomposition.json");
  Decomposition d = read_decomposition(a.dir);
  if (a.cls_given) {
    std::vector<int> motions = class_motions(d, a.cls);
    const TileClass& c = d.classes[a.cls];
    if (a.json) {
      nlohmann::ordered_json j;
      j["class"] = c.id;
      j["kind"] = to_string(c.kind);
      j["instances"] = c.instances;
      j["motions"] = nlohmann::ordered_json::array();
      for (int m : motions) j["motions"].push_back(motion_json(d, m));
      if (c.kind != TileKind::Discrete) j["note"] = "slippable class: its F_o are infinite and not enumerated";
      std::cout << dump(j, 1) << "\n";
    } else {
      std::cout << "class " << c.id << " (" << to_string(c.kind) << "), " << c.instances.size() << " instances:";
      for (int i : c.instances) std::cout << " " << i;
      std::cout << "\n";
      if (c.kind != TileKind::Discrete) {
        std::cout << "slippable class: its F_o are infinite (continuous families), not enumerated\n";
      } else {
        std::cout << "motions in the union of F_o over the class: " << motions.size() << "\n";
        for (int m : motions) std::cout << "  motion " << m << ": " << motion_text(d.motions[m]) << "\n";
      }
    }
    return 0;
  }
  QueryResult q = partial_symmetries(d, parse_id_list(a.instances));
  if (a.json) {
    nlohmann::ordered_json j;
    j["instances"] = q.instances;
    j["motions"] = nlohmann::ordered_json::array();
    for (size_t k = 0; k < q.motions.size(); ++k) {
      nlohmann::ordered_json m = motion_json(d, q.motions[k]);
      m["images"] = q.images[k];  // images[j]: where this motion sends instances[j] (-1: unknown)
      j["motions"].push_back(m);
    }
    std::cout << dump(j, 1) << "\n";
  } else {
    std::cout << "instances:";
    for (int i : q.instances) std::cout << " " << i;
    std::cout << "\nmotions in the intersection of their F_o: " << q.motions.size() << "\n";
    for (size_t k = 0; k < q.motions.size(); ++k) {
      std::cout << "  motion " << q.motions[k] << ": " << motion_text(d.motions[q.motions[k]]) << "\n    ";
      for (size_t j = 0; j < q.instances.size(); ++j)
        std::cout << (j ? ", " : "") << q.instances[j] << " -> " << image_text(q.images[k][j]);
      std::cout << "\n";
    }
  }
  return 0;
}

int cmd_groups(const std::string& dir, bool as_json) {
  require_file_in(dir, "decomposition.json");
  Decomposition d = read_decomposition(dir);
  std::vector<ClassGroup> groups = permutation_groups(d);
  if (as_json) {
    nlohmann::ordered_json j = nlohmann::ordered_json::array();
    for (const ClassGroup& g : groups) {
      nlohmann::ordered_json o;
      o["class"] = g.cls;
      o["n"] = g.n;
      o["instances"] = g.instances;
      o["representative"] = g.representative;
      o["self_order"] = g.self_motions.size();
      o["self_motions"] = g.self_motions;
      o["self_generators"] = g.self_generators;
      o["structure"] = "G_tau wr S_n";
      o["order"] = g.order;
      o["unknown_images"] = g.unknown_images;
      o["consistent"] = g.consistent;
      if (!g.consistent) o["inconsistency"] = g.inconsistency;
      nlohmann::ordered_json gens = nlohmann::ordered_json::array();
      for (size_t k = 0; k < g.generators.size(); ++k)
        gens.push_back({{"kind", g.generator_kinds[k]}, {"permutation", g.generators[k]},
                        {"motions", g.generator_motions[k]}});
      o["generators"] = gens;
      j.push_back(o);
    }
    std::cout << dump(nlohmann::ordered_json{{"classes", j}}, 1) << "\n";
    return 0;
  }
  std::cout << "discrete classes: " << groups.size() << "\n";
  for (const ClassGroup& g : groups) {
    std::cout << "class " << g.cls << ": n = " << g.n << ", |G_tau| = " << g.self_motions.size()
              << " (representative instance " << g.representative << "), group G_tau wr S_n of order "
              << g.self_motions.size() << "^" << g.n << " * " << g.n << "! = " << g.order << "\n";
    if (!g.consistent)
      std::cout << "  warning: the recorded instance images are inconsistent (" << g.inconsistency
                << "): the group data of this class is not reliable\n";
    std::cout << "  G_tau motions:";
    for (int m : g.self_motions) std::cout << " " << m;
    std::cout << "\n  generators:\n";
    for (size_t k = 0; k < g.generators.size(); ++k) {
      std::cout << "    " << g.generator_kinds[k] << ":";
      for (size_t i = 0; i < g.instances.size(); ++i)
        if (g.generators[k][i] != g.instances[i] || g.generator_motions[k][i] != 0)
          std::cout << " " << g.instances[i] << "->" << g.generators[k][i] << " by motion "
                    << image_text(g.generator_motions[k][i]) << ";";
      std::cout << "\n";
    }
    for (int m : g.self_generators) std::cout << "    motion " << m << ": " << motion_text(d.motions[m]) << "\n";
  }
  return 0;
}

// ---- rules (issue 5 part 2) ----

int cmd_rules(const std::string& dir, std::string out, bool as_json) {
  require_file_in(dir, "decomposition.json");
  if (out.empty()) out = dir + "/rules.json";  // (an empty -o was refused at parsing)
  check_output_file(out, "-o");
  Decomposition d = read_decomposition(dir);
  AssemblyRules ar = assembly_rules(d);
  nlohmann::ordered_json j;
  j["format"] = "microtiles-rules/1";
  j["decomposition"] = dir;
  j["rules"] = nlohmann::ordered_json::array();
  for (size_t k = 0; k < ar.rules.size(); ++k) {
    const AssemblyRule& r = ar.rules[k];
    const TileAdjacency& rep = d.adjacency[r.representative];
    nlohmann::ordered_json o;
    o["id"] = k;
    o["classes"] = {r.class_a, r.class_b};
    o["kinds"] = {to_string(r.kind_a), to_string(r.kind_b)};
    o["count"] = r.occurrences.size();
    o["up_to_motions"] = r.up_to_motions;
    nlohmann::ordered_json occ = nlohmann::ordered_json::array();
    for (int e : r.occurrences) occ.push_back({d.adjacency[e].a, d.adjacency[e].b});
    o["occurrences"] = occ;
    nlohmann::ordered_json b;
    b["instances"] = {rep.a, rep.b};
    b["length"] = rep.length;
    b["polylines"] = rep.polylines;
    if (!rep.exact.empty()) b["exact"] = nlohmann::ordered_json::parse(rep.exact);
    o["border"] = b;
    j["rules"].push_back(o);
  }
  j["slippable"] = nlohmann::ordered_json::array();
  for (const SlippableBorders& sb : ar.slippable)
    j["slippable"].push_back({{"class", sb.cls}, {"kind", to_string(sb.kind)}, {"bordering_classes", sb.bordering_classes},
                              {"borders_itself", sb.borders_itself}, {"self_occurrences", sb.self_occurrences}});
  j["same_class_discrete_pairs"] = ar.same_class_discrete;
  j["unmatched_images"] = ar.unmatched;
  j["note"] = "rules with a discrete class are reduced up to motions of its F_o; rules between two slippable "
              "classes are class pairs (their F_o are continuous families, not enumerated)";
  check_stop();
  write_file_atomically(out, dump(j, 1) + "\n");
  if (as_json) {
    std::cout << dump(j) << "\n";
    return 0;
  }
  std::cout << "adjacent instance pairs: " << d.adjacency.size() << "\nassembly rules: " << ar.rules.size() << "\n";
  for (size_t k = 0; k < ar.rules.size(); ++k) {
    const AssemblyRule& r = ar.rules[k];
    const TileAdjacency& rep = d.adjacency[r.representative];
    std::cout << "  rule " << k << ": class " << r.class_a << " (" << to_string(r.kind_a) << ") - class " << r.class_b
              << " (" << to_string(r.kind_b) << "), " << r.occurrences.size() << " occurrence(s)"
              << (r.up_to_motions ? "" : " (class pair; slippable F_o not enumerated)") << "; e.g. instances "
              << rep.a << "-" << rep.b << ", border length " << rep.length << "\n";
  }
  for (const SlippableBorders& sb : ar.slippable) {
    std::cout << "  slippable class " << sb.cls << " (" << to_string(sb.kind) << ") borders classes";
    for (int c : sb.bordering_classes) std::cout << " " << c;
    if (sb.bordering_classes.empty()) std::cout << " (none)";
    std::cout << (sb.borders_itself ? "; borders itself (" + std::to_string(sb.self_occurrences) + " pairs): extendable" : "; does not border itself")
              << "\n";
  }
  if (ar.unmatched > 0) std::cout << "warning: " << ar.unmatched << " motion image(s) matched no recorded adjacency\n";
  std::cout << "wrote " << out << "\n";
  return 0;
}

// ---- similar (issue 5 part 1) ----

struct SimilarArgs {
  std::string a, b, r, r_rel = "0.016", out = "similar";
  bool oriented = false, reflections = false, json = false, png = true;
  int threads = all_cores();
};

nlohmann::ordered_json missing_json(const Similarity& s, const std::vector<MissingClass>& v) {
  nlohmann::ordered_json arr = nlohmann::ordered_json::array();
  for (const MissingClass& m : v) {
    nlohmann::ordered_json o;
    o["class"] = m.cls;
    o["kind"] = to_string(m.kind);
    o["instances"] = m.instances;
    nlohmann::ordered_json areas = nlohmann::ordered_json::array();
    for (int i : m.instances) areas.push_back(s.joint.instances[i].area);
    o["instance_areas"] = areas;
    o["area"] = m.area;
    arr.push_back(o);
  }
  return arr;
}

int cmd_similar(const SimilarArgs& a) {
  Options o;
  o.threads = thread_count(a.threads);
  check_output_dir(a.out, "-o");
  Scene A = Scene::load(a.a), B = Scene::load(a.b);
  check_stop();
  // --r-rel is relative to A's bounding-box diagonal: A is the reference shape, both directions use
  // the same r, and the joint scene's diagonal would depend on the arbitrary separating gap.
  radius_options(A, a.r, a.r_rel, &o.r2, &o.r_text, " of A's diagonal");
  o.oriented = a.oriented;
  o.reflections = a.reflections;
  Similarity s = in_sandbox([&] { return r_similarity(A, B, o); });
  check_stop();
  const Decomposition& d = s.joint;
  std::vector<int> highlight;
  for (const auto* v : {&s.missing_in_a, &s.missing_in_b})
    for (const MissingClass& m : *v) highlight.push_back(m.cls);
  const std::string note =
      "the theorem (paper Sec. 5) is stated for (r+eps)-neighbourhoods; this test is exact for r itself";
  const std::string moved = "B was moved by the exact translation [" + to_string(s.offset.x) + ", " +
                            to_string(s.offset.y) + ", " + to_string(s.offset.z) + "]: its bounding box starts " +
                            to_string(s.gap) + " > 2r beyond A's along x, so no r-ball meets both parts";
  nlohmann::ordered_json j;
  j["format"] = "microtiles-similarity/1";
  j["a"] = a.a;
  j["b"] = a.b;
  j["r"] = o.r_text;
  j["r2"] = to_string(o.r2);
  j["oriented"] = o.oriented;
  j["reflections"] = o.reflections;
  j["complete"] = d.complete;
  j["offset"] = {to_string(s.offset.x), to_string(s.offset.y), to_string(s.offset.z)};
  j["gap"] = to_string(s.gap);
  j["joint"] = moved;
  j["B_similar_to_A"] = s.b_in_a;  // B ≼ A
  j["A_similar_to_B"] = s.a_in_b;  // A ≼ B
  j["missing_in_A"] = missing_json(s, s.missing_in_a);  // classes of B that A lacks
  j["missing_in_B"] = missing_json(s, s.missing_in_b);  // classes of A that B lacks
  {
    std::vector<int> ia, ib;
    for (size_t i = 0; i < s.side.size(); ++i) (s.side[i] == 0 ? ia : ib).push_back(static_cast<int>(i));
    j["instances_of_A"] = ia;
    j["instances_of_B"] = ib;
  }
  j["note"] = note;
  write_decomposition_files(d, a.out, {{"similarity.json", dump(j, 1) + "\n"}});
  if (a.png) {
    RenderOptions ro = iso_view();
    ro.highlight_classes = highlight;  // the classes one side lacks; everything else is dimmed
    write_folder_png(a.out, ro, a.out + "/similar.png");
  }
  if (a.json) {
    std::cout << dump(j) << "\n";
    return 0;
  }
  auto yn = [](bool b) { return b ? "yes" : "no"; };
  std::cout << "A: " << a.a << " (" << s.triangles_a << " triangles)\nB: " << a.b << " (" << s.triangles_b
            << " triangles)\n"
            << "r: " << o.r_text << "  (r^2 = " << to_string(o.r2) << "), "
            << (o.oriented ? "oriented" : "unoriented (paper)") << " convention\n"
            << "joint decomposition: " << moved << "\n"
            << "  " << d.classes.size() << " classes, " << d.instances.size() << " instances"
            << (d.complete ? "" : " (INCOMPLETE decomposition)") << "\n"
            << "B r-similar to A (B <= A): " << yn(s.b_in_a) << "\n"
            << "A r-similar to B (A <= B): " << yn(s.a_in_b) << "\n";
  auto list = [&](const char* title, const std::vector<MissingClass>& v) {
    if (v.empty()) return;
    std::cout << title << "\n";
    for (const MissingClass& m : v) {
      std::cout << "  class " << m.cls << " (" << to_string(m.kind) << "), " << m.instances.size()
                << " instance(s), area " << m.area << ":";
      for (int i : m.instances) std::cout << " " << i;
      std::cout << "\n";
    }
  };
  list("classes of B that A lacks:", s.missing_in_a);
  list("classes of A that B lacks:", s.missing_in_b);
  std::cout << "note: " << note << "\n"
            << "wrote " << a.out << "/similarity.json, decomposition.json, tiles.ply"
            << (a.png ? ", similar.png (missing classes highlighted)" : "") << "\n";
  return 0;
}

struct RenderArgs {
  std::string input, out = "render.png", view, views, size = "1600x1200", color = "class";
  int highlight = -1;
  bool highlight_given = false;
};

int cmd_render(const RenderArgs& a) {
  RenderOptions ro;
  const auto wh = parse_size(a.size);
  ro.width = wh[0];
  ro.height = wh[1];
  ro.color = a.color;
  ro.highlight = a.highlight;
  if (a.highlight_given && a.highlight < 0) throw InputError("--highlight must be a class id >= 0");
  check_output_file(a.out, "-o");
  ro.views.clear();
  const std::string list = a.views.empty() ? (a.view.empty() ? std::string("iso") : a.view) : a.views;
  size_t start = 0;
  for (;;) {
    const size_t comma = list.find(',', start);
    ro.views.push_back(list.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  std::error_code ec;
  if (std::filesystem::is_directory(a.input, ec)) require_file_in(a.input, "tiles.ply");
  const TriangleSoup soup = load_render_input(a.input);
  if (a.highlight_given) {  // a class that is not there would dim everything: refused
    bool found = false;
    for (int c : soup.cls) found = found || c == a.highlight;
    for (const LegendEntry& e : soup.legend) found = found || e.cls == a.highlight;
    int classes = 0;
    for (int c : soup.cls) classes = std::max(classes, c + 1);
    for (const LegendEntry& e : soup.legend) classes = std::max(classes, e.cls + 1);
    if (classes == 0) throw InputError("--highlight: " + printable(a.input) + " is a plain mesh, without tile classes");
    if (!found)
      throw InputError("--highlight " + std::to_string(a.highlight) + ": no such class (the decomposition has classes 0.." +
                       std::to_string(classes - 1) + ")");
  }
  const Image im = render(soup, ro);
  check_stop();
  write_file_atomically(a.out, png_bytes(im));
  return 0;
}

// ---- verify: an independent pointwise check of DIR against MESH (src/analysis/verify.cpp) ----

struct VerifyArgs {
  std::string mesh, dir, margin, seed = "1";
  long long samples = 200;
  bool json = false, cross_check = false;
};

int cmd_verify(const VerifyArgs& a) {
  VerifyOptions o;
  o.samples = a.samples;
  // A decimal seed in [0, 2^64) (CLI11 would wrap "-1" silently).
  if (a.seed.empty() || a.seed.size() > 20 || a.seed.find_first_not_of("0123456789") != std::string::npos)
    throw InputError("bad --seed '" + a.seed + "': expected a non-negative integer");
  errno = 0;
  o.seed = std::strtoull(a.seed.c_str(), nullptr, 10);
  if (errno == ERANGE) throw InputError("bad --seed '" + a.seed + "': larger than 2^64 - 1");
  o.margin = a.margin;
  o.cross_check = a.cross_check;
  const VerifyReport r = verify_decomposition(a.mesh, a.dir, o);  // no CORE numbers: no sandbox
  write_verify_report(r, std::cout, a.json);
  return r.passed() ? 0 : 1;
}

// --r and --r-rel, mutually exclusive (SPEC §1 "Radius").
void add_radius_options(CLI::App* cmd, std::string& r, std::string& r_rel) {
  auto* r_opt = cmd->add_option("--r", r, "radius r (exact decimal or p/q)");
  cmd->add_option("--r-rel", r_rel, "radius relative to the bounding-box diagonal (default 0.016)")->excludes(r_opt);
}

// The subcommand named on the command line (before parsing), or null.
const CLI::App* named_subcommand(const CLI::App& app, int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; }))
      if (s->get_name() == argv[i]) return s;
  return nullptr;
}

// Flags take no value: CLI11 would read "--oriented=3" as true and "--json=0" as false.
void refuse_flag_values(const CLI::App* cmd, int argc, char** argv) {
  if (!cmd) return;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") break;
    const size_t eq = a.find('=');
    if (a.rfind("--", 0) != 0 || eq == std::string::npos) continue;
    for (const CLI::Option* o : cmd->get_options())
      if (o->get_expected_max() == 0 && o->check_lname(a.substr(2, eq - 2)))
        throw InputError(a.substr(0, eq) + " is a flag and takes no value (got '" + a + "')");
  }
}

// An empty value ("--r ''", "-o ''") is refused for every option: it would otherwise read as "not
// given" and the default would be used silently.
void refuse_empty_values(const CLI::App* cmd) {
  for (const CLI::Option* o : cmd->get_options()) {
    if (o->count() == 0 || o->get_expected_max() == 0) continue;  // flags
    for (const std::string& v : o->results())
      if (v.empty()) throw InputError(o->get_name() + ": empty value");
  }
}

// Library texts in our words.
std::string json_text(const nlohmann::json::exception& e) {
  const std::string w = e.what();
  const size_t at = w.find("] ");
  return w.rfind("[json.exception.", 0) == 0 && at != std::string::npos ? w.substr(at + 2) : w;
}

int run(int argc, char** argv);

}  // namespace

int main(int argc, char** argv) {
  install_signal_handlers();
  g_args.assign(argv, argv + argc);
  g_stderr = new HeldStderr;
  std::atexit(on_exit);
  int code = 0;
  std::string error;
  try {
    code = run(argc, argv);
    std::cout.flush();
    if (!std::cout || std::fflush(stdout) != 0 || std::ferror(stdout))
      throw OutputError("cannot write the standard output: " + reason(errno));
  } catch (const Interrupted&) {
    code = 128 + (g_signal ? int(g_signal) : SIGINT);
    error = "interrupted";
  } catch (const InputError& e) {
    code = 2;
    error = e.what();
  } catch (const OutputError& e) {
    code = 4;
    error = e.what();
  } catch (const std::filesystem::filesystem_error& e) {
    code = 2;
    error = "cannot access " + printable(e.path1().string()) + ": " + e.code().message();
  } catch (const std::bad_alloc&) {
    code = 4;
    error = "out of memory";
  } catch (const std::system_error& e) {
    if (e.code() == std::errc::resource_unavailable_try_again) {
      code = 4;
      error = "cannot start the worker threads (" + e.code().message() + "): try a smaller --threads";
    } else {
      code = 3;
      error = std::string("internal: ") + e.what();
    }
  } catch (const nlohmann::json::parse_error& e) {
    code = 2;
    error = "malformed JSON: " + json_text(e);
  } catch (const nlohmann::json::exception& e) {
    code = 3;
    error = "internal: " + json_text(e);
  } catch (const std::exception& e) {
    code = 3;
    error = std::string("internal: ") + e.what();
  } catch (...) {
    code = 3;
    error = "internal: unknown exception";
  }
  if (error.empty()) {
    g_stderr->release();
  } else {
    g_stderr->drop();
    write_stderr("error: " + one_line(error) + "\n");
  }
  return code;
}

namespace {

int run(int argc, char** argv) {
  CLI::App app{"microtiles: exact microtile decompositions of triangle meshes"};
  app.require_subcommand(1);
  std::string info_mesh;
  auto* info = app.add_subcommand("info", "print mesh statistics");
  info->add_option("MESH", info_mesh, "mesh file (OFF, OBJ, PLY, STL)")->required();

  DecomposeArgs da;
  auto* dec = app.add_subcommand("decompose", "compute the exact microtile decomposition");
  dec->add_option("MESH", da.mesh, "mesh file (OFF, OBJ, PLY, STL)")->required();
  add_radius_options(dec, da.r, da.r_rel);
  dec->add_flag("--oriented", da.oriented, "neighbourhoods carry the outward side");
  dec->add_flag("--reflections", da.reflections, "admit improper motions");
  dec->add_option("-o,--output", da.out, "output directory (default out)");
  auto* tol = dec->add_option("--tolerance", da.tolerance, "polyline tolerance of exported curves (default r/100)");
  dec->add_flag("--exact-boundaries", da.exact_boundaries, "write boundaries.json with exact arcs");
  dec->add_flag("!--no-carry", da.carry,
                "compute every sheet's cells instead of carrying them to congruent places (slower; the same "
                "decomposition up to instance numbering)");
  dec->add_flag("--json", da.json, "print the summary as JSON");
  dec->add_option("--threads", da.threads, "worker threads (default: all cores; at most that many are used)");
  dec->add_flag("--png", da.png, "also write tiles.png (iso view, 1200x900)");

  VoxelArgs va;
  auto* vox = app.add_subcommand("voxel", "the paper's voxel prototype (Sec. 8, App. B), same outputs");
  vox->add_option("MESH", va.mesh, "mesh file (OFF, OBJ, PLY, STL)")->required();
  add_radius_options(vox, va.r, va.r_rel);
  auto* vres = vox->add_option("--resolution", va.resolution, "h = diag/N (default 512, the paper's)");
  vox->add_option("--h", va.h, "cube side h (exact decimal or p/q)")->excludes(vres);
  vox->add_option("-o,--output", va.out, "output directory (default out-voxel)");
  vox->add_option("--threads", va.threads, "worker threads (default: all cores; at most that many are used)");
  vox->add_option("--min-class-cubes", va.min_cubes, "classes only for tiles of more cubes (default 32)");
  vox->add_flag("--no-merge", va.no_merge, "skip the App. B small-tile merge filter");
  vox->add_flag("--no-prune", va.no_prune, "keep every candidate motion (no App. B pruning)");
  vox->add_flag("--oriented", va.oriented, "neighbourhoods carry the outward side");
  vox->add_flag("--reflections", va.reflections, "admit improper motions");
  vox->add_flag("--json", va.json, "print the summary as JSON");

  CompareArgs ca;
  auto* cmp = app.add_subcommand("compare", "compare a decomposition with the exact one of the same mesh");
  cmp->add_option("EXACT_DIR", ca.exact, "output directory of 'decompose'")->required();
  cmp->add_option("OTHER_DIR", ca.other, "output directory of 'voxel' or another program (SPEC section 4)")->required();
  cmp->add_option("--csv", ca.csv, "also write the result as CSV");
  cmp->add_option("--k", ca.k, "misassigned within k*h of an exact border counts as discretisation (default 2)");

  ValidateArgs vla;
  auto* val = app.add_subcommand("validate", "exact once, voxel at several resolutions: convergence table");
  val->add_option("MESH", vla.mesh, "mesh file (OFF, OBJ, PLY, STL)")->required();
  add_radius_options(val, vla.r, vla.r_rel);
  val->add_option("--resolutions", vla.resolutions, "comma-separated N (default 64,128,256,512)");
  val->add_option("-o,--output", vla.out, "directory for the exact and voxel outputs (default out-validate)");
  val->add_option("--threads", vla.threads, "worker threads (default: all cores; at most that many are used)");
  val->add_option("--csv", vla.csv, "also write the table as CSV");
  val->add_flag("--oriented", vla.oriented, "both methods: neighbourhoods carry the outward side");
  val->add_flag("--reflections", vla.reflections, "both methods: admit improper motions");
  val->add_flag("--no-prune", vla.no_prune, "voxel: keep every candidate motion (no App. B pruning)");

  RenderArgs ra;
  auto* ren = app.add_subcommand("render", "draw a decomposition (DIR or tiles.ply) or a mesh as a PNG");
  ren->add_option("INPUT", ra.input, "decomposition directory, tiles.ply, or mesh file")->required();
  ren->add_option("-o,--output", ra.out, "output PNG (default render.png)");
  auto* view_opt = ren->add_option("--view", ra.view, "iso, front, back, top, bottom, side/right, left (default iso)");
  ren->add_option("--views", ra.views, "several views side by side, e.g. iso,top,front")->excludes(view_opt);
  ren->add_option("--size", ra.size, "WIDTHxHEIGHT of the whole sheet (default 1600x1200)");
  ren->add_option("--color", ra.color, "class, instance or kind (default class)");
  auto* hl = ren->add_option("--highlight", ra.highlight, "class id to keep; other classes are dimmed");

  QueryArgs qa;
  auto* qry = app.add_subcommand("query", "partial symmetries of a set of instances (intersection of F_o)");
  qry->add_option("DIR", qa.dir, "output directory of 'decompose'")->required();
  auto* qi = qry->add_option("--instances", qa.instances, "comma-separated discrete instance ids, e.g. 3,5,9");
  auto* qc = qry->add_option("--class", qa.cls, "list the instances of class K and the union of their F_o")->excludes(qi);
  qry->add_flag("--json", qa.json, "print JSON");

  std::string groups_dir;
  bool groups_json = false;
  auto* grp = app.add_subcommand("groups", "permutation groups of the discrete tile classes");
  grp->add_option("DIR", groups_dir, "output directory of 'decompose'")->required();
  grp->add_flag("--json", groups_json, "print JSON");

  std::string rules_dir, rules_out;
  bool rules_json = false;
  auto* rul = app.add_subcommand("rules", "assembly rules (Sec. 6): adjacent tile classes up to motions");
  rul->add_option("DIR", rules_dir, "output directory of 'decompose'")->required();
  rul->add_option("-o,--output", rules_out, "rules JSON file (default DIR/rules.json)");
  rul->add_flag("--json", rules_json, "print the rules JSON on stdout instead of the summary");

  SimilarArgs sa;
  auto* sim = app.add_subcommand("similar", "decide r-similarity of two meshes both ways (joint decomposition)");
  sim->add_option("A", sa.a, "first mesh")->required();
  sim->add_option("B", sa.b, "second mesh")->required();
  auto* sr = sim->add_option("--r", sa.r, "radius r (exact decimal or p/q)");
  sim->add_option("--r-rel", sa.r_rel, "radius relative to A's bounding-box diagonal (default 0.016)")->excludes(sr);
  sim->add_flag("--oriented", sa.oriented, "neighbourhoods carry the outward side");
  sim->add_flag("--reflections", sa.reflections, "admit improper motions");
  sim->add_option("-o,--output", sa.out, "output directory (default similar)");
  sim->add_option("--threads", sa.threads, "worker threads (default: all cores; at most that many are used)");
  sim->add_flag("!--no-png", sa.png, "do not write similar.png");
  sim->add_flag("--json", sa.json, "print similarity.json on stdout instead of the summary");

  VerifyArgs vfa;
  auto* vfy = app.add_subcommand("verify", "check a decomposition pointwise and exactly against SPEC section 1");
  vfy->add_option("MESH", vfa.mesh, "the mesh that was decomposed")->required();
  vfy->add_option("DIR", vfa.dir, "a directory with decomposition.json and tiles.ply")->required();
  vfy->add_option("--samples", vfa.samples, "sample points (default 200, at most 1000000)");
  vfy->add_option("--seed", vfa.seed, "random seed (default 1)");
  vfy->add_option("--margin", vfa.margin, "minimum distance to other instances' triangles (default r/20)");
  vfy->add_flag("--json", vfa.json, "print the report as JSON");
  vfy->add_flag("--cross-check", vfa.cross_check, "also decide P_T by polygon-set differences (self-test, slower)");


  refuse_flag_values(named_subcommand(app, argc, argv), argc, argv);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    const std::string msg = e.what();
    throw InputError(msg.substr(0, msg.find('\n')));
  }
  for (const CLI::App* cmd : app.get_subcommands()) refuse_empty_values(cmd);
  g_stderr->install();  // from here on warnings wait for the outcome
  da.tolerance_given = tol->count() > 0;
  va.resolution_given = vres->count() > 0;
  ra.highlight_given = hl->count() > 0;
  qa.cls_given = qc->count() > 0;
  if (*dec || *vox || *val || *sim || *cmp || *vfy) install_stop_handlers();
  if (*info) return cmd_info(info_mesh);
  if (*dec) return cmd_decompose(da);
  if (*ren) return cmd_render(ra);
  if (*qry) return cmd_query(qa);
  if (*grp) return cmd_groups(groups_dir, groups_json);
  if (*vox) return cmd_voxel(va);
  if (*cmp) return cmd_compare(ca);
  if (*val) return cmd_validate(vla);
  if (*sim) return cmd_similar(sa);
  if (*rul) return cmd_rules(rules_dir, rules_out, rules_json);
  if (*vfy) return cmd_verify(vfa);
  return 0;
}

}  // namespace
