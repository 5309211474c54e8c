// An independent checker of a decomposition written in the SPEC §4 format (ours, the voxel
// baseline's, another tool's): it samples points of tiles.ply and re-derives SPEC §1 at each of
// them pointwise and exactly (kind, P_T membership, completeness of F_o, classes), plus a global
// partition check. It shares no code with the engine's regions, erosion, overlay, carrying or
// candidate generation (src/analysis/verify.cpp says how each check is decided). No CGAL in this header.
#pragma once
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace microtiles {

struct VerifyOptions {
  long long samples = 200;  // sample points (1 .. kMaxVerifySamples)
  uint64_t seed = 1;        // deterministic RNG seed
  std::string margin;       // exact decimal or p/q; empty: r/20
  // Also decide every x ∈ P_T by polygon-set differences (slower) and throw std::logic_error
  // when the two exact routes disagree (a self-test of the checker).
  bool cross_check = false;
};

inline constexpr long long kMaxVerifySamples = 1000000;

// One of the checks of the brief / SPEC §1, counted per sample (partition: per item checked).
struct VerifyCount {
  long long checked = 0, passed = 0;
  long long failed() const { return checked - passed; }
};

// A disagreement at one sample (or one partition item). Exact values are written "p/q".
struct VerifyFailure {
  std::string check;              // kind | soundness | completeness | classes | partition
  long long sample = -1;          // sample index (-1: a partition item)
  std::vector<std::string> point; // x, exact
  int instance = -1;              // claimed instance of x
  std::string detail;             // what disagreed, one line
  std::vector<std::string> claimed, found;  // motions as exact matrices "R = [[..]], t = [..]"
  // Display only: distance (double) from x to the nearest tiles.ply triangle of another instance;
  // a disagreement close to a tile border of a voxel decomposition is discretisation, one far
  // from it is not. Negative when unknown.
  double other_instance_distance = -1;
};

struct VerifyReport {
  std::string mesh, dir, method, r2, margin2;
  bool oriented = false, reflections = false;
  long long samples_requested = 0, samples = 0, attempts = 0;
  long long rejected_outside = 0, rejected_margin = 0;  // resampled points
  VerifyCount kind, soundness, completeness, classes, partition;
  long long not_decidable = 0;     // discrete samples whose completeness needs an irrational rotation
  long long unassigned = 0;        // samples on "unassigned" voxel tiles (kind not checked)
  long long candidates = 0;        // rational candidate motions tested for completeness
  long long motions_tested = 0;    // P_T tests run (distinct (sample, motion) pairs)
  double area_scene = 0, area_instances = 0, area_tiles = 0;  // display
  std::vector<VerifyFailure> failures;  // worst first (farthest from another instance)
  long long failures_total = 0;         // failures before truncation of the list
  double seconds = 0;
  bool passed() const {
    return kind.failed() == 0 && soundness.failed() == 0 && completeness.failed() == 0 &&
           classes.failed() == 0 && partition.failed() == 0;
  }
};

// Loads MESH (Scene::load) and DIR/decomposition.json + DIR/tiles.ply, and runs the checks.
// Throws InputError on bad input (missing files, malformed JSON or PLY, bad options).
VerifyReport verify_decomposition(const std::string& mesh, const std::string& dir, const VerifyOptions& options);

// Human table (pass rates per check, worst offenders) or one JSON object.
void write_verify_report(const VerifyReport& report, std::ostream& out, bool json);

}  // namespace microtiles
