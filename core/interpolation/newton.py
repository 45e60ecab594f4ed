"""Globalised Newton solvers for the space-time objective (ALGORITHMS.md A §2.8).

Two solvers share the objective and the Hessian structure (:mod:`.objective`, :mod:`.hessian`):

* :func:`newton_reference` — the reference's schedule literally (projected Hessian with
  regularisation loop, Armijo halving, switch to the exact Hessian on stagnation), one
  sparse direct factorisation (SuperLU) per iteration. Slow on big problems; used as the
  baseline and for small systems.
* :func:`newton_pcg` — the fast solver: the same schedule, each Newton system solved by
  preconditioned CG (:mod:`.preconditioners`), linear in frames × vertices.

Both work on a full (K, n) complex array Z (keyframe rows fixed), take a frozen
:class:`NewtonOptions` and return a :class:`NewtonResult`. Measurements behind the
defaults: docs/solver_notes.md.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..errors import Cancelled, SolverError
from ..linalg import Factor, dot, norm, pcg
from .options import NewtonOptions
from .preconditioner_choice import preconditioner_class
from .preconditioners import SpaceTimePreconditioner

__all__ = ["NewtonOptions", "NewtonResult", "newton_reference", "newton_pcg", "FROZEN_WEIGHT"]

REG_START = 1e-8
"""Shift reg of the Hessian's diagonal at the start and after every projected step (A §2.8)."""
REG_MIN = 1e-16
"""Floor of reg as it grows on negative curvature and shrinks after exact steps."""
REG_MAX = 1e4
"""Past this reg the exact Hessian is given up for the projected one (A §2.8)."""
REG_RESET = 1e-6
"""reg once the exact Hessian is given up (past REG_MAX)."""
REFERENCE_SWITCH_TOL = 1e-5
"""newton_reference leaves the projected phase when (f − f_new) < this·|f| (the reference's
constant; newton_pcg uses NewtonOptions.switch_tol)."""
SWITCH_STEP = 1e-5
"""Leave the projected phase when the step ‖Δx‖ falls below this."""
SWITCH_GRAD = 1e-4
"""Leave the projected phase when ‖∇E‖ falls below this."""
MIN_ALPHA = 1e-8
"""Stop ("step too small") when the accepted line-search step length α is below this."""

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
    preconditioner: str = "spacetime"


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


def _decrement_stop(o, used_exact, alpha, decrease, predicted, f, last):
    """The ``decrement_tol`` stop (NewtonOptions; off at 0): (stop?, predicted decrease to
    remember for the next step).

    A step counts as a Newton step when it is an exact-phase step taken in full (α = 1, no
    expansion) whose actual decrease is within [½, 2]× the model's ``predicted`` = −½ gᵀΔx
    (the Newton decrement λ²/2). Stop after two such steps in a row when the second
    predicted at most ``decrement_tol``·|E| and at most a quarter of the first (quadratic
    contraction): the remaining decrease is then ≲ decrement_tol/4 of E. The contraction test
    keeps the slow, shifted steps of the non-convex stretch (small predictions that do not
    shrink) from stopping it (docs/solver_notes.md, "The artist stop")."""
    if not o.decrement_tol > 0.0:
        return False, None
    newton_step = (used_exact and alpha == 1.0 and predicted > 0.0
                   and 0.5 * predicted <= decrease <= 2.0 * predicted)
    if not newton_step:
        return False, None
    stop = (last is not None and predicted <= o.decrement_tol * abs(f)
            and predicted <= 0.25 * last)
    return stop, predicted


def _grown_reg(reg, growth):
    """reg × growth on negative curvature, floored at REG_MIN: (reg, False), or
    (REG_RESET, True) past REG_MAX (then the projected Hessian is used)."""
    reg = max(growth * reg, REG_MIN)
    if reg > REG_MAX:
        return REG_RESET, True
    return reg, False


def _next_reg(reg, shrink, exact):
    """reg for the next iteration: ÷shrink (floored at REG_MIN) after an exact step, else
    REG_START."""
    return max(reg / shrink, REG_MIN) if exact else REG_START


def _leaves_projected(decrease, tol, f, ndx, gn):
    """Whether the projected phase ends: a decrease below tol·|f|, a short step or a small
    gradient."""
    return decrease < tol * abs(f) or ndx < SWITCH_STEP or gn < SWITCH_GRAD


def _check_finite(f, gn, it):
    """Divergence stop: a non-finite energy or gradient ends the solve at once."""
    if not (math.isfinite(f) and math.isfinite(gn)):
        raise SolverError(f"newton: energy {f!r} / gradient norm {gn!r} is not finite at "
                          f"iteration {it} (diverged; check the keyframes and the ratios)")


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


