// Example: the partial symmetries that chosen tile instances share (paper Sec. 3).
//
//   common_symmetries MESH R [IDS]
//
// Decomposes MESH at radius R (exact text, "1/4" or "0.25") and prints the motions in the
// intersection of F_o over the discrete instances IDS ("3,5,9"): the motions that map all of them
// back into the scene at once, each as an exact rotation R and translation t, with the instance
// each chosen one lands on. Without IDS it takes every discrete instance; the result then holds
// every proper symmetry of the whole scene. Shows partial_symmetries (queries.hpp) and
// motion_text (motion.hpp).
// Exit codes: 0 done, 2 bad input (one line "error: ..." on stderr), 3 internal error.
#include <exception>
#include <iostream>
#include <vector>

#include "microtiles/decompose.hpp"
#include "microtiles/motion.hpp"
#include "microtiles/queries.hpp"
#include "microtiles/scene.hpp"

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    std::cerr << "usage: " << argv[0] << " MESH R [IDS]\n";
    return 2;
  }
  try {
    const microtiles::Scene scene = microtiles::Scene::load(argv[1]);
    microtiles::Options options;
    options.r2 = microtiles::radius_squared(argv[2]);
    options.r_text = argv[2];
    const microtiles::Decomposition d = microtiles::decompose(scene, options);

    std::vector<int> chosen;
    if (argc == 4) {
      chosen = microtiles::parse_id_list(argv[3]);
    } else {
      for (const microtiles::TileInstance& inst : d.instances)
        if (inst.kind == microtiles::TileKind::Discrete) chosen.push_back(inst.id);
    }
    // Refuses planar and extrusion instances: their F_o are continuous families, not lists.
    const microtiles::QueryResult common = microtiles::partial_symmetries(d, chosen);

    std::cout << "instances:";
    for (int id : common.instances) std::cout << " " << id;
    std::cout << "\n" << common.motions.size() << " common motions\n";
    for (size_t k = 0; k < common.motions.size(); ++k) {
      const int m = common.motions[k];
      std::cout << "motion " << m << ": " << microtiles::motion_text(d.motions[m]) << "\n  maps";
      for (size_t j = 0; j < common.instances.size(); ++j)
        std::cout << " " << common.instances[j] << "->" << common.images[k][j];
      std::cout << "\n";
    }
  } catch (const microtiles::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: internal: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
