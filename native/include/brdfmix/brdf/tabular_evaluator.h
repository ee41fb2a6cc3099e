#pragma once
// A TabularBrdf seen as a BrdfEvaluator (for the renderer and albedo integration): trilinear
// lookup by default. Where no valid sample surrounds the query, eval returns false; callers treat
// that as 0 and count it.
#include <memory>

#include "brdfmix/brdf/brdf_evaluator.h"
#include "brdfmix/brdf/tabular_brdf.h"

namespace brdfmix {

class TabularEvaluator : public BrdfEvaluator {
 public:
  /// @param[in] table  a full MERL-grid table (#merl::kValues values, #merl::kSamples mask); shared,
  ///                   not copied. Throws InvalidArgument when null or of the wrong size.
  /// @param[in] mode   TabularBrdf::Lookup::Trilinear (default) or MerlBin
  explicit TabularEvaluator(std::shared_ptr<const TabularBrdf> table,
                            TabularBrdf::Lookup mode = TabularBrdf::Lookup::Trilinear);
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override;
  const TabularBrdf& table() const { return *table_; }

 private:
  std::shared_ptr<const TabularBrdf> table_;
  TabularBrdf::Lookup mode_;
};

}  // namespace brdfmix
