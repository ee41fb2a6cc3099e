#pragma once
// The built-in procedural database: physically based analytic materials spanning MERL's
// categories, tabulated on demand. Deterministic, no download.
// Models: GGX + height-correlated Smith microfacet lobes with exact Fresnel (microfacet.h,
// fresnel.h), Lambert / Oren-Nayar diffuse (diffuse.h), Charlie sheen and a retro-reflection lobe
// (sheen.h), clear coats and sheen layers with an energy-conserving reciprocal coupling (layered.h).
// Every material is reciprocal, non-negative and has directional albedo <= 1 per channel.
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "brdfmix/brdf/brdf_evaluator.h"
#include "brdfmix/io/material.h"

namespace brdfmix {

/// One built-in material: an analytic model built on first use (building measures albedos for the
/// layer couplings and normalisations, ~10-100 ms) and tabulated on each table() call.
class BuiltinMaterial : public Material {
 public:
  using Builder = std::function<std::shared_ptr<const BrdfEvaluator>()>;
  /// @param[in] name      kebab-case name ("gold-polished")
  /// @param[in] category  one of builtin_categories()
  /// @param[in] build     makes the model (called once, thread-safe)
  BuiltinMaterial(std::string name, std::string category, Builder build);

  const std::string& name() const override { return name_; }
  std::string source() const override { return "builtin"; }
  std::string kind() const override { return "builtin"; }
  TabularBrdf table() const override;
  SlicePlane slice_plane() const override;

  std::string category() const override { return category_; }
  /// The analytic model (built on first call).
  const BrdfEvaluator& evaluator() const;

 private:
  std::string name_, category_;
  Builder build_;
  mutable std::once_flag once_;
  mutable std::shared_ptr<const BrdfEvaluator> model_;
};

/// All built-in materials, in a fixed order (each a BuiltinMaterial).
std::vector<MaterialPtr> builtin_materials();

/// N deterministic, physically based random materials from the built-in families (the database
/// "builtin:N"): material i draws its family (metal, paint, metallic paint, plastic, phenolic, fabric,
/// rubber, wood, stone; in turn) and its parameters (conductor index among the built-in metals'
/// measured ones, albedos, roughness, coat index of refraction, sheen) from a counter-based hash of
/// i, so the first M materials of builtin:N are those of builtin:M. Names say what they are:
/// "<colour>-<family>-<finish>-<i>", e.g. "red-plastic-glossy-0012", "gold-metal-satin-0000".
/// @throws InvalidArgument  n < 1 or n > 100000
std::vector<MaterialPtr> builtin_random_materials(int n);

/// The categories used, in a fixed order: "metal", "paint", "metallic-paint", "plastic",
/// "phenolic", "fabric", "rubber", "wood", "stone".
std::vector<std::string> builtin_categories();

}  // namespace brdfmix
