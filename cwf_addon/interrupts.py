"""Ctrl-C held back while Blender saves: the interrupt is raised after the save returns.

Blender runs the ``save_pre`` / ``save_post`` handlers (ours and other add-ons') inside
``save_as_mainfile`` and prints, then swallows, any exception they raise: a Ctrl-C landing
in a handler would print a ``KeyboardInterrupt`` traceback and the command would go on as if
nothing happened. :func:`deferred` records SIGINT instead and raises ``KeyboardInterrupt``
once the block's save is over (the caller then discards the temporary file).

The bpy 4.5 module hangs in its C teardown, after Python has finished, once a SIGINT came
during a save (bpy 5.x exits): ``python -m cwf_addon`` then ends through :func:`exit_now`.
"""
from __future__ import annotations

import atexit
import contextlib
import os
import signal
import sys
import threading

HELD = []
"""One entry per SIGINT that :func:`deferred` held back in this process."""


@contextlib.contextmanager
def deferred():
    """Inside the block, SIGINT is recorded, not raised; KeyboardInterrupt after the block
    if one came. Outside the main thread (signals cannot be handled there) a no-op."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got = []
    try:
        old = signal.signal(signal.SIGINT, lambda *_: got.append(True))
    except (ValueError, OSError):
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
    if got:
        HELD.extend(got)
        raise KeyboardInterrupt


def exit_now(code):
    """End the process with ``code`` after Python's exit functions, skipping the native
    teardown (see the module docstring)."""
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    os._exit(int(code))
