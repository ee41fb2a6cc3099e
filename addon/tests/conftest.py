"""Shared fixtures: the read-only measured data in ../shared/data and an independent numpy
decoder of the published neural-BRDF networks (h5py + numpy, no brdfmix code), used as the oracle."""

import json
import os
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SHARED_DATA = Path(os.environ.get("BRDFMIX_SHARED_DATA", ROOT.parent / "shared" / "data"))


def _data_dir(name):
    d = SHARED_DATA / name
    if not d.is_dir():  # a missing data folder fails, never skips
        raise FileNotFoundError(f"test data folder {d} is missing (expected ../shared/data beside the repo)")
    return d


@pytest.fixture(scope="session")
def merl_nbrdf_dir():
    return _data_dir("merl_nbrdf")


@pytest.fixture(scope="session")
def nielsen_nbrdf_dir():
    return _data_dir("nielsen_nbrdf")


def load_nbrdf_weights(h5_path):
    """[(kernel, bias), ...] for dense_1..3, read with h5py exactly as the data README describes."""
    import h5py

    with h5py.File(h5_path, "r") as f:
        return [
            (
                np.array(f[f"dense_{i}/dense_{i}/kernel:0"], dtype=np.float64),
                np.array(f[f"dense_{i}/dense_{i}/bias:0"], dtype=np.float64),
            )
            for i in (1, 2, 3)
        ]


def nbrdf_forward(weights, theta_h, theta_d, phi_d):
    """Independent forward pass: (..., 3) physical RGB values, exp(x) - 1 after the last layer."""
    th, td, pd = np.broadcast_arrays(theta_h, theta_d, phi_d)
    x = np.stack(
        [np.sin(th), np.zeros_like(th), np.cos(th), np.sin(td) * np.cos(pd), np.sin(td) * np.sin(pd), np.cos(td)],
        axis=-1,
    )
    for layer, (kernel, bias) in enumerate(weights):
        x = x @ kernel + bias
        if layer < 2:
            x = np.maximum(x, 0.0)
    return np.exp(x) - 1.0


def merl_bin_angles():
    """theta_h, theta_d, phi_d of the MERL bins (bin starts), as in docs/PIPELINE.md §0."""
    i = np.arange(90)
    return (i / 90.0) ** 2 * (np.pi / 2), i / 90.0 * (np.pi / 2), np.arange(180) / 180.0 * np.pi


def nbrdf_table(name):
    """A MERL network of ../shared/data/merl_nbrdf tabulated on the full grid by the independent numpy
    decoder: (values (3, 90, 90, 180) float32, valid all ones). A missing file fails."""
    path = SHARED_DATA / "merl_nbrdf" / f"{name}.h5"
    if not path.is_file():
        raise FileNotFoundError(path)
    w = load_nbrdf_weights(path)
    th, td, pd = merl_bin_angles()
    v = np.empty((3, 90, 90, 180), np.float32)
    for i in range(90):  # row by row keeps the float64 temporaries small
        out = nbrdf_forward(w, th[i], td[:, None], pd[None, :])
        v[:, i] = np.moveaxis(np.maximum(out, 0.0), -1, 0)
    return v, np.ones((90, 90, 180), np.uint8)


@pytest.fixture(scope="session")
def merl_native_slices(merl_nbrdf_dir):
    """(names, X): native 90x90 image slices (phi_d = 90 deg, rows theta_d, cols theta_h, HWC) of the
    100 MERL networks, decoded independently of brdfmix. Negative network outputs are clamped to 0,
    as brdfmix does (a BRDF value cannot be negative)."""
    names = sorted(p.stem for p in merl_nbrdf_dir.glob("*.h5"))
    th, td, _ = merl_bin_angles()
    rows = []
    for name in names:
        w = load_nbrdf_weights(merl_nbrdf_dir / f"{name}.h5")
        plane = nbrdf_forward(w, th[None, :], td[:, None], np.pi / 2)  # (theta_d, theta_h, 3)
        rows.append(np.maximum(plane, 0.0).reshape(-1))
    return names, np.array(rows)


def numpy_geometric_mask():
    """theta_i, theta_o <= 80 deg, angle(wi, wo) >= 3 deg, theta_d <= 70 deg on the MERL bins, with the
    directions built from the bin angles (phi_h = 0) by rotating the difference vector by theta_h about y."""
    i = np.arange(90)
    th = ((i / 90.0) ** 2 * (np.pi / 2))[:, None, None]
    td = (i / 90.0 * (np.pi / 2))[None, :, None]
    pd = (np.arange(180) / 180.0 * np.pi)[None, None, :]
    dx, dy, dz = np.sin(td) * np.cos(pd), np.sin(td) * np.sin(pd), np.cos(td) + 0 * pd
    wi = np.stack(
        np.broadcast_arrays(dx * np.cos(th) + dz * np.sin(th), dy + 0 * th, -dx * np.sin(th) + dz * np.cos(th)), -1
    )
    h = np.stack(np.broadcast_arrays(np.sin(th), 0 * th, np.cos(th)), -1)
    wo = 2 * (wi * h).sum(-1, keepdims=True) * h - wi
    deg = np.degrees
    ti, to = deg(np.arccos(np.clip(wi[..., 2], -1, 1))), deg(np.arccos(np.clip(wo[..., 2], -1, 1)))
    between = deg(np.arccos(np.clip((wi * wo).sum(-1), -1, 1)))
    td_deg = np.broadcast_to(deg(td), ti.shape)
    return (ti <= 80) & (to <= 80) & (between >= 3) & (td_deg <= 70)


def read_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)
