"""The developers' guide's rule on long files: a tracked source file of more than 600 lines says why in
its opening comment (the module docstring and leading comments of a Python file, the leading // or #
lines of a C++ or shell file), in a sentence with the words "over 600 lines"."""

import ast
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCE = re.compile(r"(\.(py|pyi|cpp|cc|h|hpp|c|sh|cmake)|(^|/)CMakeLists\.txt)$")
LIMIT = 600
WHY = re.compile(r"over\s+600\s+lines", re.I)


def tracked_sources():
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    return [ROOT / name for name in out.decode("utf-8").split("\0") if name and SOURCE.search(name)]


def opening_comment(path, text):
    """The text of the file's opening comment."""
    marker = "//" if path.suffix in (".cpp", ".cc", ".h", ".hpp", ".c") else "#"
    head = []
    for line in text.splitlines():  # leading comment lines; a shebang, #pragma once, blank lines pass
        stripped = line.strip()
        if not stripped or stripped.startswith("#!") or stripped == "#pragma once":
            continue
        if not stripped.startswith(marker):
            break
        head.append(stripped[len(marker) :])
    if path.suffix in (".py", ".pyi"):
        head.append(ast.get_docstring(ast.parse(text), clean=False) or "")
    return " ".join(head)


def test_long_source_files_say_why():
    files = tracked_sources()
    assert len(files) > 100  # the walk found the tree
    missing = []
    for path in files:
        text = path.read_text(encoding="utf-8", errors="replace")
        n = text.count("\n") + (0 if text.endswith("\n") else 1)
        if n > LIMIT and not WHY.search(opening_comment(path, text)):
            missing.append(f"{path.relative_to(ROOT)} ({n} lines)")
    assert not missing, "over 600 lines without saying why in the opening comment: " + ", ".join(missing)


def test_the_check_reads_opening_comments():
    """The reader sees a docstring's and a // block's sentence, and not one further down."""
    py = '"""Module.\n\nOver 600 lines because it is one thing."""\nx = 1\n'
    assert WHY.search(opening_comment(Path("a.py"), py))
    cpp = "#pragma once\n// What it is. Over 600\n// lines because of CGAL.\n#include <x>\n// over 600 lines\n"
    assert WHY.search(opening_comment(Path("a.h"), cpp))
    late = "// What it is.\n#include <x>\n// Over 600 lines because.\n"
    assert not WHY.search(opening_comment(Path("a.cpp"), late))
