"""The parent–worker wire protocol of :mod:`.processes` and :mod:`.worker`.

A message is an 8-byte little-endian length, then a pickle (protocol 4) of plain values and
numpy arrays (:func:`send`, :func:`recv`). A segment task travels as plain arrays and values
(:func:`payload`, built in the parent) and is solved in the worker by :func:`run_payload`.
"""
from __future__ import annotations

import pickle
import struct
from dataclasses import asdict

import numpy as np

from ..cwf import CWF, Keyframe
from ..mesh import TriMesh
from .options import NewtonOptions
from .segments import solve_segment

__all__ = ["send", "recv", "payload", "run_payload"]

_HEADER = struct.Struct("<Q")


def send(stream, obj):
    """Write one message: 8-byte length, pickle."""
    data = pickle.dumps(obj, protocol=4)
    stream.write(_HEADER.pack(len(data)) + data)
    stream.flush()


def recv(stream):
    """Read one message (EOFError at the end of the stream)."""
    head = stream.read(_HEADER.size)
    if len(head) < _HEADER.size:
        raise EOFError
    n = _HEADER.unpack(head)[0]
    data = stream.read(n)
    if len(data) < n:
        raise EOFError
    return pickle.loads(data)


def payload(mesh, task):
    """A segment task as plain arrays and values (unpickled without this package)."""
    t = dict(task)
    kfs = [(int(k.frame), np.asarray(k.cwf.omega), np.asarray(k.cwf.amp), np.asarray(k.cwf.z))
           for k in (t.pop("kf_a"), t.pop("kf_b"))]
    region = t.pop("region", None)
    if region is not None:
        region = np.asarray(getattr(region, "face_labels", region))
    opts = t.pop("solver_options", None)
    if isinstance(opts, NewtonOptions):
        opts = asdict(opts)
    return {"V": np.asarray(mesh.V), "F": np.asarray(mesh.F), "kfs": kfs, "region": region,
            "solver_options": opts, "weights": t.pop("weights", None), "kwargs": t}


def run_payload(p, progress):
    """Solve one :func:`payload` (in the worker)."""
    mesh = TriMesh(p["V"], p["F"], validate=False)
    ka, kb = (Keyframe(f, CWF(o, a, z)) for f, o, a, z in p["kfs"])
    return solve_segment(mesh, ka, kb, region=p["region"], solver_options=p["solver_options"],
                         weights=p["weights"], progress=progress, **p["kwargs"])
