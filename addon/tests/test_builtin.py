"""The built-in database through the Python API (the physics is tested in C++:
native/tests/io/builtin_database_test.cpp — reciprocity, positivity, albedo <= 1, determinism)."""

import numpy as np

import brdfmix

CATEGORIES = {"metal", "paint", "metallic-paint", "plastic", "phenolic", "fabric", "rubber", "wood", "stone"}


def test_builtin_has_at_least_60_materials_in_every_category():
    db = brdfmix.open_database("builtin")
    assert db.kind == "builtin" and len(db) >= 60
    assert len(set(db.names)) == len(db)
    assert {db.material(n).category for n in db.names} >= CATEGORIES


def test_builtin_tables_are_deterministic_and_physical():
    db = brdfmix.open_database("builtin")
    a, va = db.table("gold-polished")
    b, vb = db.table("gold-polished")
    assert a.tobytes() == b.tobytes() and va.tobytes() == vb.tobytes()
    assert (a[:, va.astype(bool)] >= 0).all() and np.isfinite(a).all()
    # Below-horizon configurations are invalid, the rest valid: theta_h + theta_d > 90 deg at phi_d = 0.
    assert va[89, 89, 0] == 0 and va[0, 0, 0] == 1


def test_builtin_slices_put_metal_peaks_at_theta_h_zero(tmp_path):
    db = brdfmix.open_database("builtin", cache_dir=tmp_path)
    base = db.slices("native")
    for name in ("chrome-polished", "gold-polished", "black-plastic-glossy"):
        img = base.image(db.names.index(name)).sum(axis=2)
        assert np.unravel_index(np.argmax(img), img.shape)[1] == 0, name

    # A matte diffuse material varies far less across the slice than a polished metal.
    def spread(n):
        return np.ptp(base.image(db.names.index(n))[:60, :60, 1]) / base.image(db.names.index(n))[:60, :60, 1].mean()

    assert spread("gray-primer-matte") < 0.5 * spread("silver-polished")
