"""The authoring decisions of cwf_addon.authoring.planners: plain functions, tested without bpy."""
import math
import subprocess
import sys
from pathlib import Path

import pytest

from core.errors import CWFError
from cwf_addon.authoring.planners import (EDIT_PARAMS, KeyState, MarkerState, PlannedKeyframe,
                                marker_name, marker_owner, parse_region_param_path,
                                plan_marker_sync, plan_wrinkle_keyframes, region_edit_args,
                                region_param_path)

ROOT = Path(__file__).resolve().parents[2]


def _m(uid, frame, obj="Cube"):
    return MarkerState(marker_name(obj, uid), frame)


def test_missing_markers_are_created_and_stale_ones_removed():
    keys = [KeyState(1, 10), KeyState(2, 30, synced=30)]
    markers = [_m(2, 30), _m(7, 5), MarkerState("F_01", 1), _m(3, 9, obj="Other")]
    plan = plan_marker_sync("Cube", keys, markers)
    assert plan.create == [("cwf:Cube:1", 10)]
    assert plan.remove == ["cwf:Cube:7"]                 # user markers / other objects kept
    assert plan.key_frames == {} and plan.marker_frames == {}
    assert plan.synced == {1: 10, 2: 30}


def test_moved_marker_moves_its_keyframe():
    plan = plan_marker_sync("Cube", [KeyState(1, 10, synced=10)], [_m(1, 14)])
    assert plan.key_frames == {1: 14} and plan.marker_frames == {}
    assert plan.synced == {1: 14}


def test_changed_keyframe_moves_its_marker():
    plan = plan_marker_sync("Cube", [KeyState(1, 20, synced=10)], [_m(1, 10)])
    assert plan.marker_frames == {"cwf:Cube:1": 20} and plan.key_frames == {}
    # never synced (e.g. after duplicate): the keyframe wins as well
    plan = plan_marker_sync("Cube", [KeyState(1, 20)], [_m(1, 10)])
    assert plan.marker_frames == {"cwf:Cube:1": 20}


def test_marker_dropped_on_another_keyframe_is_put_back():
    keys = [KeyState(1, 10, synced=10), KeyState(2, 20, synced=20)]
    plan = plan_marker_sync("Cube", keys, [_m(1, 20), _m(2, 20)])
    assert plan.key_frames == {} and plan.marker_frames == {"cwf:Cube:1": 10}
    assert plan.synced == {1: 10, 2: 20}


def test_keyframe_frame_typed_onto_another_keyframe_goes_back():
    keys = [KeyState(1, 10, synced=10), KeyState(2, 10, synced=20)]
    plan = plan_marker_sync("Cube", keys, [_m(1, 10), _m(2, 20)])
    assert plan.key_frames == {2: 20} and plan.marker_frames == {}
    assert plan.synced == {1: 10, 2: 20}


def test_duplicate_markers_of_one_keyframe_are_reduced_to_one():
    plan = plan_marker_sync("Cube", [KeyState(1, 10, synced=10)], [_m(1, 10), _m(1, 10)])
    assert plan.remove == ["cwf:Cube:1"] and not plan.create
    assert plan.changes_anything


def test_in_sync_changes_nothing():
    plan = plan_marker_sync("Cube", [KeyState(1, 10, 10)], [_m(1, 10)])
    assert not plan.changes_anything


def test_plan_wrinkle_keyframes_bases_edits_and_parameter_keys():
    got = plan_wrinkle_keyframes([(1, "DESIGNED"), (40, "EDIT"), (60, "IMPORTED")],
                                 [0, 1, 20, 40, 80])
    assert got == [PlannedKeyframe(1, None), PlannedKeyframe(20, 1), PlannedKeyframe(40, 1),
                   PlannedKeyframe(60, None), PlannedKeyframe(80, 60)]
    assert plan_wrinkle_keyframes([], [5, 10]) == []


def test_plan_wrinkle_keyframes_errors():
    with pytest.raises(CWFError, match="keyframe at frame 3: an edit keyframe needs a designed"):
        plan_wrinkle_keyframes([(3, "EDIT"), (5, "DESIGNED")], [])
    with pytest.raises(CWFError, match="two keyframes at frame 5"):
        plan_wrinkle_keyframes([(5, "EDIT"), (5, "DESIGNED")], [])


def test_region_edit_args():
    assert region_edit_args("ROTATE", math.pi / 2, 2.0, 0.5, False) == dict(
        rotate_deg=pytest.approx(90.0), freq_scale=1.0, amp_scale=0.5, coupled=False)
    assert region_edit_args("ENLARGE", 1.0, 2.0, 1.0, True) == dict(
        rotate_deg=0.0, freq_scale=2.0, amp_scale=1.0, coupled=True)
    with pytest.raises(CWFError, match="operation: expected 'ROTATE'"):
        region_edit_args("SPIN", 0, 1, 1, False)


def test_region_param_paths_round_trip():
    for layer in (0, 2):
        for i in (0, 3, 12):
            for p in EDIT_PARAMS:
                path = region_param_path(i, p, layer)
                assert path == f"cwf.layers[{layer}].regions[{i}].{p}"
                assert parse_region_param_path(path, layer) == (i, p)
                assert parse_region_param_path(path, layer + 1) is None   # another layer's
    for path in ("cwf.layers[0].regions[2].threshold", "cwf.layers[0].regions[x].rotate_angle",
                 "location", 'key_blocks["frame_0001"].value',
                 "cwf.layers[0].regions[1]rotate_angle",
                 "cwf.regions[1].rotate_angle"):          # the pre-layer path (migrated on load)
        assert parse_region_param_path(path) is None


def test_marker_owner():
    assert marker_owner(marker_name("Body:L", 7)) == "Body:L"      # ':' in an object name
    assert marker_owner("F_01") is None


def test_planners_import_without_bpy():
    """With bpy made unimportable, the planners (and the F-curve reader) still import."""
    code = ("import sys; sys.modules['bpy'] = None; "
            "import cwf_addon.authoring.planners, cwf_addon.bake.fcurves; "
            "print(cwf_addon.authoring.planners.plan_wrinkle_keyframes([(1, 'DESIGNED')], [4]))")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == ("[PlannedKeyframe(frame=1, base=None), "
                                "PlannedKeyframe(frame=4, base=1)]")
