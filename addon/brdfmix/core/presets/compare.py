"""Comparing two bakes of the same preset in the units that matter, not bytes.

A preset re-derived on another CPU is rarely bit-identical to the shipped one: glibc picks its
exp/log/pow code per CPU (with FMA or without; they differ in the last bit for ~1 input in 1500),
numpy and OpenBLAS pick SIMD kernels per CPU, and the lobe fit's Nelder-Mead search turns a last-bit
difference into another path through a flat valley of the objective (the alpha of a lobe the fit left
unlit is not constrained at all). What must hold is what a user sees, so two bakes match when

    every GGX alpha agrees to ALPHA_RTOL (1e-3) relative (alphas of lobes whose colour is zero in both
    are not compared: they render nothing, and the fit leaves them anywhere along a flat direction of
    its objective, e.g. rose-gold's first lobe), and every LUT texel agrees to TEXEL_RTOL
    (1e-3) relative to its term's scale (the largest value of that term's colour channel over the
    cos(theta_o) bins: a near-zero texel of a bright lobe is judged against the lobe, not against 0),

or, where they do not, when their renders do: brdfmix's renderer under the thumbnail lighting
(core/thumbnails.py), displayed as the thumbnails are (1 - exp(-radiance)), differ by less than
DELTA_E_MAX (0.05) CIEDE2000 at every pixel of the sphere (a difference below ~1 is invisible side by
side). Otherwise they differ. compare_models says which rule decided and the measured worst values."""

from dataclasses import dataclass, field

import numpy as np

ALPHA_RTOL = 1e-3
TEXEL_RTOL = 1e-3
DELTA_E_MAX = 0.05
RENDER_SIZE = 64
TOLERANCES = (
    f"alphas relative {ALPHA_RTOL:g}, LUT texels relative {TEXEL_RTOL:g}, else rendered CIEDE2000 < {DELTA_E_MAX:g}"
)


@dataclass
class Comparison:
    """The outcome of comparing bakes: `rule` is 'identical', 'tolerance' (alphas and texels within
    ALPHA_RTOL / TEXEL_RTOL), 'render' (beyond them, but renders within DELTA_E_MAX) or 'differs'."""

    rule: str
    alpha_rel: float = 0.0
    texel_rel: float = 0.0
    delta_e: float = 0.0
    details: dict = field(default_factory=dict)

    @property
    def matches(self):
        return self.rule != "differs"

    def describe(self):
        """One line for a user: the verdict, the rule that decided it and the numbers it used."""
        measured = (
            f"alphas {self.alpha_rel:.1e}, texels {self.texel_rel:.1e} relative, rendered dE00 {self.delta_e:.3g}"
        )
        if self.rule == "identical":
            return "matches (identical bytes)"
        if self.rule == "tolerance":
            return (
                f"matches within tolerance (alphas relative <= {ALPHA_RTOL:g}, LUT texels relative <= "
                f"{TEXEL_RTOL:g}; measured {measured})"
            )
        if self.rule == "render":
            return (
                f"matches: renders agree (CIEDE2000 < {DELTA_E_MAX:g}) where alphas/texels exceed "
                f"{ALPHA_RTOL:g}/{TEXEL_RTOL:g} relative (measured {measured})"
            )
        return (
            f"DIFFERS: rendered CIEDE2000 {self.delta_e:.3g} >= {DELTA_E_MAX:g} and alphas/texels beyond "
            f"{ALPHA_RTOL:g}/{TEXEL_RTOL:g} relative (measured {measured})"
        )


