"""Per-frame factorisations of the block preconditioner, alternatives side by side.

    python bench/factor.py [--levels 0,1] [--reps 20]

Captures the frame blocks of the first block-preconditioner builds of a real solve (the
bunny edit, 51 frames, and its Loop ×1 refinement with R_kn × 4, whose exact phase uses the
block preconditioner), then times in this one process, on the same blocks:

* ``superlu``: ``BlockTridiagonalPreconditioner`` as the solver builds it (SuperLU per
  frame, ordering computed once) — the build and one application (forward + backward
  sweep, 2P − 1 frame solves);
* ``superlu+threads``: the same factorisations on a thread pool over frames (2 threads);
* ``superlu+cholmod``: the preconditioner with ``core.interpolation.frame_factor``'s
  CHOLMOD backend (``cholespy`` importable: run this script with a Python that has it):
  SuperLU first (the positive definite test), then CHOLMOD's factor for the sweeps;
* ``cholmod alone``: one ``CholeskySolverD`` per frame (analysis + factorisation each
  build), without the SuperLU test (unsafe on indefinite blocks, for the build's cost);
* ``batched``: the application cannot batch right-hand sides across frames (each frame's
  right-hand side needs the previous frame's solution), so only the backward sweep of a
  twisted split is batchable; not measured separately.

Prints seconds per build and per application and the ratio to ``superlu``, and checks
that each alternative applies the same operator (relative difference of M⁻¹r).
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))


def capture(levels, n_builds=2):
    """[(blocks, diag2, coupling)] of the first ``n_builds`` block-preconditioner builds."""
    from core.interpolation import interpolate_keyframes
    from core.interpolation import preconditioners as P
    from interpolate import _refined
    got = []
    orig = P.BlockTridiagonalPreconditioner.__init__

    class Done(Exception):
        pass

    def rec(self, blocks, diag2, coupling, probe=False):
        got.append((blocks, diag2.copy(), coupling.copy()))
        if len(got) >= n_builds:
            raise Done
        orig(self, blocks, diag2, coupling, probe)

    mesh, kfs, labels = _refined(levels)
    ratios = (1000.0, 1000.0 * 4 ** levels)
    P.BlockTridiagonalPreconditioner.__init__ = rec
    try:
        interpolate_keyframes(mesh, kfs, region=labels, ratios=ratios)
    except Done:
        pass
    finally:
        P.BlockTridiagonalPreconditioner.__init__ = orig
    return got


def corrected(blocks, diag2, coupling):
    """The P permuted frame matrices S̃_p (CSC) that the preconditioner factorises, and the
    permutation (core.interpolation.preconditioners.corrected_frames)."""
    from core.interpolation import preconditioners as P
    mats, perm, _ = P.corrected_frames(blocks, diag2, coupling)
    return mats, perm


class Sweeps:
    """The preconditioner's sweeps over given per-frame solve functions."""

    def __init__(self, solvers, coupling, perm):
        self.sol, self.perm = solvers, perm
        self.c = np.repeat(coupling, 2, axis=1)[:, perm]

    def solve(self, r):
        sol, c = self.sol, self.c
        P = len(sol)
        r = r.reshape(P, -1)[:, self.perm]
        y = np.empty_like(r)
        y[0] = sol[0](r[0])
        for p in range(1, P):
            y[p] = sol[p](r[p] + c[p] * y[p - 1])
        for p in range(P - 2, -1, -1):
            y[p] += sol[p](c[p + 1] * y[p + 1])
        out = np.empty_like(y)
        out[:, self.perm] = y
        return out.reshape(-1)


def _splu(S):
    return spla.splu(S, permc_spec="NATURAL", diag_pivot_thresh=0.0,
                     options={"SymmetricMode": True}).solve


def _cholmod(S):
    import cholespy
    f = cholespy.CholeskySolverD(S.shape[0], S.indptr.astype(np.int32),
                                 S.indices.astype(np.int32), S.data.astype(np.float64),
                                 cholespy.MatrixType.CSC)

    def solve(b):
        x = np.empty_like(b)
        f.solve(np.ascontiguousarray(b), x)
        return x
    return solve


