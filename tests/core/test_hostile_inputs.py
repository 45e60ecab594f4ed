"""Issue 11's promise over every command and reader, on generated bad input: exit code 2,
one ``error:`` line naming the file, nothing changed (folder hashes), no NaN written, no
traceback (an exception escaping ``core.cli.main`` fails the test)."""
import json
import shutil

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.cli import main
from tests.core.hostile import assert_finite_outputs, assert_refused, make_dataset, tree_hash

SETTINGS = settings(max_examples=30, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("pristine") / "ds").parent


def fresh(tmp_path, pristine):
    work = tmp_path / "w"
    if work.exists():
        shutil.rmtree(work)
    shutil.copytree(pristine, work / "ds")
    return work, work / "ds"


def run(argv, capsys):
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.err


def commands(ds, out):
    """Every command on the data set, writing to ``out``."""
    m, o, z = ds / "mesh.obj", ds / "omega.txt", ds / "zvals.txt"
    return {
        "upsample": ["upsample", m, "--omega", o, "--zvals", z, "--levels", 1,
                     "--out", out / "w.obj"],
        "stripes": ["stripes", m, "--omega", o, "--amp", ds / "amp.txt",
                    "--out", out / "z.txt"],
        "edit": ["edit", ds / "data.json", "--out", out / "edit"],
        "interpolate": ["interpolate", ds / "data.json", "--out", out / "interp",
                        "--method", "linear", "--quiet"],
    }


def check(rc, err, ds, work_before, out, names):
    """The promise for any run: 0 with finite outputs, or 2 refused with nothing changed."""
    assert "Traceback" not in err
    if rc == 0:
        assert_finite_outputs(out)
        return
    assert_refused(rc, err, names, [(ds, work_before), (out, "missing")])


# ------------------------------------------------------------------ corrupted text files
BAD_TOKENS = st.sampled_from(["nan", "inf", "-inf", "1e308", "1e400", "x", "\xff", "", "0x10",
                              "1" * 400, "1e23", "-0", "9" * 30])
BAD_BYTES = st.binary(min_size=1, max_size=40)


@SETTINGS
@given(which=st.sampled_from(["mesh.obj", "omega.txt", "zvals.txt", "amp.txt",
                              "omega_tar.txt", "zvals_tar.txt"]),
       kind=st.sampled_from(["token", "bytes", "truncate", "face"]),
       line=st.integers(0, 200), token=BAD_TOKENS, raw=BAD_BYTES,
       command=st.sampled_from(["upsample", "stripes", "edit", "interpolate"]))
def test_corrupted_files(tmp_path, pristine, capsys, which, kind, line, token, raw, command):
    work, ds = fresh(tmp_path, pristine)
    p = ds / which
    data = p.read_bytes()
    lines = data.split(b"\n")
    i = line % max(1, len(lines) - 1)
    if kind == "token":
        parts = lines[i].split(b" ")
        parts[-1] = token.encode("utf-8", "surrogateescape") if token != "\xff" else b"\xff"
        lines[i] = b" ".join(parts)
    elif kind == "bytes":
        lines[i] = raw
    elif kind == "truncate":
        lines = lines[:i]
    else:
        lines.insert(i, b"f 1 2 " + str(10 ** 23).encode())
    p.write_bytes(b"\n".join(lines))
    before = tree_hash(ds)
    out = work / "out"
    rc, err = run(commands(ds, out)[command], capsys)
    check(rc, err, ds, before, out, [ds])


# ------------------------------------------------------------------ data.json fields
JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-10 ** 30, 10 ** 30)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12),
    lambda children: st.lists(children, max_size=3)
    | st.dictionaries(st.text(max_size=6), children, max_size=3), max_leaves=6)
KEYS = ["mesh_name", "init_omega", "init_zvals", "init_amp", "tar_omega", "tar_zvals",
        "num_frame", "upsampled_times", "wrinkle_amp_ratio", "spatial_ratio",
        "region_local_details", "region_global_details"]


@SETTINGS
@given(key=st.sampled_from(KEYS), value=JSON_VALUES,
       command=st.sampled_from(["edit", "interpolate"]))
