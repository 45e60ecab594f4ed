"""A segment-solving worker process: the child's own entry point (never the user's script).

Started by :mod:`.processes` as ``<python> -c BOOT <folders as JSON>``, where BOOT puts
the first folder (the one holding ``core``) first on ``sys.path``, the parent's other
folders (e.g. Blender's extension wheels) after the child's own, and calls :func:`main`.
The child imports only this ``core`` package, numpy and scipy: a parent running inside
Blender, or a top-level script without ``if __name__ == "__main__"``, is never re-imported.

Protocol (:func:`.wire.send` / :func:`.wire.recv`: an 8-byte little-endian length,
then a pickle of plain values and numpy arrays): the child sends ``("ready", pid, None)``
once its imports succeed, then answers each ``(i, payload)`` received with any number of
``("progress", i, (fraction, message))`` and one ``("done", i, (frames, z, stats))`` or
``("error", i, (class name, message))``; ``None`` ends it. The protocol uses a duplicate of
the original stdout; file descriptor 1 is pointed at stderr, so a stray print (Python's or
a C library's) cannot corrupt a message.
"""
from __future__ import annotations

import os
import sys

BOOT = ("import json, sys\n"
        "p = json.loads(sys.argv[1])\n"
        "sys.path[:] = p[:1] + [x for x in sys.path if x] + [x for x in p[1:] if x not in "
        "sys.path]\n"
        "from core.interpolation.worker import main\n"
        "main()\n")


def main():
    """Serve payloads from stdin until ``None`` or end of input."""
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    inp = sys.stdin.buffer
    from .wire import recv, run_payload, send
    send(out, ("ready", os.getpid(), None))
    while True:
        msg = recv(inp)
        if msg is None:
            return
        i, payload = msg
        try:
            r = run_payload(payload, lambda f, m="": send(out, ("progress", i, (f, m))))
            send(out, ("done", i, (r.frames, r.z, r.stats)))
        except Exception as err:        # re-raised in the parent as the same CWFError class
            send(out, ("error", i, (type(err).__name__, str(err))))
