"""Shared helpers of the hostile-input and fault suites: a small data set, folder hashes,
and the exact promise of ``python -m core`` (exit 2, one ``error:`` line naming a file,
nothing changed)."""
import hashlib
import json
import os
from pathlib import Path

import numpy as np

from core.io import write_obj, write_omega, write_zvals, write_amp
from core.mesh import TriMesh
from tests.core.fixtures import icosphere


def make_dataset(folder, num_frame=3):
    """A data set on an icosphere: mesh.obj, keyframe 0 and target files, data.json."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    V, F = icosphere(1)
    mesh = TriMesh(V, F)
    k0, k1 = np.array([6.0, 0, 0]), np.array([0, 6.0, 1.0])
    E = mesh.E
    write_obj(folder / "mesh.obj", V, F)
    write_omega(folder / "omega.txt", (V[E[:, 1]] - V[E[:, 0]]) @ k0)
    write_omega(folder / "omega_tar.txt", (V[E[:, 1]] - V[E[:, 0]]) @ k1)
    write_zvals(folder / "zvals.txt", 0.05 * np.exp(1j * V @ k0))
    write_zvals(folder / "zvals_tar.txt", 0.05 * np.exp(1j * V @ k1))
    write_amp(folder / "amp.txt", np.full(len(V), 0.05))
    cfg = {"mesh_name": "mesh.obj", "num_frame": num_frame, "upsampled_times": 1,
           "wrinkle_amp_ratio": 1.0,
           "spatial_ratio": {"amp_ratio": 1000, "knoppel_ratio": 1000, "edge_ratio": 1000},
           "region_local_details": [],
           "region_global_details": {"select_all": True, "omega_operation_motion": "Rotate",
                                     "omega_operation_value": 30.0,
                                     "amp_operation_value": 1.0}}
    (folder / "data.json").write_text(json.dumps(cfg))
    return folder / "data.json"


def snapshot(folder):
    """{relative path: sha256} of every file under ``folder``."""
    out = {}
    for root, _, files in os.walk(folder):
        for name in files:
            p = Path(root) / name
            out[str(p.relative_to(folder))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def tree_hash(folder):
    """Hash of every name and byte under ``folder`` (symlinks not followed)."""
    h = hashlib.sha256()
    folder = Path(folder)
    if not folder.exists():
        return "missing"
    for root, dirs, files in sorted(os.walk(folder)):
        dirs.sort()
        for name in sorted(files):
            p = Path(root) / name
            h.update(str(p.relative_to(folder)).encode())
            if p.is_file() and not p.is_symlink():
                h.update(p.read_bytes())
        h.update(("dirs:" + ",".join(dirs)).encode())
    return h.hexdigest()


def assert_refused(rc, err, names, watched):
    """rc 2, exactly one line ``error: …`` naming one of ``names``; ``watched`` is a list of
    (folder, hash-before) pairs that must be unchanged."""
    lines = err.strip().splitlines()
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    assert any(str(n) in lines[0] for n in names), (names, lines[0])
    for folder, before in watched:
        assert tree_hash(folder) == before, folder


def assert_finite_outputs(folder):
    """Every number written under ``folder`` is finite (txt, obj, cvs)."""
    for p in Path(folder).rglob("*"):
        if p.suffix in (".txt", ".obj", ".cvs"):
            for line in p.read_text().splitlines():
                for tok in line.replace(",", " ").split():
                    try:
                        v = float(tok)
                    except ValueError:
                        continue
                    assert np.isfinite(v) and abs(v) <= 3.4e38, (p, line)
