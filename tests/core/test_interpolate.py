"""Temporal interpolation (paper §4, ALGORITHMS.md A §2): analytic cases on small meshes and the
bunny acceptance figures (refOmega/refAmp frames 0/10/50, optZvals frame 10, objective)."""
import shutil
from dataclasses import replace

import numpy as np
import pytest

from core.errors import Cancelled, CWFError, SolverError
from core.cwf import CWF, Keyframe
from core.io import read_amp, read_omega, read_zvals
from core.mesh import TriMesh
from core.interpolation import (NewtonOptions, SpaceTimeObjective, interpolate_keyframes,
                                interpolate_reference, newton_pcg, newton_reference)
from core.interpolation.omega_interp import KeyframeTrack, omega_interp
from tests.core.fixtures import BUNNY, disc


def _kf(frame, omega, amp, z):
    return Keyframe(frame, CWF(omega, amp, z))


def _rot(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _wave(mesh, v, phase=0.0):
    return mesh.d0 @ (mesh.V @ v), np.exp(1j * (mesh.V @ v + phase))


@pytest.fixture(scope="module")
def flat():
    V, F = disc(rings=4, seed=3)
    return TriMesh(V, F)


def _rotating_pair(mesh, theta=np.deg2rad(80), k=7.0):
    v0 = np.array([k, 0.0, 0.0])
    w0, z0 = _wave(mesh, v0)
    w1, z1 = _wave(mesh, _rot(theta) @ v0)
    a = np.ones(mesh.n_vertices)
    return v0, theta, [_kf(0, w0, a, z0), _kf(8, w1, a, z1)]


def test_rigid_rotation_of_a_plane_wave_rotates_at_constant_speed(flat):
    v0, theta, (k0, k1) = _rotating_pair(flat, np.deg2rad(120))
    for t in np.linspace(0, 1, 9):
        w = omega_interp(flat, k0.cwf.omega, k1.cwf.omega, k0.cwf.amp, k1.cwf.amp, t)
        expect = flat.d0 @ (flat.V @ (_rot(t * theta) @ v0))
        assert np.abs(w - expect).max() <= 1e-10 * np.abs(expect).max()
    # the sequence's reference ω: measured angle of the recovered frequency = t·θ
    seq = interpolate_keyframes(flat, [k0, k1], method="linear")
    from core.cwf import face_vectors
    ang = [np.arctan2(*face_vectors(flat, w).mean(0)[[1, 0]]) for w in seq.ref_omega]
    assert np.allclose(np.diff(ang), theta / 8, atol=1e-10)


def test_amplitude_weighting_of_the_magnitude(flat):
    """|u|² interpolates as the a-weighted mean (A §2.1 step 3): check on one wave."""
    v = np.array([5.0, 0, 0])
    w0, _ = _wave(flat, v)
    w1, _ = _wave(flat, 2 * v)
    a0, a1 = np.full(flat.n_vertices, 1.0), np.full(flat.n_vertices, 3.0)
    t = 0.25
    w = omega_interp(flat, w0, w1, a0, a1, t)
    m2 = ((1 - t) * 1 * 25 + t * 3 * 100) / ((1 - t) * 1 + t * 3)
    assert np.allclose(w, w0 * np.sqrt(m2) / 5, rtol=1e-12)


def test_two_equal_keyframes_give_a_constant_sequence(flat):
    w, z = _wave(flat, np.array([4.0, 3.0, 0]))
    a = 0.5 + 0.1 * flat.V[:, 0] ** 2
    seq = interpolate_keyframes(flat, [_kf(3, w, a, z), _kf(9, w, a, z)])
    assert np.array_equal(seq.frames, np.arange(3, 10))
    assert np.abs(seq.z - z).max() <= 1e-12
    assert np.abs(seq.omega - w).max() <= 1e-12
    assert np.abs(seq.amp - a).max() <= 1e-15
    assert seq.stats["energy"] <= 1e-20


def _small_obj(flat, K=9):
    _, _, kf = _rotating_pair(flat)
    track = KeyframeTrack(flat, [0, K - 1], [k.cwf.omega for k in kf],
                          [k.cwf.amp for k in kf], [k.cwf.z for k in kf])
    return track, SpaceTimeObjective(flat, track)


def test_pcg_and_direct_solvers_agree_and_solution_is_a_fixed_point(flat):
    track, obj = _small_obj(flat)
    Z0 = track.linear_z()
    fast = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=1e-9))
    ref = newton_reference(obj, Z0, options=NewtonOptions(grad_tol=1e-9))
    assert fast.grad_norm < 1e-7 and ref.grad_norm < 1e-7
    assert fast.energy == pytest.approx(ref.energy, rel=1e-10)
    assert np.abs(fast.Z - ref.Z).max() <= 1e-6
    # starting from the answer, the solver stays there
    again = newton_pcg(obj, fast.Z, options=NewtonOptions(grad_tol=1e-9))
    assert again.iterations <= 1
    assert np.abs(again.Z - fast.Z).max() <= 1e-9
    # the reference's stopping rules are honoured (gradient below tolerance)
    assert ref.reason in ("gradient tolerance", "f tolerance", "x tolerance")


