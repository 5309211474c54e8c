// Headless pictures of decompositions and meshes: a small deterministic software
// rasterizer (orthographic camera, z-buffer, Lambert shading with a fixed camera-space light, dark
// tile borders and outline, supersampling anti-aliasing) and a PNG writer (stb_image_write).
// Nothing here needs CGAL, a GPU or a display; the same input gives a byte-identical PNG.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace microtiles {

struct Decomposition;

using RGB8 = std::array<uint8_t, 3>;

// What `microtiles render` understands. Invalid values throw InputError from render().
struct RenderOptions {
  std::vector<std::string> views{"iso"};  // iso, front, back, top, bottom, side (= right), left
  int width = 1600, height = 1200;        // the whole sheet, legend included
  std::string color = "class";            // class | instance | kind
  int highlight = -1;                     // class id to keep; every other class is dimmed (-1: none)
  std::vector<int> highlight_classes;     // more classes to keep (dimming applies when either is set)
  int supersample = 3;                    // samples per pixel along each axis (1..8)
  bool legend = true;                     // draw the legend strip when the soup has legend entries
  RGB8 background{255, 255, 255};
};

// One line of the legend: a tile class of the decomposition.
struct LegendEntry {
  int cls = 0;
  std::string kind;  // planar | extrusion | discrete | unassigned
  int instances = 0;
  RGB8 rgb{160, 160, 160};  // the class colour (as carried by tiles.ply)
};

// Indexed triangles with per-triangle tile data. instance/cls are -1 for a plain mesh.
struct TriangleSoup {
  std::vector<std::array<double, 3>> vertices;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> instance, cls;  // one per triangle
  std::vector<RGB8> rgb;           // one per triangle (the class colour)
  std::vector<LegendEntry> legend;  // empty: no legend strip
};

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // row-major, top row first, 3 bytes per pixel
  int legend_x = 0;          // first column of the legend strip (== width when there is none)
  RGB8 at(int x, int y) const {
    const size_t i = 3 * (size_t(y) * size_t(width) + size_t(x));
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

// Parses "WxH" (e.g. "1600x1200"); throws InputError.
std::array<int, 2> parse_size(const std::string& text);

// Reads a decomposition directory (DIR/tiles.ply and, for the legend, DIR/decomposition.json), a
// tiles.ply file directly, or any mesh Scene::load reads (then grey, no legend). Throws InputError.
TriangleSoup load_render_input(const std::string& input);

// The tiles of a decomposition in memory, triangulated as tiles.ply has them (the same vertices,
// triangles and face tags), with the legend of its classes. Empty when `d` carries no tile
// geometry (read back from decomposition.json).
TriangleSoup tile_soup(const Decomposition& d);

// Renders the views side by side, with the legend strip on the right. Throws InputError.
Image render(const TriangleSoup& soup, const RenderOptions& options);

// Writes an RGB PNG (no metadata). Throws InputError when the file cannot be written.
void write_png(const Image& image, const std::string& out_png);

// load_render_input + render + write_png.
void render_png(const std::string& input, const RenderOptions& options, const std::string& out_png);

}  // namespace microtiles
