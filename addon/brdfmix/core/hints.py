"""Type aliases of the public API's signatures (brdfmix.*, brdfmix.blender.api), named once so the
hints read as the docstrings do. Hints only: nothing here is checked at run time."""

from __future__ import annotations

import os
from typing import Any, Callable, Dict, Mapping, Optional, Tuple, Union

import numpy as np

PathLike = Union[str, "os.PathLike[str]"]
"""A file or folder path (str or pathlib.Path)."""

Progress = Callable[[float, str], Optional[bool]]
"""progress(fraction in [0, 1], status) -> False to cancel (None or True go on)."""

Interest = Union[str, Mapping[str, float]]
"""An interest point: a material name or a {name: weight} combination."""

Table = Tuple[np.ndarray, np.ndarray]
"""(values (3, 90, 90, 180) float32 in 1/sr, valid (90, 90, 180) uint8) on the MERL grid."""

Json = Dict[str, Any]
"""A JSON-ready dict (recipes, identities, material info)."""
