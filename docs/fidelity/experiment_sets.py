"""What the experiment scripts of docs/fidelity share: where the measured data is (../shared/data beside
the repository, or BRDFMIX_SHARED_DATA) and the material sets the fit is chosen on (docs/FIDELITY.md)."""

import os
from pathlib import Path

SHARED_DATA = Path(os.environ.get("BRDFMIX_SHARED_DATA", Path(__file__).resolve().parents[3] / "shared" / "data"))
MERL = str(SHARED_DATA / "merl_nbrdf")

# "Choosing the fit": matte, glossy, metal, paint and fabric.
FIT_CHOOSING_12 = [
    "chrome",
    "aluminium",
    "black-obsidian",
    "white-fabric",
    "blue-acrylic",
    "gold-metallic-paint",
    "brass",
    "red-plastic",
    "pearl-paint",
    "pink-felt",
    "nickel",
    "color-changing-paint1",
]
# The same plus the materials the optional closure terms aim at (retro-reflection, flaky paints).
FIT_CHOOSING_16 = FIT_CHOOSING_12 + ["nylon", "polyethylene", "silver-metallic-paint2", "blue-metallic-paint"]
