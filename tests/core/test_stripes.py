"""Knöppel stripe solve (ALGORITHMS.md B.7, A §3.6)."""
import numpy as np
import pytest

from core.errors import CWFError, SolverError
from core.io import load_reference
from core.mesh import TriMesh
from core.stripes import (StripeSolver, knoppel_matrix, normalise_phase, stripes,
                          stripes_fixed)
from tests.core.fixtures import BUNNY, flat_grid, icosphere, one_triangle

K = np.array([9.0, 4.0, 0.0])


def plane_wave_mesh(n=12, jitter=0.3):
    V, F = flat_grid(n, 1.0, jitter=jitter)
    mesh = TriMesh(V, F)
    E = mesh.E
    omega = (mesh.V[E[:, 1]] - mesh.V[E[:, 0]]) @ K
    return mesh, omega, np.exp(1j * mesh.V @ K)


def phase_error(z, ref):
    """max |arg(z/ref)| after removing the best global phase."""
    d = z * np.conj(ref)
    d = d * np.conj(d.sum()) / abs(d.sum())
    return np.abs(np.angle(d)).max()


@pytest.fixture(scope="module")
def bunny_ref():
    ref = load_reference(BUNNY / "data.json")
    return TriMesh(ref.V, ref.F), ref


def test_energy_matches_definition_and_real_form():
    rng = np.random.default_rng(1)
    mesh = TriMesh(*icosphere(1))
    omega = rng.uniform(-2, 2, mesh.n_edges)
    amp = rng.uniform(0.1, 2, mesh.n_vertices)
    z = rng.standard_normal(mesh.n_vertices) + 1j * rng.standard_normal(mesh.n_vertices)
    x = np.empty(2 * z.size)
    x[0::2], x[1::2] = z.real, z.imag
    a, b = mesh.E.T
    w = mesh.edge_areas
    for r in (None, amp):
        rr = np.ones(mesh.n_vertices) if r is None else r
        energy = np.sum(w * np.abs(rr[b] * z[a] * np.exp(1j * omega) - rr[a] * z[b]) ** 2)
        A = knoppel_matrix(mesh, omega, r)
        Ar = knoppel_matrix(mesh, omega, r, real=True)
        assert abs((A - A.conj().T)).max() < 1e-15          # Hermitian
        assert abs(np.vdot(z, A @ z) - energy) < 1e-12 * energy
        assert abs(x @ (Ar @ x) - energy) < 1e-12 * energy
        assert abs(Ar - Ar.T).max() < 1e-15                  # symmetric


def test_real_form_blocks_as_in_B7():
    V, F = one_triangle()
    mesh = TriMesh(V, F)
    omega = np.array([0.3, -1.1, 0.7])
    Ar = knoppel_matrix(mesh, omega, real=True).toarray()
    a, b = mesh.E[0]
    w = mesh.edge_areas[0]
    c, s = np.cos(omega[0]), np.sin(omega[0])
    np.testing.assert_allclose(Ar[2 * a:2 * a + 2, 2 * b:2 * b + 2],
                               -w * np.array([[c, s], [-s, c]]), atol=1e-16)
    # diagonal: each vertex has two edges of weight A_e = A_f / 2 (boundary)
    np.testing.assert_allclose(np.diag(Ar), np.repeat(2 * mesh.face_areas[0] / 2, 6))


def test_plane_wave_reproduced_whole_mesh():
    mesh, omega, zt = plane_wave_mesh()
    z = stripes(mesh, omega)
    assert phase_error(z, zt) < 1e-8
    # plain version is B-normalised and has constant modulus here
    assert abs(np.sum(mesh.vertex_areas * np.abs(z) ** 2) - 1) < 1e-12
    assert np.ptp(np.abs(z)) < 1e-8 * np.abs(z).max()
    amp = np.full(mesh.n_vertices, 0.3)
    za = stripes(mesh, omega, amp)
    np.testing.assert_allclose(np.abs(za), 0.3, rtol=1e-14)
    assert phase_error(za, zt) < 1e-8


def test_phase_convention_and_determinism():
    mesh, omega, _ = plane_wave_mesh()
    z1 = stripes(mesh, omega)
    z2 = StripeSolver(mesh).solve(omega)
    assert np.array_equal(z1, z2)                            # bit for bit
    assert z1[0].imag == 0 and z1[0].real > 0
    z3 = normalise_phase(z1 * np.exp(2.1j))
    np.testing.assert_allclose(z3, z1, atol=1e-15)


