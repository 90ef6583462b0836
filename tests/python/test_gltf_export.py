"""imos.export_gltf: the core's tinygltf exporter through the Python API.

The exported .glb must pass the Khronos glTF-Validator (tests/gltf/validate.mjs, Node) with no
error and no warning beyond the allowed ones, hold the SMPL-X rig and animation, pose like
BodyModel.forward, and fail with messages naming the field or the file.
"""
import os
import pathlib
import sys

import numpy as np
import pytest

import imos
from conftest import random_smplx_arrays

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "gltf"))
from gltf_files import ALLOWED_WARNINGS, accessor, node_executable, read_glb, run_three_smoke, run_validator  # noqa: E402


def validate(path):
    """The validator's JSON report of `path`."""
    if node_executable() is None:
        pytest.skip("node is not installed: cannot run the Khronos glTF-Validator (tools/setup installs nodejs)")
    rc, text, report = run_validator(path)
    assert rc in (0, 1) and report, f"validate.mjs failed to run (rc {rc}): {text}"
    return report


def assert_valid(report):
    issues = report["issues"]
    msgs = [f"{m['code']} {m.get('pointer', '')}: {m['message']}" for m in issues["messages"]]
    assert issues["numErrors"] == 0, msgs
    bad = [m for m in issues["messages"] if m["severity"] == 1 and m["code"] not in ALLOWED_WARNINGS]
    assert not bad, msgs


def make_motion(frames=30, seed=0, object_name="cup", intent="drink"):
    rng = np.random.default_rng(seed)
    poses = rng.uniform(-0.4, 0.4, (frames, 55, 3)).astype(np.float32)
    transl = (np.cumsum(rng.normal(scale=0.01, size=(frames, 3)), 0) + [0.0, 0.9, 0.0]).astype(np.float32)
    obj_R = imos.rotation.matrices_from_axis_angles(rng.uniform(-1, 1, (frames, 3)).astype(np.float32))
    obj_R = np.asarray(obj_R, np.float32).reshape(frames, 3, 3)
    obj_t = (rng.normal(scale=0.2, size=(frames, 3)) + [0.2, 1.0, 0.3]).astype(np.float32)
    return imos.Motion(poses=poses, transl=transl, betas=rng.normal(size=10).astype(np.float32), fps=30.0,
                       intent=intent, object_name=object_name, object_rotation=obj_R,
                       object_translation=obj_t, seed=seed)


@pytest.fixture(scope="module")
def body():
    return imos.BodyModel.load()


def test_export_passes_the_khronos_validator(tmp_path, body):
    m = make_motion(30)
    path = tmp_path / "drink_cup.glb"
    imos.export_gltf(m, path, body=body)
    report = validate(path)
    assert_valid(report)
    info = report["info"]
    assert info["animationCount"] == 1
    assert info["hasSkins"] is True
    assert info["hasMorphTargets"] is False
    assert info["drawCallCount"] == 2  # body and cup
    assert sorted(os.listdir(tmp_path)) == ["drink_cup.glb"]  # no temporary file left

    # three.js's GLTFLoader (Node, no DOM) finds the skinned mesh and 55 bones, and the clip plays.
    rc, smoke, text = run_three_smoke(path, "--expect-joints", "55", "--expect-morphs", "0")
    assert rc == 0, text
    assert smoke["clips"][0]["name"] == "drink_cup" and smoke["clips"][0]["tracks"] == 58


