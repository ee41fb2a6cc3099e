"""Reading files that may be damaged or hostile (atlases, presets, packs someone downloaded).

One rule for every Python reader: open only a regular file (never a FIFO, device or socket, so an
open cannot hang), check its size against the format's stated limit before reading, read a bounded
number of bytes, and turn any failure into FormatError naming the file (and the field, where there
is one). The format-specific schemas (atlas.py, presets) are built on these helpers.
"""

import ast
import json
import math
import os
import stat

import numpy as np

from .errors import BrdfmixError, BrdfmixIOError, FormatError

_KIND = {
    stat.S_IFIFO: "a FIFO",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFSOCK: "a socket",
    stat.S_IFDIR: "a folder",
}


def describe_mode(mode):
    return _KIND.get(stat.S_IFMT(mode), "not a regular file")


def open_regular(path, max_bytes, what="file"):
    """A binary file object of `path` after checking it is a regular file of at most max_bytes
    (the check is on the opened descriptor, opened non-blocking so a FIFO cannot hang the open).
    Raises BrdfmixIOError (missing, unreadable) or FormatError (not a regular file, empty, too big)."""
    path = os.fspath(path)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise BrdfmixIOError(f"{what} '{path}': no such file") from None
    except OSError as exc:
        raise BrdfmixIOError(f"cannot open {what} '{path}': {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise FormatError(f"{what} '{path}' is {describe_mode(st.st_mode)}, not a regular file")
        if st.st_size == 0:
            raise FormatError(f"{what} '{path}' is empty")
        if st.st_size > max_bytes:
            raise FormatError(f"{what} '{path}' has {st.st_size} bytes; the limit is {max_bytes}")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_bounded(f, max_bytes, where):
    """All of stream f, refusing more than max_bytes (counts the bytes really read, not a header's
    claim)."""
    data = f.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise FormatError(f"{where} is larger than its limit of {max_bytes} bytes")
    return data


def read_json_file(path, max_bytes, what="file"):
    """The parsed JSON of a regular file of at most max_bytes -> any JSON value (schema checks are
    the caller's); FormatError names the file."""
    path = os.fspath(path)
    with open_regular(path, max_bytes, what) as f:
        data = read_bounded(f, max_bytes, f"{what} '{path}'")
    return parse_json(data, f"{what} '{path}'")


def parse_json(data, where):
    try:
        return json.loads(data.decode("utf-8"), parse_constant=_refuse_constant)
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise FormatError(f"{where} is not valid JSON ({exc})") from None


def _refuse_constant(name):
    raise ValueError(f"{name} is not a JSON number")


# --------------------------------------------------------------------------------------------------
# .npy members (numpy's format 1.0 / 2.0 / 3.0), parsed and checked before any array is allocated
# --------------------------------------------------------------------------------------------------
NPY_MAGIC = b"\x93NUMPY"
_MAX_HEADER = 1 << 16


def read_npy_header(f, where):
    """(dtype, shape, fortran_order) of the .npy at the stream's position, header bytes bounded.
    Only plain numeric little-endian or byte dtypes are accepted (no objects, no records)."""
    magic = f.read(8)
    if len(magic) != 8 or magic[:6] != NPY_MAGIC:
        raise FormatError(f"{where} is not a .npy array")
    major = magic[6]
    size_len = 2 if major == 1 else 4 if major in (2, 3) else None
    if size_len is None:
        raise FormatError(f"{where}: unknown .npy version {major}.{magic[7]}")
    raw = f.read(size_len)
    if len(raw) != size_len:
        raise FormatError(f"{where}: truncated .npy header")
    hlen = int.from_bytes(raw, "little")
    if hlen > _MAX_HEADER:
        raise FormatError(f"{where}: .npy header of {hlen} bytes (limit {_MAX_HEADER})")
    text = f.read(hlen)
    if len(text) != hlen:
        raise FormatError(f"{where}: truncated .npy header")
    try:
        header = ast.literal_eval(text.decode("latin1" if major < 3 else "utf-8"))
    except (ValueError, SyntaxError, UnicodeDecodeError, MemoryError, RecursionError):
        raise FormatError(f"{where}: unreadable .npy header") from None
    if not isinstance(header, dict) or set(header) != {"descr", "fortran_order", "shape"}:
        raise FormatError(f"{where}: .npy header is not {{descr, fortran_order, shape}}")
    descr, fortran, shape = header["descr"], header["fortran_order"], header["shape"]
    if not isinstance(descr, str) or descr not in _DTYPES:
        raise FormatError(f"{where}: array type {descr!r} is not one of {', '.join(sorted(_DTYPES))}")
    if not isinstance(fortran, bool):
        raise FormatError(f"{where}: fortran_order is not true/false")
    if not isinstance(shape, tuple) or not all(type(s) is int and s >= 0 for s in shape) or len(shape) > 4:
        raise FormatError(f"{where}: array shape {shape!r} is not a tuple of sizes")
    return np.dtype(descr), shape, fortran


_DTYPES = {"|u1", "|i1", "<u2", "<i2", "<u4", "<i4", "<u8", "<i8", "<f4", "<f8", "|b1"}


def read_npy(f, where, max_bytes):
    """The array of a .npy stream after checking its header's size against max_bytes; reads exactly
    the bytes the header states and refuses a short or a longer member."""
    dtype, shape, fortran = read_npy_header(f, where)
    count = math.prod(shape)
    nbytes = count * dtype.itemsize
    if nbytes > max_bytes:
        raise FormatError(f"{where}: array of shape {shape} ({nbytes} bytes) is larger than the limit of {max_bytes}")
    data = f.read(nbytes)
    if len(data) != nbytes:
        raise FormatError(f"{where}: truncated array ({len(data)} of {nbytes} bytes)")
    if f.read(1):
        raise FormatError(f"{where}: bytes after the array")
    a = np.frombuffer(data, dtype=dtype, count=count)
    return a.reshape(shape, order="F" if fortran else "C")


def key_text(key):
    """A field name fit for a message (a hostile key may be long or not a string)."""
    text = str(key)
    return text if len(text) <= 60 else text[:57] + "..."


def value_text(value):
    """repr(value), cut to 60 characters for a message."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


class Schema:
    """Field checks of a parsed file: each failure is FormatError "<prefix><field> <what><suffix>"."""

    def __init__(self, prefix, suffix=""):
        self.prefix, self.suffix = prefix, suffix

    def fail(self, field, message):
        raise FormatError(f"{self.prefix}{field} {message}{self.suffix}")

    def typed(self, value, field, types, label):
        if isinstance(value, bool) and not (types is bool or (isinstance(types, tuple) and bool in types)):
            self.fail(field, f"must be {label}, got {value!r}")
        if not isinstance(value, types):
            self.fail(field, f"must be {label}, got {type(value).__name__} {value_text(value)}")
        return value

    def integer(self, value, field, lo, hi, optional=False):
        if optional and value is None:
            return None
        self.typed(value, field, int, "an integer")
        if not lo <= value <= hi:
            self.fail(field, f"must be between {lo} and {hi}, got {value_text(value)}")
        return value

    def number(self, value, field, lo=None, hi=None):
        self.typed(value, field, (int, float), "a number")
        if not math.isfinite(value) or (lo is not None and value < lo) or (hi is not None and value > hi):
            rng = f" in [{lo}, {hi}]" if lo is not None and hi is not None else (f" >= {lo}" if lo is not None else "")
            self.fail(field, f"must be a finite number{rng}, got {value_text(value)}")
        return value

    def choice(self, value, field, choices):
        if not isinstance(value, str) or value not in choices:
            self.fail(field, f"must be one of {', '.join(choices)}, got {value_text(value)}")
        return value

    def text(self, value, field, max_len=10000):
        self.typed(value, field, str, "a string")
        if len(value) > max_len:
            self.fail(field, f"is longer than {max_len} characters")
        return value

    def sized(self, value, field, types, label, max_len, unit):
        """`value` is a `types` (named `label`) of at most `max_len` `unit`."""
        self.typed(value, field, types, label)
        if len(value) > max_len:
            self.fail(field, f"has more than {max_len} {unit}")
        return value

    def numbers(self, value, field, max_len=64):
        self.sized(value, field, list, "a list of numbers", max_len, "values")
        for i, x in enumerate(value):
            self.number(x, f"{field}[{i}]")
        return value

    def weights(self, value, field, max_len=100000):
        self.sized(value, field, dict, "an object {material: weight}", max_len, "entries")
        for k, w in value.items():
            self.number(w, f"{field}.{key_text(k)}", 0.0)
        return value


def format_error_from(exc, where):
    """A FormatError for any exception raised while parsing `where` (brdfmix errors pass through)."""
    if isinstance(exc, BrdfmixError):
        return exc
    detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return FormatError(f"{where} is damaged ({type(exc).__name__}: {detail})")


__all__ = [
    "open_regular",
    "read_bounded",
    "read_json_file",
    "parse_json",
    "read_npy_header",
    "read_npy",
    "format_error_from",
    "describe_mode",
    "Schema",
    "key_text",
    "value_text",
]
