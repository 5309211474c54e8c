// The microtiles command line: a thin layer over the library (SPEC §4, §5).
//
// Exit codes: 0 success; 1 `verify` found a violation; 2 a user error (bad input, option
// or output target); 3 an internal error (a bug); 4 the system failed us (a write failed: disk full,
// I/O error, file too large; out of memory; worker threads could not be started); 130 / 143
// interrupted by SIGINT / SIGTERM. An error is one stderr line "error: ...", never preceded by
// warnings. Outputs are replaced only when complete (src/io/atomic_file.hpp).
#include "cli.hpp"

#include <functional>
#include <memory>

using namespace microtiles;
using namespace microtiles::cli;

namespace {

void add_radius_options(CLI::App* cmd, std::string& r, std::string& r_rel) {
  auto* r_opt = cmd->add_option("--r", r, "radius r (exact decimal or p/q)");
  cmd->add_option("--r-rel", r_rel, "radius relative to the bounding-box diagonal (default 0.016)")->excludes(r_opt);
}

// The conventions of SPEC §1 (default: unoriented neighbourhoods, proper motions only).
void add_convention_flags(CLI::App* cmd, bool& oriented, bool& reflections) {
  cmd->add_flag("--oriented", oriented, "neighbourhoods carry the outward side");
  cmd->add_flag("--reflections", reflections, "admit improper motions");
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

// A subcommand and what runs it once the command line is parsed. `stoppable`: long work that
// SIGINT / SIGTERM interrupt cleanly (src/util/cancel.hpp).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
  bool stoppable = false;
  std::shared_ptr<bool> verbose;  // long commands: --verbose (progress with diagnostics)
};

// Long work: interruptible, with progress on a terminal and --verbose.
Command long_command(CLI::App* cmd, std::function<int()> run) {
  auto verbose = std::make_shared<bool>(false);
  cmd->add_flag("--verbose", *verbose, "progress with the engine's diagnostic lines (also when stderr is no terminal)");
  return {cmd, std::move(run), true, verbose};
}

Command add_info(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("info", "print mesh statistics");
  cmd->add_option("MESH", *path, "mesh file (OFF, OBJ, PLY, STL)")->required();
  return {cmd, [path] { return cmd_info(*path); }};
}

Command add_decompose(CLI::App& app) {
  auto a = std::make_shared<DecomposeArgs>();
  auto* cmd = app.add_subcommand("decompose", "compute the exact microtile decomposition");
  cmd->add_option("MESH", a->mesh, "mesh file (OFF, OBJ, PLY, STL)")->required();
  add_radius_options(cmd, a->r, a->r_rel);
  add_convention_flags(cmd, a->oriented, a->reflections);
  cmd->add_option("-o,--output", a->out, "output directory (default out)");
  auto* tol = cmd->add_option("--tolerance", a->tolerance, "polyline tolerance of exported curves (default r/100)");
  cmd->add_flag("--exact-boundaries", a->exact_boundaries, "write boundaries.json with exact arcs");
  cmd->add_flag("--fo-lists", a->fo_lists,
                "also write every instance's full F_o and docking images (quadratic in repetition; as microtiles/1)");
  cmd->add_flag("!--no-carry", a->carry,
                "compute every sheet's cells instead of carrying them to congruent places (slower; the same "
                "decomposition up to instance numbering)");
  cmd->add_flag("--json", a->json, "print the summary as JSON");
  cmd->add_option("--threads", a->threads, "worker threads (default: all cores; at most that many are used)");
  cmd->add_flag("--png", a->png, "also write tiles.png (iso view, 1200x900)");
  cmd->add_flag("--view", a->view, "also write view.html, the page of 'microtiles view'");
  return long_command(cmd, [a, tol] {
    a->tolerance_given = tol->count() > 0;
    return cmd_decompose(*a);
  });
}

Command add_voxel(CLI::App& app) {
  auto a = std::make_shared<VoxelArgs>();
  auto* cmd = app.add_subcommand("voxel", "the paper's voxel prototype (Sec. 8, App. B), same outputs");
  cmd->add_option("MESH", a->mesh, "mesh file (OFF, OBJ, PLY, STL)")->required();
  add_radius_options(cmd, a->r, a->r_rel);
  auto* vres = cmd->add_option("--resolution", a->resolution, "h = diag/N (default 512, the paper's)");
  cmd->add_option("--h", a->h, "cube side h (exact decimal or p/q)")->excludes(vres);
  cmd->add_option("-o,--output", a->out, "output directory (default out-voxel)");
  cmd->add_option("--threads", a->threads, "worker threads (default: all cores; at most that many are used)");
  cmd->add_option("--min-class-cubes", a->min_cubes, "classes only for tiles of more cubes (default 32)");
  cmd->add_flag("--no-merge", a->no_merge, "skip the App. B small-tile merge filter");
  cmd->add_flag("--no-prune", a->no_prune, "keep every candidate motion (no App. B pruning)");
  add_convention_flags(cmd, a->oriented, a->reflections);
  cmd->add_flag("--json", a->json, "print the summary as JSON");
  cmd->add_flag("--view", a->view, "also write view.html, the page of 'microtiles view'");
  return long_command(cmd, [a, vres] {
    a->resolution_given = vres->count() > 0;
    return cmd_voxel(*a);
  });
}

Command add_compare(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  auto* cmd = app.add_subcommand("compare", "compare a decomposition with the exact one of the same mesh");
  cmd->add_option("EXACT_DIR", a->exact, "output directory of 'decompose'")->required();
  cmd->add_option("OTHER_DIR", a->other, "output directory of 'voxel' or another program (SPEC section 4)")->required();
  cmd->add_option("--csv", a->csv, "also write the result as CSV");
  cmd->add_option("--k", a->k, "misassigned within k*h of an exact border counts as discretisation (default 2)");
  return long_command(cmd, [a] { return cmd_compare(*a); });
}

Command add_validate(CLI::App& app) {
  auto a = std::make_shared<ValidateArgs>();
  auto* cmd = app.add_subcommand("validate", "exact once, voxel at several resolutions: convergence table");
  cmd->add_option("MESH", a->mesh, "mesh file (OFF, OBJ, PLY, STL)")->required();
  add_radius_options(cmd, a->r, a->r_rel);
  cmd->add_option("--resolutions", a->resolutions, "comma-separated N (default 64,128,256,512)");
  cmd->add_option("-o,--output", a->out, "directory for the exact and voxel outputs (default out-validate)");
  cmd->add_option("--threads", a->threads, "worker threads (default: all cores; at most that many are used)");
  cmd->add_option("--csv", a->csv, "also write the table as CSV");
  cmd->add_flag("--oriented", a->oriented, "both methods: neighbourhoods carry the outward side");
  cmd->add_flag("--reflections", a->reflections, "both methods: admit improper motions");
  cmd->add_flag("--no-prune", a->no_prune, "voxel: keep every candidate motion (no App. B pruning)");
  return long_command(cmd, [a] { return cmd_validate(*a); });
}

Command add_render(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  auto* cmd = app.add_subcommand("render", "draw a decomposition (DIR or tiles.ply) or a mesh as a PNG");
  cmd->add_option("INPUT", a->input, "decomposition directory, tiles.ply, or mesh file")->required();
  cmd->add_option("-o,--output", a->out, "output PNG (default render.png)");
  auto* view = cmd->add_option("--view", a->view, "iso, front, back, top, bottom, side/right, left (default iso)");
  cmd->add_option("--views", a->views, "several views side by side, e.g. iso,top,front")->excludes(view);
  cmd->add_option("--size", a->size, "WIDTHxHEIGHT of the whole sheet (default 1600x1200)");
  cmd->add_option("--color", a->color, "class, instance or kind (default class)");
  auto* hl = cmd->add_option("--highlight", a->highlight, "class id to keep; other classes are dimmed");
  return long_command(cmd, [a, hl] {
    a->highlight_given = hl->count() > 0;
    return cmd_render(*a);
  });
}

Command add_query(CLI::App& app) {
  auto a = std::make_shared<QueryArgs>();
  auto* cmd = app.add_subcommand("query", "partial symmetries of a set of instances (intersection of F_o)");
  cmd->add_option("DIR", a->dir, "output directory of 'decompose'")->required();
  auto* qi = cmd->add_option("--instances", a->instances, "comma-separated discrete instance ids, e.g. 3,5,9");
  auto* qc = cmd->add_option("--class", a->cls, "list the instances of class K and the union of their F_o")->excludes(qi);
  cmd->add_flag("--json", a->json, "print JSON");
  return long_command(cmd, [a, qc] {
    a->cls_given = qc->count() > 0;
    return cmd_query(*a);
  });
}

Command add_groups(CLI::App& app) {
  struct Args {
    std::string dir;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("groups", "permutation groups of the discrete tile classes");
  cmd->add_option("DIR", a->dir, "output directory of 'decompose'")->required();
  cmd->add_flag("--json", a->json, "print JSON");
  return long_command(cmd, [a] { return cmd_groups(a->dir, a->json); });
}

Command add_rules(CLI::App& app) {
  struct Args {
    std::string dir, out;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("rules", "assembly rules (Sec. 6): adjacent tile classes up to motions");
  cmd->add_option("DIR", a->dir, "output directory of 'decompose'")->required();
  cmd->add_option("-o,--output", a->out, "rules JSON file (default DIR/rules.json)");
  cmd->add_flag("--json", a->json, "print the rules JSON on stdout instead of the summary");
  return long_command(cmd, [a] { return cmd_rules(a->dir, a->out, a->json); });
}

Command add_similar(CLI::App& app) {
  auto a = std::make_shared<SimilarArgs>();
  auto* cmd = app.add_subcommand("similar", "decide r-similarity of two meshes both ways (joint decomposition)");
  cmd->add_option("A", a->a, "first mesh")->required();
  cmd->add_option("B", a->b, "second mesh")->required();
  auto* sr = cmd->add_option("--r", a->r, "radius r (exact decimal or p/q)");
  cmd->add_option("--r-rel", a->r_rel, "radius relative to A's bounding-box diagonal (default 0.016)")->excludes(sr);
  add_convention_flags(cmd, a->oriented, a->reflections);
  cmd->add_option("-o,--output", a->out, "output directory (default similar)");
  cmd->add_option("--threads", a->threads, "worker threads (default: all cores; at most that many are used)");
  cmd->add_flag("!--no-png", a->png, "do not write similar.png");
  cmd->add_flag("--json", a->json, "print similarity.json on stdout instead of the summary");
  return long_command(cmd, [a] { return cmd_similar(*a); });
}

Command add_verify(CLI::App& app) {
  auto a = std::make_shared<VerifyArgs>();
  auto* cmd = app.add_subcommand("verify", "check a decomposition pointwise and exactly against SPEC section 1");
  cmd->add_option("MESH", a->mesh, "the mesh that was decomposed")->required();
  cmd->add_option("DIR", a->dir, "a directory with decomposition.json and tiles.ply")->required();
  cmd->add_option("--samples", a->samples, "sample points (default 200, at most 1000000)");
  cmd->add_option("--seed", a->seed, "random seed (default 1)");
  cmd->add_option("--margin", a->margin, "minimum distance to other instances' triangles (default r/20)");
  cmd->add_flag("--json", a->json, "print the report as JSON");
  cmd->add_flag("--cross-check", a->cross_check, "also decide P_T by polygon-set differences (self-test, slower)");
  return long_command(cmd, [a] { return cmd_verify(*a); });
}

Command add_view(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  auto* cmd = add_view_command(app, *a);  // commands_view.cpp
  return {cmd, [a] { return cmd_view(*a); }};
}

int run(int argc, char** argv) {
  CLI::App app{"microtiles: exact microtile decompositions of triangle meshes"};
  app.require_subcommand(1);
  // In the order of --help.
  const std::vector<Command> commands{add_info(app),     add_decompose(app), add_voxel(app),  add_compare(app),
                                      add_validate(app), add_render(app),    add_query(app),  add_groups(app),
                                      add_rules(app),    add_similar(app),   add_verify(app), add_view(app)};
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
  for (const Command& c : commands) {
    if (!*c.app) continue;
    if (c.stoppable) install_stop_handlers();
    if (c.verbose) install_progress(*c.verbose);
    return c.run();
  }
  return 0;
}

}  // namespace