def test_pcg_stops_at_the_round_off_floor(flat):
    """With an unreachable gradient tolerance the solver ends by a stagnation test, a few
    iterations after the converged run, at the same minimum (no iterations at the floor)."""
    track, obj = _small_obj(flat)
    Z0 = track.linear_z()
    conv = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=1e-9))
    floor = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=0.0))
    assert floor.reason in ("gradient stagnation at round-off", "energy stagnation at round-off")
    assert floor.iterations <= conv.iterations + 3
    assert floor.grad_norm < 1e-9
    assert np.abs(floor.Z - conv.Z).max() <= 1e-8


@pytest.mark.parametrize("gap", [1, 2, 3, 4])
def test_short_gaps_between_keyframes(flat, gap):
    """Regression: 2 free frames (keyframes 3 apart) once broke the frame factorisation."""
    _, _, kf = _rotating_pair(flat)
    seq = interpolate_keyframes(flat, [kf[0], replace(kf[1], frame=gap)],
                                solver_options={"grad_tol": 1e-8})
    assert len(seq) == gap + 1
    assert np.array_equal(seq.z[-1], kf[1].cwf.z)
    assert seq.stats["grad_norm"] < 1e-8 or gap == 1


def test_preconditioner_split_does_not_change_the_solution(flat):
    """Vertices outside ``active`` only get a cheaper preconditioner; they stay variables."""
    track, obj = _small_obj(flat)
    Z0 = track.linear_z()
    full = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=1e-9))
    r = np.linalg.norm(flat.V[:, :2], axis=1)
    split = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=1e-9), active=r < 0.5)
    none = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=1e-9),
                      active=np.zeros(flat.n_vertices, dtype=bool))
    for res in (split, none):
        assert res.grad_norm < 1e-7
        assert np.abs(res.Z - full.Z).max() <= 1e-6


def test_frozen_weight_option_moves_only_the_preconditioner_split(flat):
    """``frozen_weight`` below every w_v (w ≡ 1 without a region) puts all vertices on time
    chains: the statistics say so and the solution is the same minimum."""
    _, _, kf = _rotating_pair(flat)
    opts = {"grad_tol": 1e-9}
    ref = interpolate_keyframes(flat, kf, solver_options=opts)
    chains = interpolate_keyframes(flat, kf, solver_options={**opts, "frozen_weight": 0.5})
    assert ref.stats["frozen_vertices"] == 0
    assert chains.stats["frozen_vertices"] == flat.n_vertices
    assert chains.stats["grad_norm"] < 1e-7
    assert np.abs(chains.z - ref.z).max() <= 1e-6


