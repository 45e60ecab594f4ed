"""Region edits of a CWF keyframe (paper §6.2, ALGORITHMS.md A §3.3–3.6).

Pipeline
--------
1. Per-vertex operations (:class:`VertexOps`): rotate the frequency by an angle about the face
   normal, scale the frequency, scale the amplitude, optional amplitude–frequency coupling.
2. Edited ω and a (A §3.3): the reference's corner loop, vectorised with its exact order
   semantics (:func:`edited_omega_amp`).
3. ω blended into the interface edges E_int (A §3.4, :func:`blend_omega`).
4. a blended into the interface-only vertices V_int (A §3.5, :func:`blend_amp`).
5. New z by the fixed-region amplitude-weighted Knöppel solve (A §3.6, :func:`target_z`).

Entry points: :func:`edit_keyframe` (general: any number of :class:`RegionEdit`, regions given
as per-vertex weights, face masks, :class:`~core.regions.Region` objects or the whole mesh),
and :func:`core.edit_reference.edit_from_reference` (data.json's ``region_local_details`` /
``region_global_details``, reproducing the reference's target keyframe).
"""
from __future__ import annotations

from dataclasses import dataclass
import numpy as np
import scipy.sparse as sp

from .cwf import CWF, corner_vectors, rotate, unit_phase, validate_cwf
from .errors import CWFError, SolverError
from .linalg import factorize
from .regions import Region, labels_from_regions, region_from_faces, region_from_weights
from .stripes import StripeSolver

__all__ = ["VertexOps", "RegionEdit", "edited_omega_amp", "blend_omega",
           "blend_amp", "target_z", "edit_keyframe", "run_edit", "REG"]

REG = 1e-3
"""Weight of the ‖x − x⁰‖² regulariser of the interface blends (A §3.4, §3.5)."""


@dataclass
class VertexOps:
    """Per-vertex edit operations (A §3.2).

    Attributes
    ----------
    edited : (n,) bool      vertices with an operation (the reference's type ≠ None)
    angle : (n,) float64    rotation of the frequency about the face normal, radians, CCW
    freq_scale : (n,) float64   frequency factor (> 0); wavelength is divided by it
    amp_scale : (n,) float64    amplitude factor m (>= 0), used when not coupled
    coupled : (n,) bool     amplitude follows frequency: a ← a⁰·amp_scale / freq_scale
    """
    edited: np.ndarray
    angle: np.ndarray
    freq_scale: np.ndarray
    amp_scale: np.ndarray
    coupled: np.ndarray

    @classmethod
    def none(cls, n):
        return cls(np.zeros(n, bool), np.zeros(n), np.ones(n), np.ones(n), np.zeros(n, bool))

    def set(self, mask, angle=0.0, freq_scale=1.0, amp_scale=1.0, coupled=False):
        """Give the vertices in ``mask`` (n,) bool one operation (in place)."""
        self.edited[mask] = True
        self.angle[mask] = angle
        self.freq_scale[mask] = freq_scale
        self.amp_scale[mask] = amp_scale
        self.coupled[mask] = coupled


def _check_op(rotate_deg, freq_scale, amp_scale, where):
    for name, val in (("rotate_deg", rotate_deg), ("freq_scale", freq_scale),
                      ("amp_scale", amp_scale)):
        if isinstance(val, bool) or not isinstance(val, (int, float, np.floating, np.integer)) \
                or not np.isfinite(val):
            raise CWFError(f"{where}{name}: expected a finite number, got {val!r}")
    if freq_scale <= 0:
        raise CWFError(f"{where}freq_scale: expected > 0, got {freq_scale}")
    if amp_scale < 0:
        raise CWFError(f"{where}amp_scale: expected >= 0, got {amp_scale}")


