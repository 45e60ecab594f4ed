"""Globalised Newton solvers for the space-time objective (ALGORITHMS.md A §2.8).

Two solvers share the objective and the Hessian structure of :mod:`core.objective`:

* :func:`newton_reference` — the reference's schedule literally (projected Hessian with
  regularisation loop, Armijo halving, switch to the exact Hessian on stagnation), one
  sparse direct factorisation (SuperLU) per iteration. Slow on big problems; used as the
  baseline and for small systems.
* :func:`newton_pcg` — the fast solver: the same schedule, each Newton system solved by
  preconditioned CG with an incomplete block-tridiagonal (in time) factorisation
  (:class:`SpaceTimePreconditioner`), linear in frames × vertices.

A trust-region Newton with Steihaug CG was also measured (git history, da478fd): 75
iterations to the same minimum with a fresh metric each iteration, but a different local
minimum (503.8) with a metric refreshed every 5 iterations, so it was dropped.

Both work on a full (K, n) complex array Z (keyframe rows fixed) and return a
:class:`NewtonResult`.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .errors import Cancelled, SolverError
from .linalg import (BlockTridiagonalPreconditioner, ChainPreconditioner, Factor, _dot, _norm,
                     pcg)

__all__ = ["NewtonResult", "newton_reference", "newton_pcg"]


@dataclass
class NewtonResult:
    """Z (K, n) complex solution; energy; grad_norm; iterations; reason (why it stopped);
    history: one dict per iteration (energy, grad_norm, step, alpha, projected; newton_pcg
    adds cg — all CG iterations of the iteration, shift retries included —, shifts — the
    number of reg increases after negative curvature — and reg, the shift used);
    block_vertices: newton_pcg's vertices in the projected phase's block factorisation
    (after the memory budget; −1 for newton_reference)."""
    Z: np.ndarray
    energy: float
    grad_norm: float
    iterations: int
    reason: str
    seconds: float = 0.0
    history: list = field(default_factory=list)
    linear_iterations: int = 0
    block_vertices: int = -1


def _line_search(obj, hs, Z, f, gdx, dx, c1=0.2, min_alpha=1e-12, max_alpha=1.0,
                 expand_tol=1e-8):
    """Armijo backtracking by halving from α = 1 (A §2.8 step 3). Returns (α, Z_new, f_new).

    With ``max_alpha`` > 1 an accepted full step that decreased E by more than
    ``expand_tol``·|E| is doubled while E keeps decreasing (and Armijo holds), up to
    ``max_alpha`` (never near round-off, where a noisy decrease would move off the minimum)."""
    alpha = 1.0
    while True:
        Zn = hs.add_step(Z, dx, alpha)
        fn = obj.energy(Zn)
        if fn <= f + c1 * alpha * gdx or alpha < min_alpha:
            break
        alpha *= 0.5
    if alpha < 1.0 or f - fn <= expand_tol * abs(f):
        return alpha, Zn, fn
    while alpha < max_alpha:
        a2 = 2.0 * alpha
        Z2 = hs.add_step(Z, dx, a2)
        f2 = obj.energy(Z2)
        if not (f2 < fn and f2 <= f + c1 * a2 * gdx):
            break
        alpha, Zn, fn = a2, Z2, f2
    return alpha, Zn, fn


def _check_cancel(should_cancel):
    if should_cancel is not None and should_cancel():
        raise Cancelled("interpolation cancelled")


class _Progress:
    """Monotone completion estimate from the gradient decrease (log scale) towards 1e−5."""

    def __init__(self, progress, g0):
        self.progress, self.g0, self.frac = progress, max(g0, 1e-300), 0.0

    def __call__(self, it, f, gn):
        if self.progress is None:
            return
        target = np.log(self.g0 / 1e-5)
        est = np.log(self.g0 / max(gn, 1e-300)) / target if target > 0 else 1.0
        self.frac = max(self.frac, min(0.99, float(est)))
        self.progress(self.frac, f"Newton iteration {it}: E = {f:.6f}, |grad| = {gn:.3e}")


def newton_reference(obj, Z0, hs=None, *, max_iter=1000, grad_tol=1e-6, x_tol=1e-16,
                     f_tol=1e-16, progress=None, should_cancel=None):
    """The reference's globalised Newton (A §2.8), one SuperLU factorisation per iteration.

    Parameters
    ----------
    obj : SpaceTimeObjective
    Z0 : (K, n) complex   initial guess (keyframe rows = keyframes)
    hs : HessianStructure or None (all vertices variable)
    max_iter, grad_tol, x_tol, f_tol : the CLI settings (-n 1000 -g 1e-6 -x 0 -f 0)
    progress(fraction, message), should_cancel() : job callbacks (per iteration)
    """
    t0 = time.perf_counter()
    hs = obj.hessian_structure() if hs is None else hs
    Z = Z0.copy()
    f = obj.energy(Z)
    g = hs.to_vector(obj.gradient(Z))
    projected, reg, perturb = True, 1e-8, False
    N = hs.N
    eye = sp.identity(N, format="csr")
    hist = []
    report = _Progress(progress, float(_norm(g)))
    reason = "max_iter"
    it = 0
    for it in range(1, max_iter + 1):
        _check_cancel(should_cancel)
        H = hs.matrix(Z, projected, shift=reg if (perturb and projected) else 0.0)
        fac = Factor(H)
        while not fac.positive_definite:
            _check_cancel(should_cancel)
            if projected:
                perturb = True
            fac = Factor(hs.matrix(Z, projected) + reg * eye)
            reg = max(2 * reg, 1e-16)
            if reg > 1e4:
                reg, projected = 1e-6, True
                fac = Factor(hs.matrix(Z, True))
        dx = -fac.solve(g)
        gdx = _dot(g, dx)
        alpha, Zn, fn = _line_search(obj, hs, Z, f, gdx, dx)
        reg = max(reg / 2, 1e-16) if not projected else 1e-8
        gn_vec = hs.to_vector(obj.gradient(Zn))
        gn = float(_norm(gn_vec))
        ndx = float(_norm(dx))
        hist.append({"energy": fn, "grad_norm": gn, "step": ndx, "alpha": alpha,
                     "projected": projected})
        if (f - fn) < 1e-5 * abs(f) or ndx < 1e-5 or gn < 1e-4:
            projected = False
        f_old = f
        Z, f, g = Zn, fn, gn_vec
        report(it, f, gn)
        if alpha < 1e-8:
            reason = "step too small"
            break
        if gn < grad_tol:
            reason = "gradient tolerance"
            break
        if alpha * ndx < x_tol:
            reason = "x tolerance"
            break
        if f_old - fn < f_tol:
            reason = "f tolerance"
            break
    return NewtonResult(Z, f, float(_norm(g)), it, reason,
                        time.perf_counter() - t0, hist)


def newton_pcg(obj, Z0, hs=None, *, active=None, max_iter=1000, grad_tol=1e-6, rel_tol=1e-13,
               max_cg=500, eta=0.1, refresh=10, switch_tol=1e-3, reg_growth=8.0,
               exact_prec=True, exact_refresh=None, reg_shrink=2.0, expand=16.0,
               expand_exact=16.0, stall_tol=1e-10, exact_block=None, block_budget=512e6, progress=None,
               should_cancel=None):
    """The reference's Newton schedule (A §2.8) with PCG linear solves (the fast solver).

    Schedule: SPD-projected Hessian with Armijo halving (and step expansion, below) until
    the progress stalls
    ((f − f_new)/f < ``switch_tol``, ‖Δx‖ < 1e−5 or ‖g‖ < 1e−4), then the exact Hessian
    plus reg·I, reg multiplied by ``reg_growth`` while CG meets negative curvature and
    divided by ``reg_shrink`` after each accepted exact step (the reference's loop with
    growth 2 / shrink 2, CG's curvature test in place of a failed Cholesky). Following
    this path matters: the objective is not convex. Measured on the bunny: switching at
    1e−5 (the reference's value) takes 131 iterations (106 projected, as the reference),
    at 1e−3 (default) 60 (22 projected), at 1e−2 63; all end in the reference's minimum
    (frame 10 within 2e−8). Switching at once, a trust region with a lagged metric, time
    continuation from coarse guide solves, or a normalised initial guess end in other
    minima (503.8, 500.7, 506.58); on the Loop-subdivided bunny 1e−2 already does.

    Each system is solved by PCG, warm-started from the previous step, to
    ‖r‖ ≤ min(η, √‖g‖)·‖g‖, preconditioned by :class:`SpaceTimePreconditioner`: in the
    projected phase built from the projected Hessian every ``refresh`` iterations (a stale
    preconditioner only costs CG steps); in the exact phase (``exact_prec``) rebuilt every
    ``exact_refresh`` iterations from the shifted exact Hessian when that is positive
    definite (its pivots are checked), else from the projected one — on the bunny this
    halves the CG count (392 → ~450 CG with refresh 3 instead of 1, but 20 % less time on
    the bunny and its Loop refinement).

    Which preconditioner: the projected phase uses the block factorisation on ``active``
    (time chains elsewhere) unless its factors would exceed ``block_budget`` bytes (then
    time chains everywhere: interpolating the Loop ×2 bunny without a region took 3.1 GB
    with the block, still at Newton iteration 55 after 6 min; with chains 0.91 GB and 93 s
    in all). In the exact phase, when the time
    coupling dominates (median Knöppel / kinetic diagonal ≤ 4 over the block vertices: 0.6
    on the bunny edit with 51 frames at every Loop level; 16 with 11 frames; the ratio
    grows with R_kn·dt²), the preconditioner is
    per-vertex time chains of the shifted exact Hessian rebuilt every iteration: ≈ 1.5×
    the CG iterations at a fraction of the cost (bunny 3.0 → 1.9 s, Loop ×1 18 → 12 s,
    ×2 190 → 120 s, same minima); otherwise the block one, rebuilt every 3 iterations
    (the flat space-dominated test problems need 2–4 CG per step with it, 15–40 without;
    crossover measured between ratio 2.5 — Loop ×1 with R_kn × 4: chains 10.4 s, block
    11.8 s — and 10 — Loop ×2 with R_kn × 16: chains 93 s, block 72 s).
    Chains in the projected phase too end the bunny in another minimum (504.26; Loop ×2:
    104 s instead of 116 s, also another minimum, 133.40).

    Step expansion (``expand`` in the projected phase, ``expand_exact`` in the exact one):
    an accepted full step that decreased E by more than 1e−8·|E| is doubled while E keeps
    decreasing, up to that factor (1 = the reference's line search). The projected
    Hessian overestimates the curvature where the true one is indefinite, and the shifted
    exact steps creep on the refined meshes (Loop ×2: 131 exact iterations, 96 of them
    full steps), so longer steps are often accepted. Measured (Newton / CG iterations,
    energy; factors 1/1 → 4/4 → 16/16, the default): bunny 64 / 450 → 56 / 413 → 54 / 408
    (506.44045646 all), Loop ×1 84 / 641 → 68 / 562 → 68 / 562 (275.0851957 all), Loop ×2
    177 / 1480 → 132 / 1383 → 129 / 1239 (134.6092059 all); only one phase expanded gains
    little (bunny 60, ×1 83–84 Newton).

    Measured and not adopted (defaults are the best found): reg·I scaled with the Hessian
    (its diagonal shrinks ∝ vertex area, 4× per Loop level) — ×¼ gives ×1 100 Newton, ×4
    92; raising reg after a backtracked step — ×1 107; using the CG iterate at negative
    curvature instead of a shifted retry — ×1 ends in another minimum (275.0922); looser
    CG forcing in the exact phase (η = 0.3) — bunny −17 % CG but ×1 90 Newton / 623 CG;
    projected preconditioner refresh 5 — bunny 67 / 493; rel_tol 1e−10 — saves the last
    round-off iteration on the bunny but stops the small flat problems before ‖∇E‖ < 1e−8;
    vertex-graph or COLAMD orderings of the frame blocks, a banded-Cholesky chain solve,
    and single-threaded BLAS — no faster per CG iteration. Also measured (bunny / ×1
    Newton iterations unless stated): the unit blocks' negative eigenvalues clamped at
    −θ·4α with θ adapted instead of a uniform shift — 65 / 80; a polar path in the line
    search (|z| and arg z move separately) — 54 / 74–75, and another minimum (503.8) when
    used down to |z| = 0.3; per-vertex clipping of |Δz| at 1 or 0.5 — 57–58 / 74;
    dividing reg by an accepted expansion factor — 52 / 71;
    reg_shrink 4 — 52 / 67 with 665 CG; switch_tol 1e−4 — ×2 146 / 1081 CG in 193 s against
    124 / 1098 in 187 s; float32 frame factors — −10 % per CG on ×1, ×2 142 / 1336;
    a twisted ("both ends") block factorisation with its halves in two threads — SuperLU's
    solve holds the GIL (×2: 109 → 104 ms per application), a row-split threaded mat-vec
    saves 7 ms per CG but grows the peak memory to 4.7 GB (per-thread malloc arenas).

    Why the refined meshes need more Newton iterations: A §2.6 weighs the Knöppel term by
    edge areas (β_e = R_kn·A_e·dt), so on a Loop-refined mesh it shrinks ≈ 4× per level
    against the unit term (initial guess: bunny 924 / 262, ×1 599 / 268, ×2 255 / 248
    Knöppel / unit) and the refined problem is a different, less spatially coupled one.
    With R_kn × 4^L (the bunny's balance) the same solver takes 55 → 39 → 31 Newton
    iterations (bench/interpolate.py, "diagnostic" cases).

    Parameters
    ----------
    obj : SpaceTimeObjective
    Z0 : (K, n) complex   initial guess
    hs : HessianStructure over all vertices (built if None)
    active : vertices given the block factorisation in the preconditioner (None = all);
             the others get per-vertex time chains. Only the preconditioner changes:
             every vertex stays a variable of the full objective.
    grad_tol : stop when ‖∇E‖ < grad_tol
    rel_tol : stop when a full exact step decreases E by less than rel_tol·|E| (the
              round-off floor: ‖∇E‖ ends near 4e−6 on the bunny, 2.5e−5 with the
              reference's arccos angle in ω(t))
    stall_tol : also stop when a full exact step decreases E by at most stall_tol·|E| and
              leaves ‖∇E‖ above half its value (no Newton contraction: round-off floor;
              saves the last 2 iterations, ≈ 70 CG, on Loop ×2)
    eta, refresh, switch_tol, reg_growth, reg_shrink, max_cg : see above
    expand, expand_exact : largest step-length factor of the line search in the projected
              and exact phases (1 = Armijo halving from α = 1 only, the reference's)
    exact_prec, exact_refresh : build the exact-phase preconditioner from the shifted exact
              Hessian (when PD), every ``exact_refresh`` iterations (None: 1 with time
              chains, 3 with the block factorisation)
    exact_block : exact-phase preconditioner: None = chains when time-dominated (above),
              True = the projected phase's block/chain split, False = chains
    block_budget : bytes allowed for the projected phase's block factors (estimated from
              the first frame's fill × frames × 12 bytes)
    progress(fraction, message), should_cancel() : job callbacks, per iteration (cancel
              also inside CG); cancelling raises :class:`core.errors.Cancelled`

    Returns NewtonResult (``linear_iterations`` = total CG iterations).
    """
    t0 = time.perf_counter()
    hs = obj.hessian_structure() if hs is None else hs
    prec = SpaceTimePreconditioner(obj, hs, active, Z=Z0, max_block_bytes=block_budget)
    block_vertices = int(prec.A.size)
    switched = False
    Z = Z0.copy()
    f = obj.energy(Z)
    g = hs.to_vector(obj.gradient(Z))
    gn = float(_norm(g))
    hist, total_cg = [], 0
    report = _Progress(progress, gn)
    reason, it = "max_iter", 0
    projected, since, reg = True, refresh, 1e-8
    exact_built = False
    dx_prev = None
    for it in range(1, max_iter + 1):
        _check_cancel(should_cancel)
        if gn < grad_tol:
            reason, it = "gradient tolerance", it - 1
            break
        He = Hp = res = None                       # free last iteration's matrices first
        if not projected and not switched:
            switched = True
            chains = exact_block is False or (exact_block is None and prec.time_dominated())
            if chains and prec.A.size:
                # exact phase: per-vertex time chains only (cheap to rebuild every iteration)
                prec = None
                prec = SpaceTimePreconditioner(obj, hs, np.zeros(hs.q, dtype=bool))
                exact_built = False
            if exact_refresh is None:
                exact_refresh = 1 if chains else 3
        if not projected and exact_prec:
            if since >= exact_refresh or not exact_built:
                # exact + shift when PD, else projected
                exact_built = prec.update(Z, False, reg)
                if not exact_built:
                    prec.update(Z)
                since = 0
        elif since >= refresh:
            prec.update(Z)
            since = 0
        since += 1
        rtol = min(eta, max(1e-12, np.sqrt(gn)))
        used_exact = False
        shifts, cg_it = 0, 0
        reg_used = reg
        while not projected:
            # exact Hessian + reg·I, reg grown while CG meets negative curvature (A §2.8);
            # assembled once per iteration, retries shift its diagonal in place
            if He is None:
                He, shifted = hs.matrix(Z, False, shift=reg), reg
            else:
                He, shifted = hs.shift_diagonal(He, reg - shifted), reg
            res = pcg(He.dot, -g, prec.solve, rtol=rtol, maxiter=max_cg,
                      x0=dx_prev, should_cancel=should_cancel)
            total_cg += res.iterations
            cg_it += res.iterations
            if not res.negative_curvature:
                used_exact = True
                reg_used = reg
                break
            shifts += 1
            reg = max(reg_growth * reg, 1e-16)
            if reg > 1e4:
                reg, projected = 1e-6, True
        if not used_exact:
            Hp = hs.matrix(Z, True)
            res = pcg(Hp.dot, -g, prec.solve, rtol=rtol, maxiter=max_cg,
                      x0=dx_prev, should_cancel=should_cancel)
            total_cg += res.iterations
            cg_it += res.iterations
            if res.x is None:
                raise SolverError("newton: projected Hessian is not positive definite")
        reg = max(reg / reg_shrink, 1e-16) if used_exact else 1e-8
        dx = res.x
        gdx = _dot(g, dx)
        if not gdx < 0:
            dx, gdx = -g, -_dot(g, g)                    # safeguard: steepest descent
        dx_prev = dx
        alpha, Zn, fn = _line_search(obj, hs, Z, f, gdx, dx,
                                     max_alpha=expand_exact if used_exact else expand)
        gvec = hs.to_vector(obj.gradient(Zn))
        gn_new = float(_norm(gvec))
        ndx = float(_norm(dx))
        hist.append({"energy": fn, "grad_norm": gn_new, "step": ndx, "alpha": alpha,
                     "projected": not used_exact, "cg": cg_it,
                     "shifts": shifts, "reg": reg_used if used_exact else 0.0})
        decrease = f - fn
        if decrease < switch_tol * abs(f) or ndx < 1e-5 or gn_new < 1e-4:
            projected = False
        # a full exact Newton step that neither contracts ‖∇E‖ nor decreases E beyond
        # round-off: the gradient is at its round-off floor (weights up to 1e10)
        stalled = (used_exact and alpha >= 1.0 and gn_new > 0.5 * gn
                   and decrease <= stall_tol * abs(f))
        Z, f, g, gn = Zn, fn, gvec, gn_new
        report(it, f, gn)
        if gn < grad_tol:
            reason = "gradient tolerance"
            break
        if stalled:
            reason = "gradient stagnation at round-off"
            break
        if used_exact and alpha >= 1.0 and decrease < rel_tol * abs(f):
            reason = "energy stagnation at round-off"
            break
        if alpha < 1e-8:
            reason = "step too small"
            break
    return NewtonResult(Z, f, gn, it, reason, time.perf_counter() - t0, hist, total_cg,
                        block_vertices)


class SpaceTimePreconditioner:
    """SPD preconditioner of the (full) space-time Hessian, rebuilt by :meth:`update`.

    Vertices in ``active`` get the incomplete block-tridiagonal factorisation
    (:class:`BlockTridiagonalPreconditioner`, spatial coupling kept); the others — the
    vertices whose kinetic weight dwarfs their spatial coupling (w_v up to 1e10 in the
    reference's edits) — get exact per-vertex time chains (:class:`ChainPreconditioner`),
    which cost almost nothing. The coupling between the two sets is left to CG.
    Both parts use the SPD-projected unit term (or the shifted exact one, see update).

    With ``Z`` and ``max_block_bytes`` the block part is estimated first (fill-reducing
    ordering and one frame's factorisation, kept for :meth:`update`) and dropped in favour
    of chains everywhere when P × fill × 12 bytes would exceed the budget.
    """

    def __init__(self, obj, hs, active=None, *, Z=None, max_block_bytes=None):
        n = obj.mesh.n_vertices
        if hs.q != n:
            raise SolverError("internal: SpaceTimePreconditioner needs all vertices variable")
        if active is None:
            act = np.ones(n, dtype=bool)
        elif np.asarray(active).dtype == bool:
            act = np.asarray(active).copy()
        else:
            act = np.zeros(n, dtype=bool)
            act[np.asarray(active, dtype=np.int64)] = True
        A = np.flatnonzero(act)
        hsA = None
        if A.size:
            hsA = hs if A.size == n else obj.hessian_structure(A)
            if max_block_bytes is not None and Z is not None and hs.P > 0:
                # the factors of every frame cost ≈ P × fill(frame 0) × 12 bytes
                hsA.frame_pattern(hsA.matrix(Z, True))    # ordering, cached for update()
                if hsA.frame_fill * hs.P * 12 > max_block_bytes:
                    A, hsA = A[:0], None
        act = np.zeros(n, dtype=bool)
        act[A] = True
        self.A = A
        self.B = np.flatnonzero(~act)
        self.hs = hs
        self.hsA = hsA
        self.coupling = hs.coupling()
        self.P, self.n = hs.P, n
        # flat indices of the A and B unknowns (time-major, (frame, vertex, re/im))
        base = (np.arange(hs.P)[:, None] * n)
        self._ia = (2 * (base + self.A)[..., None] + np.arange(2)).ravel()
        self._ib = (2 * (base + self.B)[..., None] + np.arange(2)).ravel()

    def time_dominated(self, ratio=4.0):
        """True when, over the block vertices, the median of (Knöppel diagonal) / (kinetic
        diagonal) is at most ``ratio``: time chains then capture the dominant coupling."""
        if not self.A.size:
            return True
        hs = self.hs
        kin = hs.diag_kin[:, self.A]
        kd = hs.diag_const[:, self.A] - kin
        return bool(np.median(kd / np.maximum(kin, 1e-300)) <= ratio)

    def update(self, Z, project=True, shift=0.0):
        """Rebuild at Z from the projected Hessian, or from the exact one + shift·I.

        Returns False if the exact variant is not positive definite (then call again with
        ``project=True``; the projected one always is)."""
        hsA = self.hsA
        self.precA = self.chain = None            # free the old factors first (peak memory)
        d2 = self.hs.diagonal_blocks(Z, project)
        if shift:
            d2[..., 0, 0] += shift
            d2[..., 1, 1] += shift
        precA = None
        if self.A.size:
            HA = hsA.matrix(Z, project, shift=shift)
            precA = BlockTridiagonalPreconditioner(hsA.frame_pattern(HA), d2[:, self.A],
                                                   self.coupling[:, self.A])
            del HA
        chain = (ChainPreconditioner(d2[:, self.B], self.coupling[:, self.B])
                 if self.B.size else None)
        self.precA, self.chain = precA, chain
        return project or all(x.positive_definite for x in (precA, chain) if x is not None)

    def solve(self, r):
        if self.B.size == 0:
            return self.precA.solve(r)
        out = np.empty_like(r)
        if self.A.size:
            out[self._ia] = self.precA.solve(r[self._ia])
        out[self._ib] = self.chain.solve(r[self._ib].reshape(self.P, -1, 2)).ravel()
        return out
