// Example: decompose a mesh file and summarise its tile classes.
//
//   decompose_file MESH R
//
// MESH is an OFF, OBJ, PLY or STL file; R is the radius r as exact text ("0.25" or "1/4": it is
// parsed into a rational, never rounded through a double). Prints one line per class (id, kind,
// number of instances, total area), the totals, and the number of distinct motions in the
// instances' F_o sets. Shows Scene::load, radius_squared, decompose and how a Decomposition
// links classes to instances.
// Exit codes: 0 done, 2 bad input (one line "error: ..." on stderr), 3 internal error.
#include <exception>
#include <iostream>

#include "microtiles/decompose.hpp"
#include "microtiles/scene.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: " << argv[0] << " MESH R\n";
    return 2;
  }
  try {
    const microtiles::Scene scene = microtiles::Scene::load(argv[1]);
    microtiles::Options options;
    options.r2 = microtiles::radius_squared(argv[2]);  // r^2 stays rational even when r is not
    options.r_text = argv[2];
    const microtiles::Decomposition d = microtiles::decompose(scene, options);

    double total_area = 0;  // areas are for display only: no decision depends on them
    for (const microtiles::TileClass& cls : d.classes) {
      double class_area = 0;
      for (int id : cls.instances) class_area += d.instances[id].area;  // ids are indices
      total_area += class_area;
      std::cout << "class " << cls.id << ": " << microtiles::to_string(cls.kind) << ", "
                << cls.instances.size() << " instances, area " << class_area << "\n";
    }
    std::cout << "total: " << d.classes.size() << " classes, " << d.instances.size()
              << " instances, area " << total_area << "\n";
    // d.motions[0] is the identity; the others map some instance back into the scene.
    std::cout << "motions: " << d.motions.size() << "\n";
    if (!d.complete) std::cout << "incomplete: some candidate motions need irrational rotations\n";
  } catch (const microtiles::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: internal: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
