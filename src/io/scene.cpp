// Scene (SPEC §2.1): a mesh file read (io/mesh_formats.cpp) and cleaned: polygons triangulated
// exactly, equal vertices merged, zero-area and duplicate triangles dropped, non-conforming planes
// re-triangulated (io/conforming.cpp).
#include "microtiles/scene.hpp"

#include "io/conforming.hpp"
#include "io/mesh_formats.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string_view>

namespace microtiles {

namespace {

[[noreturn]] void fail(const std::string& label, const std::string& msg) {
  throw InputError(label + ": " + msg);
}


// ---------------------------------------------------------------------------------------------
// Cleaning: merge, triangulate, drop degenerate triangles.

struct P2 {
  Rational u, v;
};

int orient2(const P2& a, const P2& b, const P2& c) {
  Rational d = (b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u);
  return sgn(d);
}

Rational orient2_value(const P2& a, const P2& b, const P2& c) {
  return (b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u);
}

bool on_segment(const P2& a, const P2& b, const P2& p) {  // p collinear with a, b
  return std::min(a.u, b.u) <= p.u && p.u <= std::max(a.u, b.u) && std::min(a.v, b.v) <= p.v &&
         p.v <= std::max(a.v, b.v);
}

bool segments_intersect(const P2& a, const P2& b, const P2& c, const P2& d) {  // closed segments
  // Bounding-box rejection first (comparisons only).
  if (std::max(a.u, b.u) < std::min(c.u, d.u) || std::max(c.u, d.u) < std::min(a.u, b.u) ||
      std::max(a.v, b.v) < std::min(c.v, d.v) || std::max(c.v, d.v) < std::min(a.v, b.v))
    return false;
  int o1 = orient2(a, b, c), o2 = orient2(a, b, d), o3 = orient2(c, d, a), o4 = orient2(c, d, b);
  if (o1 != o2 && o3 != o4 && o1 * o2 <= 0 && o3 * o4 <= 0) {
    if (o1 != 0 && o2 != 0 && o3 != 0 && o4 != 0) return true;
  }
  if (o1 == 0 && on_segment(a, b, c)) return true;
  if (o2 == 0 && on_segment(a, b, d)) return true;
  if (o3 == 0 && on_segment(c, d, a)) return true;
  if (o4 == 0 && on_segment(c, d, b)) return true;
  return o1 * o2 < 0 && o3 * o4 < 0;
}

class Cleaner {
 public:
  Cleaner(const std::string& label, const std::vector<Vec3>& verts) : label_(label), V_(verts) {}

  std::vector<std::array<int, 3>> tris;
  int dropped = 0;

  void emit(int a, int b, int c) {
    if (a == b || b == c || a == c || cross(V_[b] - V_[a], V_[c] - V_[a]).is_zero()) {
      ++dropped;
      return;
    }
    tris.push_back({a, b, c});
  }

  // poly: merged vertex ids in face order.
  void add_polygon(std::vector<int> q, std::size_t face) {
    face_ = face;
    remove_duplicates(q);
    if (q.size() < 3) {
      ++dropped;
      return;
    }
    if (q.size() == 3) {
      emit(q[0], q[1], q[2]);
      return;
    }
    const std::size_t n = q.size();
    Vec3 N;
    for (std::size_t i = 0; i < n; ++i) N = N + cross(V_[q[i]], V_[q[(i + 1) % n]]);
    if (N.is_zero()) {
      // Collinear (zero area) or self-overlapping / non-planar.
      Vec3 n0;
      for (std::size_t i = 1; i < n && n0.is_zero(); ++i)
        for (std::size_t j = i + 1; j < n && n0.is_zero(); ++j)
          n0 = cross(V_[q[i]] - V_[q[0]], V_[q[j]] - V_[q[0]]);
      if (n0.is_zero()) {
        ++dropped;
        return;
      }
      for (std::size_t i = 1; i < n; ++i)
        if (sgn(dot(n0, V_[q[i]] - V_[q[0]])) != 0) non_planar(n);
      fail(label_, where() + ": self-intersecting polygon (zero net area)");
    }
    for (std::size_t i = 1; i < n; ++i)
      if (sgn(dot(N, V_[q[i]] - V_[q[0]])) != 0) non_planar(n);

    // Project to the dominant axis plane, oriented so the polygon is counter-clockwise.
    int k = 0;
    for (int a = 1; a < 3; ++a)
      if (abs(N[a]) > abs(N[k])) k = a;
    int cu = (k + 1) % 3, cv = (k + 2) % 3;
    if (sgn(N[k]) < 0) std::swap(cu, cv);
    pts_.clear();
    ids_ = q;
    for (int id : q) pts_.push_back({V_[id][cu], V_[id][cv]});

    if (is_strictly_convex()) {
      for (std::size_t i = 1; i + 1 < n; ++i) emit(q[0], q[i], q[i + 1]);
      return;
    }
    check_simple();
    std::vector<int> ring(n);
    for (std::size_t i = 0; i < n; ++i) ring[i] = static_cast<int>(i);
    ear_clip(ring);
  }

