"""Re-deriving presets from their database: the deterministic refit of a recipe (Deriver, rederive)
and the check of a preset folder against it (verify: bytes, then the tolerances of compare.py, since
another CPU refits to the last bit differently) (bpy-free)."""

import json
import os
import tempfile

from ..errors import InvalidArgument
from .compare import Verification, compare_models
from .format import DEFAULT_FIT, PRESET_FILE, SMITH_VARIANTS, load_preset
from .writing import write_preset


# --------------------------------------------------------------------------------------------------
# Deriving from a database
# --------------------------------------------------------------------------------------------------
class Deriver:
    """Re-creates recipes' materials from one database, fitting each distinct atlas once and sampling
    each database material once (core/live.py)."""

    def __init__(self, database):
        from .. import live

        self.database = database
        self._identity = None
        self._atlases = {}
        self.samples = live.SampleCache()

    @property
    def identity(self):
        if self._identity is None:
            self._identity = self.database.identity()
        return self._identity

    def check(self, recipe):
        """InvalidArgument "re-derive needs database X (hash ...)" unless this is the recipe's database."""
        want = recipe["database"]
        if want["content_hash"] != self.identity["content_hash"]:
            raise InvalidArgument(
                f"re-derive needs {want.get('kind')} database '{want.get('path')}' "
                f"({want.get('materials')} materials, hash {want['content_hash']}); "
                f"'{self.identity['path']}' has hash {self.identity['content_hash']}"
            )

    def atlas(self, recipe):
        """The fitted Atlas a recipe names (Atlas.from_recipe, cached)."""
        from ..atlas import Atlas

        self.check(recipe)
        key = json.dumps(recipe["atlas"], sort_keys=True)
        if key not in self._atlases:
            self._atlases[key] = Atlas.from_recipe(recipe, self.database)
        return self._atlases[key]

    def fitted_atlas(self, atlas_params):
        """An atlas fitted with `atlas_params` (Atlas keywords), for writing recipes."""
        from ..atlas import Atlas

        key = "params:" + json.dumps(atlas_params, sort_keys=True)
        if key not in self._atlases:
            self._atlases[key] = Atlas(**atlas_params).fit(self.database)
        return self._atlases[key]

    def models(self, recipe, fit=None, smith_variants=SMITH_VARIANTS):
        """({smith_g: model}, weights, simplex) of a recipe's material: the live fit of its blend
        (live.create_state, what api.create_material does), deterministic."""
        from .. import live

        fit = dict(DEFAULT_FIT, **(fit or {}))
        atlas = self.atlas(recipe)
        out, state = {}, None
        for smith in smith_variants:
            state = live.state_from_recipe(
                atlas, recipe, n_lobes=int(fit["n_lobes"]), n_bins=int(fit["n_bins"]), smith_g=smith, cache=self.samples
            )
            out[smith] = state.model
        return out, state.record["weights"], state.record["simplex"][0]


def rederive(preset, database, deriver=None):
    """({smith_g: model}, weights, simplex) of a preset re-fitted from its database (InvalidArgument if
    the database is not the recipe's, or the preset has no recipe)."""
    if isinstance(preset, (str, os.PathLike)):
        preset = load_preset(preset)
    if preset.meta["recipe"] is None:
        raise InvalidArgument(
            f"preset '{preset.name}' has no recipe (it was saved without its database); "
            f"it renders but cannot be re-derived"
        )
    deriver = deriver or Deriver(database)
    return deriver.models(preset.meta["recipe"], preset.meta["fit"], preset.smith_variants)


def verify(preset, database, deriver=None):
    """Re-derives a preset into a temporary folder and compares it with the preset -> Verification:
    the bytes of every file (preset.json included) and each bake in the units of compare.py (alphas,
    LUT texels, rendered CIEDE2000), which decide whether it matches when the bytes do not."""
    if isinstance(preset, (str, os.PathLike)):
        preset = load_preset(preset)
    models, weights, simplex = rederive(preset, database, deriver)
    m = preset.meta
    with tempfile.TemporaryDirectory() as tmp:
        again = write_preset(
            tmp,
            m["name"],
            models,
            recipe=m["recipe"],
            category=m["category"],
            tags=m["tags"],
            description=m["description"],
            weights=weights,
            simplex=simplex,
            fit=m["fit"],
            thumbnail_size=_png_size(preset.thumbnail),
        )
        files = {
            name: (preset.path / name).is_file()
            and (again.path / name).is_file()
            and (preset.path / name).read_bytes() == (again.path / name).read_bytes()
            for name in sorted(set(m["files"]) | set(again.meta["files"]) | {PRESET_FILE})
        }
    bakes = (
        {} if all(files.values()) else {s: compare_models(preset.model(s), models[s]) for s in preset.smith_variants}
    )
    return Verification(files, bakes)


def _png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    return int.from_bytes(head[16:20], "big")
