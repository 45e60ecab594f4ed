"""The authoring API's error catalogue (cwf_addon.api): each message, and nothing changed
on error."""
import bpy
import pytest

from tests.addon.helpers import designed, grid_object, keys, markers, painted_group


def _state(ob):
    s = ob.cwf
    return (keys(ob), len(s.sources), len(s.regions), [g.name for g in ob.vertex_groups],
            markers())


CASES = [
    (lambda a, ob: a.add_source(ob, (0.5, 0.5, 0), (1, 0, 0), wavelength=-1.0),
     r"wavelength: expected a length > 0 \(scene units\), got -1.0"),
    (lambda a, ob: a.add_source(ob, (0.5, 0.5, 0), (1, 0, 0), wavelength=0.0),
     r"wavelength: expected a length > 0 \(scene units\), got 0.0"),
    (lambda a, ob: a.add_source(ob, (0.5, 0.5, 0), (1, 0, 0), radius=0.0),
     r"radius: expected a length > 0 \(scene units\), got 0.0"),
    (lambda a, ob: a.add_source(ob, (0.5, 0.5, 0), (1, 0, 0), amplitude=-0.1),
     r"amplitude: expected a length > 0 \(scene units\), got -0.1"),
    (lambda a, ob: a.add_source(ob, (0.5, 0.5, 0), (1, 0, 0), amplitude=0.0),
     r"amplitude: expected a length > 0 \(scene units\), got 0.0"),
    (lambda a, ob: a.set_source(ob, 0, radius=-2.0),
     r"radius: expected a length > 0 \(scene units\), got -2.0"),
    (lambda a, ob: a.set_source(ob, 3, wavelength=0.1),
     "index: source 3 out of range for 1 sources"),
    (lambda a, ob: a.remove_source(ob, 5), "index: source 5 out of range"),
    (lambda a, ob: a.add_keyframe(ob, 9, kind='IMPORTED'),
     "kind: expected 'DESIGNED' or 'EDIT' without arrays, got 'IMPORTED'"),
    (lambda a, ob: a.add_keyframe(ob, 9, kind='EDIT'),
     "an edit keyframe needs at least one region"),
    (lambda a, ob: a.duplicate_keyframe(ob, 4), "index: keyframe 4 out of range"),
    (lambda a, ob: a.duplicate_keyframe(ob, 0, 1),
     "already has a keyframe at frame 1"),
    (lambda a, ob: a.move_keyframe(ob, 7, 3), "keyframe 7 out of range"),
    (lambda a, ob: a.create_region_group(ob, "X", faces=[0, 999]),
     "faces: polygon 999 out of range for 128 polygons"),
    (lambda a, ob: a.add_region(ob, "R", operation='SPIN'),
     "operation: expected 'ROTATE', 'ENLARGE' or 'NONE', got 'SPIN'"),
    (lambda a, ob: a.add_region(ob, "R"),
     r"region 'R': empty region: no vertex has a weight >= 0.5 \(the largest is 0\); paint "
     "the region or lower its threshold"),
]


@pytest.mark.parametrize("call, match", CASES)
def test_error_catalogue(ext, call, match):
    ob = grid_object(ext)
    designed(ext, ob, frame=1)
    ob.vertex_groups.new(name="R")
    before = _state(ob)
    with pytest.raises(ext.core.errors.CWFError, match=match):
        call(ext.cwf_addon.api, ob)
    assert _state(ob) == before


def test_region_errors_name_the_region(ext):
    ob = grid_object(ext)
    designed(ext, ob, frame=1)
    auth = ext.cwf_addon.authoring.regions
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    ob.vertex_groups.new(name="Empty")                 # nothing painted: refused when made
    before = _state(ob)
    with pytest.raises(ext.core.errors.CWFError, match="region 'Empty': empty region"):
        auth.add_region(ob, "Empty")
    assert _state(ob) == before
    painted_group(ob, "Painted")
    auth.add_region(ob, "Painted")
    ob.cwf.regions[0].vertex_group = ""
    with pytest.raises(ext.core.errors.CWFError, match="no vertex group chosen"):
        auth.region_of(ob, ob.cwf.regions[0], mesh)
    before = _state(ob)
    with pytest.raises(RuntimeError, match="no vertex group chosen"):
        with bpy.context.temp_override(object=ob, active_object=ob):
            bpy.ops.cwf.keyframe_add(frame=5, kind='EDIT')
    assert _state(ob) == before
