"""A guard for code that steps the scene's frame: while it runs, the timeline scrub
(:mod:`cwf_addon.viewport.scrub`) does not redraw the preview (the bake samples a deforming
base frame by frame)."""
from __future__ import annotations

import contextlib

_state = {"suspended": 0}


@contextlib.contextmanager
def suspended():
    """No scrub updates inside the block (nestable)."""
    _state["suspended"] += 1
    try:
        yield
    finally:
        _state["suspended"] -= 1


def is_suspended():
    return _state["suspended"] > 0
