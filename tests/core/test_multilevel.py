"""The multigrid preconditioner option (core.interpolation.multilevel, issue 13 item 6): SPD and
symmetric on SPD input, CG counts that do not grow with Loop refinement where the time chains'
do, the same minimum as the space-time preconditioner, and the fallback without pyamg."""
import numpy as np
import pytest

from core.cwf import CWF, Keyframe
from core.errors import CWFError, SolverError
from core.interpolation import NewtonOptions, SpaceTimeObjective, interpolate_keyframes, newton_pcg
from core.interpolation import multilevel
from core.interpolation.omega_interp import KeyframeTrack
from core.interpolation.preconditioners import SpaceTimePreconditioner
from core.linalg import pcg
from core.mesh import TriMesh
from core.subdivision import Upsampler
from tests.core.fixtures import disc

needs_pyamg = pytest.mark.skipif(not multilevel.amg_available(), reason="pyamg not installed")


def _rotating(mesh, K, levels=0):
    """Plane wave rotated by 80° over K frames; R_kn × 4^levels (the coarse mesh's balance)."""
    def wave(v):
        return mesh.d0 @ (mesh.V @ v), np.exp(1j * (mesh.V @ v))
    c, s = np.cos(1.4), np.sin(1.4)
    (w0, z0), (w1, z1) = wave(np.array([7.0, 0, 0])), wave(np.array([7 * c, 7 * s, 0]))
    a = np.ones(mesh.n_vertices)
    track = KeyframeTrack(mesh, [0, K - 1], [w0, w1], [a, a], [z0, z1])
    obj = SpaceTimeObjective(mesh, track, ratios=(1000.0, 1000.0 * 4.0 ** levels))
    return track, obj, [Keyframe(0, CWF(w0, a, z0)), Keyframe(K - 1, CWF(w1, a, z1))]


@pytest.fixture(scope="module")
def discs():
    V, F = disc(rings=4, seed=3)
    coarse = TriMesh(V, F)
    out = [coarse]
    for lev in (1, 2):
        up = Upsampler(coarse, lev)
        out.append(TriMesh(up.V, up.F))
    return out


@needs_pyamg
def test_amg_preconditioner_is_spd_and_symmetric(discs):
    track, obj, _ = _rotating(discs[1], 9, 1)
    hs = obj.hessian_structure()
    prec = multilevel.AMGPreconditioner(hs)
    assert prec.update(track.linear_z()) is True          # projected: always SPD
    assert prec.levels >= 2
    M = prec.aslinearoperator()
    rng = np.random.default_rng(4)
    X = rng.standard_normal((6, hs.N))
    MX = np.stack([M @ x for x in X])
    quad = np.einsum("ij,ij->i", X, MX)
    assert np.all(quad > 0)
    G = X @ MX.T                                           # xᵢᵀ M⁻¹ xⱼ
    assert np.abs(G - G.T).max() <= 1e-10 * np.abs(G).max()


@needs_pyamg
def test_amg_refuses_an_indefinite_exact_hessian(discs):
    track, obj, _ = _rotating(discs[0], 9)
    hs = obj.hessian_structure()
    Z = 0.3 * track.linear_z()                             # |z| < 1/√3: unit term concave
    Z[[0, -1]] = track.linear_z()[[0, -1]]
    prec = multilevel.AMGPreconditioner(hs)
    assert prec.update(Z, False, 0.0) is False
    assert prec.update(Z, False, 1e6) is True              # shifted far enough: SPD again
    with pytest.raises(SolverError, match="needs all vertices variable"):
        multilevel.AMGPreconditioner(obj.hessian_structure(np.arange(5)))


@needs_pyamg
def test_amg_cg_count_does_not_grow_with_refinement(discs):
    """Time-dominated problem (41 frames): CG to 1e−8 on the projected Hessian with the AMG
    V-cycle stays ≤ 20 on the disc and its Loop ×1 / ×2 refinements (measured 13 / 13 / 12),
    while the per-vertex time chains (the exact-phase preconditioner when time dominates)
    exceed that bound already on Loop ×1 (measured 36 / 69 / 136: ×2 per level)."""
    amg_its, chain_its = [], []
    for lev, mesh in enumerate(discs):
        track, obj, _ = _rotating(mesh, 41, lev)
        hs = obj.hessian_structure()
        Z = track.linear_z()
        H = hs.matrix(Z, True)
        b = np.random.default_rng(lev).standard_normal(hs.N)
        chains = SpaceTimePreconditioner(obj, hs, np.zeros(hs.q, dtype=bool))
        for prec, its in ((multilevel.AMGPreconditioner(hs), amg_its), (chains, chain_its)):
            prec.update(Z)
            res = pcg(H, b, rtol=1e-8, maxiter=2000, M=prec.aslinearoperator())
            assert res.converged
            x = res.x
            assert np.linalg.norm(H @ x - b) <= 1e-8 * np.linalg.norm(b) * 1.0001
            its.append(res.iterations)
    assert max(amg_its) <= 20, amg_its
    assert chain_its[1] > 20 and chain_its[2] > 1.5 * chain_its[1], chain_its


@needs_pyamg
def test_amg_newton_reaches_the_same_minimum(discs):
    track, obj, _ = _rotating(discs[0], 9)
    Z0 = track.linear_z()
    ref = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=1e-9))
    amg = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=1e-9, preconditioner="amg"))
    assert ref.preconditioner == "spacetime" and amg.preconditioner == "amg"
    assert amg.block_vertices == discs[0].n_vertices
    assert amg.grad_norm < 1e-7
    assert amg.energy == pytest.approx(ref.energy, rel=1e-10)
    assert np.abs(amg.Z - ref.Z).max() <= 1e-6


def test_without_pyamg_the_amg_option_falls_back(discs, monkeypatch):
    """No pyamg: 'amg' runs the space-time preconditioner — the same iterations bit for bit —
    and says so in the result; building the AMG preconditioner directly names the module."""
    _, _, kf = _rotating(discs[0], 9)
    track, obj, _ = _rotating(discs[0], 9)
    Z0 = track.linear_z()
    ref = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=1e-9))
    monkeypatch.setattr(multilevel, "_PYAMG", [None])
    assert not multilevel.amg_available()
    res = newton_pcg(obj, Z0, options=NewtonOptions(grad_tol=1e-9, preconditioner="amg"))
    assert res.preconditioner == "spacetime"
    assert res.iterations == ref.iterations and res.linear_iterations == ref.linear_iterations
    assert np.array_equal(res.Z, ref.Z)
    seq = interpolate_keyframes(discs[0], kf, solver_options={"preconditioner": "amg"})
    assert seq.stats["grad_norm"] < 1e-6
    with pytest.raises(SolverError, match="multilevel: the 'amg' preconditioner needs pyamg"):
        multilevel.AMGPreconditioner(obj.hessian_structure())


def test_preconditioner_option_is_validated():
    assert NewtonOptions().preconditioner == "spacetime"
    with pytest.raises(CWFError, match="solver_options.preconditioner: expected one of "
                                       "spacetime, amg, got 'multigrid'"):
        NewtonOptions(preconditioner="multigrid")
    with pytest.raises(CWFError, match=r"solver_options.preconditioner: .* got \['amg'\]"):
        NewtonOptions.from_mapping({"preconditioner": ["amg"]})