 private:
  const std::string& label_;
  const std::vector<Vec3>& V_;
  std::size_t face_ = 0;
  std::vector<P2> pts_;   // projected polygon vertices (local index)
  std::vector<int> ids_;  // merged vertex id per local index

  std::string where() const { return "face " + std::to_string(face_); }
  [[noreturn]] void non_planar(std::size_t n) const {
    fail(label_, where() + ": non-planar polygon (" + std::to_string(n) + " vertices)");
  }

  static void dedupe_consecutive(std::vector<int>& q) {
    std::vector<int> r;
    r.reserve(q.size());
    for (int id : q)
      if (r.empty() || r.back() != id) r.push_back(id);
    while (r.size() > 1 && r.front() == r.back()) r.pop_back();
    q.swap(r);
  }

  // Removes repeated consecutive vertices and zero-width spikes (a, b, a).
  static void remove_duplicates(std::vector<int>& q) {
    dedupe_consecutive(q);
    bool changed = true;
    while (changed && q.size() >= 3) {
      changed = false;
      const std::size_t n = q.size();
      for (std::size_t i = 0; i < n; ++i) {
        if (q[(i + n - 1) % n] == q[(i + 1) % n]) {
          std::size_t j = (i + 1) % n;
          // erase the larger position first
          std::size_t hi = std::max(i, j), lo = std::min(i, j);
          q.erase(q.begin() + static_cast<std::ptrdiff_t>(hi));
          q.erase(q.begin() + static_cast<std::ptrdiff_t>(lo));
          dedupe_consecutive(q);
          changed = true;
          break;
        }
      }
    }
  }

  bool is_strictly_convex() const {
    const std::size_t n = pts_.size();
    for (std::size_t i = 0; i < n; ++i)
      if (orient2(pts_[(i + n - 1) % n], pts_[i], pts_[(i + 1) % n]) <= 0) return false;
    // All strict left turns: convex iff the edge directions wind once (dx, dy change sign <= 2x).
    for (int axis = 0; axis < 2; ++axis) {
      int first = 0, last = 0, changes = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const P2& a = pts_[i];
        const P2& b = pts_[(i + 1) % n];
        int s = axis == 0 ? sgn(b.u - a.u) : sgn(b.v - a.v);
        if (s == 0) continue;
        if (first == 0) first = s;
        else if (s != last) ++changes;
        last = s;
      }
      if (first != 0 && last != first) ++changes;
      if (changes > 2) return false;
    }
    return true;
  }

