// view: the interactive page of a decomposition folder (include/microtiles/view.hpp).
#include "cli.hpp"
#include "microtiles/view.hpp"

namespace microtiles::cli {

CLI::App* add_view_command(CLI::App& app, ViewArgs& a) {
  auto* cmd = app.add_subcommand("view", "write an interactive 3D page of a decomposition (one HTML file, no server)");
  cmd->add_option("DIR", a.dir, "output directory of 'decompose'")->required();
  cmd->add_option("-o,--output", a.out, "output HTML (default DIR/view.html)");
  cmd->add_option("--mesh", a.mesh, "the mesh decomposed, for its feature lines (default: the input DIR names)");
  return cmd;
}

int cmd_view(ViewArgs a) {
  require_file_in(a.dir, "decomposition.json");
  require_file_in(a.dir, "tiles.ply");
  if (a.out.empty()) a.out = a.dir + "/view.html";  // (an empty -o was refused at parsing)
  check_output_file(a.out, "-o");
  std::string note;
  const std::string html = view_html_of_folder(a.dir, a.mesh, &note);
  check_stop();
  write_file_atomically(a.out, html);
  if (!note.empty()) std::cerr << "note: " << note << "\n";
  return 0;
}

}  // namespace microtiles::cli
