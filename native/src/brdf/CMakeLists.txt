# The MERL grid, tables on it, the evaluator interface and the analytic models (microfacet,
# Fresnel, diffuse, sheen, layered) with their albedo.
brdfmix_folder(brdf SOURCES albedo.cpp diffuse.cpp fresnel.cpp layered.cpp merl_grid.cpp microfacet.cpp sheen.cpp
               tabular_brdf.cpp tabular_evaluator.cpp
               DEPENDS base)