def test_preconditioner_choices_do_not_change_the_minimum(flat):
    """Exact phase with time chains or with the block factorisation, and the memory-budget
    fallback to chains everywhere: same minimum (only the linear solves differ)."""
    track, obj = _small_obj(flat)
    Z0 = track.linear_z()
    ref = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=1e-9, exact_block=True))
    for opts in ({"exact_block": False}, {"block_budget": 1.0}):
        res = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=1e-9, **opts))
        assert res.grad_norm < 1e-7
        assert res.energy == pytest.approx(ref.energy, rel=1e-10)
        assert np.abs(res.Z - ref.Z).max() <= 1e-6


def test_budget_and_coupling_rules_of_the_preconditioner(flat):
    from core.interpolation.preconditioners import SpaceTimePreconditioner
    track, obj = _small_obj(flat)
    hs = obj.hessian_structure()
    Z0 = track.linear_z()
    big = SpaceTimePreconditioner(obj, hs, Z=Z0, max_block_bytes=1e9)
    small = SpaceTimePreconditioner(obj, hs, Z=Z0, max_block_bytes=1.0)
    assert big.A.size == flat.n_vertices and small.A.size == 0
    assert small.B.size == flat.n_vertices
    # Knöppel β ∝ dt, kinetic κ ∝ 1/dt: few frames are space-dominated, many time-dominated
    assert not big.time_dominated()
    track81, obj81 = _small_obj(flat, K=81)
    assert SpaceTimePreconditioner(obj81, obj81.hessian_structure()).time_dominated()


def test_several_keyframes_decouple_into_segments(flat):
    v0 = np.array([7.0, 0, 0])
    a = np.ones(flat.n_vertices)
    kfs = []
    for fr, ang in ((0, 0.0), (4, 70.0), (10, 150.0)):
        w, z = _wave(flat, _rot(np.deg2rad(ang)) @ v0, phase=0.1 * fr)
        kfs.append(_kf(fr, w, a * (1 + fr / 20), z))
    full = interpolate_keyframes(flat, kfs, solver_options={"grad_tol": 1e-9})
    left = interpolate_keyframes(flat, kfs[:2], solver_options={"grad_tol": 1e-9})
    right = interpolate_keyframes(flat, kfs[1:], solver_options={"grad_tol": 1e-9})
    assert np.array_equal(full.frames, np.arange(11))
    for k in kfs:
        i = k.frame
        assert np.array_equal(full.z[i], k.cwf.z) and np.array_equal(full.omega[i], k.cwf.omega)
    assert np.abs(full.z[:5] - left.z).max() <= 1e-6
    assert np.abs(full.z[4:] - right.z).max() <= 1e-6
    assert np.allclose(full.amp[:5], left.amp) and np.allclose(full.omega[4:], right.omega)
    assert full.stats["energy"] == pytest.approx(left.stats["energy"] + right.stats["energy"],
                                                 rel=1e-9)


def test_guide_frames_blend_linearly_between_guides(flat):
    _, _, kf = _rotating_pair(flat)
    guided = interpolate_keyframes(flat, kf, guide_frames=5)     # frames 0..8, guides 0,2,..,8
    coarse = interpolate_keyframes(flat, [replace(kf[0], frame=0), replace(kf[1], frame=4)])
    assert np.abs(guided.z[::2] - coarse.z).max() <= 1e-12
    assert np.allclose(guided.z[1::2], 0.5 * (coarse.z[:-1] + coarse.z[1:]), atol=1e-12)
    assert guided.stats["guide_frames"] == 5 and "energy_full_frames" in guided.stats
    with pytest.raises(CWFError, match=r"guide_frames: expected 2 \.\. 9"):
        interpolate_keyframes(flat, kf, guide_frames=1)


