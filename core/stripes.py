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
from .errors import CWFError
from .hermitian import (SIGMA, normalise_phase, realify, smallest_per_component,  # noqa: F401
                        solve_hermitian)

__all__ = ["StripeSolver", "knoppel_matrix", "stripes", "stripes_fixed",
           "normalise_phase", "smallest_per_component", "SIGMA"]   # the last three: core.hermitian

_AMP_FLOOR = 1e-10       # relative amplitude below which a weight counts as 0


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
            return realify(A)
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
    A = A.tocsr()
    Aff = A[free][:, free]
    rhs = -(A[free][:, np.flatnonzero(fixed)] @ c[fixed])
    Md = np.real(M.diagonal())
    eps = 1e-12 * np.abs(A.diagonal()).max() / Md.max()
    return solve_hermitian(Aff + sp.diags((eps * Md[free]).astype(np.complex128)), rhs)


def _unit(x):
    """e^{i arg x}, with arg 0 = 0 (so 0 ↦ 1, as std::arg does)."""
    return np.exp(1j * np.angle(x))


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
