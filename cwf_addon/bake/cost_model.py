"""Time model of a bake from quantities known before solving, in CPU seconds of this process.

The space-time solve of one segment (core.interpolation.newton_pcg) costs about
``STEP_RATIO × unknowns × work × (seconds of one probe CG step per unknown)``:

* unknowns ``N = 2·n·(K − 2)``: real and imaginary z̃ of ``n`` vertices on the ``K − 2``
  inner solved frames (the keyframes are fixed);
* work, :func:`iterations`: the Newton iterations (each a Hessian assembly and its CG
  steps) grow with the change between the two keyframes, the mean phase change ``Δφ``
  per vertex (rad) measured on the stored keyframes, and with the mesh
  (``n^MESH_EXPONENT``); on the bench scenes they do not grow with the segment's frames
  (``FRAME_EXPONENT`` 0: the cost is linear in ``K − 2``);
* the seconds of one CG step per unknown, :func:`cg_step_seconds`: a small fixed space-time
  problem (a grid Laplacian × frames: the sparse mat-vec, Jacobi preconditioner and vector
  updates of one PCG step) timed in CPU milliseconds once per process and cached, so the
  estimate follows the machine and the interpreter.

Every solved segment also costs its set-up and its cache entry, ``SEGMENT_RATIO × n·K``
probe steps (a bake with a keyframe on every frame is mostly that).
Upsampling and displacement of one frame cost ``fine vertices × UPSAMPLE_RATIO ×``
:func:`upsample_seconds` (sparse coarse-to-fine products and per-vertex work, timed once).
Cached segments and fades (a keyframe without wrinkles) cost nothing. The dimensionless ratios and exponents are fitted on the bench scenes in CPU seconds
(bench/estimate.py, docs/solver_notes.md "The time estimate").
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ... import core

PROBE_GRID = 24            # probe: 24 × 24 vertices
PROBE_FRAMES = 8           # × 8 frames (2 × 4,608 unknowns)
PROBE_STEPS = 12           # CG steps per timing
PROBE_MIN_SECONDS = 0.05   # repeat each probe until it has run this long (CPU)

# Fitted on the bench scenes (bench/estimate.py, docs/solver_notes.md "The time estimate"):
STEP_RATIO = 212.0         # one unit of work per unknown over one probe CG step per unknown
NEWTON_BASE = 1.18         # work at Δφ = 0 ...
NEWTON_PER_RADIAN = 20.5   # ... and its growth per radian of mean phase change
EDIT_CHANGE = 0.64         # Δφ (rad) counted for a segment with an EDIT keyframe (its edit is
#                            a stripe solve: not known before the bake)
MESH_EXPONENT = 0.42       # work grows as (n / 1000)^MESH_EXPONENT
FRAME_EXPONENT = 0.0       # ... and as ((K − 2) / 10)^FRAME_EXPONENT
SEGMENT_RATIO = 280.0      # a solved segment's set-up and cache entry per vertex and frame
UPSAMPLE_RATIO = 17.0      # one bake frame per fine vertex over the probe's
SECONDS_PER_SHAPE_KEY_VALUE = 1e-7   # writing shape keys (Blender), per fine vertex and frame

_PROBES: dict = {}


def _cpu_seconds(fn):
    """Smallest CPU seconds (time.process_time) of one call of ``fn`` over repeats lasting
    at least :data:`PROBE_MIN_SECONDS`."""
    best, spent = float("inf"), 0.0
    while spent < PROBE_MIN_SECONDS:
        t = time.process_time()
        fn()
        dt = time.process_time() - t
        best, spent = min(best, dt), spent + max(dt, 1e-6)
    return max(best, 1e-9)


def probe_mesh(n=PROBE_GRID):
    """The probes' mesh: an n × n vertex grid of the unit square, two triangles per cell."""
    x = np.linspace(0.0, 1.0, n)
    X, Y = np.meshgrid(x, x, indexing="xy")
    V = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], 1)
    i = np.arange(n * n).reshape(n, n)[:-1, :-1].ravel()
    F = np.concatenate([np.stack([i, i + 1, i + n + 1], 1), np.stack([i, i + n + 1, i + n], 1)])
    return core.TriMesh(V, F)


def _space_time_operator(n, K):
    """(2n²K, 2n²K) CSR: the n × n grid's graph Laplacian ⊗ I_K + I ⊗ the time second
    difference + I (positive definite), doubled for the real and imaginary parts."""
    import scipy.sparse as sp

    def lap(m):
        return sp.diags([-np.ones(m - 1), 2.0 * np.ones(m), -np.ones(m - 1)], [-1, 0, 1])
    grid = sp.kron(lap(n), sp.eye(n)) + sp.kron(sp.eye(n), lap(n))
    A = sp.kron(grid, sp.eye(K)) + sp.kron(sp.eye(n * n), lap(K)) + sp.eye(n * n * K)
    return sp.kron(A, sp.eye(2)).tocsr()