def _best(fn, reps):
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return min(ts), out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="0,1")
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--solve", action="store_true",
                    help="also the whole solve with each backend, alternating, twice")
    args = ap.parse_args(argv)
    from core.interpolation import preconditioners as P
    try:
        import cholespy  # noqa: F401
        have_chol = True
    except ImportError:
        have_chol = False
    print(f"load average {os.getloadavg()[0]:.2f}; cholespy "
          f"{'yes' if have_chol else 'not importable (run with a Python that has it)'}")
    pool = ThreadPoolExecutor(2)
    for lv in (int(x) for x in args.levels.split(",")):
        for k, (blocks, diag2, coupling) in enumerate(capture(lv)):
            mats, perm = corrected(blocks, diag2, coupling)
            n, Pn = mats[0].shape[0], len(mats)
            r = np.random.default_rng(0).standard_normal(Pn * n)
            from core.interpolation import frame_factor
            rows = []
            for name in ("superlu", "cholmod") if have_chol else ("superlu",):
                frame_factor.backend(name)
                t, prec = _best(lambda: P.BlockTridiagonalPreconditioner(blocks, diag2,
                                                                          coupling), 3)
                a, y = _best(lambda: prec.solve(r), args.reps)
                if name == "superlu":
                    t_ref, a_ref, y_ref = t, a, y
                rows.append((name if name == "superlu" else "superlu+cholmod", t, a,
                             float(np.linalg.norm(y - y_ref) / np.linalg.norm(y_ref))))
            frame_factor.backend("superlu")
            cands = [("superlu+threads", lambda: list(pool.map(_splu, mats)))]
            if have_chol:
                cands += [("cholmod alone", lambda: [_cholmod(S) for S in mats])]
            for name, build in cands:
                t, sols = _best(build, 3)
                sw = Sweeps(sols, coupling, perm)
                a, y = _best(lambda: sw.solve(r), args.reps)
                rows.append((name, t, a, float(np.linalg.norm(y - y_ref)
                                               / np.linalg.norm(y_ref))))
            print(f"\nLoop x{lv}, build {k + 1}: {Pn} frames x {n} unknowns, "
                  f"{mats[0].nnz} nonzeros per frame")
            print(f"{'':18s} {'build s':>9s} {'/superlu':>9s} {'apply ms':>9s} "
                  f"{'/superlu':>9s} {'rel diff':>9s}")
            for name, t, a, d in rows:
                print(f"{name:18s} {t:9.4f} {t / t_ref:9.3f} {1e3 * a:9.3f} "
                      f"{a / a_ref:9.3f} {d:9.1e}")
        if args.solve and have_chol:
            whole_solves(lv)


def whole_solves(levels):
    """The whole solve with each backend, alternating (wall and CPU seconds)."""
    from core.interpolation import frame_factor, interpolate_keyframes
    from interpolate import _refined
    mesh, kfs, labels = _refined(levels)
    ratios = (1000.0, 1000.0 * 4 ** levels)
    print(f"\nLoop x{levels} whole solve ({mesh.n_vertices} vertices, R_kn x {4 ** levels})")
    print(f"{'':10s} {'wall s':>8s} {'CPU s':>8s} {'Newton':>7s} {'CG':>6s} {'energy':>18s}")
    base = {}
    for rep in range(2):
        for name in ("superlu", "cholmod"):
            frame_factor.backend(name)
            t, c = time.perf_counter(), time.process_time()
            seq = interpolate_keyframes(mesh, kfs, region=labels, ratios=ratios)
            t, c = time.perf_counter() - t, time.process_time() - c
            st = seq.stats
            base.setdefault(rep, {})[name] = (t, c)
            print(f"{name:10s} {t:8.2f} {c:8.2f} {st['iterations']:7d} "
                  f"{st['linear_iterations']:6d} {st['energy']:18.10f}")
        b = base[rep]
        print(f"cholmod / superlu: wall {b['cholmod'][0] / b['superlu'][0]:.3f}, "
              f"CPU {b['cholmod'][1] / b['superlu'][1]:.3f}")
    frame_factor.backend("superlu")


if __name__ == "__main__":
    main()
