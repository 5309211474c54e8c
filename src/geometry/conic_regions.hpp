// Exact regions of a plane bounded by conic arcs with rational coefficients (erosion borders, SPEC
// §2.5). Internal interface; CGAL's conic traits and CORE stay inside conic_regions.cpp.
#pragma once
#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "microtiles/boundaries.hpp"
#include "geometry/chart.hpp"
#include "microtiles/candidates.hpp"
#include "microtiles/motion.hpp"
#include "geometry/polygon_sets.hpp"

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

  // this \ near(chart, input, r2, lo, hi, reach), the same set, built lazily (slabs first, each
  // piece subtracted as it is built, until nothing is left): cheap when a few slabs cover it.
  void subtract_near(const PlaneChart& chart, const NearInput& input, const Rational& r2, const P2& lo, const P2& hi,
                     const Box3* reach = nullptr);

  // The region moved by (du, dv) in chart coordinates; exact (straight borders keep their exact
  // lines, conic arcs get the translated rational conic).
  ConicRegion translated(const Rational& du, const Rational& dv) const;
  // The region moved by the rigid motion T, from the chart `from` to the chart `to` (T must carry
  // the plane of `from` onto the plane of `to`); exact like translated().
  ConicRegion moved(const PlaneChart& from, const RigidMotion& T, const PlaneChart& to) const;

  // Forgets the recorded lines that no straight border lies on any more. Boolean operations keep
  // the lines of both operands, so regions built from many others carry long lists, which every
  // copy, move and join then pays for.
  void compact_lines();
  size_t line_count() const;  // the lines recorded (a superset of those its straight borders lie on)

  void join(const ConicRegion& o);
  // Joins many regions in one aggregated sweep (far cheaper than one join after the other).
  void join_all(const std::vector<const ConicRegion*>& parts);
  void intersect(const ConicRegion& o);
  void difference(const ConicRegion& o);
  bool do_intersect(const ConicRegion& o) const;
  bool empty() const;

  // A rational chart box holding the region (false when it is empty): certified enclosures of the
  // arc ends, and of the whole ellipse for a curved arc (its v-extent, bounded from above).
  bool outer_box(P2* lo, P2* hi) const;
  // Connected pieces (polygons with holes).
  std::vector<ConicRegion> components() const;
  // Area in chart units (double, display only).
  double chart_area() const;
  // Border loops of regions of one chart as polylines within roughly `tol` chart units,
  // [region][polygon][loop][point]; arcs that two of them share get the same points.
  static std::vector<std::vector<std::vector<std::vector<std::array<double, 2>>>>> polylines_of(
      const std::vector<const ConicRegion*>& regions, double tol);
  // The border as exact conic arcs (coefficients, orientation, endpoints), loop by loop.
  std::vector<ExactLoop> exact_boundary() const;

  // Parameter intervals t = (X - p) . d / |d|^2 of the border segments lying on the segment
  // [p, p + d] (3D, on the plane of `chart`), cut to 0 <= t <= 1; only those of positive length.
  // Intervals are kept exact and compared exactly by intervals_overlap().
  struct Interval;
  std::vector<std::shared_ptr<Interval>> border_on_line(const PlaneChart& chart, const Vec3& p,
                                                        const Vec3& d) const;
  // The exact range [lo, hi] of the chart coordinate u over the region (nullptr when empty), for
  // sweeps; compare with interval_lo_less / interval_ends_before.
  std::shared_ptr<Interval> u_range() const;
  // True when T maps up to three border vertices of this region (chart a) into the closure of
  // `other` (chart b).
  bool maps_into(const PlaneChart& a, const RigidMotion& T, const ConicRegion& other,
                 const PlaneChart& b) const;

 private:
  friend class SharedBorder;
  // (u, v) -> (m0 u + m1 v + du, m2 u + m3 v + dv) for an invertible M.
  ConicRegion mapped(const std::array<Rational, 4>& m, const Rational& du, const Rational& dv) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The interval [lo, hi] of rationals (lo <= hi).
std::shared_ptr<ConicRegion::Interval> rational_interval(const Rational& lo, const Rational& hi);
// Positive-length overlap of two border intervals.
bool intervals_overlap(const ConicRegion::Interval& a, const ConicRegion::Interval& b);
// a.lo < b.lo, and a.hi < b.lo (exact).
bool interval_lo_less(const ConicRegion::Interval& a, const ConicRegion::Interval& b);
bool interval_ends_before(const ConicRegion::Interval& a, const ConicRegion::Interval& b);
// Doubles lo <= the interval's ends <= hi (certified enclosures), for filters before exact tests.
std::pair<double, double> interval_bounds(const ConicRegion::Interval& a);

// The common border of two tiles (adjacency, Sec. 6 docking sites): exact pieces of positive
// length, either conic arcs in a sheet's chart (two regions of one sheet) or a parameter interval
// of a feature line (regions of two sheets meeting there). Decided exactly; doubles only in
// length() and polylines().
class SharedBorder {
 public:
  SharedBorder();
  ~SharedBorder();
  SharedBorder(const SharedBorder&) = delete;
  SharedBorder& operator=(const SharedBorder&) = delete;
  // Every common border arc of positive length of the closures of a and b (regions of the same
  // chart); nullptr when they share at most finitely many points.
  static std::unique_ptr<SharedBorder> of_regions(const ConicRegion& a, const ConicRegion& b, const PlaneChart& chart);
  // The same for every pair (i, j), i < j, of regions of one chart with group[i] != group[j], in
  // one sweep over all their border arcs (certified boxes first); the pairs that share a border,
  // in increasing order.
  struct Found {
    int i, j;
    std::unique_ptr<SharedBorder> border;
  };
  static std::vector<Found> among(const std::vector<const ConicRegion*>& regions, const std::vector<int>& group,
                                  const PlaneChart& chart);
  // The overlap of two border intervals of the line p + t d; nullptr unless of positive length.
  static std::unique_ptr<SharedBorder> of_intervals(const ConicRegion::Interval& a, const ConicRegion::Interval& b,
                                                    const Vec3& p, const Vec3& d);
  double length() const;  // 3D length (display only)
  std::vector<std::vector<std::array<double, 3>>> polylines(double tol) const;  // 3D
  ExactBorder exact() const;  // exact arcs (chart + conic coefficients) or the line interval
  // True when T maps an interior point of this border (the midpoint of its first piece, never an
  // endpoint) into the closure of `region` (on the plane of `chart`). Exact.
  bool maps_into(const RigidMotion& T, const ConicRegion& region, const PlaneChart& chart) const;

  // Whether T maps that same point onto `target`, decided on the supporting curves (no point
  // location): Yes only when it does. No when it does not, or when it lies on a curve of `target`
  // that crosses T's image of the site's curve there, which cannot happen where T maps the tile of
  // this border onto the tile of `target`. Unknown when the curves do not tell (an endpoint, or a
  // straight site moved onto the line where two planes meet): ask maps_into.
  enum class SiteVerdict { No, Yes, Unknown };
  SiteVerdict site_on(const RigidMotion& T, const SharedBorder& target) const;
  // T maps that point exactly onto the same point of `other`: then a question about T(other's
  // point) has the answer found for this one (docking images carried over within a class).
  bool site_maps_to(const RigidMotion& T, const SharedBorder& other) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace microtiles
