"""Temporal interpolation of CWF keyframes (paper §4): the public entry points.

``interpolate_keyframes(mesh, keyframes, ...)`` returns every frame between the first and
the last keyframe: ω(t) and a(t) explicitly (:mod:`.omega_interp`), z̃(t) from one
space-time solve over all frames with every keyframe fixed (:mod:`.objective`,
:mod:`.newton`), or from a baseline (linear blend of z̃, per-frame Knöppel solve).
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
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..cwf import CWF, Keyframe, unit_phase
from ..edit import edit_from_reference
from ..errors import Cancelled, CWFError
from ..io import ReferenceData, load_reference
from ..mesh import TriMesh
from ..regions import RegionLabels, labels_from_reference
from ..stripes import StripeSolver
from .newton import newton_pcg, newton_reference
from .objective import SpaceTimeObjective
from .omega_interp import KeyframeTrack
from .options import NewtonOptions
from .weights import kinetic_vertex_weights

__all__ = ["Sequence", "interpolate_keyframes", "interpolate_reference", "METHODS"]

METHODS = ("cwf", "linear", "knoppel")


@dataclass
class Sequence:
    """Interpolated frames (module docstring for the meaning of each array)."""
    frames: np.ndarray
    omega: np.ndarray
    amp: np.ndarray
    z: np.ndarray
    ref_omega: np.ndarray
    stats: dict = field(default_factory=dict)

    def full_z(self):
        """(K, n) complex: z = a·z̃ (the reference's optZvals)."""
        return self.amp * self.z

    def __len__(self):
        return len(self.frames)


def _labels(mesh, region):
    if region is None:
        return None
    if isinstance(region, RegionLabels):
        if region.face_labels.shape != (mesh.n_faces,):
            raise CWFError(f"region: labels for {region.face_labels.size} faces, mesh has "
                           f"{mesh.n_faces}")
        return region
    return RegionLabels(mesh, region)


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


def _options(solver_options):
    if solver_options is None:
        return NewtonOptions()
    if isinstance(solver_options, NewtonOptions):
        return solver_options
    if isinstance(solver_options, Mapping):
        return NewtonOptions.from_mapping(solver_options)
    raise CWFError(f"solver_options: expected a NewtonOptions or a dict, got "
                   f"{type(solver_options).__name__}")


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


def _solve_cwf(mesh, track, labels, weights, ratios, progress, should_cancel, solver, options):
    obj = SpaceTimeObjective(mesh, track, labels=labels, vertex_weight=weights, ratios=ratios)
    Z0 = track.linear_z()
    e0 = obj.energy(Z0)
    hs = obj.hessian_structure()
    if solver == "pcg":
        res = newton_pcg(obj, Z0, hs, options, active=weights <= options.frozen_weight,
                         progress=progress, should_cancel=should_cancel)
    else:
        res = newton_reference(obj, Z0, hs, options, progress=progress,
                               should_cancel=should_cancel)
    stats = {"energy_initial": e0, "energy": res.energy, "grad_norm": res.grad_norm,
             "iterations": res.iterations, "linear_iterations": res.linear_iterations,
             "stop_reason": res.reason, "solve_seconds": res.seconds,
             "terms": obj.terms(res.Z), "unknowns": hs.N}
    if res.block_vertices >= 0:
        stats["frozen_vertices"] = mesh.n_vertices - res.block_vertices
    return res.Z, stats


def interpolate_keyframes(mesh, keyframes, *, region=None, ratios=(1000.0, 1000.0),
                          method="cwf", guide_frames=None, progress=None, should_cancel=None,
                          solver="pcg", solver_options=None):
    """Interpolate CWF keyframes at arbitrary integer frames (paper §4).

    Parameters
    ----------
    mesh : TriMesh
    keyframes : list of core.cwf.Keyframe(frame, cwf) (≥ 2, distinct frames; sorted here)
    region : RegionLabels, (m,) face labels (0 fixed / 1 interface / 2 selected) or None.
        The edit region: it sets the g_ave active set and the kinetic weight w_v of
        A §2.6–2.7 (None: w ≡ 1, all vertices active with the reference's doubled area).
    ratios : (R_amp, R_kn)   spatial ratios (data.json spatial_ratio amp_ratio,
        knoppel_ratio), default 1000, 1000; each in (0, MAX_RATIO]
    method : 'cwf' (space-time solve), 'linear' (z̃ blended linearly, not renormalised:
        wrinkles fade and pop) or 'knoppel' (independent per-frame stripe solve on ω(t)
        with a(t): no temporal coherence)
    guide_frames : int or None   solve only this many frames (keyframes mapped to the
        nearest guide frame) and blend z̃ linearly in between (§4.1 "linear substepping");
        ω(t) and a(t) are still evaluated exactly at every frame
    progress : callable(fraction, message) or None   called per Newton iteration / frame
    should_cancel : callable() -> bool or None   polled per Newton and CG iteration;
        True raises :class:`core.errors.Cancelled`
    solver : 'pcg' (fast, default) or 'direct' (the reference's solver, SuperLU per
        iteration; slow, for comparison)
    solver_options : NewtonOptions, a dict of its fields, or None (defaults); its
        ``frozen_weight`` sets the preconditioner split of the 'pcg' solver

    Returns
    -------
    Sequence with frames f_0 .. f_last; ``stats`` holds seconds, iterations, energy, …
    """
    t0 = time.perf_counter()
    if method not in METHODS:
        raise CWFError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    if solver not in ("pcg", "direct"):
        raise CWFError(f"solver: expected 'pcg' or 'direct', got {solver!r}")
    options = _options(solver_options)
    kfs = _check_keyframes(mesh, keyframes)
    frames = np.array([k.frame for k in kfs], dtype=np.int64)
    if np.any(np.diff(frames) == 0):
        i = int(np.flatnonzero(np.diff(frames) == 0)[0])
        raise CWFError(f"keyframes: two keyframes at frame {frames[i]}")
    labels = _labels(mesh, region)
    track = KeyframeTrack(mesh, frames, [k.cwf.omega for k in kfs],
                          [k.cwf.amp for k in kfs], [k.cwf.z for k in kfs])
    amps = track.amplitudes()
    kno = track.knoppel_omega()
    omega = track.opt_omega(kno)
    ref = track.ref_omega()
    stats = {"method": method, "frames": int(track.n_frames), "keyframes": frames.tolist()}
    if method == "linear":
        Z = track.linear_z()
    elif method == "knoppel":
        Z = _knoppel_frames(mesh, track, ref, amps, progress, should_cancel)
    else:
        weights = kinetic_vertex_weights(mesh, labels)
        if guide_frames is None or int(guide_frames) >= track.n_frames:
            Z, st = _solve_cwf(mesh, track, labels, weights, ratios, progress, should_cancel,
                               solver, options)
        else:
            g = _guide_positions(frames, int(guide_frames))
            gtrack = KeyframeTrack(mesh, g, track.omega, track.amp, track.z)
            Zg, st = _solve_cwf(mesh, gtrack, labels, weights, ratios, progress,
                                should_cancel, solver, options)
            Z = _blend_guides(track, g, Zg)
            stats["guide_frames"] = int(guide_frames)
        stats.update(st)
        if guide_frames is not None:
            obj = SpaceTimeObjective(mesh, track, labels=labels, vertex_weight=weights,
                                     ratios=ratios, knoppel_omega=kno)
            stats["energy_full_frames"] = obj.energy(Z)
    stats["seconds"] = time.perf_counter() - t0
    if progress is not None:
        progress(1.0, f"interpolated {track.n_frames} frames")
    return Sequence(track.all_frames.copy(), omega, amps, Z, ref, stats)


def _blend_guides(track, g, Zg):
    """Linear blend of guide-frame z̃ onto every frame (§4.1): frame at local t of segment s
    sits at guide coordinate g_s + t (g_{s+1} − g_s)."""
    s, t = track.segment, track.local_t
    x = g[s] + t * (g[s + 1] - g[s])
    j = np.minimum(np.floor(x).astype(np.int64), Zg.shape[0] - 2)
    u = (x - j)[:, None]
    return (1.0 - u) * Zg[j] + u * Zg[j + 1]


def _knoppel_frames(mesh, track, omega, amps, progress, should_cancel):
    """Baseline: an independent stripe solve per inner frame on ω(t) with a(t)."""
    solver = StripeSolver(mesh)
    Z = track.linear_z()
    inner = np.flatnonzero(~track.is_key)
    for k, i in enumerate(inner):
        if should_cancel is not None and should_cancel():
            raise Cancelled("interpolation cancelled")
        Z[i] = unit_phase(solver.solve(omega[i], amps[i]))
        if progress is not None:
            progress((k + 1) / inner.size, f"stripe solve frame {track.all_frames[i]}")
    return Z


def interpolate_reference(data_json, *, method="cwf", guide_frames=None, progress=None,
                          should_cancel=None, solver="pcg", solver_options=None):
    """The reference pipeline on a data.json folder (A §4.2), without writing anything.

    ``data_json`` is a path or an already loaded :class:`core.io.ReferenceData`
    (:func:`core.io.load_reference` completes a missing zvals.txt by a stripe solve).
    The target keyframe comes from the tar_* files beside data.json when present
    (omega_tar.txt / zvals_tar.txt by default), else from the region edit
    (:func:`core.edit.edit_from_reference`).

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
                                solver_options=solver_options)
    return mesh, seq, ref
