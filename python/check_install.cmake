# ctest python_install: cmake --install BUILD --prefix PREFIX --component python, then the module
# imported from PREFIX/SITE (and not from the build folder) decomposes MESH.
file(REMOVE_RECURSE ${PREFIX})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --prefix ${PREFIX} --component python
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
set(ENV{PYTHONPATH} ${PREFIX}/${SITE})
execute_process(COMMAND ${PYTHON} -c [[
import sys, microtiles
assert microtiles.__file__.startswith(sys.argv[1] + "/"), microtiles.__file__
print("installed module:", len(microtiles.decompose(sys.argv[2], r="1/4", threads=1).classes), "classes")]]
  ${PREFIX} ${MESH} WORKING_DIRECTORY ${PREFIX} RESULT_VARIABLE rc)  # not BUILD/python, which holds the package too
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the installed module failed (${rc})")
endif()
