"""Contact sheets of the procedural dataset: one image per intent, ~6 frames of one sequence.

Runs inside Blender (background, Workbench):

    blender -b --factory-startup --python tools/render_dataset.py -- \
        --data DIR [--body assets/body/imos_neutral.npz] [--objects DIR] \
        [--out docs/images] [--intents drink,pass] [--subject s2] [--frames 6] [--size 260]

--data     a dataset from `imos dataset make` (sequence files under train/val/test)
--objects  OBJ meshes of the catalog objects in their object frame (`imos objects export --all
           --out DIR`); when missing, the `imos` Python module is asked (imos.object_mesh)
--out      where dataset_<intent>.png go (palette PNG, a few tens of KB)

The body is posed here with numpy linear blend skinning (with the pose correctives when the
body file has them), from the same SMPL-X-format file the dataset was made with; the object is
placed with the sequence's object_rotation / object_translation; a table box and the floor give
context. Frames are taken at fixed fractions of the sequence (rest, reach, grasp, two moments of
the intent, put back) so every sheet reads left to right as the action. One sequence per intent:
the first of --subject's sequences for that intent, preferring the object in PREFERRED.
"""
import argparse
import glob
import math
import os
import sys

import bpy
import numpy as np

PREFERRED = {
    "drink": "cup", "pour": "cup", "call": "phone", "browse": "phone", "takepicture": "camera",
    "see": "binoculars", "eat": "apple", "peel": "banana", "brush": "toothbrush", "wear": "eyeglasses",
    "play": "flute", "clean": "eyeglasses", "inspect": "mug", "use": "hammer", "switchON": "flashlight",
    "cook": "fryingpan", "toast": "wineglass", "staple": "stapler", "squeeze": "duck", "set": "alarmclock",
    "open": "waterbottle", "chop": "knife", "screw": "lightbulb", "shake": "hand", "fly": "airplane",
    "stamp": "stamp", "offhand": "cylindermedium", "pass": "cubemedium", "lift": "spheremedium",
}
TABLE_HEIGHT = 0.85
TABLE_EDGE = 0.20


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--data", required=True)
    p.add_argument("--body", default=None)
    p.add_argument("--objects", default=None)
    p.add_argument("--out", default="docs/images")
    p.add_argument("--intents", default="")
    p.add_argument("--subject", default="s2")
    p.add_argument("--sequence", default="", help="render this sequence file instead (one sheet)")
    p.add_argument("--frames", type=int, default=6)
    p.add_argument("--size", type=int, default=260)
    p.add_argument("--colors", type=int, default=48)
    p.add_argument("--closeup", action="store_true", help="frame the held object (to check grasps)")
    p.add_argument("--at", default="", help="render these frames (comma-separated) of --sequence")
    return p.parse_args(argv)


# ---- SMPL-X LBS in numpy (imos-method.md §3.4) --------------------------------------------

def rodrigues(r):
    """(N,3) axis-angle -> (N,3,3)."""
    th = np.linalg.norm(r, axis=1, keepdims=True)
    k = r / np.maximum(th, 1e-12)
    K = np.zeros((len(r), 3, 3))
    K[:, 0, 1], K[:, 0, 2] = -k[:, 2], k[:, 1]
    K[:, 1, 0], K[:, 1, 2] = k[:, 2], -k[:, 0]
    K[:, 2, 0], K[:, 2, 1] = -k[:, 1], k[:, 0]
    s, c = np.sin(th)[:, :, None], np.cos(th)[:, :, None]
    return np.eye(3)[None] + s * K + (1 - c) * (K @ K)


