// Exact tile borders (Options::exact_boundaries): every arc on a conic with rational coefficients
// in a plane chart, straight arcs also on their exact line (SPEC §4 boundaries.json). End points
// are algebraic; they are given as 20-digit decimal approximations for display and matching only.
#pragma once
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "microtiles/rational.hpp"

namespace microtiles {

// A chart of a plane: the point o + u ea + v eb (ea, eb orthogonal, not normalised).
struct ExactChart {
  Vec3 o, ea, eb;
};

// The line a u + b v + c + sign sqrt(root) = 0 (sign 0: rational, root 0).
struct ExactLine {
  Rational a, b, c, root;
  int sign = 0;
};

struct ExactArc {
  // c0 u² + c1 v² + c2 uv + c3 u + c4 v + c5 = 0; a straight arc's is its line, or the line pair
  // (a u + b v + c)² = root when its line is irrational.
  std::array<Rational, 6> conic;
  std::optional<ExactLine> line;  // straight arcs
  int orientation = 0;            // 0 straight; ±1 the sense of travel on the conic
  std::array<std::string, 2> source, target;  // (u, v), 20 significant digits ("d.ddd…e±x")
};

struct ExactLoop {
  bool outer = true;  // else a hole
  std::vector<ExactArc> arcs;
};

// One plane piece of an instance.
struct ExactPiece {
  int instance = -1;
  int plane = -1;
  ExactChart chart;
  std::vector<ExactLoop> loops;
};

// One piece of the border two instances share: on a feature line p + t d (t in [t0, t1]) or as
// arcs in the chart of a plane.
struct ExactBorder {
  bool on_line = false;
  Vec3 p, d;                   // on_line
  std::array<std::string, 2> t;  // on_line: t0, t1 (20 significant digits)
  ExactChart chart;            // otherwise
  std::vector<ExactArc> arcs;  // otherwise
};

}  // namespace microtiles