@dataclass
class RegionEdit:
    """One edit: an operation applied in a region.

    Parameters
    ----------
    region : Region, (n,) float weights in [0, 1], (m,) bool face mask, face indices, or None
        None means the whole mesh (a global edit, no interface). Weights follow
        :func:`core.regions.region_from_weights` (vertex painted when weight ≥ 0.5, face
        selected when all its corners are painted; other faces with a corner of weight > 0,
        and the ``interface_width`` rings around the selection, are interface), and are
        strengths: a vertex of weight w gets rotation w·θ, frequency factor
        ``freq_scale**w`` and amplitude factor ``amp_scale**w`` (:attr:`Region.strength`).
    rotate_deg : float   rotation of the wrinkle direction, degrees, CCW about the normal
    freq_scale : float   frequency factor (2 = half the wavelength), > 0
    amp_scale : float    amplitude factor, >= 0
    coupled : bool       amplitude follows frequency (a ← a·amp_scale/freq_scale)
    interface_width : int   interface rings when ``region`` is weights or faces
    """
    region: object = None
    rotate_deg: float = 0.0
    freq_scale: float = 1.0
    amp_scale: float = 1.0
    coupled: bool = False
    interface_width: int = 3

    def resolve(self, mesh, index=0):
        """The :class:`Region` of this edit on ``mesh`` (None for a global edit)."""
        where = f"regions[{index}]: "
        _check_op(self.rotate_deg, self.freq_scale, self.amp_scale, where)
        r = self.region
        if r is None or isinstance(r, Region):
            return r
        a = np.asarray(r)
        try:
            if a.dtype == bool or a.dtype.kind in "iu":
                return region_from_faces(mesh, a, self.interface_width)
            if a.dtype.kind == "f" and a.shape == (mesh.n_vertices,):
                return region_from_weights(mesh, a, interface_width=self.interface_width)
        except CWFError as err:
            raise CWFError(f"{where}{err}") from None
        raise CWFError(f"{where}region: expected a Region, ({mesh.n_vertices},) weights or "
                       f"face indices/mask, got array of shape {a.shape} and dtype {a.dtype}")


