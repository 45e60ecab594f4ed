"""Worker processes for segment solves, started from this package's own entry point.

:func:`run_in_processes` starts ``workers`` plain Python interpreters running
:mod:`.worker` (``subprocess``, never ``multiprocessing``: a spawned multiprocessing child
re-imports the parent's ``__main__``, which crashes a top-level bpy script), hands them the
segment payloads one at a time over pipes and returns the results in task order. The
results are bit-identical to a serial solve: the same deterministic computation on the same
arrays (each worker's BLAS/OpenMP pools limited to one thread, so k workers use k cores).

The interpreter (:func:`find_python`): ``CWF_PYTHON`` if set, ``sys.executable`` when it is
a Python (a venv, the PyPI ``bpy`` module, Blender's ``sys.executable`` since 2.91), else
the ``python3.X`` of the running version under ``sys.prefix`` (Blender's bundled
``<version>/python/bin``). None found, or a worker that cannot start:
:class:`WorkersUnavailable`, and the caller solves serially.
"""
from __future__ import annotations

import json
import os
import pickle
import queue
import subprocess
import sys
import threading
import time
from collections import deque
from pathlib import Path

from .. import errors
from ..errors import Cancelled, CWFError
from .segments import SegmentSolution
from .wire import payload, recv, send
from .worker import BOOT

__all__ = ["run_in_processes", "find_python", "WorkersUnavailable", "live_workers"]

BLAS_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
             "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")
ROOT = str(Path(__file__).resolve().parents[2])      # the folder holding this ``core``
START_TIMEOUT = 120.0
"""Seconds a worker may take to import numpy/scipy and report ready."""
_LIVE: set = set()


class WorkersUnavailable(CWFError):
    """No worker process could be started (no interpreter, or it failed to import)."""


def live_workers():
    """Worker processes of this module still running (for tests and diagnostics)."""
    return [p for p in list(_LIVE) if p.poll() is None]


def _is_python(path):
    name = os.path.basename(str(path)).lower()
    return name.startswith(("python", "pypy")) and os.path.isfile(path)


def find_python():
    """A plain Python interpreter of the running version, or None (``CWF_PYTHON`` if set;
    a Python ``sys.executable``; else ``python3.X`` in ``sys.prefix`` / ``sys.exec_prefix``
    / ``sys.base_prefix`` or their ``bin``: inside Blender ``sys.prefix`` is the bundled
    ``<version>/python``)."""
    env = os.environ.get("CWF_PYTHON")
    if env:
        return env if os.path.isfile(env) else None
    if sys.executable and _is_python(sys.executable):
        return sys.executable
    v = sys.version_info
    names = [f"python{v.major}.{v.minor}", f"python{v.major}", "python"]
    if os.name == "nt":
        names = [f"python{v.major}{v.minor}.exe", "python.exe"]
    for base in (sys.prefix, sys.exec_prefix, sys.base_prefix):
        for sub in ("bin", ""):
            for n in names:
                p = os.path.join(str(base), sub, n)
                if os.path.isfile(p) and os.access(p, os.X_OK):
                    return p
    return None


class _Worker:
    """One child process, a thread reading its messages into ``inbox`` and one keeping the
    tail of its stderr."""

    def __init__(self, python, index, inbox):
        env = dict(os.environ, **{k: "1" for k in BLAS_VARS})
        env.pop("PYTHONSTARTUP", None)
        paths = [ROOT] + [p for p in sys.path if p and os.path.isdir(p) and p != ROOT]
        flags = getattr(subprocess, "CREATE_NO_WINDOW", 0) if os.name == "nt" else 0
        self.index = index
        self.err = deque(maxlen=40)
        self.proc = subprocess.Popen([python, "-c", BOOT, json.dumps(paths)],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, env=env, creationflags=flags)
        _LIVE.add(self.proc)
        threading.Thread(target=self._read, args=(inbox,), daemon=True).start()
        self._drainer = threading.Thread(target=self._drain, daemon=True)
        self._drainer.start()

    def _read(self, inbox):
        try:
            while True:
                inbox.put((self, recv(self.proc.stdout)))
        except (EOFError, OSError, pickle.UnpicklingError, ValueError):
            inbox.put((self, None))

    def _drain(self):
        for line in self.proc.stderr:
            self.err.append(line.decode("utf-8", "replace").rstrip())

    def send(self, obj):
        try:
            send(self.proc.stdin, obj)
        except OSError:                 # the child is gone: its stderr says why
            self.proc.wait(timeout=10)
            raise errors.SolverError(f"the worker process ended unexpectedly (exit code "
                                     f"{self.proc.returncode}): {self.stderr_tail()}") from None

    def stderr_tail(self):
        if self.proc.poll() is not None:
            self._drainer.join(timeout=2)
        tail = [line for line in self.err if line][-6:]
        return ("; ".join(tail))[-600:]

    def stop(self, kill):
        try:
            if kill:
                self.proc.kill()
            else:
                self.send(None)
                self.proc.stdin.close()
            self.proc.wait(timeout=10)
        except (OSError, ValueError, subprocess.TimeoutExpired):
            self.proc.kill()
            self.proc.wait()
        _LIVE.discard(self.proc)


