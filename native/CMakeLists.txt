# Targets:
#   brdfmix_core     std + Eigen + HDF5 + nlohmann_json (databases, slices, pipeline numerics)
#   brdfmix_imageio  tinyexr + stb + zlib only (image files)
#   brdfmix_delaunay CGAL only (d-dimensional Delaunay)
#   _native          the Python module (thin bindings over the three)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3 REQUIRED)
# Image files: tinyexr + stb, compiled into src/oiio/image_io.cpp (why: that file's opening comment),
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

file(GLOB BRDFMIX_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(brdfmix_core STATIC ${BRDFMIX_CORE_SOURCES})
# Run-time dispatched kernels (cpu_features.h): the portable build stays baseline (SSE2 on x86-64,
# so one wheel runs everywhere) and only the *_avx2.cpp files get AVX2 + FMA. Elsewhere (arm64,
# macOS universal builds, other compilers) those files compile to stubs and the portable path runs.
# The portable NBRDF kernel's expm1 is written as selects GCC vectorises only when FP compares may
# not trap (Clang's default; brdfmix never enables FP exceptions). Values are unchanged.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/nbrdf_kernel.cpp PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")
endif()
file(GLOB BRDFMIX_AVX2_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*_avx2.cpp)
set(BRDFMIX_AVX2_TARGET OFF)
if(CMAKE_OSX_ARCHITECTURES)
  if(CMAKE_OSX_ARCHITECTURES STREQUAL "x86_64")
    set(BRDFMIX_AVX2_TARGET ON)
  endif()
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64|x64|i[3-6]86|x86)$")
  set(BRDFMIX_AVX2_TARGET ON)
endif()
if(BRDFMIX_AVX2_TARGET AND MSVC)
  set_source_files_properties(${BRDFMIX_AVX2_SOURCES} PROPERTIES COMPILE_OPTIONS "/arch:AVX2")
elseif(BRDFMIX_AVX2_TARGET AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${BRDFMIX_AVX2_SOURCES} PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
else()
  set(BRDFMIX_AVX2_TARGET OFF)
endif()
target_include_directories(brdfmix_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(brdfmix_core SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(brdfmix_core PUBLIC Eigen3::Eigen Threads::Threads
                      PRIVATE ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json)
target_compile_options(brdfmix_core PRIVATE ${BRDFMIX_WARNINGS})

file(GLOB BRDFMIX_IMAGEIO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/oiio/*.cpp)
add_library(brdfmix_imageio STATIC ${BRDFMIX_IMAGEIO_SOURCES})
target_include_directories(brdfmix_imageio SYSTEM PRIVATE ${BRDFMIX_TINYEXR_INCLUDE_DIR} ${BRDFMIX_STB_INCLUDE_DIR})
target_link_libraries(brdfmix_imageio PUBLIC brdfmix_core PRIVATE ZLIB::ZLIB)
target_compile_options(brdfmix_imageio PRIVATE ${BRDFMIX_WARNINGS})

file(GLOB BRDFMIX_DELAUNAY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cgal/*.cpp)
if(BRDFMIX_DELAUNAY_SOURCES)
  add_library(brdfmix_delaunay STATIC ${BRDFMIX_DELAUNAY_SOURCES})
  target_link_libraries(brdfmix_delaunay PUBLIC brdfmix_core PRIVATE CGAL::CGAL)
  target_compile_options(brdfmix_delaunay PRIVATE ${BRDFMIX_WARNINGS_THIRD_PARTY_HEADERS})
else()
  add_library(brdfmix_delaunay INTERFACE)
endif()

if(BRDFMIX_BUILD_PYTHON)
  find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB BRDFMIX_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/*.cpp)
  pybind11_add_module(_native MODULE ${BRDFMIX_BINDING_SOURCES})
  target_link_libraries(_native PRIVATE brdfmix_core brdfmix_imageio brdfmix_delaunay)
  target_compile_options(_native PRIVATE ${BRDFMIX_WARNINGS})
  target_compile_definitions(_native PRIVATE BRDFMIX_VERSION="${PROJECT_VERSION}")
  # A module that loads into any Blender (which brings its own libstdc++, OpenImageIO, OpenEXR, zlib):
  # libstdc++ linked in, and nothing exported but PyInit__native (exports.map), so nothing of ours
  # can interpose on Blender's copies or theirs on ours. libgcc stays the system's libgcc_s (in every
  # manylinux policy; static libgcc_eh would need glibc 2.35's _dl_find_object). glibc_compat.cpp
  # keeps the glibc floor at what the vendored libraries need. Shared libraries left (HDF5, GMP) are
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
  file(GLOB BRDFMIX_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*_test.cpp)
  add_executable(brdfmix_tests ${BRDFMIX_TEST_SOURCES})
  target_link_libraries(brdfmix_tests PRIVATE brdfmix_core brdfmix_imageio brdfmix_delaunay
                        GTest::gtest GTest::gtest_main)
  target_compile_options(brdfmix_tests PRIVATE ${BRDFMIX_WARNINGS})
  # hostile_files_test.cpp builds hostile .h5 files with the HDF5 C API.
  target_include_directories(brdfmix_tests SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS})
  target_link_libraries(brdfmix_tests PRIVATE ${HDF5_C_LIBRARIES})
  target_compile_definitions(brdfmix_tests PRIVATE
    BRDFMIX_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
  include(GoogleTest)
  gtest_discover_tests(brdfmix_tests DISCOVERY_TIMEOUT 60)
  # The AVX2 object must define no inline / template (weak, COMDAT) symbol: the linker could pick
  # its copy for the portable code too, which would then fault on a CPU without AVX2.
  if(BRDFMIX_AVX2_TARGET AND CMAKE_NM AND NOT MSVC)
    add_test(NAME avx2_object_defines_only_its_entry_points
             COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DARCHIVE=$<TARGET_FILE:brdfmix_core>
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/avx2_symbols.cmake)
  endif()
endif()

if(BRDFMIX_BUILD_FUZZ)
  add_subdirectory(fuzz)
  if(BRDFMIX_BUILD_TESTS)
    # The readers' unit tests alone (tests named readers.*), for the sanitizer run in CI
    # (tools/sanitize.sh readers): they build from the fuzz harnesses' reader library in minutes.
    add_executable(brdfmix_reader_tests ${CMAKE_CURRENT_SOURCE_DIR}/tests/hostile_files_test.cpp
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/merl_io_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/tests/nbrdf_test.cpp
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/lut_test.cpp)
    target_link_libraries(brdfmix_reader_tests PRIVATE brdfmix_fuzz_readers ${HDF5_C_LIBRARIES}
                          GTest::gtest GTest::gtest_main)
    target_include_directories(brdfmix_reader_tests SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS})
    target_compile_definitions(brdfmix_reader_tests PRIVATE
      BRDFMIX_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
    gtest_discover_tests(brdfmix_reader_tests TEST_PREFIX "readers." DISCOVERY_TIMEOUT 120)
  endif()
endif()

if(BRDFMIX_BUILD_BENCH)
  file(GLOB BRDFMIX_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  foreach(src ${BRDFMIX_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE brdfmix_core brdfmix_imageio brdfmix_delaunay)
  endforeach()
endif()