def cg_step_seconds():
    """CPU seconds per unknown of one PCG step (mat-vec, Jacobi preconditioner, two dots,
    three updates) on the probe problem; timed once per process, then cached."""
    if "cg" not in _PROBES:
        A = _space_time_operator(PROBE_GRID, PROBE_FRAMES)
        d = 1.0 / A.diagonal()
        b = np.random.default_rng(0).standard_normal(A.shape[0])

        def run():
            x, r = np.zeros_like(b), b.copy()
            z = d * r
            p, rz = z.copy(), float(r @ z)
            for _ in range(PROBE_STEPS):
                q = A @ p
                a = rz / float(p @ q)
                x += a * p
                r -= a * q
                z = d * r
                rz, old = float(r @ z), rz
                p = z + (rz / old) * p
            return x

        _PROBES["cg"] = _cpu_seconds(run) / (PROBE_STEPS * A.shape[0])
    return _PROBES["cg"]


def upsample_seconds():
    """CPU seconds per fine vertex of the probe's per-frame upsampling work: a Loop-like
    sparse operator (the probe grid refined twice: 4 coarse-to-fine weights per fine
    vertex) applied to complex z and to positions, then |z|, arg z and a displacement along
    the normals; cached. (No core.subdivision.Upsampler is built: an estimate builds
    nothing heavy.)"""
    if "up" not in _PROBES:
        import scipy.sparse as sp
        nc = PROBE_GRID * PROBE_GRID
        nf = 16 * nc
        rng = np.random.default_rng(1)
        cols = rng.integers(0, nc, (nf, 4))
        S = sp.csr_matrix((np.full(4 * nf, 0.25), cols.ravel(),
                           np.arange(0, 4 * nf + 1, 4)), shape=(nf, nc))
        z = np.exp(1j * rng.standard_normal(nc))
        X = rng.standard_normal((nc, 3))
        N = np.tile([0.0, 0.0, 1.0], (nf, 1))

        def run():
            zf, Xf = S @ z, S @ X
            a, phi = np.abs(zf), np.angle(zf)
            return (Xf + (0.01 * a * np.cos(phi))[:, None] * N).astype(np.float32)

        _PROBES["up"] = _cpu_seconds(run) / nf
    return _PROBES["up"]


def clear_probes():
    """Forget the timed probes (the next estimate times them again)."""
    _PROBES.clear()


def fix_probes(cg_seconds, upsample_seconds):
    """Use these probe figures instead of timing them (CPU seconds per unknown of a PCG step
    and per fine vertex of the upsampling): estimates that do not vary by machine, e.g. the
    panel rows that docs/authoring.md reproduces."""
    _PROBES.update(cg=float(cg_seconds), up=float(upsample_seconds))


# ------------------------------------------------------------------ the model
@dataclass(frozen=True)
class Segment:
    """One segment of a bake's solve: ``frames`` solved frames (both keyframes included;
    the guide frames with Solve Every N Frames), ``change`` the mean phase change (rad)
    between its keyframes, ``zero`` a keyframe without wrinkles (a fade: nothing solved),
    ``cached`` read from the segment cache, ``edit`` a keyframe is an EDIT one."""
    frames: int
    change: float = 0.0
    zero: bool = False
    cached: bool = False
    edit: bool = False


def phase_change(cwf_a, cwf_b):
    """Mean |Δφ| (rad, in [0, π]) per vertex between two keyframes' z (where both are
    nonzero; 0 if none is)."""
    za, zb = np.asarray(cwf_a.z), np.asarray(cwf_b.z)
    ok = (np.abs(za) > 1e-12) & (np.abs(zb) > 1e-12)
    if not ok.any():
        return 0.0
    return float(np.mean(np.abs(np.angle(zb[ok] * np.conj(za[ok])))))


def iterations(n_vertices, frames, change=0.0):
    """Modelled work of one segment in Newton iterations (each a Hessian assembly and its
    CG steps, in units of :data:`STEP_RATIO` probe steps per unknown): ``n_vertices``
    vertices, ``frames`` solved frames, mean phase change ``change`` (rad, at most π)."""
    inner = max(int(frames) - 2, 1)
    return ((NEWTON_BASE + NEWTON_PER_RADIAN * min(float(change), math.pi))
            * (max(n_vertices, 1) / 1000.0) ** MESH_EXPONENT * (inner / 10.0) ** FRAME_EXPONENT)


def segment_seconds(n_vertices, frames, change=0.0, cached=False):
    """Modelled CPU seconds of one segment's solve (0 when ``cached``): its set-up and cache
    entry (:data:`SEGMENT_RATIO`, every frame) and the Newton solve of its unknowns (none
    for a segment of two frames: the keyframes are fixed)."""
    if cached:
        return 0.0
    setup = SEGMENT_RATIO * cg_step_seconds() * n_vertices * frames
    if frames < 3:
        return setup
    unknowns = 2.0 * n_vertices * (frames - 2)      # the inner frames' z̃ (real, imaginary)
    return setup + (STEP_RATIO * cg_step_seconds() * unknowns
                    * iterations(n_vertices, frames, change))


def solve_seconds(n_vertices, segments):
    """Modelled CPU seconds of the solves of ``segments`` ([:class:`Segment`])."""
    return sum(segment_seconds(n_vertices, s.frames, EDIT_CHANGE if s.edit else s.change,
                               s.cached or s.zero) for s in segments)


def frames_seconds(n_fine, n_frames):
    """Modelled CPU seconds of upsampling and displacing ``n_frames`` frames of ``n_fine``
    fine vertices."""
    return UPSAMPLE_RATIO * upsample_seconds() * float(n_fine) * int(n_frames)