def _start(workers, python, should_cancel):
    inbox = queue.Queue()
    pool = []
    try:
        for i in range(workers):
            try:
                pool.append(_Worker(python, i, inbox))
            except OSError as err:
                raise WorkersUnavailable(f"cannot start the worker interpreter {python}: "
                                         f"{err.strerror or err}") from None
        ready, deadline = 0, time.monotonic() + START_TIMEOUT
        while ready < len(pool):
            if should_cancel is not None and should_cancel():
                raise Cancelled("interpolation cancelled")
            try:
                w, msg = inbox.get(timeout=0.05)
            except queue.Empty:
                if time.monotonic() > deadline:
                    raise WorkersUnavailable("worker processes did not start within "
                                             f"{START_TIMEOUT:.0f} s") from None
                continue
            if msg is None or msg[0] != "ready":
                w.proc.wait(timeout=10)
                raise WorkersUnavailable(f"a worker process ({python}) could not start: "
                                         f"{w.stderr_tail() or 'no message'}")
            ready += 1
    except BaseException:
        for w in pool:
            w.stop(kill=True)
        raise
    return pool, inbox


def run_in_processes(mesh, tasks, workers, tracker, should_cancel, python):
    """Solve ``tasks`` on ``workers`` child processes; list of SegmentSolution in task order.

    ``tracker``: ``update(i, fraction, message)`` and ``done(i)`` (progress). Raises
    :class:`WorkersUnavailable` when the workers cannot start (nothing solved yet), the
    segment's CWFError class when a solve fails, :class:`core.errors.Cancelled` on cancel;
    every worker is ended before it returns or raises."""
    pool, inbox = _start(workers, python, should_cancel)
    results = [None] * len(tasks)
    pending = list(range(len(tasks)))[::-1]
    busy = {}
    kill = True
    try:
        for w in pool:
            if pending:
                busy[w] = pending.pop()
                w.send((busy[w], payload(mesh, tasks[busy[w]])))
        while busy:
            if should_cancel is not None and should_cancel():
                raise Cancelled("interpolation cancelled")
            try:
                w, msg = inbox.get(timeout=0.05)
            except queue.Empty:
                continue
            if msg is None:
                if w not in busy:
                    continue
                w.proc.wait(timeout=10)
                raise errors.SolverError(
                    f"segment {busy[w] + 1}: the worker process ended unexpectedly (exit "
                    f"code {w.proc.returncode}){': ' + w.stderr_tail() if w.err else ''}")
            kind, i, body = msg
            if kind == "progress":
                tracker.update(i, body[0], body[1])
                continue
            if kind == "error":
                cls = getattr(errors, body[0], None)
                if not (isinstance(cls, type) and issubclass(cls, CWFError)):
                    raise errors.SolverError(f"segment {i + 1}: {body[0]}: {body[1]}")
                raise cls(body[1])
            results[i] = SegmentSolution(*body)
            tracker.done(i)
            del busy[w]
            if pending:
                busy[w] = pending.pop()
                w.send((busy[w], payload(mesh, tasks[busy[w]])))
        kill = False
    finally:
        for w in pool:
            w.stop(kill=kill)
    return results
