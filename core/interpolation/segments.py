"""One segment of the interpolation: the space-time problem between two consecutive keyframes.

The objective of :mod:`.objective` is a sum over segments whose variables never meet: the
free frames of segment s couple only to each other and to the two fixed keyframes f_s and
f_{s+1}, and every per-segment quantity (g_bd,s, g_ave,s, dt_s, the guide-frame positions)
is defined from those two keyframes alone. So the joint minimiser is the list of the
per-segment minimisers, and a segment is the unit of work: solved on its own
(:func:`solve_segment`), identified by a content hash (:func:`segment_key`), cached
(:mod:`.segment_cache`) and solved in parallel with the others (:mod:`.parallel`).

Each segment carries its own edit region (the kinetic weight w_v of A §2.7 and the g_ave
active set): :func:`changed_region_labels` picks, from a list of regions, those where the
two keyframes differ.
"""
from __future__ import annotations

import hashlib
import time
from collections.abc import Mapping
from dataclasses import fields

import numpy as np

from ..cwf import Keyframe, unit_phase
from ..errors import CWFError
from ..regions import RegionLabels, labels_from_regions
from ..stripes import StripeSolver
from .live_islands import solved_vertices
from .newton import newton_pcg, newton_reference
from .objective import SpaceTimeObjective
from .omega_interp import KeyframeTrack
from .options import NewtonOptions
from .resolution import resolution_ratios, resolution_scale
from .weights import kinetic_vertex_weights

__all__ = ["solve_segment", "segment_key", "changed_region_labels", "SegmentSolution",
           "SEGMENT_KEY_VERSION", "METHODS", "is_zero_keyframe", "zero_segment_kind",
           "as_region_labels", "as_newton_options"]

METHODS = ("cwf", "linear", "knoppel")
SEGMENT_KEY_VERSION = b"cwf-segment-v3"
"""Changes whenever the solver's result for the same inputs may change (cache invalidation).
v2: resolution=True scales the energy; v3: islands without a wave are held at the
keyframes' blend (:mod:`.live_islands`)."""


class SegmentSolution:
    """The z̃ of one segment's frames f_a .. f_b (keyframe rows exact) and its statistics.

    Attributes
    ----------
    frames : (K_s,) int64     f_a .. f_b
    z : (K_s, n) complex128   unit fields z̃ (not renormalised)
    stats : dict              energy, iterations, … of this segment (JSON-able values)
    """

    def __init__(self, frames, z, stats):
        self.frames = np.asarray(frames, dtype=np.int64)
        self.z = np.asarray(z, dtype=np.complex128)
        self.stats = dict(stats)


def as_region_labels(mesh, region):
    """``region`` (None, RegionLabels or (m,) face labels) as RegionLabels of mesh, or None."""
    if region is None:
        return None
    if isinstance(region, RegionLabels):
        if region.face_labels.shape != (mesh.n_faces,):
            raise CWFError(f"region: labels for {region.face_labels.size} faces, mesh has "
                           f"{mesh.n_faces}")
        return region
    return RegionLabels(mesh, region)


def as_newton_options(solver_options):
    """``solver_options`` (None, NewtonOptions or a mapping of its fields) as NewtonOptions."""
    if solver_options is None:
        return NewtonOptions()
    if isinstance(solver_options, NewtonOptions):
        return solver_options
    if isinstance(solver_options, Mapping):
        return NewtonOptions.from_mapping(solver_options)
    raise CWFError(f"solver_options: expected a NewtonOptions or a dict, got "
                   f"{type(solver_options).__name__}")


def _segment_track(mesh, kf_a, kf_b):
    for name, k in (("kf_a", kf_a), ("kf_b", kf_b)):
        if not isinstance(k, Keyframe):
            raise CWFError(f"{name}: expected a core.cwf.Keyframe(frame, cwf), got "
                           f"{type(k).__name__}")
    if not kf_b.frame > kf_a.frame:
        raise CWFError(f"kf_b: frame {kf_b.frame} must be after kf_a's frame {kf_a.frame}")
    return KeyframeTrack(mesh, [kf_a.frame, kf_b.frame], [kf_a.cwf.omega, kf_b.cwf.omega],
                         [kf_a.cwf.amp, kf_b.cwf.amp], [kf_a.cwf.z, kf_b.cwf.z])


