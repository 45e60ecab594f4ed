"""The one exception family of the core (DESIGN.md "Conventions")."""


class CWFError(ValueError):
    """Bad mesh, bad input or solver failure; the message says what and where."""


class MeshError(CWFError):
    """The triangle mesh is not a valid, consistently oriented 2-manifold."""


class TopologyMismatchError(CWFError):
    """Arrays or keyframes belong to a mesh with a different topology."""


class SolverError(CWFError):
    """A numerical solve failed (singular system, no descent, no eigenpair)."""


class Cancelled(Exception):
    """Raised inside a job when its ``should_cancel()`` callback returned True."""