# ------------------------------------------------------------------ A §3.3
def edited_omega_amp(mesh, omega0, amp0, ops):
    """Edited ω and amplitude before blending: the literal corner loop of A §3.3.

    Parameters
    ----------
    mesh : TriMesh
    omega0 : (e,) float64, amp0 : (n,) float64
    ops : VertexOps

    Returns
    -------
    omega_edit : (e,) float64, amp_edit : (n,) float64

    Notes
    -----
    The reference loops faces f = 0..m−1 and corners c = 0..2; an edited corner *adds*
    s·(u·r)/(2 d_e) to both its edges (u = rotated/scaled corner vector of ω⁰), an unedited
    corner *assigns* ω⁰ to both. We reproduce it exactly without a Python loop: per edge, the
    value is ω⁰ if some unedited corner touches it (else 0) plus the additions made after the
    last such corner, summed in corner order (so even the rounding is the loop's).
    Amplitude: a⁰ at unedited vertices; a⁰·amp_scale if not coupled; a⁰·amp_scale/freq_scale
    if coupled (the reference ignores amp_scale when coupled:
    :func:`core.edit_reference.ops_from_reference` passes 1; its Rotate + coupled keeps a⁰,
    which is freq_scale = 1 here).
    """
    omega0, amp0, _ = validate_cwf(mesh, omega0, amp0)
    F = mesh.F
    e0, e1, r0, r1, s0, s1 = mesh.corner_frames()
    d = np.where(mesh.boundary_edges, 1.0, 2.0)
    ed_all = ops.edited[F]                               # (m, 3) corner edited?
    # Only faces with an edited corner matter: every other corner assigns ω⁰, and every event
    # of an edge touched by an edited corner comes from a face containing that corner's vertex.
    act = np.flatnonzero(ed_all.any(axis=1))             # ascending: loop order kept
    omega_edit = np.array(omega0, dtype=np.float64)
    if act.size:
        e0, e1, r0, r1, s0, s1 = (x[act] for x in (e0, e1, r0, r1, s0, s1))
        Fa, ed = F[act], ed_all[act]
        U = corner_vectors(mesh, omega0, act)
        nrm = np.repeat(mesh.face_normals[act][:, None, :], 3, axis=1)
        # n·U by np.sum: the rounding the reference figures of the edit were pinned with
        Ur = rotate(U, nrm, ops.angle[Fa], axial=np.sum(nrm * U, axis=-1))
        Ur = Ur * ops.freq_scale[Fa][..., None]
        c0 = s0 * np.einsum("fck,fck->fc", Ur, r0) / (2.0 * d[e0])
        c1 = s1 * np.einsum("fck,fck->fc", Ur, r1) / (2.0 * d[e1])
        # Events in loop order: corner k handles e0 then e1 (different edges).
        edge = np.stack([e0, e1], axis=2).reshape(-1)
        val = np.stack([c0, c1], axis=2).reshape(-1)
        add = np.repeat(ed.reshape(-1), 2)
        order = np.arange(edge.size)
        touched = np.unique(edge[add])
        last_assign = np.full(mesh.n_edges, -1, dtype=np.int64)
        np.maximum.at(last_assign, edge[~add], order[~add])
        keep = add & (order > last_assign[edge])
        omega_edit[touched] = np.where(last_assign[touched] >= 0, omega0[touched], 0.0)
        ke, kv = edge[keep], val[keep]                   # already in loop order
        # rank of each kept event among its edge's kept events (stable in loop order)
        srt = np.argsort(ke, kind="stable")
        ke_s = ke[srt]
        start = np.r_[0, np.flatnonzero(ke_s[1:] != ke_s[:-1]) + 1]
        rank_s = np.arange(ke_s.size) - np.repeat(start, np.diff(np.r_[start, ke_s.size]))
        rank = np.empty_like(rank_s)
        rank[srt] = rank_s
        for k in range(int(rank.max()) + 1 if rank.size else 0):
            sel = rank == k
            omega_edit[ke[sel]] += kv[sel]               # one event per edge per pass
    amp_edit = np.where(ops.coupled, amp0 * ops.amp_scale / ops.freq_scale,
                        amp0 * ops.amp_scale)
    amp_edit = np.where(ops.edited, amp_edit, amp0)
    return omega_edit, amp_edit


# ------------------------------------------------------------------ A §3.4 / §3.5
def _solve_free(H, free, x_fixed_full, rhs_extra, what):
    """Solve H_ff x_f = −H_fc x_c + rhs_extra_f; returns the full vector."""
    x = x_fixed_full.copy()
    if not free.any():
        return x
    fi = np.flatnonzero(free)
    ci = np.flatnonzero(~free)
    H = H.tocsc()
    Hff = H[fi][:, fi]
    b = rhs_extra[fi] - H[fi][:, ci] @ x_fixed_full[ci]
    try:
        x[fi] = factorize(Hff, spd=True).solve(b)
    except SolverError as err:
        raise SolverError(f"the edit could not be blended into its surroundings ({what}): "
                          f"widen the region's interface or check the mesh there for very "
                          f"thin faces") from err
    return x


def blend_omega(mesh, labels, omega_edit, omega0):
    """Blend ω into the interface edges (A §3.4; paper Eq. 26 with the code's factors).

    Minimise ½Σ_{f interface} curl_f² + ½Σ_{v ∈ interface faces} (Σ_{e∋v} σ_{v,e} c_e ω_e)²
    + (10⁻³/2)‖ω − ω⁰‖² over ω on E_int; every other edge keeps ω_edit.

    Returns omega1 : (e,) float64 (= ω_edit if there are no interface faces).
    """
    free = labels.E_int
    inter = labels.interface_faces
    if not inter.any() or not free.any():
        return np.array(omega_edit, dtype=np.float64)
    C = mesh.d1[np.flatnonzero(inter)]
    iv = np.zeros(mesh.n_vertices, dtype=bool)
    iv[mesh.F[inter].ravel()] = True
    D = (mesh.d0.T @ sp.diags(mesh.cot_weights)).tocsr()[np.flatnonzero(iv)]
    H = (C.T @ C + D.T @ D + REG * sp.identity(mesh.n_edges)).tocsr()
    return _solve_free(H, free, np.asarray(omega_edit, dtype=np.float64),
                       REG * np.asarray(omega0, dtype=np.float64), "wrinkle directions")


