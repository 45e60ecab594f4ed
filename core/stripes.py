"""Knöppel stripe patterns from an edge one-form (ALGORITHMS.md B.7, paper Eq. 5 / Eq. 28).

The reference solves a real ``2n`` generalised eigenproblem ``A x = λ B x``. We solve the
equivalent complex Hermitian ``n × n`` problem ``A z = λ B z``: the real form is the
realification of the complex one (``knoppel_matrix(..., real=True)`` returns it; tested),
so the eigenvectors agree up to a global phase, and every eigenvalue is simple instead of
doubled (the real form's (x, y) / (−y, x) pairs), which makes the Lanczos solve better
conditioned and twice as small.

Conventions
-----------
* Plain energy ``zᴴ A z = Σ_e w_e |z_a e^{iω_e} − z_b|²`` for edge ``e = (a, b)``, ``a < b``.
  Weights ``w_e`` are edge areas ``A_e = ½ Σ_{f∋e} A_f`` — **no cotangents**
  (**[paper≠ref]**: Eq. 5 calls them barycentric edge areas).
* Amplitude-weighted energy ``Σ_e w_e |r_b z_a e^{iω_e} − r_a z_b|²`` with ``r`` = amplitudes.
* Mass ``B = diag(A_v)``, barycentric vertex areas.
* Smallest eigenpair by ARPACK shift-invert around ``σ = −1e−6`` with a fixed start vector.

Determinism: the start vector is fixed (seeded), and the whole-mesh result is rotated by a
global phase so that ``z`` at the lowest-index vertex with ``|z| > 1e−6·max|z|`` is real
positive. The fixed-region variant has no free phase (the fixed values pin it), except for
``c = 0`` where the same convention is applied.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh, ArpackNoConvergence

from .errors import CWFError, SolverError

__all__ = ["StripeSolver", "knoppel_matrix", "stripes", "stripes_fixed",
           "normalise_phase", "smallest_per_component", "SIGMA"]

SIGMA = -1e-6
"""Shift of the shift-invert eigen-solve (the reference's value, B.7)."""

_NO_PATTERN = ("the wrinkle pattern could not be computed on this mesh: check it for "
               "overlapping or very thin faces, or try a longer wavelength")
"""Message of a failed eigen-solve (no solver terms: issue 12)."""

_PHASE_TOL = 1e-6
_TOL = 1e-12
_DENSE_MAX = 4000        # dense generalized eigh fallback up to this many unknowns
_AMP_FLOOR = 1e-10       # relative amplitude below which a weight counts as 0
_NEGLIGIBLE = 1e-20      # a component whose energy scale is below this × the matrix's: no phase
"""ARPACK relative tolerance (eigenvectors then agree with tol=0 to ~1e-13, twice as fast)."""


def _as_vector(x, n, name, dtype=np.float64):
    a = np.asarray(x)
    if a.shape != (n,):
        raise CWFError(f"{name}: expected shape ({n},), got {a.shape}")
    if dtype is np.float64 and np.iscomplexobj(a):
        raise CWFError(f"{name}: expected real values, got complex")
    a = a.astype(dtype)
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise CWFError(f"{name}: non-finite value at index {bad[0]}")
    return a


def _check_amp(amp, n):
    if amp is None:
        return None
    a = _as_vector(amp, n, "amp")
    bad = np.flatnonzero(a < 0)
    if bad.size:
        raise CWFError(f"amp: expected values >= 0, got {a[bad[0]]} at vertex {bad[0]}")
    return a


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


class StripeSolver:
    """Knöppel stripe solves on one mesh (B.7); geometry is precomputed once.

    Parameters
    ----------
    mesh : TriMesh

    Notes
    -----
    Each solve builds the ω-dependent matrix (one vectorised COO assembly) and runs
    one shift-invert Lanczos solve (a sparse LU of ``A − σB``).
    """

    def __init__(self, mesh):
        self.mesh = mesh
        self.n = mesh.n_vertices
        self.E = mesh.E
        self.w = mesh.edge_areas
        self.mass = sp.diags(mesh.vertex_areas.astype(np.complex128)).tocsr()
        rng = np.random.default_rng(12345)
        self._v0 = rng.standard_normal(self.n + 1) + 1j * rng.standard_normal(self.n + 1)

    # ----------------------------------------------------------------- matrix
    def matrix(self, omega, amp=None, real=False):
        """Knöppel matrix A of ω (optionally amplitude-weighted).

        Parameters
        ----------
        omega : (e,) float64   edge one-form, ω_e ≈ arg z_b − arg z_a for e = (a, b)
        amp : (n,) float64 or None   amplitude weights r (the ``…VertexMag`` version)
        real : bool   return the reference's real ``(2n, 2n)`` form (x_{2v} = Re z_v,
                      x_{2v+1} = Im z_v) instead of the complex Hermitian ``(n, n)`` one

        Returns
        -------
        A : (n, n) complex128 CSR Hermitian with ``zᴴAz = Σ_e w_e |r_b z_a e^{iω} − r_a z_b|²``
            (r ≡ 1 without ``amp``), or its ``(2n, 2n)`` float64 realification
            (``xᵀ A x`` is the same number).
        """
        n, E = self.n, self.E
        omega = _as_vector(omega, E.shape[0], "omega")
        amp = _check_amp(amp, n)
        a, b = E[:, 0], E[:, 1]
        w = self.w
        if amp is None:
            daa = dbb = w
            wab = w
        else:
            # amplitudes below 1e-10 of the largest are round-off of a blend (1e-16 where an
            # edit fades out): exact zeros, so such vertices decouple instead of forming
            # near-null "weak links" that stall the eigen-solve
            top = amp.max() if amp.size else 0.0
            amp = np.where(amp > _AMP_FLOOR * top, amp, 0.0)
            daa = amp[b] ** 2 * w
            dbb = amp[a] ** 2 * w
            wab = amp[a] * amp[b] * w
        rot = np.exp(1j * omega)
        # z^H A z = Σ daa|z_a|² + dbb|z_b|² − 2 Re(conj(z_b) wab e^{iω} z_a)
        rows = np.concatenate([a, b, b, a])
        cols = np.concatenate([a, b, a, b])
        vals = np.concatenate([daa, dbb, -wab * rot, -wab * np.conj(rot)]).astype(np.complex128)
        A = sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()
        if real:
            return _realify(A)
        return A

    # ----------------------------------------------------------------- solves
    def eigenvector(self, omega, amp=None):
        """Smallest generalised eigenvector x of (A, B), B-normalised, phase-normalised.

        Returns
        -------
        x : (n,) complex128 with ``xᴴ B x = 1``. On a mesh of several islands (or, with
            ``amp``, islands of nonzero amplitude) each island holds its own smallest
            eigenvector with its share ``xᴴB x`` = its area / total area and the phase
            convention of :func:`normalise_phase` (a single eigenvector would leave the
            other islands with round-off phases).
        """
        A = self.matrix(omega, amp)
        x, _ = smallest_per_component(A, self.mass, self._v0[:self.n])
        return x

    def solve(self, omega, amp=None):
        """Stripe pattern on the whole mesh (B.7).

        Parameters
        ----------
        omega : (e,) float64
        amp : (n,) float64 or None

        Returns
        -------
        z : (n,) complex128. Plain version (``amp=None``): the B-normalised eigenvector.
            Amplitude version: ``z_v = a_v e^{i arg x_v}`` with x the eigenvector of the
            amplitude-weighted matrix.
        """
        x = self.eigenvector(omega, amp)
        if amp is None:
            return x
        amp = np.asarray(amp, dtype=np.float64)
        return amp * _unit(x)

    def solve_fixed(self, omega, fixed_mask, z_fixed, amp=None, *, weight_by_amp=True,
                    raw=False):
        """Fixed-region stripe solve (paper Eq. 28 as coded, B.7 / A §3.6).

        Parameters
        ----------
        omega : (e,) float64
        fixed_mask : (n,) bool   clamped vertices
        z_fixed : (n,) complex128   values c on clamped vertices (entries elsewhere ignored);
            full values, amplitude included (A §3.6). ``c = 0`` (all zero) is allowed.
        amp : (n,) float64 or None   target amplitude of the free vertices, and (with
            ``weight_by_amp``) the weights r of the amplitude-weighted matrix
        weight_by_amp : bool   use the amplitude-weighted matrix (editing) or the plain one
            (design, B.9 step 5)
        raw : bool   return u = Pᵀv / s itself (free values not renormalised)

        Returns
        -------
        z : (n,) complex128; clamped vertices hold exactly ``z_fixed``; free vertices hold
            ``amp_v e^{i arg u_v}`` (or ``u_v`` if ``raw`` or ``amp`` is None).

        Raises
        ------
        SolverError if the extra coordinate s of the eigenvector is ≈ 0 in a component coupled
        to the fixed values (they cannot be matched by rescaling), CWFError on bad input.

        Notes
        -----
        Reduced variables ``y = [ũ (free), s]``; the full vector is ``Q y`` with Q mapping
        free entries to themselves and s to u⁰ (= c on clamped vertices, 0 elsewhere).
        Smallest eigenpair of ``(QᴴAQ, QᴴBQ)``; ``u = Q y / s``. With c = 0 the s column is
        dropped and ``u = Q y`` (phase-normalised).

        The reduced problem is solved per coupled component (see
        :func:`smallest_per_component`): the component holding s gives ``u = Q y / s``;
        free components that no nonzero fixed value reaches (other islands, patches behind
        vertices of zero amplitude) are solved as ``c = 0`` problems on their own. The single
        eigenvector of the whole reduced problem would instead land on the component with
        the smallest eigenvalue, e.g. on a zero-amplitude vertex (eigenvalue 0, s = 0).
        """
        n = self.n
        fixed = np.asarray(fixed_mask)
        if fixed.shape != (n,):
            raise CWFError(f"fixed_mask: expected shape ({n},), got {fixed.shape}")
        fixed = fixed.astype(bool)
        zf = _as_vector(z_fixed, n, "z_fixed", np.complex128)
        amp = _check_amp(amp, n)
        free = np.flatnonzero(~fixed)
        if free.size == 0:
            raise CWFError("fixed_mask: every vertex is fixed, nothing to solve")
        c = np.where(fixed, zf, 0)
        has_c = bool(np.any(c != 0))
        A = self.matrix(omega, amp if weight_by_amp else None)
        nf = free.size
        cols = [sp.coo_matrix((np.ones(nf, dtype=np.complex128), (free, np.arange(nf))),
                              shape=(n, nf))]
        if has_c:
            idx = np.flatnonzero(c)
            cols.append(sp.coo_matrix((c[idx], (idx, np.zeros(idx.size, dtype=np.int64))),
                                      shape=(n, 1)))
        Q = sp.hstack(cols).tocsr()
        QH = Q.conj().T.tocsr()
        Ar = (QH @ A @ Q).tocsr()
        Br = (QH @ self.mass @ Q).tocsr()
        v0 = np.r_[self._v0[free], self._v0[n:]][:Q.shape[1]]
        y, s = smallest_per_component(Ar, Br, v0, nf if has_c else None)
        u = Q[:, :nf] @ y[:nf]
        if s is not None:
            cnorm = np.sqrt(np.real(np.vdot(c, self.mass @ c)))
            if abs(s) * cnorm < 1e-8:
                # The smallest eigenvector ignores the fixed values: it sits on free vertices
                # of (near-)zero amplitude, whose energy is ~0 against the mass B (a fading
                # blend leaves amplitudes of 1e-9 and below). Then the fixed values are
                # extended by the Dirichlet minimiser of zᴴAz instead, with a tiny mass shift
                # for the null rows (**[ours≠ref]**: the reference fails here).
                ud = _dirichlet(A, self.mass, free, fixed, c)
                u[free] = np.where(np.abs(ud) > 0, ud, u[free])
        u[fixed] = c[fixed]
        if raw or amp is None:
            return u
        z = u.copy()
        z[free] = amp[free] * _unit(u[free])
        return z


def _dirichlet(A, M, free, fixed, c):
    """(len(free),) complex: argmin zᴴAz over the free entries with z = c on ``fixed``,
    i.e. (A_ff + εM_ff) u = −A_fc c_fixed, ε = 1e-12 · max diag(A) / max diag(M)."""
    from .linalg import factorize
    A = A.tocsr()
    Aff = A[free][:, free]
    rhs = -(A[free][:, np.flatnonzero(fixed)] @ c[fixed])
    Md = np.real(M.diagonal())
    eps = 1e-12 * np.abs(A.diagonal()).max() / Md.max()
    H = (Aff + sp.diags((eps * Md[free]).astype(np.complex128))).tocsr()
    b = np.empty(2 * free.size)
    b[0::2], b[1::2] = rhs.real, rhs.imag
    y = factorize(_realify(H), spd=True).solve(b)
    return y[0::2] + 1j * y[1::2]


def _smallest(A, B, v0):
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
        raise SolverError(_NO_PATTERN) from err
    if not np.all(np.isfinite(x)):
        raise SolverError(_NO_PATTERN)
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
        yc = _smallest(Ac, Bc, v0[idx])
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


def _unit(x):
    """e^{i arg x}, with arg 0 = 0 (so 0 ↦ 1, as std::arg does)."""
    return np.exp(1j * np.angle(x))


def _realify(A):
    """(n, n) complex CSR → (2n, 2n) real with the same quadratic form on x = (Re, Im)."""
    A = A.tocoo()
    r, c, v = A.row, A.col, A.data
    # complex entry a = p + iq acting on (x + iy): real part p x − q y, imag q x + p y
    rows = np.concatenate([2 * r, 2 * r, 2 * r + 1, 2 * r + 1])
    cols = np.concatenate([2 * c, 2 * c + 1, 2 * c, 2 * c + 1])
    vals = np.concatenate([v.real, -v.imag, v.imag, v.real])
    n = A.shape[0]
    return sp.coo_matrix((vals, (rows, cols)), shape=(2 * n, 2 * n)).tocsr()


def knoppel_matrix(mesh, omega, amp=None, real=False):
    """One-off form of :meth:`StripeSolver.matrix`."""
    return StripeSolver(mesh).matrix(omega, amp, real=real)


def stripes(mesh, omega, amp=None):
    """One-off form of :meth:`StripeSolver.solve`: (n,) complex128 stripe pattern."""
    return StripeSolver(mesh).solve(omega, amp)


def stripes_fixed(mesh, omega, fixed_mask, z_fixed, amp=None, *, weight_by_amp=True,
                  raw=False):
    """One-off form of :meth:`StripeSolver.solve_fixed`."""
    return StripeSolver(mesh).solve_fixed(omega, fixed_mask, z_fixed, amp,
                                          weight_by_amp=weight_by_amp, raw=raw)
