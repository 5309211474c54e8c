// See engine_common.hpp.
#include "engine_common.hpp"

#include <map>

namespace microtiles {

void number_classes(Decomposition& D, UnionFind& cuf) {
  std::map<int, int> class_of_root;
  for (auto& inst : D.instances) {
    const int r = cuf.find(inst.id);
    auto it = class_of_root.emplace(r, static_cast<int>(D.classes.size()));
    if (it.second) D.classes.push_back({it.first->second, inst.kind, {}});
    inst.cls = it.first->second;
    D.classes[inst.cls].instances.push_back(inst.id);
  }
}

void fill_scene_stats(Decomposition& D, const Scene& scene, const Features& F, const CandidateSet& C) {
  D.motions = C.motions;
  D.stats.triangles = static_cast<int>(scene.triangles().size());
  D.stats.vertices = static_cast<int>(scene.vertices().size());
  D.stats.planes = static_cast<int>(F.planes.size());
  D.stats.feature_edges = static_cast<int>(F.edges.size());
  D.stats.feature_lines = static_cast<int>(F.lines.size());
  D.stats.frames = C.frames;
  D.stats.candidates = C.alignments;
  D.stats.motions = static_cast<int>(C.motions.size());
}

}  // namespace microtiles