def solve_segment(mesh, kf_a, kf_b, *, region=None, ratios=(1000.0, 1000.0), method="cwf",
                  guide_frames=None, solver="pcg", solver_options=None, resolution=False,
                  weights=None, progress=None, should_cancel=None):
    """z̃ on every frame of one segment f_a .. f_b (paper §4; objective of :mod:`.objective`).

    Parameters
    ----------
    mesh : TriMesh
    kf_a, kf_b : core.cwf.Keyframe   the segment's keyframes (validated CWFs), f_a < f_b
    region : RegionLabels, (m,) face labels or None   this segment's edit region (A §2.6–2.7)
    ratios : (R_amp, R_kn)
    method : 'cwf' | 'linear' | 'knoppel'   (see :func:`.interpolate.interpolate_keyframes`)
    guide_frames : int or None   solve only this many frames of the segment (2 .. K_s, the
        two keyframes included) and blend z̃ linearly between them (§4.1)
    solver : 'pcg' | 'direct';  solver_options : NewtonOptions, dict or None
    resolution : bool   scale R_kn by :func:`.resolution.resolution_ratios` and the objective
        by :func:`.resolution.resolution_scale` (resolution- and scale-independent motion;
        False = the reference's literal objective)
    weights : (n,) float or None   the kinetic weight w_v precomputed for ``region``
    progress(fraction, message), should_cancel() : job callbacks

    Returns
    -------
    SegmentSolution with K_s = f_b − f_a + 1 frames
    """
    if method not in METHODS:
        raise CWFError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    if solver not in ("pcg", "direct"):
        raise CWFError(f"solver: expected 'pcg' or 'direct', got {solver!r}")
    t0 = time.perf_counter()
    options = as_newton_options(solver_options)
    track = _segment_track(mesh, kf_a, kf_b)
    K = track.n_frames
    stats = {"method": method, "frames": int(K), "keyframes": [kf_a.frame, kf_b.frame]}
    kind = zero_segment_kind(kf_a, kf_b)
    if kind is not None:
        stats.update(zero_keyframes=kind, iterations=0, linear_iterations=0)
        stats["seconds"] = time.perf_counter() - t0
        return SegmentSolution(track.all_frames, zero_segment_z(track, kind), stats)
    if method == "linear":
        Z = track.linear_z()
    elif method == "knoppel":
        Z = _knoppel_frames(mesh, track, progress, should_cancel)
    else:
        labels = as_region_labels(mesh, region)
        w = kinetic_vertex_weights(mesh, labels) if weights is None else np.asarray(weights)
        scale = 1.0
        if resolution:
            ratios, scale = resolution_ratios(mesh, ratios), resolution_scale(mesh)
        stats["ratios"] = [float(ratios[0]), float(ratios[1])]
        stats["energy_scale"] = scale
        if guide_frames is None or int(guide_frames) >= K:
            Z, st = _solve_cwf(mesh, track, labels, w, ratios, scale, progress,
                               should_cancel, solver, options)
        else:
            n = int(guide_frames)
            if n < 2:
                raise CWFError(f"guide_frames: expected 2 .. {K} (the segment's frame count), "
                               f"got {n}")
            gtrack = KeyframeTrack(mesh, [0, n - 1], track.omega, track.amp, track.z)
            Zg, st = _solve_cwf(mesh, gtrack, labels, w, ratios, scale, progress,
                                should_cancel, solver, options)
            x = track.local_t * (n - 1)
            j = np.minimum(np.floor(x).astype(np.int64), n - 2)
            u = (x - j)[:, None]
            Z = (1.0 - u) * Zg[j] + u * Zg[j + 1]
            st["guide_frames"] = n
            obj = SpaceTimeObjective(mesh, track, labels=labels, vertex_weight=w, ratios=ratios,
                                     energy_scale=scale)
            st["energy_full_frames"] = obj.energy(Z)
        stats.update(st)
    stats["seconds"] = time.perf_counter() - t0
    return SegmentSolution(track.all_frames, Z, stats)