def test_baselines(flat):
    _, _, kf = _rotating_pair(flat)
    lin = interpolate_keyframes(flat, kf, method="linear")
    t = np.arange(9)[:, None] / 8
    assert np.allclose(lin.z, (1 - t) * kf[0].cwf.z + t * kf[1].cwf.z, atol=1e-15)
    kn = interpolate_keyframes(flat, kf, method="knoppel")
    assert np.allclose(np.abs(kn.z), 1.0)
    assert np.array_equal(kn.z[0], kf[0].cwf.z) and np.array_equal(kn.z[-1], kf[1].cwf.z)
    # each stripe frame is compatible with its ω(t): residual well below the linear blend's
    E = flat.E
    res = lambda z, w: np.abs(z[E[:, 0]] * np.exp(1j * w) - z[E[:, 1]]).mean()
    assert res(kn.z[4], kn.ref_omega[4]) < 0.3 * res(lin.z[4], lin.ref_omega[4])
    assert np.abs(np.abs(lin.z[4]) - 1).max() > 0.1      # the linear blend fades


def test_progress_and_cancel(flat):
    _, _, kf = _rotating_pair(flat)
    seen = []
    interpolate_keyframes(flat, kf, progress=lambda f, m: seen.append((f, m)))
    assert seen and all(0 <= f <= 1 for f, _ in seen) and seen[-1][0] == 1.0
    assert any("Newton iteration" in m for _, m in seen)
    calls = []

    def cancel():
        calls.append(1)
        return len(calls) > 3
    with pytest.raises(Cancelled):
        interpolate_keyframes(flat, kf, should_cancel=cancel)
    with pytest.raises(Cancelled):
        interpolate_keyframes(flat, kf, method="knoppel", should_cancel=lambda: True)


def test_region_labels_weight_the_far_field(flat):
    """With an edit region the far field gets kinetic weights ≫ 1 and barely moves in time."""
    from core.regions import FIXED, INTERFACE, SELECTED
    _, _, kf = _rotating_pair(flat)
    c = flat.V[flat.F].mean(axis=1)
    r = np.linalg.norm(c[:, :2], axis=1)
    lab = np.where(r < 0.35, SELECTED, np.where(r < 0.5, INTERFACE, FIXED)).astype(np.int8)
    # outside the region both keyframes agree (as an edit leaves them)
    outside = np.ones(flat.n_vertices, dtype=bool)
    outside[flat.F[lab != FIXED].ravel()] = False
    k1 = replace(kf[1], cwf=replace(kf[1].cwf, z=np.where(outside, kf[0].cwf.z, kf[1].cwf.z)))
    seq = interpolate_keyframes(flat, [kf[0], k1], region=lab, solver_options={"grad_tol": 1e-8})
    assert seq.stats["frozen_vertices"] > 0
    assert seq.stats["grad_norm"] < 1e-4          # round-off floor of weights up to 1e10
    far = np.linalg.norm(flat.V[:, :2], axis=1) > 0.9
    assert np.abs(seq.z[:, far] - kf[0].cwf.z[far]).max() < 1e-3
    assert np.abs(seq.z[4, ~outside] - kf[0].cwf.z[~outside]).max() > 0.1


