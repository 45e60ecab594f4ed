"""The bounds of the file formats and the checked text write every core writer uses.

The readers accept coordinates, ω and amplitudes within the ``MAX_*`` bounds below. Every
writer first checks its array (:func:`check_output_values`: finite and within float32
range, Blender's vertex buffers; otherwise nothing is written), then writes its text in
one atomic rename (:func:`put_text`, :mod:`core.atomic`).
"""
from __future__ import annotations

import numpy as np

from .atomic import atomic_write
from .errors import CWFError

__all__ = ["MAX_COORDINATE", "MAX_OMEGA", "MAX_AMPLITUDE", "FLOAT32_MAX",
           "check_output_values", "put_text", "write_checked"]

MAX_COORDINATE = 1e12    # |x| of a vertex; squared areas and cotangents stay finite
MAX_OMEGA = 1e6          # |ω| per edge in radians (a wavelength far below an edge length)
MAX_AMPLITUDE = 1e12     # a and |Re z|, |Im z|
FLOAT32_MAX = float(np.finfo(np.float32).max)


def check_output_values(x, label):
    """Refuse to write ``x`` unless every value is finite and within float32 range.

    label : str   the output file, for the message"""
    x = np.asarray(x)
    parts = (x.real, x.imag) if np.iscomplexobj(x) else (x,)
    for part in parts:
        part = part.reshape(len(part), -1) if part.ndim else part.reshape(1, 1)
        with np.errstate(invalid="ignore", over="ignore"):
            bad = ~(np.abs(part) <= FLOAT32_MAX)
        if bad.any():
            k = int(np.flatnonzero(bad.any(axis=1))[0])
            raise CWFError(f"{label}: result is not finite or beyond float32 range at row "
                           f"{k} (value {part[k][bad[k]][0]:.3g}); nothing written")


def put_text(path, text, label, direct):
    """Write ``text`` to ``path``: atomically, or directly inside a temporary folder."""
    if direct:
        with open(path, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        return
    try:
        with atomic_write(path) as fh:
            fh.write(text)
    except OSError as err:
        raise CWFError(f"{label}: cannot write ({err.strerror})") from None


def write_checked(path, x, to_text, label=None, direct=False):
    """Check ``x`` (:func:`check_output_values`), then write ``to_text(x)`` (:func:`put_text`).

    label : the file named in messages (default ``path``); direct : inside a temporary
    folder, no rename of its own"""
    label = label or path
    check_output_values(x, label)
    put_text(path, to_text(x), label, direct)