def _solve_cwf(mesh, track, labels, weights, ratios, scale, progress, should_cancel, solver,
               options):
    obj = SpaceTimeObjective(mesh, track, labels=labels, vertex_weight=weights, ratios=ratios,
                             energy_scale=scale)
    Z0 = track.linear_z()
    e0 = obj.energy(Z0)
    var = solved_vertices(mesh, obj.kappa)      # islands without a wave are held at Z0
    hs = obj.hessian_structure(var)
    block = weights <= options.frozen_weight
    if solver == "pcg":
        res = newton_pcg(obj, Z0, hs, options, active=block if var is None else block[var],
                         progress=progress, should_cancel=should_cancel)
    else:
        res = newton_reference(obj, Z0, hs, options, progress=progress,
                               should_cancel=should_cancel)
    stats = {"energy_initial": e0, "energy": res.energy, "grad_norm": res.grad_norm,
             "iterations": res.iterations, "linear_iterations": res.linear_iterations,
             "stop_reason": res.reason, "solve_seconds": res.seconds,
             "terms": obj.terms(res.Z), "unknowns": hs.N}
    if res.block_vertices >= 0:
        stats["frozen_vertices"] = hs.q - res.block_vertices
    if var is not None:
        stats["held_vertices"] = mesh.n_vertices - hs.q
    return res.Z, stats


def _knoppel_frames(mesh, track, progress, should_cancel):
    """Baseline: an independent stripe solve per inner frame on ω(t) with a(t)."""
    from ..errors import Cancelled
    solver = StripeSolver(mesh)
    Z = track.linear_z()
    omega, amps = track.ref_omega(), track.amplitudes()
    inner = np.flatnonzero(~track.is_key)
    for k, i in enumerate(inner):
        if should_cancel is not None and should_cancel():
            raise Cancelled("interpolation cancelled")
        Z[i] = unit_phase(solver.solve(omega[i], amps[i]))
        if progress is not None:
            progress((k + 1) / inner.size, f"stripe solve frame {track.all_frames[i]}")
    return Z


# ------------------------------------------------------------------ zero keyframes
def is_zero_keyframe(kf):
    """True when the keyframe has no wrinkles: its amplitude is 0 at every vertex."""
    return not np.any(np.asarray(kf.cwf.amp))


def zero_segment_kind(kf_a, kf_b):
    """'rest' (both keyframes without wrinkles), 'grow' (the first without), 'fade' (the
    second without) or None (both wrinkled: the space-time solve)."""
    za, zb = is_zero_keyframe(kf_a), is_zero_keyframe(kf_b)
    if za and zb:
        return "rest"
    return "grow" if za else ("fade" if zb else None)


def zero_segment_z(track, kind):
    """(K_s, n) z̃ of a segment with a zero keyframe, nothing solved.

    a(t) is linear, so it is exactly 0 on a 'rest' segment (z̃ blended linearly: nothing
    moves) and grows from / fades to 0 on 'grow' / 'fade' ones, where every inner frame
    keeps the wrinkled keyframe's z̃ (its phase, with its ω: the wrinkles grow in place).
    The keyframe rows hold the keyframes' own z̃."""
    if kind == "rest":
        return track.linear_z()
    src = track.z[1] if kind == "grow" else track.z[0]
    Z = np.repeat(src[None, :], track.n_frames, axis=0)
    Z[0], Z[-1] = track.z[0], track.z[1]
    return Z


