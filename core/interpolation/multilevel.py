"""Algebraic multigrid preconditioner of the space-time Hessian (optional pyamg).

:class:`AMGPreconditioner` is smoothed aggregation (pyamg) on the whole real 2·q·P space-time
Hessian of :class:`core.interpolation.hessian.HessianStructure` — coarsening in space and
time at once — applied as one symmetric V-cycle (symmetric Gauss–Seidel before and after
the coarse correction, the same Galerkin operators down and up), so the preconditioner is
symmetric positive definite whenever the matrix it was built from is, and PCG stays valid.
Its CG count per Newton system does not grow with spatial refinement the way the local
:class:`.preconditioners.SpaceTimePreconditioner`'s does (docs/solver_notes.md,
"Multigrid"), but a V-cycle costs far more than the time chains: it is an option
(``NewtonOptions.preconditioner = 'amg'``), not the default.

pyamg is optional: :func:`amg_available` is False without it and :func:`.newton.newton_pcg`
then uses the space-time preconditioner, the class's ``fallback`` in
:data:`.preconditioner_choice.PRECONDITIONERS` (``NewtonResult.preconditioner`` says which
ran).
"""
from __future__ import annotations

import importlib

import numpy as np
import scipy.sparse.linalg as spla

from ..errors import SolverError
from .time_chains import ChainPreconditioner

__all__ = ["amg_available", "AMGPreconditioner"]

_PYAMG = []          # [module or None], imported once


def _pyamg():
    if not _PYAMG:
        try:
            _PYAMG.append(importlib.import_module("pyamg"))
        except ImportError:
            _PYAMG.append(None)
    return _PYAMG[0]


def amg_available():
    """True when pyamg can be imported (the ``'amg'`` preconditioner is usable)."""
    return _pyamg() is not None


class AMGPreconditioner:
    """Smoothed-aggregation AMG of the space-time Hessian, rebuilt by :meth:`update`.

    Parameters
    ----------
    hs : HessianStructure over all vertices (q = n), P free frames
    theta : float >= 0   strength-of-connection threshold (pyamg 'symmetric'; 0 keeps every
        coupling, so aggregates follow the time chains and the Knöppel edges alike)
    max_coarse : int     coarsest level size (factorised by SuperLU, not by pyamg's default
        dense pseudo-inverse: docs/solver_notes.md, "Multigrid")

    The near-null space given to the aggregation is the pair of constant fields (1, 0) and
    (0, 1) per vertex and frame (real and imaginary parts of z̃): the Knöppel term's
    near-kernel is z̃ parallel along ω, which the smoothed prolongator recovers locally; the
    current field's directions (z̃/|z̃|, i·z̃/|z̃|) gave the same CG counts
    (docs/solver_notes.md).
    """
    name = "amg"                # its key in preconditioner_choice.PRECONDITIONERS
    fallback = "spacetime"      # used when pyamg is missing

    @classmethod
    def available(cls):
        """True when pyamg can be imported (:func:`amg_available`)."""
        return amg_available()

    @classmethod
    def for_newton(cls, obj, hs, active, Z, options):
        """:func:`.newton.newton_pcg`'s preconditioner: the hierarchy over every vertex of
        ``hs`` (``obj``, ``active``, ``Z`` and ``options`` are not used)."""
        return cls(hs)

    def exact_chains(self, exact_block):
        """False: the exact phase keeps the hierarchy (``exact_block`` is not used)."""
        return False

    def __init__(self, hs, *, theta=0.0, max_coarse=500):
        if _pyamg() is None:
            raise SolverError("multilevel: the 'amg' preconditioner needs pyamg (not installed)")
        if hs.q != hs.obj.mesh.n_vertices:
            raise SolverError("internal: AMGPreconditioner needs all vertices variable")
        self.hs, self.theta, self.max_coarse = hs, float(theta), int(max_coarse)
        self.P, self.n = hs.P, hs.q
        self.block_vertices = hs.q               # every vertex is in the hierarchy
        self.coupling = hs.coupling()
        N = hs.N
        self._null = np.zeros((N, 2))
        self._null[0::2, 0] = 1.0
        self._null[1::2, 1] = 1.0
        self._cycle = None
        self.levels = 0
        self.operator_complexity = 0.0

    def update(self, Z, project=True, shift=0.0):
        """Rebuild at Z from the projected Hessian, or from the exact one + shift·I.

        The exact variant is used only when its time chains (the 2×2 diagonal blocks with the
        kinetic coupling, the test of the space-time preconditioner) are positive definite;
        returns False otherwise (then call again with ``project=True``, always SPD).

        Parameters
        ----------
        Z : (K, n) complex   the current iterate (keyframe rows included)
        project : bool       SPD-projected unit term (A §2.6) or the exact one
        shift : float        reg added to the diagonal (the exact phase's reg·I)
        """
        self._cycle = None                       # free the old hierarchy first (peak memory)
        if not project:
            d2 = self.hs.diagonal_blocks(Z, False)
            d2[..., 0, 0] += shift
            d2[..., 1, 1] += shift
            if not ChainPreconditioner(d2, self.coupling).positive_definite:
                return False
        H = self.hs.matrix(Z, project, shift=shift)
        pyamg = _pyamg()
        sweep = ("gauss_seidel", {"sweep": "symmetric"})
        ml = pyamg.smoothed_aggregation_solver(
            H, B=self._null, symmetry="symmetric", strength=("symmetric", {"theta": self.theta}),
            smooth=("jacobi", {"omega": 4.0 / 3.0}), presmoother=sweep, postsmoother=sweep,
            max_coarse=self.max_coarse, coarse_solver="splu", keep=False)
        self.levels = len(ml.levels)
        self.operator_complexity = float(ml.operator_complexity())
        self._cycle = ml.aspreconditioner(cycle="V")
        return True

    def solve(self, r):
        """Apply one symmetric V-cycle (≈ H⁻¹ r) to a time-major vector r (N,) -> (N,)."""
        if self._cycle is None:
            raise SolverError("internal: AMGPreconditioner.solve before update")
        return self._cycle @ np.asarray(r, dtype=np.float64)

    def aslinearoperator(self):
        """This preconditioner as the ``M`` of :func:`core.linalg.pcg` (M @ r = M⁻¹ r)."""
        N = 2 * self.P * self.n
        return spla.LinearOperator((N, N), matvec=self.solve, dtype=np.float64)
