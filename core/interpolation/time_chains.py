"""Exact per-vertex chains in time: the cheap part of the space-time preconditioner.

A vertex whose kinetic (time) coupling dwarfs its spatial coupling is solved as an
independent block-tridiagonal chain over the P free frames (batched block Thomas), used by
:class:`.preconditioners.SpaceTimePreconditioner` and as the positive-definiteness test of
:class:`.multilevel.AMGPreconditioner`.
"""
from __future__ import annotations

import numpy as np

__all__ = ["ChainPreconditioner", "inv2"]


def inv2(B):
    """Inverse of (k, 2, 2) float64 blocks, (k, 2, 2)."""
    a, b, c, d = B[:, 0, 0], B[:, 0, 1], B[:, 1, 0], B[:, 1, 1]
    det = a * d - b * c
    out = np.empty_like(B)
    out[:, 0, 0], out[:, 0, 1] = d / det, -b / det
    out[:, 1, 0], out[:, 1, 1] = -c / det, a / det
    return out


class ChainPreconditioner:
    """Exact solve of independent per-vertex chains in time (batched block Thomas).

    Each of k chains is block tridiagonal over P frames with 2×2 diagonal blocks
    B[p, j] and off-diagonal −c[p, j]·I between frames p−1 and p (the kinetic term of a
    vertex whose spatial coupling is negligible next to its time coupling).

    The 2×2 inverses act on complex numbers x0 + i·x1 as x ↦ A·x + B·x̄ (A, B complex), so
    a sweep step is a few whole-array complex operations (half the numpy calls of the
    component form; the sweeps are bound by per-call overhead).

    Parameters
    ----------
    diag2 : (P, k, 2, 2) float64
    coupling : (P, k) float64 (row 0 unused)
    """

    def __init__(self, diag2, coupling):
        P = diag2.shape[0]
        self.c = np.ascontiguousarray(coupling, dtype=np.float64)
        inv = np.empty_like(diag2)
        S = diag2[0]
        inv[0] = inv2(S)
        pd = bool(np.all(S[:, 0, 0] > 0)
                  and np.all(S[:, 0, 0] * S[:, 1, 1] - S[:, 0, 1] * S[:, 1, 0] > 0))
        for p in range(1, P):
            S = diag2[p] - (coupling[p] ** 2)[:, None, None] * inv[p - 1]
            pd = pd and bool(np.all(S[:, 0, 0] > 0)
                             and np.all(S[:, 0, 0] * S[:, 1, 1] - S[:, 0, 1] * S[:, 1, 0] > 0))
            inv[p] = inv2(S)
        m00, m01, m10, m11 = inv[..., 0, 0], inv[..., 0, 1], inv[..., 1, 0], inv[..., 1, 1]
        self.Ac = 0.5 * ((m00 + m11) + 1j * (m10 - m01))          # (P, k) complex
        self.Bc = 0.5 * ((m00 - m11) + 1j * (m10 + m01))
        self.positive_definite = pd

    def solve(self, r):
        """r : (P, k, 2) -> (P, k, 2)."""
        P = r.shape[0]
        rc = np.ascontiguousarray(r, dtype=np.float64).view(np.complex128)[..., 0]   # (P, k)
        A, B, c = self.Ac, self.Bc, self.c
        y = np.empty_like(rc)
        y[0] = A[0] * rc[0] + B[0] * rc[0].conj()
        for p in range(1, P):
            t = rc[p] + c[p] * y[p - 1]
            y[p] = A[p] * t + B[p] * t.conj()
        for p in range(P - 2, -1, -1):
            t = c[p + 1] * y[p + 1]
            y[p] += A[p] * t + B[p] * t.conj()
        return y.view(np.float64).reshape(r.shape)
