"""Keyframe arrays on the object, saved in the .blend, with a topology check.

A keyframe (``obj.cwf.keyframes[i]``, :class:`~cwf_addon.props.CWFKeyframe`) carries its
CWF arrays as ID-property double arrays on the collection item itself, so they move with
the item when the list is reordered and are saved, undone and copied with the object:

    item["_omega"] : (e,) float64     one-form per edge, core TriMesh.E order
    item["_amp"]   : (n,) float64     amplitude per vertex, scene units
    item["_z"]     : (2n,) float64    unit phase z̃ interleaved (re, im)

``item.fingerprint`` is the ``TriMesh.fingerprint`` of the mesh the arrays were made on
(vertex count + fan-triangulated faces). Reading a keyframe on a mesh whose topology
changed raises ``TopologyMismatchError`` naming the keyframe and both topologies.
"""
from __future__ import annotations

import numpy as np

from . import _core, bridge

_KEYS = ("_omega", "_amp", "_z")


def settings(obj):
    """``obj.cwf``; CWFError unless ``obj`` is a mesh object."""
    if obj is None or getattr(obj, "type", None) != 'MESH':
        raise _core.CWFError(f"object: expected a mesh object, got "
                             f"{'None' if obj is None else obj.type}")
    return obj.cwf


def _resolve(obj, keyframe):
    """A keyframe item from an item or an index (:func:`find_keyframe` gives the index of a
    frame)."""
    kfs = settings(obj).keyframes
    if isinstance(keyframe, (int, np.integer)):
        if not 0 <= int(keyframe) < len(kfs):
            raise _core.CWFError(f"keyframe: index {keyframe} out of range for "
                                 f"{len(kfs)} keyframes on '{obj.name}'")
        return kfs[int(keyframe)]
    return keyframe


def _describe(item):
    return f"keyframe at frame {item.frame}"


def check_topology(obj, item, mesh):
    """Raise TopologyMismatchError unless ``item`` was made on ``mesh``'s topology."""
    if item.fingerprint != mesh.fingerprint:
        raise _core.TopologyMismatchError(
            f"object '{obj.name}': {_describe(item)} was made on a different mesh topology "
            f"({item.n_vertices} vertices, {item.n_edges} edges, fingerprint "
            f"{item.fingerprint[:12]}); the mesh now has {mesh.n_vertices} vertices, "
            f"{mesh.n_edges} edges (fingerprint {mesh.fingerprint[:12]}). Re-create the "
            "keyframe or restore the mesh")


def write_arrays(item, mesh, cwf):
    """Validate ``cwf`` against ``mesh`` and store it on ``item`` (fingerprint included)."""
    omega, amp, z = _core.core.cwf.validate_cwf(mesh, cwf.omega, cwf.amp, cwf.z)
    zz = np.empty(2 * z.size, dtype=np.float64)
    zz[0::2], zz[1::2] = z.real, z.imag
    item["_omega"] = omega
    item["_amp"] = amp
    item["_z"] = zz
    item.fingerprint = mesh.fingerprint
    item.n_vertices = mesh.n_vertices
    item.n_edges = mesh.n_edges


def read_arrays(item):
    """The stored ``core.cwf.CWF`` of ``item`` without any topology check."""
    missing = [k for k in _KEYS if k not in item.keys()]
    if missing:
        raise _core.CWFError(f"{_describe(item)}: no stored arrays ({', '.join(missing)})")
    omega = np.array(item["_omega"], dtype=np.float64)
    amp = np.array(item["_amp"], dtype=np.float64)
    zz = np.array(item["_z"], dtype=np.float64)
    return _core.core.cwf.CWF(omega, amp, zz[0::2] + 1j * zz[1::2])


def has_arrays(item):
    return all(k in item.keys() for k in _KEYS)


def sort_keyframes(obj):
    """Reorder ``obj.cwf.keyframes`` by frame (stable), keeping the active one active."""
    s = settings(obj)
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


def find_keyframe(obj, frame):
    """Index of the keyframe at ``frame``, or -1."""
    for i, k in enumerate(settings(obj).keyframes):
        if k.frame == int(frame):
            return i
    return -1


def add_keyframe(obj, frame, cwf, kind='IMPORTED', mesh=None, replace=True):
    """Store ``cwf`` as the keyframe at ``frame`` (replacing one there if ``replace``).

    Parameters
    ----------
    cwf : core.cwf.CWF    omega (e,), amp (n,), z (n,) unit phase, on the object's rest mesh
    kind : 'DESIGNED' | 'EDIT' | 'IMPORTED'
    mesh : core.TriMesh   the rest mesh (computed from ``obj`` if None)

    Returns the index of the keyframe after sorting by frame.
    """
    s = settings(obj)
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    i = find_keyframe(obj, frame)
    if i >= 0 and not replace:
        raise _core.CWFError(f"frame: object '{obj.name}' already has a keyframe at frame {frame}")
    if i >= 0:
        item = s.keyframes[i]
        write_arrays(item, mesh, cwf)   # validates before anything else changes
    else:
        omega, amp, z = _core.core.cwf.validate_cwf(mesh, cwf.omega, cwf.amp, cwf.z)
        item = s.keyframes.add()
        item.uid = s.next_uid
        s.next_uid += 1
        write_arrays(item, mesh, _core.core.cwf.CWF(omega, amp, z))
    item.frame = int(frame)
    item.kind = kind
    uid = item.uid
    s.active_keyframe = next(j for j, k in enumerate(s.keyframes) if k.uid == uid)
    sort_keyframes(obj)
    return s.active_keyframe


def set_keyframe_arrays(obj, keyframe, cwf, mesh=None):
    """Replace the arrays of an existing keyframe (item or index)."""
    item = _resolve(obj, keyframe)
    mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
    write_arrays(item, mesh, cwf)


def get_keyframe_arrays(obj, keyframe, mesh=None, check=True):
    """The ``core.cwf.CWF`` of one keyframe; TopologyMismatchError if the mesh changed."""
    item = _resolve(obj, keyframe)
    if check:
        mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
        check_topology(obj, item, mesh)
    return read_arrays(item)


def get_keyframes(obj, mesh=None, check=True):
    """All keyframes with arrays, sorted by frame: list of (frame, kind, CWF).

    Every keyframe is checked against the current topology first (all or nothing)."""
    s = settings(obj)
    items = sorted(s.keyframes, key=lambda k: k.frame)
    if check and items:
        mesh = bridge.mesh_to_trimesh(obj) if mesh is None else mesh
        for it in items:
            check_topology(obj, it, mesh)
    return [(it.frame, it.kind, read_arrays(it)) for it in items if has_arrays(it)]


def remove_keyframe(obj, keyframe):
    """Remove a keyframe (item or index)."""
    s = settings(obj)
    item = _resolve(obj, keyframe)
    idx = next(i for i, k in enumerate(s.keyframes) if k.uid == item.uid)
    s.keyframes.remove(idx)
    s.active_keyframe = min(s.active_keyframe, max(len(s.keyframes) - 1, 0))


def duplicate_keyframe(obj, keyframe, frame):
    """Copy a keyframe (arrays, kind) to ``frame``; returns the new index."""
    item = _resolve(obj, keyframe)
    read_arrays(item)          # raises if the item has no arrays
    kind = item.kind
    s = settings(obj)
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
    sort_keyframes(obj)
    return s.active_keyframe
