"""Can this Python load brdfmix's native module? Answers with a sentence for the user, never raises.

Used by the Blender add-on before it registers anything that needs the core: a module built for
another Python (pybind11 has no stable ABI) or a missing one must show up as a readable reason."""

import importlib
import importlib.machinery
import sys
from pathlib import Path

NATIVE_MODULE = "brdfmix.core.native"


def _python():
    return f"{sys.version_info.major}.{sys.version_info.minor}"


def _built_files(package_dir):
    return sorted(p.name for p in Path(package_dir).glob("_native*") if p.suffix in (".so", ".pyd") and p.exists())


def native_status(module_name=NATIVE_MODULE):
    """(ok, message): ok True with where the module was loaded from, or False with why it was not and
    what to do. `module_name` is looked up through sys.modules, so a test can make it fail."""
    try:
        module = importlib.import_module(module_name)
        native = module.native
    except Exception as exc:  # noqa: BLE001 - any failure to load is reported, not raised
        package_dir = Path(__file__).resolve().parent.parent
        found = _built_files(package_dir)
        suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
        if not found:
            where = f"there is no _native module in {package_dir}"
        elif not any(name.endswith(suffix) for name in found):
            where = f"{', '.join(found)} was built for another Python; Python {_python()} needs *{suffix}"
        else:
            where = f"{', '.join(found)} is in {package_dir} but failed to load"
        return False, (
            f"brdfmix's native module is not usable: {where}. Install the brdfmix build made for "
            f"Python {_python()}. ({type(exc).__name__}: {exc})"
        )
    return True, f"native module loaded for Python {_python()} from {getattr(native, '__file__', '?')}"
