"""Independent segments solved concurrently (the segments of :mod:`.segments`).

:func:`solve_segments` runs a list of segment tasks serially, on threads, or on worker
processes. Workers are started by the ``spawn`` method with the running interpreter set
explicitly (``sys.executable``: Blender's bundled Python inside Blender), import this
``core`` package as a top-level package from its folder (so it works whatever name the
add-on's copy has), and exchange only plain arrays and dicts. Their BLAS/OpenMP pools are
limited to one thread (``*_NUM_THREADS=1`` in their environment), so k workers use k cores.
Results are returned in task order and are bit-identical to the serial path (the same
deterministic computation on the same inputs). Cancel: ``should_cancel`` is polled; worker
processes are terminated at once, threads stop at their next cancel check.

Measured (docs/solver_notes.md, "Segments in parallel"): processes beat threads on this
solver, whose Newton iterations are many small numpy/scipy calls that hold the GIL between
them; ``mode='auto'`` picks processes when there are several big segments and cores
(:func:`auto_mode`).
"""
from __future__ import annotations

import multiprocessing as mp
import os
import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict
from multiprocessing.connection import wait
from pathlib import Path

import numpy as np

from .. import errors
from ..cwf import CWF, Keyframe
from ..errors import Cancelled, CWFError
from ..mesh import TriMesh
from .options import NewtonOptions
from .segments import SegmentSolution, solve_segment

__all__ = ["solve_segments", "MODES", "default_workers", "idle_cores", "auto_mode",
           "AUTO_MIN_WORK"]

MODES = ("auto", "serial", "thread", "process")
AUTO_MIN_WORK = 30_000
"""``mode='auto'`` starts worker processes only when at least two space-time segments each
have this many unknown vertex-frames (vertices × solved frames): below it a segment solves
in about a worker's start-up time (bunny, 502 vertices × 26 frames = 13k: serial 7.05 s,
processes 9.00 s); the issue-13 sleeve (1,584 × 40 = 63k) gains (docs/solver_notes.md,
"Segments in parallel")."""
_BLAS_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
              "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")
_ROOT = str(Path(__file__).resolve().parents[2])      # the folder holding this ``core``
_BOOT = ("import sys\nsys.path.insert(0, ROOT)\n"
         "from core.interpolation.parallel import _worker_loop\n_worker_loop(CONN)\n")


