"""The object catalog from Python and from the CLI: intents, objects, meshes, user objects.

Run with PYTHONPATH=build/python /usr/bin/python3 -m pytest tests/python/test_objects.py; the CLI
is $IMOS_BIN (or build/bin/imos, see conftest.py).
"""
import importlib
import json
import os
import subprocess

import numpy as np
import pytest

from imos import _core

# The module, whether or not imos/__init__.py re-exports its functions (then `imos.objects` is
# the function of the same name).
ob = importlib.import_module("imos.objects")

GRAB = ["airplane", "alarmclock", "apple", "banana", "binoculars", "bowl", "camera", "cubelarge",
        "cubemedium", "cubesmall", "cup", "cylinderlarge", "cylindermedium", "cylindersmall",
        "doorknob", "duck", "elephant", "eyeglasses", "flashlight", "flute", "fryingpan",
        "gamecontroller", "hammer", "hand", "headphones", "knife", "lightbulb", "mouse", "mug",
        "phone", "piggybank", "pyramidlarge", "pyramidmedium", "pyramidsmall", "scissors",
        "spherelarge", "spheremedium", "spheresmall", "stamp", "stanfordbunny", "stapler",
        "teapot", "toothbrush", "toothpaste", "toruslarge", "torusmedium", "torussmall", "train",
        "watch", "waterbottle", "wineglass"]
INTENTS = ["offhand", "pass", "lift", "drink", "brush", "eat", "peel", "takepicture", "see",
           "wear", "play", "clean", "browse", "inspect", "pour", "use", "switchON", "cook",
           "toast", "staple", "squeeze", "set", "open", "chop", "screw", "call", "shake", "fly",
           "stamp"]


@pytest.fixture(autouse=True)
def no_user_objects(tmp_path, monkeypatch):
    """Every test starts with an empty user object directory."""
    monkeypatch.setenv("IMOS_USER_OBJECTS", str(tmp_path / "user_objects"))


def run(imos_bin, *args, env=None):
    return subprocess.run([imos_bin, *args], capture_output=True, text=True,
                          env={**os.environ, **(env or {})})


def edges_closed(F):
    """Every directed edge once, and its reverse once: closed and consistently oriented."""
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    directed = {tuple(x) for x in e.tolist()}
    return len(directed) == len(e) and all((b, a) in directed for a, b in directed)


def volume(V, F):
    a, b, c = (V[F[:, k]].astype(np.float64) for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)


def test_intents_in_imos_order():
    assert ob.intents() == INTENTS


def test_fifty_one_objects():
    objs = ob.objects()
    assert [o.name for o in objs] == GRAB
    for o in objs:
        assert o.hands in (1, 2)
        assert {"offhand", "pass", "lift", "inspect"} <= set(o.intents)
        assert all(i in INTENTS for i in o.intents)
        assert len(o.size) == 3 and 0.005 < min(o.size) and max(o.size) < 0.5


def test_every_intent_has_an_object():
    for intent in INTENTS:
        assert ob.objects_for(intent), intent


def test_cup_supports_drink():
    assert ob.supports("cup", "drink")
    assert "drink" in ob.find_object("cup").intents
    assert {"cup", "mug", "waterbottle", "wineglass"} <= set(ob.objects_for("drink"))


def test_unknown_names_raise_value_error():
    with pytest.raises(ValueError, match="unknown intent 'juggle'"):
        ob.objects_for("juggle")
    with pytest.raises(ValueError, match="unknown object 'spoon'"):
        ob.find_object("spoon")


def test_cli_intents(imos_bin):
    r = run(imos_bin, "intents")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == INTENTS


def test_cli_objects_for_drink(imos_bin):
    r = run(imos_bin, "objects", "--intent", "drink")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    names = [line.split()[0] for line in lines[1:]]  # the first line is the header
    assert {"cup", "mug", "waterbottle", "wineglass"} <= set(names)
    assert "cubesmall" not in names
    cup = next(line for line in lines if line.startswith("cup "))
    assert "8.0 x 10.0 x 8.0" in cup and "drink" in cup


