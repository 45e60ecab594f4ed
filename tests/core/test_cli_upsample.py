"""``python -m core upsample`` (core/cli/upsample.py): outputs, exit codes, messages."""
import gzip
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from core.cli import main
from core.io import read_obj, write_amp, write_obj, write_omega, write_zvals
from tests.core.fixtures import HOLES

ROOT = Path(__file__).resolve().parents[2]
OMEGA0 = HOLES / "optOmega" / "omega_0.txt"
ZVALS0 = HOLES / "optZvals" / "zvals_0.txt"


def run(argv):
    return main(argv)


def base_args(out, **kw):
    a = ["upsample", str(HOLES / "mesh.obj"), "--omega", str(kw.get("omega", OMEGA0)),
         "--zvals", str(kw.get("zvals", ZVALS0)), "--levels", str(kw.get("levels", 2)),
         "--out", str(out)]
    return a + kw.get("extra", [])


def _gz_obj_vertices(path):
    return np.array([[float(t) for t in ln.split()[1:4]] for ln in gzip.open(path, "rt")
                     if ln.startswith("v ")])


def test_writes_wrinkled_obj_equal_to_reference(tmp_path):
    out, fields = tmp_path / "w.obj", tmp_path / "fine.npz"
    assert run(base_args(out, extra=["--fields", str(fields)])) == 0
    V, F = read_obj(out)
    ref = _gz_obj_vertices(HOLES / "render" / "wrinkledMesh_0.obj.gz")
    assert np.abs(V - ref).max() < 1e-13          # 15 significant digits in both files
    d = np.load(fields)
    assert set(d.files) == {"V", "F", "E", "omega", "amp", "z", "N"}
    n = V.shape[0]
    assert d["V"].shape == (n, 3) and d["N"].shape == (n, 3) and d["z"].dtype == np.complex128
    np.testing.assert_array_equal(d["F"], F)
    np.testing.assert_allclose(d["amp"], np.abs(d["z"]), atol=0)
    assert d["omega"].shape == (d["E"].shape[0],)
    up = _gz_obj_vertices(HOLES / "render" / "upmesh.obj.gz")
    assert np.abs(d["V"] - up).max() < 1e-13
    np.testing.assert_allclose(V, d["V"] + d["z"].real[:, None] * d["N"], atol=1e-14)


def test_scale_and_amp(tmp_path):
    z = np.loadtxt(ZVALS0)
    zc = z[:, 0] + 1j * z[:, 1]
    write_amp(tmp_path / "amp.txt", np.abs(zc))
    write_zvals(tmp_path / "unit.txt", zc / np.abs(zc))
    a, b = tmp_path / "a.obj", tmp_path / "b.obj"
    assert run(base_args(a, levels=1, extra=["--scale", "3"])) == 0
    assert run(base_args(b, levels=1, zvals=tmp_path / "unit.txt",
                         extra=["--displacement-scale", "3", "--amp",
                                str(tmp_path / "amp.txt")])) == 0
    np.testing.assert_allclose(read_obj(a)[0], read_obj(b)[0], atol=1e-14)


def test_scale_is_a_deprecated_alias(tmp_path, capsys):
    a, b = tmp_path / "a.obj", tmp_path / "b.obj"
    assert run(base_args(a, levels=1, extra=["--scale", "2.5"])) == 0
    assert capsys.readouterr().err.strip() == (
        "warning: --scale is deprecated, use --displacement-scale")
    assert run(base_args(b, levels=1, extra=["--displacement-scale", "2.5"])) == 0
    assert a.read_bytes() == b.read_bytes()
    c = tmp_path / "c.obj"
    assert run(base_args(c, levels=1, extra=["--displacement-scale", "1"])) == 0
    assert a.read_bytes() != c.read_bytes()


def _bad_cases(tmp_path):
    short = tmp_path / "short.txt"
    write_omega(short, np.zeros(1369))
    negamp = tmp_path / "neg.txt"
    a = np.ones(476)
    a[3] = -1
    write_amp(negamp, a)
    bowtie = tmp_path / "bowtie.obj"
    write_obj(bowtie, np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0.]]),
              np.array([[0, 1, 2], [0, 3, 4]]))
    return [
        (dict(omega=short), f"error: {short}: expected 1370 edge lines, got 1369"),
        (dict(omega=tmp_path / "missing.txt"), f"error: {tmp_path / 'missing.txt'}: cannot read"),
        (dict(extra=["--amp", str(negamp)]), f"error: {negamp}:4: negative amplitude"),
        (dict(levels=-1), "error: --levels: expected 0..7, got -1"),
        (dict(levels=9), "error: --levels: expected 0..7, got 9"),
        (dict(extra=["--fields", str(tmp_path)]), f"error: {tmp_path}: --fields is a folder, expected a file name"),
        (dict(mesh=bowtie), f"error: {bowtie}: faces: non-manifold vertex 0"),
    ]


def test_bad_input_exit_2_one_line_nothing_written(tmp_path, capsys):
    for kw, msg in _bad_cases(tmp_path):
        before = sorted(os.listdir(tmp_path))
        out = tmp_path / "out.obj"
        argv = base_args(out, **kw)
        if "mesh" in kw:
            argv[1] = str(kw["mesh"])
        assert run(argv) == 2, msg
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("error: "), err
        assert msg in err, (msg, err)
        assert sorted(os.listdir(tmp_path)) == before        # nothing written, no temp left


def test_python_m_core_exit_codes(tmp_path):
    out = tmp_path / "w.obj"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    ok = subprocess.run([sys.executable, "-m", "core", *base_args(out, levels=1)],
                        cwd=ROOT, env=env, capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert out.exists()
    bad = subprocess.run([sys.executable, "-m", "core", *base_args(tmp_path / "x.obj",
                                                                   zvals=OMEGA0)],
                         cwd=ROOT, env=env, capture_output=True, text=True)
    assert bad.returncode == 2
    assert bad.stderr.strip() == f"error: {OMEGA0}: expected 476 vertex lines, got 1370"
    assert not (tmp_path / "x.obj").exists()
    h = subprocess.run([sys.executable, "-m", "core", "upsample", "--help"], cwd=ROOT, env=env,
                       capture_output=True, text=True)
    assert h.returncode == 0
    for flag in ("--omega", "--zvals", "--amp", "--levels", "--out", "--fields", "--displacement-scale",
                 "--scale", "--max-memory",
                 "--fix-boundary"):
        assert flag in h.stdout


def test_existing_output_untouched_on_error(tmp_path):
    out = tmp_path / "w.obj"
    out.write_text("keep me\n")
    short = tmp_path / "short.txt"
    write_omega(short, np.zeros(10))
    assert run(base_args(out, omega=short)) == 2
    assert out.read_text() == "keep me\n"
