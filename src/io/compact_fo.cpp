#include "io/compact_fo.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace microtiles {

CompactFo compact_fo(const Decomposition& d) {
  CompactFo c;
  c.canonical.assign(d.instances.size(), -1);
  for (const TileClass& k : d.classes) {
    if (k.kind != TileKind::Discrete || k.instances.empty()) continue;
    CompactClass cc;
    cc.cls = k.id;
    cc.representative = k.instances[0];
    const TileInstance& tau = d.instances[size_t(cc.representative)];
    for (size_t m = 0; m < tau.motions.size() && m < tau.images.size(); ++m) {
      const int to = tau.images[m];
      if (to == tau.id) cc.stabilizer.push_back(tau.motions[m]);
      if (to >= 0 && c.canonical[size_t(to)] < 0) c.canonical[size_t(to)] = tau.motions[m];  // motions sorted: the smallest
    }
    for (int i : k.instances)
      if (c.canonical[size_t(i)] < 0)
        throw std::logic_error("class " + std::to_string(k.id) + ": no motion of F_o(" + std::to_string(tau.id) +
                               ") maps it onto instance " + std::to_string(i));
    c.classes.push_back(std::move(cc));
  }
  return c;
}

std::vector<ExpandedMotion> expanded_fo(const Decomposition& d, const CompactFo& c, int instance) {
  std::vector<ExpandedMotion> out;
  const TileInstance& ti = d.instances[size_t(instance)];
  if (ti.kind != TileKind::Discrete) return out;
  const auto cls = std::find_if(c.classes.begin(), c.classes.end(), [&](const CompactClass& k) { return k.cls == ti.cls; });
  if (cls == c.classes.end()) return out;
  const RigidMotion Ci_inverse = d.motions[size_t(c.canonical[size_t(instance)])].inverse();
  for (int j : d.classes[size_t(ti.cls)].instances) {
    const RigidMotion& Cj = d.motions[size_t(c.canonical[size_t(j)])];
    for (int g : cls->stabilizer) out.push_back({Cj * d.motions[size_t(g)] * Ci_inverse, j});
  }
  std::sort(out.begin(), out.end(), [](const ExpandedMotion& a, const ExpandedMotion& b) { return a.motion < b.motion; });
  return out;
}

std::string check_compact_fo(const Decomposition& d, const CompactFo& c) {
  for (const TileInstance& ti : d.instances) {
    if (ti.kind != TileKind::Discrete) continue;
    std::vector<ExpandedMotion> listed;
    for (size_t m = 0; m < ti.motions.size(); ++m)
      listed.push_back({d.motions[size_t(ti.motions[m])], m < ti.images.size() ? ti.images[m] : -1});
    std::sort(listed.begin(), listed.end(), [](const ExpandedMotion& a, const ExpandedMotion& b) { return a.motion < b.motion; });
    const std::vector<ExpandedMotion> expanded = expanded_fo(d, c, ti.id);
    const std::string where = "instance " + std::to_string(ti.id) + ": ";
    if (expanded.size() != listed.size())
      return where + std::to_string(expanded.size()) + " motions from the compact form, " +
             std::to_string(listed.size()) + " listed";
    for (size_t k = 0; k < listed.size(); ++k) {
      if (expanded[k].motion != listed[k].motion) return where + "a motion of the compact form is not listed";
      if (expanded[k].image != listed[k].image)
        return where + "motion " + motion_text(listed[k].motion) + " maps it onto " + std::to_string(listed[k].image) +
               ", the compact form says " + std::to_string(expanded[k].image);
    }
  }
  return "";
}

}  // namespace microtiles
