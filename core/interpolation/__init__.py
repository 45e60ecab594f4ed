"""CWF interpolation in time (paper §4, ALGORITHMS.md A §2): the space-time solve.

Modules, in dependency order:

* :mod:`.omega_interp` — the explicit ω(t), a(t), δω(t) track through the keyframes;
* :mod:`.weights` — the kinetic vertex weight w_v (A §2.7);
* :mod:`.hessian`, :mod:`.objective` — the space-time objective and its sparse Hessian;
* :mod:`.frame_factor`, :mod:`.time_chains`, :mod:`.preconditioners`, :mod:`.multilevel` —
  the frame blocks' factorisations, the time-chain, block-tridiagonal and multigrid
  preconditioners; :mod:`.preconditioner_choice` — their protocol and ``{name: class}`` table;
* :mod:`.options`, :mod:`.newton` — the frozen solver settings and the Newton solvers;
* :mod:`.resolution` — the resolution- and scale-independent Knöppel ratio;
* :mod:`.segments` — one segment between two keyframes: :func:`solve_segment`,
  :func:`segment_key`, :func:`changed_region_labels`;
* :mod:`.segment_cache`, :mod:`.parallel` — the on-disk segment cache and concurrent solves
  (worker processes: :mod:`.processes` in the parent, :mod:`.worker` in the child,
  :mod:`.wire` their protocol);
* :mod:`.interpolate` — the entry points :func:`interpolate_keyframes` and
  :func:`interpolate_reference`.
"""
from .interpolate import (METHODS, Sequence, interpolate_keyframes, interpolate_reference,
                          segment_tasks)
from .parallel import solve_segments
from .resolution import resolution_factor, resolution_ratios
from .segment_cache import SegmentCache
from .segments import SegmentSolution, changed_region_labels, segment_key, solve_segment
from .newton import NewtonResult, newton_pcg, newton_reference
from .objective import SpaceTimeObjective
from .omega_interp import KeyframeTrack, omega_interp
from .options import FROZEN_WEIGHT, NewtonOptions
from .weights import kinetic_vertex_weights

__all__ = ["METHODS", "Sequence", "interpolate_keyframes", "interpolate_reference",
           "NewtonOptions", "NewtonResult", "FROZEN_WEIGHT", "newton_pcg", "newton_reference",
           "SpaceTimeObjective", "KeyframeTrack", "omega_interp", "kinetic_vertex_weights",
           "segment_tasks", "solve_segments", "resolution_factor", "resolution_ratios",
           "SegmentCache", "SegmentSolution", "changed_region_labels", "segment_key",
           "solve_segment"]
