"""The bake's per-frame safety and its report (numpy only, any thread).

:class:`FrameGuard` is applied where the heights of a frame are summed
(``Y = X + Σ_l s_l·a_l·P_l(φ_l)·N``): the fold-over limit (core.foldover) so that no fine
triangle turns inside out, optionally the collider limit (the wrinkles of a garment do not
push into a Collision object), and the quality meter (core.quality). Where nothing is
limited the heights pass through unchanged, so the positions are bit-identical to an
unguarded bake. :class:`BakeReport` is the frozen summary a bake returns: segments solved
and read from the cache, seconds, and the quality figures.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...core import foldover as _foldover
from ...core import quality as _quality


@dataclass(frozen=True)
class BakeReport:
    """What one bake did: ``solved`` / ``cached`` segments (over all layers), ``seconds``
    of the job, ``frames`` baked and ``quality`` (core.quality.QualityReport)."""
    solved: int = 0
    cached: int = 0
    seconds: float = 0.0
    frames: int = 0
    quality: object = field(default=None)

    def line(self):
        """The bake's one line for a terminal or a log."""
        q = "" if self.quality is None else "; " + self.quality.line()
        return (f"baked {self.frames} frame(s) in {self.seconds:.1f} s: {self.solved} "
                f"segment(s) solved, {self.cached} from the cache{q}")

    def __getattr__(self, name):          # report.flipped, report.jump, …: the quality's
        q = self.__dict__.get("quality")
        if q is not None and name in getattr(q, "__dataclass_fields__", {}):
            return getattr(q, name)
        raise AttributeError(name)


class Baked(tuple):
    """``(result object, BakeResult)`` of :func:`cwf_addon.bake.bake.bake_object`, with the
    bake's :class:`BakeReport` as ``report``."""

    def __new__(cls, ob, result):
        return tuple.__new__(cls, (ob, result))

    @property
    def report(self):
        return self[1].report


_LAST: dict = {}


def remember(name, report):
    """Keep the last bake's report of object ``name`` for the Bake panel."""
    if report is None:
        _LAST.pop(name, None)
    else:
        _LAST[name] = report


def last_report(name):
    """The last :class:`BakeReport` of object ``name`` in this session, or None."""
    return _LAST.get(name)


def segment_counts(stats):
    """(solved, cached) from the per-segment stats dicts of an interpolation: a segment
    from, to or between keyframes without wrinkles has nothing to solve and counts in
    neither (core.interpolation.segments.zero_segment_kind)."""
    segs = [s for s in (stats or []) if not s.get("zero_keyframes")]
    cached = sum(bool(s.get("cached", False)) for s in segs)
    return len(segs) - cached, cached


def amplitude_wavelength(mesh, cwf, scale):
    """The largest ``s·a/λ`` of one coarse frame (core.quality.amplitude_wavelength_ratio)."""
    return _quality.amplitude_wavelength_ratio(mesh.E, mesh.edge_lengths, cwf.omega, cwf.amp,
                                               scale)


def relative(amp):
    """(n,) ``amp / max amp`` (0 where the largest is 0): the factor of Follow Layer Below."""
    amp = np.asarray(amp, dtype=np.float64)
    top = float(amp.max()) if amp.size else 0.0
    return amp / top if top > 0 else np.zeros_like(amp)


def limited(mesh, up, X, N, h, enabled=True):
    """Heights ``h`` (n_f,) on the fine surface (X, N) of ``up`` (a core Upsampler of
    ``mesh``) limited so that no triangle flips (the preview's and the scrub's rule, as
    the bake's); ``h`` itself when nothing flips or ``enabled`` is False."""
    if not enabled:
        return h
    from . import cache
    key = (mesh.fingerprint, int(up.levels), ("foldover",))
    lim = cache.get(key, lambda: _foldover.FoldoverLimiter(up.F, np.asarray(up.V).shape[0]))
    return lim.limit(X, N, h)[0]


class FrameGuard:
    """Fold-over / collider limits and the quality meter of one bake (module docstring).

    Parameters
    ----------
    F : (m, 3) int fine triangles, n : int fine vertices
    foldover : bool   limit the heights so that no triangle flips
    collider : callable(i) -> (points (p, 3), normals (p, 3)) or None, per baked frame
        index i, in the wrinkle mesh's space; or None (no collider)
    margin : float   scene units the displaced points keep from the collider
    bounded : [(frame, regions, vertices)] keyframes whose Max Fold Height took effect
    """

    def __init__(self, F, n, foldover=True, collider=None, margin=0.0, bounded=()):
        self.foldover = bool(foldover)
        self.margin = float(margin)
        self.limiter = _foldover.FoldoverLimiter(F, n)
        self.collider = collider
        self.meter = _quality.QualityMeter(bounded)
        self._sdf = None

    def heights(self, i, frame, X, N, h, ratio=0.0):
        """The limited heights (n,) of baked frame ``i`` (scene ``frame``): ``h`` itself
        when nothing is limited. X, N : (n, 3) undisplaced fine positions and normals."""
        info = cinfo = None
        if self.collider is not None:
            got = self.collider(i)
            if got is not None:
                if self._sdf is None or self._sdf[0] is not got:   # a static collider:
                    self._sdf = (got, _foldover.points_sdf(*got))  # one search tree
                h, cinfo = _foldover.limit_inward(X, N, h, sdf=self._sdf[1],
                                                  margin=self.margin, limiter=self.limiter)
        if self.foldover:
            h, info = self.limiter.limit(X, N, h)
        else:                                  # measured all the same (the report)
            k = int(_foldover.flipped_faces(X, self.limiter.F, N, h).sum())
            info = _foldover.LimitInfo(flipped_before=k, flipped_after=k)
        self._last = h                         # heights: a turning normal is no jump
        self.meter.add(frame, self._last, ratio, info, cinfo)
        return h

    def repeat(self, frame, ratio=0.0):
        """Record a frame equal to the previous one (the bake reused its positions)."""
        self.meter.add(frame, self._last, ratio)

    def report(self):
        return self.meter.report()
