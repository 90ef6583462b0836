"""imos_blender/operators.py: imos.synthesize, imos.import_motion, imos.export_gltf.

In background mode an operator that reports {'ERROR'} makes the bpy.ops call raise
RuntimeError("Error: <message>"): the tests assert on that message (one clear line, no
traceback) and that nothing was half-created.
"""
import os

import bpy
import numpy as np
import pytest

import helpers
from imos_blender import bake, operators


def _save_motion(imos, path, **kw):
    m = helpers.random_motion(imos, **kw)
    np.savez(path, poses=m.poses, transl=m.transl, betas=m.betas, fps=np.float32(m.fps),
             intent=np.str_(m.intent), object_name=np.str_(m.object_name),
             object_rotation=m.object_rotation, object_translation=m.object_translation,
             contact=m.contact, seed=np.int64(m.seed))
    return m


def _rigs():
    return [o for o in bpy.data.objects if o.type == "ARMATURE" and o.get("imos_rig")]


def _assert_clean_error(excinfo, *fragments):
    msg = str(excinfo.value)
    assert "Traceback" not in msg and len(msg.strip().splitlines()) == 1, msg
    for frag in fragments:
        assert frag in msg, msg


# --- import_motion -----------------------------------------------------------------------------

def test_import_motion_builds_rig_and_bakes(imos, fixture_body_path, tmp_path):
    path = str(tmp_path / "m.npz")
    m = _save_motion(imos, path, frames=8, seed=12, betas=np.full(10, 0.2),
                     intent="pass", object_name="camera")
    res = bpy.ops.imos.import_motion(filepath=path, body_path=fixture_body_path)
    assert res == {"FINISHED"}
    rigs = _rigs()
    assert len(rigs) == 1
    arm = rigs[0]
    act = arm.animation_data.action
    assert act.name == "pass_camera_s12" and act["intent"] == "pass" and act["seed"] == 12
    np.testing.assert_allclose(list(arm["imos_betas"]), m.betas, atol=1e-6)
    assert bpy.context.scene.frame_end == 7
    prop = bpy.data.objects[arm["imos_prop"]]
    assert prop.get("imos_object") == "camera"
    assert prop.animation_data.action.name == act.name + "_object"
    # The same file again reuses the active rig (same body, same betas) and adds an action.
    res = bpy.ops.imos.import_motion(filepath=path, body_path=fixture_body_path)
    assert res == {"FINISHED"} and len(_rigs()) == 1
    act2 = arm.animation_data.action
    assert act2 != act and act2.name == "pass_camera_s12.001"
    k1, k2 = bake.action_keys(act), bake.action_keys(act2)
    for k in k1:
        np.testing.assert_array_equal(k1[k], k2[k])


def test_import_motion_uses_scene_settings_when_unset(imos, fixture_body_path, tmp_path):
    path = str(tmp_path / "m.npz")
    _save_motion(imos, path, frames=3)
    s = bpy.context.scene.imos
    s.body_path = fixture_body_path
    s.frame_start = 5
    s.use_object = False
    assert bpy.ops.imos.import_motion(filepath=path) == {"FINISHED"}
    assert bpy.context.scene.frame_start == 5
    assert not [o for o in bpy.data.objects if o.get("imos_object")]


def test_import_motion_bad_body_path_is_a_clean_error(imos, tmp_path):
    path = str(tmp_path / "m.npz")
    _save_motion(imos, path, frames=3)
    bad = str(tmp_path / "no_such_body.npz")
    with pytest.raises(RuntimeError) as ei:
        bpy.ops.imos.import_motion(filepath=path, body_path=bad)
    _assert_clean_error(ei, "no_such_body.npz", "not found")
    assert _rigs() == [] and len(bpy.data.actions) == 0


def test_import_motion_corrupt_body_file_is_a_clean_error(imos, tmp_path):
    path = str(tmp_path / "m.npz")
    _save_motion(imos, path, frames=3)
    bad = tmp_path / "broken_body.npz"
    np.savez(bad, v_template=np.zeros((4, 3)))          # most SMPL-X keys missing
    with pytest.raises(RuntimeError) as ei:
        bpy.ops.imos.import_motion(filepath=path, body_path=str(bad))
    _assert_clean_error(ei, "broken_body.npz")
    assert _rigs() == []


