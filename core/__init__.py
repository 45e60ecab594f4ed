"""Complex Wrinkle Fields core: pure numpy/scipy mathematics (never imports bpy).

The entry points, as a flat list (as gpytoolbox does); submodules stay importable
(``core.io``, ``core.subdivision``, …) for the rest. ``core.io`` re-exports the file
formats' modules (``obj_file``, ``value_files``, ``sequence_file``, ``io_reference``).
"""
from .errors import CWFError, MeshError, SolverError, TopologyMismatchError, Cancelled
from .mesh import TriMesh, validate_mesh
from .cwf import CWF, validate_cwf
from .io import (atomic_write, read_obj, write_obj, read_omega, write_omega, read_amp,
                 write_amp, read_zvals, write_zvals, write_values_csv, write_keyframe_folder,
                 write_interpolation_folder, read_data_json, ReferenceData, load_reference,
                 save_sequence, load_sequence)
from .budget import BudgetError, default_max_memory, check_budget
from .subdivision import Upsampler, UpsampleResult, upsample
from .stripes import StripeSolver   # not the function stripes: core.stripes stays the module
from .design import Source, Designer, design_keyframe, design_from_field
from .design_spec import load_design_spec, spec_to_sources
from .edit import RegionEdit, edit_keyframe
from .edit_reference import edit_from_reference
from .regions import Region, RegionLabels, region_from_seed, labels_from_reference
from .interpolation import (interpolate_keyframes, interpolate_reference, solve_segment,
                            segment_key, SegmentCache)

__all__ = [
    "CWFError", "MeshError", "SolverError", "TopologyMismatchError", "Cancelled",
    "BudgetError", "TriMesh", "validate_mesh", "CWF", "validate_cwf",
    "atomic_write", "read_obj", "write_obj", "read_omega", "write_omega", "read_amp",
    "write_amp", "read_zvals", "write_zvals", "write_values_csv", "write_keyframe_folder",
    "write_interpolation_folder", "read_data_json", "ReferenceData", "load_reference",
    "save_sequence", "load_sequence", "default_max_memory", "check_budget",
    "Upsampler", "UpsampleResult", "upsample", "StripeSolver",
    "Source", "Designer", "design_keyframe", "design_from_field", "load_design_spec",
    "spec_to_sources", "RegionEdit", "edit_keyframe", "edit_from_reference",
    "Region", "RegionLabels", "region_from_seed", "labels_from_reference",
    "interpolate_keyframes", "interpolate_reference", "solve_segment", "segment_key",
    "SegmentCache",
]
