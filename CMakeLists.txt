# brdfmix: measured-BRDF material creation. C++17 core + pybind11 module + tests + benchmarks.
cmake_minimum_required(VERSION 3.18)
# The version comes from its one source, bl_info["version"] in addon/brdfmix/__init__.py.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/addon/brdfmix/__init__.py" BRDFMIX_VERSION_LINE
     REGEX "^ *\"version\": \\([0-9]+, [0-9]+, [0-9]+\\),")
string(REGEX REPLACE ".*\\(([0-9]+), ([0-9]+), ([0-9]+)\\).*" "\\1.\\2.\\3" BRDFMIX_VERSION "${BRDFMIX_VERSION_LINE}")
if(NOT BRDFMIX_VERSION MATCHES "^[0-9]+\\.[0-9]+\\.[0-9]+$")
  message(FATAL_ERROR "no bl_info \"version\": (X, Y, Z) line in addon/brdfmix/__init__.py")
endif()
project(brdfmix VERSION ${BRDFMIX_VERSION} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(BRDFMIX_BUILD_PYTHON "Build the pybind11 module brdfmix._native" ON)
option(BRDFMIX_BUILD_TESTS "Build the C++ unit tests (GoogleTest, ctest)" OFF)
option(BRDFMIX_BUILD_BENCH "Build the C++ benchmarks" OFF)
option(BRDFMIX_BUILD_FUZZ "Build the libFuzzer harnesses (clang only; tools/fuzz.sh)" OFF)

if(BRDFMIX_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(native)
