"""CWF interpolation in time (paper §4, ALGORITHMS.md A §2): the space-time solve.

Modules, in dependency order:

* :mod:`.omega_interp` — the explicit ω(t), a(t), δω(t) track through the keyframes;
* :mod:`.weights` — the kinetic vertex weight w_v (A §2.7);
* :mod:`.hessian`, :mod:`.objective` — the space-time objective and its sparse Hessian;
* :mod:`.preconditioners` — block-tridiagonal and time-chain preconditioners;
* :mod:`.options`, :mod:`.newton` — the frozen solver settings and the Newton solvers;
* :mod:`.interpolate` — the entry points :func:`interpolate_keyframes` and
  :func:`interpolate_reference`.
"""
from .interpolate import METHODS, Sequence, interpolate_keyframes, interpolate_reference
from .newton import NewtonResult, newton_pcg, newton_reference
from .objective import SpaceTimeObjective
from .omega_interp import KeyframeTrack, omega_interp
from .options import FROZEN_WEIGHT, NewtonOptions
from .weights import kinetic_vertex_weights

__all__ = ["METHODS", "Sequence", "interpolate_keyframes", "interpolate_reference",
           "NewtonOptions", "NewtonResult", "FROZEN_WEIGHT", "newton_pcg", "newton_reference",
           "SpaceTimeObjective", "KeyframeTrack", "omega_interp", "kinetic_vertex_weights"]
