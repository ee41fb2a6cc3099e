"""The fidelity report's hold-out comparison (fidelity.holdout_section, env_p90): the p90 of per-material
env dE00 counts database materials only, and a hold-out quantity passes when it is within 20% of the
main run's, judged on runs whose numbers are known by construction."""

import pytest

from brdfmix.core import fidelity

KEYS = ("fit_cycles_vs_measured_env_delta_e_mean", "fit_cycles_vs_measured_delta_e_mean")


def _run(database, env_values, mean_values, created=()):
    rows = [
        {"material": f"m{i}", "created": False, KEYS[0]: e, KEYS[1]: m}
        for i, (e, m) in enumerate(zip(env_values, mean_values))
    ]
    rows += [{"material": f"c{i}", "created": True, KEYS[0]: e, KEYS[1]: e} for i, e in enumerate(created)]
    db_rows = [r for r in rows if not r["created"]]
    med = {k: sorted(r[k] for r in db_rows)[len(db_rows) // 2] for k in KEYS}  # odd counts: the middle one
    return {
        "database": database,
        "rows": rows,
        "medians": med,
        "medians_merl": med,
        "blender": "3.4.1",
        "size": 64,
        "samples": 16,
        "eevee_samples": 32,
        "eevee_materials": [],
        "n_lobes": 3,
        "n_bins": 32,
        "match_albedo": True,
        "total_seconds": 1.0,
    }


def _verdicts(lines):
    out = {}
    for line in lines:
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 5 and cells[4] in ("yes", "no"):
            out[cells[0]] = (float(cells[1]), float(cells[2]), cells[4])
    return out


def test_p90_of_eleven_values_is_the_tenth_and_ignores_created_materials():
    # numpy's linear percentile of 0.0, 0.1, ..., 1.0 at 90 is 0.9 exactly; a created 9.0 must not count
    run = _run("/d/main", [i / 10 for i in range(11)], [1.0] * 11, created=[9.0])
    assert fidelity.env_p90(run["rows"]) == pytest.approx(0.9)


def test_holdout_within_twenty_percent_passes_and_beyond_fails():
    main = _run("/d/merl_nbrdf", [0.5] * 11, [1.0] * 11)
    # hold-out: env median 0.59 (ratio 1.18: passes), mean median 1.25 (1.25: fails), p90 0.59 (passes)
    hold = _run("/d/nielsen_nbrdf", [0.59] * 3, [1.25] * 3)
    v = _verdicts(fidelity.holdout_section(hold, main, command="brdfmix fidelity X"))
    assert v["median env dE00 of (a)"] == (0.5, 0.59, "yes")
    assert v["median dE00 of (a), mean over the 4 setups"] == (1.0, 1.25, "no")
    assert v["p90 of per-material env dE00 of (a)"] == (0.5, 0.59, "yes")