def test_bunny_zvals_is_amplitude_version_phase(bunny_ref):
    mesh, ref = bunny_ref
    z = stripes(mesh, ref.omega0, ref.amp0)
    err = phase_error(z, ref.z0)
    assert err < 2e-7                                        # ALGORITHMS.md B.7: 1.05e-7
    np.testing.assert_allclose(np.abs(z), ref.amp0, rtol=1e-14)


def test_fixed_region_keeps_fixed_values_and_recovers_plane_wave():
    mesh, omega, zt = plane_wave_mesh()
    fixed = mesh.V[:, 0] < 0.4
    c = np.where(fixed, 0.7 * zt, 0)
    u = stripes_fixed(mesh, omega, fixed, c, raw=True)
    assert np.array_equal(u[fixed], c[fixed])                # exactly
    np.testing.assert_allclose(u[~fixed], 0.7 * zt[~fixed], atol=1e-8)
    amp = np.full(mesh.n_vertices, 0.7)
    z = StripeSolver(mesh).solve_fixed(omega, fixed, c, amp)
    assert np.array_equal(z[fixed], c[fixed])
    np.testing.assert_allclose(z[~fixed], 0.7 * zt[~fixed], atol=1e-8)
    # the same through the one-off function, and deterministic
    assert np.array_equal(z, stripes_fixed(mesh, omega, fixed, c, amp))


def test_fixed_region_zero_values_design_variant():
    mesh, omega, zt = plane_wave_mesh()
    fixed = np.linalg.norm(mesh.V[:, :2] - 0.5, axis=1) > 0.35
    amp = np.where(fixed, 0.0, 1.0)
    z = stripes_fixed(mesh, omega, fixed, np.zeros(mesh.n_vertices), amp,
                      weight_by_amp=False)
    assert np.all(z[fixed] == 0)
    assert phase_error(z[~fixed], zt[~fixed]) < 1e-8
    np.testing.assert_allclose(np.abs(z[~fixed]), 1.0, rtol=1e-14)


def two_grids():
    V1, F1 = flat_grid(6, jitter=0.2)
    V2, F2 = flat_grid(6, jitter=0.2, seed=1)
    V = np.vstack([V1, V2 + [3.0, 0, 0]])
    mesh = TriMesh(V, np.vstack([F1, F2 + len(V1)]))
    omega = (mesh.V[mesh.E[:, 1]] - mesh.V[mesh.E[:, 0]]) @ K
    return mesh, omega, np.exp(1j * mesh.V @ K), np.arange(mesh.n_vertices) < len(V1)


def test_eigenvector_on_two_islands_has_a_pattern_on_each():
    # one smallest eigenvector lives on one island only (the other keeps round-off phases,
    # the cause of the two-antipodal-sources failure); per island each holds a plane wave
    mesh, omega, zt, first = two_grids()
    sol = StripeSolver(mesh)
    x = sol.eigenvector(omega)
    Av = mesh.vertex_areas
    for part in (first, ~first):
        assert phase_error(x[part], zt[part]) < 1e-7
        share = np.sum(Av[part] * np.abs(x[part]) ** 2)
        assert abs(share - Av[part].sum() / Av.sum()) < 1e-12
    assert abs(np.real(np.vdot(x, sol.mass @ x)) - 1) < 1e-12
    assert np.array_equal(sol.eigenvector(omega), x)             # deterministic


def test_fixed_region_free_island_without_fixed_neighbours():
    # the first grid fixed with incompatible values, the second free: nothing couples the
    # fixed values to the free island, which gets its own plane wave (was "no weight" error)
    mesh, omega, zt, fixed = two_grids()
    rng = np.random.default_rng(0)
    c = np.where(fixed, np.exp(1j * rng.uniform(0, 6, mesh.n_vertices)), 0)
    z = stripes_fixed(mesh, omega, fixed, c)
    assert np.array_equal(z[fixed], c[fixed])
    assert phase_error(z[~fixed], zt[~fixed]) < 1e-7