def test_input_errors(flat):
    _, _, kf = _rotating_pair(flat)
    with pytest.raises(CWFError, match="keyframes: expected at least 2, got 1"):
        interpolate_keyframes(flat, kf[:1])
    with pytest.raises(CWFError, match="keyframes: two keyframes at frame 0"):
        interpolate_keyframes(flat, [kf[0], replace(kf[1], frame=0)])
    with pytest.raises(CWFError, match="method: expected one of cwf, linear, knoppel"):
        interpolate_keyframes(flat, kf, method="cubic")
    bad = _kf(8, kf[1].cwf.omega[:-1], kf[1].cwf.amp, kf[1].cwf.z)
    with pytest.raises(CWFError, match=r"keyframes\[1\] \(frame 8\): omega: expected shape"):
        interpolate_keyframes(flat, [kf[0], bad])
    with pytest.raises(CWFError, match=r"face_labels: expected shape \(96,\), got \(5,\)"):
        interpolate_keyframes(flat, kf, region=np.zeros(5, dtype=np.int8))
    with pytest.raises(CWFError, match="guide_frames: 3 guide frames cannot separate"):
        interpolate_keyframes(flat, [kf[0], replace(kf[1], frame=1),
                                     replace(kf[1], frame=40)], guide_frames=3)
    with pytest.raises(CWFError, match=r"keyframes\[1\]: expected a core.cwf.Keyframe"):
        interpolate_keyframes(flat, [kf[0], kf[1].cwf])
    with pytest.raises(CWFError, match="solver: expected 'pcg' or 'direct', got 'lu'"):
        interpolate_keyframes(flat, kf, solver="lu")
    with pytest.raises(CWFError, match="solver_options: unknown option 'gradtol'"):
        interpolate_keyframes(flat, kf, solver_options={"gradtol": 1e-9})
    with pytest.raises(CWFError, match=r"solver_options.max_iter: expected an integer >= 1, "
                                       r"got 0"):
        interpolate_keyframes(flat, kf, solver_options=NewtonOptions(max_iter=0))


def test_solver_options_are_frozen_and_validated():
    o = NewtonOptions(grad_tol=1e-9)
    with pytest.raises(AttributeError):
        o.grad_tol = 1.0
    assert NewtonOptions.from_mapping({"grad_tol": 1e-9}) == o
    for bad, msg in [({"eta": 0.0}, r"eta: expected > 0.0"), ({"eta": 2.0}, "eta: expected <= 1"),
                     ({"expand": 0.5}, "expand: expected >= 1"),
                     ({"reg_growth": 1.0}, r"reg_growth: expected > 1.0"),
                     ({"grad_tol": float("nan")}, "grad_tol: expected a number, got nan"),
                     ({"exact_block": 1}, "exact_block: expected True or False, got 1"),
                     ({"refresh": 2.5}, "refresh: expected an integer >= 1, got 2.5")]:
        with pytest.raises(CWFError, match="solver_options." + msg):
            NewtonOptions(**bad)


def test_divergence_stops_at_once(flat):
    """Non-physical ratios are refused before any work, naming the ratio (a knoppel_ratio of
    1e308 used to iterate for minutes) and so are keyframes whose a|ω|² overflows; a
    non-finite energy stops the Newton solvers at once instead of returning NaN."""
    _, _, kf = _rotating_pair(flat)
    with pytest.raises(CWFError, match=r"ratios\[1\] \(knoppel_ratio\): expected a number in "
                                       r"\(0, 1e\+12\], got 1e\+308"):
        interpolate_keyframes(flat, kf, ratios=(1000.0, 1e308))
    huge = [replace(k, cwf=replace(k.cwf, amp=k.cwf.amp * 1e160)) for k in kf]
    with pytest.raises(CWFError, match="keyframes: kinetic weight not finite at vertex 0"):
        interpolate_keyframes(flat, huge)
    track, obj = _small_obj(flat)
    Z0 = track.linear_z()
    Z0[3, 5] = np.inf                                   # a diverged iterate
    for solve in (newton_pcg, newton_reference):
        with pytest.raises(SolverError, match="newton: energy inf / gradient norm nan is not "
                                              "finite at iteration 0"):
            solve(obj, Z0)


# ---------------------------------------------------------------- bunny acceptance
@pytest.fixture(scope="module")
def bunny_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("bunny")
    for name in ("data.json", "mesh.obj", "omega.txt", "zvals.txt", "amp.txt"):
        shutil.copy(BUNNY / name, d / name)
    shutil.copy(BUNNY / "refOmega" / "omega_50.txt", d / "omega_tar.txt")
    shutil.copy(BUNNY / "optZvals" / "zvals_50.txt", d / "zvals_tar.txt")
    shutil.copy(BUNNY / "refAmp" / "amp_50.txt", d / "amp_tar.txt")
    return interpolate_reference(d / "data.json")


