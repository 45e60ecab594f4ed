"""``python -m core interpolate``: output layout and formats, summary, errors, nothing written on
error or cancel."""
import json
import shutil

import numpy as np

import core.io
from core.cli import interpolate as cli_interpolate
from core.cli import main
from core.errors import Cancelled
from core.io import read_amp, read_obj, read_omega, read_zvals
from tests.core.fixtures import BUNNY


def _data(tmp_path, num_frame=None, upsampled_times=None, target=True):
    d = tmp_path / "data"
    d.mkdir()
    for name in ("mesh.obj", "omega.txt", "zvals.txt", "amp.txt"):
        shutil.copy(BUNNY / name, d / name)
    cfg = json.loads((BUNNY / "data.json").read_text())
    if num_frame is not None:
        cfg["num_frame"] = num_frame
    if upsampled_times is not None:
        cfg["upsampled_times"] = upsampled_times
    (d / "data.json").write_text(json.dumps(cfg))
    if target:
        shutil.copy(BUNNY / "refOmega" / "omega_50.txt", d / "omega_tar.txt")
        shutil.copy(BUNNY / "optZvals" / "zvals_50.txt", d / "zvals_tar.txt")
        shutil.copy(BUNNY / "refAmp" / "amp_50.txt", d / "amp_tar.txt")
    return d / "data.json"


def test_linear_writes_reference_layout(tmp_path):
    data = _data(tmp_path)
    out = tmp_path / "out"
    assert main(["interpolate", str(data), "--out", str(out), "--method", "linear",
                 "--quiet"]) == 0
    for sub, stem in (("refOmega", "omega"), ("refAmp", "amp"), ("optOmega", "omega"),
                      ("optZvals", "zvals")):
        files = sorted((out / sub).iterdir())
        assert len(files) == 51 and (out / sub / f"{stem}_50.txt").exists()
    assert np.array_equal(read_zvals(out / "optZvals" / "zvals_0.txt"),
                          read_zvals(BUNNY / "zvals.txt"))
    assert np.abs(read_omega(out / "refOmega" / "omega_10.txt")
                  - read_omega(BUNNY / "refOmega" / "omega_10.txt")).max() <= 1e-6
    assert np.abs(read_amp(out / "refAmp" / "amp_10.txt")
                  - read_amp(BUNNY / "refAmp" / "amp_10.txt")).max() <= 1e-9
    # z = z̃·a with the linear blend of the unit keyframes
    z0, z1 = read_zvals(BUNNY / "zvals.txt"), read_zvals(BUNNY / "optZvals" / "zvals_50.txt")
    a10 = read_amp(BUNNY / "refAmp" / "amp_10.txt")
    zt = 0.8 * z0 / np.abs(z0) + 0.2 * z1 / np.abs(z1)
    assert np.abs(read_zvals(out / "optZvals" / "zvals_10.txt") - zt * a10).max() <= 1e-15
    s = json.loads((out / "summary.json").read_text())
    assert s["method"] == "linear" and s["frames"] == 51
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_cwf_guide_frames_summary(tmp_path):
    data = _data(tmp_path)
    out = tmp_path / "out"
    assert main(["interpolate", str(data), "--out", str(out), "--guide-frames", "11",
                 "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["iterations"] > 0 and s["gradient_norm"] < 1e-3 and s["seconds"] > 0
    assert s["guide_frames"] == 11 and s["final_objective"] < s["initial_objective"]
    assert len(list((out / "optZvals").iterdir())) == 51


def test_upsample_writes_wrinkled_meshes(tmp_path):
    data = _data(tmp_path, num_frame=3, upsampled_times=1)
    out = tmp_path / "out"
    assert main(["interpolate", str(data), "--out", str(out), "--method", "linear",
                 "--upsample", "--quiet"]) == 0
    V, F = read_obj(out / "wrinkledMesh" / "wrinkledMesh_1.obj")
    assert F.shape[0] == 4 * 1000 and V.shape[0] == 502 + 1500
    assert (out / "upsampledAmp" / "upAmp_2.cvs").exists()
    assert (out / "upsampledPhase" / "upPhase0.cvs").exists()


def test_errors_write_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["interpolate", str(tmp_path / "missing.json"), "--out", str(out)]) == 2
    assert capsys.readouterr().err.startswith("error: ")
    assert not out.exists()
    data = _data(tmp_path)
    assert main(["interpolate", str(data), "--out", str(out), "--guide-frames", "1"]) == 2
    assert "--guide-frames: expected 2 .. 51 (num_frame of" in capsys.readouterr().err
    assert not out.exists()


def test_cancel_writes_nothing_and_keeps_old_output(tmp_path, monkeypatch):
    data = _data(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("old")

    def cancelled(*a, **k):
        raise Cancelled("interpolation cancelled")
    monkeypatch.setattr(cli_interpolate, "interpolate_reference", cancelled)
    assert main(["interpolate", str(data), "--out", str(out), "--quiet"]) == 130
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_failure_while_writing_leaves_no_partial_output(tmp_path, monkeypatch):
    data = _data(tmp_path)
    out = tmp_path / "out"

    def boom(*a, **k):
        raise OSError(28, "No space left on device", "somefile")
    monkeypatch.setattr(core.io, "write_zvals", boom)
    assert main(["interpolate", str(data), "--out", str(out), "--method", "linear",
                 "--quiet"]) == 2
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_target_from_edit_when_no_files(tmp_path):
    """Without tar files the target comes from data.json's edit (core.edit)."""
    data = _data(tmp_path, num_frame=3, target=False)
    out = tmp_path / "out"
    assert main(["interpolate", str(data), "--out", str(out), "--method", "linear",
                 "--quiet"]) == 0
    w = read_omega(out / "refOmega" / "omega_2.txt")
    assert np.abs(w - read_omega(BUNNY / "refOmega" / "omega_50.txt")).max() <= 1e-6
