# libFuzzer harnesses for the C++ readers (tools/fuzz.sh builds them with clang, ASan + UBSan, in
# build/sanitize). They link a library of just the readers' sources, so the harnesses build (and
# a fuzz run starts) without compiling the whole core; in the same build dir the objects equal the
# core's (same flags), so ccache compiles each once.
set(BRDFMIX_SRC ${CMAKE_CURRENT_SOURCE_DIR}/../src)
add_library(brdfmix_fuzz_readers STATIC
  ${BRDFMIX_SRC}/base/regular_file.cpp ${BRDFMIX_SRC}/base/mapped_file.cpp ${BRDFMIX_SRC}/base/atomic_file.cpp
  ${BRDFMIX_SRC}/io/merl_io.cpp ${BRDFMIX_SRC}/brdf/merl_grid.cpp ${BRDFMIX_SRC}/io/material.cpp
  ${BRDFMIX_SRC}/brdf/tabular_brdf.cpp ${BRDFMIX_SRC}/slices/image_slice.cpp
  ${BRDFMIX_SRC}/io/nbrdf.cpp ${BRDFMIX_SRC}/io/nbrdf_hdf5.cpp ${BRDFMIX_SRC}/io/nbrdf_kernel.cpp ${BRDFMIX_SRC}/io/nbrdf_kernel_avx2.cpp
  ${BRDFMIX_SRC}/base/cpu_features.cpp ${BRDFMIX_SRC}/fit/lut.cpp ${BRDFMIX_SRC}/fit/lobe_model.cpp
  ${BRDFMIX_SRC}/io/image_io.cpp)
# The same per-file options as the io target's (source properties are per directory).
set_source_files_properties(${BRDFMIX_SRC}/io/nbrdf_kernel.cpp PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")
if(BRDFMIX_AVX2_TARGET)
  set_source_files_properties(${BRDFMIX_SRC}/io/nbrdf_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
endif()
target_compile_options(brdfmix_fuzz_readers PRIVATE ${BRDFMIX_WARNINGS})
target_include_directories(brdfmix_fuzz_readers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../include)
target_include_directories(brdfmix_fuzz_readers SYSTEM PRIVATE ${BRDFMIX_TINYEXR_INCLUDE_DIR} ${BRDFMIX_STB_INCLUDE_DIR})
target_link_libraries(brdfmix_fuzz_readers PUBLIC Eigen3::Eigen Threads::Threads
                      PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB)
foreach(harness fuzz_merl fuzz_nbrdf fuzz_lut fuzz_lut_exr)
  add_executable(${harness} ${harness}.cpp)
  target_link_libraries(${harness} PRIVATE brdfmix_fuzz_readers)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
endforeach()
