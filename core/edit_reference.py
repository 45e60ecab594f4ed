"""Region edits in the reference data format (ALGORITHMS.md A §3): data.json's
region_local_details / region_global_details turned into :class:`core.edit.VertexOps` and
applied by the edit pipeline of :mod:`core.edit` (the ``python -m core edit`` command and
the reference interpolation's target keyframe)."""
from __future__ import annotations

import numpy as np

from .cwf import unit_phase, validate_cwf
from .edit import VertexOps, run_edit
from .errors import CWFError
from .regions import labels_from_reference

__all__ = ["ops_from_reference", "edit_from_reference"]


_MOTIONS = ("None", "Rotate", "Enlarge")


def _ref_op(ent, value_key, where):
    motion = ent.get("omega_operation_motion", "None")
    if motion not in _MOTIONS:
        motion = "None"              # the reference: any other string → None (A §3.2)
    try:
        value = float(ent.get(value_key, 0.0 if motion == "Rotate" else 1.0))
        m = float(ent.get("amp_operation_value", 1.0))
    except (TypeError, ValueError):
        raise CWFError(f"{where}: {value_key}/amp_operation_value must be numbers") from None
    coupled = bool(ent.get("amp_omega_coupling", False))
    if motion == "Enlarge" and value <= 0:
        raise CWFError(f"{where}.{value_key}: Enlarge factor must be > 0, got {value}")
    if m < 0:
        raise CWFError(f"{where}.amp_operation_value: expected >= 0, got {m}")
    if motion == "None":
        return None
    angle = np.deg2rad(value) if motion == "Rotate" else 0.0
    scale = value if motion == "Enlarge" else 1.0
    return angle, scale, (1.0 if coupled else m), coupled


def ops_from_reference(mesh, config):
    """Vertex operations, labels and the whole-mesh flag of a data.json (A §3.1–3.2).

    Returns (ops : VertexOps, labels : RegionLabels, whole_mesh : bool)."""
    labels, regions = labels_from_reference(mesh, config)
    glob = config.get("region_global_details") or {}
    if not isinstance(glob, dict):
        raise CWFError("region_global_details: expected an object")
    ops = VertexOps.none(mesh.n_vertices)
    select_all = bool(glob.get("select_all", False))
    if select_all:
        op = _ref_op(glob, "omega_operation_value", "region_global_details")
        if op is not None:
            ops.set(np.ones(mesh.n_vertices, bool), *op)
    for i, (ent, reg) in enumerate(zip(config.get("region_local_details") or [], regions)):
        where = f"region_local_details[{i}]"
        if "omega_opereation_value" not in ent:
            raise CWFError(f"{where}: missing key 'omega_opereation_value' (sic)")
        op = _ref_op(ent, "omega_opereation_value", where)
        vm = reg.vertices(mesh)
        if op is None:
            ops.edited[vm] = False
        else:
            ops.set(vm, *op)
    if not regions and not select_all:
        raise CWFError("data.json: no region_local_details and select_all is false: "
                       "empty region, nothing to edit")
    return ops, labels, (select_all and not regions)


def edit_from_reference(mesh, omega0, z0_full, config, *, solver=None):
    """The reference's target keyframe from data.json's region details (A §3).

    Parameters
    ----------
    mesh : TriMesh
    omega0 : (e,) float64      keyframe-0 ω (omega.txt)
    z0_full : (n,) complex128  keyframe-0 full z (zvals.txt); a⁰ = |z⁰|
    config : dict              :func:`core.io.read_data_json` output

    Returns
    -------
    omega1 (e,), amp1 (n,), z1_full (n,) complex128 — the reference formats' target
    (refOmega/omega_{K−1}, refAmp/amp_{K−1}, optZvals/zvals_{K−1}).
    """
    omega0, _, z0_full = validate_cwf(mesh, omega0, None, z0_full)
    ops, labels, whole = ops_from_reference(mesh, config)
    amp0 = np.abs(z0_full)
    z0_unit = unit_phase(z0_full)
    kf, z1 = run_edit(mesh, omega0, amp0, z0_unit, z0_full, ops, labels, whole, solver)
    return kf.omega, kf.amp, z1
