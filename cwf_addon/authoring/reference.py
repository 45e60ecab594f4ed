"""Import of reference-format data sets (ALGORITHMS.md A §4) as keyframed objects.

The ``bake-data`` command (:mod:`cwf_addon.cli`) runs :func:`import_reference`, then bakes
with :func:`reference_interp_options`.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ... import core
from ..mesh import bridge
from ..data import storage
from . import regions as cwf_regions


def object_from_arrays(name, V, F, collection=None):
    """A new mesh object from (n, 3) positions and (m, 3) triangles, linked to ``collection``
    (default: the scene's collection)."""
    import bpy
    me = bridge.new_mesh(name, V, F)
    ob = bpy.data.objects.new(name, me)
    (collection or bpy.context.scene.collection).objects.link(ob)
    return ob


def import_reference(data_json, name=None, scene=None, allow_outside=False):
    """Import a reference-format data set (ALGORITHMS.md A §4) as a keyframed object.

    The mesh becomes object ``name`` (default: the data folder's name). Keyframe 0 (omega.txt
    + zvals.txt, or amp.txt + a stripe solve) goes to scene frame 1; the target keyframe (the
    tar_* files, or data.json's region edit, computed by core.edit) to frame ``num_frame``
    (scene frames 1..K = data frames 0..K−1). The edit's regions become vertex groups
    ``cwf_region_<i>`` and region items. Sets the scene range, levels = upsampled_times and
    the displacement scale = wrinkle_amp_ratio; Prevent Fold-Over off (the authors'
    displacement, exactly). Returns the object.

    Every file and field is read and validated by ``core.io.load_reference`` (bounded,
    strict UTF-8, numbers checked, files inside data.json's folder unless
    ``allow_outside``); a missing zvals.txt is completed there (A §1.3). Nothing is
    added to the scene before everything is computed.
    """
    import bpy
    scene = bpy.context.scene if scene is None else scene
    data_json = Path(data_json)
    ref = core.io.load_reference(data_json, allow_outside=allow_outside)
    cfg = ref.config
    name = name or data_json.resolve().parent.name
    # The keyframes are computed on the positions Blender stores (float32), so that what
    # is baked is exactly what the object holds.
    V32 = np.asarray(ref.V, dtype=np.float32).astype(np.float64)
    mesh = core.TriMesh(V32, ref.F)
    z0 = ref.z0                  # zvals.txt, or core's stripe fallback (solve_missing_z)
    kf0 = core.cwf.CWF.from_full_z(mesh, ref.omega0, z0)
    regions = []
    # Both keyframes are stored as IMPORTED: a computed edit too, because the reference's
    # seed-face region is not exactly a vertex-group region, so the authoring tools must not
    # re-derive it.
    if ref.omega1 is not None:
        kf1 = core.cwf.CWF.from_full_z(mesh, ref.omega1, ref.z1)
    else:
        omega1, amp1, z1 = core.edit_reference.edit_from_reference(mesh, ref.omega0, z0, cfg)
        kf1 = core.cwf.CWF(omega1, amp1, core.cwf.unit_phase(z1))
        _, regions = core.regions.labels_from_reference(mesh, cfg)
    K = int(cfg["num_frame"])
    # Everything computed: now write.
    ob = object_from_arrays(name, ref.V, ref.F, scene.collection)
    ob.cwf.levels = int(cfg["upsampled_times"])
    ob.cwf.limit_foldover = False         # the authors' displacement, exactly
    layer = storage.layer_of(ob)          # the object's first layer
    layer.displacement_scale = float(cfg["wrinkle_amp_ratio"])
    layer.use_resolution_ratios = False   # the authors' literal objective (reproduce them)
    storage.store_keyframe(ob, 1, kf0, kind='IMPORTED', mesh=mesh)
    storage.store_keyframe(ob, K, kf1, kind='IMPORTED', mesh=mesh)
    for i, (ent, reg) in enumerate(zip(cfg.get("region_local_details") or [], regions)):
        vg = f"cwf_region_{i}"
        bridge.set_vertex_group(ob, vg, reg.vertices(mesh).astype(np.float64))
        motion = ent.get("omega_operation_motion", "None")
        value = float(ent.get("omega_opereation_value", 0.0))
        j = cwf_regions.add_region(
            ob, vg, operation={"Rotate": 'ROTATE', "Enlarge": 'ENLARGE'}.get(motion, 'NONE'),
            rotate_angle=math.radians(value if motion == "Rotate" else 0.0),   # data: degrees
            frequency_scale=value if motion == "Enlarge" else 1.0,
            amplitude_scale=float(ent.get("amp_operation_value", 1.0)),
            interface_width=int(ent.get("interface_dilation", 3)),
            coupled=bool(ent.get("amp_omega_coupling", False)))
        item = layer.regions[j]
        item.seed_face = int(ent.get("face_id", -1))
        item.seed_rings = int(ent.get("effective_radius", 0))
    scene.frame_start, scene.frame_end = 1, K
    scene.frame_set(1)
    return ob


def reference_interp_options(data_json, obj):
    """Keyword arguments for the interpolation of an imported reference data set: its edit
    region's labels (seed face + rings, A §3.1) and data.json's spatial ratios."""
    cfg = core.io.read_data_json(data_json)
    mesh = bridge.mesh_to_trimesh(obj)
    sr = cfg["spatial_ratio"]
    # The authors' literal objective (no resolution-independent ratios) and the exact
    # Newton stops (not the add-on's artist preset): bake-data keeps reproducing their
    # optZvals.
    options = {"ratios": (sr["amp_ratio"], sr["knoppel_ratio"]), "resolution": False,
               "solver_options": None}
    if cfg.get("region_local_details") or (cfg.get("region_global_details") or {}).get(
            "select_all"):
        labels, _ = core.regions.labels_from_reference(mesh, cfg)
        options["region"] = labels
    else:
        options["region"] = None
    return options