def test_fixed_region_with_zero_amplitude_free_vertices():
    # a band edit after one source: the free band has vertices of zero amplitude, whose rows
    # of the amplitude-weighted matrix vanish (eigenvalue 0 with s = 0 before the fix)
    mesh, omega, zt = plane_wave_mesh(16)
    x = mesh.V[:, 0]
    amp = np.where(x < 0.55, 1.0, 0.0)                    # the source's wrinkles end at 0.55
    fixed = (x < 0.3) | (x > 0.7)                         # band 0.3 < x < 0.7 is edited
    c = np.where(fixed, amp * zt, 0)
    z = stripes_fixed(mesh, omega, fixed, c, amp)
    assert np.array_equal(z[fixed], c[fixed])
    live = ~fixed & (amp > 0)
    # joined to the fixed wrinkles: the exact plane wave, global phase included
    assert np.abs(np.angle(z[live] * np.conj(zt[live]))).max() < 1e-7
    assert np.all(z[~fixed & (amp == 0)] == 0)


def test_bad_input_messages():
    mesh, omega, _ = plane_wave_mesh(4)
    n = mesh.n_vertices
    with pytest.raises(CWFError, match=rf"omega: expected shape \({mesh.n_edges},\), got \(3,\)"):
        stripes(mesh, omega[:3])
    amp = np.ones(n)
    amp[5] = -1
    with pytest.raises(CWFError, match="amp: expected values >= 0, got -1.0 at vertex 5"):
        stripes(mesh, omega, amp)
    bad = omega.copy()
    bad[2] = np.nan
    with pytest.raises(CWFError, match="omega: non-finite value at index 2"):
        stripes(mesh, bad)
    with pytest.raises(CWFError, match="every vertex is fixed"):
        stripes_fixed(mesh, omega, np.ones(n, bool), np.ones(n))
    with pytest.raises(CWFError, match=rf"fixed_mask: expected shape \({n},\)"):
        stripes_fixed(mesh, omega, np.ones(3, bool), np.ones(n))
    with pytest.raises(CWFError, match=rf"z_fixed: expected shape \({n},\)"):
        stripes_fixed(mesh, omega, np.zeros(n, bool), np.ones(2))


def test_failed_eigen_solve_message_names_no_solver_terms(monkeypatch):
    import core.stripes as st

    def fail(*a, **k):
        raise RuntimeError("ARPACK error -9999: Could not build an Arnoldi factorization")
    monkeypatch.setattr(st, "eigsh", fail)
    mesh, omega, _ = plane_wave_mesh(6)
    with pytest.raises(SolverError, match=r"^the wrinkle pattern could not be computed on this "
                                          r"mesh: check it for overlapping or very thin faces, "
                                          r"or try a longer wavelength$") as e:
        stripes(mesh, omega)
    assert "ARPACK" in str(e.value.__cause__)               # details kept for developers


@pytest.mark.parametrize("tiny", [1e-9, 1e-6])
def test_fixed_region_next_to_fading_amplitude_extends_the_fixed_values(tiny):
    # issue 12/13 (the sleeve's edit keyframes): free vertices whose amplitude fades to ~1e-9
    # carry ~0 energy against the mass, so when the fixed values disagree with ω (an edit)
    # the smallest eigenvector lives there and ignores them (s ≈ 0; refused before). The
    # fixed values are then extended by the Dirichlet minimiser of zᴴAz.
    mesh, omega, zt = plane_wave_mesh(20)
    x = mesh.V[:, 0]
    amp = np.where(x < 0.6, 1.0, tiny)
    fixed = x < 0.3
    c = np.where(fixed, np.exp(1j * mesh.V @ (K * [1.0, -1.0, 0])), 0)   # another direction
    solver = StripeSolver(mesh)
    z = solver.solve_fixed(omega, fixed, c, amp)
    assert np.array_equal(z[fixed], c[fixed])
    assert np.all(np.isfinite(z))
    np.testing.assert_allclose(np.abs(z[~fixed]), amp[~fixed], rtol=1e-12)
    # the minimiser: no perturbation of the free phases lowers the energy
    u = solver.solve_fixed(omega, fixed, c, amp, raw=True)
    A = solver.matrix(omega, amp)
    e0 = np.real(np.vdot(u, A @ u))
    rng = np.random.default_rng(0)
    for _ in range(3):
        d = np.where(fixed, 0, rng.normal(size=u.size) + 1j * rng.normal(size=u.size)) * 1e-3
        assert np.real(np.vdot(u + d, A @ (u + d))) >= e0 * (1 - 1e-9)
