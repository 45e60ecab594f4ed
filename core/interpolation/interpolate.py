"""Temporal interpolation of CWF keyframes (paper §4): the public entry points.

``interpolate_keyframes(mesh, keyframes, ...)`` returns every frame between the first and
the last keyframe: ω(t) and a(t) explicitly (:mod:`.omega_interp`), z̃(t) from the
space-time solve with every keyframe fixed (:mod:`.objective`, :mod:`.newton`) — one
independent solve per segment between consecutive keyframes (:mod:`.segments`, cached and
parallel on request) — or from a baseline (linear blend of z̃, per-frame Knöppel solve).
``interpolate_reference(data_json)`` runs the reference data format's pipeline (A §4.2).

Sequence contents (all frames f_0 .. f_last, K of them):
* ``omega`` (K, e): ω_com(t) + δω(t) (the reference's optOmega), keyframes exact;
* ``ref_omega`` (K, e): Ωinterp of the unadjusted keyframes (refOmega);
* ``amp`` (K, n): a(t), linear per segment;
* ``z`` (K, n) complex: the **unit** field z̃ (not renormalised: near singularities
  |z̃| < 1); the full value the reference writes is ``z·amp`` (:meth:`Sequence.full_z`).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..cwf import CWF, Keyframe
from ..edit_reference import edit_from_reference
from ..errors import CWFError
from ..io import ReferenceData, load_reference
from ..mesh import TriMesh
from ..regions import labels_from_reference
from .omega_interp import KeyframeTrack
from .parallel import solve_segments
from .segment_cache import SegmentCache
from .segments import (METHODS, SegmentSolution, as_newton_options, as_region_labels,
                       segment_key, zero_segment_kind)
from .weights import kinetic_vertex_weights

__all__ = ["Sequence", "interpolate_keyframes", "interpolate_reference", "segment_tasks",
           "METHODS"]


@dataclass
class Sequence:
    """Interpolated frames (module docstring for the meaning of each array).

    ``ref_omega`` may be given as a zero-argument callable: it is then computed on first
    access (the bake never reads it, and ω(t) of every frame has a cost)."""
    frames: np.ndarray
    omega: np.ndarray
    amp: np.ndarray
    z: np.ndarray
    _ref_omega: object
    stats: dict = field(default_factory=dict)

    @property
    def ref_omega(self):
        """(K, e) Ωinterp of the unadjusted keyframes (refOmega)."""
        if callable(self._ref_omega):
            self._ref_omega = self._ref_omega()
        return self._ref_omega

    def full_z(self):
        """(K, n) complex: z = a·z̃ (the reference's optZvals)."""
        return self.amp * self.z

    def __len__(self):
        return len(self.frames)


def _check_keyframes(mesh, keyframes):
    if len(keyframes) < 2:
        raise CWFError(f"keyframes: expected at least 2, got {len(keyframes)}")
    for i, k in enumerate(keyframes):
        if not isinstance(k, Keyframe):
            raise CWFError(f"keyframes[{i}]: expected a core.cwf.Keyframe(frame, cwf), got "
                           f"{type(k).__name__}")
    kfs = sorted(keyframes, key=lambda k: k.frame)
    out = []
    for i, k in enumerate(kfs):
        try:
            cwf = k.cwf.validated(mesh)
        except CWFError as err:
            raise CWFError(f"keyframes[{i}] (frame {k.frame}): {err}") from None
        out.append(Keyframe(k.frame, cwf))
    return out


def _guide_positions(key_frames, n_guide):
    """Guide-frame positions of the keyframes (strictly increasing), A §4.1 substepping."""
    span = key_frames[-1] - key_frames[0]
    if n_guide < 2 or n_guide > span + 1:
        raise CWFError(f"guide_frames: expected 2 .. {span + 1} (the frame count), got {n_guide}")
    g = np.rint((key_frames - key_frames[0]) * (n_guide - 1) / span).astype(np.int64)
    bad = np.flatnonzero(np.diff(g) <= 0)
    if bad.size:
        raise CWFError(f"guide_frames: {n_guide} guide frames cannot separate keyframes at "
                       f"frames {key_frames[bad[0]]} and {key_frames[bad[0] + 1]}")
    return g


def _segment_regions(mesh, region, n_seg):
    """One region (RegionLabels or None) per segment from ``region`` (one for all, or a list)."""
    if isinstance(region, (list, tuple)):
        if len(region) != n_seg:
            raise CWFError(f"region: expected one region per segment ({n_seg}), got "
                           f"{len(region)}")
        return [as_region_labels(mesh, r) for r in region]
    lab = as_region_labels(mesh, region)
    return [lab] * n_seg


def segment_tasks(mesh, keyframes, *, region=None, ratios=(1000.0, 1000.0), method="cwf",
                  guide_frames=None, solver="pcg", solver_options=None, resolution=False):
    """The keyword arguments of :func:`.segments.solve_segment` for each segment.

    Validates like :func:`interpolate_keyframes` and returns (sorted keyframes, tasks): one
    dict per pair of consecutive keyframes, with that segment's region, its share of
    ``guide_frames`` (the keyframes mapped to the nearest of the evenly spaced guide frames,
    §4.1) and the kinetic weights computed once per distinct region."""
    if method not in METHODS:
        raise CWFError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    if solver not in ("pcg", "direct"):
        raise CWFError(f"solver: expected 'pcg' or 'direct', got {solver!r}")
    options = as_newton_options(solver_options)
    kfs = _check_keyframes(mesh, keyframes)
    frames = np.array([k.frame for k in kfs], dtype=np.int64)
    if np.any(np.diff(frames) == 0):
        i = int(np.flatnonzero(np.diff(frames) == 0)[0])
        raise CWFError(f"keyframes: two keyframes at frame {frames[i]}")
    S = len(kfs) - 1
    regions = _segment_regions(mesh, region, S)
    guides = [None] * S
    if isinstance(guide_frames, (list, tuple)):
        if len(guide_frames) != S:
            raise CWFError(f"guide_frames: expected one entry per segment ({S}), got "
                           f"{len(guide_frames)}")
        guides = [None if g is None else int(g) for g in guide_frames]
    elif guide_frames is not None and int(guide_frames) < frames[-1] - frames[0] + 1:
        g = _guide_positions(frames, int(guide_frames))
        guides = [int(g[s + 1] - g[s] + 1) for s in range(S)]
    weights = {}
    tasks = []
    for s in range(S):
        lab = regions[s]
        w = None
        if method == "cwf":
            key = id(lab)
            if key not in weights:
                weights[key] = kinetic_vertex_weights(mesh, lab)
            w = weights[key]
        tasks.append({"kf_a": kfs[s], "kf_b": kfs[s + 1], "region": lab, "ratios": ratios,
                      "method": method, "guide_frames": guides[s], "solver": solver,
                      "solver_options": options, "resolution": bool(resolution),
                      "weights": w})
    return kfs, tasks


def interpolate_keyframes(mesh, keyframes, *, region=None, ratios=(1000.0, 1000.0),
                          method="cwf", guide_frames=None, progress=None, should_cancel=None,
                          solver="pcg", solver_options=None, resolution=False, cache=None,
                          parallel="serial", workers=None):
    """Interpolate CWF keyframes at arbitrary integer frames (paper §4), segment by segment.

    The space-time problem separates between consecutive keyframes (:mod:`.segments`): each
    segment is solved on its own (optionally from ``cache``, optionally several at once) and
    the segments are joined at their shared keyframes. The result is the joint solve's.

    Parameters
    ----------
    mesh : TriMesh
    keyframes : list of core.cwf.Keyframe(frame, cwf) (≥ 2, distinct frames; sorted here)
    region : RegionLabels, (m,) face labels (0 fixed / 1 interface / 2 selected), None, or a
        list of those with one entry per segment (each segment's own edit region,
        :func:`.segments.changed_region_labels`). The edit region sets the g_ave active set
        and the kinetic weight w_v of A §2.6–2.7 (None: w ≡ 1, all vertices active with the
        reference's doubled area).
    ratios : (R_amp, R_kn)   spatial ratios (data.json spatial_ratio amp_ratio,
        knoppel_ratio), default 1000, 1000; each in (0, MAX_RATIO]
    method : 'cwf' (space-time solve), 'linear' (z̃ blended linearly, not renormalised:
        wrinkles fade and pop) or 'knoppel' (independent per-frame stripe solve on ω(t)
        with a(t): no temporal coherence)
    guide_frames : int, None, or a list of int/None with one entry per segment   solve only
        this many frames (keyframes mapped to the nearest guide frame) and blend z̃ linearly
        in between (§4.1 "linear substepping"); ω(t) and a(t) are still evaluated exactly at
        every frame. A list gives each segment its own count (2 .. K_s, its keyframes
        included; None or ≥ K_s: exact), as the add-on's Solve Every N Frames does
    progress : callable(fraction, message) or None   called per Newton iteration / segment
    should_cancel : callable() -> bool or None   polled per Newton and CG iteration;
        True raises :class:`core.errors.Cancelled`
    solver : 'pcg' (fast, default) or 'direct' (the reference's solver, SuperLU per
        iteration; slow, for comparison)
    solver_options : NewtonOptions, a dict of its fields, or None (defaults); its
        ``frozen_weight`` sets the preconditioner split of the 'pcg' solver
    resolution : bool   resolution- and scale-independent Knöppel ratio
        (:mod:`.resolution`); False (default) is the reference's literal objective
    cache : SegmentCache, a folder path, or None   solved segments are read from / written to
        it by :func:`.segments.segment_key`
    parallel : 'serial' (default) | 'auto' | 'thread' | 'process'
        (:func:`.parallel.solve_segments`)
    workers : int or None   concurrent segment solves (None: the usable cores)

    Returns
    -------
    Sequence with frames f_0 .. f_last; ``stats`` holds seconds, iterations, energy, … summed
    over the segments, and ``segments``: one stats dict per segment (``cached`` True when read
    from the cache)
    """
    t0 = time.perf_counter()
    kfs, tasks = segment_tasks(mesh, keyframes, region=region, ratios=ratios, method=method,
                               guide_frames=guide_frames, solver=solver,
                               solver_options=solver_options, resolution=resolution)
    frames = np.array([k.frame for k in kfs], dtype=np.int64)
    track = KeyframeTrack(mesh, frames, [k.cwf.omega for k in kfs],
                          [k.cwf.amp for k in kfs], [k.cwf.z for k in kfs])
    if cache is not None and not isinstance(cache, SegmentCache):
        cache = SegmentCache(cache)
    sols = [None] * len(tasks)
    keys = [None] * len(tasks)
    if cache is not None:
        for s, t in enumerate(tasks):
            keys[s] = segment_key(mesh, **{k: v for k, v in t.items() if k != "weights"})
            hit = cache.load(keys[s], np.arange(t["kf_a"].frame, t["kf_b"].frame + 1),
                             mesh.n_vertices)
            if hit is not None:
                sols[s] = SegmentSolution(np.arange(t["kf_a"].frame, t["kf_b"].frame + 1),
                                          hit[0], {**hit[1], "cached": True})
    todo = [s for s in range(len(tasks)) if sols[s] is None]
    solved = solve_segments(mesh, [tasks[s] for s in todo], mode=parallel, workers=workers,
                            progress=progress, should_cancel=should_cancel)
    for s, r in zip(todo, solved):
        r.stats["cached"] = False
        sols[s] = r
        if cache is not None:
            cache.store(keys[s], r.frames, r.z, r.stats)
    Z = np.empty((track.n_frames, mesh.n_vertices), dtype=np.complex128)
    for r in sols:
        Z[r.frames - frames[0]] = r.z
    amps = track.amplitudes()
    kno = track.knoppel_omega()
    omega = track.opt_omega(kno)
    _hold_wrinkled_omega(track, kfs, omega)
    ref = track.ref_omega                       # computed on first access (Sequence)
    stats = {"method": method, "frames": int(track.n_frames), "keyframes": frames.tolist()}
    stats.update(_sum_stats([r.stats for r in sols]))
    if cache is not None:
        stats["cache"] = {"folder": str(cache.folder), "rejected": list(cache.rejected),
                          "errors": list(cache.errors)}
    if guide_frames is not None and method == "cwf":
        stats["guide_frames"] = (list(guide_frames) if isinstance(guide_frames, (list, tuple))
                                 else int(guide_frames))
    stats["seconds"] = time.perf_counter() - t0
    if progress is not None:
        progress(1.0, f"interpolated {track.n_frames} frames")
    return Sequence(track.all_frames.copy(), omega, amps, Z, ref, stats)


def _hold_wrinkled_omega(track, kfs, omega):
    """On a segment from or to a keyframe without wrinkles, every inner frame takes the
    wrinkled keyframe's ω (the wrinkles grow in or fade out in place; a zero keyframe's own
    ω is arbitrary). ``omega`` (K, e) is changed in place."""
    for s in range(len(kfs) - 1):
        kind = zero_segment_kind(kfs[s], kfs[s + 1])
        if kind in ("grow", "fade"):
            sel = (track.segment == s) & ~track.is_key
            omega[sel] = kfs[s + 1 if kind == "grow" else s].cwf.omega


_SUMMED = ("energy_initial", "energy", "iterations", "linear_iterations", "solve_seconds",
           "unknowns", "energy_full_frames", "frozen_vertices")


def _sum_stats(per):
    """Joint statistics of the segments: sums (energies, iterations, unknowns, seconds),
    ‖∇E‖ of the whole (root of the sum of squares), terms summed, the stop reasons."""
    out = {"segments": per}
    for k in _SUMMED:
        vals = [p[k] for p in per if k in p]
        if vals:
            out[k] = type(vals[0])(sum(vals))
    g = [p["grad_norm"] for p in per if "grad_norm" in p]
    if g:
        out["grad_norm"] = float(np.sqrt(np.sum(np.square(g))))
    terms = [p["terms"] for p in per if "terms" in p]
    if terms:
        out["terms"] = {k: float(sum(t[k] for t in terms)) for k in terms[0]}
    reasons = [p["stop_reason"] for p in per if "stop_reason" in p]
    if reasons:
        out["stop_reason"] = reasons[0] if len(set(reasons)) == 1 else "; ".join(reasons)
    return out


def interpolate_reference(data_json, *, method="cwf", guide_frames=None, progress=None,
                          should_cancel=None, solver="pcg", solver_options=None, workers=1):
    """The reference pipeline on a data.json folder (A §4.2), without writing anything.

    ``workers``: segment solves at once (:func:`.parallel.solve_segments`; the reference
    data has one segment, so more than one worker changes nothing there).

    ``data_json`` is a path or an already loaded :class:`core.io.ReferenceData`
    (:func:`core.io.load_reference` completes a missing zvals.txt by a stripe solve).
    The target keyframe comes from the tar_* files beside data.json when present
    (omega_tar.txt / zvals_tar.txt by default), else from the region edit
    (:func:`core.edit_reference.edit_from_reference`).

    Returns (mesh, sequence, reference_data).
    """
    ref = data_json if isinstance(data_json, ReferenceData) else load_reference(data_json)
    mesh = TriMesh(ref.V, ref.F)
    cfg = ref.config
    labels, _ = labels_from_reference(mesh, cfg)
    if ref.omega1 is None:
        ref.omega1, ref.amp1, ref.z1 = edit_from_reference(mesh, ref.omega0, ref.z0, cfg)
    K = cfg["num_frame"]
    kfs = [Keyframe(0, CWF.from_full_z(mesh, ref.omega0, ref.z0)),
           Keyframe(K - 1, CWF.from_full_z(mesh, ref.omega1, ref.z1))]
    sr = cfg["spatial_ratio"]
    seq = interpolate_keyframes(mesh, kfs, region=labels if labels.has_selection else None,
                                ratios=(sr["amp_ratio"], sr["knoppel_ratio"]), method=method,
                                guide_frames=guide_frames, progress=progress,
                                should_cancel=should_cancel, solver=solver,
                                solver_options=solver_options,
                                parallel="serial" if workers == 1 else "auto", workers=workers)
    return mesh, seq, ref
