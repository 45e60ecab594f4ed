"""The layer's Max Fold Height on hand-made keyframes (designed, edited, drawn).

A designed or edited keyframe's amplitude is bounded by ``layer.max_fold_height`` × the
local wavelength 2π/|ω| and by the rest mesh's curvature
(:func:`core.amplitude_bound.bound_amplitude` with ``exact_below``: an amplitude below half
the bound is kept bit for bit). Imported keyframes are never bounded (the user's arrays).
"""
from __future__ import annotations

import numpy as np

from ... import core
from ...core.amplitude_bound import bound_amplitude, limited_patches

__all__ = ["bound_made", "set_bound", "bound_text"]


def bound_made(mesh, cwf, layer):
    """``(CWF, (regions, vertices))``: ``cwf`` with its amplitude bounded by the layer's
    Max Fold Height (module docstring), with the patches and vertices where the bound took
    more than 1 % off ((0, 0) and ``cwf`` itself where it changed nothing)."""
    c = float(getattr(layer, "max_fold_height", 0.0))
    if c <= 0 or not np.any(cwf.amp):
        return cwf, (0, 0)
    b = bound_amplitude(mesh, cwf.amp, cwf.omega, max_fold_height=c, exact_below=True)
    if np.array_equal(b.amp, cwf.amp):
        return cwf, (0, 0)
    out = core.cwf.CWF(np.asarray(cwf.omega), b.amp, np.asarray(cwf.z))
    return out, (limited_patches(mesh.E, b.limited), b.n_limited)


def set_bound(item, regions, vertices):
    """Remember on keyframe ``item`` where its fold-height bound took effect."""
    item.bound_regions, item.bound_vertices = int(regions), int(vertices)


def bound_text(item):
    """Words for the artist when keyframe ``item``'s amplitude was bounded, else ''."""
    if not item.bound_vertices:
        return ""
    r = item.bound_regions
    return (f"Max Fold Height lowered the wrinkles in {r} region{'s' if r != 1 else ''} "
            f"({item.bound_vertices} vertices)")
