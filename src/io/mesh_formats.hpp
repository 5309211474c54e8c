// Mesh file formats (SPEC §2.1): the raw polygon mesh a file holds, before Scene's cleaning.
#pragma once
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "microtiles/rational.hpp"

namespace microtiles {

// Raw mesh: vertices as read and polygon faces with 0-based (not yet validated) indices.

struct RawMesh {
  std::vector<Vec3> verts;
  std::vector<long long> idx;
  std::vector<std::size_t> start{0};
  void add_index(long long i) { idx.push_back(i); }
  void end_face() { start.push_back(idx.size()); }
  std::size_t num_faces() const { return start.size() - 1; }
};


// The mesh in `data` (a whole file's bytes, any UTF-8 BOM removed; `path` names it in messages
// and gives the extension), recognised by its content first, then by its extension. Throws
// InputError.
RawMesh read_mesh(std::string_view data, const std::string& path);

}  // namespace microtiles