  // Simple-polygon test (only for polygons whose vertices are all distinct).
  void check_simple() const {
    const std::size_t n = pts_.size();
    std::vector<int> sorted(ids_);
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) return;  // touches itself
    if (n > 4096) return;  // too expensive; ear clipping still guards itself
    for (std::size_t i = 0; i < n; ++i) {
      const P2& a = pts_[(i + n - 1) % n];
      const P2& b = pts_[i];
      const P2& c = pts_[(i + 1) % n];
      if (orient2(a, b, c) == 0 && sgn((a.u - b.u) * (c.u - b.u) + (a.v - b.v) * (c.v - b.v)) > 0)
        fail(label_, where() + ": self-overlapping polygon edges");
    }
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 2; j < n; ++j) {
        if (i == 0 && j == n - 1) continue;  // adjacent through the wrap-around
        if (segments_intersect(pts_[i], pts_[i + 1], pts_[j], pts_[(j + 1) % n]))
          fail(label_, where() + ": self-intersecting polygon");
      }
  }

  bool in_closed_triangle(const P2& p, const P2& a, const P2& b, const P2& c) const {
    if (p.u < a.u && p.u < b.u && p.u < c.u) return false;
    if (p.u > a.u && p.u > b.u && p.u > c.u) return false;
    if (p.v < a.v && p.v < b.v && p.v < c.v) return false;
    if (p.v > a.v && p.v > b.v && p.v > c.v) return false;
    return orient2(a, b, p) >= 0 && orient2(b, c, p) >= 0 && orient2(c, a, p) >= 0;
  }

  // ring: local indices of a counter-clockwise simple polygon.
  void ear_clip(std::vector<int> ring) {
    std::size_t cursor = 0;
    while (ring.size() > 3) {
      const std::size_t m = ring.size();
      bool clipped = false;
      for (std::size_t step = 0; step < m; ++step) {
        const std::size_t t = (cursor + step) % m;
        const int a = ring[(t + m - 1) % m], b = ring[t], c = ring[(t + 1) % m];
        if (orient2(pts_[a], pts_[b], pts_[c]) <= 0) continue;
        bool ok = true;
        for (int r : ring) {
          if (ids_[r] == ids_[a] || ids_[r] == ids_[b] || ids_[r] == ids_[c]) continue;
          if (in_closed_triangle(pts_[r], pts_[a], pts_[b], pts_[c])) {
            ok = false;
            break;
          }
        }
        if (!ok) continue;
        emit(ids_[a], ids_[b], ids_[c]);
        ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(t));
        cursor = t == 0 ? 0 : t - 1;
        clipped = true;
        break;
      }
      if (!clipped) {
        split(ring);
        return;
      }
    }
    emit(ids_[ring[0]], ids_[ring[1]], ids_[ring[2]]);
  }

  // No ear found (collinear vertices block every ear): cut along a diagonal from the
  // lexicographically lowest vertex, which is strictly convex in a simple polygon.
  void split(const std::vector<int>& ring) {
    const std::size_t m = ring.size();
    std::size_t t = 0;
    for (std::size_t i = 1; i < m; ++i) {
      const P2& p = pts_[ring[i]];
      const P2& q = pts_[ring[t]];
      if (p.u < q.u || (p.u == q.u && p.v < q.v)) t = i;
    }
    const int a = ring[(t + m - 1) % m], v = ring[t], c = ring[(t + 1) % m];
    if (orient2(pts_[a], pts_[v], pts_[c]) <= 0)
      fail(label_, where() + ": cannot triangulate polygon (self-intersecting?)");
    std::size_t best = m;
    Rational best_val;
    for (std::size_t i = 0; i < m; ++i) {
      const int r = ring[i];
      if (ids_[r] == ids_[a] || ids_[r] == ids_[v] || ids_[r] == ids_[c]) continue;
      if (!in_closed_triangle(pts_[r], pts_[a], pts_[v], pts_[c])) continue;
      Rational val = orient2_value(pts_[c], pts_[a], pts_[r]);
      if (best == m || val > best_val) {
        best = i;
        best_val = val;
      }
    }
    if (best == m) {  // v is an ear after all
      std::vector<int> rest(ring);
      emit(ids_[a], ids_[v], ids_[c]);
      rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(t));
      ear_clip(rest);
      return;
    }
    std::vector<int> p1, p2;
    for (std::size_t i = t;; i = (i + 1) % m) {
      p1.push_back(ring[i]);
      if (i == best) break;
    }
    for (std::size_t i = best;; i = (i + 1) % m) {
      p2.push_back(ring[i]);
      if (i == t) break;
    }
    if (p1.size() < 3 || p2.size() < 3 || p1.size() >= m || p2.size() >= m)
      fail(label_, where() + ": cannot triangulate polygon (self-intersecting?)");
    ear_clip(p1);
    ear_clip(p2);
  }
};

struct Cleaned {
  std::vector<Vec3> verts;
  std::vector<std::array<int, 3>> tris;
  int dropped = 0;
  int duplicates = 0;
  int reversed = 0;  // of the duplicates, those with the opposite orientation
  int retriangulated = 0;  // planes made conforming
};

