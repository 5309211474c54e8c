// Exact regions of a plane bounded by conic arcs with rational coefficients (erosion borders, SPEC
// §2.5). Internal interface; CGAL's conic traits and CORE stay inside conic_regions.cpp.
#pragma once
#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "chart.hpp"
#include "microtiles/candidates.hpp"
#include "microtiles/motion.hpp"
#include "polygon_sets.hpp"

namespace microtiles {

// What to take the open r-neighbourhood of: points (balls), segments (capsules) and flat triangles
// of which only the prism part tri x [-r, r] n is wanted (their border edges come as segments).
struct NearInput {
  std::vector<Vec3> points;
  std::vector<std::pair<Vec3, Vec3>> segments;
  std::vector<std::pair<Plane, std::array<Vec3, 3>>> prisms;
};

class ConicRegion {
 public:
  ConicRegion();
  ~ConicRegion();
  ConicRegion(const ConicRegion&);
  ConicRegion& operator=(const ConicRegion&);
  ConicRegion(ConicRegion&&) noexcept;
  ConicRegion& operator=(ConicRegion&&) noexcept;

  static ConicRegion from_rational(const RatPolygonSet& s);
  // {x in the plane of `chart`, inside the box [lo, hi] : dist(x, input) < r}, r^2 = r2.
  // With `reach`, only the part within r of that 3D box is wanted (balls farther are skipped).
  static ConicRegion near(const PlaneChart& chart, const NearInput& input, const Rational& r2,
                          const P2& lo, const P2& hi, const Box3* reach = nullptr);

  void join(const ConicRegion& o);
  void intersect(const ConicRegion& o);
  void difference(const ConicRegion& o);
  bool do_intersect(const ConicRegion& o) const;
  bool empty() const;

  // Connected pieces (polygons with holes).
  std::vector<ConicRegion> components() const;
  // Area in chart units (double, display only).
  double chart_area() const;
  // Border loops as polylines within roughly `tol` chart units: [polygon][loop][point].
  std::vector<std::vector<std::vector<std::array<double, 2>>>> polylines(double tol) const;
  // The border as exact conic arcs, as a JSON array (coefficients, orientation, endpoints).
  std::string exact_boundary_json() const;

  // Parameter intervals t = (X - p) . d / |d|^2 of the border segments lying on the line
  // p + t d (p, d in 3D on the plane of `chart`). Intervals are kept exact and compared exactly by
  // intervals_overlap().
  struct Interval;
  std::vector<std::shared_ptr<Interval>> border_on_line(const PlaneChart& chart, const Vec3& p,
                                                        const Vec3& d) const;
  // True when T maps up to three border vertices of this region (chart a) into the closure of
  // `other` (chart b).
  bool maps_into(const PlaneChart& a, const RigidMotion& T, const ConicRegion& other,
                 const PlaneChart& b) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Positive-length overlap of two border intervals.
bool intervals_overlap(const ConicRegion::Interval& a, const ConicRegion::Interval& b);

}  // namespace microtiles
