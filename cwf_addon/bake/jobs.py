"""Background jobs: a plain synchronous job function run in a worker thread.

A job is ``fn(progress, should_cancel) -> result`` (DESIGN.md "Data flow"): it calls
``progress(fraction, message)`` now and then and raises ``core.errors.Cancelled`` when
``should_cancel()`` returns True. It must not touch ``bpy.data``; the main thread applies the
result after the job succeeded, so a cancel or an error leaves the scene as it was.

* :class:`JobRunner` runs a job in a thread; the modal operator polls it from a timer.
* :func:`run_sync` runs a job in the calling thread and prints progress (headless / CLI).
"""
from __future__ import annotations

import sys
import threading
import time

from ... import core

RUNNING, DONE, ERROR, CANCELLED = "RUNNING", "DONE", "ERROR", "CANCELLED"


class JobRunner:
    """Run ``fn(progress, should_cancel)`` in a daemon thread.

    Attributes (read from the main thread)
    --------------------------------------
    state : RUNNING | DONE | ERROR | CANCELLED
    fraction : float in [0, 1], message : str   the last progress report
    result : the job's return value (state DONE)
    error : the exception (state ERROR), a CWFError for expected failures
    """

    def __init__(self, fn):
        self._fn = fn
        self._cancel = threading.Event()
        self._thread = threading.Thread(target=self._main, name="cwf-job", daemon=True)
        self.state = RUNNING
        self.fraction, self.message = 0.0, ""
        self.result = self.error = None

    def _progress(self, fraction, message=""):
        self.fraction = float(min(max(fraction, 0.0), 1.0))
        self.message = str(message)

    def _should_cancel(self):
        return self._cancel.is_set()

    def _main(self):
        try:
            self.result = self._fn(self._progress, self._should_cancel)
            self.state = CANCELLED if self._cancel.is_set() else DONE
        except core.Cancelled:
            self.state = CANCELLED
        except BaseException as err:  # noqa: BLE001 - reported on the main thread
            self.error = err
            self.state = ERROR

    def start(self):
        self._thread.start()
        return self

    def cancel(self):
        self._cancel.set()

    @property
    def done(self):
        return not self._thread.is_alive() and self.state != RUNNING

    def wait(self, timeout=None):
        self._thread.join(timeout)
        return self.state


def print_progress(stream=None, min_interval=0.5):
    """A ``progress(fraction, message)`` that prints ``[ 42%] message`` lines, rate-limited."""
    stream = sys.stdout if stream is None else stream
    last = {"t": -1e9, "msg": None}

    def progress(fraction, message=""):
        now = time.monotonic()
        if fraction >= 1.0 or message != last["msg"] or now - last["t"] >= min_interval:
            print(f"[{100 * fraction:3.0f}%] {message}", file=stream, flush=True)
            last["t"], last["msg"] = now, message
    return progress


def run_sync(fn, progress=None, should_cancel=None):
    """Run a job in this thread (headless): ``fn(progress, should_cancel)``."""
    progress = print_progress() if progress is None else progress
    should_cancel = (lambda: False) if should_cancel is None else should_cancel
    return fn(progress, should_cancel)
