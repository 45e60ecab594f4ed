"""``python -m core edit | design | stripes`` (core/cli/edit.py, design.py, stripes.py)."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from core.cli import main
from core.io import read_amp, read_omega, read_zvals, write_obj
from core.mesh import TriMesh
from tests.core.fixtures import BUNNY, flat_grid

ROOT = Path(__file__).resolve().parents[2]


def run(argv, capsys):
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def assert_error(rc, err, pattern, out_dir=None):
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert pattern in lines[0], lines[0]
    if out_dir is not None:
        assert not Path(out_dir).exists() or not any(Path(out_dir).iterdir())


def test_edit_bunny_reproduces_frame50(tmp_path, capsys):
    out = tmp_path / "target"
    rc, stdout, err = run(["edit", BUNNY / "data.json", "--out", out], capsys)
    assert rc == 0, err
    om = read_omega(out / "omega.txt")
    amp = read_amp(out / "amp.txt")
    z = read_zvals(out / "zvals.txt")
    assert np.abs(om - read_omega(BUNNY / "refOmega" / "omega_50.txt")).max() < 1e-6
    assert np.abs(amp - read_amp(BUNNY / "refAmp" / "amp_50.txt")).max() < 1e-9
    assert np.abs(z - read_zvals(BUNNY / "optZvals" / "zvals_50.txt")).max() < 1e-8
    assert sorted(p.name for p in out.iterdir()) == [".cwf-output", "amp.txt", "omega.txt",
                                                     "zvals.txt"]


def _bunny_copy(tmp_path, **changes):
    d = tmp_path / "data"
    d.mkdir()
    for name in ("mesh.obj", "omega.txt", "zvals.txt", "amp.txt"):
        shutil.copy(BUNNY / name, d / name)
    cfg = json.loads((BUNNY / "data.json").read_text())
    for k, v in changes.items():
        cfg[k] = v
    (d / "data.json").write_text(json.dumps(cfg))
    return d / "data.json"


def test_edit_bad_inputs(tmp_path, capsys):
    local = json.loads((BUNNY / "data.json").read_text())["region_local_details"][0]
    data = _bunny_copy(tmp_path, region_local_details=[dict(local, face_id=5000)])
    out = tmp_path / "o1"
    rc, _, err = run(["edit", data, "--out", out], capsys)
    assert_error(rc, err, "region_local_details[0]: face_id: face 5000 out of range", out)
    (tmp_path / "data").rename(tmp_path / "data_a")
    data = _bunny_copy(tmp_path, region_local_details=[])
    rc, _, err = run(["edit", data, "--out", out], capsys)
    assert_error(rc, err, "empty region", out)
    rc, _, err = run(["edit", tmp_path / "missing.json", "--out", out], capsys)
    assert_error(rc, err, "cannot read", out)


@pytest.fixture()
def grid_obj(tmp_path):
    V, F = flat_grid(30, 1.0, jitter=0.2)
    path = tmp_path / "grid.obj"
    write_obj(path, V, F)
    return path, TriMesh(V, F)


def test_design_writes_keyframe(tmp_path, grid_obj, capsys):
    mesh_path, mesh = grid_obj
    c = int(np.argmin(np.linalg.norm(mesh.V[:, :2] - 0.5, axis=1)))
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"mesh_name": "grid.obj", "sources": [
        {"vertex": c, "direction": [1, 0, 0], "wavelength": 0.2, "amplitude": 0.01,
         "distance": 0.3}]}))
    out = tmp_path / "kf"
    rc, _, err = run(["design", spec, "--out", out], capsys)      # mesh from mesh_name
    assert rc == 0, err
    om = read_omega(out / "omega.txt", mesh.n_edges)
    amp = read_amp(out / "amp.txt", mesh.n_vertices)
    z = read_zvals(out / "zvals.txt", mesh.n_vertices)
    np.testing.assert_allclose(np.abs(z), amp, rtol=1e-12, atol=1e-300)
    assert abs(amp[c] / 0.01 - 1) < 0.01 and np.any(amp == 0)
    # the phase advances along +x by 2π/0.2 per unit at the source
    E = mesh.E
    e = np.flatnonzero((E[:, 0] == c) | (E[:, 1] == c))
    dx = mesh.V[E[e, 1]] - mesh.V[E[e, 0]]
    np.testing.assert_allclose(om[e], dx @ [2 * np.pi / 0.2, 0, 0], rtol=1e-6, atol=1e-9)
    # global pattern form
    spec.write_text(json.dumps({"global": {"wavelength": 0.1, "amplitude": 0.02,
                                           "direction": [0, 1, 0]}}))
    rc, _, err = run(["design", spec, "--mesh", mesh_path, "--out", tmp_path / "g"], capsys)
    assert rc == 0, err
    np.testing.assert_allclose(read_amp(tmp_path / "g" / "amp.txt"), 0.02)


@pytest.mark.parametrize("src,msg", [
    ({"face": 99999, "direction": [1, 0, 0], "wavelength": 0.1, "amplitude": 0.01,
      "radius": 2}, "sources[0]: face: face 99999 out of range for 1800 faces"),
    ({"vertex": 3, "direction": [1, 0, 0], "wavelength": 0.0, "amplitude": 0.01, "radius": 2},
     "sources[0]: wavelength: expected > 0 (scene units), got 0.0"),
    ({"vertex": 3, "direction": [1, 0, 0], "wavelength": 0.1, "amplitude": -0.5, "radius": 2},
     "sources[0]: amplitude: expected > 0 (scene units), got -0.5"),
    ({"vertex": 3, "direction": [1, 0, 0], "wavelength": 0.1, "amplitude": 0.1, "radius": 0},
     "sources[0]: radius: expected an integer >= 1, got 0"),
    ({"vertex": 3, "direction": [1, 0, 0], "wavelenght": 0.1, "amplitude": 0.1, "radius": 2},
     "sources[0]: unknown key 'wavelenght'"),
    (None, "sources: expected at least one source, got none"),
])
def test_design_bad_specs(tmp_path, grid_obj, capsys, src, msg):
    mesh_path, _ = grid_obj
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"sources": [] if src is None else [src]}))
    out = tmp_path / "never"
    rc, _, err = run(["design", spec, "--mesh", mesh_path, "--out", out], capsys)
    assert_error(rc, err, msg, out)
    assert not out.exists()


def test_design_other_errors(tmp_path, grid_obj, capsys):
    mesh_path, _ = grid_obj
    spec = tmp_path / "spec.json"
    spec.write_text("{\"sources\": [")
    rc, _, err = run(["design", spec, "--mesh", mesh_path, "--out", tmp_path / "x"], capsys)
    assert_error(rc, err, "invalid JSON", tmp_path / "x")
    # the reference's design.json has no source points
    rc, _, err = run(["design", BUNNY / "design.json", "--out", tmp_path / "x"], capsys)
    assert_error(rc, err, "nothing to design", tmp_path / "x")
    spec.write_text(json.dumps({"sources": []}))
    rc, _, err = run(["design", spec, "--out", tmp_path / "x"], capsys)
    assert_error(rc, err, "no --mesh given", tmp_path / "x")


def test_stripes_cli(tmp_path, capsys):
    out = tmp_path / "z.txt"
    rc, _, err = run(["stripes", BUNNY / "mesh.obj", "--omega", BUNNY / "omega.txt",
                      "--amp", BUNNY / "amp.txt", "--out", out], capsys)
    assert rc == 0, err
    z = read_zvals(out)
    ref = read_zvals(BUNNY / "zvals.txt")
    d = z * np.conj(ref)
    d *= np.conj(d.sum()) / abs(d.sum())
    assert np.abs(np.angle(d)).max() < 2e-7
    bad = tmp_path / "short.txt"
    bad.write_text("0.1\n0.2\n")
    rc, _, err = run(["stripes", BUNNY / "mesh.obj", "--omega", bad, "--out",
                      tmp_path / "z2.txt"], capsys)
    assert_error(rc, err, "expected 1500 edge lines, got 2")
    assert not (tmp_path / "z2.txt").exists()


def test_module_entry_point(tmp_path):
    """Real process: exit status 2 and one stderr line."""
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"sources": [{"vertex": 10 ** 6, "direction": [1, 0, 0],
                                             "wavelength": 1, "amplitude": 1, "radius": 1}]}))
    p = subprocess.run([sys.executable, "-m", "core", "design", str(spec), "--mesh",
                        str(BUNNY / "mesh.obj"), "--out", str(tmp_path / "o")],
                       cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 2
    assert p.stderr.strip().count("\n") == 0
    assert "vertex: vertex 1000000 out of range for 502 vertices" in p.stderr
    assert not (tmp_path / "o").exists()
