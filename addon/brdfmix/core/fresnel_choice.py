"""Choosing, per material, between the GGX-only fit and the exportable Fresnel fit (docs/FIDELITY.md
"Choosing the Fresnel term per material"): a quick render check, both fitted models and the measured
table rendered by brdfmix's renderer at low resolution under the fidelity protocol's four setups
(3 suns + sky dome), the model with the lower mean CIEDE2000 kept. Opt-in (fit_material here for a
table; live.py's fresnel_check for a blend); bridge.fit_material's default stays GGX only.

The check's reference is a render of the table, and rendering is linear in the table: a blend's
reference is the blend of its members' references when their valid masks are the same (then every
lookup touches the same samples). ReferenceCache keeps them per database material, so the live path
checks a blend without building its full table. Its own module because it renders through fidelity,
which imports bridge (bpy-free)."""

import functools
import hashlib

import numpy as np

from . import bridge
from .cache import CACHE_FORMAT, MaterialCache, content_key
from .errors import KNOB, argument_error
from .fidelity.metrics import ENV_SETUP, SUN_SETUPS, comparison_mask, image_metrics
from .fidelity.run import _our_renders

CHECK_SIZE = 24  # px
CHECK_ENV_NODES = 512  # dome quadrature nodes (the 64 px protocol: 4096 table, 2048 model)
CHECK_SUN_SUPERSAMPLING = 4  # per axis (the 64 px protocol: 8)
CHECK_SETUPS = SUN_SETUPS + (ENV_SETUP,)
REFERENCE_FORMAT = 1  # on-disk references (ReferenceCache): bump when the renderer or the check changes


def _check_options(size=CHECK_SIZE, env_nodes=CHECK_ENV_NODES, sun_supersampling=CHECK_SUN_SUPERSAMPLING):
    return int(size), dict(env_nodes=int(env_nodes), sun_supersampling=int(sun_supersampling), albedo=False)


def reference_renders(values, valid, **check):
    """The check's reference: the table rendered under the four setups. -> {setup: (h, w, 4) float32}."""
    size, kw = _check_options(**check)
    return _our_renders(functools.partial(bridge.render_reference, values, valid), size, bridge.MARGIN, **kw)


def scores_against(references, models, **check):
    """The mean over the four setups of each model's mean CIEDE2000 against `references`
    (reference_renders), the models rendered by our renderer at the same size. -> [float]."""
    size, kw = _check_options(**check)
    mask = comparison_mask(size)
    out = []
    for model in models:
        ours = _our_renders(functools.partial(bridge.render_model, model), size, bridge.MARGIN, **kw)
        out.append(
            float(np.mean([np.mean(image_metrics(ours[s], references[s], mask)["delta_e"]) for s in CHECK_SETUPS]))
        )
    return out


def render_scores(values, valid, models, **check):
    """scores_against the table's own references (check: size, env_nodes, sun_supersampling). -> [float]."""
    return scores_against(reference_renders(values, valid, **check), models, **check)


def pick(scores, ggx_model, fresnel_model):
    """The model of the lower score with "fresnel_choice": {"ggx", "fresnel", "picked"}. A tie keeps
    GGX only (the Fresnel terms then add nothing the check sees)."""
    picked = "fresnel" if scores[1] < scores[0] else "ggx"
    model = dict(fresnel_model if picked == "fresnel" else ggx_model)
    model["fresnel_choice"] = {"ggx": float(scores[0]), "fresnel": float(scores[1]), "picked": picked}
    return model


def choose_fresnel(values, valid, ggx_model, fresnel_model, **check):
    """The fitted model with the lower render_scores against the table (pick)."""
    return pick(render_scores(values, valid, [ggx_model, fresnel_model], **check), ggx_model, fresnel_model)


