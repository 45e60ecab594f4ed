"""Complex Wrinkle Fields core: pure numpy/scipy mathematics (never imports bpy)."""
from .errors import CWFError, MeshError, SolverError, TopologyMismatchError, Cancelled
from .mesh import TriMesh, validate_mesh

__all__ = ["CWFError", "MeshError", "SolverError", "TopologyMismatchError", "Cancelled",
           "TriMesh", "validate_mesh"]
