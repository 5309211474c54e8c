// r-similarity by a joint decomposition; see similar.hpp.
#include "microtiles/similar.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>
#include <string>

namespace microtiles {

namespace {

void bbox(const Scene& s, Vec3* lo, Vec3* hi) {
  const auto& V = s.vertices();
  if (V.empty()) throw InputError("empty scene");
  *lo = *hi = V[0];
  for (const Vec3& v : V)
    for (int k = 0; k < 3; ++k) {
      if (v[k] < (*lo)[k]) (*lo)[k] = v[k];
      if (v[k] > (*hi)[k]) (*hi)[k] = v[k];
    }
}

std::vector<MissingClass> missing(const Decomposition& d, const std::vector<int>& side, int has, int lacks) {
  std::vector<MissingClass> out;
  for (const TileClass& c : d.classes) {
    bool on_has = false, on_lacks = false;
    for (int i : c.instances) (side[i] == has ? on_has : on_lacks) = true;
    if (!on_has || on_lacks) continue;
    MissingClass m;
    m.cls = c.id;
    m.kind = c.kind;
    m.instances = c.instances;
    for (int i : c.instances) m.area += d.instances[i].area;
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace

Vec3 separating_offset(const Scene& a, const Scene& b, const Rational& r2, Rational* gap) {
  Vec3 alo, ahi, blo, bhi;
  bbox(a, &alo, &ahi);
  bbox(b, &blo, &bhi);
  // r <= max(1, r^2), so g = 2 max(1, r^2) + 1 > 2r: no open r-ball meets both parts.
  const Rational g = 2 * (r2 > 1 ? r2 : Rational(1)) + 1;
  if (gap) *gap = g;
  return {ahi.x + g - blo.x, alo.y - blo.y, alo.z - blo.z};
}

Scene joint_scene(const Scene& a, const Scene& b, const Vec3& offset) {
  std::vector<Vec3> V = a.vertices();
  std::vector<std::array<int, 3>> T = a.triangles();
  const int off = static_cast<int>(V.size());
  for (const Vec3& v : b.vertices()) V.push_back(v + offset);
  for (const auto& t : b.triangles()) T.push_back({t[0] + off, t[1] + off, t[2] + off});
  return Scene::from_triangles(std::move(V), std::move(T));
}

Similarity r_similarity(const Scene& a, const Scene& b, const Options& options) {
  Similarity s;
  s.offset = separating_offset(a, b, options.r2, &s.gap);
  s.triangles_a = static_cast<int>(a.triangles().size());
  s.triangles_b = static_cast<int>(b.triangles().size());
  Scene joint = joint_scene(a, b, s.offset);
  s.joint = decompose(joint, options);
  s.joint.input = a.path() + " + " + b.path() + " (moved)";

  // The side of an instance. Every tile lies in one part (a tile is connected over the surface and
  // the parts are disjoint), the part of the input face its closure meets (decided exactly by the
  // engine; the joint scene lists A's triangles first).
  s.side.assign(s.joint.instances.size(), -1);
  for (const TileInstance& inst : s.joint.instances) {
    if (inst.face < 0) throw std::logic_error("r_similarity: instance " + std::to_string(inst.id) + " has no face");
    s.side[inst.id] = inst.face < s.triangles_a ? 0 : 1;
  }
  s.missing_in_a = missing(s.joint, s.side, 1, 0);
  s.missing_in_b = missing(s.joint, s.side, 0, 1);
  s.b_in_a = s.missing_in_a.empty();
  s.a_in_b = s.missing_in_b.empty();
  return s;
}

}  // namespace microtiles