def default_workers():
    """Usable cores (the process's CPU affinity where the platform tells it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def idle_cores():
    """Cores not busy with other work: :func:`default_workers` minus the 1-minute load
    average beyond this process's own ≈ 1 (all of them where the platform has no load
    average, e.g. Windows). On a shared machine whose other core is busy, worker processes
    only slow each segment down (docs/solver_notes.md, "Segments in parallel")."""
    cores = default_workers()
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):
        return cores
    return max(1, min(cores, int(cores - max(0.0, load - 1.0) + 0.5)))


def _work(mesh, task):
    """Unknown vertex-frames of one segment task (0 for the baselines, which do not solve)."""
    if task.get("method", "cwf") != "cwf":
        return 0
    frames = int(task["kf_b"].frame) - int(task["kf_a"].frame) + 1
    g = task.get("guide_frames")
    if g is not None:
        frames = min(frames, int(g))
    return mesh.n_vertices * frames


def auto_mode(mesh, tasks, workers):
    """What ``mode='auto'`` runs: 'process' when at least two cores are free (``workers``,
    capped by :func:`idle_cores` in :func:`solve_segments`) and at least two tasks have
    :data:`AUTO_MIN_WORK` vertex-frames or more, else 'serial'."""
    big = sum(_work(mesh, t) >= AUTO_MIN_WORK for t in tasks)
    return "process" if workers >= 2 and big >= 2 else "serial"


def solve_segments(mesh, tasks, *, mode="auto", workers=None, progress=None,
                   should_cancel=None):
    """Solve independent segments; results in task order.

    Parameters
    ----------
    mesh : TriMesh
    tasks : list of dict   keyword arguments of :func:`.segments.solve_segment`: ``kf_a``,
        ``kf_b`` (core.cwf.Keyframe) and optionally region, ratios, method, guide_frames,
        solver, solver_options, resolution
    mode : 'auto' | 'serial' | 'thread' | 'process'   ('auto': :func:`auto_mode`, processes
        when there are two cores and at least two segments big enough to repay a worker's
        start-up, else serial)
    workers : int or None   concurrent workers (None: :func:`default_workers`)
    progress(fraction, message) : called as segments advance and complete (overall fraction)
    should_cancel() -> bool : polled; True raises :class:`core.errors.Cancelled`

    Returns
    -------
    list of SegmentSolution (``stats['parallel']``: the mode that ran, 'auto' resolved)
    """
    if mode not in MODES:
        raise CWFError(f"mode: expected one of {', '.join(MODES)}, got {mode!r}")
    n = len(tasks)
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise CWFError(f"workers: expected an integer >= 1, got {workers}")
    workers = min(workers, max(n, 1))
    if mode == "auto":
        workers = min(workers, idle_cores())
        mode = auto_mode(mesh, tasks, workers)
    if n == 0:
        return []
    tracker = _Tracker(n, progress)
    if mode == "serial" or workers == 1:
        mode, out = "serial", []
        for i, t in enumerate(tasks):
            out.append(solve_segment(mesh, progress=tracker.part(i),
                                     should_cancel=should_cancel, **t))
            tracker.done(i)
    elif mode == "thread":
        out = _threads(mesh, tasks, workers, tracker, should_cancel)
    else:
        out = _processes(mesh, tasks, workers, tracker, should_cancel)
    for r in out:
        r.stats["parallel"] = mode          # how it was solved (stats only, not in the key)
    return out


class _Tracker:
    """Overall progress: the mean of the per-segment fractions (thread-safe)."""

    def __init__(self, n, progress):
        self.frac = np.zeros(n)
        self.progress = progress
        self.lock = threading.Lock()

    def update(self, i, f, msg=""):
        if self.progress is None:
            return
        with self.lock:
            self.frac[i] = max(self.frac[i], min(float(f), 1.0))
            total = float(self.frac.mean())
        self.progress(total, f"segment {i + 1}/{self.frac.size}: {msg}")

    def part(self, i):
        return lambda f, msg="": self.update(i, f, msg)

    def done(self, i):
        self.update(i, 1.0, "solved")


def _threads(mesh, tasks, workers, tracker, should_cancel):
    stop = threading.Event()

    def cancel():
        if stop.is_set():
            return True
        if should_cancel is not None and should_cancel():
            stop.set()
        return stop.is_set()

    def run(i):
        r = solve_segment(mesh, progress=tracker.part(i), should_cancel=cancel, **tasks[i])
        tracker.done(i)
        return r

    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(run, i) for i in range(len(tasks))]
        try:
            return [f.result() for f in futures]
        except BaseException:
            stop.set()
            raise


# ------------------------------------------------------------------ processes
def _payload(mesh, task):
    """A task as plain arrays and values (picklable without this package's classes)."""
    t = dict(task)
    kfs = [(int(k.frame), np.asarray(k.cwf.omega), np.asarray(k.cwf.amp), np.asarray(k.cwf.z))
           for k in (t.pop("kf_a"), t.pop("kf_b"))]
    region = t.pop("region", None)
    if region is not None:
        region = np.asarray(getattr(region, "face_labels", region))
    opts = t.pop("solver_options", None)
    if isinstance(opts, NewtonOptions):
        opts = asdict(opts)
    weights = t.pop("weights", None)
    return {"V": np.asarray(mesh.V), "F": np.asarray(mesh.F), "kfs": kfs, "region": region,
            "solver_options": opts, "weights": weights, "kwargs": t}


def _run_payload(p, progress):
    mesh = TriMesh(p["V"], p["F"], validate=False)
    ka, kb = (Keyframe(f, CWF(o, a, z)) for f, o, a, z in p["kfs"])
    return solve_segment(mesh, ka, kb, region=p["region"], solver_options=p["solver_options"],
                         weights=p["weights"], progress=progress, **p["kwargs"])


def _worker_loop(conn):
    """Worker process: solve the payloads received on ``conn`` until None arrives."""
    while True:
        msg = conn.recv()
        if msg is None:
            return
        i, payload = msg
        try:
            r = _run_payload(payload, lambda f, m="": conn.send(("progress", i, (f, m))))
            conn.send(("done", i, (r.frames, r.z, r.stats)))
        except Exception as err:        # sent to the parent, re-raised there
            conn.send(("error", i, (type(err).__name__, str(err))))


def _processes(mesh, tasks, workers, tracker, should_cancel):
    ctx = mp.get_context("spawn")
    ctx.set_executable(sys.executable)
    saved = {k: os.environ.get(k) for k in _BLAS_VARS}
    procs, conns = [], []
    try:
        os.environ.update({k: "1" for k in _BLAS_VARS})
        for _ in range(workers):
            parent, child = ctx.Pipe()
            p = ctx.Process(target=exec, args=(_BOOT, {"ROOT": _ROOT, "CONN": child}),
                            daemon=True)
            p.start()
            child.close()
            procs.append(p)
            conns.append(parent)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    results = [None] * len(tasks)
    pending = list(range(len(tasks)))[::-1]
    busy = {}
    try:
        for c in conns:
            if pending:
                i = pending.pop()
                c.send((i, _payload(mesh, tasks[i])))
                busy[c] = i
        while busy:
            if should_cancel is not None and should_cancel():
                raise Cancelled("interpolation cancelled")
            for c in wait(list(busy), timeout=0.05):
                try:
                    kind, i, body = c.recv()
                except EOFError:
                    raise errors.SolverError(f"segment {busy[c] + 1}: worker process ended "
                                             f"unexpectedly") from None
                if kind == "progress":
                    tracker.update(i, body[0], body[1])
                    continue
                if kind == "error":
                    cls = getattr(errors, body[0], None)
                    if not (isinstance(cls, type) and issubclass(cls, CWFError)):
                        cls = errors.SolverError
                    raise cls(body[1])
                results[i] = SegmentSolution(*body)
                tracker.done(i)
                del busy[c]
                if pending:
                    j = pending.pop()
                    c.send((j, _payload(mesh, tasks[j])))
                    busy[c] = j
        for c in conns:
            c.send(None)
        for p in procs:
            p.join(timeout=5)
    finally:
        for p in procs:
            if p.is_alive():
                p.terminate()
                p.join(timeout=5)
        for c in conns:
            c.close()
    return results
