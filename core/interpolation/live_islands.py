"""The islands a segment's solve moves: those with a kinetic term somewhere (A §2.6).

On an island where a|ω|² = 0 at both keyframes at every vertex (no wave: a = 0 or ω = 0
over the whole island) the kinetic weight κ ∝ g_bd vanishes, so nothing ties its frames
together and each frame block there is the unit + Knöppel Hessian alone, singular (a
global phase turn of the island costs nothing; with z = 0 the block is only the Knöppel
Laplacian). Islands share no edge, so the objective is the sum of per-island objectives:
such an island is held at its initial z (the keyframes' linear blend) and the others are
solved as if it were absent. On an island with κ > 0 at one vertex the frame blocks are
positive definite (connected Knöppel graph + a positive diagonal).
"""
from __future__ import annotations

import numpy as np

__all__ = ["solved_vertices"]


def solved_vertices(mesh, kappa):
    """(q,) int64 sorted vertices of the islands with κ > 0 at some vertex and interval, or
    None when that is every vertex (the whole mesh is solved).

    kappa : (K−1, n) float64   the objective's kinetic coefficients
    """
    comp = mesh.components
    moving = np.zeros(int(comp.max()) + 1, dtype=bool)
    moving[comp[np.any(kappa > 0, axis=0)]] = True
    keep = moving[comp]
    return None if keep.all() else np.flatnonzero(keep)
