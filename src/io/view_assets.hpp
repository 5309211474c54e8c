// The parts of view.html, embedded at build time (cmake/embed_view_assets.cmake writes
// view_assets.cpp into the build folder): three.js and its OrbitControls as Debian's libjs-three
// ships them, and the viewer's own page, style and code (src/io/view/).
#pragma once
#include <string_view>

namespace microtiles::view_assets {

extern const std::string_view three_js;           // build/three.min.js
extern const std::string_view orbit_controls_js;  // examples/js/controls/OrbitControls.js
extern const std::string_view three_revision;     // THREE.REVISION of three_js, e.g. "111"
extern const std::string_view viewer_html;        // the page, with @@SLOTS@@ (src/io/view_html.cpp)
extern const std::string_view viewer_css;
extern const std::string_view viewer_js;

}  // namespace microtiles::view_assets
