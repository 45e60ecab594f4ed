"""The one exception family of the core (DESIGN.md "Conventions")."""
import numpy as np


class CWFError(ValueError):
    """Bad mesh, bad input or solver failure; the message says what and where."""


class MeshError(CWFError):
    """The triangle mesh is not a valid, consistently oriented 2-manifold.

    Attributes
    ----------
    kind : str or None   which elements ``indices`` names: "vertex", "edge" (vertex pairs),
                         "polygon" (the artist's polygons, given a triangle → polygon map) or
                         "face" (triangles); None when no element is to blame
    indices : tuple      the problem elements (ints; (a, b) pairs for edges), so that the
                         add-on can select them (Select Problem Elements)
    """

    def __init__(self, message, kind=None, indices=()):
        super().__init__(message)
        self.kind = kind
        self.indices = tuple(tuple(int(x) for x in i) if np.ndim(i) else int(i)
                             for i in np.asarray(indices).reshape(
                                 (-1, 2) if kind == "edge" else (-1,)))


class TopologyMismatchError(CWFError):
    """Arrays or keyframes belong to a mesh with a different topology."""


class SolverError(CWFError):
    """A numerical solve failed (singular system, no descent, no eigenpair)."""


class Cancelled(Exception):
    """Raised inside a job when its ``should_cancel()`` callback returned True."""
