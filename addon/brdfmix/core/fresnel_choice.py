"""Choosing, per material, between the GGX-only fit and the exportable Fresnel fit at bake time
(docs/FIDELITY.md "Choosing the Fresnel term per material"): a quick render check, both fitted models
and the measured table rendered by brdfmix's renderer at low resolution under the fidelity protocol's
four setups (3 suns + sky dome), the model with the lower mean CIEDE2000 kept. Opt-in (fit_material
here); bridge.fit_material's default stays GGX only. Its own module because it renders through
fidelity, which imports bridge (bpy-free)."""

import functools

import numpy as np

from . import bridge
from .errors import KNOB, argument_error
from .fidelity.metrics import ENV_SETUP, SUN_SETUPS, comparison_mask, image_metrics
from .fidelity.run import _our_renders

CHECK_SIZE = 24  # px
CHECK_ENV_NODES = 512  # dome quadrature nodes (the 64 px protocol: 4096 table, 2048 model)
CHECK_SUN_SUPERSAMPLING = 4  # per axis (the 64 px protocol: 8)


def render_scores(
    values, valid, models, size=CHECK_SIZE, env_nodes=CHECK_ENV_NODES, sun_supersampling=CHECK_SUN_SUPERSAMPLING
):
    """The mean over the four setups of each model's mean CIEDE2000 against the table, all rendered by
    our renderer at `size` px (the fidelity protocol's exposure and compared pixels). -> [float]."""
    mask = comparison_mask(size)
    kw = dict(env_nodes=env_nodes, sun_supersampling=sun_supersampling, albedo=False)
    ref = _our_renders(functools.partial(bridge.render_reference, values, valid), size, bridge.MARGIN, **kw)
    out = []
    for model in models:
        ours = _our_renders(functools.partial(bridge.render_model, model), size, bridge.MARGIN, **kw)
        out.append(
            float(
                np.mean([np.mean(image_metrics(ours[s], ref[s], mask)["delta_e"]) for s in SUN_SETUPS + (ENV_SETUP,)])
            )
        )
    return out


def choose_fresnel(values, valid, ggx_model, fresnel_model, **check):
    """The fitted model with the lower render_scores (check: its size, env_nodes, sun_supersampling), with
    "fresnel_choice": {"ggx": score, "fresnel": score, "picked": "ggx" or "fresnel"}. A tie keeps GGX
    only (the Fresnel terms then add nothing the check sees)."""
    scores = render_scores(values, valid, [ggx_model, fresnel_model], **check)
    picked = "fresnel" if scores[1] < scores[0] else "ggx"
    model = dict(fresnel_model if picked == "fresnel" else ggx_model)
    model["fresnel_choice"] = {"ggx": scores[0], "fresnel": scores[1], "picked": picked}
    return model


def fit_material(values, valid, fresnel_ior=1.5, fresnel_exportable=True, **fit):
    """bridge.fit_material without and with Fresnel terms of this IOR (the exportable fit by default, the
    one measured), and the one choose_fresnel keeps (~0.15 s beside the second fit). fit: the other
    arguments of bridge.fit_material. -> its model dict, with "fresnel_choice"."""
    if not float(fresnel_ior or 0.0):
        raise argument_error(
            f"fresnel_choice.fit_material chooses between fits with and without Fresnel terms; pass {KNOB}",
            "fresnel_ior",
            "1.5",
        )
    plain = bridge.fit_material(values, valid, **fit)
    fresnel = bridge.fit_material(values, valid, fresnel_ior=fresnel_ior, fresnel_exportable=fresnel_exportable, **fit)
    return choose_fresnel(values, valid, plain, fresnel)
