import json
import os
import warnings

import numpy as np
import pytest

from core import io
from core.errors import CWFError, TopologyMismatchError
from core.mesh import TriMesh
from tests.core.fixtures import BUNNY, bunny


def test_obj_round_trip(tmp_path):
    V, F = bunny()
    p = tmp_path / "m.obj"
    io.write_obj(p, V, F)
    V2, F2 = io.read_obj(p)
    assert np.array_equal(F2, F)
    assert np.abs(V2 - V).max() <= 1e-15 * np.abs(V).max() * 10


def test_obj_triangulates_quads_with_warning(tmp_path):
    p = tmp_path / "q.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1 4/1\n")
    with pytest.warns(UserWarning, match="1 polygons with more than 3 corners"):
        V, F = io.read_obj(p)
    assert F.tolist() == [[0, 1, 2], [0, 2, 3]]
    TriMesh(V, F)


def test_obj_negative_indices(tmp_path):
    p = tmp_path / "n.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n")
    assert io.read_obj(p)[1].tolist() == [[0, 1, 2]]


def test_obj_errors_name_file_and_line(tmp_path):
    p = tmp_path / "bad.obj"
    p.write_text("v 0 0 0\nv 1 x 0\n")
    with pytest.raises(CWFError, match=r"bad.obj:2: bad vertex line"):
        io.read_obj(p)
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(CWFError, match=r"bad.obj: face 0 refers to vertex 9 of 3"):
        io.read_obj(p)
    with pytest.raises(CWFError, match=r"missing.obj: cannot read"):
        io.read_obj(tmp_path / "missing.obj")


def test_reference_txt_round_trip_bit_exact(tmp_path):
    rng = np.random.default_rng(1)
    om = rng.normal(size=50) * 10 ** rng.uniform(-8, 3, 50)
    z = rng.normal(size=20) + 1j * rng.normal(size=20)
    a = np.abs(z)
    io.write_omega(tmp_path / "o.txt", om)
    io.write_zvals(tmp_path / "z.txt", z)
    io.write_amp(tmp_path / "a.txt", a)
    assert np.array_equal(io.read_omega(tmp_path / "o.txt", 50), om)    # 19 digits: exact
    assert np.array_equal(io.read_zvals(tmp_path / "z.txt", 20), z)
    assert np.array_equal(io.read_amp(tmp_path / "a.txt", 20), a)
    lines = (tmp_path / "o.txt").read_text().splitlines()
    assert len({len(s) for s in lines}) == 1         # right-aligned column


def test_reference_files_load_and_reproduce_format(tmp_path):
    m = TriMesh(*bunny())
    om = io.read_omega(BUNNY / "omega.txt", m.n_edges)
    io.write_omega(tmp_path / "o.txt", om)
    assert (tmp_path / "o.txt").read_text() == (BUNNY / "omega.txt").read_text()
    z = io.read_zvals(BUNNY / "zvals.txt", m.n_vertices)
    assert np.abs(np.abs(z) - io.read_amp(BUNNY / "amp.txt")).max() < 1e-17


def test_two_column_omega(tmp_path):
    p = tmp_path / "o2.txt"
    p.write_text("1.5 -1.5\n0.25 0.75\n")
    assert np.allclose(io.read_omega(p), [1.5, -0.25])


def test_txt_errors(tmp_path):
    p = tmp_path / "o.txt"
    p.write_text("1\n2\n")
    with pytest.raises(CWFError, match=r"o.txt: expected 3 edge lines, got 2"):
        io.read_omega(p, 3)
    p.write_text("1\n2 3\n")
    with pytest.raises(CWFError, match=r"o.txt:2: expected 1 columns, got 2"):
        io.read_omega(p)
    p.write_text("1\nabc\n")
    with pytest.raises(CWFError, match=r"non-numeric"):
        io.read_omega(p)
    p.write_text("1\nnan\n")
    with pytest.raises(CWFError, match=r"o.txt:2: non-finite value"):
        io.read_omega(p)
    p.write_text("1\n-2\n")
    with pytest.raises(CWFError, match=r"o.txt:2: negative amplitude"):
        io.read_amp(p)
    with pytest.raises(CWFError, match=r"zvals needs 2 columns"):
        io.read_zvals(p)