Cleaned build_scene(const std::string& label, std::vector<Vec3> raw_verts, const std::vector<long long>& idx,
                  const std::vector<std::size_t>& start, int pre_dropped, bool warn_with_label) {
  const long long nraw = static_cast<long long>(raw_verts.size());
  const std::size_t nfaces = start.empty() ? 0 : start.size() - 1;
  for (std::size_t f = 0; f < nfaces; ++f)
    for (std::size_t j = start[f]; j < start[f + 1]; ++j)
      if (idx[j] < 0 || idx[j] >= nraw)
        fail(label, "face " + std::to_string(f) + ": vertex index " + std::to_string(idx[j]) + " out of range (" +
                        std::to_string(nraw) + " vertices)");

  // Merge exactly equal vertices (first occurrence wins the id).
  std::vector<int> merged(raw_verts.size());
  std::vector<Vec3> uniq;
  {
    std::map<Vec3, int> seen;
    for (std::size_t i = 0; i < raw_verts.size(); ++i) {
      auto it = seen.find(raw_verts[i]);
      if (it == seen.end()) {
        int id = static_cast<int>(uniq.size());
        seen.emplace(raw_verts[i], id);
        uniq.push_back(std::move(raw_verts[i]));
        merged[i] = id;
      } else {
        merged[i] = it->second;
      }
    }
  }
  raw_verts.clear();

  Cleaner cl(label, uniq);
  cl.dropped = pre_dropped;
  std::vector<int> poly;
  for (std::size_t f = 0; f < nfaces; ++f) {
    const std::size_t n = start[f + 1] - start[f];
    if (n == 3) {
      cl.emit(merged[static_cast<std::size_t>(idx[start[f]])], merged[static_cast<std::size_t>(idx[start[f] + 1])],
              merged[static_cast<std::size_t>(idx[start[f] + 2])]);
      continue;
    }
    poly.clear();
    for (std::size_t j = start[f]; j < start[f + 1]; ++j) poly.push_back(merged[static_cast<std::size_t>(idx[j])]);
    cl.add_polygon(poly, f);
  }

  // S is a set of triangles: a repeated one (the same three vertices in any order or orientation)
  // adds nothing to |S|, but counted twice it would turn its edges into non-manifold feature edges.
  // A reversed repeat is counted apart: under --oriented it would mean a two-sided face.
  int duplicates = 0, reversed = 0;
  {
    std::map<std::array<int, 3>, std::size_t> first;  // sorted vertices -> index in kept
    std::vector<std::array<int, 3>> kept;
    for (const auto& t : cl.tris) {
      std::array<int, 3> key = t;
      std::sort(key.begin(), key.end());
      auto [it, fresh] = first.emplace(key, kept.size());
      if (fresh) {
        kept.push_back(t);
        continue;
      }
      ++duplicates;
      const auto& k = kept[it->second];
      const bool same = (t[0] == k[0] && t[1] == k[1]) || (t[0] == k[1] && t[1] == k[2]) || (t[0] == k[2] && t[1] == k[0]);
      if (!same) ++reversed;
    }
    cl.tris = std::move(kept);
  }

  // Triangles meeting other than in a common vertex or edge are re-triangulated (same |S|).
  const ConformingStats conforming = make_conforming(uniq, cl.tris);
  if (conforming.planes > 0)
    std::cerr << "warning: re-triangulated " << conforming.planes
              << " plane(s) where triangles meet other than in a common vertex or edge (T-junctions, overlaps, crossings)"
              << (warn_with_label ? " in " + label : std::string()) << "\n";
  reversed += conforming.reversed;

  // Keep only referenced vertices, in their original order.
  std::vector<int> remap(uniq.size(), -1);
  for (const auto& t : cl.tris)
    for (int v : t) remap[static_cast<std::size_t>(v)] = 0;
  std::vector<Vec3> verts;
  int next = 0;
  for (std::size_t i = 0; i < uniq.size(); ++i)
    if (remap[i] == 0) {
      remap[i] = next++;
      verts.push_back(std::move(uniq[i]));
    }
  for (auto& t : cl.tris)
    for (int& v : t) v = remap[static_cast<std::size_t>(v)];

  // An empty result is an error of one line (the count goes into its message, not a warning).
  if (cl.tris.empty())
    fail(label, "no non-degenerate triangles (" + std::to_string(cl.dropped) + " degenerate dropped)");
  if (cl.dropped > 0)
    std::cerr << "warning: dropped " << cl.dropped << " degenerate triangle(s)"
              << (warn_with_label ? " in " + label : std::string()) << "\n";
  if (duplicates > 0)
    std::cerr << "warning: dropped " << duplicates << " duplicate triangle(s)"
              << (warn_with_label ? " in " + label : std::string()) << "\n";

  return Cleaned{std::move(verts), std::move(cl.tris), cl.dropped, duplicates, reversed, conforming.planes};
}

// What a path names when it is not a regular file, for messages.
std::string not_regular(mode_t mode) {
  if (S_ISDIR(mode)) return "is a directory";
  if (S_ISFIFO(mode)) return "is a FIFO (named pipe), not a regular file";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "is a device, not a regular file";
  if (S_ISSOCK(mode)) return "is a socket, not a regular file";
  return "is not a regular file";
}

std::string errno_text(int err) {
  if (err == ENOENT || err == ENOTDIR) return "no such file";
  if (err == EACCES || err == EPERM) return "permission denied";
  return std::error_code(err, std::generic_category()).message();
}

