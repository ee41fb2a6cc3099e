"""The run-time dispatched NBRDF kernel (nbrdf_kernel.h): which kernel runs (CPU flags, BRDFMIX_SIMD)
and, in both modes, full tables and evaluations against the independent h5py + numpy decoder of
conftest.py. test_nbrdf.py covers all 108 networks in the mode the process runs in (the C++ test
nbrdf_kernel_test.cpp compares the two kernels on all 108 with a stated rounding bound)."""

import platform
from pathlib import Path

import numpy as np
import pytest

from brdfmix import _native
from conftest import SHARED_DATA, nbrdf_forward
from test_nbrdf import _assert_close, assert_whole_table_equals_numpy, float32_tolerance

MODES = ["default", "off"]


def _cpu_has_avx2_fma():
    """From /proc/cpuinfo (independent of the module's __builtin_cpu_supports)."""
    flags = next(line for line in Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("flags"))
    words = set(flags.split(":", 1)[1].split())
    return {"avx2", "fma"} <= words


@pytest.fixture(params=MODES)
def mode(request, monkeypatch):
    if request.param == "off":
        monkeypatch.setenv("BRDFMIX_SIMD", "off")
    else:
        monkeypatch.delenv("BRDFMIX_SIMD", raising=False)
    return request.param


def _expected_kernel(mode):
    if mode == "off":
        return "portable"
    if platform.system() == "Linux" and platform.machine() == "x86_64":
        return "avx2" if _cpu_has_avx2_fma() else "portable"
    return _native.nbrdf_kernel()  # other platforms: no independent oracle here


def test_kernel_follows_the_cpu_and_the_environment(mode):
    assert _native.nbrdf_kernel() == _expected_kernel(mode)


@pytest.mark.parametrize("rel", ["merl_nbrdf/alum-bronze", "merl_nbrdf/black-obsidian", "nielsen_nbrdf/bluebook"])
def test_whole_table_and_evaluate_match_numpy_in_both_modes(mode, rel):
    assert _native.nbrdf_kernel() == _expected_kernel(mode)
    h5 = SHARED_DATA / f"{rel}.h5"
    weights, _ = assert_whole_table_equals_numpy(h5, f"{rel} [{mode}]")

    rng = np.random.default_rng(7)
    n = 10_001  # not a multiple of any block size
    ct, cd, cp = rng.uniform(0, np.pi / 2, n), rng.uniform(0, np.pi / 2, n), rng.uniform(0, 2 * np.pi, n)
    rgb = _native.nbrdf_evaluate(str(h5), ct, cd, cp)
    ref = np.maximum(nbrdf_forward(weights, ct, cd, cp), 0.0)
    _assert_close(rgb, ref, float32_tolerance(weights, ct, cd, cp, ref), f"{rel} evaluate [{mode}]")