def newton_reference(obj, Z0, hs=None, options=None, *, progress=None, should_cancel=None):
    """The reference's globalised Newton (A §2.8), one SuperLU factorisation per iteration.

    Parameters
    ----------
    obj : SpaceTimeObjective
    Z0 : (K, n) complex   initial guess (keyframe rows = keyframes)
    hs : HessianStructure or None (all vertices variable)
    options : NewtonOptions or None   uses max_iter, grad_tol, x_tol, f_tol (the reference
        CLI's -n 1000 -g 1e-6 -x 0 -f 0)
    progress(fraction, message), should_cancel() : job callbacks (per iteration)

    Returns
    -------
    NewtonResult

    Raises
    ------
    SolverError   the energy or gradient becomes non-finite (divergence)
    """
    o = NewtonOptions() if options is None else options
    t0 = time.perf_counter()
    hs = obj.hessian_structure() if hs is None else hs
    Z = Z0.copy()
    f = obj.energy(Z)
    g = hs.to_vector(obj.gradient(Z))
    _check_finite(f, float(norm(g)), 0)
    projected, reg, perturb = True, REG_START, False
    N = hs.N
    eye = sp.identity(N, format="csr")
    hist = []
    report = _Progress(progress, float(norm(g)))
    reason = "max_iter"
    it = 0
    for it in range(1, o.max_iter + 1):
        _check_cancel(should_cancel)
        H = hs.matrix(Z, projected, shift=reg if (perturb and projected) else 0.0)
        fac = Factor(H)
        while not fac.positive_definite:
            _check_cancel(should_cancel)
            if projected:
                perturb = True
            fac = Factor(hs.matrix(Z, projected) + reg * eye)
            reg, given_up = _grown_reg(reg, 2)
            if given_up:
                projected = True
                fac = Factor(hs.matrix(Z, True))
        dx = -fac.solve(g)
        gdx = dot(g, dx)
        alpha, Zn, fn = _line_search(obj, hs, Z, f, gdx, dx)
        reg = _next_reg(reg, 2, not projected)
        gn_vec = hs.to_vector(obj.gradient(Zn))
        gn = float(norm(gn_vec))
        _check_finite(fn, gn, it)
        ndx = float(norm(dx))
        hist.append({"energy": fn, "grad_norm": gn, "step": ndx, "alpha": alpha,
                     "projected": projected})
        if _leaves_projected(f - fn, REFERENCE_SWITCH_TOL, f, ndx, gn):
            projected = False
        f_old = f
        Z, f, g = Zn, fn, gn_vec
        report(it, f, gn)
        if alpha < MIN_ALPHA:
            reason = "step too small"
            break
        if gn < o.grad_tol:
            reason = "gradient tolerance"
            break
        if alpha * ndx < o.x_tol:
            reason = "x tolerance"
            break
        if f_old - fn < o.f_tol:
            reason = "f tolerance"
            break
    return NewtonResult(Z, f, float(norm(g)), it, reason,
                        time.perf_counter() - t0, hist)