// Opens a regular file for reading: stat first (a FIFO, socket or device is never opened), then
// open without blocking and check again on the descriptor (the path may have changed in between).
int open_regular(const std::string& path, struct stat& st) {
  if (::stat(path.c_str(), &st) != 0) throw InputError(path + ": cannot open file (" + errno_text(errno) + ")");
  if (!S_ISREG(st.st_mode)) throw InputError(path + ": cannot read: " + not_regular(st.st_mode));
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) throw InputError(path + ": cannot open file (" + errno_text(errno) + ")");
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    const mode_t mode = st.st_mode;
    ::close(fd);
    throw InputError(path + ": cannot read: " + not_regular(mode));
  }
  return fd;
}

// Reads at most `n` bytes (fewer if the file is shorter now).
std::string read_fd(int fd, std::size_t n, const std::string& path) {
  std::string buf(n, '\0');
  std::size_t got = 0;
  while (got < n) {
    const ssize_t k = ::read(fd, &buf[got], n - got);
    if (k < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      throw InputError(path + ": read error (" + errno_text(err) + ")");
    }
    if (k == 0) break;
    got += static_cast<std::size_t>(k);
  }
  buf.resize(got);
  return buf;
}

}  // namespace

std::string read_input_file(const std::string& path) {
  struct stat st {};
  const int fd = open_regular(path, st);
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  if (size > kMaxInputBytes) {
    ::close(fd);
    throw InputError(path + ": too large (" + std::to_string(size) + " bytes; inputs are limited to " +
                     std::to_string(kMaxInputBytes >> 20) + " MiB)");
  }
  std::string buf = read_fd(fd, static_cast<std::size_t>(size), path);
  ::close(fd);
  return buf;
}

std::string read_input_prefix(const std::string& path, std::size_t max_bytes) {
  struct stat st {};
  int fd;
  try {
    fd = open_regular(path, st);
  } catch (const InputError&) {
    return {};
  }
  std::string buf;
  try {
    buf = read_fd(fd, std::min<uint64_t>(max_bytes, static_cast<uint64_t>(st.st_size)), path);
  } catch (const InputError&) {
    return {};  // read_fd closed it
  }
  ::close(fd);
  return buf;
}

Scene::Scene(std::vector<Vec3> vertices, std::vector<std::array<int, 3>> triangles, const std::array<int, 4>& counts,
             std::string path)
    : vertices_(std::move(vertices)),
      triangles_(std::move(triangles)),
      dropped_degenerate_(counts[0]),
      dropped_duplicate_(counts[1]),
      reversed_duplicate_(counts[2]),
      retriangulated_planes_(counts[3]),
      path_(std::move(path)) {}

Scene Scene::load(const std::string& path) {
  const std::string buf = read_input_file(path);
  return parse(buf, path);
}

Scene Scene::parse(std::string_view bytes, const std::string& path) {
  if (bytes.empty()) throw InputError(path + ": empty file");
  std::string_view data(bytes);
  if (data.size() >= 3 && static_cast<unsigned char>(data[0]) == 0xEF && static_cast<unsigned char>(data[1]) == 0xBB &&
      static_cast<unsigned char>(data[2]) == 0xBF)
    data.remove_prefix(3);

  RawMesh raw = read_mesh(data, path);
  Cleaned c = build_scene(path, std::move(raw.verts), raw.idx, raw.start, 0, true);
  return Scene(std::move(c.verts), std::move(c.tris), {c.dropped, c.duplicates, c.reversed, c.retriangulated}, path);
}

Scene Scene::from_triangles(std::vector<Vec3> vertices, std::vector<std::array<int, 3>> triangles) {
  const std::string label = "scene";
  std::vector<long long> idx;
  std::vector<std::size_t> start{0};
  idx.reserve(3 * triangles.size());
  start.reserve(triangles.size() + 1);
  const long long n = static_cast<long long>(vertices.size());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    for (int v : triangles[t]) {
      if (v < 0 || v >= n)
        fail(label, "triangle " + std::to_string(t) + ": vertex index " + std::to_string(v) + " out of range (" +
                        std::to_string(n) + " vertices)");
      idx.push_back(v);
    }
    start.push_back(idx.size());
  }
  triangles.clear();
  Cleaned c = build_scene(label, std::move(vertices), idx, start, 0, false);
  return Scene(std::move(c.verts), std::move(c.tris), {c.dropped, c.duplicates, c.reversed, c.retriangulated}, "");
}

}  // namespace microtiles