def fit_material(values, valid, fresnel_ior=1.5, fresnel_exportable=True, **fit):
    """bridge.fit_material without and with Fresnel terms of this IOR (the exportable fit by default, the
    one measured), and the one choose_fresnel keeps (~0.15 s beside the second fit). fit: the other
    arguments of bridge.fit_material. -> its model dict, with "fresnel_choice"."""
    check_ior(fresnel_ior, "fresnel_choice.fit_material")
    plain = bridge.fit_material(values, valid, **fit)
    fresnel = bridge.fit_material(values, valid, fresnel_ior=fresnel_ior, fresnel_exportable=fresnel_exportable, **fit)
    return choose_fresnel(values, valid, plain, fresnel)


def check_ior(fresnel_ior, who):
    """InvalidArgument when there is no Fresnel IOR to check (the check compares fits without and with)."""
    if not float(fresnel_ior or 0.0):
        raise argument_error(
            f"{who} chooses between fits with and without Fresnel terms; pass {KNOB}", "fresnel_ior", "1.5"
        )


def mask_digest(valid):
    """A short digest of a valid mask: members with equal digests blend their references exactly."""
    return hashlib.sha256(np.packbits(np.asarray(valid, dtype=bool)).tobytes()).hexdigest()[:32]


class ReferenceCache(MaterialCache):
    """reference_renders of database materials at the default check settings, keyed by (database
    content hash, material name), in memory (max_items, ~37 KB each) and on disk (core/cache.py
    MaterialCache), so a material's table is rendered once per machine (live.SampleCache keeps one)."""

    folder = "fresnel_check"

    def __init__(self, max_items=1024, disk=True):
        super().__init__(max_items, disk)

    @staticmethod
    def _key(atlas, name):
        return (atlas.database_identity_["content_hash"], str(name))

    @staticmethod
    def _disk_key(key):
        size, kw = _check_options()
        return content_key(CACHE_FORMAT, "fresnel-check", REFERENCE_FORMAT, size, kw, *key)

    def is_stored(self, atlas, name):
        return self._is_stored(self._key(atlas, name))

    def store_table(self, atlas, name, values, valid):
        """Renders and keeps the references of material `name` from its table (values, valid)."""
        images = reference_renders(values, valid)
        item = (images, mask_digest(valid))
        if self.disk is not None:
            stack = np.stack([images[s] for s in CHECK_SETUPS]).astype(np.float32)
            self.disk.store(self._disk_key(self._key(atlas, name)), stack, np.frombuffer(item[1].encode(), np.uint8))
        return self._remember(self._key(atlas, name), item)

    def get(self, atlas, name, table):
        """({setup: image}, mask digest) of material `name`; table(name) -> (values, valid) is called only
        when neither memory nor disk has them."""
        key = self._key(atlas, name)
        hit = self._memory(key)
        if hit is not None:
            return hit
        item = self._load(key)
        if item is not None:
            return self._remember(key, item)
        values, valid = table(name)
        return self.store_table(atlas, name, values, valid)

    def _load(self, key):
        pair = self._stored_pair(key)
        if pair is None:
            return None
        size, _ = _check_options()
        if pair[0].shape != (len(CHECK_SETUPS), size, size, 4) or pair[0].dtype != np.float32 or pair[1].shape != (32,):
            return None  # damaged or foreign (checked on the memory map, before reading it): re-rendered
        stack, digest = np.array(pair[0]), bytes(np.asarray(pair[1], np.uint8)).decode("ascii", "replace")
        if not np.isfinite(stack).all():
            return None
        return {s: stack[i] for i, s in enumerate(CHECK_SETUPS)}, digest

    def blend(self, atlas, weights, table):
        """The references of sum_i w_i material_i for weights {name: w}, or None when the blend is not
        exact (members' valid masks differ, or a negative weight of an extrapolation that the table
        blend may clamp): then render the blended table instead."""
        items = [self.get(atlas, n, table) for n in weights]
        w = [float(weights[n]) for n in weights]
        if min(w) < 0 or len({digest for _, digest in items}) != 1:
            return None
        return {s: sum(wi * images[s] for wi, (images, _) in zip(w, items)).astype(np.float32) for s in CHECK_SETUPS}