def relative_difference(a, b):
    """max |a - b| / max(|a|, |b|) over elements (0 where both are 0); inf if the shapes differ."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        return float("inf")
    scale = np.maximum(np.abs(a), np.abs(b))
    diff = np.abs(a - b)
    nz = scale > 0
    return float((diff[nz] / scale[nz]).max()) if nz.any() else 0.0


def _texels(model):
    """(terms, bins, 3): the diffuse colour then each lobe's, per cos(theta_o) bin (the LUT's rows)."""
    return np.concatenate([np.asarray(model["diffuse"], np.float64)[None], np.asarray(model["lobes"], np.float64)])


def texel_difference(a, b):
    """max over texels of |a - b| / (the term's channel maximum of max(|a|, |b|)); inf if shapes differ."""
    a, b = _texels(a), _texels(b)
    if a.shape != b.shape:
        return float("inf")
    scale = np.maximum(np.abs(a), np.abs(b)).max(axis=1, keepdims=True)
    diff = np.abs(a - b)
    nz = np.broadcast_to(scale > 0, diff.shape)
    return float((diff / np.where(scale > 0, scale, 1.0))[nz].max()) if nz.any() else 0.0


def display(radiance):
    """Linear radiance RGB -> linear display RGB in [0, 1), as the thumbnails show it (1 - exp(-x),
    core/thumbnails.py; sRGB encoding is left to the Lab conversion)."""
    return 1.0 - np.exp(-np.clip(np.asarray(radiance, dtype=np.float64)[..., :3], 0.0, None))


def displayed(model, size=RENDER_SIZE):
    """(display RGB (size, size, 3), sphere mask) of a model under the thumbnail lighting."""
    from .. import bridge, thumbnails

    rgba = bridge.render_model(
        model,
        size=size,
        lights=thumbnails.three_lights(),
        environment=thumbnails.AMBIENT,
        env_samples=thumbnails.ENV_SAMPLES,
    )
    _, inside = bridge.sphere_normals(size)
    return display(rgba), inside


def delta_e_max(a, b, mask):
    """Largest CIEDE2000 over the masked pixels of two display-RGB images in [0, 1] (see display)."""
    from ..native import native

    la = native.linear_srgb_to_lab(np.ascontiguousarray(np.clip(np.asarray(a)[mask], 0, 1), dtype=np.float64))
    lb = native.linear_srgb_to_lab(np.ascontiguousarray(np.clip(np.asarray(b)[mask], 0, 1), dtype=np.float64))
    return float(np.max(native.ciede2000(la, lb)))


def _lit_lobes(a, b):
    """Mask of the lobes with a non-zero colour in either model. An unlit lobe (all-zero colour: the fit
    had no use for it) renders nothing whatever its alpha, and its alpha is not determined by the data
    (a flat direction of the objective, where the refit may land anywhere): it is not compared."""

    def lit(m):
        lobes = np.abs(np.asarray(m["lobes"], np.float64))
        return lobes.max(axis=(1, 2)) > 0 if lobes.size else np.zeros(len(m["alphas"]), dtype=bool)

    return lit(a) | lit(b)


def compare_models(reference, other):
    """Comparison of two baked models (bridge model dicts: alphas, diffuse, lobes, smith_g)."""
    if reference.get("smith_g") != other.get("smith_g") or np.shape(reference["alphas"]) != np.shape(other["alphas"]):
        return Comparison(
            "differs",
            float("inf"),
            float("inf"),
            float("inf"),
            {"structure": "different Smith masking or number of lobes"},
        )
    alpha_rel = relative_difference(
        *(np.asarray(m["alphas"])[_lit_lobes(reference, other)] for m in (reference, other))
    )
    texel_rel = texel_difference(reference, other)
    a, mask = displayed(reference)
    b, _ = displayed(other)
    de = delta_e_max(a, b, mask)
    if np.array_equal(reference["alphas"], other["alphas"]) and texel_rel == 0:
        rule = "identical"
    elif alpha_rel <= ALPHA_RTOL and texel_rel <= TEXEL_RTOL:
        rule = "tolerance"
    elif de < DELTA_E_MAX:
        rule = "render"
    else:
        rule = "differs"
    return Comparison(rule, alpha_rel, texel_rel, de)


@dataclass
class Verification:
    """A preset checked against its re-derivation: `files` {file name: identical bytes} for every file
    (preset.json included) and `bakes` {smith_g: Comparison}. It matches when every bake does."""

    files: dict
    bakes: dict

    @property
    def identical(self):
        return all(self.files.values())

    @property
    def matches(self):
        return self.identical or all(c.matches for c in self.bakes.values())

    @property
    def rule(self):
        """The rule that decided: the weakest over the bakes ('identical' < 'tolerance' < 'render' < 'differs')."""
        if self.identical:
            return "identical"
        order = ("identical", "tolerance", "render", "differs")
        return max((c.rule for c in self.bakes.values()), key=order.index, default="differs")

    def describe(self):
        """One line: 'matches (...)' or 'DIFFERS: ...', with the tolerance applied and the worst values."""
        if self.identical:
            return "matches (identical bytes)"
        worst = {"alpha_rel": 0.0, "texel_rel": 0.0, "delta_e": 0.0}
        for c in self.bakes.values():
            for key in worst:
                worst[key] = max(worst[key], getattr(c, key))
        overall = Comparison(self.rule if self.rule != "identical" else "tolerance", **worst)
        differing = [name for name, same in self.files.items() if not same]
        return f"{overall.describe()}; bytes differ in {', '.join(differing)}"

    def to_json(self):
        return {
            "matches": self.matches,
            "identical": self.identical,
            "rule": self.rule,
            "tolerances": TOLERANCES,
            "files": dict(self.files),
            "bakes": {
                s: {"rule": c.rule, "alpha_rel": c.alpha_rel, "texel_rel": c.texel_rel, "delta_e_max": c.delta_e}
                for s, c in self.bakes.items()
            },
        }
