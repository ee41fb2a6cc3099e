# The C++ core, one static library per concept folder (native/README.md: what each folder holds and
# which may depend on which), the Python module over them, the C++ tests and the benchmarks.
#   brdfmix_base     errors, progress, threads, CPU features, mapped and atomic files (std only)
#   brdfmix_brdf     the MERL grid, tables and the analytic BRDF models
#   brdfmix_slices   image slices and the distances between them
#   brdfmix_io       material sources and databases (own HDF5 subset reader, JSON), image files (tinyexr + stb)
#   brdfmix_cluster  clustering of the slices          brdfmix_reduce  dimensionality reduction
#   brdfmix_create   creation space (CGAL, one file) and blending
#   brdfmix_fit      lobe fits and the LUT they bake   brdfmix_render  sphere renders and colour science
#   _native          the Python module (thin bindings over all of them)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
# Image files: tinyexr + stb, compiled into src/io/image_io.cpp (why: that file's opening comment),
# over zlib. Debian: libtinyexr-dev, libstb-dev, zlib1g-dev; elsewhere point the two *_INCLUDE_DIR
# cache entries at the folders holding tinyexr.h and stb/stb_image.h.
find_path(BRDFMIX_TINYEXR_INCLUDE_DIR tinyexr.h REQUIRED)
find_path(BRDFMIX_STB_INCLUDE_DIR stb/stb_image.h REQUIRED)
# A static zlib where one exists (Linux distributions ship libz.a as PIC), so the module needs none.
set(ZLIB_USE_STATIC_LIBS ON)
find_package(ZLIB QUIET)
if(NOT ZLIB_FOUND)
  set(ZLIB_USE_STATIC_LIBS OFF)
  find_package(ZLIB REQUIRED)
endif()
find_package(CGAL REQUIRED)
find_package(Threads REQUIRED)

if(MSVC)
  set(BRDFMIX_WARNINGS /W3 /permissive- /utf-8)
  set(BRDFMIX_WARNINGS_THIRD_PARTY_HEADERS /W3 /permissive- /utf-8)
else()
  # BRDFMIX_WERROR=OFF: the clang sanitizer build (tools/sanitize_build.sh) keeps warnings as warnings.
  option(BRDFMIX_WERROR "Treat warnings as errors" ON)
  set(BRDFMIX_WARNINGS -Wall -Wextra)
  if(BRDFMIX_WERROR)
    list(APPEND BRDFMIX_WARNINGS -Werror)
  endif()
  # CGAL headers trip -Wextra in places we do not own; keep -Wall -Werror on our code.
  set(BRDFMIX_WARNINGS_THIRD_PARTY_HEADERS -Wall -Werror)
endif()
set(BRDFMIX_INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Run-time dispatched kernels (cpu_features.h): the portable build stays baseline (SSE2 on x86-64,
# so one wheel runs everywhere) and only the *_avx2.cpp files get AVX2 + FMA (src/io/CMakeLists.txt).
# Elsewhere (arm64, macOS universal builds, other compilers) those files compile only their
# fallback entry points (reporting "not built") and the portable path runs.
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
  target_compile_definitions(_native PRIVATE BRDFMIX_VERSION="${PROJECT_VERSION}")
  # A module that loads into any Blender (which brings its own libstdc++, OpenImageIO, OpenEXR, zlib):
  # libstdc++ linked in, and nothing exported but PyInit__native (exports.map), so nothing of ours
  # can interpose on Blender's copies or theirs on ours. libgcc stays the system's libgcc_s (in every
  # manylinux policy; static libgcc_eh would need glibc 2.35's _dl_find_object). glibc_compat.cpp
  # keeps the glibc floor at what the vendored libraries need. The shared library left (GMP) is
  # vendored into the wheel by auditwheel (tools/setup.sh).
  if(CMAKE_SYSTEM_NAME STREQUAL "Linux" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_link_options(_native PRIVATE -static-libstdc++ -Wl,--exclude-libs,ALL -Wl,--as-needed
                        -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/python/exports.map)
    if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
      target_link_options(_native PRIVATE -Wl,--wrap=hypot)  # glibc_compat.cpp
      # its .symver directive is top-level asm, which link-time optimisation (pybind11's default) drops
      set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/python/glibc_compat.cpp PROPERTIES COMPILE_OPTIONS -fno-lto)
    endif()
    set_property(TARGET _native APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/exports.map)
  endif()
  install(TARGETS _native LIBRARY DESTINATION brdfmix)
  # The shipped preset library travels inside the package (presets_ui.shipped_library looks there).
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/presets/library/ DESTINATION brdfmix/presets)
  # A label font travels too (core/pictures.py label_font), so labelled pictures look the same on
  # every machine: DejaVu Sans (fonts-dejavu-core on Debian; free licence, THIRD_PARTY.md).
  set(brdfmix_font_dirs)
  foreach(prefix ${CMAKE_SYSTEM_PREFIX_PATH})
    list(APPEND brdfmix_font_dirs ${prefix}/share/fonts/truetype/dejavu ${prefix}/share/fonts/TTF)
  endforeach()
  find_file(BRDFMIX_LABEL_FONT DejaVuSans.ttf PATHS ${brdfmix_font_dirs} NO_DEFAULT_PATH)
  if(BRDFMIX_LABEL_FONT)
    install(FILES ${BRDFMIX_LABEL_FONT} DESTINATION brdfmix/fonts)
  else()
    message(STATUS "DejaVuSans.ttf not found: the wheel carries no label font (labels use a system font)")
  endif()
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
    BRDFMIX_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
    BRDFMIX_FUZZ_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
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

if(BRDFMIX_BUILD_FUZZ)
  add_subdirectory(fuzz)
  if(BRDFMIX_BUILD_TESTS)
    # The readers' unit tests alone (tests named readers.*), for the sanitizer run in CI
    # (tools/sanitize.sh readers): they build from the fuzz harnesses' reader library in minutes.
    add_executable(brdfmix_reader_tests ${CMAKE_CURRENT_SOURCE_DIR}/tests/io/hostile_files_test.cpp
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/io/merl_io_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/tests/io/nbrdf_test.cpp
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/io/nbrdf_hdf5_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/tests/fit/lut_test.cpp)
    target_link_libraries(brdfmix_reader_tests PRIVATE brdfmix_fuzz_readers GTest::gtest GTest::gtest_main)
    target_include_directories(brdfmix_reader_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    target_compile_definitions(brdfmix_reader_tests PRIVATE
      BRDFMIX_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
      BRDFMIX_FUZZ_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
    gtest_discover_tests(brdfmix_reader_tests TEST_PREFIX "readers." DISCOVERY_TIMEOUT 120)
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