def test_data_json_fields(tmp_path, pristine, capsys, key, value, command):
    work, ds = fresh(tmp_path, pristine)
    cfg = json.loads((ds / "data.json").read_text())
    cfg[key] = value
    (ds / "data.json").write_text(json.dumps(cfg))      # NaN/Infinity tokens included
    before = tree_hash(ds)
    out = work / "out"
    rc, err = run(commands(ds, out)[command], capsys)
    check(rc, err, ds, before, out, [ds])


@pytest.mark.parametrize("text", ['{"mesh_name": "mesh.obj", "num_frame": ' + "[" * 100000,
                                  "[" * 100000 + "]" * 100000,
                                  '{"mesh_name": "mesh.obj", "num_frame": ' + "9" * 5000 + "}",
                                  '{"mesh_name": "mesh.obj", "num_frame": Infinity}',
                                  '{"mesh_name": "mesh.obj", "wrinkle_amp_ratio": NaN}',
                                  '{"mesh_name": 5}', '"just a string"'])
def test_hostile_json(tmp_path, pristine, capsys, text):
    work, ds = fresh(tmp_path, pristine)
    (ds / "data.json").write_text(text)
    before = tree_hash(ds)
    for command in ("edit", "interpolate"):
        rc, err = run(commands(ds, work / "out")[command], capsys)
        assert_refused(rc, err, [ds / "data.json"], [(ds, before), (work / "out", "missing")])


@SETTINGS
@given(sources=JSON_VALUES, extra=st.dictionaries(
    st.sampled_from(["t_coef", "s_coef", "amplitude_scaling", "global", "mesh_name"]),
    JSON_VALUES, max_size=2))
def test_design_specs(tmp_path, pristine, capsys, sources, extra):
    work, ds = fresh(tmp_path, pristine)
    spec = dict({"mesh_name": "mesh.obj", "sources": sources}, **extra)
    (ds / "spec.json").write_text(json.dumps(spec))
    before = tree_hash(ds)
    out = work / "out"
    rc, err = run(["design", ds / "spec.json", "--out", out], capsys)
    check(rc, err, ds, before, out, [ds])


# ------------------------------------------------------------------ outputs vs inputs
def test_outputs_never_replace_inputs(tmp_path, pristine, capsys):
    work, ds = fresh(tmp_path, pristine)
    other = work / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    m, o, z = ds / "mesh.obj", ds / "omega.txt", ds / "zvals.txt"
    up = ["upsample", m, "--omega", o, "--zvals", z, "--levels", 1]
    cases = [
        (["interpolate", ds / "data.json", "--out", ds, "--quiet"], ds),
        (["interpolate", ds / "data.json", "--out", work, "--quiet"], work),
        (["interpolate", ds / "data.json", "--out", other, "--quiet"], other),
        (["edit", ds / "data.json", "--out", ds], ds),
        (["edit", ds / "data.json", "--out", other], other),
        (["design", ds / "data.json", "--out", ds], ds),
        (up + ["--out", m], m), (up + ["--out", o], o),
        (up + ["--out", work / "a.obj", "--fields", z], z),
        (up + ["--out", work / "a.obj", "--fields", work / "a.obj"], work / "a.obj"),
        (["stripes", m, "--omega", o, "--out", o], o),
        (up + ["--out", ds], ds),
    ]
    for argv, named in cases:
        before, before_other = tree_hash(ds), tree_hash(other)
        rc, err = run(argv, capsys)
        assert_refused(rc, err, [named], [(ds, before), (other, before_other)])


def test_an_output_folder_is_replaced_only_by_the_command_that_wrote_it(tmp_path, pristine,
                                                                        capsys):
    """``interpolate`` into ``edit``'s output folder (and back) is refused, nothing changed;
    the same command may replace its own output."""
    work, ds = fresh(tmp_path, pristine)
    out = work / "out"
    edit = ["edit", ds / "data.json", "--out", out]
    interp = ["interpolate", ds / "data.json", "--out", out, "--method", "linear", "--quiet"]
    assert run(edit, capsys)[0] == 0
    before = tree_hash(out)
    rc, err = run(interp, capsys)
    assert_refused(rc, err, [out], [(out, before)])
    assert "holds the output of 'edit'" in err
    assert run(edit, capsys)[0] == 0                      # its own command: replaced
    assert tree_hash(out) == before


