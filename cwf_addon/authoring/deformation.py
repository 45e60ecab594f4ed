"""Wrinkle keyframes generated from the animation of the base.

The evaluated base (armature, Simple Deform, lattice, shape keys, …: every deforming
modifier, sampled as the bake samples it, :func:`sample_positions`) is compared per
sampled frame with its rest shape by :mod:`core.deformation`: wrinkles where the surface
compresses, wave vector along the compression, the artist's wavelength on the deformed
surface, amplitude from the length-preserving relation or constant, each keyframe seeded
from the one before so the space-time interpolation carries the phase between them.

The results are keyframes of kind ``'DEFORMATION'``: ordinary bases for the bake (an EDIT
keyframe after one edits it, see :mod:`cwf_addon.authoring.planners`), one timeline marker each.
Every generated keyframe remembers the settings of its run (ID property ``_deformation``
on the item), so :func:`regenerate` re-runs them when the animation changed.

Three steps, like the bake (:mod:`cwf_addon.bake.bake`), so a cancel or an error changes
nothing:

1. :func:`gather` (main thread): rest mesh, the evaluated positions at the sampled frames
   (current frame restored), vertex-group factors, the seed keyframe before the range;
2. :func:`compute` (any thread, numpy only): the keyframe frames placed where the strain
   changes (``adaptive``: every frame is sampled, ``step`` is the largest gap), then
   :func:`core.deformation.keyframes_from_deformation`;
3. :func:`apply` (main thread): validates every result first, then replaces only the
   DEFORMATION keyframes inside each run's range; keyframes of other kinds are kept (a
   sampled frame that holds one is skipped), markers are synced.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ... import core
from ...core import deformation as core_deformation
from ...core.amplitude_bound import limited_patches
from ..mesh import bridge
from ..data import storage
from .fold_bound import set_bound
from .markers import scene_or_context, sync_markers

MAX_FOLD_HEIGHT = core_deformation.MAX_FOLD_HEIGHT
"""Default largest fold height, × the wavelength (:mod:`core.amplitude_bound`)."""

KIND = 'DEFORMATION'
SETTINGS_KEY = "_deformation"
AMPLITUDE_MODES = ('LENGTH', 'CONSTANT')
VERTEX_GROUP_MODES = ('AMPLITUDE', 'WAVELENGTH', 'BOTH')


# ---------------------------------------------------------------- settings (bpy-free)
@dataclass(frozen=True)
class DeformationSettings:
    """One generation run, resolved (no sentinels left).

    frame_start, frame_end : int   inclusive range of sampled frames
    step : int >= 1                frames between generated keyframes (the end is sampled too)
    wavelength : float > 0         λ on the deformed surface, scene units
    vertex_group : str             '' for none; weights w in [0, 1]
    vertex_group_mode : 'AMPLITUDE' (a·w) | 'WAVELENGTH' (λ·(1 + (f − 1)w)) | 'BOTH'
    wavelength_factor : float > 0  f of the wavelength mode
    amplitude_mode : 'LENGTH' (length-preserving, :mod:`core.wrinkle_amplitude`) | 'CONSTANT'
    amplitude : float >= 0         the constant amplitude; the cap of 'LENGTH' (0: none)
    max_fold_height : float >= 0   the largest fold, × the wavelength, applied smoothly
                                   (:mod:`core.amplitude_bound`; 0: unbounded)
    adaptive : bool                keyframes where the strain changes (``step`` the largest
                                   gap) instead of every ``step`` frames
    """
    frame_start: int
    frame_end: int
    step: int = 5
    wavelength: float = 0.05
    vertex_group: str = ""
    vertex_group_mode: str = 'AMPLITUDE'
    wavelength_factor: float = 2.0
    amplitude_mode: str = 'LENGTH'
    amplitude: float = 0.0
    max_fold_height: float = MAX_FOLD_HEIGHT
    adaptive: bool = True

    def __post_init__(self):
        for name in ("frame_start", "frame_end", "step"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise core.CWFError(f"{name}: expected an integer, got {v!r}")
        if self.frame_end < self.frame_start:
            raise core.CWFError(f"frame_end: expected >= frame_start {self.frame_start}, "
                                 f"got {self.frame_end}")
        if self.step < 1:
            raise core.CWFError(f"step: expected an integer >= 1, got {self.step}")
        for name, lo_open in (("wavelength", True), ("wavelength_factor", True),
                              ("amplitude", False), ("max_fold_height", False)):
            v = getattr(self, name)
            ok = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) \
                and np.isfinite(v) and (v > 0 if lo_open else v >= 0)
            if not ok:
                raise core.CWFError(f"{name}: expected a finite number {'>' if lo_open else '>='}"
                                     f" 0, got {v!r}")
        if self.amplitude > core.io.MAX_AMPLITUDE:
            raise core.CWFError(f"amplitude: {self.amplitude:.3g} is more than the largest "
                                 f"amplitude a keyframe can store ({core.io.MAX_AMPLITUDE:g})")
        if not isinstance(self.adaptive, (bool, np.bool_)):
            raise core.CWFError(f"adaptive: expected True or False, got {self.adaptive!r}")
        if self.vertex_group_mode not in VERTEX_GROUP_MODES:
            raise core.CWFError(f"vertex_group_mode: expected one of "
                                 f"{', '.join(VERTEX_GROUP_MODES)}, got {self.vertex_group_mode!r}")
        if self.amplitude_mode not in AMPLITUDE_MODES:
            raise core.CWFError(f"amplitude_mode: expected one of {', '.join(AMPLITUDE_MODES)}, "
                                 f"got {self.amplitude_mode!r}")
        if self.amplitude_mode == 'CONSTANT' and self.amplitude <= 0:
            raise core.CWFError(f"amplitude: expected > 0 for amplitude_mode 'CONSTANT', "
                                 f"got {self.amplitude!r}")

    def n_sampled(self):
        """Number of frames :meth:`frames` returns (computed without allocating them)."""
        span = self.frame_end - self.frame_start
        return span + 1 if self.adaptive else span // self.step + 1 + (span % self.step > 0)

    def frames(self):
        """(k,) int64 sampled frames: every frame of the range (adaptive), or frame_start,
        frame_start + step, …, and frame_end."""
        fr = np.arange(self.frame_start, self.frame_end + 1, 1 if self.adaptive else self.step,
                       dtype=np.int64)
        return fr if fr[-1] == self.frame_end else np.append(fr, np.int64(self.frame_end))

    def as_dict(self):
        return asdict(self)

    @classmethod
    def from_dict(cls, d):
        names = cls.__dataclass_fields__
        kw = {k: (str(v) if isinstance(v, str) else v.item() if hasattr(v, "item") else v)
              for k, v in dict(d).items() if k in names}
        if "adaptive" in kw:                 # ID properties store booleans as integers
            kw["adaptive"] = bool(kw["adaptive"])
        else:                                # a run stored before the option: every step
            kw["adaptive"] = False
        return cls(**kw)


def vertex_group_factors(weights, mode, factor):
    """(mask (n,) or None, wavelength_scale (n,) or None) from vertex-group weights in [0, 1].

    'AMPLITUDE': mask = w; 'WAVELENGTH': scale = 1 + (factor − 1)·w (weight 0 keeps λ,
    weight 1 gives factor·λ); 'BOTH': both. ``weights`` None gives (None, None)."""
    if weights is None:
        return None, None
    w = np.clip(np.asarray(weights, np.float64), 0.0, 1.0)
    mask = w if mode in ('AMPLITUDE', 'BOTH') else None
    scale = 1.0 + (float(factor) - 1.0) * w if mode in ('WAVELENGTH', 'BOTH') else None
    return mask, scale


def resolve_settings(obj, scene, frame_start=None, frame_end=None, step=5, wavelength=None,
                     vertex_group="", vertex_group_mode='AMPLITUDE', wavelength_factor=2.0,
                     amplitude_mode='LENGTH', amplitude=None, max_fold_height=MAX_FOLD_HEIGHT,
                     adaptive=True):
    """:class:`DeformationSettings` with the defaults filled in: frames None (or < 0 from
    the operator) → the scene's range; wavelength None/0 → the active layer's wavelength;
    amplitude None → its amplitude for 'CONSTANT', no cap for 'LENGTH'; amplitude
    mode names are case-insensitive ('length' as in the core)."""
    s = storage.layer_of(obj)
    fs = scene.frame_start if frame_start is None else int(frame_start)
    fe = scene.frame_end if frame_end is None else int(frame_end)
    mode = str(amplitude_mode).upper()
    if amplitude is None:
        amplitude = float(s.amplitude) if mode == 'CONSTANT' else 0.0
    lam = float(s.wavelength) if wavelength is None or wavelength == 0 else wavelength
    if vertex_group and obj.vertex_groups.get(vertex_group) is None:
        raise core.CWFError(f"vertex_group: object '{obj.name}' has no vertex group named "
                             f"'{vertex_group}'")
    return DeformationSettings(fs, fe, int(step), lam, str(vertex_group or ""),
                               str(vertex_group_mode).upper(), wavelength_factor, mode,
                               amplitude, max_fold_height, bool(adaptive))


# ---------------------------------------------------------------- step 1: gather
@dataclass
class DeformationInput:
    """Everything :func:`compute` needs, as plain arrays (no bpy).

    V0 : (n, 3) float64 rest positions, F : (m, 3) int64 fan triangles
    frames : (k,) int64 sampled frames; positions : (k, n, 3) float64 evaluated base
    mask, wavelength_scale : (n,) float64 or None
    previous : core.cwf.CWF or None   the seed (last base keyframe before the range)
    """
    name: str
    fingerprint: str
    settings: DeformationSettings
    V0: np.ndarray
    F: np.ndarray
    frames: np.ndarray
    positions: np.ndarray
    mask: np.ndarray | None = None
    wavelength_scale: np.ndarray | None = None
    previous: object = None
    core_options: dict = field(default_factory=dict)


def sample_positions(obj, scene, frames, mesh):
    """(k, n, 3) float64 evaluated positions of the wrinkle mesh of ``obj`` (the base after its
    topology modifiers, :func:`cwf_addon.mesh.bridge.wrinkle_mesh`, whose rest shape is ``mesh``)
    at ``frames``, sampled as the bake samples them (:func:`cwf_addon.mesh.bridge.deformed_frames`),
    the current frame restored. Raises TopologyMismatchError naming the modifier if a frame's
    mesh has other vertices or corners."""
    out = bridge.deformed_frames(obj, scene, frames, bridge.wrinkle_mesh(obj))
    if out is None:                      # nothing moves: every frame is the rest shape
        out = np.broadcast_to(mesh.V, (len(frames),) + mesh.V.shape).copy()
    return out


def _seed(obj, mesh, frame):
    """CWF of the last non-EDIT keyframe before ``frame`` on this topology, or None."""
    items = sorted((k for k in storage.layer_of(obj).keyframes
                    if k.kind != 'EDIT' and k.frame < frame and storage.has_arrays(k)
                    and k.fingerprint == mesh.fingerprint), key=lambda k: k.frame)
    return storage.read_arrays(items[-1]) if items else None


def gather(obj, settings, scene=None, mesh=None, **core_options):
    """Read a :class:`DeformationInput` for one run (main thread; the scene is unchanged).

    ``core_options``: smoothing, critical_strain, seed_weight of
    :class:`core.deformation.DeformationKeyframer`."""
    scene = scene_or_context(scene)
    storage.layer_of(obj)
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    k = settings.n_sampled()
    core_deformation.check_deformation_budget(
        mesh.n_vertices, mesh.n_faces, k, k)         # before anything is sampled
    frames = settings.frames()
    weights = None
    if settings.vertex_group:
        weights = bridge.vertex_group_weights(obj, settings.vertex_group)
    mask, scale = vertex_group_factors(weights, settings.vertex_group_mode,
                                       settings.wavelength_factor)
    positions = sample_positions(obj, scene, frames, mesh)
    return DeformationInput(obj.name, mesh.fingerprint, settings, np.array(mesh.V),
                            np.array(mesh.F), frames, positions, mask, scale,
                            _seed(obj, mesh, int(frames[0])), dict(core_options))


# ---------------------------------------------------------------- step 2: compute
def compute(inputs, progress=None, should_cancel=None):
    """The job (numpy only): for each :class:`DeformationInput` the list of
    ``core.deformation.DeformationKeyframe`` (frame, cwf). ``progress(fraction, message)``;
    ``should_cancel()`` True raises ``Cancelled`` (nothing is returned)."""
    progress = (lambda f, m="": None) if progress is None else progress
    total = sum(inp.frames.size for inp in inputs) or 1
    done = 0
    out = []
    for inp in inputs:
        st = inp.settings
        offset = done

        def sub(f, msg="", offset=offset, k=inp.frames.size):
            progress((offset + f * k) / total, msg)
        options = dict(inp.core_options)
        options.setdefault("max_fold_height", st.max_fold_height)
        frames, positions = inp.frames, inp.positions
        if st.adaptive and frames.size > 2:
            idx = core_deformation.adaptive_frames(
                inp.V0, inp.F, frames, positions, st.step, should_cancel=should_cancel,
                critical_strain=options.get("critical_strain", 1e-3),
                max_fold_height=options["max_fold_height"])
            frames, positions = frames[idx], positions[idx]
        out.append(core_deformation.keyframes_from_deformation(
            inp.V0, inp.F, frames, positions, st.wavelength,
            wavelength_scale=inp.wavelength_scale, mask=inp.mask,
            amplitude_mode=st.amplitude_mode.lower(),
            amplitude=st.amplitude if st.amplitude > 0 else None,
            previous=inp.previous, progress=sub, should_cancel=should_cancel, **options))
        done += inp.frames.size
    return out


# ---------------------------------------------------------------- step 3: apply
@dataclass
class Applied:
    """What :func:`apply` changed: frames written (new or replaced), frames of earlier
    DEFORMATION keyframes removed, sampled frames skipped (another kind's keyframe there);
    ``bounded``: (frame, vertices) where the fold-height bound took effect; ``zero``:
    frames written without wrinkles (nothing compressed)."""
    written: list = field(default_factory=list)
    removed: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    bounded: list = field(default_factory=list)
    zero: list = field(default_factory=list)


def apply(obj, inputs, results, scene=None):
    """Write the generated keyframes (main thread). Everything is validated before the
    first write; then, run by run, the DEFORMATION keyframes inside the run's range are
    replaced (same frame: arrays replaced in place, the marker kept) or removed, and the
    markers synced. Returns :class:`Applied`."""
    mesh = bridge.mesh_to_trimesh(obj)
    s = storage.layer_of(obj)
    CWF = core.cwf.CWF
    checked = []
    for inp, kfs in zip(inputs, results, strict=True):
        if inp.fingerprint != mesh.fingerprint:
            raise core.TopologyMismatchError(
                f"object '{obj.name}': its mesh topology changed while the keyframes were "
                "generated; run again")
        checked.append([(int(k.frame), CWF(*core.cwf.validate_cwf(mesh, k.omega, k.amp, k.z)))
                        for k in kfs])
        for k in kfs:                       # the stored ranges, as on reading back
            core_deformation.check_storable(k.cwf, int(k.frame))
    bounded = {f: n for kfs in results for f, n in core_deformation.bound_report(kfs)}
    patches = {int(k.frame): limited_patches(mesh.E, k.bound.limited) for kfs in results
               for k in kfs if int(k.frame) in bounded}
    active_uid = s.keyframes[s.active_keyframe].uid \
        if 0 <= s.active_keyframe < len(s.keyframes) else None
    done = Applied()
    for inp, kfs in zip(inputs, checked):
        st = inp.settings
        others = {k.frame for k in s.keyframes if k.kind != KIND}
        new = {f: c for f, c in kfs if f not in others}
        done.skipped += [f for f, _ in kfs if f in others]
        # by uid: an item reference points at a position of the collection, which shifts
        # when an item before it is removed
        stale = [(k.uid, k.frame) for k in s.keyframes if k.kind == KIND
                 and st.frame_start <= k.frame <= st.frame_end and k.frame not in new]
        for uid, frame in stale:
            storage.remove_keyframe(obj, next(i for i, k in enumerate(s.keyframes)
                                              if k.uid == uid))
            done.removed.append(frame)
        for f, c in new.items():
            i = storage.store_keyframe(obj, f, c, kind=KIND, mesh=mesh)
            s.keyframes[i][SETTINGS_KEY] = st.as_dict()
            set_bound(s.keyframes[i], patches.get(f, 0), bounded.get(f, 0))
            done.written.append(f)
            if f in bounded:
                done.bounded.append((f, bounded[f]))
            if not np.any(c.amp):
                done.zero.append(f)
    if active_uid is not None:
        s.active_keyframe = next((i for i, k in enumerate(s.keyframes) if k.uid == active_uid),
                                 min(s.active_keyframe, max(len(s.keyframes) - 1, 0)))
    sync_markers(obj, scene)
    return done


# ---------------------------------------------------------------- headless entry points
def stored_runs(obj):
    """The distinct :class:`DeformationSettings` remembered by ``obj``'s DEFORMATION
    keyframes, in order of first frame (keyframes without settings, e.g. duplicates, are
    not a run of their own)."""
    runs = []
    for k in sorted(storage.layer_of(obj).keyframes, key=lambda k: k.frame):
        d = k.get(SETTINGS_KEY) if k.kind == KIND else None
        if d is None:
            continue
        st = DeformationSettings.from_dict(d.to_dict() if hasattr(d, "to_dict") else d)
        if st not in runs:
            runs.append(st)
    return runs


def run(obj, runs, scene=None, progress=None, should_cancel=None, **core_options):
    """gather → compute → apply for a list of runs in this thread; returns :class:`Applied`."""
    scene = scene_or_context(scene)
    mesh = bridge.mesh_to_trimesh(obj)
    inputs = [gather(obj, st, scene, mesh, **core_options) for st in runs]
    return apply(obj, inputs, compute(inputs, progress, should_cancel), scene)


def keyframes_from_deformation(obj, frame_start=None, frame_end=None, step=5, wavelength=None,
                               vertex_group="", amplitude_mode='LENGTH', amplitude=None, *,
                               vertex_group_mode='AMPLITUDE', wavelength_factor=2.0,
                               max_fold_height=MAX_FOLD_HEIGHT, adaptive=True,
                               scene=None, progress=None, should_cancel=None, **core_options):
    """Generate DEFORMATION keyframes in [frame_start, frame_end] from the evaluated base
    against its rest shape: where the strain changes, at most ``step`` frames apart
    (``adaptive``), or every ``step`` frames; folds at most ``max_fold_height`` × the
    wavelength high (smoothly; 0: unbounded); see
    :func:`resolve_settings` for the defaults and :class:`DeformationSettings` for the
    parameters. Replaces only the DEFORMATION keyframes in the range; a failure or a
    cancel changes nothing. Returns :class:`Applied`."""
    scene = scene_or_context(scene)
    st = resolve_settings(obj, scene, frame_start, frame_end, step, wavelength, vertex_group,
                          vertex_group_mode, wavelength_factor, amplitude_mode, amplitude,
                          max_fold_height, adaptive)
    return run(obj, [st], scene, progress, should_cancel, **core_options)


def regenerate(obj, scene=None, progress=None, should_cancel=None, **core_options):
    """Re-run every stored run of ``obj`` (the animation changed); returns :class:`Applied`.
    CWFError if the object has no generated keyframes."""
    runs = stored_runs(obj)
    if not runs:
        raise core.CWFError(f"object '{obj.name}': has no keyframes generated from the "
                             "deformation (run keyframes_from_deformation first)")
    return run(obj, runs, scene, progress, should_cancel, **core_options)
