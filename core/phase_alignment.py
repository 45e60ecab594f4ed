"""Aligning a generated keyframe to its predecessor, patch by patch.

A keyframe's ω is fixed by the orientation solve only up to sign and its z̃ by the stripe
solve only up to a constant phase, on every connected piece of the wrinkled region
separately (two patches of wrinkles are independent stripe patterns). Each *patch* — a
connected component of the vertices with a > ``threshold``·max a — is aligned to the
previous keyframe on its own:

1. sign: ω (and the direction field) is negated on the patch if Σ_e w_e ω_e ω_e^prev < 0,
   w_e = A_e (a_prev + a) averaged over the edge's ends; z̃ is then conjugated there (the
   stripe pattern of −ω is conj z̃);
2. phase: z̃ is rotated by arg Σ_v A_v √(a_prev a) conj(z̃_v) z̃_v^prev (the rotation that best
   matches the previous pattern where both keyframes have wrinkles); a patch that did not
   overlap the previous wrinkles keeps its phase.

Vertices outside every patch (a = 0) follow their nearest patch (graph distance along the
edges), so the cut between two differently rotated patches lies where a = 0.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, dijkstra

__all__ = ["wrinkled_patches", "nearest_patch", "align_to_previous", "singularity_fade",
           "PATCH_THRESHOLD", "SINGULARITY_FADE"]

PATCH_THRESHOLD = 1e-3
"""Relative amplitude above which a vertex belongs to the wrinkled region."""
SINGULARITY_FADE = 0.3
"""κ_s: the amplitude fades where the stripe eigenvector's modulus is below κ_s × its RMS."""


def singularity_fade(vertex_areas, x, kappa=SINGULARITY_FADE):
    """(n,) factor in [0, 1]: smoothstep(|x_v| / (κ_s · rms)), rms the area-weighted RMS of
    the stripe eigenvector x (n,) over the mesh.

    The Knöppel eigenvector x vanishes at the stripe pattern's singularities (where ω has
    curl and crests must branch); its phase turns by 2π around them, which a wrinkle of
    full amplitude shows as a torn notch. Fading the amplitude with |x| there keeps the
    surface smooth, and the dip moves with the singularity instead of popping."""
    w = np.asarray(vertex_areas, np.float64)
    m = np.abs(np.asarray(x))
    rms = np.sqrt(np.sum(w * m * m) / np.sum(w)) if m.size else 0.0
    if rms <= 0:
        return np.ones(m.shape)
    t = np.clip(m / (kappa * rms), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def wrinkled_patches(E, amp, threshold=PATCH_THRESHOLD):
    """(n,) int64 labels 0..P−1 of the connected wrinkled patches (−1 outside) and P.

    E : (e, 2) int edges; amp : (n,) float >= 0."""
    amp = np.asarray(amp, dtype=np.float64)
    n = amp.size
    top = amp.max() if n else 0.0
    if top <= 0:
        return np.full(n, -1, np.int64), 0
    on = amp > threshold * top
    keep = on[E[:, 0]] & on[E[:, 1]]
    G = sp.coo_matrix((np.ones(int(keep.sum())), (E[keep, 0], E[keep, 1])), shape=(n, n))
    _, lab = connected_components(G, directed=False)
    lab = np.where(on, lab, -1)
    uniq, inv = np.unique(lab[on], return_inverse=True)
    out = np.full(n, -1, np.int64)
    out[on] = inv
    return out, int(uniq.size)


def nearest_patch(V, E, labels):
    """(n,) labels with every vertex outside the patches given its nearest patch's label
    (edge-length distance; vertices no patch reaches keep −1)."""
    on = np.flatnonzero(labels >= 0)
    if on.size == 0 or on.size == labels.size:
        return labels.copy()
    n = labels.size
    L = np.linalg.norm(V[E[:, 1]] - V[E[:, 0]], axis=1) + 1e-300
    G = sp.coo_matrix((L, (E[:, 0], E[:, 1])), shape=(n, n)).tocsr()
    _, _, src = dijkstra(G, directed=False, indices=on, min_only=True,
                         return_predecessors=True)
    out = np.where(src >= 0, labels[np.maximum(src, 0)], -1)
    out[on] = labels[on]
    return out


def align_to_previous(mesh, omega, z, amp, prev, *, direction=None,
                      threshold=PATCH_THRESHOLD):
    """Per-patch sign and phase alignment of (ω, z̃) to ``prev`` = (ω', a', z̃').

    Parameters
    ----------
    mesh : TriMesh (rest); omega : (e,) float; z : (n,) unit complex; amp : (n,) float >= 0
    prev : (omega (e,), amp (n,), z (n,)) of the previous keyframe
    direction : (n, 3) float or None   oriented direction field, negated with ω

    Returns
    -------
    omega (e,), z (n,), direction (n, 3) or None, flipped : (n,) bool (vertices whose
    patch was negated), n_patches : int
    """
    E = mesh.E
    p_omega, p_amp, p_z = prev
    labels, P = wrinkled_patches(E, amp, threshold)
    if P == 0:
        return omega, z, direction, np.zeros(amp.size, bool), 0
    lab = nearest_patch(mesh.V, E, labels)
    ea = mesh.edge_areas
    w_e = ea * (0.5 * (p_amp[E].sum(1) + amp[E].sum(1)) + 1e-12)
    lab_e = lab[E[:, 0]]
    dot = np.bincount(lab_e + 1, w_e * omega * p_omega, P + 1)[1:]
    flip_p = dot < 0
    flip_v = np.zeros(amp.size, bool)
    flip_v[lab >= 0] = flip_p[lab[lab >= 0]]
    flip_e = np.zeros(E.shape[0], bool)
    flip_e[lab_e >= 0] = flip_p[lab_e[lab_e >= 0]]
    omega = np.where(flip_e, -omega, omega)
    z = np.where(flip_v, np.conj(z), z)
    if direction is not None:
        direction = np.where(flip_v[:, None], -direction, direction)
    w_v = mesh.vertex_areas * np.sqrt(p_amp * amp)
    prod = w_v * np.conj(z) * p_z
    ok = lab >= 0
    rot = np.zeros(P + 1, np.complex128)
    np.add.at(rot, labels[labels >= 0] + 1, prod[labels >= 0])
    rot = rot[1:]
    phase = np.where(np.abs(rot) > 0, rot / np.where(np.abs(rot) > 0, np.abs(rot), 1.0), 1.0)
    r_v = np.ones(amp.size, np.complex128)
    r_v[ok] = phase[lab[ok]]
    return omega, z * r_v, direction, flip_v, P
