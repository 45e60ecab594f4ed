"""Keyframe arrays on the object, saved in the .blend, with a topology check.

A keyframe (``obj.cwf.layers[l].keyframes[i]``; ``obj.cwf.keyframes[i]`` is the active
layer's; :class:`~cwf_addon.data.props.CWFKeyframe`) carries its CWF arrays as ID-property double arrays on the collection item itself, so they move with
the item when the list is reordered and are saved, undone and copied with the object:

    item["_omega"] : (e,) float64     one-form per edge, core TriMesh.E order
    item["_amp"]   : (n,) float64     amplitude per vertex, scene units
    item["_z"]     : (2n,) float64    unit phase z̃ interleaved (re, im)

``item.fingerprint`` is the ``TriMesh.fingerprint`` of the mesh the arrays were made on
(vertex count + fan-triangulated faces). Reading a keyframe on a mesh whose topology
changed raises ``TopologyMismatchError`` naming the keyframe and both topologies.

Every stored array is validated on read (:func:`read_arrays`; a .blend is user input):
it must be present, an ID-property array of floats of the expected length, finite and
within the core readers' bounds (``core.io.MAX_OMEGA``, ``MAX_AMPLITUDE``; amplitudes
>= 0). The message names the object, the keyframe, the array and the first bad index.
"""
from __future__ import annotations

import numpy as np

from ... import core
from ..mesh import bridge
from . import layers

_KEYS = ("_omega", "_amp", "_z")


def settings(obj):
    """``obj.cwf``; CWFError unless ``obj`` is a mesh object. The object gets its first
    wrinkle layer here where Blender allows writing (:func:`cwf_addon.data.layers.try_ensure`),
    so ``settings(obj).keyframes`` … are the active layer's."""
    if obj is None or getattr(obj, "type", None) != 'MESH':
        raise core.CWFError(f"object: expected a mesh object, got "
                             f"{'None' if obj is None else obj.type}")
    if not len(obj.cwf.layers):
        layers.try_ensure(obj)
    return obj.cwf


def layer_of(obj, layer=None):
    """The :class:`~cwf_addon.data.props.CWFLayer` a function acts on: ``layer`` when given
    (a layer of ``obj``), else the active one (:func:`settings` gives the object its first)."""
    return settings(obj).layer if layer is None else layer


def layer_index(layer):
    """Index of ``layer`` in its object's ``cwf.layers`` (0 for the read-only defaults of an
    object without layers): the ``<i>`` of the F-curve paths ``cwf.layers[<i>].…``."""
    parsed = layers.parse_layer_path(layer.path_from_id())
    return 0 if parsed is None else parsed[0]


def _resolve(obj, keyframe, layer=None):
    """A keyframe item from an item or an index (:func:`find_keyframe` gives the index of a
    frame)."""
    kfs = layer_of(obj, layer).keyframes
    if isinstance(keyframe, (int, np.integer)):
        return kfs[layers.check_index(kfs, keyframe, "keyframe", obj)]
    return keyframe


def _describe(item):
    """'keyframe at frame 10', with its layer named when the object has several
    ("layer 'Fine' keyframe at frame 10")."""
    text = f"keyframe at frame {item.frame}"
    try:
        items = item.id_data.cwf.layers
        parsed = layers.parse_layer_path(item.path_from_id()) if len(items) > 1 else None
    except (AttributeError, ValueError, RuntimeError):
        return text
    return f"layer '{items[parsed[0]].name}' {text}" if parsed else text


def check_topology(obj, item, mesh):
    """Raise TopologyMismatchError unless ``item`` was made on ``mesh``'s topology."""
    if item.fingerprint != mesh.fingerprint:
        raise core.TopologyMismatchError(
            f"object '{obj.name}': {_describe(item)} was made on a different mesh topology "
            f"({item.n_vertices} vertices, {item.n_edges} edges, fingerprint "
            f"{item.fingerprint[:12]}); the mesh now has {mesh.n_vertices} vertices, "
            f"{mesh.n_edges} edges (fingerprint {mesh.fingerprint[:12]}). Re-create the "
            "keyframe or restore the mesh")


