# Lobe models fitted to a material's samples (fit_samples: the fixed sample set and its values), the
# roughness search (nelder_mead) and colour solve (nnls inside; small_qp for the renderable Fresnel
# terms) of lobe_fit, and the LUT texture a fit bakes to, written and read as image files (hence io).
brdfmix_folder(fit SOURCES fit_samples.cpp lobe_fit.cpp lobe_model.cpp lut.cpp nelder_mead.cpp nnls.cpp small_qp.cpp
               DEPENDS base brdf io)
target_link_libraries(brdfmix_fit PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
