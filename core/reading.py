"""Bounded, decoded, validated input: the one way the core reads a user's file.

Every text read checks that the path is a regular file (not ``/dev/zero``, a FIFO or a
folder), refuses files larger than a bound before reading them, and decodes UTF-8
strictly. JSON is parsed with NaN/Infinity refused, depth bounded and numbers checked.
Messages name the file, are one line and never quote more than a short sanitised excerpt
of its content (:func:`excerpt`).
"""
from __future__ import annotations

import json
import math
import os
import stat
from pathlib import Path

import numpy as np

from .errors import CWFError

__all__ = ["read_text", "read_json", "excerpt", "resolve_inside", "MAX_TEXT_BYTES",
           "MAX_JSON_BYTES", "MAX_JSON_DEPTH", "check_array"]

MAX_TEXT_BYTES = 1 << 30       # 1 GiB: an OBJ of ~15 million vertices
MAX_JSON_BYTES = 16 << 20
MAX_JSON_DEPTH = 32


def excerpt(text, limit=12):
    """A short printable excerpt of an untrusted value for a message: a string quoted, at
    most ``limit`` characters, control and non-ASCII characters replaced by '?', then '…';
    a number as such; any other value by its type name."""
    if not isinstance(text, str):
        text = repr(text) if isinstance(text, (int, float)) else type(text).__name__
        return "".join(c if " " <= c <= "~" else "?" for c in text[:limit])
    s = "".join(c if " " <= c <= "~" else "?" for c in text[:limit])
    return repr(s + ("…" if len(text) > limit else ""))


def read_text(path, what="file", max_bytes=MAX_TEXT_BYTES):
    """Read a whole UTF-8 text file with its size bounded.

    Parameters
    ----------
    path : str or Path
    what : str         how the message calls the file ("omega", "mesh", ...)
    max_bytes : int    refuse larger files before reading them

    Returns
    -------
    str
    """
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as err:
        raise CWFError(f"{path}: cannot read {what} ({err.strerror})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
            raise CWFError(f"{path}: cannot read {what} ({kind})")
        if st.st_size > max_bytes:
            raise CWFError(f"{path}: {what} is {st.st_size} bytes, more than the limit "
                           f"of {max_bytes}")
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(max_bytes + 1)
    except OSError as err:
        raise CWFError(f"{path}: cannot read {what} ({err.strerror})") from None
    finally:
        os.close(fd)
    if len(data) > max_bytes:
        raise CWFError(f"{path}: {what} is larger than the limit of {max_bytes} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise CWFError(f"{path}:{line}: {what} is not UTF-8 text (byte {err.start})") from None


def _reject_constant(name):
    raise ValueError(f"{name} is not a valid JSON number")


def _parse_float(s):
    v = float(s)
    if not math.isfinite(v):
        raise ValueError(f"number {s[:12]} out of range")
    return v


def _depth(obj, limit):
    """Nesting depth of parsed JSON, iteratively; stops past ``limit``."""
    stack, depth = [(obj, 1)], 0
    while stack:
        o, d = stack.pop()
        if isinstance(o, (dict, list)):
            depth = max(depth, d)
            if depth > limit:
                return depth
            stack.extend((v, d + 1) for v in (o.values() if isinstance(o, dict) else o))
    return depth


def read_json(path, what="JSON", max_bytes=MAX_JSON_BYTES):
    """Read a JSON file holding one object (dict), strictly.

    NaN, Infinity, numbers overflowing float64, integers of more than 4300 digits and
    nesting deeper than :data:`MAX_JSON_DEPTH` are refused. Returns the dict.
    """
    path = Path(path)
    text = read_text(path, what, max_bytes)
    try:
        raw = json.loads(text, parse_constant=_reject_constant, parse_float=_parse_float)
    except json.JSONDecodeError as err:
        raise CWFError(f"{path}:{err.lineno}: invalid JSON ({err.msg})") from None
    except (ValueError, RecursionError) as err:
        raise CWFError(f"{path}: invalid JSON ({str(err).splitlines()[0][:60]})") from None
    if _depth(raw, MAX_JSON_DEPTH) > MAX_JSON_DEPTH:
        raise CWFError(f"{path}: {what} nested deeper than {MAX_JSON_DEPTH} levels")
    if not isinstance(raw, dict):
        raise CWFError(f"{path}: expected a JSON object, got {type(raw).__name__}")
    return raw


def resolve_inside(folder, name, source, key, allow_outside=False):
    """The path a data file names, refused if it leaves the data file's folder.

    Parameters
    ----------
    folder : Path           the folder of the file that names ``name`` (data.json, spec)
    name : str              the relative file name found in it
    source : Path           that file (for the message)
    key : str               its field (for the message)
    allow_outside : bool    accept absolute paths and paths outside ``folder``
    """
    if not isinstance(name, str) or not name or "\x00" in name:
        raise CWFError(f"{source}: {key}: expected a file name, got {excerpt(name)}")
    path = Path(folder) / name
    if not allow_outside:
        base = os.path.realpath(folder)
        real = os.path.realpath(path)
        if os.path.commonpath([base, real]) != base:
            raise CWFError(f"{source}: {key}: {excerpt(name, 40)} is outside the data "
                           f"folder (pass --allow-outside to read it)")
    return path


def check_array(x, path, what, lo=None, hi=None, row_offset=1):
    """Refuse non-finite values and values outside [lo, hi]; the message names the
    file and the first bad line (``row_offset`` is the line of row 0)."""
    x = np.asarray(x)
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(x)
        if lo is not None:
            bad |= x < lo
        if hi is not None:
            bad |= x > hi
    if bad.any():
        k = int(np.flatnonzero(bad.ravel())[0])
        row = k // max(1, x[0].size if x.ndim > 1 else 1)
        rng = "" if lo is None and hi is None else f" (expected {lo} .. {hi})"
        raise CWFError(f"{path}:{row + row_offset}: {what} value {x.ravel()[k]:.6g} is "
                       f"out of range{rng}")
    return x
