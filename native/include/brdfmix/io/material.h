#pragma once
// One interface over every source of measured materials (docs/PIPELINE.md §0): a MERL .binary file,
// a neural-BRDF network, a built-in procedural model, later created materials. Each yields the
// same full table on the MERL grid and the same phi_d = 90 deg plane for image slices.
#include <memory>
#include <string>

#include "brdfmix/brdf/tabular_brdf.h"
#include "brdfmix/slices/image_slice.h"

namespace brdfmix {

class Material {
 public:
  virtual ~Material() = default;
  /// Name as the database spells it (file stem for folders).
  virtual const std::string& name() const = 0;
  /// Where it comes from: a file path, or "builtin".
  virtual std::string source() const = 0;
  /// Source kind: "merl", "nbrdf" or "builtin".
  virtual std::string kind() const = 0;
  /// Category when the source knows it (built-in: "metal", "paint", ...); "" otherwise.
  virtual std::string category() const { return ""; }
  /// The full table on the MERL grid (computed, decoded or converted on each call).
  virtual TabularBrdf table() const = 0;
  /// The phi_d = 90 deg plane; the default extracts it from table(), sources override it cheaply.
  virtual SlicePlane slice_plane() const;
};

using MaterialPtr = std::shared_ptr<const Material>;

/// The plane of a full table (shared by every Material implementation).
SlicePlane slice_plane_of(const TabularBrdf& table);

}  // namespace brdfmix
