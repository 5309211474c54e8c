// The interchange outputs of SPEC §4: decomposition.json, tiles.ply, summaries.
#pragma once
#include <array>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "microtiles/decompose.hpp"

namespace microtiles {

// decomposition.json in format microtiles/2: F_o in compact form where the decomposition has it
// (TileClass::representative); fo_lists (--fo-lists) also writes every discrete instance's full
// F_o and images and every adjacency's docking images, as microtiles/1 did.
struct WriteOptions {
  bool fo_lists = false;
};
void write_json(const Decomposition& d, std::ostream& out, const WriteOptions& options = {});
// Tessellates every tile piece (constrained triangulation of its polyline loops) and writes a
// binary-free ASCII PLY with face properties instance, class, red, green, blue.
void write_ply(const Decomposition& d, std::ostream& out);
// The colour of a tile in tiles.ply (and in renders): planar grey, extrusion yellow, discrete
// classes from a fixed colour-blind-safe palette, extended deterministically by a hash.
std::array<unsigned char, 3> tile_colour(TileKind kind, int cls);
// Writing an output failed for a reason of the system (disk full, quota, I/O error, file too
// large); the CLI exits with code 4. A target that cannot be written at all (no such folder,
// permission, a folder in the way) is an InputError (exit 2).
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// DIR/tiles.ply, the `extra` files (name, content) and DIR/decomposition.json, each written to a
// temporary file in DIR and renamed into place only once all are complete and flushed:
// an interruption, a full disk or an exception leaves the previous files intact. Creates DIR.
// Throws InputError, OutputError, or Interrupted (src/util/cancel.hpp) before the first rename.
void write_decomposition_files(const Decomposition& d, const std::string& dir,
                               const std::vector<std::pair<std::string, std::string>>& extra = {},
                               const WriteOptions& options = {});

// boundaries.json (SPEC §4): Decomposition::boundaries, one line.
std::string boundaries_json(const Decomposition& d);

// The human summary printed on stdout (and its JSON form for --json).
void write_summary(const Decomposition& d, std::ostream& out);
void write_summary_json(const Decomposition& d, std::ostream& out);

}  // namespace microtiles
