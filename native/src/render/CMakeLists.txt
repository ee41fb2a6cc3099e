# Sphere renders of any evaluator, tone mapping, and colour differences between images (the Image
# type is io's image_io.h).
brdfmix_folder(render SOURCES color_difference.cpp sphere_renderer.cpp tone_map.cpp
               DEPENDS base brdf io)
target_link_libraries(brdfmix_render PUBLIC Eigen3::Eigen)
