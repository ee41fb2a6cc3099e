"""tools/check_docs.py's extraction: which Markdown blocks are commands, how shell lines are split, which
paths a command names as its output, and the substitutions; plus the repository's own docs follow the rule."""

import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def check_docs():
    spec = importlib.util.spec_from_file_location("check_docs", REPO / "tools" / "check_docs.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write(tmp_path, text):
    path = tmp_path / "doc.md"
    path.write_text(text)
    return path


DOC = """# Title

Synopsis, not run:

```text
brdfmix create ATLAS --a NAME [--t T]
```

```sh
brdfmix list builtin            # a comment
brdfmix atlas builtin \\
    --method pca -o out/a.atlas
# a whole-line comment
python tools/x.py --out rep   # -> rep/REPORT.md, rep/fig.png
echo "not # a comment" > '#file'
```

- a list item
    with an indented continuation (not a code block)

```python
import brdfmix
print(brdfmix.__version__)
```

```python blender
import bpy
```

<!-- check_docs: not run: the set-up -->
```sh
bash tools/test.sh
```

```json
{"a": 1}
```
"""


def test_commands_languages_and_markers(check_docs, tmp_path):
    cmds = check_docs.extract(write(tmp_path, DOC), "doc.md")
    assert [(c.lang, c.text.splitlines()[0]) for c in cmds] == [
        ("sh", "brdfmix list builtin            # a comment"),
        ("sh", "brdfmix atlas builtin      --method pca -o out/a.atlas"),
        ("sh", "python tools/x.py --out rep   # -> rep/REPORT.md, rep/fig.png"),
        ("sh", "echo \"not # a comment\" > '#file'"),
        ("python", "import brdfmix"),
        ("python blender", "import bpy"),
        ("sh", "bash tools/test.sh"),
    ]
    assert [c.source for c in cmds[:3]] == ["doc.md:10", "doc.md:11", "doc.md:14"]
    assert [c.not_run for c in cmds] == [""] * 6 + ["the set-up"]
    assert cmds[4].text == "import brdfmix\nprint(brdfmix.__version__)"


def test_outputs_are_output_flags_and_the_arrow_comment(check_docs, tmp_path):
    cmds = check_docs.extract(write(tmp_path, DOC), "doc.md")
    assert cmds[0].outputs == []
    assert cmds[1].outputs == ["out/a.atlas"]
    assert cmds[2].outputs == ["rep", "rep/REPORT.md", "rep/fig.png"]
    assert check_docs.split_comment(cmds[3].text) == (cmds[3].text, "")
    assert check_docs.split_comment("a 'b # c' # d") == ("a 'b # c'", "d")


@pytest.mark.parametrize(
    "text, message",
    [
        ("```\nbrdfmix list builtin\n```\n", "without an info string"),
        ("Text.\n\n    brdfmix list builtin\n", "indented code block"),
        ("```sh\nbrdfmix list builtin\n", "not closed"),
    ],
)
def test_blocks_that_break_the_rule_are_errors(check_docs, tmp_path, text, message):
    with pytest.raises(check_docs.DocError, match=message):
        check_docs.extract(write(tmp_path, text), "doc.md")


def test_substitutions_apply_and_say_why(check_docs, tmp_path):
    text, why = check_docs.substitute("brdfmix sequence a.atlas --a x --b y --steps 51 -o seq", tmp_path)
    assert text == "brdfmix sequence a.atlas --a x --b y --steps 3 -o seq" and len(why) == 1
    text, why = check_docs.substitute("brdfmix presets build ~/merl --from my_recipes.json -o ~/p", tmp_path)
    assert text == f"brdfmix presets build builtin --from {tmp_path}/recipes.json -o ~/p" and len(why) == 2
    assert check_docs.substitute("brdfmix list builtin", tmp_path) == ("brdfmix list builtin", [])
    for pattern, replacement, why in check_docs.SUBSTITUTIONS:
        assert why, f"substitution {pattern!r} says why"


def test_the_repository_docs_follow_the_rule(check_docs):
    commands = [c for path in check_docs.doc_files(REPO) for c in check_docs.extract(path, str(path))]
    sources = {c.source.split(":")[0] for c in commands}
    assert str(REPO / "README.md") in sources and str(REPO / "presets" / "README.md") in sources
    assert any(c.lang == "python blender" for c in commands) and any(c.lang == "python" for c in commands)
    assert all(c.not_run for c in commands if c.text.startswith("bash tools/test.sh")), "check_docs would run itself"
