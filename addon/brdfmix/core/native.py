"""The one import of the compiled module, with an error that says what to do when it is missing."""

try:
    from .. import _native
except ImportError as exc:  # pragma: no cover - exercised only on broken installs
    import sys

    raise ImportError(
        f"brdfmix's native module could not be loaded for Python {sys.version_info.major}.{sys.version_info.minor} "
        f"({exc}). Reinstall brdfmix for this Python (pip install .) or use the build that matches it."
    ) from exc

native = _native
