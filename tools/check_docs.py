#!/usr/bin/env python3
"""Docs as tests: runs every command that the README and the docs tell a reader to run.

    .venv/bin/python tools/check_docs.py [--list] [--only PATTERN] [--keep]

(tools/test.sh runs it after the set-up; --list prints the commands without running them, --only runs
the commands whose text contains PATTERN, --keep leaves the temporary folder.)

Which text is read: README.md, docs/*.md and every README.md in a folder of the repository.

Which blocks are commands (the rule; there is no list of skipped blocks):
  - A fenced code block whose info string is `sh` holds shell commands: each line is one command (a
    line ending in a backslash continues on the next); `#` starts a comment.
  - `python` holds one Python program, run by the virtual environment's Python; `python blender` one
    run by Debian's Blender in the background (`blender -b --factory-startup --python`).
  - Any other info string (`text` for synopses and output samples, `json`, `toml`, ...) is not a
    command. A fenced block without an info string, or an indented code block, is an error: the
    writer must say which it is.
  - A command block right after the line `<!-- check_docs: not run: REASON -->` is not run; the
    reason is printed with the count (for the set-up commands, which check_docs runs after).

How a command runs: in a copy of the repository's tracked files in a temporary folder (with `build`
and `.venv` linked in, `../shared` next to it when the repository has one), after the README's
set-up, as the README says: the virtual environment's bin/ first on PATH, HOME a fresh folder (so
`~/...` is temporary), BRDFMIX_CACHE_DIR inherited. It fails on a non-zero exit status, on
"Traceback (most recent call last)" in its output, or when a path the text names as its output
was not written by it. The outputs of a command are the values of -o / --output / --out / --blend
and the paths listed after `->` in its trailing comment (`# -> out/a.png, out/b/`).

Small inputs: SUBSTITUTIONS below rewrites a command before it runs (the built-in database instead
of a download, --steps 3, small renders). Each entry is (pattern, replacement, why); patterns are
regular expressions matched anywhere in the command's text; `{fixtures}` in a replacement is the
folder of small inputs made by make_fixtures(). To add one for a new command, append a line.
"""

import argparse
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

SUBSTITUTIONS = [
    (r"--steps 51\b", "--steps 3", "a 3-step transition instead of 51"),
    (r"steps=51\b", "steps=3", "a 3-step transition instead of 51"),
    (r"steps=7, spheres=True", "steps=3, spheres=True", "3 Blender materials instead of 7"),
    (
        r'render_strip\(mats, "strip.png"\)',
        'render_strip(mats, "strip.png", size=16, samples=1)',
        "a 16-pixel, 1-sample Cycles strip",
    ),
    (r'db\.slices\("uniform"\)', 'db.slices("uniform 32")', "32 x 32 uniform slices instead of 512 x 512"),
    (r"~/merl\b", "builtin", "the built-in database instead of a MERL download"),
    (r"\bmy_recipes\.json\b", "{fixtures}/recipes.json", "two presets instead of a reader's recipes"),
    (
        r"(presets/build_library\.py)(?=.*--force)",
        r"\1 --recipes {fixtures}/recipes.json",
        "two presets instead of the shipped 48",
    ),
    (
        r"(tools/reproduce_thesis\.py)",
        r"\1 --data {fixtures}/merl15 --steps 3",
        "15 MERL networks and 3 steps per transition instead of MERL-100 and 11",
    ),
    (
        r"(presets/write_asset_library\.py -- )presets/library",
        r"\1{fixtures}/library",
        "an asset library of 3 presets instead of 48",
    ),
    (
        r"(docs/headless_example\.py -- \S+)",
        r"\1 --steps 3 --size 16 --samples 1",
        "3 materials, 16-pixel 1-sample renders",
    ),
]

# The small inputs: materials of ../shared/data/merl_nbrdf (the thesis' transition materials and eight of
# other categories; addon/tests/test_reproduce_thesis.py runs on them too),
# a recipes file with two presets, and a preset library of three of the shipped presets.
MERL15 = [
    "blue-metallic-paint2",
    "green-metallic-paint2",
    "pearl-paint",
    "light-brown-fabric",
    "specular-black-phenolic",
    "black-soft-plastic",
    "maroon-plastic",
    "alum-bronze",
    "gold-paint",
    "nylon",
    "teflon",
    "red-fabric",
    "chrome",
    "white-paint",
    "blue-rubber",
]
RECIPES = """{"format": "brdfmix-recipes", "version": 1, "atlas": {"method": "mds", "auto": false, "n_components": 3},
 "fit": {"n_lobes": 1, "n_bins": 8}, "smith_g": ["height_correlated"], "thumbnail_size": 16,
 "presets": [{"name": "Satin Copper", "material": "copper-satin", "category": "metals"},
             {"name": "Rose Gold", "a": "gold-polished", "b": "copper-polished", "t": 0.5, "category": "metals"}]}
"""
LIBRARY3 = ["polished-gold", "rose-gold", "satin-copper"]

