cmake_minimum_required(VERSION 3.16)
project(microtiles VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# Tests build with CGAL's own checks on (Release -DNDEBUG switches its preconditions off).
option(MICROTILES_CHECKED "Build with CGAL_DEBUG and assertions" OFF)

find_package(CGAL REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 CONFIG QUIET)
enable_testing()  # find_package(CGAL) switches BUILD_TESTING off

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_path(GMPXX_INCLUDE gmpxx.h REQUIRED)
find_library(GMPXX_LIB gmpxx REQUIRED)
find_library(GMP_LIB gmp REQUIRED)

add_library(microtiles STATIC
  src/geometry/chart.cpp
  src/geometry/conic_regions.cpp
  src/geometry/motion.cpp
  src/geometry/polygon_sets.cpp
  src/geometry/rational.cpp
  src/io/atomic_file.cpp
  src/io/compact_fo.cpp
  src/io/conforming.cpp
  src/io/decomposition_reader.cpp
  src/io/exact_json.cpp
  src/io/export.cpp
  src/io/mesh_formats.cpp
  src/io/ply.cpp
  src/io/render.cpp
  src/io/render_input.cpp
  src/io/report_json.cpp
  src/io/scene.cpp
  src/pipeline/adjacency.cpp
  src/pipeline/candidates.cpp
  src/pipeline/carry.cpp
  src/pipeline/classes.cpp
  src/pipeline/decompose.cpp
  src/pipeline/engine_common.cpp
  src/pipeline/features.cpp
  src/pipeline/instances.cpp
  src/pipeline/motion_table.cpp
  src/pipeline/overlay.cpp
  src/pipeline/parts.cpp
  src/pipeline/sheets.cpp
  src/pipeline/window_geometry.cpp
  src/pipeline/windows.cpp
  src/voxel/annotate.cpp
  src/voxel/cubes.cpp
  src/voxel/pruning.cpp
  src/voxel/slippage.cpp
  src/voxel/tiles.cpp
  src/voxel/voxel.cpp
  src/analysis/compare.cpp
  src/analysis/queries.cpp
  src/analysis/similar.cpp
  src/analysis/verify.cpp
  src/analysis/verify_checks.cpp
  src/util/cancel.cpp
  src/util/core_sandbox.cpp
  src/util/parallel.cpp
  src/util/progress.cpp
  src/util/text.cpp
)
target_include_directories(microtiles PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                           PRIVATE src)
target_link_libraries(microtiles PUBLIC ${GMPXX_LIB} ${GMP_LIB} PRIVATE CGAL::CGAL Threads::Threads nlohmann_json::nlohmann_json)
if(MICROTILES_CHECKED)
  target_compile_definitions(microtiles PRIVATE CGAL_DEBUG)
  target_compile_options(microtiles PRIVATE -UNDEBUG)
endif()

# GMP and CORE allocate and free small numbers all the time (a quarter of all samples in glibc's
# malloc); tcmalloc's thread caches make the engine ~20 % faster. Only the programs link it.
option(MICROTILES_TCMALLOC "Link the programs with tcmalloc (Debian: libtcmalloc-minimal4)" ON)
add_library(microtiles_malloc INTERFACE)
if(MICROTILES_TCMALLOC)
  find_library(TCMALLOC_LIB NAMES tcmalloc_minimal libtcmalloc_minimal.so.4)
  if(TCMALLOC_LIB)
    # --no-as-needed: nothing calls tcmalloc by name, it replaces malloc by being loaded.
    target_link_libraries(microtiles_malloc INTERFACE -Wl,--push-state,--no-as-needed ${TCMALLOC_LIB} -Wl,--pop-state)
  else()
    message(STATUS "tcmalloc not found: the programs use the system malloc")
  endif()
endif()

# The library's internal headers (src/), for the CLI (cancellation, atomic files, the CORE sandbox)
# and the tests that check one stage or compare two routes.
add_library(microtiles_internal INTERFACE)
target_include_directories(microtiles_internal INTERFACE src)
target_link_libraries(microtiles_internal INTERFACE microtiles)

add_executable(microtiles_cli apps/microtiles.cpp apps/cli_support.cpp apps/progress_line.cpp apps/commands_decompose.cpp
                              apps/commands_queries.cpp apps/commands_render.cpp)
set_target_properties(microtiles_cli PROPERTIES OUTPUT_NAME microtiles)
target_link_libraries(microtiles_cli PRIVATE microtiles_internal microtiles_malloc nlohmann_json::nlohmann_json)
if(TARGET CLI11::CLI11)
  target_link_libraries(microtiles_cli PRIVATE CLI11::CLI11)
endif()

# --- Viewer (issue 27): view.html embeds three.js from Debian's libjs-three ---------------------
find_path(MICROTILES_THREE_DIR build/three.min.js PATHS /usr/share/javascript/three
          DOC "three.js as Debian's libjs-three lays it out (build/three.min.js, examples/js/controls/)")
if(NOT MICROTILES_THREE_DIR OR NOT EXISTS ${MICROTILES_THREE_DIR}/examples/js/controls/OrbitControls.js)
  message(FATAL_ERROR "three.js not found (view.html embeds it): apt-get install libjs-three, or run scripts/setup.sh")
endif()
set(view_sources ${MICROTILES_THREE_DIR}/build/three.min.js ${MICROTILES_THREE_DIR}/examples/js/controls/OrbitControls.js
    ${CMAKE_SOURCE_DIR}/src/io/view/viewer.html ${CMAKE_SOURCE_DIR}/src/io/view/viewer.css
    ${CMAKE_SOURCE_DIR}/src/io/view/viewer.js)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/generated/view_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_BINARY_DIR}/generated/view_assets.cpp
          -DTHREE_JS=${MICROTILES_THREE_DIR}/build/three.min.js
          -DORBIT_JS=${MICROTILES_THREE_DIR}/examples/js/controls/OrbitControls.js
          -DVIEW_DIR=${CMAKE_SOURCE_DIR}/src/io/view -P ${CMAKE_SOURCE_DIR}/cmake/embed_view_assets.cmake
  DEPENDS ${view_sources} ${CMAKE_SOURCE_DIR}/cmake/embed_view_assets.cmake
  COMMENT "Embedding three.js and the viewer into view_assets.cpp")
