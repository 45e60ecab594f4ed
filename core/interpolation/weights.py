"""The kinetic vertex weight w_v of the space-time objective (ALGORITHMS.md A §2.7).

The reference weights the kinetic term by w_v = min(exp(d_v²/σ²), 1e10), d the heat-method
distance from the edited region, which effectively freezes the far field in time. This is
not in the paper.
"""
from __future__ import annotations

import numpy as np

from ..geodesic import heat_geodesic_distance
from ..regions import FIXED

__all__ = ["kinetic_vertex_weights", "region_sources", "EFFECTIVE_DISTANCE_FACTOR",
           "WEIGHT_CAP"]

EFFECTIVE_DISTANCE_FACTOR = 4.0   # the reference CLI's fixed constant
WEIGHT_CAP = 1e10


def region_sources(mesh, labels):
    """(n,) bool: vertices of selected or interface faces (the sources of A §2.7)."""
    S = np.zeros(mesh.n_vertices, dtype=bool)
    S[mesh.F[np.asarray(labels.face_labels) != FIXED].ravel()] = True
    return S


def kinetic_vertex_weights(mesh, labels):
    """The reference's kinetic weight w_v (A §2.7).

    Parameters
    ----------
    mesh : TriMesh
    labels : RegionLabels or None

    Returns
    -------
    w : (n,) float64   1 everywhere without a selection (or if the sources cover the mesh);
                       else min(exp(d²/σ²), 1e10) with d the heat distance from the sources
                       (0 on them) and σ = (max d − min d)/(2·4) over the islands with
                       an edit; the cap 1e10 on islands without one (frozen in time)
    """
    n = mesh.n_vertices
    if labels is None or not labels.has_selection:
        return np.ones(n)
    S = region_sources(mesh, labels)
    if S.all():
        return np.ones(n)
    d = heat_geodesic_distance(mesh, S)
    d[S] = 0.0
    fin = np.isfinite(d)                 # islands without an edit: +inf, frozen (the cap)
    sigma = (d[fin].max() - d[fin].min()) / (2.0 * EFFECTIVE_DISTANCE_FACTOR)
    with np.errstate(over="ignore", invalid="ignore"):
        return np.where(fin, np.minimum(np.exp((d / sigma) ** 2), WEIGHT_CAP), WEIGHT_CAP)
