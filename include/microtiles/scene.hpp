// The input scene: exact rational vertices and non-degenerate triangles (SPEC §1, §2.1).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "microtiles/rational.hpp"

namespace microtiles {

// Bad input (unreadable, truncated, NaN, bad index, empty...). The CLI prints what() on one line
// and exits with code 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Largest input file read (mesh, tiles.ply, decomposition.json): 1 GiB. Larger ones are refused
// before anything is read (memory follows the file's real size).
constexpr std::uint64_t kMaxInputBytes = std::uint64_t(1) << 30;

// The whole content of a regular file of at most kMaxInputBytes. A directory, FIFO, socket or
// device is refused before it is opened for reading (a FIFO would block, /dev/zero never ends);
// never reads more than the size the file had when opened. Throws InputError "PATH: ...".
std::string read_input_file(const std::string& path);

// At most `max_bytes` from the start of a regular file (format sniffing); "" for anything that is
// not a readable regular file (the reader that follows reports why).
std::string read_input_prefix(const std::string& path, std::size_t max_bytes);

class Scene {
 public:
  Scene() = default;  // no triangles
  // Reads OFF, OBJ, PLY (ASCII and binary little/big endian) or STL (ASCII and binary), chosen by
  // the file's content/extension. Polygons are triangulated; exactly equal vertices are merged;
  // zero-area triangles and repeats of a triangle are dropped and counted; where triangles meet
  // other than in a common vertex or edge, their planes are re-triangulated (the same point set;
  // src/io/conforming.hpp). Throws InputError.
  static Scene load(const std::string& path);

  // The same from the bytes of a file (load() = read_input_file + parse): `name` labels messages
  // and its extension picks the format when the content does not tell. path() is `name`.
  static Scene parse(std::string_view bytes, const std::string& name);

  // Builds a scene from raw data with the same cleaning as load(). Throws InputError when nothing
  // is left or an index is out of range.
  static Scene from_triangles(std::vector<Vec3> vertices, std::vector<std::array<int, 3>> triangles);

  const std::vector<Vec3>& vertices() const { return vertices_; }
  const std::vector<std::array<int, 3>>& triangles() const { return triangles_; }
  int dropped_degenerate() const { return dropped_degenerate_; }
  int dropped_duplicate() const { return dropped_duplicate_; }
  // Of those, the repeats with the opposite orientation, plus the triangles of a re-triangulated
  // plane lying on input triangles of both orientations (two-sided faces: refused under --oriented).
  int reversed_duplicate() const { return reversed_duplicate_; }
  // Planes re-triangulated to make the mesh conforming.
  int retriangulated_planes() const { return retriangulated_planes_; }
  const std::string& path() const { return path_; }

 private:
  // counts: dropped degenerate, dropped duplicate, reversed duplicate, re-triangulated planes.
  Scene(std::vector<Vec3> vertices, std::vector<std::array<int, 3>> triangles, const std::array<int, 4>& counts,
        std::string path);
  std::vector<Vec3> vertices_;
  std::vector<std::array<int, 3>> triangles_;
  int dropped_degenerate_ = 0;
  int dropped_duplicate_ = 0;
  int reversed_duplicate_ = 0;
  int retriangulated_planes_ = 0;
  std::string path_;
};

}  // namespace microtiles