def blend_amp(mesh, labels, amp_edit, amp0, omega1):
    """Blend the amplitude into the interface-only vertices V_int (A §3.5; paper Eq. 27).

    Minimise −½aᵀLa + (10⁻³/2)‖a − a⁰‖² + Σ_{f interface} curl_f(ω¹)²/12·Σ_{v∈f} a_v²
    over a on V_int; every other vertex keeps a_edit.

    Returns amp1 : (n,) float64 (= a_edit if there are no interface faces).
    """
    free = labels.V_int
    inter = labels.interface_faces
    if not inter.any() or not free.any():
        return np.array(amp_edit, dtype=np.float64)
    curl = mesh.d1 @ np.asarray(omega1, dtype=np.float64)
    w = np.where(inter, curl ** 2 / 6.0, 0.0)
    diag = np.bincount(mesh.F.ravel(), np.repeat(w, 3), minlength=mesh.n_vertices)
    H = (-mesh.cotan_laplacian + sp.diags(REG + diag)).tocsr()
    return _solve_free(H, free, np.asarray(amp_edit, dtype=np.float64),
                       REG * np.asarray(amp0, dtype=np.float64), "amplitude")


# ------------------------------------------------------------------ A §3.6
def target_z(mesh, labels, omega1, amp1, z0_full, solver=None):
    """New z: fixed-region amplitude-weighted Knöppel solve (A §3.6).

    Parameters
    ----------
    labels : RegionLabels   V_fix vertices keep ``z0_full``; V_sel ∪ V_int are free
    omega1 : (e,), amp1 : (n,)   blended target ω and amplitude (weights r = amp1)
    z0_full : (n,) complex128    keyframe-0 full values a⁰·z̃⁰ (the fixed block, as the code)
    solver : StripeSolver or None

    Returns
    -------
    z1_full : (n,) complex128   a¹ e^{i arg u} on free vertices, exactly z⁰ on fixed ones
    unit : (n,) complex128      e^{i arg u} on free vertices, 0 where u = 0 (no wrinkles reach
                                the vertex), 1 on fixed ones (undefined there)
    """
    solver = solver or StripeSolver(mesh)
    u = solver.solve_fixed(omega1, labels.V_fix, z0_full, amp1, raw=True)
    # a free vertex with no phase (u = 0: no wrinkles around it) gets z̃ = 0 unless it has
    # an amplitude of its own (then e^{i arg 0} = 1)
    unit = np.where(labels.V_fix | (amp1 > 0), np.exp(1j * np.angle(u)), unit_phase(u))
    unit = np.where(labels.V_fix, 1.0, unit)
    z1 = np.where(labels.V_fix, z0_full, amp1 * unit)
    return z1, unit


