# The C++ core, one static library per concept folder (native/README.md: what each folder holds and
# which may depend on which), the Python module over them, the C++ tests and the benchmarks.
#   brdfmix_base     errors, progress, threads, CPU features, mapped and atomic files (std only)
#   brdfmix_brdf     the MERL grid, tables and the analytic BRDF models
#   brdfmix_slices   image slices and the distances between them
#   brdfmix_io       material sources and databases (HDF5, JSON), image files (OpenImageIO, one file)
#   brdfmix_cluster  clustering of the slices          brdfmix_reduce  dimensionality reduction
#   brdfmix_create   creation space (CGAL, one file) and blending
#   brdfmix_fit      lobe fits and the LUT they bake   brdfmix_render  sphere renders and colour science
#   _native          the Python module (thin bindings over all of them)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian 12's OpenImageIO config lists /usr/include/opencv4 even when OpenCV is not installed;
# drop include paths that do not exist so the imported target is usable.
foreach(oiio_target OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
  if(TARGET ${oiio_target})
    get_target_property(oiio_dirs ${oiio_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(oiio_dirs)
      set(oiio_existing)
      foreach(dir ${oiio_dirs})
        if(EXISTS "${dir}")
          list(APPEND oiio_existing "${dir}")
        endif()
      endforeach()
      set_target_properties(${oiio_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${oiio_existing}")
    endif()
  endif()
endforeach()
find_package(CGAL REQUIRED)
find_package(Threads REQUIRED)

set(BRDFMIX_WARNINGS -Wall -Wextra -Werror)
set(BRDFMIX_INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Run-time dispatched kernels (cpu_features.h): the portable build stays baseline (SSE2 on x86-64,
# so one wheel runs everywhere) and only the *_avx2.cpp files get AVX2 + FMA (src/io/CMakeLists.txt).
# Elsewhere (arm64, macOS universal builds, other compilers) those files compile to stubs and the
# portable path runs.
set(BRDFMIX_AVX2_TARGET OFF)
if(CMAKE_OSX_ARCHITECTURES)
  if(CMAKE_OSX_ARCHITECTURES STREQUAL "x86_64")
    set(BRDFMIX_AVX2_TARGET ON)
  endif()
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64|x64|i[3-6]86|x86)$")
  set(BRDFMIX_AVX2_TARGET ON)
endif()
if(BRDFMIX_AVX2_TARGET AND NOT (MSVC OR CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang"))
  set(BRDFMIX_AVX2_TARGET OFF)
endif()

# brdfmix_folder(FOLDER SOURCES a.cpp ... DEPENDS folder ...) adds the static library brdfmix_FOLDER
# from src/FOLDER/ and links the folders it DEPENDS on (PUBLIC: their headers appear in ours). At
# configure time it checks that every brdfmix header the folder's .cpp files and headers include is
# its own or one of a (transitive) dependency's, so the graph in native/README.md cannot drift and
# cannot get a cycle (a folder can only depend on folders added before it).
function(brdfmix_folder folder)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS" ${ARGN})
  set(target brdfmix_${folder})
  add_library(${target} STATIC ${ARG_SOURCES})
  target_include_directories(${target} PUBLIC ${BRDFMIX_INCLUDE_DIR})
  target_compile_options(${target} PRIVATE ${BRDFMIX_WARNINGS})
  set(allowed ${folder})
  foreach(dep IN LISTS ARG_DEPENDS)
    get_property(dep_allowed GLOBAL PROPERTY BRDFMIX_REACHES_${dep})
    if(NOT dep_allowed)
      message(FATAL_ERROR "native/src/${folder}: depends on '${dep}', which is not a folder added before it")
    endif()
    target_link_libraries(${target} PUBLIC brdfmix_${dep})
    list(APPEND allowed ${dep_allowed})
  endforeach()
  list(REMOVE_DUPLICATES allowed)
  set_property(GLOBAL PROPERTY BRDFMIX_REACHES_${folder} ${allowed})
  file(GLOB checked ${BRDFMIX_INCLUDE_DIR}/brdfmix/${folder}/*.h ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  foreach(file IN LISTS checked)
    file(STRINGS "${file}" includes REGEX "^#include \"brdfmix/")
    foreach(line IN LISTS includes)
      string(REGEX MATCH "^#include \"brdfmix/([a-z]+)/" matched "${line}")
      list(FIND allowed "${CMAKE_MATCH_1}" at)
      if(NOT matched OR at EQUAL -1)
        message(FATAL_ERROR "${file}: '${line}' is not in brdfmix_${folder} or a folder it depends on "
                            "(${allowed}); declare the dependency in src/${folder}/CMakeLists.txt and "
                            "native/README.md, or move the code")
      endif()
    endforeach()
  endforeach()
endfunction()

# Bottom-up: a folder may only depend on folders above it in this list.
foreach(folder base brdf slices io cluster reduce create fit render)
  add_subdirectory(src/${folder})
endforeach()

# Everything, for the module, the tests and the benchmarks.
add_library(brdfmix_all INTERFACE)
target_link_libraries(brdfmix_all INTERFACE brdfmix_base brdfmix_brdf brdfmix_slices brdfmix_io brdfmix_cluster
                      brdfmix_reduce brdfmix_create brdfmix_fit brdfmix_render)

if(BRDFMIX_BUILD_PYTHON)
  find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB BRDFMIX_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/*.cpp)
  pybind11_add_module(_native MODULE ${BRDFMIX_BINDING_SOURCES})
  target_link_libraries(_native PRIVATE brdfmix_all)
  target_compile_options(_native PRIVATE ${BRDFMIX_WARNINGS})
  install(TARGETS _native LIBRARY DESTINATION brdfmix)
  # The shipped preset library travels inside the package (presets_ui.shipped_library looks there).
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/presets/library/ DESTINATION brdfmix/presets)
endif()

if(BRDFMIX_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  # One executable for all folders (tests/<folder>/*_test.cpp); shared helpers live in tests/.
  file(GLOB BRDFMIX_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*/*_test.cpp)
  add_executable(brdfmix_tests ${BRDFMIX_TEST_SOURCES})
  target_include_directories(brdfmix_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_link_libraries(brdfmix_tests PRIVATE brdfmix_all GTest::gtest GTest::gtest_main)
  target_compile_options(brdfmix_tests PRIVATE ${BRDFMIX_WARNINGS})
  target_compile_definitions(brdfmix_tests PRIVATE
    BRDFMIX_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
  include(GoogleTest)
  gtest_discover_tests(brdfmix_tests DISCOVERY_TIMEOUT 60)
  # The AVX2 object must define no inline / template (weak, COMDAT) symbol: the linker could pick
  # its copy for the portable code too, which would then fault on a CPU without AVX2.
  if(BRDFMIX_AVX2_TARGET AND CMAKE_NM AND NOT MSVC)
    add_test(NAME avx2_object_defines_only_its_entry_points
             COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DARCHIVE=$<TARGET_FILE:brdfmix_io>
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/avx2_symbols.cmake)
  endif()
endif()

if(BRDFMIX_BUILD_BENCH)
  file(GLOB BRDFMIX_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  foreach(src ${BRDFMIX_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE brdfmix_all)
  endforeach()
endif()
