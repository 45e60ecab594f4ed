"""Quality figures of a baked wrinkle animation (pure numpy), measured while it is baked.

Per frame the bake hands :class:`QualityMeter` the fine heights ``h_i`` along the normals
(``(n,)``, any float dtype; or displacement vectors ``(n, 3)``), the largest amplitude/wavelength ratio of the frame's wrinkle
field (:func:`amplitude_wavelength_ratio`) and what the limiters did
(:class:`core.foldover.LimitInfo`). :meth:`QualityMeter.report` gives a frozen
:class:`QualityReport`:

* ``amplitude_wavelength``: largest ``s·a/λ`` over the frames (a wave taller than about a
  quarter of its wavelength reads as a fin or a bead, not a wrinkle);
* ``flipped`` / ``fixed``: fine triangles still inside out after the limiter, and those it
  turned back, summed over the frames;
* ``jump`` and ``jump_frame``: the largest change of the height of one fine vertex
  between consecutive frames, relative to the largest height of the whole bake, and the
  frame it arrives at (a pop or a flicker reads as ≳ 0.5; :mod:`core.jump`'s figure with
  the largest |h| for the amplitude);
* ``limited_regions`` / ``limited_vertices``: patches and vertices whose height a limit
  (fold-over or collider) reduced, at the worst frame;
* ``bound_keyframes`` / ``bound_regions`` / ``bound_vertices`` / ``bound_frame``: keyframes
  whose amplitude the fold-height bound (:mod:`core.amplitude_bound`) lowered, and the
  patches and vertices of the most bounded one, with its frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["QualityReport", "QualityMeter", "amplitude_wavelength_ratio"]


def amplitude_wavelength_ratio(E, lengths, omega, amp, scale=1.0):
    """Largest ``scale · a / λ`` over the edges (float; 0 for no wrinkles).

    Along edge e the local wavelength is ``λ = 2π ℓ_e / |ω_e|`` at best (the edge along the
    wave), so ``a/λ ≈ ½(a_i + a_j)·|ω_e| / (2π ℓ_e)``; the largest over the edges picks the
    edges along the waves.

    E : (e, 2) int, lengths : (e,) float > 0 (scene units), omega : (e,) radians,
    amp : (n,) scene units, scale : displacement scale s
    """
    E = np.asarray(E)
    if E.shape[0] == 0:
        return 0.0
    a = np.asarray(amp, dtype=np.float64)
    l = np.asarray(lengths, dtype=np.float64)
    w = np.abs(np.asarray(omega, dtype=np.float64))
    with np.errstate(divide="ignore", invalid="ignore"):
        r = 0.5 * (a[E[:, 0]] + a[E[:, 1]]) * w / (2.0 * np.pi * l)
    r = r[np.isfinite(r)]
    return float(abs(scale) * r.max()) if r.size else 0.0


@dataclass(frozen=True)
class QualityReport:
    """The quality figures of one bake (module docstring). Numbers are plain Python."""
    frames: int = 0
    amplitude_wavelength: float = 0.0
    flipped: int = 0
    fixed: int = 0
    jump: float = 0.0
    jump_frame: int | None = None
    max_displacement: float = 0.0
    limited_regions: int = 0
    limited_vertices: int = 0
    collider_limited: int = 0
    bound_keyframes: int = 0
    bound_regions: int = 0
    bound_vertices: int = 0
    bound_frame: int | None = None

    def line(self):
        """One line for a log or a terminal."""
        jf = "" if self.jump_frame is None else f" at frame {self.jump_frame}"
        out = (f"amplitude/wavelength {self.amplitude_wavelength:.3f}, flipped triangles "
               f"{self.flipped} ({self.fixed} fixed by the limiter), largest frame jump "
               f"{self.jump:.2f}× the largest displacement{jf}, limited regions "
               f"{self.limited_regions} ({self.limited_vertices} vertices)")
        if self.collider_limited:
            out += f", {self.collider_limited} vertices held outside the collider"
        if self.bound_keyframes:
            out += (f", fold-height bound in {self.bound_keyframes} keyframe(s) (up to "
                    f"{self.bound_regions} regions, {self.bound_vertices} vertices, at "
                    f"frame {self.bound_frame})")
        return out

    def as_dict(self):
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


class QualityMeter:
    """Accumulates :class:`QualityReport` over the frames of a bake, in frame order.

    Keeps one frame's displacement (float32) for the jump: O(n) memory, one vectorised pass
    per frame."""

    def __init__(self, bounded=()):
        """bounded : [(frame, regions, vertices)] of the keyframes the fold-height bound
        lowered (what the bake's layers read)."""
        self._bounded = [tuple(int(x) for x in b) for b in bounded if b[2] > 0]
        self._prev = None
        self._frames = 0
        self._ratio = 0.0
        self._flipped = self._fixed = 0
        self._jump = 0.0
        self._jump_frame = None
        self._dmax = 0.0
        self._regions = self._limited = self._collider = 0

    def add(self, frame, displacement, ratio=0.0, info=None, collider=None):
        """Record one frame.

        frame : int, displacement : (n,) heights ``h`` along the normals (what the bake
            passes: a turning normal of a deforming base is not a jump of the wrinkles, the
            figure of :func:`core.jump.largest_jump`) or (n, 3) vectors ``h·N`` (scene units),
        ratio : :func:`amplitude_wavelength_ratio` of the frame, info / collider :
        :class:`core.foldover.LimitInfo` of the fold-over / collider limit, or None
        """
        D = np.asarray(displacement, dtype=np.float32)
        D = D[:, None] if D.ndim == 1 else D
        m = float(np.sqrt(np.max(np.einsum("ij,ij->i", D, D)))) if D.size else 0.0
        self._dmax = max(self._dmax, m)
        if self._prev is not None and self._prev.shape == D.shape:
            d = D - self._prev
            j = float(np.sqrt(np.max(np.einsum("ij,ij->i", d, d)))) if d.size else 0.0
            if j > self._jump:
                self._jump, self._jump_frame = j, int(frame)
        self._prev = D
        self._frames += 1
        self._ratio = max(self._ratio, float(ratio))
        if info is not None:
            self._flipped += info.flipped_after
            self._fixed += info.flipped_before - info.flipped_after
            if info.limited_vertices > self._limited:
                self._regions, self._limited = info.regions, info.limited_vertices
        if collider is not None:
            self._collider = max(self._collider, collider.limited_vertices)

    def report(self):
        """The :class:`QualityReport` of the frames added so far."""
        rel = self._jump / self._dmax if self._dmax > 0 else 0.0
        worst = max(self._bounded, key=lambda b: (b[2], -b[0]), default=(None, 0, 0))
        return QualityReport(frames=self._frames, amplitude_wavelength=self._ratio,
                             flipped=self._flipped, fixed=self._fixed, jump=rel,
                             jump_frame=self._jump_frame if rel > 0 else None,
                             max_displacement=self._dmax, limited_regions=self._regions,
                             limited_vertices=self._limited,
                             collider_limited=self._collider,
                             bound_keyframes=len(self._bounded), bound_frame=worst[0],
                             bound_regions=worst[1], bound_vertices=worst[2])