class Body:
    def __init__(self, path):
        z = np.load(path)
        self.v_template = z["v_template"].astype(np.float64)
        self.faces = z["f"].astype(np.int64)
        self.shapedirs = z["shapedirs"][:, :, :10].astype(np.float64)
        self.posedirs = z["posedirs"].astype(np.float64) if "posedirs" in z else None
        self.J_regressor = np.asarray(z["J_regressor"], dtype=np.float64)
        self.weights = np.asarray(z["weights"], dtype=np.float64)
        self.parents = z["kintree_table"][0].astype(np.int64)
        self.parents[0] = -1

    def pose(self, poses, transl, betas):
        """poses (55,3), transl (3,), betas (10,) -> vertices (V,3)."""
        b = np.zeros(10)
        b[:min(10, len(betas))] = betas[:10]
        v = self.v_template + np.einsum("vck,k->vc", self.shapedirs, b)
        J = self.J_regressor @ v
        R = rodrigues(poses.reshape(55, 3))
        if self.posedirs is not None:
            feat = (R[1:] - np.eye(3)).reshape(-1)
            v = v + (self.posedirs.reshape(-1, 486) @ feat).reshape(-1, 3)
        G = np.zeros((55, 4, 4))
        for j in range(55):
            T = np.eye(4)
            T[:3, :3] = R[j]
            p = self.parents[j]
            T[:3, 3] = J[j] - (J[p] if p >= 0 else 0)
            G[j] = T if p < 0 else G[p] @ T
        A = G.copy()
        A[:, :3, 3] -= np.einsum("jab,jb->ja", G[:, :3, :3], J)
        M = np.einsum("vj,jab->vab", self.weights, A)
        return np.einsum("vab,vb->va", M[:, :3, :3], v) + M[:, :3, 3] + transl


# ---- scene ---------------------------------------------------------------------------------

def yup_to_blender(P):
    """SMPL-X (x, y, z) metres, Y up -> Blender (x, -z, y), Z up."""
    P = np.asarray(P, dtype=np.float64)
    return np.stack([P[:, 0], -P[:, 2], P[:, 1]], axis=1)


def add_mesh(name, V, F, color):
    me = bpy.data.meshes.new(name)
    me.from_pydata(yup_to_blender(V).tolist(), [], np.asarray(F).tolist())
    me.update()
    ob = bpy.data.objects.new(name, me)
    ob.color = color
    bpy.context.scene.collection.objects.link(ob)
    for p in me.polygons:
        p.use_smooth = True
    return ob


def box(name, lo, hi, color):
    lo, hi = np.asarray(lo), np.asarray(hi)
    c = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    F = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    return add_mesh(name, c, F, color)


def read_obj(path):
    V, F = [], []
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == "v":
                V.append([float(x) for x in t[1:4]])
            elif t[0] == "f":
                F.append([int(x.split("/")[0]) - 1 for x in t[1:]])
    return np.array(V), F


def object_mesh(name, objects_dir):
    if objects_dir:
        path = os.path.join(objects_dir, name + ".obj")
        if os.path.exists(path):
            return read_obj(path)
    import imos  # the Python module, when on the path
    m = imos.object_mesh(name)
    return np.asarray(m[0]), np.asarray(m[1]).tolist()


def setup_scene(size, focus=None):
    scene = bpy.context.scene
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.light = "STUDIO"
    scene.display.shading.color_type = "OBJECT"
    scene.display.shading.show_shadows = True
    scene.display.shading.show_cavity = False
    scene.render.resolution_x = size
    scene.render.resolution_y = int(size * 1.25)
    scene.render.film_transparent = False
    scene.world = bpy.data.worlds.new("w") if scene.world is None else scene.world
    scene.display.shading.background_type = "VIEWPORT"
    scene.render.image_settings.file_format = "PNG"
    cam = bpy.data.cameras.new("cam")
    cam.lens = 50
    cam_ob = bpy.data.objects.new("cam", cam)
    scene.collection.objects.link(cam_ob)
    scene.camera = cam_ob
    # Front-right three-quarter view of a subject at the origin facing +Z (Blender -Y).
    target = np.array([0.0, -0.2, 1.12]) if focus is None else yup_to_blender(np.asarray(focus)[None])[0]
    eye = np.array([-1.45, -2.05, 1.6]) if focus is None else target + np.array([-0.28, -0.42, 0.12])
    d = target - eye
    cam_ob.location = eye.tolist()
    cam_ob.rotation_euler = (math.atan2(math.hypot(d[0], d[1]), -d[2]), 0.0, math.atan2(d[1], d[0]) - math.pi / 2)
    return scene


