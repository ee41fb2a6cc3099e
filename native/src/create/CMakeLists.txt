# The creation space: d-dimensional Delaunay triangulation, blending of tables and the masked error
# of a blend.
# delaunay_d.cpp is the only file that sees CGAL. It is compiled on its own, so CGAL's flags
# (-frounding-math) stay on it and off the rest of the folder, and CGAL's headers, which trip
# -Wextra in places we do not own, keep -Wall -Werror only; its object is part of brdfmix_create.
add_library(brdfmix_create_cgal OBJECT delaunay_d.cpp)
target_include_directories(brdfmix_create_cgal PRIVATE ${BRDFMIX_INCLUDE_DIR})
target_link_libraries(brdfmix_create_cgal PRIVATE brdfmix_base Eigen3::Eigen CGAL::CGAL)
target_compile_options(brdfmix_create_cgal PRIVATE ${BRDFMIX_WARNINGS_THIRD_PARTY_HEADERS})

brdfmix_folder(create SOURCES blend.cpp masked_rmse.cpp
               DEPENDS base brdf)
target_link_libraries(brdfmix_create PUBLIC Eigen3::Eigen PRIVATE brdfmix_create_cgal)
