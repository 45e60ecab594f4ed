"""Temporal coherence of a baked displacement: the largest per-frame jump.

For heights h_t (the displacement along the normal of every fine vertex at consecutive
frames t) the figure is

    J = max_{t, v} |h_{t+1}(v) − h_t(v)| / max_{t, v} a_t(v)

(a the amplitude, or |h| when no amplitude is given): a crest moving by a fraction of a
wavelength per frame changes h by at most ≈ 2π·(fraction)·a, so J ≤ 0.5 reads as crests
that move continuously, J ≳ 1 as a visible pop.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import CWFError

__all__ = ["Jump", "largest_jump"]


@dataclass(frozen=True)
class Jump:
    """ratio : float   J (0 for fewer than two frames or no displacement)
    step : int         index t of the worst step t → t+1 (−1 if none)
    vertex : int       fine vertex of the worst change (−1 if none)
    steps_over : int   steps with some change above ``threshold`` × the largest amplitude
    scale : float      the largest amplitude (or |h|) the ratio is relative to"""
    ratio: float
    step: int
    vertex: int
    steps_over: int
    scale: float


def largest_jump(heights, amplitudes=None, threshold=0.5):
    """:class:`Jump` of per-frame heights (T, n) (scene units), relative to the largest of
    ``amplitudes`` (T, n) or scalar (None: the largest |height|)."""
    h = np.asarray(heights, dtype=np.float64)
    if h.ndim != 2:
        raise CWFError(f"heights: expected shape (frames, vertices), got {h.shape}")
    if not np.all(np.isfinite(h)):
        raise CWFError("heights: non-finite value")
    scale = float(np.max(np.abs(h), initial=0.0)) if amplitudes is None \
        else float(np.max(amplitudes, initial=0.0))
    if h.shape[0] < 2 or scale <= 0:
        return Jump(0.0, -1, -1, 0, scale)
    d = np.abs(np.diff(h, axis=0))
    per_step = d.max(axis=1)
    t = int(np.argmax(per_step))
    return Jump(float(per_step[t] / scale), t, int(np.argmax(d[t])),
                int(np.count_nonzero(per_step > threshold * scale)), scale)
