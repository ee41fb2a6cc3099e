#include "brdfmix/brdf/tabular_evaluator.h"

#include <string>

#include "brdfmix/base/error.h"

namespace brdfmix {

TabularEvaluator::TabularEvaluator(std::shared_ptr<const TabularBrdf> table, TabularBrdf::Lookup mode)
    : table_(std::move(table)), mode_(mode) {
  if (!table_) throw InvalidArgument("TabularEvaluator: table is null");
  if (table_->values.size() != merl::kValues || table_->valid.size() != merl::kSamples)
    throw InvalidArgument("TabularEvaluator: table has " + std::to_string(table_->values.size()) + " values and " +
                          std::to_string(table_->valid.size()) + " mask entries; a MERL-grid table needs " +
                          std::to_string(merl::kValues) + " and " + std::to_string(merl::kSamples));
}

bool TabularEvaluator::eval(const double wi[3], const double wo[3], double rgb[3]) const {
  float v[3];
  if (!table_->lookup(wi, wo, mode_, v)) return false;
  for (int c = 0; c < 3; ++c) rgb[c] = v[c];
  return true;
}

}  // namespace brdfmix
