"""How faithfully Blender shows a fitted material (docs/BLENDER.md "Measuring fidelity fairly"), bpy-free:
fit and bake each material, launch Blender in background on blender/render_job.py to render the LUT
materials, and compare the EXRs with brdfmix's renderer.

Protocol: the camera and framing of sphere_renderer.h; four setups: one sun at 30, 75, 120 degrees
from the view raised 20 degrees (irradiance 3), and the environment "env": the renderer's sky dome
(sphere_renderer.h, SkyDome: a smooth sky with a sun glow) as a world node tree, which Cycles samples
by importance; a uniform white world (radiance 1: its image is the directional albedo). Our renderer
also renders the earlier environment, the sky as 128 lamps ("lamp_sky"), for the fitted model only:
Cycles 3.4 samples one lamp per path, so there its noise, not the fit, dominated. A Lambert material is rendered
first as calibration. Pixels compared: those whose footprint lies wholly on the sphere with
theta_o < 80 degrees. Per material and setup: CIEDE2000 after one exposure set from the reference
(its 99th percentile maps to 1, then clamp to [0, 1]), HDR relative RMSE; albedo error is the
relative L1 difference of the white-world images. Comparisons (keys of a --json row, each followed by _delta_e_mean, _delta_e_p95, _rel_rmse,
_env_delta_e_mean, _env_rel_rmse, _albedo_error, _albedo_ring_error, _sun30/75/120_delta_e_mean):
  fit_cycles_vs_measured          (a) our LUT fit rendered by Cycles vs the measured table;
  fit_ours_vs_measured            the same fitted model in our renderer (what the fit alone costs;
                                  also _lamp_sky_delta_e_mean, _lamp_sky_rel_rmse);
  constant_cycles_vs_measured     (b) the constant-colour fit of the same lobe count, in Cycles;
  constant_ours_vs_measured       (b) in our renderer;
  principled_cycles_vs_measured   (c) the Principled-like fit (core/principled_fit.py), in Cycles;
  principled_ours_vs_measured     (c) in our renderer;
  cycles_vs_fitted_model          Cycles vs our renderer of the same baked model (the bridge itself);
  cycles_vs_eevee, eevee_vs_measured   EEVEE (materials in `eevee_materials`, env included; EEVEE
                                  Next gets EEVEE_NEXT_OPTIONS: the dome's glow extracted as a sun).
The baselines (b), (c) are rendered by Cycles under the three suns and the white world; their env
numbers in the *_cycles_* keys come from Cycles only when `baselines_env` is set (the env costs
ENV_SAMPLE_FACTOR times the samples: see _setups_for_job). Albedo: albedo_error is the relative L1 of the white-world
pixels (Monte Carlo noise included); albedo_ring_error compares the directional albedo itself,
the white-world image averaged over rings of equal theta_o (for an isotropic BRDF under a uniform
world every pixel of a ring has the same value, so the ring mean removes pixel noise, not error).

Modules: metrics (pixels compared, per-image and per-setup numbers), run (fits, bakes, the Blender
child, the comparisons: run_fidelity), report (write_report, docs/FIDELITY.md). Every name is
importable from here."""

from .metrics import (
    ALBEDO_RINGS,
    ALBEDO_SETUP,
    ENV_SETUP,
    LAMP_SKY,
    SUN_SETUPS,
    THETA_O_MAX,
    albedo_error,
    albedo_ring_error,
    comparison_mask,
    image_metrics,
    summarize,
)
from .report import GOALS, P90_GOAL, env_p90, holdout_section, shortcomings, write_pictures, write_report
from .run import (
    CALIBRATION,
    CALIBRATION_ALBEDO,
    EEVEE_NEXT_OPTIONS,
    ENGINES,
    ENV_NODES_MODEL,
    ENV_NODES_REFERENCE,
    ENV_SAMPLE_FACTOR,
    JOB_SCRIPT,
    SUN_SAMPLE_FACTOR,
    SUN_SUPERSAMPLING,
    WHITE_SAMPLE_FACTOR,
    blender_environment,
    blender_version,
    public,
    run_blender,
    run_fidelity,
)

__all__ = [
    "ALBEDO_RINGS",
    "ALBEDO_SETUP",
    "CALIBRATION",
    "CALIBRATION_ALBEDO",
    "EEVEE_NEXT_OPTIONS",
    "ENGINES",
    "ENV_NODES_MODEL",
    "ENV_NODES_REFERENCE",
    "ENV_SAMPLE_FACTOR",
    "ENV_SETUP",
    "GOALS",
    "JOB_SCRIPT",
    "LAMP_SKY",
    "P90_GOAL",
    "SUN_SAMPLE_FACTOR",
    "SUN_SETUPS",
    "SUN_SUPERSAMPLING",
    "THETA_O_MAX",
    "WHITE_SAMPLE_FACTOR",
    "albedo_error",
    "albedo_ring_error",
    "blender_environment",
    "blender_version",
    "comparison_mask",
    "env_p90",
    "holdout_section",
    "image_metrics",
    "public",
    "run_blender",
    "run_fidelity",
    "shortcomings",
    "summarize",
    "write_pictures",
    "write_report",
]
