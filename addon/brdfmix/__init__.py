"""brdfmix: new, realistic materials from databases of measured BRDFs.

Plain-Python API (no Blender needed)::

    import brdfmix
    db = brdfmix.open_database("builtin")          # or a MERL / NBRDF folder
    values, valid = db.table(db.names[0])          # (3, 90, 90, 180) float32, (90, 90, 180) uint8
    base = db.slices("native")                     # SliceBase: X (N, 24300), names, ...
    atlas = brdfmix.Atlas(method="mds", auto=True).fit(db)
    values, valid, info = atlas.create("gold-polished", "red-plastic-glossy", t=0.3)
"""
from .core.errors import BrdfmixError, BrdfmixIOError, Cancelled, FormatError, GeometryError, InvalidArgument
from .core.database import Database, SliceBase, open_database, parse_resolution
from .core.atlas import Atlas

__all__ = [
    "BrdfmixError", "BrdfmixIOError", "Cancelled", "FormatError", "GeometryError", "InvalidArgument",
    "Atlas", "Database", "SliceBase", "open_database", "parse_resolution",
]
__version__ = "0.1.0"
