// See entry_points.hpp.
#include "entry_points.hpp"

#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "microtiles/features.hpp"
#include "microtiles/rational.hpp"
#include "microtiles/scene.hpp"

namespace microtiles_fuzz {

using namespace microtiles;

const std::vector<std::string>& targets() {
  static const std::vector<std::string> t{"off",       "obj",      "ply",     "stl", "features",
                                          "decomposition", "tiles_ply", "rational"};
  return t;
}

namespace {

[[noreturn]] void invariant_broken(const std::string& what) {
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what.c_str());  // std::cerr is muted while fuzzing
  std::abort();
}

void rational(std::string_view text) {
  RationalParse why = RationalParse::Ok;
  auto q = parse_rational(text, {}, &why);
  const std::string problem = rational_problem(text);
  if (q.has_value() != (why == RationalParse::Ok) || q.has_value() != problem.empty())
    invariant_broken("parse_rational status disagrees with its result");
  if (!q) {
    // Out of range under the default limits may still parse under wider ones, never the reverse.
    if (why == RationalParse::Syntax && parse_rational(text, RationalLimits{100000, 1000}))
      invariant_broken("a syntax error parses under wider limits");
    throw InputError("number: " + problem);
  }
  // Exact: "p/q" of the value reads back as the same value (SPEC §4 interchange form).
  const std::string canonical = to_string(*q);
  auto back = parse_rational(canonical, RationalLimits{100000, 1000});
  if (!back || *back != *q) invariant_broken("to_string does not read back: " + canonical.substr(0, 80));
}

}  // namespace

Outcome run(const std::string& target, std::string_view bytes, std::string* message) {
  try {
    if (target == "off" || target == "obj" || target == "ply" || target == "stl") {
      // The extension only matters where the content does not tell (Scene::parse).
      const Scene s = Scene::parse(bytes, "fuzz." + target);
      if (s.triangles().empty()) invariant_broken("a scene without triangles was accepted");
      for (const auto& t : s.triangles())
        for (int v : t)
          if (v < 0 || v >= static_cast<int>(s.vertices().size())) invariant_broken("triangle index out of range");
    } else if (target == "features") {
      // Scene cleaning + features (planes, feature edges and lines) on a mesh of any format.
      const Scene s = Scene::parse(bytes, "fuzz");
      const Features f = extract_features(s);
      if (f.face_plane.size() != s.triangles().size()) invariant_broken("a triangle without a plane");
      for (int p : f.face_plane)
        if (p < 0 || p >= static_cast<int>(f.planes.size())) invariant_broken("plane index out of range");
      for (const auto& e : f.edges)
        for (int v : {e.a, e.b})
          if (v < 0 || v >= static_cast<int>(s.vertices().size())) invariant_broken("edge vertex out of range");
    } else if (target == "decomposition") {
      read_decomposition_text(bytes, "fuzz/decomposition.json");
    } else if (target == "tiles_ply") {
      TriangleSoup soup;
      read_tiles_ply_bytes(bytes, "fuzz/tiles.ply", soup);
      for (const auto& t : soup.triangles)
        for (int v : t)
          if (v < 0 || v >= static_cast<int>(soup.vertices.size())) invariant_broken("tiles.ply index out of range");
    } else if (target == "rational") {
      rational(bytes);
    } else {
      throw std::logic_error("unknown fuzz target '" + target + "'");
    }
  } catch (const InputError& e) {
    if (message) *message = e.what();
    return Outcome::Refused;
  } catch (const std::exception& e) {
    if (message) *message = e.what();
    return Outcome::Internal;
  } catch (...) {
    if (message) *message = "unknown exception";
    return Outcome::Internal;
  }
  return Outcome::Accepted;
}

}  // namespace microtiles_fuzz
