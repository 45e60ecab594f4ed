"""The reference's per-value text files (ALGORITHMS.md A §4): omega, amp, zvals, ``.cvs``.

One value (or "re im" pair) per line: ω per edge (e,) in radians, amplitude per vertex
(n,), complex z per vertex (n,). Readers are bounded and strict (:mod:`core.reading`,
the ``MAX_*`` bounds of :mod:`core.io_bounds`); writers print 19 significant digits, as
the reference's C++ ``setprecision(19)``, checked and atomic.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import CWFError
from .io_bounds import MAX_AMPLITUDE, MAX_OMEGA, write_checked
from .reading import check_array, read_text

__all__ = ["read_omega", "write_omega", "read_amp", "write_amp", "read_zvals", "write_zvals",
           "write_values_csv"]


def _fmt19(x):
    """C++ ``setprecision(19)`` (%.19g) of a float array, as strings."""
    return np.char.mod("%.19g", np.asarray(x, dtype=np.float64))


def _read_table(path, what, bound):
    path = Path(path)
    rows = [ln.split() for ln in read_text(path, what).splitlines() if ln.strip()]
    widths = {len(r) for r in rows}
    if len(widths) > 1:
        w = len(rows[0])
        bad = next(i for i, r in enumerate(rows) if len(r) != w)
        raise CWFError(f"{path}:{bad + 1}: expected {w} columns, got {len(rows[bad])}")
    try:
        arr = np.array(rows, dtype=np.float64).reshape(len(rows), -1)
    except (ValueError, OverflowError):
        raise CWFError(f"{path}: {what} file holds non-numeric values") from None
    if not np.all(np.isfinite(arr)):
        bad = np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0]
        raise CWFError(f"{path}:{bad + 1}: non-finite value")
    check_array(arr, path, what, -bound, bound)
    return arr


def _expect_rows(arr, n, path, what):
    if n is not None and arr.shape[0] != n:
        raise CWFError(f"{path}: expected {n} {what} lines, got {arr.shape[0]}")


def read_omega(path, n_edges=None):
    """ω per edge: 1 column, or 2 half-edge columns read as (x - y)/2 (A §1.2). (e,)"""
    arr = _read_table(path, "omega", MAX_OMEGA)
    _expect_rows(arr, n_edges, path, "edge")
    if arr.shape[1] == 1:
        return arr[:, 0].copy()
    if arr.shape[1] == 2:
        return 0.5 * (arr[:, 0] - arr[:, 1])
    raise CWFError(f"{path}: omega needs 1 or 2 columns, got {arr.shape[1]}")


def read_amp(path, n_vertices=None):
    """Amplitude per vertex, one per line. (n,)"""
    arr = _read_table(path, "amplitude", MAX_AMPLITUDE)
    _expect_rows(arr, n_vertices, path, "vertex")
    if arr.shape[1] != 1:
        raise CWFError(f"{path}: amplitude needs 1 column, got {arr.shape[1]}")
    if np.any(arr < 0):
        bad = np.flatnonzero(arr[:, 0] < 0)[0]
        raise CWFError(f"{path}:{bad + 1}: negative amplitude {arr[bad, 0]}")
    return arr[:, 0].copy()


def read_zvals(path, n_vertices=None):
    """Complex z per vertex, "re im" per line. (n,) complex128"""
    arr = _read_table(path, "zvals", MAX_AMPLITUDE)
    _expect_rows(arr, n_vertices, path, "vertex")
    if arr.shape[1] != 2:
        raise CWFError(f"{path}: zvals needs 2 columns (re im), got {arr.shape[1]}")
    return arr[:, 0] + 1j * arr[:, 1]


def _column_text(x):
    s = _fmt19(x)
    width = max((len(t) for t in s), default=0)
    return "".join(t.rjust(width) + "\n" for t in s)


def _zvals_text(z):
    z = np.asarray(z, dtype=np.complex128)
    re, im = _fmt19(z.real), _fmt19(z.imag)
    return "".join(f"{a} {b}\n" for a, b in zip(re, im))


def _csv_text(x):
    return "".join(f"{t},\t3.14159\n" for t in _fmt19(x))


def write_omega(path, omega, *, label=None, _direct=False):
    """One value per edge, 19 significant digits, right-aligned (the reference's printer)."""
    write_checked(path, omega, _column_text, label, _direct)


def write_amp(path, amp, *, label=None, _direct=False):
    """One value per vertex, 19 significant digits, right-aligned."""
    write_checked(path, amp, _column_text, label, _direct)


def write_zvals(path, z, *, label=None, _direct=False):
    """"re im" per vertex, 19 significant digits."""
    write_checked(path, z, _zvals_text, label, _direct)


def write_values_csv(path, x, *, label=None, _direct=False):
    """The reference's ``.cvs`` per-vertex files: "<value>,\\t3.14159" per line (B.6)."""
    write_checked(path, x, _csv_text, label, _direct)
