#pragma once
// Anything that can be evaluated as a BRDF at a pair of directions: analytic built-in models,
// tables (by lookup), fitted lobe models. Renderers, tabulation and albedo integration take this.
#include <memory>

namespace brdfmix {

class BrdfEvaluator {
 public:
  virtual ~BrdfEvaluator() = default;
  /// RGB BRDF value (1/sr) for unit local directions wi, wo (z = surface normal, both z > 0).
  /// Returns false when the model has no value there (e.g. a table's invalid samples).
  virtual bool eval(const double wi[3], const double wo[3], double rgb[3]) const = 0;
};

}  // namespace brdfmix
