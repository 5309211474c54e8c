// The microtiles command line: a thin layer over the library (SPEC §4, §5).
//
// Exit codes: 0 success; 1 `verify` found a violation; 2 a user error (bad input, option
// or output target); 3 an internal error (a bug); 4 the system failed us (a write failed: disk full,
// I/O error, file too large; out of memory; worker threads could not be started); 130 / 143
// interrupted by SIGINT / SIGTERM. An error is one stderr line "error: ...", never preceded by
// warnings. Outputs are replaced only when complete (src/io/atomic_file.hpp).
#include "cli.hpp"

using namespace microtiles;
using namespace microtiles::cli;

namespace {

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
