"""The checked-in type stub addon/brdfmix/_native.pyi is the one the built module gives: regenerated
here with tools/native_stub.py (pybind11-stubgen) and compared byte for byte, so a
binding changed without its stub fails. Regenerate with `.venv/bin/python tools/native_stub.py`."""

import importlib.util
import re
from pathlib import Path

import brdfmix._native as native

REPO = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("native_stub", REPO / "tools" / "native_stub.py")
native_stub = importlib.util.module_from_spec(spec)
spec.loader.exec_module(native_stub)


def test_checked_in_stub_is_the_built_modules():
    want = native_stub.generate()
    got = native_stub.STUB.read_text(encoding="utf-8")
    assert got == want, (
        "addon/brdfmix/_native.pyi differs from the stub of the built module; regenerate it with "
        "`.venv/bin/python tools/native_stub.py` (after tools/setup.sh) and commit it"
    )


def test_stub_is_the_same_on_every_machine():
    """No object addresses, no absolute paths: the text depends on the sources only."""
    text = native_stub.STUB.read_text(encoding="utf-8")
    assert not re.search(r"0x[0-9a-fA-F]{6,}", text)
    assert not re.search(r"(^|[\s'\"(])/(usr|home|tmp|work|root|opt)/", text, re.M)
    assert str(REPO) not in text


def test_stub_names_every_public_binding():
    """An independent reading of the module: every public name it has is declared in the stub."""
    text = native_stub.STUB.read_text(encoding="utf-8")
    declared = set(re.findall(r"^(?:def|class) (\w+)|^(\w+):", text, re.M))
    declared = {a or b for a, b in declared}
    public = {n for n in dir(native) if not n.startswith("_")} | {"__version__"}
    assert public <= declared, sorted(public - declared)
