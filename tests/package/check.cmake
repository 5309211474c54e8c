# ctest install_package: installs the build into a scratch prefix, configures and builds
# tests/package (find_package(microtiles CONFIG) + microtiles::microtiles) against it, runs the
# consumer on the 2x3x5 box at r = 1/4 and checks its summary (3 classes, 26 instances, area 62,
# 116 motions: derived in examples/CMakeLists.txt), and the installed CLI.
#   cmake -DBUILD=... -DSOURCE=... -DSCRATCH=... -P check.cmake
file(REMOVE_RECURSE ${SCRATCH})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()
run(${CMAKE_COMMAND} --install ${BUILD} --prefix ${SCRATCH}/prefix)
foreach(f include/microtiles/decompose.hpp lib/libmicrotiles.a bin/microtiles lib/cmake/microtiles/microtilesConfig.cmake)
  if(NOT EXISTS ${SCRATCH}/prefix/${f})
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()
run(${CMAKE_COMMAND} -S ${SOURCE}/tests/package -B ${SCRATCH}/consumer -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${SCRATCH}/prefix)
run(${CMAKE_COMMAND} --build ${SCRATCH}/consumer)
run(${SCRATCH}/consumer/consumer ${SOURCE}/data/box_2x3x5.off 1/4)
if(NOT out MATCHES "total: 3 classes, 26 instances, area 62\nmotions: 116\n")
  message(FATAL_ERROR "unexpected consumer output:\n${out}")
endif()
run(${SCRATCH}/prefix/bin/microtiles info ${SOURCE}/data/box_2x3x5.off)
if(NOT out MATCHES "triangles: +12\n")
  message(FATAL_ERROR "unexpected installed CLI output:\n${out}")
endif()
message(STATUS "installed package: consumer and CLI work")
