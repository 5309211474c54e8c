# The Python module `microtiles`: the compiled part microtiles/_microtiles*.so (pybind11) beside the
# pure-Python microtiles/__init__.py, laid out as a package in BUILD/python so that
# PYTHONPATH=BUILD/python imports it from the build folder.
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "MICROTILES_PYTHON needs pybind11 for ${Python_EXECUTABLE} "
                      "(Debian: apt-get install pybind11-dev python3-pybind11 python3-dev), or -DMICROTILES_PYTHON=OFF")
endif()

# The module is a shared object: the static library linked into it must be position independent.
set_property(TARGET microtiles PROPERTY POSITION_INDEPENDENT_CODE ON)

set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/microtiles)
# NO_EXTRAS: no link-time optimisation of the glue (the work is in the library; LTO only slows the link).
pybind11_add_module(microtiles_python NO_EXTRAS microtiles_py.cpp)
set_target_properties(microtiles_python PROPERTIES OUTPUT_NAME _microtiles LIBRARY_OUTPUT_DIRECTORY ${package_dir})
# microtiles_internal only for src/util/ (stopping the engine on Ctrl-C, held warnings, one-line
# messages); everything else is the public API.
target_link_libraries(microtiles_python PRIVATE microtiles_internal)
configure_file(microtiles/__init__.py ${package_dir}/__init__.py COPYONLY)

# cmake --install BUILD --prefix P puts the package where this interpreter looks for it under P:
# Debian's python3 keeps local installs in /usr/local/lib/python3.X/dist-packages, so --prefix
# /usr/local needs no PYTHONPATH; for any other P, PYTHONPATH=P/<this folder>.
if(NOT MICROTILES_PYTHON_INSTALL_DIR)
  execute_process(COMMAND ${Python_EXECUTABLE} -c [[
import os, sys, sysconfig
lib = sysconfig.get_path("platlib")
base = "/usr/local" if lib.startswith("/usr/local/") else sys.exec_prefix
print(os.path.relpath(lib, base), end="")]]
    OUTPUT_VARIABLE site_dir RESULT_VARIABLE site_rc)
  if(NOT site_rc EQUAL 0 OR site_dir STREQUAL "" OR site_dir MATCHES "^\\.\\.")
    set(site_dir lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages)
  endif()
  set(MICROTILES_PYTHON_INSTALL_DIR ${site_dir} CACHE STRING "Python package folder, relative to the install prefix")
endif()
install(TARGETS microtiles_python LIBRARY DESTINATION ${MICROTILES_PYTHON_INSTALL_DIR}/microtiles COMPONENT python)
install(FILES microtiles/__init__.py DESTINATION ${MICROTILES_PYTHON_INSTALL_DIR}/microtiles COMPONENT python)

# The pytest suite and the quickstart example, with the module from this build and the CLI (the
# tests compare their numbers and messages with it).
set(python_env PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR} PYTHONDONTWRITEBYTECODE=1 MICROTILES_CLI=$<TARGET_FILE:microtiles_cli>
               MICROTILES_SOURCE=${PROJECT_SOURCE_DIR} MICROTILES_SCRATCH=${CMAKE_CURRENT_BINARY_DIR}/test-scratch)
add_test(NAME python_module
  COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
add_test(NAME python_quickstart
  COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/quickstart.py ${CMAKE_CURRENT_BINARY_DIR}/quickstart)
set_tests_properties(python_module python_quickstart PROPERTIES ENVIRONMENT "${python_env}" TIMEOUT 600)
set_tests_properties(python_quickstart PROPERTIES PASS_REGULAR_EXPRESSION
  "class 0: discrete, 8 instances, area 1.5\nclass 1: planar, 6 instances, area 43.5\nclass 2: extrusion, 12 instances, area 17\n.*\nwrote .*box.png\n$")
# The installed package (cmake --install --component python) imported from a scratch prefix.
add_test(NAME python_install
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install-test
          -DSITE=${MICROTILES_PYTHON_INSTALL_DIR} -DPYTHON=${Python_EXECUTABLE} -DMESH=${PROJECT_SOURCE_DIR}/data/box_2x3x5.off
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_install.cmake)
set_tests_properties(python_install PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION "installed module: 3 classes")
