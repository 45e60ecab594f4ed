"""Complex Hermitian linear algebra shared by the stripe, line-field and deformation solves.

:func:`realify` turns an (n, n) complex Hermitian matrix into the (2n, 2n) real symmetric
one with the same quadratic form (x interleaved as Re, Im), :func:`solve_hermitian` solves
a positive definite Hermitian system through it (:func:`core.linalg.factorize`), and
:func:`smallest_per_component` gives the smallest generalised eigenvector on every coupled
component (B.7's eigen-solve, made deterministic and island-aware).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import ArpackNoConvergence, eigsh

from .errors import SolverError
from .linalg import factorize

__all__ = ["realify", "solve_hermitian", "normalise_phase", "smallest_eigenvector",
           "smallest_per_component", "SIGMA", "NO_PATTERN"]

SIGMA = -1e-6
"""Shift of the shift-invert eigen-solve (the reference's value, B.7)."""

NO_PATTERN = ("the wrinkle pattern could not be computed on this mesh: check it for "
              "overlapping or very thin faces, or try a longer wavelength")
"""Message of a failed eigen-solve, in the artist's words (no solver terms)."""

_PHASE_TOL = 1e-6
_TOL = 1e-12
"""ARPACK relative tolerance (eigenvectors then agree with tol=0 to ~1e-13, twice as fast)."""
_DENSE_MAX = 4000        # dense generalized eigh fallback up to this many unknowns
_NEGLIGIBLE = 1e-20      # a component whose energy scale is below this × the matrix's: no phase


def realify(A):
    """(n, n) complex CSR → (2n, 2n) real with the same quadratic form on x = (Re, Im)."""
    A = A.tocoo()
    r, c, v = A.row, A.col, A.data
    # complex entry a = p + iq acting on (x + iy): real part p x − q y, imag q x + p y
    rows = np.concatenate([2 * r, 2 * r, 2 * r + 1, 2 * r + 1])
    cols = np.concatenate([2 * c, 2 * c + 1, 2 * c, 2 * c + 1])
    vals = np.concatenate([v.real, -v.imag, v.imag, v.real])
    n = A.shape[0]
    return sp.coo_matrix((vals, (rows, cols)), shape=(2 * n, 2 * n)).tocsr()


def solve_hermitian(H, b):
    """(n,) complex128 x with H x = b, H (n, n) Hermitian positive definite (sparse)."""
    b = np.asarray(b, dtype=np.complex128)
    rhs = np.empty(2 * b.size)
    rhs[0::2], rhs[1::2] = b.real, b.imag
    y = factorize(realify(sp.csr_matrix(H)), spd=True).solve(rhs)
    return y[0::2] + 1j * y[1::2]


def normalise_phase(z, tol=_PHASE_TOL):
    """Rotate ``z`` by a global phase so its first significant entry is real positive.

    Parameters
    ----------
    z : (n,) complex128
    tol : float   an entry is significant if ``|z_v| > tol · max|z|``

    Returns
    -------
    (n,) complex128 ``z · e^{-i arg z_k}`` with k the lowest significant index
    (``z`` unchanged if it is all zero).
    """
    z = np.asarray(z, dtype=np.complex128)
    mag = np.abs(z)
    top = mag.max() if mag.size else 0.0
    if top == 0.0:
        return z.copy()
    k = int(np.argmax(mag > tol * top))
    out = z * (np.conj(z[k]) / mag[k])
    out[k] = mag[k]
    return out


def smallest_eigenvector(A, B, v0):
    """(N,) complex128: the smallest generalised eigenvector of Hermitian (A, B) (shift-invert
    ARPACK; dense for N <= 3 or when ARPACK stalls on a cluster and N <= 4000)."""
    n = A.shape[0]
    if n == 1:
        return np.ones(1, dtype=np.complex128)
    import scipy.linalg as sla
    try:
        if n <= 3:
            w, X = sla.eigh(A.toarray(), B.toarray())
            x = X[:, 0]
        else:
            try:
                w, X = eigsh(A, k=1, M=B, sigma=SIGMA, which="LM", v0=v0, tol=_TOL,
                             maxiter=max(1000, 10 * n))
            except ArpackNoConvergence:
                # a cluster of smallest eigenvalues (a patch of near-zero amplitude whose
                # phase is barely determined): the dense solve is exact and, at this size,
                # cheap; beyond it the failure is reported
                if n > _DENSE_MAX:
                    raise
                w, X = sla.eigh(A.toarray(), B.toarray(), subset_by_index=[0, 0])
            x = X[:, 0]
    except (ArpackNoConvergence, RuntimeError, np.linalg.LinAlgError, ValueError) as err:
        raise SolverError(NO_PATTERN) from err
    if not np.all(np.isfinite(x)):
        raise SolverError(NO_PATTERN)
    return x.astype(np.complex128)

def smallest_per_component(A, B, v0, anchor=None):
    """Smallest eigenvector of (A, B) on each coupled component, B-normalised per share.

    Parameters
    ----------
    A, B : (N, N) Hermitian CSR, B diagonal positive
    v0 : (N,) complex128   start vector (sliced per component: deterministic)
    anchor : int or None   the s coordinate of the fixed-region solve

    Returns
    -------
    y : (N,) complex128
    s : complex or None   y[anchor] before the anchor's component is divided by it
        (that component of y then holds y / s, so y[anchor] = 1); None without an
        anchor or when nothing couples to it (every free component is then solved
        with c = 0)

    Notes
    -----
    The eigenproblem decouples over the connected components of the graph of A's nonzero
    off-diagonal entries (mesh islands; vertices of zero amplitude in the amplitude-weighted
    matrix; free patches not touching the fixed values). A single smallest eigenvector then
    lives on one component only and leaves round-off phases elsewhere (the cause of the
    wavelength 0.116 vs 0.1 at the second of two antipodal sources, and of the band edit's
    "|s|·‖c‖_B = 1e-18"). Each component is solved on its own; a component's share of
    ‖y‖²_B is its share of the mass, and each component without an anchor gets the phase
    convention of :func:`normalise_phase`.
    """
    from scipy.sparse.csgraph import connected_components

    N = A.shape[0]
    C = A.tocoo()
    off = (C.row != C.col) & (C.data != 0)
    G = sp.coo_matrix((np.ones(int(off.sum())), (C.row[off], C.col[off])), shape=(N, N))
    ncomp, lab = connected_components(G.tocsr(), directed=False)
    bdiag = np.real(B.diagonal())
    y = np.zeros(N, dtype=np.complex128)
    order = np.argsort(lab, kind="stable")
    starts = np.r_[0, np.flatnonzero(np.diff(lab[order])) + 1, N]
    sizes = np.diff(starts)
    # singletons: eigenvector 1 (no Python work per vertex)
    one = order[starts[:-1][sizes == 1]]
    total = bdiag.sum()
    # a lone vertex without energy (zero row: amplitude 0 around it) has no phase: 0
    live = np.real(A.diagonal()[one]) > 0
    y[one] = np.where(live, 1.0 / np.sqrt(total), 0.0)
    s = None
    scale = np.abs(A.diagonal()).max() if N else 0.0
    for k in np.flatnonzero(sizes > 1):
        idx = np.sort(order[starts[k]:starts[k + 1]])
        Ac = A[idx][:, idx]
        Bc = B[idx][:, idx]
        if np.abs(Ac.diagonal()).max() <= _NEGLIGIBLE * scale and \
                (anchor is None or lab[idx[0]] != lab[anchor]):
            continue            # numerically no energy (amplitudes ~1e-16 after a blend): no phase
        yc = smallest_eigenvector(Ac, Bc, v0[idx])
        share = bdiag[idx].sum() / total
        yc = yc * np.sqrt(share / np.real(np.vdot(yc, Bc @ yc)))
        if anchor is not None and lab[idx[0]] == lab[anchor]:
            s = yc[np.searchsorted(idx, anchor)]
            if abs(s) > 0:
                yc = yc / s
        else:
            yc = normalise_phase(yc)
        y[idx] = yc
    return y, s                 # s None: the anchor is alone (nothing couples to it)
