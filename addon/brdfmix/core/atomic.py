"""The one way brdfmix's Python layer writes a file or a folder: into a uniquely named temp entry next
to the target, renamed onto it only when complete. So a failed, interrupted or killed writer never
leaves a half-written output, and never replaces the user's file with a partial one.

    with atomic_path(out, overwrite=force, inputs=[atlas_path]) as tmp:   # tmp: a path to write to
        write_something(tmp)
    write_bytes(path, data); write_text(path, text); write_json(path, obj)
    with atomic_dir(folder, overwrite=force) as tmp:                     # tmp: an empty folder
        ...

- Temp names are `.<name>.<random>.tmp` in the target's folder (unique: mkstemp / mkdtemp), removed
  on any exception, KeyboardInterrupt included. `handle_termination()` (the CLI calls it) turns
  SIGTERM into the same unwinding, so `kill` cleans up too; SIGKILL cannot be caught (the temp entry
  stays, hidden, and the target is untouched).
- Outputs get the permissions of a file the user creates: 0666 (folders 0777) minus the umask
  (mkstemp alone would make them 0600).
- An output equal to one of the inputs (same file, also through links) is refused with
  InvalidArgument before anything is written.
- overwrite=False refuses an existing target, atomically (a file appearing meanwhile is not replaced).
"""

import contextlib
import json
import os
import shutil
import signal
import tempfile
import threading

from .errors import KNOB, InvalidArgument, argument_error

_umask_lock = threading.Lock()


def current_umask():
    with _umask_lock:  # os.umask can only be read by setting it
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def check_not_input(path, inputs):
    """InvalidArgument when `path` names the same file as one of `inputs` (None entries ignored)."""
    path = os.fspath(path)
    for src in inputs or ():
        if src is None:
            continue
        src = os.fspath(src)
        same = False
        try:
            same = os.path.samefile(path, src)
        except OSError:
            same = os.path.abspath(path) == os.path.abspath(src)
        if same:
            raise InvalidArgument(
                f"output '{path}' is the input '{src}'; write to another path (the input would be overwritten)"
            )


def _exists(path):
    return argument_error(f"'{path}' exists; choose another name or pass {KNOB}", "overwrite", "True")


def _check_target(path, overwrite, inputs):
    check_not_input(path, inputs)
    if os.path.isdir(path) and not os.path.islink(path):
        raise InvalidArgument(f"output '{path}' is a folder; give a file path")
    if not overwrite and os.path.lexists(path):
        raise _exists(path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InvalidArgument(f"the folder of '{path}' does not exist; create '{folder}' first")
    return folder


def _commit(tmp, path, overwrite):
    if overwrite:
        os.replace(tmp, path)
        return
    try:  # no-clobber rename: fails if the target appeared since the check
        os.link(tmp, path)
    except FileExistsError:
        raise _exists(path) from None
    except OSError:  # file systems without hard links: the check above is the best we can do
        if os.path.lexists(path):
            raise _exists(path) from None
        os.replace(tmp, path)
        return
    os.unlink(tmp)


@contextlib.contextmanager
def atomic_path(path, overwrite=True, inputs=(), mode=0o666, suffix=".tmp"):
    """Yields a temp file path next to `path` (the file exists, empty); renamed onto `path` when the
    block ends without an exception, removed otherwise. suffix: the temp name's ending (a writer
    that insists on an extension, e.g. ".tmp.blend")."""
    path = os.fspath(path)
    folder = _check_target(path, overwrite, inputs)
    fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=suffix, dir=folder)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, mode & ~current_umask())
        _commit(tmp, path, overwrite)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_bytes(path, data, overwrite=True, inputs=()):
    with atomic_path(path, overwrite=overwrite, inputs=inputs) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
    return os.fspath(path)


def write_text(path, text, overwrite=True, inputs=()):
    return write_bytes(path, text.encode("utf-8"), overwrite=overwrite, inputs=inputs)


def write_json(path, data, overwrite=True, inputs=(), indent=2):
    return write_text(
        path, json.dumps(data, indent=indent, ensure_ascii=False) + "\n", overwrite=overwrite, inputs=inputs
    )


@contextlib.contextmanager
def atomic_dir(path, overwrite=False, inputs=(), create_parent=True):
    """Yields an empty temp folder next to `path`; when the block succeeds it replaces `path` (an
    existing folder only with overwrite=True; the old one is removed after the swap). On failure the
    temp folder is removed and `path` is as it was. create_parent=False refuses a missing parent."""
    path = os.fspath(path)
    check_not_input(path, inputs)
    if not overwrite and os.path.lexists(path):
        raise _exists(path)
    parent = os.path.dirname(os.path.abspath(path))
    made = []
    if not os.path.isdir(parent):
        if not create_parent:
            raise InvalidArgument(f"the folder of '{path}' does not exist; create '{parent}' first")
        head = parent
        while not os.path.isdir(head):
            made.append(head)
            head = os.path.dirname(head)
        os.makedirs(parent, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix=f".{os.path.basename(path)}.", suffix=".tmp", dir=parent)
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~current_umask())
        if os.path.lexists(path) and not overwrite:
            raise _exists(path)
        replace_dir(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        for folder in made:  # parents this call created: a failed write leaves nothing behind
            with contextlib.suppress(OSError):
                os.rmdir(folder)
        raise


def replace_dir(src, target):
    """Renames folder src onto target; an existing target is moved aside first (into a temp folder
    next to it), restored if the rename fails, and removed afterwards."""
    src, target = os.fspath(src), os.fspath(target)
    if not os.path.lexists(target):
        os.rename(src, target)
        return
    old = tempfile.mkdtemp(
        prefix=f".{os.path.basename(target)}.old.", suffix=".tmp", dir=os.path.dirname(os.path.abspath(target))
    )
    try:
        os.rename(target, os.path.join(old, "x"))
        try:
            os.rename(src, target)
        except BaseException:
            os.rename(os.path.join(old, "x"), target)
            raise
    finally:
        shutil.rmtree(old, ignore_errors=True)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so every atomic writer unwinds and removes its temp entry."""


def handle_termination():
    """SIGTERM -> Terminated (a KeyboardInterrupt) in the main thread; a no-op elsewhere."""
    if threading.current_thread() is not threading.main_thread():
        return

    def raise_terminated(signum, frame):
        raise Terminated()

    signal.signal(signal.SIGTERM, raise_terminated)
