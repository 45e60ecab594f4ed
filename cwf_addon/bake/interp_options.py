"""Typed interpolation options of one wrinkle layer, and the segment solves they plan.

:class:`InterpOptions` is what a layer's bake hands to
:func:`cwf_addon.bake.segments.interpolate_range` (``LayerSpec.interp_options``): the
arguments of the space-time solve that every segment key hashes (:meth:`InterpOptions.key_kwargs`),
those of the run that never change a result (:meth:`InterpOptions.run_kwargs`, plus ``prune``,
``name`` and ``rate``), and the two ways of choosing each segment's edit region
(``edit_regions`` or one ``region_labels`` for every segment). The public entry points
(``api.bake_object(interp_options=...)``, ``bake.gather``) take a plain mapping with the
keyword names of ``core.interpolation.interpolate_keyframes`` (``region``, ``regions``, …);
:meth:`InterpOptions.from_mapping` reads it once.

:class:`SegmentTask` is one segment solve of ``core.interpolation.solve_segment`` as the bake
and the farm list it (:func:`cwf_addon.bake.segments.segment_tasks_of`); :meth:`SegmentTask.kwargs`
gives the core's keyword arguments. Both are numpy only (no bpy).
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from ... import core

DEFAULT_RATIOS = (1000.0, 1000.0)
"""``ratios`` of ``core.interpolation.interpolate_keyframes`` when none is given."""

_ALIASES = {"region": "region_labels", "regions": "edit_regions"}
"""Keyword names of the mapping form (the core's) -> field names of :class:`InterpOptions`."""


@dataclass(frozen=True, eq=False)
class InterpOptions:
    """The interpolation options of one layer (frozen: ``dataclasses.replace`` to change one).

    Segment plan
        edit_regions : tuple of core.regions.Region   each segment's edit region is the part
            of them where its two keyframes differ (``changed_region_labels``); () = global
        region_labels : RegionLabels, (m,) face labels or None   one edit region for every
            segment (e.g. the reference data's seed face + rings); when given, it wins over
            ``edit_regions``
        every : int >= 1   Solve Every N Frames (each segment's guide-frame count)
    Solve (hashed by every segment key)
        ratios : (R_amp, R_kn);  method : 'cwf' | 'linear' | 'knoppel';  solver : 'pcg' |
        'direct';  solver_options : NewtonOptions, a dict of its fields or None (exact stops);
        resolution : bool   resolution-independent ratios
    Run (never change a result)
        cache : segment cache folder or None;  parallel : core.interpolation.solve_segments
        mode or None (:data:`cwf_addon.bake.segments.PARALLEL`);  workers : int or None
        prune : bool   trim the cache folder to its budget afterwards
        name : str or None   the key the result is remembered under (scrub, stats)
        rate : float or None   rate limit of the interpolated amplitudes (generated layers)
    """
    edit_regions: tuple = ()
    region_labels: object = None
    every: int = 1
    ratios: tuple = DEFAULT_RATIOS
    method: str = "cwf"
    solver: str = "pcg"
    solver_options: object = None
    resolution: bool = False
    cache: object = None
    parallel: str | None = None
    workers: int | None = None
    prune: bool = True
    name: str | None = None
    rate: float | None = None

    @classmethod
    def from_mapping(cls, options):
        """InterpOptions from a mapping with the core's keyword names (``region`` for
        :attr:`region_labels`, ``regions`` for :attr:`edit_regions`) or the field names; a
        given ``region`` (even None: one global edit) leaves no edit regions. Unknown keys
        are refused by name."""
        names = {f.name for f in fields(cls)}
        values = {}
        for key, value in options.items():
            name = _ALIASES.get(key, key)
            if name not in names:
                known = ", ".join(sorted(names | set(_ALIASES)))
                raise core.CWFError(f"interp_options: unknown option {key!r} (known: {known})")
            values[name] = value
        if "region_labels" in values:
            values["edit_regions"] = ()
        values["edit_regions"] = tuple(values.get("edit_regions") or ())
        return cls(**values)

    @classmethod
    def of(cls, options):
        """``options`` as InterpOptions: itself, :meth:`from_mapping` of a mapping, or the
        defaults for None."""
        if options is None:
            return cls()
        if isinstance(options, cls):
            return options
        if isinstance(options, Mapping):
            return cls.from_mapping(options)
        raise core.CWFError(f"interp_options: expected a mapping, got {type(options).__name__}")

    def key_kwargs(self):
        """Keyword arguments of ``core.interpolation.segment_key`` / ``segment_tasks`` /
        ``interpolate_keyframes`` that the segment keys hash (``region`` and
        ``guide_frames`` come per segment from the plan)."""
        return {"ratios": self.ratios, "method": self.method, "solver": self.solver,
                "solver_options": self.solver_options, "resolution": self.resolution}

    def run_kwargs(self, parallel):
        """Keyword arguments of ``core.interpolation.interpolate_keyframes`` that do not change
        a result: the cache, the concurrency mode (``parallel`` when none is set) and the
        worker count."""
        return {"cache": self.cache,
                "parallel": parallel if self.parallel is None else self.parallel,
                "workers": self.workers}


@dataclass(frozen=True, eq=False)
class SegmentTask:
    """One segment solve (``core.interpolation.solve_segment``): keyframes ``kf_a`` → ``kf_b``
    (core.cwf.Keyframe), this segment's ``region_labels`` (RegionLabels or None), its
    ``guide_frames`` (int or None: every frame), the solve options of :class:`InterpOptions`
    and the kinetic ``weights`` precomputed for its region (or None)."""
    kf_a: object
    kf_b: object
    region_labels: object = None
    ratios: tuple = DEFAULT_RATIOS
    method: str = "cwf"
    guide_frames: int | None = None
    solver: str = "pcg"
    solver_options: object = None
    resolution: bool = False
    weights: object = None

    @classmethod
    def from_core(cls, task):
        """SegmentTask from one keyword dict of ``core.interpolation.segment_tasks``."""
        task = dict(task)
        return cls(region_labels=task.pop("region", None), **task)

    @property
    def frames(self):
        """(K_s,) int64 frames of the segment, both keyframes included."""
        return np.arange(self.kf_a.frame, self.kf_b.frame + 1, dtype=np.int64)

    def key_kwargs(self):
        """Keyword arguments of ``core.interpolation.segment_key`` (mesh apart)."""
        return {"kf_a": self.kf_a, "kf_b": self.kf_b, "region": self.region_labels,
                "ratios": self.ratios, "method": self.method,
                "guide_frames": self.guide_frames, "solver": self.solver,
                "solver_options": self.solver_options, "resolution": self.resolution}

    def kwargs(self):
        """Keyword arguments of ``core.interpolation.solve_segment`` (mesh apart)."""
        return dict(self.key_kwargs(), weights=self.weights)