def test_bunny_reference_frequencies_and_amplitudes(bunny_run):
    mesh, seq, _ = bunny_run
    assert len(seq) == 51
    for i in (0, 10, 50):
        assert np.abs(seq.ref_omega[i] - read_omega(BUNNY / "refOmega" / f"omega_{i}.txt")).max() <= 1e-6
        assert np.abs(seq.omega[i] - read_omega(BUNNY / "optOmega" / f"omega_{i}.txt")).max() <= 1e-6
        assert np.abs(seq.amp[i] - read_amp(BUNNY / "refAmp" / f"amp_{i}.txt")).max() <= 1e-9


def test_bunny_solution_matches_reference(bunny_run):
    mesh, seq, _ = bunny_run
    st = seq.stats
    assert st["energy_initial"] == pytest.approx(1187.081704, abs=2e-6)
    # the reference ends at 506.4404567 (gradient 2.4e-5 at round-off); ours is no higher
    assert st["energy"] <= 506.4404567 + 1e-7
    assert st["grad_norm"] < 1e-4
    z10 = read_zvals(BUNNY / "optZvals" / "zvals_10.txt")
    rel = np.abs(seq.full_z()[10] - z10).max() / np.abs(z10).max()
    assert rel <= 1e-5
    for i in (0, 50):
        zi = read_zvals(BUNNY / "optZvals" / f"zvals_{i}.txt")
        assert np.abs(seq.full_z()[i] - zi).max() <= 1e-15


class _Quadratic:
    """E(Z) = c + ‖Z − t‖² with the add_step interface of HessianStructure (test stub)."""

    def __init__(self, t, c=0.0):
        self.t, self.c = t, c

    def energy(self, Z):
        return self.c + float(np.sum((Z - self.t) ** 2))

    def add_step(self, Z, dx, alpha):
        return Z + alpha * dx


def test_line_search_expands_a_short_step_only_while_it_pays():
    from core.interpolation.newton import _line_search
    t, Z = np.array([3.0, -1.0]), np.zeros(2)
    q = _Quadratic(t)
    dx = 0.25 * (t - Z)                              # a quarter of the exact step
    f, gdx = q.energy(Z), float(2 * (Z - t) @ dx)
    alpha, Zn, fn = _line_search(q, q, Z, f, gdx, dx)      # reference: no expansion
    assert alpha == 1.0 and fn == pytest.approx(0.5625 * f)
    alpha, Zn, fn = _line_search(q, q, Z, f, gdx, dx, max_alpha=16.0)
    assert alpha == 4.0 and fn == 0.0 and np.array_equal(Zn, t)   # 8 would overshoot back
    alpha, _, _ = _line_search(q, q, Z, f, gdx, dx, max_alpha=2.0)
    assert alpha == 2.0
    # a decrease at round-off level relative to |E| is not expanded
    big = _Quadratic(t, c=1e10)
    alpha, _, _ = _line_search(big, big, Z, big.energy(Z), gdx, dx, max_alpha=16.0)
    assert alpha == 1.0
    # a step that needs backtracking is never expanded afterwards
    alpha, _, fn = _line_search(q, q, Z, f, float(2 * (Z - t) @ (4 * (t - Z))), 4 * (t - Z),
                                max_alpha=16.0)
    assert alpha == 0.25 and fn == 0.0


def test_step_expansion_reaches_the_same_minimum(flat):
    track, obj = _small_obj(flat)
    Z0 = track.linear_z()
    plain = newton_pcg(obj, Z0,
                       options=NewtonOptions(grad_tol=1e-9, expand=1.0, expand_exact=1.0))
    fast = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=1e-9))
    assert max(h["alpha"] for h in plain.history) <= 1.0
    assert max(h["alpha"] for h in fast.history) > 1.0      # expansion did happen
    assert fast.grad_norm < 1e-7 and plain.grad_norm < 1e-7
    assert fast.energy == pytest.approx(plain.energy, rel=1e-10)
    assert np.abs(fast.Z - plain.Z).max() <= 1e-6
    assert sum(h["cg"] for h in fast.history) == fast.linear_iterations


