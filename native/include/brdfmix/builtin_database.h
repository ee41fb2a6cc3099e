#pragma once
// The built-in procedural database: physically based analytic materials spanning MERL's
// categories, tabulated on demand. Deterministic, no download.
#include <vector>

#include "brdfmix/material.h"

namespace brdfmix {

/// All built-in materials, in a fixed order.
std::vector<MaterialPtr> builtin_materials();

}  // namespace brdfmix
