"""Memory estimates of a job from its sizes, checked against a budget BEFORE allocating.

The estimates are peak resident memory measured on the bunny (502 vertices, 1000 faces;
``ru_maxrss`` of a fresh process, numpy 2.x): Loop upsampling holds ≈ 2.7 kB per fine
vertex (levels 1–4 give 5.9, 23, 88, 348 MB), the space-time interpolation ≈ 2.4 kB per
vertex and frame (10 frames 20 MB, 40 frames 55 MB). The constants below round these up.
A fine level has ≈ 4^L times the coarse vertex count (Euler: V' = V + E ≈ 4V).

bpy-free, so that the add-on checks its bakes with the same numbers.
"""
from __future__ import annotations

import os
import re

from .errors import CWFError

__all__ = ["BudgetError", "physical_memory", "default_max_memory", "parse_size",
           "format_size", "upsample_bytes", "interpolate_bytes", "check_budget",
           "MAX_LEVELS", "BYTES_PER_FINE_VERTEX", "BYTES_PER_VERTEX_FRAME"]

MAX_LEVELS = 7                   # 4^7 ≈ 16 000 fine faces per coarse face
BYTES_PER_FINE_VERTEX = 3000     # Upsampler operators + one frame's fine arrays
BYTES_PER_VERTEX_FRAME = 3000    # interpolation: track, objective, Hessian, preconditioner
BASE_BYTES = 64 << 20            # interpreter, numpy, scipy
DEFAULT_FRACTION = 0.5


class BudgetError(CWFError):
    """A job's estimated memory exceeds the budget (``--max-memory``)."""


def physical_memory():
    """Physical memory of the machine in bytes (8 GiB if it cannot be determined)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return 8 << 30


def default_max_memory():
    """The default budget: :data:`DEFAULT_FRACTION` of physical memory, in bytes."""
    return int(DEFAULT_FRACTION * physical_memory())


_UNITS = {"": 1, "b": 1, "k": 1 << 10, "kb": 1 << 10, "kib": 1 << 10, "m": 1 << 20,
          "mb": 1 << 20, "mib": 1 << 20, "g": 1 << 30, "gb": 1 << 30, "gib": 1 << 30,
          "t": 1 << 40, "tb": 1 << 40, "tib": 1 << 40}


def parse_size(text):
    """'4G', '512M', '1.5GiB', '1000000' → bytes (int > 0); CWFError otherwise."""
    m = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]*)?)\s*([a-zA-Z]*)\s*", str(text))
    if not m or m.group(2).lower() not in _UNITS:
        raise CWFError(f"--max-memory: expected a size such as 4G or 512M, got "
                       f"{str(text)[:20]!r}")
    value = float(m.group(1)) * _UNITS[m.group(2).lower()]
    if not 0 < value < 1 << 60:
        raise CWFError(f"--max-memory: expected a size > 0, got {str(text)[:20]!r}")
    return int(value)


def format_size(n):
    """Bytes as '1.5 GB' (binary multiples)."""
    n = float(n)
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1024 or unit == "TB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} PB"   # pragma: no cover


def upsample_bytes(n_vertices, levels):
    """Estimated peak bytes of Loop upsampling ``levels`` times (one frame at a time)."""
    return BASE_BYTES + BYTES_PER_FINE_VERTEX * int(n_vertices) * 4.0 ** int(levels)


def interpolate_bytes(n_vertices, n_frames, levels=None):
    """Estimated peak bytes of interpolating ``n_frames`` solved frames on ``n_vertices``
    vertices, plus the upsampler when ``levels`` is given (frames upsampled one by one)."""
    b = BASE_BYTES + BYTES_PER_VERTEX_FRAME * float(n_vertices) * float(n_frames)
    if levels is not None:
        b += upsample_bytes(n_vertices, levels) - BASE_BYTES
    return b


def check_budget(estimate, limit, what, advice):
    """Raise :class:`BudgetError` if ``estimate`` > ``limit`` bytes.

    Parameters
    ----------
    estimate, limit : float   bytes
    what : str                the job and its sizes ("bunny.json: 5000 frames × 502 vertices")
    advice : str              what to lower ("fewer frames or --guide-frames")
    """
    if estimate > limit:
        raise BudgetError(f"{what} needs about {format_size(estimate)} of memory, more "
                          f"than --max-memory {format_size(limit)}: use {advice}, or "
                          f"raise --max-memory")
