"""Python API of the add-on: everything the operators and the CLI do, callable from scripts.

All functions take Blender objects and numpy arrays / ``core.cwf.CWF`` values; lengths are
in scene units and angles in radians (as Blender's own API; only the UI shows degrees).
Functions that compute read everything first and write only after success (STYLE.md 2.8);
every change of the keyframe list also syncs the keyframes' timeline markers.

Keyframes
    add_keyframe, get_keyframes, get_keyframe, set_keyframe_arrays, remove_keyframe,
    duplicate_keyframe, move_keyframe, jump_to_keyframe, find_keyframe, sync_keyframes,
    collect_wrinkle_keyframes, follow_sources
Keyframes from the deformation
    keyframes_from_deformation, regenerate_deformation_keyframes
Sources
    add_source, set_source, remove_source
Strokes (drawn crest / flow lines of Designed keyframes)
    add_stroke, add_strokes_from_object, add_strokes_from_annotations, remove_stroke,
    refresh_strokes
Regions
    create_region_group, add_region, remove_region, region_parameters
Preview
    show_preview, update_preview, refresh_preview, is_preview, preview_seconds
Objects and data sets
    make_cwf, cwf_from_full_z, object_from_arrays, import_reference, reference_interp_options
Bake
    bake_object (headless), plus :mod:`cwf_addon.bake.bake` for the job pieces; estimate_bake
    (memory and time before the work), clear_bake, is_our_result
Edit keyframes
    record_edit_values, keyframe_edit_values
Layers (every function above acts on the active layer, ``obj.cwf.active_layer``, unless
given ``layer=obj.cwf.layers[i]``)
    ensure_layer, add_layer, remove_layer, move_layer, set_layer_mute, set_layer_solo,
    set_active_layer, find_layer, baked_layers;
    bake_object(obj, layers=[names]) bakes only those layers (default: all unmuted ones)
For the operators (``operators/`` import nothing else of the add-on)
    CWFError; the property declarations they share with the property groups; the pieces of
    the modal jobs (bake, keyframes from the deformation, preview solve); the source tool's
    ray and drag; the mesh clean-up; the profile curve
"""
from __future__ import annotations

import numpy as np

from .. import core
from .mesh import bridge
from .authoring import keyframes
from .authoring.keyframes import add_keyframe  # noqa: F401  (the one add_keyframe)
from .data import storage
from .data.storage import make_cwf  # noqa: F401  (re-export)
from .authoring.sources import add_source, remove_source, set_source  # noqa: F401  (re-exports)
from .authoring.strokes import (add_stroke, add_strokes_from_annotations,  # noqa: F401
                                add_strokes_from_object, remove_stroke)
from .authoring.strokes import refresh as refresh_strokes  # noqa: F401
from .bake.bake import bake_object  # noqa: F401
from .data.layers import add_layer, baked_layers, move_layer  # noqa: F401
from .data.layers import ensure as ensure_layer  # noqa: F401
from .data.layers import find as find_layer  # noqa: F401
from .data.layers import set_mute as set_layer_mute  # noqa: F401
from .data.layers import set_solo as set_layer_solo  # noqa: F401
from .bake.cost import estimate_object as estimate_bake  # noqa: F401
from .authoring.fold_bound import bound_text  # noqa: F401
from .authoring.keyframes import keyframe_edit_values, record_edit_values  # noqa: F401
from .bake.result import clear_bake, is_our_result  # noqa: F401
from .authoring.deformation import keyframes_from_deformation  # noqa: F401
from .authoring.deformation import regenerate as regenerate_deformation_keyframes  # noqa: F401
from .authoring.keyframes import (collect_wrinkle_keyframes, duplicate_keyframe, follow_sources,
                                  jump_to_keyframe, move_keyframe, remove_keyframe)
from .viewport.preview import is_preview, update_preview  # noqa: F401
from .viewport.preview import last_update_seconds as preview_seconds  # noqa: F401
from .viewport.preview import refresh as refresh_preview  # noqa: F401
from .viewport.preview import set_preview as show_preview  # noqa: F401
from .authoring.reference import import_reference, object_from_arrays, reference_interp_options
from .authoring.regions import add_region, create_region_group, region_parameters, remove_region

