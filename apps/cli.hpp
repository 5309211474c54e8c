// The CLI's internals shared by its files: one-line messages and held warnings, signals, output
// helpers (cli_support.cpp), and the commands with their arguments (commands_*.cpp).
#pragma once
#include <csignal>
#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

// PNGs are encoded in memory and written by AtomicFile (stbi_write_png ignores fwrite errors).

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
#include "util/held_lines.hpp"
#include "util/cancel.hpp"

using namespace microtiles;

namespace microtiles::cli {

using nlohmann::ordered_json;

// ---- cli_support.cpp ----
extern std::vector<std::string> g_args;  // the command line: its paths are escaped wherever they appear
extern volatile std::sig_atomic_t g_signal;  // the signal that asked the engine to stop
std::string escape_args(std::string text);
std::string one_line(const std::string& msg);
std::string reason(int e);  // errno as text
void write_stderr(const std::string& s);

// std::cerr once installed: warnings are held until the outcome is known (an error line must not
// follow them). Progress is written to stderr directly (progress_line.cpp).
class HeldStderr : public HeldLines {
 public:
  void install() { std::cerr.rdbuf(this); }
  void release() {
    std::string text;
    for (const std::string& line : take()) text += line + "\n";
    write_stderr(escape_args(text));
  }
  void drop() { take(); }
  // CORE reports a fatal error as "CORE ERROR (file F, line L):MESSAGE" and calls exit(1).
  std::string core_error() {
    for (const std::string& line : peek()) {
      const size_t at = line.find("CORE ERROR");
      if (at == std::string::npos) continue;
      const size_t colon = line.find("):", at);
      return line.substr(colon == std::string::npos ? at : colon + 2);
    }
    return "";
  }
};

extern HeldStderr* g_stderr;
// progress_line.cpp: library progress on stderr (a terminal, --verbose or MICROTILES_PROGRESS=1).
void install_progress(bool verbose);
void on_exit();
void install_stop_handlers();
void install_signal_handlers();
void require_file_in(const std::string& dir, const std::string& name);
std::string png_bytes(const Image& im);
void write_folder_png(const std::string& dir, const RenderOptions& ro, const std::string& png);
std::string dump(const nlohmann::ordered_json& j, int indent = -1);
int all_cores();
int thread_count(int requested);

// ---- the commands' arguments (filled by run() in microtiles.cpp) ----
struct DecomposeArgs {
  std::string mesh, r, r_rel = "0.016", out = "out";
  bool oriented = false, reflections = false, exact_boundaries = false, json = false, png = false;
  bool fo_lists = false;  // --fo-lists: every instance's full F_o in decomposition.json
  bool carry = true;
  bool view = false;  // also write view.html (microtiles/view.hpp)
  double tolerance = 0;
  bool tolerance_given = false;
  int threads = all_cores();
};

struct VoxelArgs {
  std::string mesh, r, r_rel = "0.016", out = "out-voxel", h;
  int resolution = 0, threads = all_cores(), min_cubes = 32;
  bool resolution_given = false;
  bool no_merge = false, json = false, oriented = false, reflections = false, no_prune = false;
  bool view = false;  // also write view.html (microtiles/view.hpp)
};

struct CompareArgs {
  std::string exact, other, csv;
  double k = 2;
};

struct ValidateArgs {
  std::string mesh, r, r_rel = "0.016", out = "out-validate", resolutions = "64,128,256,512", csv;
  int threads = all_cores();
  bool oriented = false, reflections = false, no_prune = false;  // both methods (pruning: voxel)
};

struct QueryArgs {
  std::string dir, instances;
  int cls = -1;
  bool cls_given = false, json = false;
};

struct SimilarArgs {
  std::string a, b, r, r_rel = "0.016", out = "similar";
  bool oriented = false, reflections = false, json = false, png = true;
  int threads = all_cores();
};

struct RenderArgs {
  std::string input, out = "render.png", view, views, size = "1600x1200", color = "class";
  int highlight = -1;
  bool highlight_given = false;
};

struct VerifyArgs {
  std::string mesh, dir, margin, seed = "1";
  long long samples = 200;
  bool json = false, cross_check = false;
};

// ---- commands_decompose.cpp ----
// r from --r, or from --r-rel relative to the bounding-box diagonal of `reference` (SPEC §1):
// r^2 exactly and the text the JSON records.
void radius_options(const Scene& reference, const std::string& r, const std::string& r_rel, Rational* r2,
                    std::string* text, const std::string& rel_suffix = "");
RenderOptions iso_view();  // the picture decompose --png writes
int cmd_info(const std::string& path);
int cmd_decompose(const DecomposeArgs& a);
int cmd_voxel(VoxelArgs a);
int cmd_compare(const CompareArgs& a);
int cmd_validate(const ValidateArgs& a);
// ---- commands_queries.cpp ----
int cmd_query(const QueryArgs& a);
int cmd_groups(const std::string& dir, bool as_json);
int cmd_rules(const std::string& dir, std::string out, bool as_json);
int cmd_similar(const SimilarArgs& a);
// ---- commands_render.cpp ----
int cmd_render(const RenderArgs& a);
int cmd_verify(const VerifyArgs& a);
// ---- commands_view.cpp ----
struct ViewArgs {
  std::string dir, out, mesh;
};
CLI::App* add_view_command(CLI::App& app, ViewArgs& a);
int cmd_view(ViewArgs a);

}  // namespace microtiles::cli
