// Software rasterizer for decompositions and meshes. See render.hpp.
//
// Pipeline per view: orthographic camera framed on the soup's vertices; every triangle is scanned
// at `supersample`x the output resolution into a z-buffer that keeps the nearest triangle index per
// sample (ties: the earlier triangle wins, so the result is deterministic); each sample is then
// coloured (flat Lambert shading with a fixed camera-space light, two-sided), darkened where it lies
// on a tile border / the outline / a depth jump (or, lighter, on a crease), and box-filtered down.
// The legend strip is drawn at output resolution with a built-in 5x7 bitmap font.
#include "microtiles/render.hpp"

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string_view>

#include "microtiles/export.hpp"
#include "microtiles/scene.hpp"
#include "io/ply.hpp"
#include "io/colours.hpp"
#include "util/splitmix64.hpp"

namespace microtiles {

namespace {

namespace fs = std::filesystem;
using V3 = std::array<double, 3>;

using namespace colours;

RGB8 dimmed(RGB8 c) {  // --highlight: other classes fade towards a light grey
  RGB8 o;
  for (int i = 0; i < 3; ++i) o[i] = clamp8(0.25 * c[i] + 0.75 * 235.0);
  return o;
}

// ---------------------------------------------------------------------------------------------
// A 5x7 bitmap font: digits, a-z (upper case is drawn as lower case) and a few symbols. Each row is
// 5 bits, the most significant bit on the left.

struct Glyph {
  char c;
  uint8_t rows[7];
};
const Glyph kFont[] = {
    {' ', {0, 0, 0, 0, 0, 0, 0}},
    {'0', {0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110}},
    {'1', {0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'2', {0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111}},
    {'3', {0b11111, 0b00010, 0b00100, 0b00010, 0b00001, 0b10001, 0b01110}},
    {'4', {0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010}},
    {'5', {0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110}},
    {'6', {0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110}},
    {'7', {0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000}},
    {'8', {0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110}},
    {'9', {0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100}},
    {'a', {0b00000, 0b00000, 0b01110, 0b00001, 0b01111, 0b10001, 0b01111}},
    {'b', {0b10000, 0b10000, 0b10110, 0b11001, 0b10001, 0b10001, 0b11110}},
    {'c', {0b00000, 0b00000, 0b01110, 0b10000, 0b10000, 0b10001, 0b01110}},
    {'d', {0b00001, 0b00001, 0b01101, 0b10011, 0b10001, 0b10001, 0b01111}},
    {'e', {0b00000, 0b00000, 0b01110, 0b10001, 0b11111, 0b10000, 0b01110}},
    {'f', {0b00110, 0b01001, 0b01000, 0b11100, 0b01000, 0b01000, 0b01000}},
    {'g', {0b00000, 0b01111, 0b10001, 0b10001, 0b01111, 0b00001, 0b01110}},
    {'h', {0b10000, 0b10000, 0b10110, 0b11001, 0b10001, 0b10001, 0b10001}},
    {'i', {0b00100, 0b00000, 0b01100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'j', {0b00010, 0b00000, 0b00110, 0b00010, 0b00010, 0b10010, 0b01100}},
    {'k', {0b10000, 0b10000, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010}},
    {'l', {0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'m', {0b00000, 0b00000, 0b11010, 0b10101, 0b10101, 0b10001, 0b10001}},
    {'n', {0b00000, 0b00000, 0b10110, 0b11001, 0b10001, 0b10001, 0b10001}},
    {'o', {0b00000, 0b00000, 0b01110, 0b10001, 0b10001, 0b10001, 0b01110}},
    {'p', {0b00000, 0b00000, 0b11110, 0b10001, 0b11110, 0b10000, 0b10000}},
    {'q', {0b00000, 0b00000, 0b01101, 0b10011, 0b01111, 0b00001, 0b00001}},
    {'r', {0b00000, 0b00000, 0b10110, 0b11001, 0b10000, 0b10000, 0b10000}},
    {'s', {0b00000, 0b00000, 0b01110, 0b10000, 0b01110, 0b00001, 0b11110}},
    {'t', {0b01000, 0b01000, 0b11100, 0b01000, 0b01000, 0b01001, 0b00110}},
    {'u', {0b00000, 0b00000, 0b10001, 0b10001, 0b10001, 0b10011, 0b01101}},
    {'v', {0b00000, 0b00000, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100}},
    {'w', {0b00000, 0b00000, 0b10001, 0b10001, 0b10101, 0b10101, 0b01010}},
    {'x', {0b00000, 0b00000, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001}},
    {'y', {0b00000, 0b00000, 0b10001, 0b10001, 0b01111, 0b00001, 0b01110}},
    {'z', {0b00000, 0b00000, 0b11111, 0b00010, 0b00100, 0b01000, 0b11111}},
    {'-', {0b00000, 0b00000, 0b00000, 0b11111, 0b00000, 0b00000, 0b00000}},
    {'+', {0b00000, 0b00100, 0b00100, 0b11111, 0b00100, 0b00100, 0b00000}},
    {'=', {0b00000, 0b00000, 0b11111, 0b00000, 0b11111, 0b00000, 0b00000}},
    {'.', {0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b01100, 0b01100}},
    {',', {0b00000, 0b00000, 0b00000, 0b00000, 0b01100, 0b00100, 0b01000}},
    {':', {0b00000, 0b01100, 0b01100, 0b00000, 0b01100, 0b01100, 0b00000}},
    {'#', {0b01010, 0b01010, 0b11111, 0b01010, 0b11111, 0b01010, 0b01010}},
    {'(', {0b00010, 0b00100, 0b01000, 0b01000, 0b01000, 0b00100, 0b00010}},
    {')', {0b01000, 0b00100, 0b00010, 0b00010, 0b00010, 0b00100, 0b01000}},
    {'/', {0b00000, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b00000}},
    {'>', {0b01000, 0b00100, 0b00010, 0b00001, 0b00010, 0b00100, 0b01000}},
    {'_', {0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b11111}},
    {'?', {0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b00000, 0b00100}},
};

const Glyph& glyph(char c) {
  if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  for (const Glyph& g : kFont)
    if (g.c == c) return g;
  for (const Glyph& g : kFont)
    if (g.c == '?') return g;
  return kFont[0];
}

void fill_rect(Image& im, int x0, int y0, int w, int h, RGB8 c) {
  for (int y = std::max(0, y0); y < std::min(im.height, y0 + h); ++y)
    for (int x = std::max(0, x0); x < std::min(im.width, x0 + w); ++x) {
      const size_t i = 3 * (size_t(y) * size_t(im.width) + size_t(x));
      im.rgb[i] = c[0], im.rgb[i + 1] = c[1], im.rgb[i + 2] = c[2];
    }
}

// Draws text with its top-left corner at (x, y), each font pixel a k x k block; advance 6k.
void draw_text(Image& im, int x, int y, int k, const std::string& s, RGB8 c) {
  for (char ch : s) {
    const Glyph& g = glyph(ch);
    for (int r = 0; r < 7; ++r)
      for (int b = 0; b < 5; ++b)
        if (g.rows[r] & (1 << (4 - b))) fill_rect(im, x + b * k, y + r * k, k, k, c);
    x += 6 * k;
  }
}

// ---------------------------------------------------------------------------------------------
// Cameras.

V3 sub(V3 a, V3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(V3 a, V3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 cross(V3 a, V3 b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
V3 normalized(V3 a) {
  const double n = std::sqrt(dot(a, a));
  return n > 0 ? V3{a[0] / n, a[1] / n, a[2] / n} : a;
}

// Orthographic camera: `eye` points from the scene towards the viewer.
struct Camera {
  V3 right, up, eye;
};

Camera camera_for(const std::string& view) {
  V3 eye, up{0, 0, 1};
  if (view == "iso") eye = {-1, -2, 1.5};
  else if (view == "front") eye = {0, -1, 0};
  else if (view == "back") eye = {0, 1, 0};
  else if (view == "side" || view == "right") eye = {1, 0, 0};
  else if (view == "left") eye = {-1, 0, 0};
  else if (view == "top") eye = {0, 0, 1}, up = {0, 1, 0};
  else if (view == "bottom") eye = {0, 0, -1}, up = {0, 1, 0};
  else
    throw InputError("unknown view '" + view + "' (iso, front, back, top, bottom, side, left, right)");
  Camera c;
  c.eye = normalized(eye);
  c.right = normalized(cross(up, c.eye));  // top view: right = +x, up = +y
  c.up = cross(c.eye, c.right);
  return c;
}

// Light direction in camera coordinates (right, up, towards the viewer): from the upper left,
// mostly frontal. Unit length: (-2, 3, 6) / 7.
const V3 kLight{-2.0 / 7, 3.0 / 7, 6.0 / 7};
const double kAmbient = 0.5, kDiffuse = 0.5;

// Renders one view into the sheet's columns [x0, x0 + vw).
void render_view(const TriangleSoup& soup, const RenderOptions& o, const Camera& cam,
                 const std::vector<RGB8>& base, Image& im, int x0, int vw) {
  const int s = o.supersample;
  const int sw = vw * s, sh = im.height * s;
  const size_t nt = soup.triangles.size();

  // Camera-space vertices; framing on the extent of the referenced vertices.
  std::vector<V3> cv(soup.vertices.size());
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  std::vector<char> used(soup.vertices.size(), 0);
  for (const auto& t : soup.triangles)
    for (int i : t) used[size_t(i)] = 1;
  for (size_t i = 0; i < soup.vertices.size(); ++i) {
    const V3& p = soup.vertices[i];
    cv[i] = {dot(p, cam.right), dot(p, cam.up), dot(p, cam.eye)};
    if (!used[i]) continue;
    for (int a = 0; a < 2; ++a) lo[a] = std::min(lo[a], cv[i][a]), hi[a] = std::max(hi[a], cv[i][a]);
  }
  const double margin = 0.05;  // of the view's width/height on each side
  const double ex = hi[0] - lo[0], ey = hi[1] - lo[1];
  double scale = INFINITY;
  if (ex > 0) scale = std::min(scale, sw * (1 - 2 * margin) / ex);
  if (ey > 0) scale = std::min(scale, sh * (1 - 2 * margin) / ey);
  if (!std::isfinite(scale)) scale = 1;
  const double cx = (lo[0] + hi[0]) / 2, cy = (lo[1] + hi[1]) / 2;
  std::vector<std::array<double, 3>> sp(cv.size());  // sample space: x right, y down, depth
  double dmin = INFINITY, dmax = -INFINITY;
  for (size_t i = 0; i < cv.size(); ++i) {
    sp[i] = {sw / 2.0 + (cv[i][0] - cx) * scale, sh / 2.0 - (cv[i][1] - cy) * scale, cv[i][2]};
    if (used[i]) dmin = std::min(dmin, cv[i][2]), dmax = std::max(dmax, cv[i][2]);
  }
  // A depth jump larger than this between neighbouring samples is a silhouette.
  const double depth_jump = std::max(ex, std::max(ey, dmax - dmin)) * 0.01;

  // Per triangle: shaded colour, normal facing the viewer, border key.
  std::vector<RGB8> shade(nt);
  std::vector<V3> normal(nt);
  for (size_t t = 0; t < nt; ++t) {
    const auto& tr = soup.triangles[t];
    V3 n = normalized(cross(sub(cv[size_t(tr[1])], cv[size_t(tr[0])]), sub(cv[size_t(tr[2])], cv[size_t(tr[0])])));
    if (n[2] < 0) n = {-n[0], -n[1], -n[2]};  // two-sided
    normal[t] = n;
    const double f = kAmbient + kDiffuse * std::max(0.0, dot(n, kLight));
    for (int i = 0; i < 3; ++i) shade[t][i] = clamp8(base[t][i] * f);
  }

  // Z-buffer of triangle indices.
  std::vector<int32_t> id(size_t(sw) * size_t(sh), -1);
  std::vector<float> depth(size_t(sw) * size_t(sh), -std::numeric_limits<float>::infinity());
  for (size_t t = 0; t < nt; ++t) {
    const auto& tr = soup.triangles[t];
    const auto &a = sp[size_t(tr[0])], &b = sp[size_t(tr[1])], &c = sp[size_t(tr[2])];
    const double area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    if (!(std::fabs(area) > 1e-12)) continue;  // edge-on
    const double sg = area > 0 ? 1 : -1;
    const int xa = std::max(0, int(std::floor(std::min({a[0], b[0], c[0]}))));
    const int xb = std::min(sw - 1, int(std::ceil(std::max({a[0], b[0], c[0]}))));
    const int ya = std::max(0, int(std::floor(std::min({a[1], b[1], c[1]}))));
    const int yb = std::min(sh - 1, int(std::ceil(std::max({a[1], b[1], c[1]}))));
    for (int y = ya; y <= yb; ++y) {
      const double py = y + 0.5;
      for (int x = xa; x <= xb; ++x) {
        const double px = x + 0.5;
        const double w0 = sg * ((c[0] - b[0]) * (py - b[1]) - (c[1] - b[1]) * (px - b[0]));
        const double w1 = sg * ((a[0] - c[0]) * (py - c[1]) - (a[1] - c[1]) * (px - c[0]));
        const double w2 = sg * ((b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0]));
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float z = float((w0 * a[2] + w1 * b[2] + w2 * c[2]) / (w0 + w1 + w2));
        const size_t k = size_t(y) * size_t(sw) + size_t(x);
        if (z > depth[k]) depth[k] = z, id[k] = int32_t(t);
      }
    }
  }

  // Colour the samples and box-filter them down.
  const int r = std::max(1, (s + 1) / 2);  // border half-width in samples
  const double crease_cos = 0.94;          // ~20 degrees
  auto key = [&](int32_t t) { return t < 0 ? INT_MIN : soup.instance[size_t(t)]; };
  auto sample = [&](int x, int y, int ch_out[3]) {
    const size_t k = size_t(y) * size_t(sw) + size_t(x);
    const int32_t t = id[k];
    if (t < 0) {
      // Background next to the surface is part of the outline.
      bool edge = false;
      for (int d = 1; d <= r && !edge; ++d) {
        const int nx[4] = {x - d, x + d, x, x}, ny[4] = {y, y, y - d, y + d};
        for (int q = 0; q < 4 && !edge; ++q)
          if (nx[q] >= 0 && nx[q] < sw && ny[q] >= 0 && ny[q] < sh && id[size_t(ny[q]) * size_t(sw) + size_t(nx[q])] >= 0)
            edge = true;
      }
      const RGB8 c = edge ? kBorder : o.background;
      for (int i = 0; i < 3; ++i) ch_out[i] = c[i];
      return;
    }
    bool border = false, crease = false;
    const int kp = key(t);
    for (int d = 1; d <= r && !border; ++d) {
      const int nx[4] = {x - d, x + d, x, x}, ny[4] = {y, y, y - d, y + d};
      for (int q = 0; q < 4 && !border; ++q) {
        if (nx[q] < 0 || nx[q] >= sw || ny[q] < 0 || ny[q] >= sh) {
          border = true;
          break;
        }
        const size_t kq = size_t(ny[q]) * size_t(sw) + size_t(nx[q]);
        const int32_t u = id[kq];
        if (u == t) continue;
        if (key(u) != kp || std::fabs(double(depth[kq]) - double(depth[k])) > depth_jump * d) border = true;
        else if (dot(normal[size_t(t)], normal[size_t(u)]) < crease_cos) crease = true;
      }
    }
    RGB8 c = shade[size_t(t)];
    if (border) c = kBorder;
    else if (crease)
      for (int i = 0; i < 3; ++i) c[i] = clamp8(0.55 * c[i] + 0.45 * kBorder[i]);
    for (int i = 0; i < 3; ++i) ch_out[i] = c[i];
  };
  const int n = s * s;
  for (int py = 0; py < im.height; ++py)
    for (int px = 0; px < vw; ++px) {
      int sum[3] = {0, 0, 0};
      for (int dy = 0; dy < s; ++dy)
        for (int dx = 0; dx < s; ++dx) {
          int c[3];
          sample(px * s + dx, py * s + dy, c);
          for (int i = 0; i < 3; ++i) sum[i] += c[i];
        }
      const size_t o3 = 3 * (size_t(py) * size_t(im.width) + size_t(x0 + px));
      for (int i = 0; i < 3; ++i) im.rgb[o3 + size_t(i)] = uint8_t((sum[i] + n / 2) / n);
    }
}

std::string pad_left(const std::string& s, size_t w) { return s.size() >= w ? s : std::string(w - s.size(), ' ') + s; }
std::string pad_right(const std::string& s, size_t w) { return s.size() >= w ? s : s + std::string(w - s.size(), ' '); }

}  // namespace

// -----------------------------------------------------------------------------------------------

std::array<int, 2> parse_size(const std::string& text) {
  const size_t x = text.find_first_of("xX");
  auto num = [&](const std::string& s) {
    if (s.empty() || s.size() > 6 || s.find_first_not_of("0123456789") != std::string::npos)
      throw InputError("bad --size '" + text + "' (expected WIDTHxHEIGHT, e.g. 1600x1200)");
    return std::atoi(s.c_str());
  };
  if (x == std::string::npos) throw InputError("bad --size '" + text + "' (expected WIDTHxHEIGHT, e.g. 1600x1200)");
  const int w = num(text.substr(0, x)), h = num(text.substr(x + 1));
  if (w < 16 || h < 16 || w > 16384 || h > 16384)
    throw InputError("bad --size '" + text + "' (each side between 16 and 16384)");
  return {w, h};
}

Image render(const TriangleSoup& soup, const RenderOptions& o) {
  if (o.width < 16 || o.height < 16 || o.width > 16384 || o.height > 16384)
    throw InputError("bad image size " + std::to_string(o.width) + "x" + std::to_string(o.height));
  if (o.supersample < 1 || o.supersample > 8) throw InputError("supersample must be in 1..8");
  if (o.color != "class" && o.color != "instance" && o.color != "kind")
    throw InputError("unknown --color '" + o.color + "' (class, instance, kind)");
  if (o.views.empty()) throw InputError("no view given");
  std::vector<Camera> cams;
  for (const auto& v : o.views) cams.push_back(camera_for(v));
  const size_t nt = soup.triangles.size();
  if (soup.instance.size() != nt || soup.cls.size() != nt || soup.rgb.size() != nt)
    throw InputError("triangle soup: per-triangle arrays differ in size");
  for (const auto& t : soup.triangles)
    for (int i : t)
      if (i < 0 || size_t(i) >= soup.vertices.size()) throw InputError("triangle soup: index out of range");

  // Base colour per triangle.
  std::map<int, std::string> kind_of;
  for (const auto& e : soup.legend) kind_of[e.cls] = e.kind;
  auto colour_for = [&](int cls, int inst, RGB8 rgb) {
    auto it = kind_of.find(cls);
    const std::string kind = it == kind_of.end() ? std::string() : it->second;
    RGB8 c = rgb;
    if (kind == "unassigned") c = kUnassignedGrey;
    else if (o.color == "kind" && !kind.empty()) c = kind == "discrete" ? kDiscreteBlue : kind_colour(kind, cls);
    else if (o.color == "instance" && inst >= 0) {
      const size_t np = sizeof(kInstancePalette) / sizeof(kInstancePalette[0]);
      c = kInstancePalette[splitmix64(uint64_t(int64_t(inst))) % np];
    }
    const bool any = o.highlight >= 0 || !o.highlight_classes.empty();
    const bool kept = cls == o.highlight || std::find(o.highlight_classes.begin(), o.highlight_classes.end(), cls) !=
                                                o.highlight_classes.end();
    if (any && !kept) c = dimmed(c);
    return c;
  };
  std::vector<RGB8> base(nt);
  for (size_t t = 0; t < nt; ++t) base[t] = colour_for(soup.cls[t], soup.instance[t], soup.rgb[t]);

  Image im;
  im.width = o.width;
  im.height = o.height;
  im.rgb.assign(size_t(im.width) * size_t(im.height) * 3, 0);
  fill_rect(im, 0, 0, im.width, im.height, o.background);

  // Legend layout: rows of [swatch] id kind instances, in as many columns as needed.
  int legend_w = 0, k = 1, rows_per_col = 1, cols = 0;
  size_t shown = 0;
  const bool legend = o.legend && !soup.legend.empty();
  size_t idw = 2, kindw = 4, nw = 4;
  if (legend) {
    for (const auto& e : soup.legend) {
      idw = std::max(idw, std::to_string(e.cls).size());
      kindw = std::max(kindw, std::max<size_t>(1, e.kind.size()));
      nw = std::max(nw, std::to_string(e.instances).size());
    }
    const size_t chars = idw + 1 + kindw + 1 + nw;
    for (k = std::max(1, std::min(4, o.height / 400)); k >= 1; --k) {
      const int pad = 4 * k, row_h = 10 * k;
      const int col_w = 7 * k + 3 * k + int(chars) * 6 * k + pad;
      rows_per_col = std::max(1, (o.height - 2 * pad - row_h) / row_h);
      cols = int((soup.legend.size() + size_t(rows_per_col) - 1) / size_t(rows_per_col));
      const int max_cols = std::max(1, (o.width / 2 - pad) / col_w);
      shown = std::min(soup.legend.size(), size_t(max_cols) * size_t(rows_per_col));
      cols = std::min(cols, max_cols);
      legend_w = pad + cols * col_w;
      if (shown == soup.legend.size() || k == 1) break;
    }
    if (legend_w > o.width / 2) legend_w = 0;  // too small a sheet for any legend
  }
  im.legend_x = im.width - legend_w;

  const int nv = int(cams.size());
  const int vw = im.legend_x / nv;
  if (vw < 8) throw InputError("image too narrow for " + std::to_string(nv) + " views");
  for (int v = 0; v < nv; ++v) {
    const int w = v + 1 == nv ? im.legend_x - v * vw : vw;
    render_view(soup, o, cams[size_t(v)], base, im, v * vw, w);
    if (nv > 1) draw_text(im, v * vw + 4 * std::max(1, k), 4 * std::max(1, k), std::max(1, k), o.views[size_t(v)], kText);
  }

  if (legend_w > 0) {
    const int pad = 4 * k, row_h = 10 * k;
    const int col_w = 7 * k + 3 * k + int(idw + 1 + kindw + 1 + nw) * 6 * k + pad;
    const int lx = im.legend_x + pad;
    draw_text(im, lx + 10 * k, pad, k, pad_left("id", idw) + " " + pad_right("kind", kindw) + " " + pad_left("inst", nw), kText);
    for (size_t i = 0; i < shown; ++i) {
      const LegendEntry& e = soup.legend[i];
      const int c = int(i) / rows_per_col, rr = int(i) % rows_per_col;
      const int x = lx + c * col_w, y = pad + row_h * (rr + 1);
      RGB8 sw = colour_for(e.cls, -1, e.rgb);
      fill_rect(im, x - 1, y - 1, 7 * k + 2, 7 * k + 2, kBorder);
      fill_rect(im, x, y, 7 * k, 7 * k, sw);
      const std::string kind = e.kind.empty() ? "-" : e.kind;
      draw_text(im, x + 10 * k, y, k,
                pad_left(std::to_string(e.cls), idw) + " " + pad_right(kind, kindw) + " " +
                    pad_left(std::to_string(e.instances), nw),
                kText);
    }
    if (shown < soup.legend.size()) {
      const std::string more = "+" + std::to_string(soup.legend.size() - shown) + " more";
      draw_text(im, lx, o.height - pad - 7 * k, k, more, kText);
    }
  }
  return im;
}

void write_png(const Image& image, const std::string& out_png) {
  if (image.width <= 0 || image.height <= 0 || image.rgb.size() != size_t(image.width) * size_t(image.height) * 3)
    throw InputError("write_png: malformed image");
  if (!stbi_write_png(out_png.c_str(), image.width, image.height, 3, image.rgb.data(), image.width * 3))
    throw InputError("cannot write " + out_png);
}

void render_png(const std::string& input, const RenderOptions& options, const std::string& out_png) {
  write_png(render(load_render_input(input), options), out_png);
}

}  // namespace microtiles
