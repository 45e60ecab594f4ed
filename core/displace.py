"""The displacement rule of the wrinkled surface (paper eq. 1 with a profile, B.6).

Every wrinkled surface of the project — the bake (rest or deformed base, one or several
layers), the preview, the timeline scrub and :meth:`core.subdivision.UpsampleResult.wrinkled`
— is ``X + H · N`` with the per-vertex height summed over the wrinkle layers

    H = Σ_l s_l · a_l · P_l(φ_l),        z'_l = a_l e^{iφ_l}

(:func:`layer_heights` of one layer, :func:`sum_heights` of several, :func:`displace`).
For the Sine profile ``a · P(φ) = Re z'``, so one Sine layer is ``X + s · Re(z') · N`` bit
for bit.
"""
from __future__ import annotations

import numpy as np

from .profiles import as_profile

__all__ = ["layer_heights", "sum_heights", "displace", "shaped"]


def layer_heights(z, profile=None, scale=1.0):
    """(n,) float64 ``scale · a · P(φ)`` of one layer's fine z' (n,) complex.

    profile : :class:`~core.profiles.Profile`, a preset name, or None (Sine: ``Re z'``)
    scale : the layer's displacement scale (scene units per unit of a·P)
    """
    z = np.asarray(z)
    h = z.real if profile is None else as_profile(profile).height(z)
    return float(scale) * h


def sum_heights(layers):
    """(n,) float64 ``Σ_l s_l · a_l · P_l(φ_l)`` of ``layers``, an iterable of
    (z (n,) complex, profile, scale) in layer order (left to right, as the bake sums)."""
    H = None
    for z, profile, scale in layers:
        h = layer_heights(z, profile, scale)
        H = h if H is None else H + h
    if H is None:
        raise ValueError("sum_heights: no layer")
    return H


def displace(X, N, heights):
    """(n, 3) float64 ``X + heights · N``: positions X (n, 3) moved along the unit normals
    N (n, 3) by ``heights`` (n,) (scene units), the layers' sum (:func:`sum_heights`).

    The one place where the summed heights meet the surface (bake, preview, scrub,
    ``UpsampleResult.wrinkled``): a limit on the heights (fold-over) goes here."""
    return X + np.asarray(heights)[:, None] * N


def shaped(profile):
    """True when ``profile`` is not the sine (a sharp preset or Custom): its heights depend
    on |z'| and arg z' and it can be under-resolved by the fine mesh
    (``core.profiles.resolution_warning``)."""
    return profile is not None and not as_profile(profile).is_sine
