"""Segments as the unit of work (issue 13): per-segment solves equal the joint solve, the
content hash, the on-disk cache, parallel solves, per-segment edit regions, resolution ratios."""
import os
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from core.cwf import CWF, Keyframe
from core.errors import Cancelled, CWFError
from core.mesh import TriMesh
from core.regions import FIXED, INTERFACE, SELECTED, Region, RegionLabels
from core.interpolation import (KeyframeTrack, NewtonOptions, SpaceTimeObjective,
                                interpolate_keyframes, kinetic_vertex_weights, newton_pcg)
from core.interpolation.parallel import solve_segments
from core.interpolation.resolution import resolution_factor
from core.interpolation.segment_cache import SegmentCache
from core.interpolation.segments import changed_region_labels, segment_key, solve_segment
from core.subdivision import Upsampler
from tests.core.fixtures import disc

ROOT = Path(__file__).resolve().parents[2]
OPTS = {"grad_tol": 1e-9}


def _rot(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


@pytest.fixture(scope="module")
def flat():
    V, F = disc(rings=4, seed=3)
    return TriMesh(V, F)


def _keyframes(mesh, spec=((0, 0.0), (4, 70.0), (10, 150.0))):
    v0 = np.array([7.0, 0, 0])
    out = []
    for fr, ang in spec:
        v = _rot(np.deg2rad(ang)) @ v0
        out.append(Keyframe(fr, CWF(mesh.d0 @ (mesh.V @ v),
                                    np.ones(mesh.n_vertices) * (1 + fr / 20),
                                    np.exp(1j * (mesh.V @ v + 0.1 * fr)))))
    return out


def _joint(mesh, kfs, frames=None):
    """The joint solve over all frames (one objective, one Newton), as before segments."""
    fr = [k.frame for k in kfs] if frames is None else frames
    track = KeyframeTrack(mesh, fr, [k.cwf.omega for k in kfs], [k.cwf.amp for k in kfs],
                          [k.cwf.z for k in kfs])
    obj = SpaceTimeObjective(mesh, track)
    res = newton_pcg(obj, track.linear_z(), obj.hessian_structure(), NewtonOptions(**OPTS))
    return track, obj, res


def test_segments_give_the_joint_minimum(flat):
    kfs = _keyframes(flat)
    track, obj, res = _joint(flat, kfs)
    seq = interpolate_keyframes(flat, kfs, solver_options=OPTS)
    assert np.abs(seq.z - res.Z).max() <= 1e-6
    # the joint objective is the sum of the segments' objectives, at the same Z
    assert obj.energy(seq.z) == pytest.approx(sum(s["energy"] for s in seq.stats["segments"]),
                                              rel=1e-12)
    assert seq.stats["energy"] == pytest.approx(res.energy, rel=1e-9)
    for s, st in enumerate(seq.stats["segments"]):
        a, b = kfs[s].frame, kfs[s + 1].frame
        t = KeyframeTrack(flat, [a, b], [kfs[s].cwf.omega, kfs[s + 1].cwf.omega],
                          [kfs[s].cwf.amp, kfs[s + 1].cwf.amp], [kfs[s].cwf.z, kfs[s + 1].cwf.z])
        e_joint = SpaceTimeObjective(flat, t).energy(res.Z[a:b + 1])
        assert st["energy"] == pytest.approx(e_joint, rel=1e-6)
        assert st["grad_norm"] < 1e-9


def test_guide_frames_per_segment_equal_the_joint_guides(flat):
    kfs = _keyframes(flat)
    seq = interpolate_keyframes(flat, kfs, guide_frames=6, solver_options=OPTS)
    # joint guide solve: keyframes at the rounded guide positions 0, 2, 5
    g = np.rint(np.array([0, 4, 10]) * 5 / 10).astype(int)
    gtrack, _, res = _joint(flat, kfs, frames=g)
    x = np.concatenate([np.arange(0, 4) / 4 * 2, 2 + np.arange(0, 7) / 6 * 3])
    j = np.minimum(np.floor(x).astype(int), 4)
    u = (x - j)[:, None]
    expect = (1 - u) * res.Z[j] + u * res.Z[j + 1]
    assert np.abs(seq.z - expect).max() <= 1e-6
    assert [s["guide_frames"] for s in seq.stats["segments"]] == [3, 4]


def test_guide_frames_list_gives_each_segment_its_own_count(flat):
    kfs = _keyframes(flat)
    seq = interpolate_keyframes(flat, kfs, guide_frames=[None, 4], solver_options=OPTS)
    assert [s.get("guide_frames") for s in seq.stats["segments"]] == [None, 4]
    exact = solve_segment(flat, kfs[0], kfs[1], solver_options=OPTS)
    guided = solve_segment(flat, kfs[1], kfs[2], guide_frames=4, solver_options=OPTS)
    assert np.array_equal(seq.z[:5], exact.z)
    assert np.array_equal(seq.z[4:], guided.z)
    with pytest.raises(CWFError, match=r"guide_frames: expected one entry per segment \(2\), "
                                       r"got 1"):
        interpolate_keyframes(flat, kfs, guide_frames=[3])


def test_segment_key_is_canonical_and_sensitive(flat):
    kfs = _keyframes(flat)
    base = segment_key(flat, kfs[0], kfs[1])
    assert len(base) == 64
    # byte order and array type do not matter
    big = Keyframe(4, CWF(kfs[1].cwf.omega.astype(">f8"), kfs[1].cwf.amp.astype(">f8"),
                          kfs[1].cwf.z.astype(">c16")))
    assert segment_key(flat, kfs[0], big) == base
    # another process (fresh hash seeds, fresh imports) computes the same key
    code = ("import sys; sys.path.insert(0, %r)\n"
            "from tests.core.test_segments import _keyframes, flat_mesh\n"
            "from core.interpolation.segments import segment_key\n"
            "m = flat_mesh(); k = _keyframes(m); print(segment_key(m, k[0], k[1]))" % str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, check=True)
    assert out.stdout.strip() == base
    omega = kfs[1].cwf.omega.copy()
    omega[5] += 1e-12
    lab = np.zeros(flat.n_faces, dtype=np.int8)
    lab[0] = SELECTED
    V = flat.V.copy()
    V[3, 2] += 1e-9
    variants = [
        segment_key(flat, kfs[0], replace(kfs[1], frame=5)),
        segment_key(flat, kfs[0], replace(kfs[1], cwf=replace(kfs[1].cwf, omega=omega))),
        segment_key(flat, kfs[0], kfs[1], ratios=(1000.0, 999.0)),
        segment_key(flat, kfs[0], kfs[1], region=lab),
        segment_key(flat, kfs[0], kfs[1], guide_frames=3),
        segment_key(flat, kfs[0], kfs[1], solver_options={"grad_tol": 1e-7}),
        segment_key(flat, kfs[0], kfs[1], solver_options={"decrement_tol": 1e-3}),  # artist
        segment_key(flat, kfs[0], kfs[1], resolution=True),
        segment_key(TriMesh(V, flat.F), kfs[0], kfs[1]),
    ]
    assert len(set(variants + [base])) == len(variants) + 1


def flat_mesh():
    V, F = disc(rings=4, seed=3)
    return TriMesh(V, F)


def test_cache_round_trip_and_partial_re_solve(flat, tmp_path):
    kfs = _keyframes(flat)
    cache = SegmentCache(tmp_path / "cache")
    first = interpolate_keyframes(flat, kfs, solver_options=OPTS, cache=cache)
    assert [s["cached"] for s in first.stats["segments"]] == [False, False]
    assert len(cache.keys()) == 2
    again = interpolate_keyframes(flat, kfs, solver_options=OPTS, cache=tmp_path / "cache")
    assert [s["cached"] for s in again.stats["segments"]] == [True, True]
    assert np.array_equal(again.z, first.z) and np.array_equal(again.omega, first.omega)
    assert again.stats["energy"] == first.stats["energy"]
    # a changed last keyframe re-solves its segment only
    last = replace(kfs[2], cwf=replace(kfs[2].cwf, amp=kfs[2].cwf.amp * 1.1))
    tweak = interpolate_keyframes(flat, kfs[:2] + [last], solver_options=OPTS, cache=cache)
    assert [s["cached"] for s in tweak.stats["segments"]] == [True, False]
    assert np.array_equal(tweak.z[:5], first.z[:5])
    # no temporaries left behind
    assert sorted(p.suffix for p in (tmp_path / "cache").iterdir()) == [".npz"] * 3


def test_cache_ignores_corrupt_and_mismatching_entries(flat, tmp_path):
    kfs = _keyframes(flat)
    cache = SegmentCache(tmp_path)
    ref = interpolate_keyframes(flat, kfs, solver_options=OPTS, cache=cache)
    k0, k1 = (segment_key(flat, kfs[s], kfs[s + 1], solver_options=OPTS) for s in (0, 1))
    p0, p1 = cache.path(k0), cache.path(k1)
    p0.write_bytes(p0.read_bytes()[:100])                 # truncated
    assert cache.load(k0, np.arange(0, 5), flat.n_vertices) is None
    p0.write_bytes(p1.read_bytes())                        # a valid entry under another key
    assert cache.load(k0, np.arange(0, 5), flat.n_vertices) is None
    p1.write_bytes(b"not a zip")
    assert cache.load(k1, np.arange(4, 11), flat.n_vertices) is None
    again = interpolate_keyframes(flat, kfs, solver_options=OPTS, cache=cache)
    assert [s["cached"] for s in again.stats["segments"]] == [False, False]
    assert np.array_equal(again.z, ref.z)
    assert cache.load(k1, np.arange(4, 11), flat.n_vertices) is not None
    assert cache.load(k1, np.arange(4, 11), flat.n_vertices + 1) is None   # other mesh size
    with pytest.raises(CWFError, match="cache key: expected 64 lowercase hex digits"):
        cache.path("../x")


@pytest.mark.parametrize("mode", ["thread", "process"])
def test_parallel_results_equal_the_serial_ones(flat, mode):
    kfs = _keyframes(flat, ((0, 0.0), (4, 70.0), (10, 150.0), (13, 100.0)))
    serial = interpolate_keyframes(flat, kfs, solver_options=OPTS)
    seen = []
    par = interpolate_keyframes(flat, kfs, solver_options=OPTS, parallel=mode, workers=2,
                                progress=lambda f, m: seen.append(f))
    assert np.array_equal(par.z, serial.z)
    assert [s["energy"] for s in par.stats["segments"]] == \
        [s["energy"] for s in serial.stats["segments"]]
    assert seen[-1] == 1.0 and all(0 <= f <= 1 for f in seen)


def test_process_cancel_terminates_the_workers(flat):
    from core.interpolation.processes import live_workers
    kfs = _keyframes(flat, ((0, 0.0), (30, 170.0), (60, 10.0)))
    t0 = time.perf_counter()
    calls = []

    def cancel():
        calls.append(1)
        return time.perf_counter() - t0 > 0.3
    from core.interpolation.interpolate import segment_tasks
    _, tasks = segment_tasks(flat, kfs, solver_options={"grad_tol": 1e-14, "max_iter": 10000})
    with pytest.raises(Cancelled):
        solve_segments(flat, tasks, mode="process", workers=2, should_cancel=cancel)
    assert not live_workers()


def test_no_worker_interpreter_solves_serially_and_says_so(flat, tmp_path, caplog):
    """A missing or broken worker interpreter: the same result, serially, with a log line."""
    kfs = _keyframes(flat)
    serial = interpolate_keyframes(flat, kfs, solver_options=OPTS)
    from core.interpolation.interpolate import segment_tasks
    _, tasks = segment_tasks(flat, kfs, solver_options=OPTS)
    broken = tmp_path / "python3"
    broken.write_text("#!/bin/sh\necho 'no numpy here' >&2\nexit 3\n")
    broken.chmod(0o755)
    for exe, why in ((str(tmp_path / "missing"), "cannot start the worker interpreter"),
                     (str(broken), "could not start: no numpy here")):
        caplog.clear()
        out = solve_segments(flat, tasks, mode="process", workers=2, python=exe)
        assert np.array_equal(np.concatenate([out[0].z, out[1].z[1:]]), serial.z)
        assert {r.stats["parallel"] for r in out} == {"serial"}
        assert why in out[0].stats["parallel_note"] and why in caplog.text


def test_a_failing_worker_solve_raises_the_serial_error(flat):
    """An error inside a worker is raised in the parent as the same CWFError, message and
    all, and no worker is left running."""
    from core.interpolation.interpolate import segment_tasks
    from core.interpolation.processes import live_workers
    _, tasks = segment_tasks(flat, _keyframes(flat), solver_options=OPTS)
    tasks = [dict(t, method="cwf", solver="nope") for t in tasks]
    with pytest.raises(CWFError) as serial:
        solve_segments(flat, tasks, mode="serial")
    with pytest.raises(CWFError) as par:
        solve_segments(flat, tasks, mode="process", workers=2)
    assert type(par.value) is type(serial.value) and str(par.value) == str(serial.value)
    assert "solver: expected 'pcg' or 'direct'" in str(par.value)
    assert not live_workers()


def test_changed_region_labels_pick_the_edited_regions(flat):
    c = flat.V[flat.F].mean(axis=1)
    left, right = c[:, 0] < -0.3, c[:, 0] > 0.3
    ring = lambda m: np.zeros(flat.n_faces, dtype=bool) if m is None else m
    regs = [Region(left & (c[:, 0] < -0.4), ring(left & (c[:, 0] >= -0.4))),
            Region(right & (c[:, 0] > 0.4), ring(right & (c[:, 0] <= 0.4)))]
    kfs = _keyframes(flat)
    a = kfs[0]
    inside = np.zeros(flat.n_vertices, dtype=bool)
    inside[flat.F[right & (c[:, 0] > 0.45)].ravel()] = True
    z = np.where(inside, a.cwf.z * 1j, a.cwf.z)
    b = Keyframe(4, CWF(a.cwf.omega, a.cwf.amp, z))
    lab = changed_region_labels(flat, a, b, regs)
    assert isinstance(lab, RegionLabels)
    assert np.array_equal(lab.face_labels != FIXED, right)
    assert changed_region_labels(flat, a, Keyframe(4, a.cwf), regs) is None
    assert changed_region_labels(flat, a, kfs[1], regs) is None          # changes everywhere


def test_per_segment_regions_weight_each_segment_by_its_own_edit(flat):
    c = flat.V[flat.F].mean(axis=1)
    lab = np.where(c[:, 0] > 0.4, SELECTED, np.where(c[:, 0] > 0.25, INTERFACE, FIXED))
    kfs = _keyframes(flat)
    both = interpolate_keyframes(flat, kfs, region=[lab, None], solver_options=OPTS)
    only = solve_segment(flat, kfs[0], kfs[1], region=lab, solver_options=OPTS)
    free = solve_segment(flat, kfs[1], kfs[2], solver_options=OPTS)
    assert np.array_equal(both.z[:5], only.z) and np.array_equal(both.z[4:], free.z)
    assert only.stats["frozen_vertices"] > 0 and free.stats["frozen_vertices"] == 0
    w = kinetic_vertex_weights(flat, RegionLabels(flat, lab))
    assert np.array_equal(solve_segment(flat, kfs[0], kfs[1], region=lab, weights=w,
                                        solver_options=OPTS).z, only.z)
    with pytest.raises(CWFError, match=r"region: expected one region per segment \(2\), got 3"):
        interpolate_keyframes(flat, kfs, region=[lab, None, None])


def test_resolution_factor_ignores_scale_and_compensates_refinement(flat):
    from tests.core.fixtures import bunny
    V, F = bunny()
    b = TriMesh(V, F)
    assert resolution_factor(b) == pytest.approx(1.0, abs=1e-4)
    assert resolution_factor(TriMesh(37.5 * V, F)) == pytest.approx(resolution_factor(b),
                                                                     rel=1e-12)
    up = Upsampler(b, 1)
    f1 = resolution_factor(TriMesh(up.V, up.F))
    assert 3.8 < f1 < 4.4                           # h̄ halves, the area barely changes
    kfs = _keyframes(flat)
    lit = solve_segment(flat, kfs[0], kfs[1], solver_options=OPTS)
    res = solve_segment(flat, kfs[0], kfs[1], resolution=True, solver_options=OPTS)
    assert res.stats["ratios"][1] == pytest.approx(1000.0 * resolution_factor(flat))
    assert lit.stats["ratios"] == [1000.0, 1000.0]


def test_the_auto_mode_ignores_the_load(monkeypatch):
    """'auto' runs processes with two workers and two segments big enough to repay a
    worker's start-up, whatever the machine's load average says."""
    from core.interpolation import parallel
    monkeypatch.setattr(parallel.os, "getloadavg", lambda: (9.0, 9.0, 9.0), raising=False)
    V, F = disc(rings=3, seed=1)
    mesh = TriMesh(V, F)
    z = np.ones(mesh.n_vertices, dtype=np.complex128)
    c = CWF(np.zeros(mesh.n_edges), np.ones(mesh.n_vertices), z)
    kfs = [Keyframe(f, c) for f in (0, 10, 20)]
    tasks = [{"kf_a": kfs[s], "kf_b": kfs[s + 1]} for s in range(2)]
    work = mesh.n_vertices * 11
    monkeypatch.setattr(parallel, "AUTO_MIN_WORK", work)
    assert parallel.auto_mode(mesh, tasks, 2) == "process"
    assert parallel.auto_mode(mesh, tasks, 1) == "serial"
    assert parallel.auto_mode(mesh, tasks[:1], 2) == "serial"
    assert parallel.auto_mode(mesh, [{**t, "guide_frames": 3} for t in tasks], 2) == "serial"
    assert parallel.auto_mode(mesh, [{**t, "method": "linear"} for t in tasks], 2) == "serial"
    monkeypatch.setattr(parallel, "AUTO_MIN_WORK", work + 1)
    assert parallel.auto_mode(mesh, tasks, 2) == "serial"