TRACEBACK = "Traceback (most recent call last)"
COMMAND_LANGS = {"sh", "python"}
NOT_RUN = re.compile(r"<!--\s*check_docs:\s*not run:\s*(.+?)\s*-->")
OUTPUT_FLAGS = ("-o", "--output", "--out", "--blend")


@dataclass
class Command:
    source: str  # "README.md:12"
    lang: str  # "sh", "python" or "python blender"
    text: str  # as written
    not_run: str = ""  # the reason, when the block is marked not to run
    outputs: list = field(default_factory=list)


class DocError(Exception):
    """A Markdown file breaks the rule of which blocks are commands."""


def _fences(text, name):
    """(line number, info string, body lines, marker reason) of each fenced block; DocError on an
    indented code block."""
    lines = text.splitlines()
    blocks, i, prev_blank, in_list = [], 0, True, False
    while i < len(lines):
        line = lines[i]
        m = re.match(r"^(\s*)(```+|~~~+)\s*(.*)$", line)
        if m:
            fence, info = m.group(2), m.group(3).strip()
            start, body, i = i + 1, [], i + 1
            indent = len(m.group(1))  # a fence inside a list item: its lines lose that indent (CommonMark)
            while i < len(lines) and not lines[i].strip().startswith(fence):
                body.append(lines[i][min(indent, len(lines[i]) - len(lines[i].lstrip(" "))) :])
                i += 1
            if i == len(lines):
                raise DocError(f"{name}:{start}: code block is not closed")
            reason = ""
            for back in range(start - 2, -1, -1):
                if lines[back].strip():
                    marker = NOT_RUN.search(lines[back])
                    reason = marker.group(1) if marker else ""
                    break
            blocks.append((start, info, body, reason))
            prev_blank, i = False, i + 1
            continue
        if re.match(r"^\s*([-*+]|\d+\.)\s", line):
            in_list = True
        elif not line.strip():
            pass
        elif not line.startswith(" "):
            in_list = False
        if line.startswith("    ") and line.strip() and prev_blank and not in_list:
            raise DocError(
                f"{name}:{i + 1}: an indented code block; use a fenced block with an info string "
                "(sh, python, python blender or text)"
            )
        prev_blank = not line.strip()
        i += 1
    return blocks


def shell_commands(body):
    """The commands of an `sh` block: (offset, command) per logical line, comments kept."""
    out, pending, first = [], "", 0
    for n, line in enumerate(body):
        if not pending:
            first = n
        if line.rstrip().endswith("\\"):
            pending += line.rstrip()[:-1] + " "
            continue
        pending += line
        if pending.strip() and not pending.strip().startswith("#"):
            out.append((first, pending.strip()))
        pending = ""
    return out


def split_comment(command):
    """(command without its trailing comment, the comment) using shell quoting rules."""
    in_single = in_double = False
    for pos, ch in enumerate(command):
        if ch == "'" and not in_double:
            in_single = not in_single
        elif ch == '"' and not in_single:
            in_double = not in_double
        elif ch == "#" and not in_single and not in_double and (pos == 0 or command[pos - 1].isspace()):
            return command[:pos].rstrip(), command[pos + 1 :].strip()
    return command, ""


def named_outputs(command):
    """The paths a shell command names as its output (see the module's docstring)."""
    cmd, comment = split_comment(command)
    words = shlex.split(cmd)
    outs = [words[n + 1] for n, w in enumerate(words[:-1]) if w in OUTPUT_FLAGS]
    if "->" in comment:
        listed = comment.split("->", 1)[1]
        outs += [p.strip() for p in re.split(r",|\band\b|\+", listed) if re.match(r"^[\w.~/-]+$", p.strip())]
    return outs


def extract(path, name=None):
    """Every command block of one Markdown file -> [Command]."""
    name = name or str(path)
    commands = []
    for start, info, body, reason in _fences(Path(path).read_text(encoding="utf-8"), name):
        words = info.split()
        if not words:
            raise DocError(
                f"{name}:{start}: code block without an info string "
                "(sh, python, python blender, or text for a synopsis or output)"
            )
        lang = " ".join(words[:2]) if words[:2] == ["python", "blender"] else words[0]
        if words[0] not in COMMAND_LANGS:
            continue
        if lang == "sh":
            for offset, text in shell_commands(body):
                commands.append(Command(f"{name}:{start + 1 + offset}", lang, text, reason, named_outputs(text)))
        else:
            commands.append(Command(f"{name}:{start + 1}", lang, "\n".join(body), reason))
    return commands


def doc_files(root=REPO):
    files = [root / "README.md", *sorted((root / "docs").glob("*.md"))]
    listed = subprocess.run(
        ["git", "ls-files", "*README.md"], cwd=root, capture_output=True, text=True, check=True
    ).stdout.split()
    files += [root / p for p in sorted(listed) if root / p not in files]
    return [f for f in files if f.is_file()]


def substitute(text, fixtures):
    """The command with every SUBSTITUTIONS entry applied -> (text, [why of each that matched])."""
    used = []
    for pattern, replacement, why in SUBSTITUTIONS:
        new = re.sub(pattern, replacement.replace("{fixtures}", str(fixtures)), text)
        if new != text:
            used.append(why)
            text = new
    return text, used


