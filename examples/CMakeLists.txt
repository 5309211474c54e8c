# Example programs that use only the public headers (include/microtiles/), and ctest tests that
# check their output on the bundled scenes against values derived by hand. The top-level
# CMakeLists.txt includes this folder after the library target and enable_testing().

foreach(example decompose_file common_symmetries)
  add_executable(${example} ${example}.cpp)
  target_link_libraries(${example} PRIVATE microtiles)
endforeach()

set(box ${PROJECT_SOURCE_DIR}/data/box_2x3x5.off)
set(l_prism ${PROJECT_SOURCE_DIR}/data/l_prism.off)
# Regex pieces for motion_text's "R = [[a, b, c], ...], t = [x, y, z]".
set(identity "R = \\[\\[1, 0, 0\\], \\[0, 1, 0\\], \\[0, 0, 1\\]\\], t = \\[0, 0, 0\\]")

# Box [0,2]x[0,3]x[0,5] at r = 1/4 (the unoriented convention). Areas by kind:
#   discrete: the 8 corners, on each of its 3 faces the r x r square where the r-ball meets both
#     edges: 8 * 3r^2 = 8 * 3/16 = 1.5;
#   extrusion: the 12 edges, a strip of width r on both faces minus the corner squares:
#     sum over edges of 2r(L - 2r) = 2r(40 - 24r) = 17 (edge lengths 4*2 + 4*3 + 4*5 = 40);
#   planar: the 6 faces shrunk by r: 2(1.5*2.5 + 1.5*4.5 + 2.5*4.5) = 43.5; total 2(6+10+15) = 62.
# Motions: the proper signed permutations R mapping a corner's octant onto another's, 3 per
# ordered pair of corners (8 * 8 * 3 = 192 pairs), counted once per motion: the 4 symmetries of the
# box map all 8 corners (32 pairs), the 64 whose R cycles the 3 axes map 1 corner, the 96 pairs
# whose R swaps two axes are 48 motions of 2 corners each (the two ends of an edge along the
# third): 4 + 64 + 48 = 116.
add_test(NAME example_decompose_box COMMAND decompose_file ${box} 1/4)
set_tests_properties(example_decompose_box PROPERTIES PASS_REGULAR_EXPRESSION
  "^class 0: discrete, 8 instances, area 1\\.5\nclass 1: planar, 6 instances, area 43\\.5\nclass 2: extrusion, 12 instances, area 17\ntotal: 3 classes, 26 instances, area 62\nmotions: 116\n$")

# L prism (L = [0,3]x[0,1] u [0,1]x[0,3], z in [0,2]) at r = 1/4: 8 planar instances (2 caps, 6
# side rectangles), 18 extrusion (the 18 edges; 90 and 270 degree edges carry the same surface),
# 16 discrete: the 10 convex corners (one class, 10 * 3r^2 = 1.875 as on the box), the 2 reflex
# corners, and 4 pieces beside them: on the side walls at a reflex corner, the r x r square minus
# the quarter disc of radius r about the corner (the r-ball meets both edges but not the corner),
# two mirror-image classes. 6 classes; area 2 * 5 (caps) + 12 * 2 (perimeter 12, height 2) = 34.
add_test(NAME example_decompose_l_prism COMMAND decompose_file ${l_prism} 1/4)
set_tests_properties(example_decompose_l_prism PROPERTIES PASS_REGULAR_EXPRESSION
  "^class 0: discrete, 10 instances, area 1\\.875\n.*total: 6 classes, 42 instances, area 34\n")

# F_o of one box corner (instance 0; every discrete instance of the box is a corner): the motions
# mapping its octant onto one of the 8 corners', 3 each (rotations about the corner's diagonal).
add_test(NAME example_common_symmetries_box_corner COMMAND common_symmetries ${box} 1/4 0)
set_tests_properties(example_common_symmetries_box_corner PROPERTIES PASS_REGULAR_EXPRESSION
  "^instances: 0\n24 common motions\nmotion 0: ${identity}\n")

# All 8 box corners at once: a motion mapping every corner onto a corner is a symmetry of the box,
# so the identity and the three half-turns about the axes through the centre (1, 3/2, 5/2); here
# the one about the z axis: (x, y, z) -> (2 - x, 3 - y, z).
add_test(NAME example_common_symmetries_box COMMAND common_symmetries ${box} 1/4)
set_tests_properties(example_common_symmetries_box PROPERTIES PASS_REGULAR_EXPRESSION
  "\n4 common motions\nmotion 0: ${identity}\n.*R = \\[\\[-1, 0, 0\\], \\[0, -1, 0\\], \\[0, 0, 1\\]\\], t = \\[2, 3, 0\\]\n")

# All 16 discrete instances of the L prism: its proper symmetries, the identity and the half-turn
# about the line x = y, z = 1: (x, y, z) -> (y, x, 2 - z) (swapping x and y alone is a reflection).
add_test(NAME example_common_symmetries_l_prism COMMAND common_symmetries ${l_prism} 1/4)
set_tests_properties(example_common_symmetries_l_prism PROPERTIES PASS_REGULAR_EXPRESSION
  "\n2 common motions\nmotion 0: ${identity}\n.*R = \\[\\[0, 1, 0\\], \\[1, 0, 0\\], \\[0, 0, -1\\]\\], t = \\[0, 0, 2\\]\n")

# Bad input: exit code exactly 2 and one line "error: ..." on stderr (expect_input_error.cmake).
set(expect_input_error ${CMAKE_CURRENT_SOURCE_DIR}/expect_input_error.cmake)
add_test(NAME example_bad_file COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:decompose_file>
  -DMESH=${PROJECT_SOURCE_DIR}/tests/data/truncated.off -DR=1/4 -P ${expect_input_error})
add_test(NAME example_bad_radius COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:decompose_file>
  -DMESH=${box} -DR=-1 -P ${expect_input_error})
add_test(NAME example_bad_instance COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:common_symmetries>
  -DMESH=${box} -DR=1/4 -DIDS=999 -P ${expect_input_error})

set_tests_properties(example_decompose_box example_decompose_l_prism
  example_common_symmetries_box_corner example_common_symmetries_box example_common_symmetries_l_prism
  example_bad_file example_bad_radius example_bad_instance PROPERTIES TIMEOUT 120)