def test_cli_unknown_intent_is_one_line_and_exit_1(imos_bin):
    r = run(imos_bin, "objects", "--intent", "juggle")
    assert r.returncode == 1
    assert r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1
    assert "unknown intent 'juggle'" in r.stderr


def test_cli_json_matches_python(imos_bin):
    r = run(imos_bin, "objects", "--json")
    assert r.returncode == 0, r.stderr
    cli = json.loads(r.stdout)
    assert [o["name"] for o in cli] == GRAB
    for c, p in zip(cli, ob.objects()):
        assert c["intents"] == p.intents and c["hands"] == p.hands and c["grasp"] == p.grasp
        assert np.allclose(c["size"], p.size)


@pytest.mark.parametrize("name", GRAB)
def test_mesh_closed_outward_and_catalog_sized(name):
    V, F = ob.object_mesh(name)
    assert V.dtype == np.float32 and F.dtype == np.int32 and V.shape[1] == 3
    assert edges_closed(F), "each edge in exactly two faces, in opposite directions"
    assert volume(V, F) > 0, "outward normals"
    size = np.array(ob.find_object(name).size)
    ext = V.max(0) - V.min(0)
    assert np.all(np.abs(ext - size) <= 0.1 * size), (ext, size)
    assert abs(V[:, 1].min()) < 1e-5  # resting on the table


@pytest.mark.parametrize("name", ["cup", "mug", "hammer", "teapot", "stanfordbunny", "eyeglasses"])
def test_decimated_mesh(name):
    V, F = ob.object_mesh(name)
    v, f = ob.object_mesh(name, vertices=300)
    assert len(v) <= 300
    assert edges_closed(f) and volume(v, f) > 0
    # The bound of tests/cpp/objects/object_mesh_test.cpp: 2.5 % of the diagonal, below 1 cm.
    h = _core.hausdorff_distance(V, F, v, f)
    assert h < 0.025 * np.linalg.norm(ob.find_object(name).size) and h < 0.01


def test_signed_distance_of_a_sphere():
    V, F = ob.object_mesh("spheremedium")  # 8 cm diameter, centred 4 cm above the table
    q = ob.MeshQuery(V, F)
    assert q.closed and q.volume > 0
    rng = np.random.default_rng(0)
    P = (rng.uniform(-0.08, 0.08, (2000, 3)) + [0, 0.04, 0]).astype(np.float32)
    exact = np.linalg.norm(P - [0, 0.04, 0], axis=1) - 0.04
    sd = q.signed_distances(P)
    assert np.abs(sd - exact).max() < 2e-4  # the icosphere's chord error at 4 cm radius
    points, dist, faces, bary = q.closest_points(P)
    assert np.allclose(dist, np.abs(sd), atol=1e-6)
    assert np.allclose(np.linalg.norm(P - points, axis=1), dist, atol=1e-6)


def write_box(path, size=(4.0, 2.0, 6.0), offset=(10.0, 20.0, 5.0)):
    """A box in centimetres, off-centre (the converter moves it to the object frame)."""
    corners = [[offset[a] + size[a] * ((c >> a) & 1) for a in range(3)] for c in range(8)]
    faces = [(1, 3, 4), (1, 4, 2), (5, 6, 8), (5, 8, 7), (1, 2, 6), (1, 6, 5),
             (3, 7, 8), (3, 8, 4), (1, 5, 7), (1, 7, 3), (2, 4, 8), (2, 8, 6)]
    with open(path, "w") as f:
        f.writelines(f"v {x} {y} {z}\n" for x, y, z in corners)
        f.writelines(f"f {a} {b} {c}\n" for a, b, c in faces)