def write_arrays(item, mesh, cwf):
    """Validate ``cwf`` against ``mesh`` and store it on ``item`` (fingerprint included)."""
    omega, amp, z = core.cwf.validate_cwf(mesh, cwf.omega, cwf.amp, cwf.z)
    zz = np.empty(2 * z.size, dtype=np.float64)
    zz[0::2], zz[1::2] = z.real, z.imag
    for key, arr in (("_omega", omega), ("_amp", amp), ("_z", zz)):
        # Delete first: assigning a numpy array over an existing ID-property array of
        # another length keeps the old length or corrupts the heap (bpy 4.5 and 5.3).
        if key in item.keys():
            del item[key]
        item[key] = arr
    item.fingerprint = mesh.fingerprint
    item.n_vertices = mesh.n_vertices
    item.n_edges = mesh.n_edges


def _owner(item):
    ob = getattr(item, "id_data", None)
    return f"object '{getattr(ob, 'name', '?')}'"


def _stored(item, key, length, lo, hi):
    """One stored array of ``item``, validated: (length,) float64 in [lo, hi]."""
    where = f"{_owner(item)}: {_describe(item)}: array {key}"
    if key not in item.keys():
        raise core.CWFError(f"{where} is missing (re-create the keyframe)")
    raw = item[key]
    if getattr(raw, "typecode", None) not in ("d", "f"):
        raise core.CWFError(f"{where}: expected an array of floats, got "
                             f"{type(raw).__name__}")
    x = np.array(raw, dtype=np.float64).reshape(-1)
    if x.size != length:
        raise core.CWFError(f"{where}: expected {length} values, got {x.size}")
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(x) | (x < lo) | (x > hi)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise core.CWFError(f"{where}: value {x[i]:.6g} at index {i} is out of range "
                             f"(expected {lo:g} .. {hi:g})")
    return x


def read_arrays(item, mesh=None):
    """The stored ``core.cwf.CWF`` of ``item``, validated, without the topology check.

    Lengths are those of ``mesh`` (core.TriMesh) if given, else the item's stored counts.
    CWFError if an array is missing, not floats, of the wrong length, non-finite or out
    of range."""
    io = core.io
    nv = mesh.n_vertices if mesh is not None else int(item.n_vertices)
    ne = mesh.n_edges if mesh is not None else int(item.n_edges)
    omega = _stored(item, "_omega", ne, -io.MAX_OMEGA, io.MAX_OMEGA)
    amp = _stored(item, "_amp", nv, 0.0, io.MAX_AMPLITUDE)
    zz = _stored(item, "_z", 2 * nv, -io.MAX_AMPLITUDE, io.MAX_AMPLITUDE)
    return core.cwf.CWF(omega, amp, zz[0::2] + 1j * zz[1::2])


def has_arrays(item):
    return all(k in item.keys() for k in _KEYS)


def sort_keyframes(obj, layer=None):
    """Reorder ``obj.cwf.keyframes`` (of ``layer``, default the active layer) by frame
    (stable), keeping the active one active."""
    s = layer_of(obj, layer)
    kfs = s.keyframes
    active_uid = kfs[s.active_keyframe].uid if 0 <= s.active_keyframe < len(kfs) else None
    frames = [k.frame for k in kfs]
    order = sorted(range(len(frames)), key=lambda i: frames[i])
    # Selection sort with collection.move: item at order[target] goes to target.
    current = list(range(len(frames)))
    for target, src in enumerate(order):
        pos = current.index(src)
        if pos != target:
            kfs.move(pos, target)
            current.insert(target, current.pop(pos))
    if active_uid is not None:
        s.active_keyframe = next(i for i, k in enumerate(kfs) if k.uid == active_uid)


def find_keyframe(obj, frame, layer=None):
    """Index of the keyframe at ``frame``, or -1."""
    for i, k in enumerate(layer_of(obj, layer).keyframes):
        if k.frame == int(frame):
            return i
    return -1


def make_cwf(omega, amp, z):
    """A ``core.cwf.CWF`` of float64 / complex128 arrays (z is the unit phase z̃;
    ``core.cwf.CWF.from_full_z`` takes a·z̃)."""
    return core.cwf.CWF(np.asarray(omega, np.float64), np.asarray(amp, np.float64),
                         np.asarray(z, np.complex128))