def test_import_motion_missing_or_bad_motion_file(imos, fixture_body_path, tmp_path):
    with pytest.raises(RuntimeError) as ei:
        bpy.ops.imos.import_motion(filepath=str(tmp_path / "nothing.npz"),
                                   body_path=fixture_body_path)
    _assert_clean_error(ei, "nothing.npz")
    bad = tmp_path / "bad_motion.npz"
    np.savez(bad, transl=np.zeros((3, 3), np.float32), fps=np.float32(30))   # no poses
    with pytest.raises(RuntimeError) as ei:
        bpy.ops.imos.import_motion(filepath=str(bad), body_path=fixture_body_path)
    _assert_clean_error(ei, "poses")
    assert len(bpy.data.actions) == 0


# --- synthesize --------------------------------------------------------------------------------

def test_synthesize_bakes_deterministically(imos, fixture_body_path):
    s = bpy.context.scene.imos
    s.body_path = fixture_body_path
    res = bpy.ops.imos.synthesize(intent="drink", object="cup", seed=3, fps=30.0, seconds=1.0)
    assert res == {"FINISHED"}
    arm = _rigs()[0]
    act = arm.animation_data.action
    assert act.name == "drink_cup_s3" and act["seed"] == 3
    # Deterministic: the same properties give the same keys.
    assert bpy.ops.imos.synthesize(intent="drink", object="cup", seed=3, fps=30.0,
                                   seconds=1.0) == {"FINISHED"}
    act2 = arm.animation_data.action
    k1, k2 = bake.action_keys(act), bake.action_keys(act2)
    for k in k1:
        np.testing.assert_array_equal(k1[k], k2[k])


def test_synthesize_bad_body_path_is_a_clean_error(imos, tmp_path):
    with pytest.raises(RuntimeError) as ei:
        bpy.ops.imos.synthesize(body_path=str(tmp_path / "missing.npz"))
    msg = str(ei.value)
    assert "Traceback" not in msg
    assert "missing.npz" in msg


# --- export_gltf -------------------------------------------------------------------------------

def test_export_operator_without_rig_is_a_clean_error(tmp_path):
    with pytest.raises(RuntimeError) as ei:
        bpy.ops.imos.export_gltf(filepath=str(tmp_path / "x.glb"))
    _assert_clean_error(ei, "no IMoS rig")
    assert not os.path.exists(tmp_path / "x.glb")


def test_export_operator_writes_a_valid_glb(imos, fixture_body_path, tmp_path):
    path = str(tmp_path / "m.npz")
    _save_motion(imos, path, frames=4)
    assert bpy.ops.imos.import_motion(filepath=path, body_path=fixture_body_path) == \
        {"FINISHED"}
    out = str(tmp_path / "out.glb")
    assert bpy.ops.imos.export_gltf(filepath=out) == {"FINISHED"}
    rc, text, report = helpers.run_validator(out)
    assert rc == 0, text
    doc, _ = helpers.read_glb(out)
    assert len(doc["animations"]) == 1 and "cup" in {n.get("name") for n in doc["nodes"]}
    with pytest.raises(RuntimeError) as ei:
        bpy.ops.imos.export_gltf(filepath=str(tmp_path / "out.obj"))
    _assert_clean_error(ei, ".glb or .gltf")


# --- the core missing / preferences ------------------------------------------------------------

def test_missing_core_is_a_clean_error(tmp_path, monkeypatch):
    """With `imos` unimportable, the add-on still works as UI and reports one clear line."""
    import sys
    monkeypatch.setitem(sys.modules, "imos", None)        # makes `import imos` raise ImportError
    for call in (lambda: bpy.ops.imos.synthesize(),
                 lambda: bpy.ops.imos.import_motion(filepath=str(tmp_path / "m.npz"))):
        with pytest.raises(RuntimeError) as ei:
            call()
        _assert_clean_error(ei, "imos Python package is not importable", "imos Python Directory")
    # The enum lists fall back to the built-in vocabulary.
    from imos_blender import properties
    monkeypatch.setattr(properties, "_ITEMS", {})
    items = [i[0] for i in properties.intent_items(None, bpy.context)]
    assert "drink" in items and "takepicture" in items


def test_preferences_directory_goes_on_sys_path(tmp_path, monkeypatch):
    import sys
    monkeypatch.setattr(sys, "path", list(sys.path))
    prefs = bpy.context.preferences.addons["imos_blender"].preferences
    assert prefs.imos_path == ""
    prefs.imos_path = str(tmp_path)
    try:
        from imos_blender import properties
        properties.add_imos_path()
        assert sys.path[0] == str(tmp_path)
    finally:
        prefs.imos_path = ""