def make_fixtures(folder, shared):
    folder.mkdir(parents=True)
    (folder / "recipes.json").write_text(RECIPES)
    merl = folder / "merl15"
    merl.mkdir()
    for material in MERL15:
        for ext in (".h5", ".json"):
            src = shared / "data" / "merl_nbrdf" / f"{material}{ext}"
            if src.is_file():
                os.symlink(src, merl / src.name)
    library = folder / "library"
    library.mkdir()
    for slug in LIBRARY3:
        shutil.copytree(REPO / "presets" / "library" / slug, library / slug)


def copy_repo(dest):
    """The tracked files of the repository (with their working-tree content) under dest/repo."""
    repo = dest / "repo"
    files = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout
    for rel in filter(None, files.decode().split("\0")):
        src = REPO / rel
        if src.is_file() or src.is_symlink():
            (repo / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, repo / rel, follow_symlinks=False)
    for linked in ("build", ".venv"):
        if (REPO / linked).exists():
            os.symlink(REPO / linked, repo / linked)
    shared = REPO.parent / "shared"
    if shared.exists():
        os.symlink(shared.resolve(), dest / "shared")
    return repo


def _stamp(path):
    """Newest modification time under path (None when it does not exist)."""
    if not path.exists():
        return None
    if path.is_file():
        return path.stat().st_mtime_ns
    return max([path.stat().st_mtime_ns] + [p.stat().st_mtime_ns for p in path.rglob("*")])


def run(command, repo, home, fixtures, env):
    """Runs one command; -> (ok, seconds, what went wrong or '')."""
    text, _ = substitute(command.text, fixtures)
    if command.lang == "sh":
        argv = ["bash", "-e", "-o", "pipefail", "-c", split_comment(text)[0]]
    else:
        script = Path(tempfile.mkstemp(suffix=".py", dir=home)[1])
        script.write_text(text + "\n")
        if command.lang == "python blender":
            argv = ["blender", "-b", "--factory-startup", "--python-exit-code", "1", "--python", str(script)]
        else:
            argv = [str(repo / ".venv" / "bin" / "python"), str(script)]
    outputs = [(p, home / p[2:] if p.startswith("~/") else repo / p) for p in substitute_outputs(command, fixtures)]
    before = {p: _stamp(full) for p, full in outputs}
    start = time.monotonic()
    proc = subprocess.run(argv, cwd=repo, env=env, capture_output=True, text=True, timeout=1200)
    seconds = time.monotonic() - start
    output = proc.stdout + proc.stderr
    if proc.returncode != 0:
        return False, seconds, f"exit status {proc.returncode}\n{output[-3000:]}"
    if TRACEBACK in output:
        return False, seconds, f"a traceback in the output\n{output[-3000:]}"
    missing = [p for p, full in outputs if _stamp(full) is None or _stamp(full) == before[p]]
    if missing:
        return False, seconds, f"named output(s) not written: {', '.join(missing)}"
    return True, seconds, ""


def substitute_outputs(command, fixtures):
    return named_outputs(substitute(command.text, fixtures)[0]) if command.lang == "sh" else []


def environment(repo, home):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PATH"] = f"{repo / '.venv' / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["VIRTUAL_ENV"] = str(repo / ".venv")
    env["HOME"] = str(home)
    return env


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--list", action="store_true", help="print the commands (after substitution), run nothing")
    ap.add_argument("--only", default=None, help="run only the commands whose text contains this")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder")
    args = ap.parse_args(argv)
    commands = []
    for path in doc_files():
        commands += extract(path, str(path.relative_to(REPO)))
    tmp = Path(tempfile.mkdtemp(prefix="check_docs-"))
    failed, ran, not_run, start = [], 0, [], time.monotonic()
    try:
        fixtures = tmp / "fixtures"
        repo = copy_repo(tmp)
        make_fixtures(fixtures, tmp / "shared")
        home = tmp / "home"  # one for all commands: a doc's commands build on each other (~/my_presets)
        home.mkdir()
        for c in commands:
            text, used = substitute(c.text, fixtures)
            if c.not_run:
                not_run.append(c)
                print(f"not run   {c.source}: {c.text.splitlines()[0]}  ({c.not_run})")
                continue
            if args.only and args.only not in c.text:
                continue
            if args.list:
                print(f"[{c.lang}] {c.source}: {text}" + (f"   ({'; '.join(used)})" if used else ""))
                continue
            ok, seconds, why = run(c, repo, home, fixtures, environment(repo, home))
            ran += 1
            first = text.splitlines()[0] if text.strip() else text
            print(f"{'ok  ' if ok else 'FAIL'} {seconds:6.1f} s  {c.source}: {first}", flush=True)
            if not ok:
                failed.append(c)
                print("     " + why.replace("\n", "\n     "), flush=True)
    finally:
        if args.keep:
            print(f"check_docs: kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    print(
        f"check_docs: {ran} commands run, {len(failed)} failed, {len(not_run)} marked not run "
        f"({time.monotonic() - start:.0f} s)"
    )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