def test_load_reference_bunny():
    ref = io.load_reference(BUNNY / "data.json")
    assert ref.V.shape == (502, 3) and ref.omega0.shape == (1500,)
    assert ref.z0_from_file and ref.omega1 is None
    assert ref.config["num_frame"] == 51 and ref.config["spatial_ratio"]["amp_ratio"] == 1000.0
    assert ref.config["init_zvals"] == "zvals.txt"     # the file's "init_zvls" is ignored


def test_load_reference_target_files(tmp_path):
    import shutil
    for name in ("data.json", "mesh.obj", "omega.txt", "zvals.txt", "amp.txt"):
        shutil.copy(BUNNY / name, tmp_path / name)
    shutil.copy(BUNNY / "refOmega/omega_50.txt", tmp_path / "omega_tar.txt")
    shutil.copy(BUNNY / "optZvals/zvals_50.txt", tmp_path / "zvals_tar.txt")
    ref = io.load_reference(tmp_path / "data.json")
    assert ref.omega1.shape == (1500,) and np.abs(ref.amp1 - np.abs(ref.z1)).max() == 0


def test_data_json_errors(tmp_path):
    p = tmp_path / "data.json"
    p.write_text("{bad json")
    with pytest.raises(CWFError, match=r"data.json:1: invalid JSON"):
        io.read_data_json(p)
    p.write_text(json.dumps({"num_frame": 3}))
    with pytest.raises(CWFError, match=r"missing key 'mesh_name'"):
        io.read_data_json(p)
    p.write_text(json.dumps({"mesh_name": "m.obj", "num_frame": 1}))
    with pytest.raises(CWFError, match=r"data.json: num_frame: expected an integer 2 .. 1000000, got 1$"):
        io.read_data_json(p)


def test_sequence_npz_round_trip_and_fingerprint(tmp_path):
    m = TriMesh(*bunny())
    rng = np.random.default_rng(2)
    om = rng.normal(size=(3, m.n_edges))
    a = rng.uniform(size=(3, m.n_vertices))
    z = np.exp(1j * rng.normal(size=(3, m.n_vertices)))
    p = tmp_path / "seq.npz"
    io.save_sequence(p, m.fingerprint, [0, 10, 20], om, a, z)
    d = io.load_sequence(p, m.fingerprint)
    assert np.array_equal(d["omega"], om) and np.array_equal(d["z"], z)
    assert d["frames"].tolist() == [0, 10, 20]
    with pytest.raises(TopologyMismatchError, match="different mesh topology"):
        io.load_sequence(p, "0" * 40)
    with pytest.raises(CWFError, match="frame counts differ"):
        io.save_sequence(p, m.fingerprint, [0, 1], om, a, z)


def test_atomic_write_leaves_no_partial_file(tmp_path):
    p = tmp_path / "out.txt"
    p.write_text("old")
    with pytest.raises(RuntimeError):
        with io.atomic_write(p) as fh:
            fh.write("partial")
            raise RuntimeError("interrupted")
    assert p.read_text() == "old"
    assert os.listdir(tmp_path) == ["out.txt"]          # temp file removed
    q = tmp_path / "new.txt"

    class Boom:   # a value whose formatting fails half-way through the write
        def __array__(self, *a, **k):
            raise RuntimeError("boom")
    with pytest.raises(RuntimeError):
        with io.atomic_write(q) as fh:
            fh.write("x")
            np.asarray(Boom())
    assert not q.exists() and os.listdir(tmp_path) == ["out.txt"]


def test_drop_unreferenced():
    V = np.arange(15.0).reshape(5, 3)
    F = np.array([[0, 2, 4]])
    V2, F2, kept = io.drop_unreferenced(V, F)
    assert kept.tolist() == [0, 2, 4] and F2.tolist() == [[0, 1, 2]]
    assert np.array_equal(V2, V[[0, 2, 4]])