def test_objects_add_round_trip(imos_bin, tmp_path, monkeypatch):
    user = tmp_path / "props"
    env = {"IMOS_USER_OBJECTS": str(user)}
    src = tmp_path / "box.obj"
    write_box(src)
    r = run(imos_bin, "objects", "add", "crate", str(src), "--intents", "pour,shake",
            "--hands", "2", "--scale", "0.01", env=env)
    assert r.returncode == 0, r.stderr
    assert (user / "crate.obj").exists() and (user / "crate.json").exists()
    meta = json.loads((user / "crate.json").read_text())
    assert meta["hands"] == 2 and meta["grasp"] == "two_hand"
    assert np.allclose(meta["size"], [0.04, 0.02, 0.06])

    r = run(imos_bin, "objects", "--intent", "pour", env=env)
    assert "crate" in [line.split()[0] for line in r.stdout.splitlines()[1:]]
    r = run(imos_bin, "objects", "--json", env=env)
    crate = json.loads(r.stdout)[-1]
    assert crate["name"] == "crate" and crate["user"]
    assert crate["intents"] == ["offhand", "pass", "lift", "inspect", "pour", "shake"]

    out = tmp_path / "crate_out.obj"
    r = run(imos_bin, "objects", "export", "crate", "--out", str(out), env=env)
    assert r.returncode == 0, r.stderr
    V, F = _core.read_mesh(str(out))
    assert np.allclose(V.max(0) - V.min(0), [0.04, 0.02, 0.06], atol=1e-6)
    assert abs(V[:, 1].min()) < 1e-7 and np.allclose(V[:, [0, 2]].max(0), -V[:, [0, 2]].min(0))

    # A second add of the same name needs --replace; a GRAB name is refused.
    assert run(imos_bin, "objects", "add", "crate", str(src), env=env).returncode == 1
    r = run(imos_bin, "objects", "add", "crate", str(src), "--replace", "--scale", "0.01",
            "--intents", "shake", env=env)
    assert r.returncode == 0, r.stderr
    assert run(imos_bin, "objects", "add", "cup", str(src), env=env).returncode == 1

    # The Python API sees it too (the catalog rescans the directory).
    monkeypatch.setenv("IMOS_USER_OBJECTS", str(user))
    assert ob.find_object("crate").user
    assert "crate" in ob.objects_for("shake")


def test_python_add_object(tmp_path, monkeypatch):
    monkeypatch.setenv("IMOS_USER_OBJECTS", str(tmp_path / "py_props"))
    src = tmp_path / "box.obj"
    write_box(src, offset=(0, 0, 0))
    info = ob.add_object("tote", str(src), intents=["open"], scale=0.01, z_up=True)
    assert info.user and info.hands == 1 and info.grasp == "power"
    assert np.allclose(info.size, [0.04, 0.06, 0.02], atol=1e-6)  # Z-up 6 cm becomes the height
    assert ob.objects()[-1].name == "tote"
    V, F = ob.object_mesh("tote")
    assert edges_closed(F) and volume(V, F) > 0


def test_cli_export_decimated(imos_bin, tmp_path):
    out = tmp_path / "cup300.obj"
    r = run(imos_bin, "objects", "export", "cup", "--out", str(out), "--vertices", "300")
    assert r.returncode == 0, r.stderr
    V, F = _core.read_mesh(str(out))
    assert len(V) <= 300
    r = run(imos_bin, "objects", "export", "spoon", "--out", str(out))
    assert r.returncode == 1 and "unknown object 'spoon'" in r.stderr


def test_damaged_mesh_cache_is_rebuilt(imos_bin, tmp_path):
    """A truncated, corrupt or foreign cache file is detected, rebuilt and stored again."""
    env = {"IMOS_CACHE_DIR": str(tmp_path / "cache")}
    first, again = tmp_path / "first.obj", tmp_path / "again.obj"
    r = run(imos_bin, "objects", "export", "cubesmall", "--out", str(first), env=env)
    assert r.returncode == 0, r.stderr
    [cached] = (tmp_path / "cache" / "objects").glob("cubesmall-full-*.mesh")
    good = cached.read_bytes()
    flipped = good[:100] + bytes([good[100] ^ 1]) + good[101:]
    for damaged in (good[:-7], flipped, b"ply\nformat ascii 1.0\n"):
        cached.write_bytes(damaged)
        r = run(imos_bin, "objects", "export", "cubesmall", "--out", str(again), env=env)
        assert r.returncode == 0, r.stderr
        assert again.read_bytes() == first.read_bytes()
        assert cached.read_bytes() == good
