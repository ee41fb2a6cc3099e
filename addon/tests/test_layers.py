"""The layer rules of the Python package, read from the source (ast, no bpy needed): the modules of
addon/brdfmix/core and addon/brdfmix/blender import each other without a circle, core/ never imports
bpy (or anything of Blender's, or blender/), and blender/ never reaches the native module: it goes
through core/ (api.py -> core/live.py, core/atlas.py, ...)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "addon" / "brdfmix"
BLENDER_MODULES = {"bpy", "bpy_extras", "mathutils", "bmesh", "gpu", "blf", "addon_utils"}
NATIVE_MODULES = {"brdfmix._native", "brdfmix.core.native"}


def module_name(path):
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def is_package(path):
    return path.name == "__init__.py"


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imports(name):
    """[(imported module, line)] of every import statement in module `name`, at any depth (an import
    inside a function is still a dependency), relative imports resolved."""
    path = MODULES[name]
    base = name.split(".") if is_package(path) else name.split(".")[:-1]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                stem = base[: len(base) - node.level + 1]
                target = ".".join(stem + ([node.module] if node.module else []))
            else:
                target = node.module
            out.append((target, node.lineno))
            for a in node.names:  # `from . import x` / `from .pkg import sub`: x may be a module
                if f"{target}.{a.name}" in MODULES or f"{target}.{a.name}" in NATIVE_MODULES:
                    out.append((f"{target}.{a.name}", node.lineno))
    return out


def ours(target):
    """The module of the package a dotted import names (a name inside a module maps to the module)."""
    while target and target not in MODULES:
        target = target.rpartition(".")[0]
    return target or None


def graph(prefixes=("brdfmix.core", "brdfmix.blender")):
    g = {}
    for name in MODULES:
        if name.startswith(prefixes):
            g[name] = sorted({ours(t) for t, _ in imports(name) if ours(t) and ours(t).startswith(prefixes)} - {name})
    return g


def cycles(g):
    """Strongly connected components with more than one module (Tarjan), each sorted."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def test_the_walk_sees_the_package():
    g = graph()
    assert len([m for m in g if m.startswith("brdfmix.core")]) >= 15
    assert len([m for m in g if m.startswith("brdfmix.blender")]) >= 12
    assert "brdfmix.core.bridge" in g["brdfmix.core.presets.writing"]  # lazy and relative imports resolve
    assert "brdfmix.blender.api" in g["brdfmix.blender.operators"]


def test_no_import_circle_in_core_or_blender():
    assert cycles(graph()) == []


def test_cycles_finds_a_circle():
    """The oracle of the test above: a known circle and a known chain."""
    assert cycles({"a": ["b"], "b": ["c"], "c": ["a"], "d": ["a"]}) == [["a", "b", "c"]]
    assert cycles({"a": ["b"], "b": ["c"], "c": []}) == []


def test_core_never_imports_blender():
    bad = [
        (name, t, line)
        for name in MODULES
        if name.startswith("brdfmix.core")
        for t, line in imports(name)
        if t.split(".")[0] in BLENDER_MODULES or (ours(t) or "").startswith("brdfmix.blender")
    ]
    assert bad == []


def native_breaches(name):
    """[(import, line)] of module `name` that reach the native module."""
    return [(t, line) for t, line in imports(name) if t in NATIVE_MODULES or ours(t) in NATIVE_MODULES]


def test_blender_never_reaches_the_native_module():
    bad = {name: native_breaches(name) for name in MODULES if name.startswith("brdfmix.blender")}
    assert {k: v for k, v in bad.items() if v} == {}


@pytest.mark.parametrize(
    "source, line",
    [
        ("from ..core.native import native\n", 1),
        ("import os\nfrom ..core import native\n", 2),
        ("def f():\n    from .. import _native\n", 2),
        ("import brdfmix.core.native as n\n", 1),
    ],
)
def test_a_native_import_in_blender_would_be_caught(tmp_path, monkeypatch, source, line):
    """The oracle of the rule above: a blender/ module with any of these imports is a breach."""
    (tmp_path / "probe.py").write_text(source)
    monkeypatch.setitem(MODULES, "brdfmix.blender.probe", tmp_path / "probe.py")
    assert [ln for _, ln in native_breaches("brdfmix.blender.probe")][:1] == [line]
