# Material sources (MERL files, neural BRDFs, the built-in models), databases of them, and image
# files. JSON is read in nbrdf.cpp only, HDF5 by brdfmix's own nbrdf_hdf5.cpp; tinyexr and stb are
# seen by image_io.cpp only.
brdfmix_folder(io SOURCES builtin_database.cpp database.cpp image_io.cpp material.cpp merl_io.cpp nbrdf.cpp
               nbrdf_hdf5.cpp nbrdf_kernel.cpp nbrdf_kernel_avx2.cpp tabulate.cpp
               DEPENDS base brdf slices)
target_include_directories(brdfmix_io SYSTEM PRIVATE ${BRDFMIX_TINYEXR_INCLUDE_DIR} ${BRDFMIX_STB_INCLUDE_DIR})
target_link_libraries(brdfmix_io PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB)
# The portable NBRDF kernel's expm1 is written as selects GCC vectorises only when FP compares may
# not trap (Clang's default; brdfmix never enables FP exceptions). Values are unchanged.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(nbrdf_kernel.cpp PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")
endif()
# Only the *_avx2.cpp files get AVX2 + FMA (native/CMakeLists.txt decides whether the target has it).
if(BRDFMIX_AVX2_TARGET AND MSVC)
  set_source_files_properties(nbrdf_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "/arch:AVX2")
elseif(BRDFMIX_AVX2_TARGET)
  set_source_files_properties(nbrdf_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
endif()