def test_rig_animation_and_pose(tmp_path, body):
    m = make_motion(12, seed=1)
    path = tmp_path / "x.glb"
    imos.export_gltf(m, path, body=body)
    doc, binary = read_glb(path)
    names = [n.get("name") for n in doc["nodes"]]
    assert names[0] == "root"
    assert names[1:56] == imos.JOINT_NAMES
    assert "body" in names and "cup" in names
    skin = doc["skins"][0]
    assert len(skin["joints"]) == 55
    anim = doc["animations"][0]
    assert anim["name"] == "drink_cup"
    assert len(anim["channels"]) == 1 + 55 + 2
    assert anim["extras"]["intent"] == "drink" and anim["extras"]["seed"] == 1
    times = accessor(doc, binary, anim["samplers"][0]["input"])[:, 0]
    np.testing.assert_allclose(times, np.arange(12) / 30.0, rtol=0, atol=1e-7)

    # Joint positions from the node chain at key k equal BodyModel.forward's.
    k = 7
    local = {}
    for i, n in enumerate(doc["nodes"]):
        local[i] = [np.array(n.get("translation", [0, 0, 0]), float), np.array(n.get("rotation", [0, 0, 0, 1]), float)]
    for ch in anim["channels"]:
        out = accessor(doc, binary, anim["samplers"][ch["sampler"]]["output"])
        local[ch["target"]["node"]][0 if ch["target"]["path"] == "translation" else 1] = out[k].astype(float)

    def quat_matrix(q):
        x, y, z, w = q / np.linalg.norm(q)
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])

    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
    world = {}

    def glob(i):
        if i not in world:
            t, q = local[i]
            M = np.eye(4)
            M[:3, :3], M[:3, 3] = quat_matrix(q), t
            world[i] = glob(parent[i]) @ M if i in parent else M
        return world[i]

    got = np.array([glob(1 + j)[:3, 3] for j in range(55)])
    want = body.forward(m.poses[k:k + 1], m.transl[k:k + 1], m.betas, vertices=False).joints[0]
    np.testing.assert_allclose(got, want, atol=1e-5)
    obj = names.index("cup")
    np.testing.assert_allclose(glob(obj)[:3, :3], m.object_rotation[k], atol=1e-6)
    np.testing.assert_allclose(glob(obj)[:3, 3], m.object_translation[k], atol=1e-6)


def test_ninety_frames_size_and_more_than_four_influences(tmp_path, body, capsys):
    m = make_motion(90, seed=2)
    path = tmp_path / "ninety.glb"
    imos.export_gltf(m, path, body=body)
    size = path.stat().st_size
    with capsys.disabled():
        print(f"\n[info] 90-frame drink_cup export of the default body: {size} bytes")
    assert 200_000 < size < 5_000_000
    assert_valid(validate(path))

    # A body whose vertices have up to 55 influences: JOINTS_1.. are used, still valid.
    arrays = random_smplx_arrays(V=300, posedirs=False)
    arrays["f"] = np.stack([np.arange(298), np.arange(1, 299), np.arange(2, 300)], 1).astype(np.int32)
    np.savez(tmp_path / "dense.npz", **arrays)
    dense = tmp_path / "dense.glb"
    imos.export_gltf(make_motion(5), dense, body=tmp_path / "dense.npz", object_mesh=False)
    doc, _ = read_glb(dense)
    attrs = doc["meshes"][0]["primitives"][0]["attributes"]
    assert "JOINTS_1" in attrs and "WEIGHTS_1" in attrs
    report = validate(dense)
    assert_valid(report)
    assert report["info"]["maxInfluences"] > 4


def test_object_mesh_choices(tmp_path, body):
    m = make_motion(3)
    imos.export_gltf(m, tmp_path / "none.glb", body=body, object_mesh=False)
    doc, _ = read_glb(tmp_path / "none.glb")
    assert "cup" not in [n.get("name") for n in doc["nodes"]]
    assert len(doc["meshes"]) == 1

    V = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]], np.float32)
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], np.int32)
    imos.export_gltf(m, tmp_path / "tet.glb", body=body, object_mesh=(V, F))
    doc, binary = read_glb(tmp_path / "tet.glb")
    assert doc["accessors"][doc["meshes"][1]["primitives"][0]["attributes"]["POSITION"]]["count"] == 4
    assert_valid(validate(tmp_path / "tet.glb"))

    no_object = make_motion(3, object_name="", intent="walk")
    imos.export_gltf(no_object, tmp_path / "walk.glb", body=body)
    doc, _ = read_glb(tmp_path / "walk.glb")
    assert doc["animations"][0]["name"] == "walk"
    assert len(doc["meshes"]) == 1


def test_errors_name_the_field_or_file(tmp_path, body):
    m = make_motion(4, object_name="no_such_thing")
    with pytest.raises(ValueError, match="no_such_thing"):
        imos.export_gltf(m, tmp_path / "a.glb", body=body)

    bad_dir = tmp_path / "missing" / "a.glb"
    with pytest.raises(imos.IoError, match=r"missing/a\.glb"):
        imos.export_gltf(make_motion(4), bad_dir, body=body)

    nan = make_motion(4)
    nan.poses[1, 3, 0] = np.nan  # after construction: only the core sees it
    with pytest.raises(imos.IoError, match=r"b\.glb: key 'poses'"):
        imos.export_gltf(nan, tmp_path / "b.glb", body=body)

    wrong = make_motion(4)
    wrong.transl = np.zeros((3, 3), np.float32)
    with pytest.raises(imos.IoError, match="'transl'"):
        imos.export_gltf(wrong, tmp_path / "c.glb", body=body)

    assert sorted(os.listdir(tmp_path)) == [], "a failed export leaves no file"