def newton_pcg(obj, Z0, hs=None, options=None, *, active=None, progress=None,
               should_cancel=None):
    """The reference's Newton schedule (A §2.8) with PCG linear solves (the fast solver).

    Projected-Hessian steps until the progress stalls, then shifted exact-Hessian steps;
    each system solved by PCG with a :class:`SpaceTimePreconditioner`; Armijo line search
    with step expansion. The knobs are :class:`NewtonOptions`; the measurements behind
    their defaults are in docs/solver_notes.md.

    Parameters
    ----------
    obj : SpaceTimeObjective
    Z0 : (K, n) complex   initial guess (keyframe rows = keyframes)
    hs : HessianStructure over all vertices or over whole islands (built if None)
    options : NewtonOptions or None (defaults)
    active : (q,) bool or positions in hs.var or None   vertices given the block factorisation
        in the preconditioner (None = all); the others get per-vertex time chains. Only
        the preconditioner changes: every vertex stays a variable. Ignored by the 'amg'
        preconditioner (``options.preconditioner``; the space-time one without pyamg).
    progress(fraction, message), should_cancel() : job callbacks, per iteration (cancel
        also inside CG); cancelling raises :class:`core.errors.Cancelled`

    Returns
    -------
    NewtonResult (``linear_iterations`` = total CG iterations)

    Raises
    ------
    SolverError   the energy or gradient becomes non-finite (divergence)
    """
    o = NewtonOptions() if options is None else options
    t0 = time.perf_counter()
    hs = obj.hessian_structure() if hs is None else hs
    _check_finite(obj.energy(Z0), float(norm(hs.to_vector(obj.gradient(Z0)))), 0)
    choice = preconditioner_class(o.preconditioner)
    prec = choice.for_newton(obj, hs, active, Z0, o)
    block_vertices = prec.block_vertices
    switched = False
    Z = Z0.copy()
    f = obj.energy(Z)
    g = hs.to_vector(obj.gradient(Z))
    gn = float(norm(g))
    hist, total_cg = [], 0
    report = _Progress(progress, gn)
    reason, it = "max_iter", 0
    projected, since, reg = True, o.refresh, REG_START
    exact_built = False
    dx_prev = None
    exact_refresh = o.exact_refresh
    newton_pred = None          # predicted decrease of the last step the model predicted well
    for it in range(1, o.max_iter + 1):
        _check_cancel(should_cancel)
        if gn < o.grad_tol:
            reason, it = "gradient tolerance", it - 1
            break
        He = Hp = res = None                       # free last iteration's matrices first
        if not projected and not switched:
            switched = True
            chains = prec.exact_chains(o.exact_block)
            if chains and prec.block_vertices:
                # exact phase: per-vertex time chains only (cheap to rebuild every iteration)
                prec = None
                prec = SpaceTimePreconditioner(obj, hs, np.zeros(hs.q, dtype=bool))
                exact_built = False
            if exact_refresh is None:
                exact_refresh = 1 if chains else 3
        if not projected and o.exact_prec:
            if since >= exact_refresh or not exact_built:
                # exact + shift when PD, else projected
                exact_built = prec.update(Z, False, reg)
                if not exact_built:
                    prec.update(Z)
                since = 0
        elif since >= o.refresh:
            prec.update(Z)
            since = 0
        since += 1
        rtol = min(o.eta, max(1e-12, np.sqrt(gn)))
        M = prec.aslinearoperator()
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
            res = pcg(He, -g, dx_prev, rtol=rtol, maxiter=o.max_cg, M=M,
                      should_cancel=should_cancel)
            total_cg += res.iterations
            cg_it += res.iterations
            if not res.negative_curvature:
                used_exact = True
                reg_used = reg
                break
            shifts += 1
            reg, projected = _grown_reg(reg, o.reg_growth)
        if not used_exact:
            Hp = hs.matrix(Z, True)
            res = pcg(Hp, -g, dx_prev, rtol=rtol, maxiter=o.max_cg, M=M,
                      should_cancel=should_cancel)
            total_cg += res.iterations
            cg_it += res.iterations
            if res.x is None:
                raise SolverError("newton: projected Hessian is not positive definite")
        reg = _next_reg(reg, o.reg_shrink, used_exact)
        dx = res.x
        gdx = dot(g, dx)
        if not gdx < 0:
            dx, gdx = -g, -dot(g, g)                    # safeguard: steepest descent
        dx_prev = dx
        alpha, Zn, fn = _line_search(obj, hs, Z, f, gdx, dx,
                                     max_alpha=o.expand_exact if used_exact else o.expand)
        gvec = hs.to_vector(obj.gradient(Zn))
        gn_new = float(norm(gvec))
        _check_finite(fn, gn_new, it)
        ndx = float(norm(dx))
        hist.append({"energy": fn, "grad_norm": gn_new, "step": ndx, "alpha": alpha,
                     "projected": not used_exact, "cg": cg_it,
                     "shifts": shifts, "reg": reg_used if used_exact else 0.0,
                     "predicted": -0.5 * gdx})
        decrease = f - fn
        if _leaves_projected(decrease, o.switch_tol, f, ndx, gn_new):
            projected = False
        # a full exact Newton step that neither contracts ‖∇E‖ nor decreases E beyond
        # round-off: the gradient is at its round-off floor (weights up to 1e10)
        stalled = (used_exact and alpha >= 1.0 and gn_new > 0.5 * gn
                   and decrease <= o.stall_tol * abs(f))
        converged, newton_pred = _decrement_stop(o, used_exact, alpha, decrease, -0.5 * gdx,
                                                 fn, newton_pred)
        Z, f, g, gn = Zn, fn, gvec, gn_new
        report(it, f, gn)
        if gn < o.grad_tol:
            reason = "gradient tolerance"
            break
        if stalled:
            reason = "gradient stagnation at round-off"
            break
        if used_exact and alpha >= 1.0 and decrease < o.rel_tol * abs(f):
            reason = "energy stagnation at round-off"
            break
        if converged:
            reason = "predicted decrease below decrement_tol"
            break
        if alpha < MIN_ALPHA:
            reason = "step too small"
            break
    return NewtonResult(Z, f, gn, it, reason, time.perf_counter() - t0, hist, total_cg,
                        block_vertices, choice.name)
