// An interactive page of a decomposition: one self-contained HTML file (three.js, the viewer's
// code and the data embedded) that a browser opens from disk, without a server or a network.
// Orbit, pan and zoom; colours by class, instance or kind; clicking a tile shows its data,
// highlights its class and lists its motions, each drawn as a moved copy of the tile.
#pragma once
#include <string>

#include "microtiles/decompose.hpp"

namespace microtiles {

// The version of three.js embedded in the pages (e.g. "r111").
std::string view_three_version();

// The page of a decomposition just computed from `scene` (decompose --view), from the same
// tessellation that tiles.ply gets; feature lines from the scene.
std::string view_html(const Decomposition& d, const Scene& scene);

// The page of the decomposition folder `dir` (decomposition.json and tiles.ply). Feature lines
// come from `mesh`, or when it is empty from the input the decomposition names, if that file is
// still there and has the decomposition's counts of triangles, planes and feature lines; otherwise
// only the tile borders are drawn and *note says why. Throws InputError for a missing or damaged
// folder, and for a `mesh` that is not the one decomposed.
std::string view_html_of_folder(const std::string& dir, const std::string& mesh = "", std::string* note = nullptr);

}  // namespace microtiles
