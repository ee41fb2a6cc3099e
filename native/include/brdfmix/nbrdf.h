#pragma once
// Neural-BRDF networks as published by Sztrajman et al. 2021 (../shared/data/README.md): NAME.h5
// (Keras 2.2 weights) + NAME.json (architecture). 6 -> 21 (ReLU) -> 21 (ReLU) -> 3 (linear), then
// exp(x) - 1, on Rusinkiewicz inputs (sin th, 0, cos th, sin td cos pd, sin td sin pd, cos td).
#include <string>

#include "brdfmix/material.h"

namespace brdfmix {

/// The Material for NAME.h5 (NAME.json beside it). Throws IoError / FormatError naming the file
/// (missing or mismatched .json, wrong layer shapes, non-finite weights).
MaterialPtr open_nbrdf_material(const std::string& h5_path);

}  // namespace brdfmix