# ------------------------------------------------------------------ the region of an edit
def changed_region_labels(mesh, kf_a, kf_b, regions, rtol=1e-9):
    """The edit region of one segment: the regions where its two keyframes differ.

    A vertex changes when a·z̃ or a differs by more than ``rtol``·max|a z̃| (or an edge at
    it changes ω by more than ``rtol``·max|ω|). The segment's region is the union
    (:func:`core.regions.labels_from_regions`) of the regions whose selected or interface
    faces hold a changed vertex; None (a global edit: w ≡ 1, every vertex active) when a
    changed vertex lies outside every region, or when nothing changes.

    Parameters
    ----------
    mesh : TriMesh
    kf_a, kf_b : core.cwf.Keyframe
    regions : list of core.regions.Region
    rtol : float   relative change threshold

    Returns
    -------
    RegionLabels or None
    """
    a, b = kf_a.cwf, kf_b.cwf
    za, zb = np.asarray(a.amp) * np.asarray(a.z), np.asarray(b.amp) * np.asarray(b.z)
    scale = max(np.abs(za).max(), np.abs(zb).max(), 1e-300)
    changed = (np.abs(za - zb) > rtol * scale) | (np.abs(np.asarray(a.amp) - b.amp) >
                                                  rtol * scale)
    dw = np.abs(np.asarray(a.omega) - b.omega)
    wscale = max(np.abs(a.omega).max(), np.abs(b.omega).max(), 1e-300)
    E = mesh.E[dw > rtol * wscale]
    changed[E.ravel()] = True
    if not changed.any():
        return None
    touched, covered = [], np.zeros(mesh.n_vertices, dtype=bool)
    for r in regions:
        faces = np.asarray(r.selected) | np.asarray(r.interface)
        verts = np.zeros(mesh.n_vertices, dtype=bool)
        verts[mesh.F[faces].ravel()] = True
        if np.any(verts & changed):
            touched.append(r)
            covered |= verts
    if not touched or np.any(changed & ~covered):
        return None
    return labels_from_regions(mesh, touched)


# ------------------------------------------------------------------ content hash
def _put(h, name, x, dtype):
    """Hash a name, the shape and the canonical little-endian bytes of an array."""
    a = np.ascontiguousarray(np.asarray(x), dtype=np.dtype(dtype).newbyteorder("<"))
    h.update(f"{name}:{np.dtype(dtype).str}:{a.shape}".encode())
    h.update(a.tobytes())


def segment_key(mesh, kf_a, kf_b, *, region=None, ratios=(1000.0, 1000.0), method="cwf",
                guide_frames=None, solver="pcg", solver_options=None, resolution=False):
    """Content hash (hex sha256) of everything that determines :func:`solve_segment`'s result.

    Hashed: :data:`SEGMENT_KEY_VERSION`, the mesh (positions float64, faces int64), both
    keyframes (frame, ω, a, z̃), the ratios, the region's face labels, the method, guide
    frames, solver and every :class:`NewtonOptions` field, the resolution flag. Arrays are
    hashed as canonical little-endian bytes with their shapes, so the key is the same across
    processes, platforms and numpy versions.

    Returns
    -------
    str   64 hex digits
    """
    h = hashlib.sha256(SEGMENT_KEY_VERSION)
    _put(h, "V", mesh.V, np.float64)
    _put(h, "F", mesh.F, np.int64)
    for name, k in (("a", kf_a), ("b", kf_b)):
        _put(h, name + ".frame", k.frame, np.int64)
        _put(h, name + ".omega", k.cwf.omega, np.float64)
        _put(h, name + ".amp", k.cwf.amp, np.float64)
        _put(h, name + ".z", k.cwf.z, np.complex128)
    _put(h, "ratios", [float(r) for r in ratios], np.float64)
    labels = as_region_labels(mesh, region)
    if labels is None:
        h.update(b"region:none")
    else:
        _put(h, "region", labels.face_labels, np.int8)
    opts = as_newton_options(solver_options)
    text = [f"method={method}", f"guide={None if guide_frames is None else int(guide_frames)}",
            f"solver={solver}", f"resolution={bool(resolution)}"]
    text += [f"{f.name}={getattr(opts, f.name)!r}" for f in fields(opts)]
    h.update(";".join(text).encode())
    return h.hexdigest()
