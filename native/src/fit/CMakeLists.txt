# Lobe models fitted to a table (non-negative least squares inside) and the LUT texture they bake
# to, written and read as image files (hence io).
brdfmix_folder(fit SOURCES lobe_fit.cpp lobe_model.cpp lut.cpp nnls.cpp
               DEPENDS base brdf io)
target_link_libraries(brdfmix_fit PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