def store_keyframe(obj, frame, cwf, kind='IMPORTED', mesh=None, replace=True, layer=None):
    """Store ``cwf`` as the keyframe at ``frame`` (replacing one there if ``replace``): the
    arrays only, no marker sync and no fold-height bound (the add-on's one ``add_keyframe``,
    :func:`cwf_addon.authoring.keyframes.add_keyframe`, calls this).

    Parameters
    ----------
    cwf : core.cwf.CWF    omega (e,), amp (n,), z (n,) unit phase, on the object's rest mesh
    kind : 'DESIGNED' | 'EDIT' | 'IMPORTED'
    mesh : core.TriMesh   the rest mesh (computed from ``obj`` if None)

    Returns the index of the keyframe after sorting by frame.
    """
    s = layer_of(obj, layer)
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    i = find_keyframe(obj, frame, s)
    if i >= 0 and not replace:
        raise core.CWFError(f"frame: object '{obj.name}' already has a keyframe at frame {frame}")
    if i >= 0:
        item = s.keyframes[i]
        write_arrays(item, mesh, cwf)   # validates before anything else changes
    else:
        omega, amp, z = core.cwf.validate_cwf(mesh, cwf.omega, cwf.amp, cwf.z)
        item = s.keyframes.add()
        item.uid = s.next_uid
        s.next_uid += 1
        write_arrays(item, mesh, core.cwf.CWF(omega, amp, z))
    item.frame = int(frame)
    item.kind = kind
    uid = item.uid
    s.active_keyframe = next(j for j, k in enumerate(s.keyframes) if k.uid == uid)
    sort_keyframes(obj, s)
    return s.active_keyframe


def set_keyframe_arrays(obj, keyframe, cwf, mesh=None, layer=None):
    """Replace the arrays of an existing keyframe (item or index)."""
    item = _resolve(obj, keyframe, layer)
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    write_arrays(item, mesh, cwf)


def get_keyframe_arrays(obj, keyframe, mesh=None, check=True, layer=None):
    """The ``core.cwf.CWF`` of one keyframe; TopologyMismatchError if the mesh changed."""
    item = _resolve(obj, keyframe, layer)
    if check:
        mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
        check_topology(obj, item, mesh)
    return read_arrays(item, mesh if check else None)


def get_keyframes(obj, mesh=None, check=True, layer=None):
    """All keyframes of ``layer`` (default the active one), sorted by frame: list of
    (frame, kind, CWF).

    Every keyframe is checked against the current topology first (all or nothing); a
    keyframe with a missing or bad array is refused (CWFError), never skipped."""
    s = layer_of(obj, layer)
    items = sorted(s.keyframes, key=lambda k: k.frame)
    if check and items:
        mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
        for it in items:
            check_topology(obj, it, mesh)
    return [(it.frame, it.kind, read_arrays(it, mesh if check else None)) for it in items]


def remove_keyframe(obj, keyframe, layer=None):
    """Remove a keyframe (item or index)."""
    s = layer_of(obj, layer)
    item = _resolve(obj, keyframe, s)
    idx = next(i for i, k in enumerate(s.keyframes) if k.uid == item.uid)
    s.keyframes.remove(idx)
    s.active_keyframe = min(s.active_keyframe, max(len(s.keyframes) - 1, 0))


def duplicate_keyframe(obj, keyframe, frame, layer=None):
    """Copy a keyframe (arrays, kind) to ``frame``; returns the new index."""
    s = layer_of(obj, layer)
    item = _resolve(obj, keyframe, s)
    read_arrays(item)          # raises if the item has no arrays
    kind = item.kind
    new = s.keyframes.add()
    new.uid = s.next_uid
    s.next_uid += 1
    for k in _KEYS:
        new[k] = item[k]
    for name in ("fingerprint", "n_vertices", "n_edges"):
        setattr(new, name, getattr(item, name))
    new.frame, new.kind = int(frame), kind
    uid = new.uid
    s.active_keyframe = next(j for j, k in enumerate(s.keyframes) if k.uid == uid)
    sort_keyframes(obj, s)
    return s.active_keyframe
