# An unrelated project that uses an installed microtiles (tests/package/check.cmake builds it).
cmake_minimum_required(VERSION 3.16)
project(microtiles_consumer CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(microtiles CONFIG REQUIRED)
add_executable(consumer ../../examples/decompose_file.cpp)
target_link_libraries(consumer PRIVATE microtiles::microtiles)
