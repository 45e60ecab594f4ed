"""Python API of the add-on: everything the operators and the CLI do, callable from scripts.

All functions take Blender objects and numpy arrays / ``core.cwf.CWF`` values. Functions
that compute read everything first and write only after success (STYLE.md 2.8).

Keyframes
    add_keyframe, get_keyframes, get_keyframe, set_keyframe_arrays, remove_keyframe,
    duplicate_keyframe, find_keyframe
Sources and regions
    add_source, add_region, region_parameters
Objects and data sets
    object_from_arrays, import_reference
Bake
    bake_object (headless), plus :mod:`cwf_addon.bake` for the job pieces
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import _core, bridge, shapekeys, storage
from .bake import bake_object  # noqa: F401  (re-export)

find_keyframe = storage.find_keyframe
get_keyframes = storage.get_keyframes
set_keyframe_arrays = storage.set_keyframe_arrays
remove_keyframe = storage.remove_keyframe
duplicate_keyframe = storage.duplicate_keyframe
get_keyframe = storage.get_keyframe_arrays


def make_cwf(omega, amp, z):
    """A ``core.cwf.CWF`` (z is the unit phase z̃; use :func:`cwf_from_full_z` for a·z̃)."""
    return _core.core.cwf.CWF(np.asarray(omega, np.float64), np.asarray(amp, np.float64),
                              np.asarray(z, np.complex128))


def cwf_from_full_z(obj_or_mesh, omega, zfull):
    """CWF from the reference's full z = a·z̃ on the object's rest mesh (a TriMesh or object)."""
    mesh = obj_or_mesh if isinstance(obj_or_mesh, _core.TriMesh) \
        else bridge.mesh_to_trimesh(obj_or_mesh)
    return _core.core.cwf.CWF.from_full_z(mesh, omega, zfull)


def add_keyframe(obj, frame, cwf=None, *, omega=None, amp=None, z=None, kind='IMPORTED',
                 mesh=None, replace=True):
    """Store a keyframe at ``frame``: a CWF, or ``omega``/``amp``/``z`` (unit) arrays.

    Returns the keyframe's index (keyframes stay sorted by frame)."""
    if cwf is None:
        if omega is None or amp is None or z is None:
            raise _core.CWFError("add_keyframe: give a CWF or all of omega, amp, z")
        cwf = make_cwf(omega, amp, z)
    return storage.add_keyframe(obj, frame, cwf, kind=kind, mesh=mesh, replace=replace)


def add_source(obj, face, barycentric=(1 / 3, 1 / 3, 1 / 3), direction=(1.0, 0.0, 0.0),
               wavelength=None, amplitude=None, radius=0.2, location=None):
    """Add a wrinkle source (arrow) on base-mesh polygon ``face``; returns the item.

    wavelength / amplitude default to the object's settings (scene units)."""
    s = obj.cwf
    n_poly = len(obj.data.polygons)
    if not 0 <= int(face) < n_poly:
        raise _core.CWFError(f"face: polygon {face} out of range for {n_poly} polygons")
    b = np.asarray(barycentric, dtype=np.float64)
    if b.shape != (3,) or np.any(b < -1e-9) or abs(b.sum() - 1.0) > 1e-6:
        raise _core.CWFError(f"barycentric: expected 3 non-negative weights summing to 1, "
                             f"got {b.tolist()}")
    d = np.asarray(direction, dtype=np.float64)
    if d.shape != (3,) or not np.linalg.norm(d) > 0:
        raise _core.CWFError(f"direction: expected a non-zero 3-vector, got {d.tolist()}")
    item = s.sources.add()
    item.face = int(face)
    item.barycentric = b.tolist()
    item.direction = d.tolist()
    item.wavelength = s.wavelength if wavelength is None else float(wavelength)
    item.amplitude = s.amplitude if amplitude is None else float(amplitude)
    item.radius = float(radius)
    if location is None:
        poly = obj.data.polygons[int(face)]
        vs = [obj.data.vertices[i].co for i in poly.vertices[:3]]
        location = sum((vs[k] * float(b[k]) for k in range(3)), vs[0] * 0.0)
    item.location = tuple(location)
    s.active_source = len(s.sources) - 1
    return item


def add_region(obj, vertex_group, rotate_deg=90.0, frequency_scale=1.0, amplitude_scale=1.0,
               interface_width=3, operation='ROTATE', coupled=False, threshold=0.5):
    """Add an edit region on an existing vertex group; returns the item.

    The angle is in degrees here; this wraps :func:`cwf_addon.authoring.add_region`
    (radians, returns the index), which validates the edit parameters."""
    from . import authoring
    i = authoring.add_region(obj, vertex_group, operation, math.radians(float(rotate_deg)),
                             float(frequency_scale), float(amplitude_scale),
                             int(interface_width), float(threshold))
    item = obj.cwf.regions[i]
    item.amp_omega_coupling = bool(coupled)
    return item