@pytest.mark.parametrize("K", [9, 17])
def test_decrement_stop_ends_near_the_exact_minimum_in_fewer_iterations(flat, K):
    """The add-on's artist stop (decrement_tol): fewer Newton and CG iterations than the exact
    stops, the same minimum, the objective above it by at most decrement_tol/4 (the bound of
    the rule: the last Newton step predicted ≤ tol·|E| after a 4× contraction)."""
    track, obj = _small_obj(flat, K)
    Z0 = track.linear_z()
    exact = newton_pcg(obj, Z0)
    tol = 1e-3
    artist = newton_pcg(obj, Z0, options=NewtonOptions(decrement_tol=tol))
    assert artist.reason == "predicted decrease below decrement_tol"
    assert artist.iterations < exact.iterations
    assert artist.linear_iterations < exact.linear_iterations
    gap = (artist.energy - exact.energy) / exact.energy
    assert -1e-12 <= gap <= tol / 4
    # the same minimum: the exact solve ends where the artist one would have gone on to
    assert np.abs(artist.Z - exact.Z).max() <= 1e-2
    # the stop's own evidence: the last two steps were full exact steps, the last one
    # predicting at most a quarter of the one before and at most tol·|E|
    a, b = artist.history[-2], artist.history[-1]
    assert not a["projected"] and not b["projected"] and a["alpha"] == b["alpha"] == 1.0
    assert b["predicted"] <= 0.25 * a["predicted"]
    assert b["predicted"] <= tol * abs(artist.energy)
    # off by default: the exact run never stops on it
    assert exact.reason != artist.reason


def test_decrement_stop_ignores_slow_steps_that_do_not_contract():
    """Small predicted decreases without a 4× contraction, a partial or expanded step, or a
    model that mispredicts the decrease never stop the solve (the non-convex stretch)."""
    from core.interpolation.newton import _decrement_stop
    o = NewtonOptions(decrement_tol=1e-3)
    E = 100.0
    # a creeping exact step: predicted 0.05 (5e-4·E) after 0.08, full step, good model
    assert _decrement_stop(o, True, 1.0, 0.05, 0.05, E, 0.08) == (False, 0.05)
    # contraction but a partial / expanded step, a projected step, a bad model
    assert _decrement_stop(o, True, 0.5, 0.01, 0.01, E, 0.08)[0] is False
    assert _decrement_stop(o, True, 2.0, 0.01, 0.01, E, 0.08)[0] is False
    assert _decrement_stop(o, False, 1.0, 0.01, 0.01, E, 0.08)[0] is False
    assert _decrement_stop(o, True, 1.0, 0.003, 0.01, E, 0.08) == (False, None)
    assert _decrement_stop(o, True, 1.0, 0.03, 0.01, E, 0.08) == (False, None)
    # the first good step only arms it; the second with a 4× contraction stops
    assert _decrement_stop(o, True, 1.0, 0.01, 0.01, E, None) == (False, 0.01)
    assert _decrement_stop(o, True, 1.0, 0.01, 0.01, E, 0.08) == (True, 0.01)
    # above tol·|E| it goes on, however fast it contracts; off at 0
    assert _decrement_stop(o, True, 1.0, 0.2, 0.2, E, 1.0)[0] is False
    assert _decrement_stop(NewtonOptions(), True, 1.0, 0.01, 0.01, E, 0.08) == (False, None)
    with pytest.raises(CWFError, match="solver_options.decrement_tol: expected >= 0.0"):
        NewtonOptions(decrement_tol=-1.0)
