"""Documented ranges of brdfmix's numeric parameters and the memory budget of large allocations.

The Python API checks its arguments here, so the CLI and the add-on inherit the same ranges and the
same messages. Large allocations are estimated from the validated sizes first and refused above
MEMORY_LIMIT with the estimate in the message ("uniform 4096 for 100 materials needs 21.5 GB; the
limit is 8 GB ...").

MEMORY_LIMIT: 8 GiB, or BRDFMIX_MEMORY_LIMIT_GB (a number of GiB) from the environment.
"""

import math
import numbers
import os

from .errors import KNOB, InvalidArgument, argument_error

GiB = 1 << 30

# The ranges (inclusive). Each is documented where the parameter is (cli --help, docstrings).
RANDOM_STATE = (0, 2**32 - 1)  # seed of the clustering
STEPS = (2, 1001)  # uniform sequence steps (each step is one 18.7 MB .binary in the CLI)
SHEET_CELL = (8, 1024)  # pixels per image in a contact sheet
SHEET_COLUMNS = (1, 1024)  # columns of a contact sheet
LUT_BINS = (2, 256)  # cos(theta_o) colour bins of a baked fit (the LUT width)
LOBES = (1, 8)  # GGX lobes of a fit
PREVIEW_SIZE = (16, 2048)  # pixels per sphere in a bake preview
RENDER_SIZE = (8, 4096)  # pixels per side of a fidelity render
RENDER_SAMPLES = (1, 65536)  # samples per pixel of a fidelity render
CACHED_TABLES = (1, 1024)  # full tables an Atlas keeps in memory (19 MB each)
NEIGHBORS_MAX = 100000  # n_neighbors / n_components beyond any database's size
STEP_MIN_DT = (1e-3, 0.5)  # smallest t interval of an adaptive sequence (<= ~1000 steps)
FRESNEL_IOR = (1.01, 10.0)  # the renderable Fresnel terms' IOR (lobe_model.h kMinFresnelIor .. kMaxFresnelIor); 0 = off


def memory_limit():
    """The byte budget of one allocation (MEMORY_LIMIT)."""
    text = os.environ.get("BRDFMIX_MEMORY_LIMIT_GB", "").strip()
    if text:
        try:
            value = float(text)
        except ValueError:
            value = float("nan")
        if not math.isfinite(value) or value <= 0:
            raise InvalidArgument(f"BRDFMIX_MEMORY_LIMIT_GB must be a positive number of GiB, got {text!r}")
        return int(value * GiB)
    return 8 * GiB


def format_bytes(n):
    n = float(n)
    for unit, size in (("GB", GiB), ("MB", 1 << 20), ("kB", 1 << 10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} bytes"


def check_memory(what, nbytes, hint=""):
    """InvalidArgument when `what` needs more than the memory limit (nbytes estimated beforehand)."""
    limit = memory_limit()
    if nbytes > limit:
        raise InvalidArgument(
            f"{what} needs {format_bytes(nbytes)}; the limit is {format_bytes(limit)} "
            f"(BRDFMIX_MEMORY_LIMIT_GB){'; ' + hint if hint else ''}"
        )


def integer(name, value, lo, hi=None):
    """int(value) when it is an integer in [lo, hi] (hi None: no upper bound), else InvalidArgument
    naming the parameter (errors.argument_error: the CLI says it as its option, e.g. --steps)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, numbers.Real) and math.isfinite(value) and float(value).is_integer():
            value = int(value)
        else:
            raise argument_error(f"{KNOB} must be an integer, got {value!r}", name)
    value = int(value)
    if value < lo or (hi is not None and value > hi):
        rng = f"between {lo} and {hi}" if hi is not None else f">= {lo}"
        raise argument_error(f"{KNOB} must be {rng}, got {value}", name)
    return value


def real(name, value, lo=None, hi=None, open_lo=False):
    """float(value) when finite and in [lo, hi] (lo excluded with open_lo), else InvalidArgument."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise argument_error(f"{KNOB} must be a number, got {value!r}", name) from None
    if (
        isinstance(value, bool)
        or not math.isfinite(x)
        or (lo is not None and (x < lo or (open_lo and x == lo)))
        or (hi is not None and x > hi)
    ):
        lo_text = "" if lo is None else (f"> {lo}" if open_lo else f">= {lo}")
        hi_text = "" if hi is None else f"<= {hi}"
        rng = " and ".join(t for t in (lo_text, hi_text) if t) or "finite"
        raise argument_error(f"{KNOB} must be a finite number {rng}, got {value!r}", name)
    return x


def fresnel_ior(name, value):
    """0.0 (no Fresnel terms) or the IOR in FRESNEL_IOR as a float, else InvalidArgument naming the
    parameter: the one check of the option wherever it enters (API, recipe, record, panel)."""
    lo, hi = FRESNEL_IOR
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        x = float(value)
        if x == 0.0 or lo <= x <= hi:
            return x
    raise argument_error(f"{KNOB} must be 0 (no Fresnel terms) or an IOR between {lo} and {hi:g}, got {value!r}", name)