target_sources(microtiles PRIVATE src/io/view_html.cpp ${CMAKE_BINARY_DIR}/generated/view_assets.cpp)
target_sources(microtiles_cli PRIVATE apps/commands_view.cpp)
# The viewer in Debian's chromium, driven by playwright-core (tests/viewer: npm ci there, as
# scripts/setup.sh does); skipped (77) where node, chromium or those modules are missing.
find_program(MICROTILES_NODE node)
if(MICROTILES_NODE)
  add_test(NAME viewer_browser
    COMMAND ${MICROTILES_NODE} ${CMAKE_SOURCE_DIR}/tests/viewer/check_view.mjs $<TARGET_FILE:microtiles_cli>
            ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/viewer-test)
else()
  add_test(NAME viewer_browser COMMAND sh -c "echo 'skipped: no node on PATH (scripts/setup.sh installs it)'; exit 77")
endif()
set_tests_properties(viewer_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

add_subdirectory(examples)

# The Python module (python/). Debian's /usr/bin/python3 by default: it sees Debian's pybind11 and
# numpy, which another python3 first on PATH (pyenv) may not.
if(NOT Python_EXECUTABLE AND PYTHON_EXECUTABLE)
  set(Python_EXECUTABLE ${PYTHON_EXECUTABLE})
elseif(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
option(MICROTILES_PYTHON "Build the Python module (Debian: pybind11-dev python3-pybind11)" ${pybind11_FOUND})
if(MICROTILES_PYTHON)
  add_subdirectory(python)
endif()

# cmake --install BUILD --prefix P: the library, the public headers, the CLI and a CMake package
# (find_package(microtiles CONFIG) gives microtiles::microtiles).
install(TARGETS microtiles EXPORT microtilesTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS microtiles_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/microtiles DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT microtilesTargets NAMESPACE microtiles:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/microtiles)
configure_package_config_file(cmake/microtilesConfig.cmake.in ${CMAKE_BINARY_DIR}/microtilesConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/microtiles PATH_VARS CMAKE_INSTALL_BINDIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/microtilesConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/microtilesConfig.cmake ${CMAKE_BINARY_DIR}/microtilesConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/microtiles)
# The package as a user of another project sees it, and the public headers one by one.
add_test(NAME install_package
  COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DSOURCE=${CMAKE_SOURCE_DIR}
          -DSCRATCH=${CMAKE_BINARY_DIR}/package-test -P ${CMAKE_SOURCE_DIR}/tests/package/check.cmake)
set_tests_properties(install_package PROPERTIES TIMEOUT 600)
add_test(NAME public_headers
  COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER} -DINCLUDE=${CMAKE_SOURCE_DIR}/include
          -DSCRATCH=${CMAKE_BINARY_DIR}/headers-test -P ${CMAKE_SOURCE_DIR}/tests/package/headers.cmake)

find_package(Catch2 2 QUIET)
if(Catch2_FOUND)
  include(Catch)
  file(GLOB TEST_SOURCES CONFIGURE_DEPENDS tests/test_*.cpp)
  foreach(src ${TEST_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE microtiles_internal microtiles_malloc Catch2::Catch2WithMain nlohmann_json::nlohmann_json)
    target_compile_definitions(${name} PRIVATE
      MICROTILES_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data"
      MICROTILES_DATA="${CMAKE_SOURCE_DIR}/data"
      MICROTILES_CLI="$<TARGET_FILE:microtiles_cli>")
    add_dependencies(${name} microtiles_cli)  # the CLI tests run it
    catch_discover_tests(${name})
  endforeach()
  target_link_libraries(test_cli PRIVATE util)  # forkpty: progress on a terminal
endif()

# paper_figures/make_figures.sh --small on the smallest scenes; checks PNGs and the generated table.
find_program(MICROTILES_PYTHON3 python3)
find_program(MICROTILES_BASH bash)
if(MICROTILES_PYTHON3 AND MICROTILES_BASH)
  add_test(NAME paper_figures_small
    COMMAND ${MICROTILES_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/check_figures.py
            $<TARGET_FILE:microtiles_cli> ${CMAKE_BINARY_DIR}/paper_figures_small)
  set_tests_properties(paper_figures_small PROPERTIES TIMEOUT 300)
  # SHA-256 of every output on the bundled scenes (tests/golden.py). The hashes are of the checked
  # build that scripts/test.sh makes: a Release build lists tiles.ply's vertices in another order
  # and prints CORE's 20-digit numbers differently, so it is compared only with itself.
  if(MICROTILES_CHECKED)
    add_test(NAME golden_outputs
      COMMAND ${MICROTILES_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/golden.py $<TARGET_FILE:microtiles_cli>)
    set_tests_properties(golden_outputs PROPERTIES TIMEOUT 900)
  endif()
  add_test(NAME verify_scenes
    COMMAND ${MICROTILES_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/verify_scenes.py $<TARGET_FILE:microtiles_cli>)
  set_tests_properties(verify_scenes PROPERTIES TIMEOUT 900)
  # The whole set (minutes): cmake --build BUILD --target paper_figures
  add_custom_target(paper_figures
    COMMAND ${MICROTILES_BASH} ${CMAKE_SOURCE_DIR}/paper_figures/make_figures.sh $<TARGET_FILE:microtiles_cli>
    DEPENDS microtiles_cli
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    USES_TERMINAL)
endif()

# --- Fuzzing (issue 28) -------------------------------------------------------------------------
# test_io replays the fuzzers' regression inputs (tests/fuzz/regressions/TARGET/*) in every build.
if(TARGET test_io)
  target_sources(test_io PRIVATE tests/fuzz/entry_points.cpp)
  target_compile_definitions(test_io PRIVATE MICROTILES_FUZZ_DIR="${CMAKE_SOURCE_DIR}/tests/fuzz")
endif()
# libFuzzer targets, one per reader (clang only; scripts/fuzz.sh builds and runs them):
#   cmake -S . -B build-fuzz -DMICROTILES_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++-16 -DMICROTILES_TCMALLOC=OFF
option(MICROTILES_FUZZ "Build the libFuzzer targets (clang, -fsanitize=fuzzer,address,undefined)" OFF)
if(MICROTILES_FUZZ)
  # clang 16 or later: older ones cannot capture structured bindings in lambdas (src/pipeline/features.cpp).
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang" OR CMAKE_CXX_COMPILER_VERSION VERSION_LESS 16)
    message(FATAL_ERROR "MICROTILES_FUZZ needs clang 16 or later: -DCMAKE_CXX_COMPILER=clang++-16")
  endif()
  # No vptr check: CGAL's arrangements cast their DCEL records from base to derived types by
  # design, so it reports every iterator dereference, and its checks made them 30x slower.
  set(MICROTILES_SANITIZE -fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=undefined
      -fno-omit-frame-pointer -gline-tables-only)
  target_compile_options(microtiles PRIVATE ${MICROTILES_SANITIZE} -fsanitize=fuzzer-no-link)
  foreach(t off obj ply stl features decomposition tiles_ply rational)
    add_executable(fuzz_${t} tests/fuzz/fuzz_target.cpp tests/fuzz/entry_points.cpp)
    target_compile_definitions(fuzz_${t} PRIVATE MICROTILES_FUZZ_TARGET="${t}")
    target_compile_options(fuzz_${t} PRIVATE ${MICROTILES_SANITIZE} -fsanitize=fuzzer)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize=vptr)
    target_link_libraries(fuzz_${t} PRIVATE microtiles nlohmann_json::nlohmann_json)
    # ctest in this build runs each target for 10 s from its seeds (scripts/fuzz.sh for longer);
    # new units go to a scratch folder, never into the sources.
    set(scratch ${CMAKE_BINARY_DIR}/fuzz-scratch/${t})
    file(MAKE_DIRECTORY ${scratch})
    set(seeds)
    foreach(dir corpus regressions)
      if(IS_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/fuzz/${dir}/${t})
        list(APPEND seeds ${CMAKE_SOURCE_DIR}/tests/fuzz/${dir}/${t})
      endif()
    endforeach()
    add_test(NAME fuzz_${t}_10s COMMAND fuzz_${t} -max_total_time=10 -timeout=30 -rss_limit_mb=4096 ${scratch} ${seeds})
    set_tests_properties(fuzz_${t}_10s PROPERTIES TIMEOUT 120)
  endforeach()
endif()
# --- end fuzzing ---------------------------------------------------------------------------------
