// render and verify.
#include "cli.hpp"

namespace microtiles::cli {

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

}  // namespace microtiles::cli
