"""Frozen settings of the Newton solvers (:mod:`.newton`) and the preconditioner split."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Optional

import numpy as np

from ..errors import CWFError
from .preconditioner_choice import PRECONDITIONERS, check_preconditioner

__all__ = ["NewtonOptions", "FROZEN_WEIGHT", "PRECONDITIONERS"]

FROZEN_WEIGHT = 3.0
"""Default :attr:`NewtonOptions.frozen_weight` (docs/solver_notes.md, "The frozen weight")."""


@dataclass(frozen=True)
class NewtonOptions:
    """Settings of the Newton solvers (the defaults are the measured best, docs/solver_notes.md).

    Stops
        max_iter : int > 0          Newton iteration limit
        grad_tol : float >= 0       stop when ‖∇E‖ < grad_tol
        rel_tol : float >= 0        (pcg) stop when a full exact step decreases E by less than
                                    rel_tol·|E| (the round-off floor)
        stall_tol : float >= 0      (pcg) also stop when a full exact step decreases E by at most
                                    stall_tol·|E| and leaves ‖∇E‖ above half its value
        decrement_tol : float >= 0  (pcg) stop after two consecutive full exact Newton steps
                                    whose model decrease −½gᵀΔx matched the actual one
                                    (within ½–2×) when the second predicts at most
                                    decrement_tol·|E| and a quarter of the first; 0 = off
                                    (the default: the reference's stops, E = 506.44045… on
                                    the bunny). The add-on's artist preset sets it
                                    (cwf_addon.bake.segments.SOLVER_OPTIONS)
        x_tol, f_tol : float >= 0   (reference) stop on a step or energy decrease below these
    Schedule (pcg)
        switch_tol : float >= 0     leave the projected phase when (f − f_new)/f < switch_tol
        reg_growth, reg_shrink : float > 1   exact-phase shift reg·I: ×growth on negative
                                    curvature, ÷shrink after an accepted exact step
        expand, expand_exact : float >= 1    largest step-length factor of the line search in
                                    the projected and exact phases (1 = Armijo halving only)
    Linear solves (pcg)
        max_cg : int > 0            CG iterations per Newton system
        eta : float in (0, 1]       forcing term: ‖r‖ ≤ min(η, √‖g‖)·‖g‖
        refresh : int > 0           projected-phase preconditioner rebuilt every refresh iterations
        exact_prec : bool           exact phase: build the preconditioner from the shifted exact
                                    Hessian when positive definite
        exact_refresh : int > 0 or None   its rebuild interval (None: 1 with time chains, 3 with
                                    the block factorisation)
        exact_block : bool or None  exact-phase preconditioner: None = time chains when the time
                                    coupling dominates, True = the projected phase's split,
                                    False = chains
        block_budget : float > 0    bytes allowed for the block factors (else chains everywhere)
        frozen_weight : float >= 0  (interpolate_keyframes) vertices with kinetic weight above it
                                    get time chains in the preconditioner
        preconditioner : str        a key of PRECONDITIONERS (:mod:`.preconditioner_choice`):
                                    'spacetime' (frame blocks / time chains, the measured best)
                                    or 'amg' (smoothed-aggregation multigrid, :mod:`.multilevel`;
                                    needs pyamg, else 'spacetime' is used)
    """
    max_iter: int = 1000
    grad_tol: float = 1e-6
    rel_tol: float = 1e-13
    stall_tol: float = 1e-10
    decrement_tol: float = 0.0
    x_tol: float = 1e-16
    f_tol: float = 1e-16
    switch_tol: float = 1e-3
    reg_growth: float = 8.0
    reg_shrink: float = 2.0
    expand: float = 16.0
    expand_exact: float = 16.0
    max_cg: int = 500
    eta: float = 0.1
    refresh: int = 10
    exact_prec: bool = True
    exact_refresh: Optional[int] = None
    exact_block: Optional[bool] = None
    block_budget: float = 512e6
    frozen_weight: float = FROZEN_WEIGHT
    preconditioner: str = "spacetime"

    def __post_init__(self):
        for name in ("max_iter", "max_cg", "refresh", "exact_refresh"):
            v = getattr(self, name)
            if v is None and name == "exact_refresh":
                continue
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise CWFError(f"solver_options.{name}: expected an integer >= 1, got {v!r}")
        lower = {"grad_tol": 0.0, "rel_tol": 0.0, "stall_tol": 0.0, "decrement_tol": 0.0,
                 "x_tol": -math.inf,
                 "f_tol": -math.inf, "switch_tol": 0.0, "frozen_weight": 0.0}
        above = {"reg_growth": 1.0, "reg_shrink": 1.0, "block_budget": 0.0, "eta": 0.0}
        at_least_one = ("expand", "expand_exact")
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in lower or f.name in above or f.name in at_least_one:
                if isinstance(v, bool) \
                        or not isinstance(v, (int, float, np.integer, np.floating)) \
                        or math.isnan(v):
                    raise CWFError(f"solver_options.{f.name}: expected a number, got {v!r}")
            if f.name in lower and not v >= lower[f.name]:
                raise CWFError(f"solver_options.{f.name}: expected >= {lower[f.name]}, got {v!r}")
            if f.name in above and not v > above[f.name]:
                raise CWFError(f"solver_options.{f.name}: expected > {above[f.name]}, got {v!r}")
            if f.name in at_least_one and not v >= 1.0:
                raise CWFError(f"solver_options.{f.name}: expected >= 1, got {v!r}")
        if not self.eta <= 1.0:
            raise CWFError(f"solver_options.eta: expected <= 1, got {self.eta!r}")
        for name in ("exact_prec", "exact_block"):
            v = getattr(self, name)
            if not (isinstance(v, bool) or (v is None and name == "exact_block")):
                raise CWFError(f"solver_options.{name}: expected True or False, got {v!r}")
        check_preconditioner(self.preconditioner)

    @classmethod
    def from_mapping(cls, options):
        """NewtonOptions from a dict of field values; unknown keys are refused by name."""
        names = {f.name for f in fields(cls)}
        bad = sorted(set(options) - names)
        if bad:
            raise CWFError(f"solver_options: unknown option {bad[0]!r} (known: "
                           f"{', '.join(sorted(names))})")
        return cls(**options)
