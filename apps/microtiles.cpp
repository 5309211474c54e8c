// The microtiles command line: a thin layer over the library (SPEC §4, §5).
#include <CLI/CLI.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "microtiles/decompose.hpp"
#include "microtiles/export.hpp"
#include "microtiles/features.hpp"

using namespace microtiles;

namespace {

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
            << "dropped degenerate: " << s.dropped_degenerate() << "\n";
  return 0;
}

struct DecomposeArgs {
  std::string mesh, r, r_rel = "0.016", out = "out";
  bool oriented = false, reflections = false, exact_boundaries = false, json = false;
  double tolerance = 0;
  int threads = 1;
};

int cmd_decompose(const DecomposeArgs& a) {
  Scene s = Scene::load(a.mesh);
  Options o;
  if (!a.r.empty()) {
    o.r2 = radius_squared(a.r);
    o.r_text = a.r;
  } else {
    o.r2 = radius_squared_relative(a.r_rel, extract_features(s).diag2);
    o.r_text = "rel:" + a.r_rel;
  }
  if (a.tolerance < 0 || !(a.tolerance == a.tolerance)) throw InputError("--tolerance must be >= 0");
  if (a.threads < 1) throw InputError("--threads must be >= 1");
  o.oriented = a.oriented;
  o.reflections = a.reflections;
  o.tolerance = a.tolerance;
  o.exact_boundaries = a.exact_boundaries;
  o.threads = a.threads;
  Decomposition d = decompose(s, o);
  std::filesystem::create_directories(a.out);
  {
    std::ofstream js(a.out + "/decomposition.json");
    write_json(d, js);
  }
  {
    std::ofstream ply(a.out + "/tiles.ply");
    write_ply(d, ply);
  }
  if (a.exact_boundaries) {
    std::ofstream b(a.out + "/boundaries.json");
    b << d.boundaries_json << "\n";
  }
  if (a.json)
    write_summary_json(d, std::cout);
  else
    write_summary(d, std::cout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"microtiles: exact microtile decompositions of triangle meshes"};
  app.require_subcommand(1);
  std::string info_mesh;
  auto* info = app.add_subcommand("info", "print mesh statistics");
  info->add_option("MESH", info_mesh, "mesh file (OFF, OBJ, PLY, STL)")->required();

  DecomposeArgs da;
  auto* dec = app.add_subcommand("decompose", "compute the exact microtile decomposition");
  dec->add_option("MESH", da.mesh, "mesh file (OFF, OBJ, PLY, STL)")->required();
  auto* r_opt = dec->add_option("--r", da.r, "radius r (exact decimal or p/q)");
  dec->add_option("--r-rel", da.r_rel, "radius relative to the bounding-box diagonal (default 0.016)")
      ->excludes(r_opt);
  dec->add_flag("--oriented", da.oriented, "neighbourhoods carry the outward side");
  dec->add_flag("--reflections", da.reflections, "admit improper motions");
  dec->add_option("-o,--output", da.out, "output directory (default out)");
  dec->add_option("--tolerance", da.tolerance, "polyline tolerance of exported curves (default r/100)");
  dec->add_flag("--exact-boundaries", da.exact_boundaries, "write boundaries.json with exact arcs");
  dec->add_flag("--json", da.json, "print the summary as JSON");
  dec->add_option("--threads", da.threads, "worker threads");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string msg = e.what();
    std::cerr << "error: " << msg.substr(0, msg.find('\n')) << "\n";
    return 2;
  }
  try {
    if (*info) return cmd_info(info_mesh);
    if (*dec) return cmd_decompose(da);
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: internal: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