def region_parameters(obj, index, frame=None):
    """{rotate_angle, frequency_scale, amplitude_scale} of region ``index`` at ``frame``
    (F-curves on ``cwf.regions[i].<param>`` evaluated there; current values if None)."""
    reg = obj.cwf.regions[index]
    out = {p: getattr(reg, p) for p in ("rotate_angle", "frequency_scale", "amplitude_scale")}
    ad = obj.animation_data
    if frame is None or ad is None or ad.action is None:
        return out
    for fc in shapekeys.action_fcurves(ad.action, obj):
        for p in out:
            if fc.data_path == f"cwf.regions[{index}].{p}":
                out[p] = fc.evaluate(float(frame))
    return out


def object_from_arrays(name, V, F, collection=None):
    """A new mesh object from (n, 3) positions and (m, 3) triangles, linked to ``collection``
    (default: the scene's collection)."""
    import bpy
    me = bridge.new_mesh(name, V, F)
    ob = bpy.data.objects.new(name, me)
    (collection or bpy.context.scene.collection).objects.link(ob)
    return ob


def import_reference(data_json, name=None, scene=None):
    """Import a reference-format data set (ALGORITHMS.md A §4) as a keyframed object.

    The mesh becomes object ``name`` (default: the data folder's name). Keyframe 0 (omega.txt
    + zvals.txt, or amp.txt + a stripe solve) goes to scene frame 1; the target keyframe (the
    tar_* files, or data.json's region edit, computed by core.edit) to frame ``num_frame``
    (scene frames 1..K = data frames 0..K−1). The edit's regions become vertex groups
    ``cwf_region_<i>`` and region items. Sets the scene range, levels = upsampled_times and
    the displacement scale = wrinkle_amp_ratio. Returns the object.
    """
    import bpy
    core = _core.core
    scene = bpy.context.scene if scene is None else scene
    data_json = Path(data_json)
    ref = core.io.load_reference(data_json)
    cfg = ref.config
    name = name or data_json.resolve().parent.name
    # The keyframes are computed on the positions Blender stores (float32), so that what
    # is baked is exactly what the object holds.
    V32 = np.asarray(ref.V, dtype=np.float32).astype(np.float64)
    mesh = core.TriMesh(V32, ref.F)
    z0 = ref.z0
    if z0 is None:
        z0 = ref.amp0 * core.stripes.stripes(mesh, ref.omega0, ref.amp0)
        z0 = ref.amp0 * np.exp(1j * np.angle(z0))
    kf0 = core.cwf.CWF.from_full_z(mesh, ref.omega0, z0)
    regions = []
    if ref.omega1 is not None:
        kf1 = core.cwf.CWF.from_full_z(mesh, ref.omega1, ref.z1)
        kind1 = 'IMPORTED'
    else:
        omega1, amp1, z1 = core.edit.edit_from_reference(mesh, ref.omega0, z0, cfg)
        kf1 = core.cwf.CWF(omega1, amp1, core.cwf.unit_phase(z1))
        # Stored as computed (IMPORTED): the reference's seed-face region is not exactly a
        # vertex-group region, so the authoring tools must not re-derive this edit.
        kind1 = 'IMPORTED'
        _, regions = core.regions.labels_from_reference(mesh, cfg)
    K = int(cfg["num_frame"])
    # Everything computed: now write.
    ob = object_from_arrays(name, ref.V, ref.F, scene.collection)
    s = ob.cwf
    s.levels = int(cfg["upsampled_times"])
    s.amplitude_scale = float(cfg["wrinkle_amp_ratio"])
    storage.add_keyframe(ob, 1, kf0, kind='IMPORTED', mesh=mesh)
    storage.add_keyframe(ob, K, kf1, kind=kind1, mesh=mesh)
    for i, (ent, reg) in enumerate(zip(cfg.get("region_local_details") or [], regions)):
        vg = f"cwf_region_{i}"
        bridge.set_vertex_group(ob, vg, reg.vertices(mesh).astype(np.float64))
        motion = ent.get("omega_operation_motion", "None")
        value = float(ent.get("omega_opereation_value", 0.0))
        item = add_region(ob, vg, rotate_deg=value if motion == "Rotate" else 0.0,
                          frequency_scale=value if motion == "Enlarge" else 1.0,
                          amplitude_scale=float(ent.get("amp_operation_value", 1.0)),
                          interface_width=int(ent.get("interface_dilation", 3)),
                          operation={"Rotate": 'ROTATE', "Enlarge": 'ENLARGE'}.get(motion, 'NONE'),
                          coupled=bool(ent.get("amp_omega_coupling", False)))
        item.seed_face = int(ent.get("face_id", -1))
        item.seed_rings = int(ent.get("effective_radius", 0))
    scene.frame_start, scene.frame_end = 1, K
    scene.frame_set(1)
    return ob


def reference_interp_options(data_json, obj):
    """Keyword arguments for the interpolation of an imported reference data set: its edit
    region's labels (seed face + rings, A §3.1) and data.json's spatial ratios."""
    core = _core.core
    cfg = core.io.read_data_json(data_json)
    mesh = bridge.mesh_to_trimesh(obj)
    sr = cfg["spatial_ratio"]
    options = {"ratios": (sr["amp_ratio"], sr["knoppel_ratio"])}
    if cfg.get("region_local_details") or (cfg.get("region_global_details") or {}).get(
            "select_all"):
        labels, _ = core.regions.labels_from_reference(mesh, cfg)
        options["region"] = labels
    else:
        options["region"] = None
    return options
