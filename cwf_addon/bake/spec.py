"""One reading of an object for the bake: frozen values the job computes from (main thread).

:func:`gather` turns a mesh object (plus the overrides of the operator, the command line or
a farm task) into a :class:`WrinkleSpec`: the wrinkle mesh, the frames, the levels, the
evaluated base per frame when it deforms, the output, and one :class:`LayerSpec` per baked
wrinkle layer (its keyframes, interpolation options, displacement scale and per-frame
profiles). The budget is checked before anything heavy is read. :func:`read_layer` is the
reading of one layer that the bake, the preview solve, the scrub and the preview share.
Nothing here changes the scene (the current frame is restored).
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ... import core
from ..authoring.keyframes import collect_wrinkle_keyframes
from ..data import layers, profile, strength
from ..mesh import bridge, modifiers
from . import checks, cost, segments
from .collider import collider_frames
from .interp_options import InterpOptions


@dataclass(frozen=True, eq=False)
class LayerSpec:
    """One wrinkle layer as values.

    name : the layer's name (messages); key : the name its interpolation is remembered
        under (:func:`cwf_addon.data.layers.layer_name`)
    keyframes : tuple of (frame, core.cwf.CWF), sorted by frame
    scale : displacement scale s_l (scene units per unit of a·P(φ)): a float, or (k,) per
        baked frame when it is keyframed or driven (:func:`cwf_addon.data.strength.scales_at`)
    interp_options : :class:`cwf_addon.bake.interp_options.InterpOptions` of
        :func:`cwf_addon.bake.segments.interpolate_range` (frozen; ``dataclasses.replace``
        it); a mapping given here is read by ``InterpOptions.from_mapping``
    profiles : tuple of k ``core.profiles.Profile`` (one per baked frame), or None (Sine)
    sequence : tuple of k CWFs replacing the interpolation, or None
    follow_below : heights × the amplitude of the layer below / its largest over the bake
    bounded : tuple of (frame, regions, vertices) of the keyframes whose amplitude the Max
        Fold Height bound lowered (the quality report)
    """
    name: str
    keyframes: tuple = ()
    scale: float = 1.0
    interp_options: InterpOptions = field(default_factory=InterpOptions)
    profiles: tuple | None = None
    sequence: tuple | None = None
    key: str = ""
    follow_below: bool = False
    bounded: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "interp_options", InterpOptions.of(self.interp_options))


@dataclass(frozen=True, eq=False)
class WrinkleSpec:
    """Everything the bake job needs, as plain arrays (no bpy).

    V : (n, 3) float64 rest positions, F : (m, 3) int64 triangles of the wrinkle mesh
        (:func:`cwf_addon.mesh.bridge.wrinkle_mesh`: the base after its topology modifiers)
    frames : (k,) int64 scene frames to bake, increasing
    levels : subdivision levels of the upsampling
    layers : tuple of :class:`LayerSpec`, every baked layer, in list order
    deformed : (k, n, 3) float64 evaluated base positions per frame, or None (rest)
    pc2_path : file the bake writes (PC2), or None (shape keys)
    precision : 'double' | 'single', arithmetic of the per-frame upsampling
    foldover : limit the heights so that no fine triangle flips (Prevent Fold-Over)
    collider : k (points (p, 3), outward normals (p, 3)) of the collider in the wrinkle
        mesh's space, one per baked frame, or None; collider_margin : scene units kept
    """
    name: str
    V: np.ndarray
    F: np.ndarray
    frames: np.ndarray
    levels: int
    layers: tuple
    deformed: np.ndarray | None = None
    pc2_path: str | None = None
    frame_attributes: bool = False
    attr_frame: int | None = None
    precision: str = "double"
    foldover: bool = False
    collider: list | None = None
    collider_margin: float = 0.0


def frames_to_bake(scene_range, settings_range=None, override=None):
    """(k,) int64 frames: ``override`` (A, B) wins, then the object's custom range, then
    the scene range; all inclusive."""
    a, b = override or settings_range or scene_range
    if b < a:
        raise core.CWFError(f"frames: end {b} is before start {a}")
    return np.arange(int(a), int(b) + 1, dtype=np.int64)


def object_frames(obj, scene, override=None):
    """The frames a bake of ``obj`` covers (:func:`frames_to_bake` of its settings)."""
    s = obj.cwf
    settings_range = (s.frame_start, s.frame_end) if s.use_frame_range else None
    return frames_to_bake((scene.frame_start, scene.frame_end), settings_range, override)


def read_layer(obj, layer, mesh, frames, keyframes=True, sequence=None, interp_options=None,
               named=False, required=True):
    """The :class:`LayerSpec` of ``layer`` (a CWFLayer of ``obj``) on the wrinkle mesh
    ``mesh`` for ``frames`` (main thread).

    keyframes : False reads only the scale, profiles and key (the preview, the scrub)
    sequence : per-frame CWFs replacing the interpolation (no keyframes are read)
    interp_options : mapping of explicit interpolation options; the layer's own fill the
        rest (:func:`cwf_addon.bake.segments.bake_options`) when it has two keyframes or more
    named : the object has several layers, so a missing keyframe names the layer
    required : a layer without keyframes is refused (False: read as having none)
    """
    frames = np.atleast_1d(np.asarray(frames, dtype=np.int64))
    kfs, options, bounded = (), dict(interp_options or {}), []
    if keyframes and sequence is None:
        kfs = tuple(collect_wrinkle_keyframes(obj, mesh=mesh, layer=layer, bounds=bounded))
        if not kfs and required:
            where = (f"object '{obj.name}': layer '{layer.name}'" if named
                     else f"object '{obj.name}'")
            raise core.CWFError(f"{where}: has no wrinkle keyframes (add one first"
                                 f"{', or mute the layer' if named else ''})")
    options = (segments.bake_options(obj, mesh, options, layer) if len(kfs) > 1
               else InterpOptions.from_mapping(options))
    return LayerSpec(name=layer.name, keyframes=kfs,
                     scale=strength.scales_at(obj, layer, frames) if keyframes
                     else float(layer.displacement_scale),
                     interp_options=options,
                     profiles=tuple(profile.profiles_at(obj, frames, layer)),
                     sequence=None if sequence is None else tuple(sequence),
                     key=layers.layer_name(obj, layer),
                     follow_below=bool(getattr(layer, "follow_below", False)),
                     bounded=tuple(bounded))


def gather(obj, scene=None, frames=None, levels=None, pc2_path=None, use_pc2=None,
           sequence=None, deform=None, interp_options=None, precision=None, max_memory=None,
           layer_names=None):
    """Read a :class:`WrinkleSpec` from ``obj`` (main thread; the scene is left unchanged).

    Parameters
    ----------
    frames : (A, B) inclusive, or None for the object's custom range / the scene range
    levels : int or None (object setting)
    pc2_path : path or None; ``use_pc2`` None means the object's setting
    sequence : optional list of per-frame CWFs replacing the interpolation (one layer)
    deform : 'AUTO' | 'ON' | 'OFF' or None (object setting)
    interp_options : mapping of keyword arguments for core.interpolation.interpolate_keyframes
        (``ratios``, ``solver``, ``resolution``, ``region`` for one region on every
        segment, …) and of :func:`cwf_addon.bake.segments.interpolate_range` (``every``,
        ``cache``, ``regions``), read by ``InterpOptions.from_mapping``; each layer's defaults from
        :func:`cwf_addon.bake.segments.bake_options` (per-segment regions, the cache folder)
    precision : 'double' | 'single' or None (object setting ``use_single_precision``):
        arithmetic of the per-frame upsampling (core.subdivision.Upsampler)
    max_memory : bytes or None (the add-on preference): the bake is refused before any
        heavy work if its estimate (:mod:`cwf_addon.bake.cost`) is larger
    layer_names : list of layer names or None: bake only these layers (mute and solo
        ignored); None bakes every layer that is not muted (only the soloed ones while any
        is soloed, :func:`cwf_addon.data.layers.baked_layers`)
    """
    import bpy
    scene = bpy.context.scene if scene is None else scene
    if obj is None or obj.type != 'MESH':
        raise core.CWFError("object: expected a mesh object")
    s = obj.cwf
    fr = object_frames(obj, scene, frames)
    # cost control first: nothing heavy (edit solves, frame evaluation) before the budget check
    levels = checks.check_levels(s.levels if levels is None else levels, f"object '{obj.name}'")
    cost.check(cost.estimate_object(obj, fr, levels, deform),
               cost.max_memory() if max_memory is None else max_memory, f"object '{obj.name}'")
    wm = bridge.wrinkle_mesh(obj)       # the mesh the artist sees (topology modifiers applied)
    mesh = wm.mesh
    baked = layers.baked(obj, layer_names)
    if sequence is not None and len(baked) > 1:
        raise core.CWFError(f"sequence: object '{obj.name}' bakes {len(baked)} layers; a "
                             "precomputed sequence replaces one layer (give layers=[name])")
    specs = tuple(read_layer(obj, layer, mesh, fr, sequence=sequence,
                             interp_options=interp_options, named=len(s.layers) > 1)
                  for layer in baked)
    use_pc2 = s.use_pc2 if use_pc2 is None else bool(use_pc2)
    if pc2_path is not None:
        use_pc2 = True
    if not use_pc2:
        cost.check_shape_keys(len(fr), f"object '{obj.name}'")
    path = None
    if use_pc2:
        path = bpy.path.abspath(pc2_path if pc2_path is not None else s.pc2_path)
        if not path or path.endswith(os.sep):
            raise core.CWFError("pc2_path: expected a file path")
        parent = Path(path).parent
        if not parent.is_dir():
            raise core.CWFError(f"pc2_path: folder {parent} does not exist")
    if precision is None:
        precision = "single" if s.use_single_precision else "double"
    if precision not in ("double", "single"):
        raise core.CWFError(f"precision: expected 'double' or 'single', got {precision!r}")
    deformed = (_evaluated_frames(obj, scene, fr, wm) if modifiers.base_deforms(obj, deform)
                else None)
    return WrinkleSpec(name=obj.name, V=np.array(mesh.V), F=np.array(mesh.F), frames=fr,
                       levels=levels, layers=specs, deformed=deformed, pc2_path=path,
                       frame_attributes=bool(s.store_frame_attributes),
                       attr_frame=int(scene.frame_current), precision=precision,
                       foldover=bool(getattr(s, "limit_foldover", False)),
                       collider=collider_frames(obj, s.collider, scene, fr) if s.collider
                       else None, collider_margin=float(s.collider_margin))


def _evaluated_frames(obj, scene, frames, wm):
    """(k, n, 3) evaluated positions of the wrinkle mesh ``wm`` at each frame, or None when
    nothing moves (:func:`cwf_addon.mesh.bridge.deformed_frames`; the current frame is
    restored; the timeline scrub is suspended meanwhile)."""
    from ..viewport.frame_guard import suspended
    with suspended():
        return bridge.deformed_frames(obj, scene, frames, wm)
