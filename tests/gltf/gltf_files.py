"""Reading and validating .glb files in tests (plain Python + numpy, no bpy): shared by the
pytest suite (tests/python) and the Blender suite (tests/blender/helpers.py)."""
import json
import os
import shutil
import struct
import subprocess

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
VALIDATOR = os.path.join(ROOT, "tests", "gltf", "validate.mjs")
THREE_SMOKE = os.path.join(ROOT, "tests", "gltf", "three_smoke.mjs")
ALLOWED_WARNINGS = {"NODE_SKINNED_MESH_NON_ROOT"}  # as validate.mjs


def node_executable():
    """The Node.js binary: <repo>/third_party/node/bin/node if present, else `node` on PATH (or None)."""
    local = os.path.join(ROOT, "third_party", "node", "bin", "node")
    return local if os.path.exists(local) else shutil.which("node")


def run_validator(path):
    """Run tests/gltf/validate.mjs; return (returncode, stdout + stderr, report dict)."""
    node = node_executable() or "node"
    human = subprocess.run([node, VALIDATOR, str(path)], capture_output=True, text=True, timeout=300)
    js = subprocess.run([node, VALIDATOR, str(path), "--json"], capture_output=True, text=True, timeout=300)
    report = json.loads(js.stdout.strip().splitlines()[-1]) if js.stdout.strip() else {}
    return human.returncode, human.stdout + human.stderr, report


def run_three_smoke(path, *args):
    """Run tests/gltf/three_smoke.mjs; return (returncode, parsed JSON line or {}, text)."""
    node = node_executable() or "node"
    p = subprocess.run([node, THREE_SMOKE, str(path), *map(str, args)], capture_output=True, text=True, timeout=300)
    lines = p.stdout.strip().splitlines()
    return p.returncode, (json.loads(lines[-1]) if lines else {}), p.stdout + p.stderr


def read_glb(path):
    """(json dict, binary chunk bytes) of a .glb file."""
    with open(path, "rb") as f:
        data = f.read()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF" and version == 2 and length == len(data)
    off, doc, binary = 12, None, b""
    while off < length:
        clen, ctype = struct.unpack_from("<I4s", data, off)
        chunk = data[off + 8: off + 8 + clen]
        if ctype == b"JSON":
            doc = json.loads(chunk.decode("utf-8"))
        elif ctype == b"BIN\x00":
            binary = chunk
        off += 8 + clen
    return doc, binary


_NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_DTYPE = {5126: np.float32, 5125: np.uint32, 5123: np.uint16, 5121: np.uint8}


def accessor(doc, binary, index):
    """An accessor's data as an (count, ncomp) numpy array (no sparse support)."""
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    dt = np.dtype(_DTYPE[acc["componentType"]])
    n = _NCOMP[acc["type"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    stride = view.get("byteStride", n * dt.itemsize)
    if stride == n * dt.itemsize:
        return np.frombuffer(binary, dtype=dt, count=n * acc["count"], offset=start).reshape(acc["count"], n)
    rows = [np.frombuffer(binary, dtype=dt, count=n, offset=start + i * stride) for i in range(acc["count"])]
    return np.array(rows).reshape(acc["count"], n)