# ------------------------------------------------------------------ drivers
def run_edit(mesh, omega0, amp0, z0_unit, z0_full, ops, labels, whole_mesh, solver):
    """Edit pipeline: ω0 (e,), amp0 (n,), z0 (n,) -> (CWF with unit z̃, full z¹ (n,) complex)."""
    omega_edit, amp_edit = edited_omega_amp(mesh, omega0, amp0, ops)
    if whole_mesh:
        solver = solver or StripeSolver(mesh)
        x = solver.eigenvector(omega_edit, amp_edit)
        unit = np.where(amp_edit > 0, np.exp(1j * np.angle(x)), unit_phase(x))
        return CWF(omega_edit, amp_edit, unit), amp_edit * unit
    omega1 = blend_omega(mesh, labels, omega_edit, omega0)
    # the cot Laplacian of obtuse triangles can overshoot below 0 at an amplitude step (a band
    # leaving a source's wrinkles): amplitudes are >= 0 (**[ours≠ref]**: the reference keeps
    # the negative values; none occur in its examples, so its target is reproduced)
    amp1 = np.maximum(blend_amp(mesh, labels, amp_edit, amp0, omega1), 0.0)
    z1, unit = target_z(mesh, labels, omega1, amp1, z0_full, solver)
    fix = labels.V_fix
    # a¹ = |z¹| (A §3.6): on V_fix that is a⁰, kept bit for bit; likewise z̃⁰ there.
    return CWF(omega1, np.where(fix, amp0, amp1), np.where(fix, z0_unit, unit)), z1


def edit_keyframe(mesh, omega, amp, z, regions, *, solver=None):
    """Edit a keyframe in one or more regions and return a valid new keyframe.

    Parameters
    ----------
    mesh : TriMesh
    omega : (e,) float64   keyframe one-form
    amp : (n,) float64     keyframe amplitude (>= 0)
    z : (n,) complex128    keyframe unit phase z̃ (the full value is amp·z)
    regions : RegionEdit or list of RegionEdit
        Local edits (``region`` given) define the selected / interface / fixed labels and
        must not overlap. A global edit (``region=None``) re-solves the whole mesh (no
        interface, no fixed vertices, A §3.1 ``select_all``); it must be the only edit
        (apply global and local edits one after the other: outside the local regions z
        stays fixed, so a global operation there would leave ω and z inconsistent).
    solver : StripeSolver, optional   reused across calls on the same mesh

    Returns
    -------
    CWF(omega1 (e,), amp1 (n,), z1 (n,) unit)
        On V_fix the amplitude and z̃ are kept bit for bit, and so is ω on every E_fix edge
        without an endpoint in V_sel (all of E_fix unless a fixed face touches a selected
        vertex, which needs a very thin interface: there the reference's corner loop mixes
        ω⁰ and the edited value, A §3.3). Inside, z1 comes from the fixed-region Knöppel
        solve against omega1.
    """
    omega, amp, z = validate_cwf(mesh, omega, amp, z)
    if isinstance(regions, RegionEdit):
        regions = [regions]
    regions = list(regions)
    if not regions:
        raise CWFError("regions: expected at least one RegionEdit, got none")
    ops = VertexOps.none(mesh.n_vertices)
    local, glob = [], []
    for i, r in enumerate(regions):
        if not isinstance(r, RegionEdit):
            raise CWFError(f"regions[{i}]: expected a RegionEdit, got {type(r).__name__}")
        reg = r.resolve(mesh, i)
        (glob if reg is None else local).append((r, reg))
    if len(glob) > 1 or (glob and local):
        raise CWFError(f"regions: a global edit (region=None) must be the only edit, got "
                       f"{len(glob)} global and {len(local)} local; apply them one after "
                       f"the other")
    for r, _ in glob:
        ops.set(np.ones(mesh.n_vertices, bool), np.deg2rad(r.rotate_deg), r.freq_scale,
                r.amp_scale, r.coupled)
    labels = labels_from_regions(mesh, [reg for _, reg in local])
    for i, (r, reg) in enumerate(local):
        vm = reg.vertices(mesh)
        if not np.any(amp[vm] > 0):
            raise CWFError(f"regions[{i}]: the region has no wrinkles to edit: add a source "
                           f"that reaches it")
        # weights are strengths: w of the edit, rotation w·θ, factors s^w, m^w
        w = np.ones(int(vm.sum())) if reg.strength is None else reg.strength[vm]
        ops.set(vm, w * np.deg2rad(r.rotate_deg), r.freq_scale ** w, r.amp_scale ** w,
                r.coupled)
    kf, _ = run_edit(mesh, omega, amp, z, amp * z, ops, labels, not local, solver)
    return kf
