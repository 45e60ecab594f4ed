"""Where to put generated keyframes: where the strain changes, and the memory they need.

Adaptive placement: every sampled frame t gets a cheap per-face signature of its strain,

    q_f(t) = â_f / (c λ) · e^{2iθ_f}

â_f the bounded length-preserving amplitude of face f's saturated smaller stretch s₁
(:mod:`core.amplitude_bound`, no line-field solve), θ_f the angle of the s₁ direction in
the rest frame (doubled: a line, not a vector), c λ the largest fold height. The change
between two frames is max_f |q_f(t) − q_f(k)| (dimensionless, ≤ 2). Walking the frames,
a keyframe k is followed by the last frame t whose change from k stays ≤ ``tolerance``,
and never by more than ``max_gap`` frames: dense where the strain changes fast (contact),
sparse where it is still; the first and last frames are always keyframes.
"""
from __future__ import annotations

import numpy as np

from .amplitude_bound import MAX_FOLD_HEIGHT, saturate_stretch, soft_min
from .budget import BudgetError, default_max_memory, format_size
from .errors import CWFError
from .strain import face_strain, rest_frames
from .wrinkle_amplitude import length_preserving_amplitude

__all__ = ["TOLERANCE", "strain_signature", "place_keyframes", "deformation_bytes",
           "check_deformation_budget", "MAX_SAMPLED_FRAMES"]

TOLERANCE = 0.3
"""Default largest change of the strain signature between consecutive keyframes."""
MAX_SAMPLED_FRAMES = 100_000
"""More sampled frames than this are refused (each one is a depsgraph evaluation)."""


def strain_signature(V0, F, V, wavelength, *, frames=None, critical_strain=1e-3,
                     max_fold_height=MAX_FOLD_HEIGHT):
    """(m,) complex128 signature q_f of deformed positions V (n, 3) against rest V0, F.

    ``frames``: :func:`core.strain.rest_frames` of (V0, F) to reuse over many frames."""
    frames = rest_frames(V0, F) if frames is None else frames
    st = face_strain(V0, F, V, frames=frames)
    c = max_fold_height or MAX_FOLD_HEIGHT
    s = saturate_stretch(np.maximum(st.stretch[:, 0], 1e-3))
    a = soft_min(length_preserving_amplitude(s, 1.0, critical_strain), c) / c
    T = st.T
    d2 = np.einsum("mki,mk->mi", T, st.direction_min)
    return a * np.exp(2j * np.arctan2(d2[:, 1], d2[:, 0]))


def place_keyframes(signatures, max_gap, tolerance=TOLERANCE):
    """Indices of the keyframes among K sampled consecutive frames.

    Parameters
    ----------
    signatures : (K, m) complex or sequence of (m,)   :func:`strain_signature` per frame
    max_gap : int >= 1   the largest number of frames between two keyframes
    tolerance : float > 0   the largest signature change between two keyframes

    Returns
    -------
    (k,) int64 increasing indices, 0 and K − 1 included; consecutive ones differ by
    1 .. max_gap, and by 1 wherever one frame alone changes by more than ``tolerance``.
    """
    if isinstance(max_gap, bool) or int(max_gap) != max_gap or max_gap < 1:
        raise CWFError(f"max_gap: expected an integer >= 1, got {max_gap!r}")
    if not np.isfinite(tolerance) or tolerance <= 0:
        raise CWFError(f"tolerance: expected a number > 0, got {tolerance!r}")
    K = len(signatures)
    if K == 0:
        raise CWFError("signatures: expected at least one frame")
    out = [0]
    k = 0
    t = 1
    while t < K:
        change = np.max(np.abs(signatures[t] - signatures[k]), initial=0.0)
        if change > tolerance or t - k > max_gap:
            nxt = t - 1 if t - 1 > k else t
            out.append(nxt)
            k = nxt
            t = k + 1
            continue
        t += 1
    if out[-1] != K - 1:
        out.append(K - 1)
    return np.asarray(out, dtype=np.int64)


def deformation_bytes(n_vertices, n_faces, n_sampled, n_keyframes):
    """Estimated peak bytes of generating keyframes: the sampled positions (24 B per vertex
    and frame, twice while they are converted) and, per keyframe, its arrays and strain
    field (≈ 200 B per face and 120 B per vertex)."""
    return (64 << 20) + 48.0 * n_vertices * n_sampled \
        + float(n_keyframes) * (200.0 * n_faces + 120.0 * n_vertices)


def check_deformation_budget(n_vertices, n_faces, n_sampled, n_keyframes, limit=None):
    """Raise BudgetError / CWFError, naming the frame count, before anything is sampled."""
    if n_sampled > MAX_SAMPLED_FRAMES:
        raise CWFError(f"keyframes from deformation: {n_sampled:,} frames to sample, more "
                       f"than {MAX_SAMPLED_FRAMES:,}: use a shorter frame range")
    limit = default_max_memory() if limit is None else limit
    need = deformation_bytes(n_vertices, n_faces, n_sampled, n_keyframes)
    if need > limit:
        raise BudgetError(f"keyframes from deformation: {n_sampled:,} frames × "
                          f"{n_vertices:,} vertices need about {format_size(need)} of memory, "
                          f"more than the {format_size(limit)} allowed: use a shorter frame "
                          "range")
