"""Rate limit in time of the amplitude of wrinkles generated from a deformation.

The keyframes of a fast-changing strain (contact) are dense and each one's stripe pattern is
an independent solve, aligned per patch to its predecessor: between two keyframes a frame
apart, a patch can appear at full amplitude, or crests can sit half a period from where
they were (a stripe singularity that moved). Both read as a pop. :func:`rate_limit_amplitude`
lowers the amplitudes, vertex by vertex, until the full field a·z̃ changes by at most
r·A per frame between consecutive keyframes (A the largest amplitude of the sequence,
r the rate): a new patch fades in over ≥ 1/r frames, a moved singularity gets a dip in
both keyframes. Nothing grows, and a limit that is already met changes nothing.

The bake applies the same limit to the interpolated frames of a layer with generated
keyframes, the keyframes held fixed (``fixed``): where the space-time solve slides crests
faster than r·A per frame between two keyframes, the amplitude dips there instead.
"""
from __future__ import annotations

import numpy as np

from .errors import CWFError

__all__ = ["AMPLITUDE_RATE", "rate_limit_amplitude"]

AMPLITUDE_RATE = 0.3
"""Default r: the largest change of a vertex's a·z̃ per frame, × the largest amplitude."""


def rate_limit_amplitude(frames, amps, rate=AMPLITUDE_RATE, scale=None, z=None, sweeps=20,
                         fixed=None):
    """(K, n) float64 amplitudes a' ≤ ``amps`` whose full field a'·z̃ changes by at most
    r·A per frame: |a'_k z̃_k − a'_j z̃_j| ≤ r·A·|f_k − f_j| for consecutive keyframes.

    frames : (K,) increasing frame numbers; amps : (K, n) float >= 0 (per keyframe, per
    vertex); rate : float >= 0 r per frame (0: unchanged); scale : A (None: the largest of
    ``amps``); z : (K, n) unit complex z̃ or None (then the bound is on |a'_k − a'_j| alone
    and a' is the largest r·A-Lipschitz function below ``amps``); fixed : (K,) bool or None,
    rows that are never lowered (the keyframes of an interpolated sequence: each stretch
    between two fixed rows is then limited on its own, whatever else is baked).

    The displacement is Re of the full field a·z̃ (or a profile of it), so the bound limits
    both a patch that appears between two close keyframes (it fades in over ≥ 1/r frames)
    and crests that the independent stripe solves put half a period apart, or a stripe
    singularity that moves (the amplitude dips there in both keyframes instead of popping).
    Each pair is solved in closed form for the later amplitude (forward sweep) or the
    earlier one (backward sweep): |a z − b w|² ≤ R² ⇔ a ≤ b cos θ + √(R² − b² sin² θ),
    θ = arg(z w̄); sweeps only lower amplitudes, so they converge; ``sweeps`` pairs of them.
    """
    a = np.array(amps, dtype=np.float64)
    fr = np.asarray(frames, dtype=np.float64)
    if a.ndim != 2 or a.shape[0] != fr.size:
        raise CWFError(f"amps: expected shape ({fr.size}, n), got {a.shape}")
    if not np.isfinite(rate) or rate < 0:
        raise CWFError(f"rate: expected a number >= 0, got {rate!r}")
    A = float(np.max(a, initial=0.0)) if scale is None else float(scale)
    if rate == 0 or A <= 0 or fr.size < 2:
        return a
    R = rate * A * np.diff(fr)
    if z is None:
        cos = np.ones((fr.size - 1, a.shape[1]))
    else:
        zz = np.asarray(z, dtype=np.complex128)
        if zz.shape != a.shape:
            raise CWFError(f"z: expected shape {a.shape}, got {zz.shape}")
        zz = zz / np.where(np.abs(zz) > 0, np.abs(zz), 1.0)
        cos = np.real(zz[1:] * np.conj(zz[:-1]))
    sin2 = np.maximum(1.0 - cos * cos, 0.0)
    free = np.ones(fr.size, bool) if fixed is None else ~np.asarray(fixed, dtype=bool)
    if free.shape != fr.shape:
        raise CWFError(f"fixed: expected shape {fr.shape}, got {free.shape}")

    def reach(b, k):              # largest a with |a z − b w| ≤ R_k (closest if none)
        return np.maximum(b * cos[k] + np.sqrt(np.maximum(R[k] ** 2 - b * b * sin2[k], 0.0)),
                          0.0)
    for _ in range(sweeps):
        before = a.copy()
        for k in np.flatnonzero(free[1:]) + 1:         # forward: the later one
            a[k] = np.minimum(a[k], reach(a[k - 1], k - 1))
        for k in np.flatnonzero(free[:-1])[::-1]:       # backward: the earlier one
            a[k] = np.minimum(a[k], reach(a[k + 1], k))
        if np.array_equal(a, before):
            break
    return a