# For the operators. Errors and properties shared with the property groups:
from ..core import CWFError  # noqa: F401
from .data.item_props import region_property, source_property  # noqa: F401
from .data.stroke_props import stroke_property  # noqa: F401
# modal jobs (a worker thread behind a timer) and their pieces:
from .bake.jobs import DONE as JOB_DONE, ERROR as JOB_ERROR, JobRunner  # noqa: F401
from .bake.jobs import run_sync as run_job  # noqa: F401
from .bake.cost import ADVICE as BAKE_ADVICE  # noqa: F401
from .bake.bake import RESULT_SUFFIX  # noqa: F401
from .bake.bake import compute as bake_compute, gather as bake_gather  # noqa: F401
from .bake.bake import write as bake_write  # noqa: F401
from .authoring.deformation import MAX_FOLD_HEIGHT  # noqa: F401
from .authoring.deformation import apply as deformation_apply  # noqa: F401
from .authoring.deformation import compute as deformation_compute  # noqa: F401
from .authoring.deformation import gather as deformation_gather  # noqa: F401
from .authoring.deformation import resolve_settings as deformation_settings  # noqa: F401
from .authoring.deformation import run as deformation_run  # noqa: F401
from .authoring.deformation import stored_runs as deformation_runs  # noqa: F401
from .viewport.scrub import finish_solve as preview_finish_solve  # noqa: F401
from .viewport.scrub import gather_solve as preview_gather_solve  # noqa: F401
from .viewport.scrub import solve_job as preview_solve_job  # noqa: F401
# the source tool, the mesh clean-up, the profile curve:
from .authoring.sources import ArrowDrag, view_ray  # noqa: F401
from .authoring.sources import pick as pick_source  # noqa: F401
from .mesh.mesh_fix import SELECT_MODES as PROBLEM_SELECT_MODES, clean_mesh  # noqa: F401
from .mesh.mesh_fix import select_problem as select_problem_elements  # noqa: F401
from .data.profile import ensure_curve as ensure_profile_curve  # noqa: F401

find_keyframe = storage.find_keyframe
get_keyframes = storage.get_keyframes
get_keyframe = storage.get_keyframe_arrays
sync_keyframes = keyframes.sort_and_sync


def set_keyframe_arrays(obj, index, cwf, mesh=None):
    """Replace the arrays of keyframe ``index`` of the active layer (an index, as
    :func:`get_keyframe` and :func:`remove_keyframe` take; :func:`find_keyframe` gives the
    index of a frame) by the ``core.cwf.CWF`` ``cwf``. The keyframe item itself is still
    accepted but deprecated (DeprecationWarning)."""
    if not isinstance(index, (int, np.integer)) or isinstance(index, bool):
        if not hasattr(index, "frame"):
            raise core.CWFError(f"set_keyframe_arrays: expected a keyframe index, got "
                                 f"{type(index).__name__}")
        import warnings
        warnings.warn("set_keyframe_arrays(obj, item, cwf): pass the keyframe's index "
                      "(api.find_keyframe(obj, frame) gives it); the item form is "
                      "deprecated", DeprecationWarning, stacklevel=2)
    storage.set_keyframe_arrays(obj, index, cwf, mesh=mesh)


def cwf_from_full_z(obj_or_mesh, omega, zfull):
    """CWF from the reference's full z = a·z̃ on the object's rest mesh (a TriMesh or object)."""
    mesh = obj_or_mesh if isinstance(obj_or_mesh, core.TriMesh) \
        else bridge.mesh_to_trimesh(obj_or_mesh)
    return core.cwf.CWF.from_full_z(mesh, omega, zfull)


def remove_layer(obj, index, scene=None):
    """Remove layer ``index`` with its sources, regions, keyframes, F-curves and timeline
    markers (:func:`cwf_addon.data.layers.remove_layer`); an object keeps one layer."""
    from .authoring import markers
    from .data import layers
    layers.remove_layer(obj, index)
    markers.sync_markers(obj, scene)


def set_active_layer(obj, layer):
    """Make ``layer`` (an index or a name) the active layer of ``obj``; returns its index."""
    from .data import layers
    layers.ensure(obj)
    i = layers.find(obj, layer) if isinstance(layer, str) else int(layer)
    layers.check_layer(obj, i)
    obj.cwf.active_layer = i
    return i
