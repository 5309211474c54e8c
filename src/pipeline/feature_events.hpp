// Event points of feature lines (SPEC §1, extrusion), shared by the exact engine and the voxel
// method (private header).
#pragma once
#include <vector>

#include "microtiles/features.hpp"

namespace microtiles {

// Per feature line: its two ends and every vertex on it where the adjacent faces change
// (plane and in-face direction; under `oriented` also the side), sorted and distinct.
std::vector<std::vector<Vec3>> feature_line_events(const Scene& scene, const Features& features, bool oriented);

}  // namespace microtiles
