"""Independent segments solved concurrently (the segments of :mod:`.segments`).

:func:`solve_segments` runs a list of segment tasks serially, on threads, or on worker
processes (:mod:`.processes`: plain interpreters started from this package's own
:mod:`.worker` entry point, never the caller's ``__main__``). Results are returned in task
order and are bit-identical whichever way they ran (the same deterministic computation on
the same inputs); no choice depends on the machine's load. Cancel: ``should_cancel`` is
polled; worker processes are ended at once, threads stop at their next cancel check.

Measured (docs/solver_notes.md, "Segments in parallel"): processes beat threads on this
solver, whose Newton iterations are many small numpy/scipy calls that hold the GIL between
them; ``mode='auto'`` picks processes when there are several segments big enough to repay
a worker's start-up (:func:`auto_mode`).
"""
from __future__ import annotations

import logging
import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..errors import CWFError
from .processes import WorkersUnavailable, find_python, run_in_processes
from .segments import solve_segment

__all__ = ["solve_segments", "MODES", "default_workers", "auto_mode", "AUTO_MIN_WORK"]

log = logging.getLogger(__name__)
MODES = ("auto", "serial", "thread", "process")
AUTO_MIN_WORK = 30_000
"""``mode='auto'`` starts worker processes only when at least two space-time segments each
have this many unknown vertex-frames (vertices × solved frames): below it a segment solves
in about a worker's start-up time (bunny, 502 vertices × 26 frames = 13k: serial 7.05 s,
processes 9.00 s); the issue-13 sleeve (1,584 × 40 = 63k) gains (docs/solver_notes.md,
"Segments in parallel")."""


def default_workers():
    """Usable cores (the process's CPU affinity where the platform tells it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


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
    """What ``mode='auto'`` runs: 'process' when ``workers`` ≥ 2 and at least two tasks have
    :data:`AUTO_MIN_WORK` vertex-frames or more, else 'serial'."""
    big = sum(_work(mesh, t) >= AUTO_MIN_WORK for t in tasks)
    return "process" if workers >= 2 and big >= 2 else "serial"


def solve_segments(mesh, tasks, *, mode="auto", workers=None, progress=None,
                   should_cancel=None, python=None):
    """Solve independent segments; results in task order.

    Parameters
    ----------
    mesh : TriMesh
    tasks : list of dict   keyword arguments of :func:`.segments.solve_segment`: ``kf_a``,
        ``kf_b`` (core.cwf.Keyframe) and optionally region, ratios, method, guide_frames,
        solver, solver_options, resolution
    mode : 'auto' | 'serial' | 'thread' | 'process'   ('auto': :func:`auto_mode`, processes
        when at least two segments are big enough to repay a worker's start-up)
    workers : int or None   concurrent workers, at most one per task (None:
        :func:`default_workers`; 1: serial)
    progress(fraction, message) : called as segments advance and complete (overall fraction)
    should_cancel() -> bool : polled; True raises :class:`core.errors.Cancelled`
    python : path or None   the workers' interpreter (None: :func:`.processes.find_python`);
        when no worker can start, the tasks are solved serially and a warning is logged

    Returns
    -------
    list of SegmentSolution (``stats['parallel']``: the mode that ran, 'auto' resolved;
    ``stats['workers']``: how many solved concurrently; ``stats['parallel_note']``: why
    processes fell back to serial)
    """
    if mode not in MODES:
        raise CWFError(f"mode: expected one of {', '.join(MODES)}, got {mode!r}")
    n = len(tasks)
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise CWFError(f"workers: expected an integer >= 1, got {workers}")
    workers = min(workers, max(n, 1))
    if mode == "auto":
        mode = auto_mode(mesh, tasks, workers)
    if n == 0:
        return []
    tracker = _Tracker(n, progress)
    out = note = None
    if mode == "serial" or workers == 1:
        mode = "serial"
    elif mode == "thread":
        out = _threads(mesh, tasks, workers, tracker, should_cancel)
    else:
        out = _processes(mesh, tasks, workers, tracker, should_cancel, python)
        if isinstance(out, str):
            mode, note, out = "serial", out, None
    if out is None:
        workers, out = 1, []
        for i, t in enumerate(tasks):
            out.append(solve_segment(mesh, progress=tracker.part(i),
                                     should_cancel=should_cancel, **t))
            tracker.done(i)
    for r in out:                           # how it was solved (stats only, not in the key)
        r.stats["parallel"], r.stats["workers"] = mode, workers
        if note is not None:
            r.stats["parallel_note"] = note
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


def _processes(mesh, tasks, workers, tracker, should_cancel, python):
    """Worker processes (:mod:`.processes`), or None when none can start."""
    exe = python or find_python()
    if exe is None:
        note = ("no Python interpreter found for worker processes (set CWF_PYTHON to one); "
                "solving the segments one after the other")
    else:
        try:
            return run_in_processes(mesh, tasks, workers, tracker, should_cancel, exe)
        except WorkersUnavailable as err:
            note = f"{err}; solving the segments one after the other"
    log.warning("cwf: %s", note)
    return note
