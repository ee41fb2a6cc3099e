# Image slices of a table, their features' normalisation and the distances between them (the data
# every clustering and reduction method reads).
brdfmix_folder(slices SOURCES feature_normalization.cpp image_slice.cpp pairwise_distances.cpp
               DEPENDS base brdf)
target_link_libraries(brdfmix_slices PUBLIC Eigen3::Eigen)