def test_files_outside_the_data_folder(tmp_path, pristine, capsys):
    work, ds = fresh(tmp_path, pristine)
    shutil.copy(ds / "omega.txt", work / "secret.txt")
    for name in ("../secret.txt", str(work / "secret.txt"), "/dev/zero"):
        cfg = json.loads((ds / "data.json").read_text())
        cfg["init_omega"] = name
        (ds / "data.json").write_text(json.dumps(cfg))
        before = tree_hash(ds)
        rc, err = run(["interpolate", ds / "data.json", "--out", work / "o", "--quiet"], capsys)
        assert_refused(rc, err, [ds / "data.json"], [(ds, before)])
        assert "outside the data folder" in err
    rc, err = run(["interpolate", ds / "data.json", "--out", work / "o", "--quiet",
                   "--allow-outside"], capsys)
    assert_refused(rc, err, ["/dev/zero"], [(ds, before)])
    assert "not a regular file" in err
    secret = tmp_path / "s.obj"
    secret.write_text("v my-secret-token-123 0 0\n")
    rc, err = run(["stripes", secret, "--omega", ds / "omega.txt", "--out", work / "z"], capsys)
    assert_refused(rc, err, [secret], [])
    assert "secret-token" not in err


# ------------------------------------------------------------------ sizes and budget
def test_budget_refuses_before_allocating(tmp_path, pristine, capsys):
    work, ds = fresh(tmp_path, pristine)
    cfg = json.loads((ds / "data.json").read_text())
    cfg["num_frame"] = 1_000_000
    (ds / "data.json").write_text(json.dumps(cfg))
    before = tree_hash(ds)
    rc, err = run(["interpolate", ds / "data.json", "--out", work / "o", "--quiet",
                   "--max-memory", "200M"], capsys)
    assert_refused(rc, err, [ds / "data.json"], [(ds, before)])
    assert "1000000 frames × 42 vertices needs about" in err and "--guide-frames" in err
    rc, err = run(["upsample", ds / "mesh.obj", "--omega", ds / "omega.txt", "--zvals",
                   ds / "zvals.txt", "--levels", 7, "--out", work / "w.obj",
                   "--max-memory", "100M"], capsys)
    assert_refused(rc, err, [ds / "mesh.obj"], [(ds, before)])
    assert "fewer --levels" in err
    for bad in ("-1", "lots", "0"):
        rc, err = run(["upsample", ds / "mesh.obj", "--omega", ds / "omega.txt", "--zvals",
                       ds / "zvals.txt", "--out", work / "w.obj", "--max-memory", bad], capsys)
        assert_refused(rc, err, ["--max-memory"], [(ds, before)])
    cfg["num_frame"], cfg["upsampled_times"] = 3, 8
    (ds / "data.json").write_text(json.dumps(cfg))
    rc, err = run(["interpolate", ds / "data.json", "--out", work / "o", "--quiet"], capsys)
    assert_refused(rc, err, [ds / "data.json"], [])
    assert "upsampled_times: expected an integer 0 .. 7, got 8" in err


def test_huge_values_never_reach_the_output(tmp_path, pristine, capsys):
    work, ds = fresh(tmp_path, pristine)
    z = np.loadtxt(ds / "zvals.txt")
    np.savetxt(ds / "zvals.txt", z * 1e11)      # in range for the reader, huge wrinkles
    rc, err = run(["upsample", ds / "mesh.obj", "--omega", ds / "omega.txt", "--zvals",
                   ds / "zvals.txt", "--levels", 1, "--displacement-scale", "1e6",
                   "--out", work / "w.obj"], capsys)
    assert rc in (0, 2) and "Traceback" not in err
    if rc == 0:
        assert_finite_outputs(work)
    rc, err = run(["upsample", ds / "mesh.obj", "--omega", ds / "omega.txt", "--zvals",
                   ds / "zvals.txt", "--displacement-scale", "nan", "--out", work / "x.obj"],
                  capsys)
    assert_refused(rc, err, ["--displacement-scale"], [])
