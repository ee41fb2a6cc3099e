# Errors, progress and cancellation, deterministic threads, CPU feature detection, memory-mapped
# and atomically written files, regular-file checks: what every other folder builds on (std only).
brdfmix_folder(base SOURCES atomic_file.cpp cpu_features.cpp mapped_file.cpp regular_file.cpp)
target_link_libraries(brdfmix_base PUBLIC Threads::Threads)