def render_sheet(seq_path, body, objects_dir, out_png, n_frames, size, colors, closeup=False, at=None):
    z = np.load(seq_path)
    poses, transl, betas = z["poses"], z["transl"], z["betas"]
    R, T, contact = z["object_rotation"], z["object_translation"], z["contact"]
    obj_name = str(z["object_name"])
    F = len(poses)
    held = np.where(contact.any(axis=1))[0]
    if F <= n_frames:
        fr = range(F)
    elif len(held):
        a, b = held[0], held[-1]
        fr = [int(0.5 * a), a, a + 0.25 * (b - a), a + 0.5 * (b - a), a + 0.75 * (b - a), b]
    else:
        fr = np.linspace(0, F - 1, n_frames)
    fr = [int(round(f)) for f in fr][:n_frames]
    if at:
        fr = [min(F - 1, int(f)) for f in at]
    OV, OF = object_mesh(obj_name, objects_dir)
    tiles = []
    for k, f in enumerate(fr):
        scene = setup_scene(size, T[f] + R[f].reshape(3, 3) @ np.array([0, 0.05, 0]) if closeup else None)
        V = body.pose(poses[f].astype(np.float64), transl[f].astype(np.float64), betas)
        add_mesh("body", V, body.faces, (0.78, 0.72, 0.66, 1))
        Ro = R[f].reshape(3, 3).astype(np.float64)
        add_mesh("object", OV @ Ro.T + T[f], OF, (0.2, 0.45, 0.85, 1) if contact[f].any() else (0.3, 0.55, 0.8, 1))
        box("table", (-0.6, TABLE_HEIGHT - 0.04, TABLE_EDGE), (0.6, TABLE_HEIGHT, TABLE_EDGE + 0.6), (0.55, 0.42, 0.3, 1))
        for x in (-0.55, 0.55):
            for zz in (TABLE_EDGE + 0.05, TABLE_EDGE + 0.55):
                box("leg", (x - 0.02, 0, zz - 0.02), (x + 0.02, TABLE_HEIGHT - 0.04, zz + 0.02), (0.5, 0.38, 0.27, 1))
        box("floor", (-1.5, -0.01, -1.2), (1.5, 0.0, 1.8), (0.9, 0.9, 0.9, 1))
        path = out_png + f".tile{k}.png"
        scene.render.filepath = path
        bpy.ops.render.render(write_still=True)
        tiles.append(path)
    # Tile left to right, label-free, and quantise to a small palette PNG.
    from PIL import Image
    ims = [Image.open(p).convert("RGB") for p in tiles]
    w, h = ims[0].size
    sheet = Image.new("RGB", (w * len(ims), h), (255, 255, 255))
    for i, im in enumerate(ims):
        sheet.paste(im, (i * w, 0))
    sheet = sheet.quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
    sheet.save(out_png, optimize=True)
    for p in tiles:
        os.remove(p)
    return out_png, fr


def main():
    a = parse_args()
    body_path = a.body or os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "assets", "body", "imos_neutral.npz")
    body = Body(body_path)
    os.makedirs(a.out, exist_ok=True)
    if a.sequence:
        name = os.path.splitext(os.path.basename(a.sequence))[0]
        at = [int(f) for f in a.at.split(",") if f] or None
        print(render_sheet(a.sequence, body, a.objects, os.path.join(a.out, name + ".png"), a.frames, a.size, a.colors,
                           a.closeup, at))
        return
    files = sorted(f for split in ("train", "val", "test") for f in glob.glob(os.path.join(a.data, split, "*.npz")))
    by_intent = {}
    for f in files:
        parts = os.path.basename(f)[:-4].split("_")
        if len(parts) != 4:
            continue
        by_intent.setdefault(parts[2], []).append((parts[0], parts[1], f))
    intents = [i for i in a.intents.split(",") if i] or sorted(by_intent)
    for intent in intents:
        cands = by_intent.get(intent, [])
        if not cands:
            print(f"render_dataset: no sequence for {intent}", file=sys.stderr)
            continue
        # The subject's sequence with the preferred object, else the subject's, else any subject's.
        pref = PREFERRED.get(intent)
        pick = ([f for s, o, f in cands if s == a.subject and o == pref] or [f for s, o, f in cands if s == a.subject]
                or [f for s, o, f in cands if o == pref] or [cands[0][2]])
        out = os.path.join(a.out, f"dataset_{intent}.png")
        print(render_sheet(pick[0], body, a.objects, out, a.frames, a.size, a.colors))


if __name__ == "__main__":
    main()
